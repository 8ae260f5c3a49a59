//! Whole images that must agree because they describe the same geometry two ways.

mod common;
use common::{cpu, scene};
use glam::DVec3;
use traco::compare::{compare, Tolerance};
use traco::film::Film;

const HEADER: &str = r#"
[render]
width = 64
height = 48
samples = 4
sampler = "grid"
background = [0.1, 0.1, 0.2]
ambient_light = [0.3, 0.3, 0.3]

[camera]
position = [1.0, 2.0, 6.0]
look_at = [0.0, 0.5, 0.0]
fov = 50.0

[[lights]]
position = [-3.0, 5.0, 4.0]
color = [1.0, 0.9, 0.8]

[materials.paint]
color = [0.8, 0.3, 0.2]
ambient = 0.2
diffuse = 0.7
specular = 0.4
shininess = 30
reflection = 0.2

[materials.floor]
color = [0.6, 0.6, 0.6]
ambient = 0.2
diffuse = 0.8

[[objects]]
type = "plane"
point = [0.0, -1.0, 0.0]
normal = [0.0, 1.0, 0.0]
material = "floor"
"#;

/// Equal up to the last bits of f64: every pixel within 1/255 and a negligible FLIP.
fn assert_same(a: &Film, b: &Film, what: &str) {
    let c = compare(a, b);
    assert!(c.max_linear < 1e-6, "{what}: {c}");
    c.check(Tolerance::CROSS_PRECISION).unwrap();
}

#[test]
fn a_transformed_sphere_equals_the_sphere_with_transformed_centre_and_radius() {
    let a = scene(&format!(
        "{HEADER}[[objects]]\ntype = \"sphere\"\ncenter = [0.5, 0.0, 0.0]\nradius = 0.5\nmaterial = \"paint\"\n\
         transform = [{{ scale = 2.0 }}, {{ rotate_y = 30.0 }}, {{ translate = [-0.2, 0.1, 0.3] }}]\n"
    ));
    let c = glam::DAffine3::from_translation(DVec3::new(-0.2, 0.1, 0.3))
        * glam::DAffine3::from_rotation_y(30f64.to_radians())
        * glam::DAffine3::from_scale(DVec3::splat(2.0));
    let p = c.transform_point3(DVec3::new(0.5, 0.0, 0.0));
    let b = scene(&format!(
        "{HEADER}[[objects]]\ntype = \"sphere\"\ncenter = [{}, {}, {}]\nradius = 1.0\nmaterial = \"paint\"\n",
        p.x, p.y, p.z
    ));
    assert_same(&cpu(&a), &cpu(&b), "sphere");
}

#[test]
fn a_box_equals_the_twelve_triangle_mesh_of_the_same_box() {
    let (min, max) = (DVec3::new(-0.8, -1.0, -0.6), DVec3::new(0.7, 0.4, 0.9));
    let transform = "transform = [{ rotate = { axis = [1.0, 1.0, 0.0], degrees = 25.0 } }, { translate = [0.0, 0.2, 0.0] }]";
    let a = scene(&format!(
        "{HEADER}[[objects]]\ntype = \"box\"\nmin = [{}, {}, {}]\nmax = [{}, {}, {}]\nmaterial = \"paint\"\n{transform}\n",
        min.x, min.y, min.z, max.x, max.y, max.z
    ));
    let b = scene(&format!(
        "{HEADER}[meshes.cube]\n{}\n[[objects]]\ntype = \"mesh\"\nmesh = \"cube\"\nmaterial = \"paint\"\n{transform}\n",
        common::box_mesh(min, max)
    ));
    assert_same(&cpu(&a), &cpu(&b), "box");
}

#[test]
fn a_mesh_instanced_twice_equals_two_copies() {
    let tri = |offset: f64| {
        format!(
            "positions = [[{}, 0.0, 0.0], [{}, 0.0, 0.0], [{}, 1.5, 0.3]]\ntriangles = [[0, 1, 2]]\n",
            -0.5 + offset,
            0.5 + offset,
            offset
        )
    };
    let a = scene(&format!(
        "{HEADER}[meshes.t]\n{}\n[[objects]]\ntype = \"mesh\"\nmesh = \"t\"\nmaterial = \"paint\"\ntransform = [{{ translate = [-1.0, 0.0, 0.0] }}]\n\
         [[objects]]\ntype = \"mesh\"\nmesh = \"t\"\nmaterial = \"paint\"\ntransform = [{{ translate = [1.0, 0.0, 0.0] }}]\n",
        tri(0.0)
    ));
    let b = scene(&format!(
        "{HEADER}[meshes.left]\n{}\n[meshes.right]\n{}\n[[objects]]\ntype = \"mesh\"\nmesh = \"left\"\nmaterial = \"paint\"\n\
         [[objects]]\ntype = \"mesh\"\nmesh = \"right\"\nmaterial = \"paint\"\n",
        tri(-1.0),
        tri(1.0)
    ));
    assert_eq!(a.meshes.len(), 1, "the instanced mesh is stored once");
    assert_same(&cpu(&a), &cpu(&b), "instances");
}

/// The ellipsoid x²/a² + y²/b² + z²/c² = 1 solved and shaded here, independently of traco.
#[test]
fn a_non_uniformly_scaled_sphere_matches_an_independent_ellipsoid() {
    let axes = DVec3::new(1.6, 0.7, 1.1);
    let s = scene(&format!(
        r#"
[render]
width = 48
height = 40
samples = 1
sampler = "grid"
background = [0.05, 0.05, 0.05]
ambient_light = [1.0, 1.0, 1.0]

[camera]
position = [0.5, 1.0, 5.0]
look_at = [0.0, 0.0, 0.0]
fov = 45.0

[[lights]]
position = [4.0, 3.0, 5.0]
color = [0.9, 0.8, 0.7]

[materials.m]
color = [0.3, 0.6, 0.9]
ambient = 0.1
diffuse = 0.8

[[objects]]
type = "sphere"
center = [0.0, 0.0, 0.0]
radius = 1.0
material = "m"
transform = [{{ scale = [{}, {}, {}] }}]
"#,
        axes.x, axes.y, axes.z
    ));
    let frame = s.camera.frame(s.render.width, s.render.height);
    let (mut checked, mut disagree) = (0, 0);
    for y in 0..s.render.height {
        for x in 0..s.render.width {
            let ray = traco::cpu::camera::camera_ray(&frame, x, y, [0.5, 0.5]);
            let (o, d) = (ray.origin / axes, ray.dir / axes);
            let (a, b, c) = (d.dot(d), 2.0 * o.dot(d), o.dot(o) - 1.0);
            let disc = b * b - 4.0 * a * c;
            let want = if disc < 0.0 {
                DVec3::splat(0.05)
            } else {
                let t = (-b - disc.sqrt()) / (2.0 * a);
                let p = ray.origin + t * ray.dir;
                let n = (p / (axes * axes)).normalize();
                let l = (DVec3::new(4.0, 3.0, 5.0) - p).normalize();
                let cd = DVec3::new(0.3, 0.6, 0.9);
                0.1 * cd + 0.8 * cd * DVec3::new(0.9, 0.8, 0.7) * n.dot(l).max(0.0)
            };
            let got = traco::cpu::render_pixel(&s, x, y);
            if (got - want).abs().max_element() > 1e-9 * want.max_element() {
                disagree += 1;
            }
            checked += 1;
        }
    }
    // Only rays that graze the silhouette may fall on different sides of it.
    assert!(
        disagree <= checked / 200,
        "{disagree} of {checked} pixels differ from the analytic ellipsoid"
    );
}

#[test]
fn negative_control_a_moved_sphere_is_told_apart() {
    let a = scene(&format!("{HEADER}[[objects]]\ntype = \"sphere\"\ncenter = [0.0, 0.0, 0.0]\nradius = 1.0\nmaterial = \"paint\"\n"));
    let b = scene(&format!("{HEADER}[[objects]]\ntype = \"sphere\"\ncenter = [0.05, 0.0, 0.0]\nradius = 1.0\nmaterial = \"paint\"\n"));
    assert!(compare(&cpu(&a), &cpu(&b))
        .check(Tolerance::CROSS_PRECISION)
        .is_err());
}
