//! Textures: each line of the contract in docs/scene-format.md, end to end on both paths; the
//! two paths against each other on every mapping, filter and wrap; and bad input.

mod common;
use common::{cpu, gpu, stderr, temp_dir, traco};
use glam::{DVec2, DVec3};
use std::path::Path;
use traco::compare::{compare, Tolerance};
use traco::cpu::camera::camera_ray;
use traco::film::Film;
use traco::images::srgb_to_linear;
use traco::scene::{self, Scene};

/// A scene whose surfaces show their colour unlit: Cd × ka × A with ka = A = 1, no lights.
fn flat(size: (u32, u32), camera: &str, body: &str) -> String {
    format!(
        "[render]\nwidth = {}\nheight = {}\nsampler = \"grid\"\nambient_light = [1.0, 1.0, 1.0]\n\
         {camera}[materials.flat]\nambient = 1.0\ndiffuse = 0.0\n{body}",
        size.0, size.1
    )
}

fn load(text: &str, dir: &Path) -> Scene {
    scene::load_str(text, &dir.join("t.toml"), dir).unwrap_or_else(|e| panic!("{e}"))
}

fn try_load(text: &str, dir: &Path) -> Result<Scene, scene::SceneError> {
    scene::load_str(text, &dir.join("t.toml"), dir)
}

/// A PNG of `w × h` whose texel (x, y) is `f(x, y)`.
fn png(path: &Path, w: u32, h: u32, f: impl Fn(u32, u32) -> [u8; 3]) {
    image::RgbImage::from_fn(w, h, |x, y| image::Rgb(f(x, y)))
        .save(path)
        .unwrap();
}

fn px(film: &Film, x: u32, y: u32) -> DVec3 {
    DVec3::from_array(film.get(x, y).map(|c| c as f64))
}

/// Both paths, each pixel against the contract's value (None: too near a border to say).
fn check_both(s: &Scene, want: impl Fn(u32, u32) -> Option<DVec3>, tol: f64, what: &str) {
    for (path, film) in [("cpu", cpu(s)), ("gpu", gpu(s))] {
        let mut checked = 0;
        for y in 0..s.render.height {
            for x in 0..s.render.width {
                let Some(w) = want(x, y) else { continue };
                let got = px(&film, x, y);
                assert!(
                    (got - w).abs().max_element() <= tol,
                    "{what}, {path}: pixel ({x}, {y}) is {got}, the contract says {w}"
                );
                checked += 1;
            }
        }
        assert!(
            checked > s.render.width * s.render.height / 2,
            "{what}: only {checked} pixels checked"
        );
    }
}

#[test]
fn the_checker_colour_is_the_parity_of_the_cells_of_the_object_space_point_through_the_inverse_transform(
) {
    let dir = temp_dir("checker");
    // A floor moved by its object transform: the checker follows the object, not the world.
    let text = flat(
        (64, 48),
        &common::camera("[0.3, 3.0, 4.0]", "[0.0, 0.0, 0.0]"),
        "[textures.c]\ntype = \"checker\"\ncolors = [[0.9, 0.2, 0.1], [0.1, 0.3, 0.8]]\n\
         transform = [{ scale = 0.5 }, { rotate_y = 20.0 }]\n\
         [materials.tiles]\nambient = 1.0\ndiffuse = 0.0\ncolor_texture = \"c\"\n\
         [[objects]]\ntype = \"plane\"\npoint = [0.0, 0.0, 0.0]\nnormal = [0.0, 1.0, 0.0]\n\
         material = \"tiles\"\ntransform = [{ translate = [0.25, 0.0, 0.0] }]\n",
    );
    let s = load(&text, &dir);
    let frame = s.camera.frame(64, 48);
    let colors = [DVec3::new(0.9, 0.2, 0.1), DVec3::new(0.1, 0.3, 0.8)];
    let to_texture = glam::DAffine3::from_rotation_y(20f64.to_radians())
        * glam::DAffine3::from_scale(DVec3::splat(0.5));
    let to_texture = to_texture.inverse();
    let want = |x, y| {
        let r = camera_ray(&frame, x, y, [0.5, 0.5]);
        if r.dir.y >= -1e-3 {
            return Some(DVec3::ZERO);
        }
        // The object-space point: the world point less the object's translation.
        let p = r.origin - r.dir * (r.origin.y / r.dir.y) - DVec3::new(0.25, 0.0, 0.0);
        let q = to_texture.transform_point3(p);
        let near_border = [q.x, q.z].iter().any(|c| (c - c.round()).abs() < 0.02);
        if near_border {
            return None;
        }
        let i = ((q.x + 1e-6).floor() + (q.y + 1e-6).floor() + (q.z + 1e-6).floor()) as i64;
        Some(colors[i.rem_euclid(2) as usize])
    };
    check_both(&s, want, 1e-6, "checker");
}

#[test]
fn an_image_on_a_plane_has_row_zero_at_the_top_and_each_texel_where_nearest_puts_it() {
    let dir = temp_dir("nearest");
    // 3 × 2 texels, each its own colour.
    let texel = |x: u32, y: u32| [40 + 80 * x as u8, 60 + 120 * y as u8, 200 - 30 * x as u8];
    png(&dir.join("t.png"), 3, 2, texel);
    // The view spans [0, 1]² of the plane z = 0 exactly: 2 away, half-height 0.5.
    let fov = 2.0 * 0.25f64.atan().to_degrees();
    let camera =
        format!("[camera]\nposition = [0.5, 0.5, 2.0]\nlook_at = [0.5, 0.5, 0.0]\nfov = {fov:?}\n");
    let body = "[textures.photo]\ntype = \"image\"\nfile = \"t.png\"\nfilter = \"nearest\"\n\
                wrap = \"clamp\"\n[materials.photo]\nambient = 1.0\ndiffuse = 0.0\n\
                color_texture = \"photo\"\n[[objects]]\ntype = \"plane\"\n\
                point = [0.0, 0.0, 0.0]\nnormal = [0.0, 0.0, 1.0]\nmaterial = \"photo\"\n";
    let s = load(&flat((24, 24), &camera, body), &dir);
    let want = |x: u32, y: u32| {
        let (u, v) = ((x as f64 + 0.5) / 24.0, 1.0 - (y as f64 + 0.5) / 24.0);
        let (i, j) = ((u * 3.0).floor() as u32, ((1.0 - v) * 2.0).floor() as u32);
        let t = texel(i, j).map(|c| srgb_to_linear(c as f32 / 255.0) as f64);
        Some(DVec3::from_array(t))
    };
    check_both(&s, want, 1e-6, "nearest");
    // The top-left pixel shows texel (0, 0), the bottom-right texel (2, 1).
    let film = cpu(&s);
    assert_eq!(px(&film, 0, 0), want(0, 0).unwrap());
    assert_eq!(px(&film, 23, 23), want(23, 23).unwrap());
    assert_ne!(px(&film, 0, 0), px(&film, 0, 23));
}

#[test]
fn uv_mapping_interpolates_the_mesh_coordinates_and_obj_vt_is_read() {
    let dir = temp_dir("uv");
    png(&dir.join("t.png"), 8, 8, |x, y| {
        [(x * 30) as u8, (y * 30) as u8, ((x + y) * 10) as u8]
    });
    let camera = common::camera("[0.5, 0.5, 2.0]", "[0.5, 0.5, 0.0]");
    let quad = "positions = [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [1.0, 1.0, 0.0], [0.0, 1.0, 0.0]]\n\
                triangles = [[0, 1, 2], [0, 2, 3]]\n";
    let body = |mapping: &str, uvs: &str| {
        format!(
            "[textures.photo]\ntype = \"image\"\nfile = \"t.png\"\nmapping = \"{mapping}\"\n\
             [materials.photo]\nambient = 1.0\ndiffuse = 0.0\ncolor_texture = \"photo\"\n\
             [meshes.quad]\n{quad}{uvs}[[objects]]\ntype = \"mesh\"\nmesh = \"quad\"\nmaterial = \"photo\"\n"
        )
    };
    // uv = (x, y) at every vertex: the same lookups as the planar mapping, bit for bit.
    let uvs = "uvs = [[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]]\n";
    let by_uv = load(&flat((32, 32), &camera, &body("uv", uvs)), &dir);
    let planar = load(&flat((32, 32), &camera, &body("planar", "")), &dir);
    assert_eq!(cpu(&by_uv).pixels, cpu(&planar).pixels);
    assert_eq!(gpu(&by_uv).pixels, gpu(&planar).pixels);
    // Negative control: coordinates mirrored in u give another image.
    let mirrored = "uvs = [[1.0, 0.0], [0.0, 0.0], [0.0, 1.0], [1.0, 1.0]]\n";
    let other = load(&flat((32, 32), &camera, &body("uv", mirrored)), &dir);
    assert_ne!(cpu(&other).pixels, cpu(&planar).pixels);
    assert_ne!(gpu(&other).pixels, gpu(&planar).pixels);
    // OBJ `vt`: the same quad from a file.
    std::fs::write(
        dir.join("quad.obj"),
        "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nvt 0 0\nvt 1 0\nvt 1 1\nvt 0 1\nf 1/1 2/2 3/3\nf 1/1 3/3 4/4\n",
    )
    .unwrap();
    let obj = body("uv", "").replace(quad, "file = \"quad.obj\"\n");
    let from_obj = load(&flat((32, 32), &camera, &obj), &dir);
    let uv = from_obj.meshes[0].uvs().expect("vt read");
    assert_eq!(uv.len(), 4);
    assert!(uv.contains(&DVec2::new(1.0, 1.0)));
    assert_eq!(cpu(&from_obj).pixels, cpu(&planar).pixels);
}

/// Every mapping, filter and wrap, with a transformed texture on transformed objects: the GPU
/// against the CPU as for every other scene.
fn combination_scene(dir: &Path, mapping: &str, filter: &str, wrap: &str) -> Scene {
    // A uv lookup has no point to move: its uvs reach beyond [0, 1] instead.
    let transform = match mapping {
        "uv" => "",
        _ => "transform = [{ scale = 0.7 }, { rotate_z = 15.0 }]\n",
    };
    let body = format!(
        "[render]\nwidth = 128\nheight = 96\nsamples = 4\nsampler = \"stratified\"\n\
         ambient_light = [0.2, 0.2, 0.2]\n{}\
         [[lights]]\nposition = [2.0, 4.0, 3.0]\nintensity = 0.9\n\
         [textures.photo]\ntype = \"image\"\nfile = \"photo.png\"\nmapping = \"{mapping}\"\n\
         filter = \"{filter}\"\nwrap = \"{wrap}\"\n{transform}\
         [textures.floor]\ntype = \"checker\"\ntransform = [{{ rotate_y = 10.0 }}]\n\
         [materials.photo]\nambient = 1.0\nspecular = 0.3\ncolor_texture = \"photo\"\n\
         [materials.floor]\nambient = 1.0\ncolor = [0.8, 0.8, 0.8]\ncolor_texture = \"floor\"\n\
         [meshes.quad]\npositions = [[-1.0, 0.0, 0.0], [1.0, 0.0, 0.0], [1.0, 1.5, 0.0], [-1.0, 1.5, 0.0]]\n\
         triangles = [[0, 1, 2], [0, 2, 3]]\nuvs = [[-0.5, -0.2], [1.5, -0.2], [1.5, 1.3], [-0.5, 1.3]]\n\
         [[objects]]\ntype = \"plane\"\npoint = [0.0, 0.0, 0.0]\nnormal = [0.0, 1.0, 0.0]\nmaterial = \"floor\"\n\
         [[objects]]\ntype = \"plane\"\npoint = [0.0, 0.0, -3.0]\nnormal = [0.0, 0.0, 1.0]\n\
         [[objects]]\ntype = \"mesh\"\nmesh = \"quad\"\nmaterial = \"photo\"\n\
         transform = [{{ rotate_y = -25.0 }}, {{ translate = [-0.4, 0.0, -0.5] }}]\n",
        common::camera("[0.0, 1.2, 4.0]", "[0.0, 0.6, 0.0]")
    );
    let body = if mapping == "uv" {
        body
    } else {
        // The planar and spherical mappings on a sphere beside the quad, too.
        body + "[[objects]]\ntype = \"sphere\"\ncenter = [0.0, 0.0, 0.0]\nradius = 0.6\nmaterial = \"photo\"\n\
                transform = [{ rotate_x = 30.0 }, { translate = [0.9, 0.6, 0.3] }]\n"
    };
    load(&body, dir)
}

fn photo(dir: &Path) {
    // (The wall hides the floor's horizon, where its cells shrink below a pixel and f32 and
    // f64 alias differently.)
    // Smooth gradients with sharp edges: both filters and every wrap show.
    png(&dir.join("photo.png"), 37, 23, |x, y| {
        let edge = if (x / 6 + y / 5) % 2 == 0 { 60 } else { 0 };
        [
            (x * 6) as u8 + edge,
            (y * 10) as u8,
            255 - (x * 3 + y * 4) as u8,
        ]
    });
}

#[test]
fn the_gpu_filters_every_mapping_filter_and_wrap_as_the_cpu_does() {
    let dir = temp_dir("combinations");
    photo(&dir);
    for mapping in ["planar", "spherical", "uv"] {
        for filter in ["nearest", "bilinear"] {
            for wrap in ["repeat", "clamp"] {
                let s = combination_scene(&dir, mapping, filter, wrap);
                let c = compare(&cpu(&s), &gpu(&s));
                eprintln!("{mapping} {filter} {wrap}: {c}");
                assert_eq!(c.non_finite_test, 0);
                c.check(Tolerance::CROSS_PRECISION)
                    .unwrap_or_else(|e| panic!("{mapping} {filter} {wrap}: {e}"));
            }
        }
    }
}

#[test]
fn negative_control_other_texels_or_another_texture_transform_are_caught() {
    let dir = temp_dir("textures-negative");
    photo(&dir);
    let s = combination_scene(&dir, "planar", "bilinear", "repeat");
    let reference = cpu(&s);
    let mut darker = s.clone();
    for t in &mut darker.images[0].texels {
        *t = t.map(|c| c * 0.85);
    }
    let c = compare(&reference, &gpu(&darker));
    assert!(c.check(Tolerance::CROSS_PRECISION).is_err(), "{c}");
    let mut moved = s.clone();
    let t = moved
        .textures
        .iter_mut()
        .find(|t| t.name == "photo")
        .unwrap();
    t.transform = traco::scene::Transform::new(
        glam::DAffine3::from_translation(DVec3::new(0.1, 0.0, 0.0)) * t.transform.object_to_world(),
    )
    .unwrap();
    let c = compare(&reference, &gpu(&moved));
    assert!(c.check(Tolerance::CROSS_PRECISION).is_err(), "{c}");
}

#[test]
fn scenes_without_textures_compile_no_texture_code() {
    let dir = temp_dir("features");
    photo(&dir);
    let plain = scene::load_file(&common::repo().join("scenes/showcase.toml")).unwrap();
    let f = plain.features();
    assert!(!f.textures && !f.image_textures);
    let k = traco::gpu::kernel::KernelFeatures::of(&f, false, false);
    assert!(!k.textures && !k.image_textures);
    let textured = combination_scene(&dir, "planar", "nearest", "clamp").features();
    assert!(textured.textures && textured.image_textures);
    assert!(textured.to_string().contains("image textures"));
}

#[test]
fn bad_textures_are_one_clear_error_at_their_place() {
    let dir = temp_dir("bad-textures");
    photo(&dir);
    let camera = common::camera("[0.0, 0.0, 5.0]", "[0.0, 0.0, 0.0]");
    let err = |body: &str| {
        try_load(&format!("{camera}{body}"), &dir)
            .map(|_| ())
            .unwrap_err()
            .to_string()
    };
    let e = err("[materials.m]\ncolor_texture = \"nope\"\n");
    assert!(e.contains("t.toml:5:17: unknown texture \"nope\""), "{e}");
    let e = err("[textures.p]\ntype = \"image\"\nfile = \"missing.png\"\n");
    assert!(
        e.contains("t.toml:6:8: cannot read image") && e.contains("missing.png"),
        "{e}"
    );
    std::fs::write(dir.join("broken.png"), b"\x89PNG not really").unwrap();
    let e = err("[textures.p]\ntype = \"image\"\nfile = \"broken.png\"\n");
    assert!(e.contains("t.toml:6:8: cannot read image"), "{e}");
    let e = err("[textures.p]\ntype = \"image\"\n");
    assert!(e.contains("needs `file`"), "{e}");
    let e = err("[textures.p]\ntype = \"image\"\nfile = \"photo.png\"\ncolors = [[1.0, 1.0, 1.0], [0.0, 0.0, 0.0]]\n");
    assert!(
        e.contains("t.toml:7:10: key `colors` does not belong to an image texture"),
        "{e}"
    );
    let e = err("[textures.p]\ntype = \"checker\"\nwrap = \"clamp\"\n");
    assert!(
        e.contains("key `wrap` does not belong to a checker texture"),
        "{e}"
    );
    // A transform moves a lookup point, which a uv-mapped texture does not have; the same
    // transform on a planar one loads (the control).
    let e = err("[textures.p]\ntype = \"image\"\nfile = \"photo.png\"\nmapping = \"uv\"\ntransform = [{ scale = 2.0 }]\n");
    assert!(
        e.contains("t.toml:8:13: key `transform` does not belong to a uv-mapped texture"),
        "{e}"
    );
    // An empty list is still the key: said, not ignored.
    let e = err(
        "[textures.p]\ntype = \"image\"\nfile = \"photo.png\"\nmapping = \"uv\"\ntransform = []\n",
    );
    assert!(
        e.contains("t.toml:8:13: key `transform` does not belong to a uv-mapped texture"),
        "{e}"
    );
    try_load(
        &format!("{camera}[textures.p]\ntype = \"image\"\nfile = \"photo.png\"\nmapping = \"planar\"\ntransform = [{{ scale = 2.0 }}]\n"),
        &dir,
    )
    .unwrap();
    let e = err("[textures.p]\ntype = \"image\"\nfile = \"photo.png\"\nmapping = \"cubic\"\n");
    assert!(
        e.contains("t.toml:7:11") && e.contains("unknown variant"),
        "{e}"
    );
    let e = err("[textures.p]\ntype = \"checker\"\ncolors = [[1.0, -1.0, 1.0], [0.0, 0.0, 0.0]]\n");
    assert!(e.contains("checker colors must be"), "{e}");
    // mapping = "uv" on a shape without texture coordinates.
    let uv = "[textures.p]\ntype = \"image\"\nfile = \"photo.png\"\nmapping = \"uv\"\n\
              [materials.m]\ncolor_texture = \"p\"\n";
    let e = err(&format!("{uv}[[objects]]\ntype = \"sphere\"\ncenter = [0.0, 0.0, 0.0]\nradius = 1.0\nmaterial = \"m\"\n"));
    assert!(
        e.contains("t.toml:10:1") && e.contains("mapping = \"uv\" but is on a sphere"),
        "{e}"
    );
    let e = err(&format!(
        "{uv}[meshes.t]\npositions = [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]]\n\
         triangles = [[0, 1, 2]]\n[[objects]]\ntype = \"mesh\"\nmesh = \"t\"\nmaterial = \"m\"\n"
    ));
    assert!(
        e.contains("mesh \"t\", which has no texture coordinates"),
        "{e}"
    );
    let e = err(
        "[meshes.t]\npositions = [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]]\n\
                 triangles = [[0, 1, 2]]\nuvs = [[0.0, 0.0]]\n",
    );
    assert!(
        e.contains("mesh has 3 positions but 1 uv: one for every position"),
        "{e}"
    );
}

#[test]
fn textures_that_cannot_show_are_warned_about() {
    let dir = temp_dir("unused-textures");
    let s = load(
        &format!(
            "{}[textures.lonely]\ntype = \"checker\"\n[textures.hidden]\ntype = \"checker\"\n\
             [materials.unused]\ncolor_texture = \"hidden\"\n",
            common::camera("[0.0, 0.0, 5.0]", "[0.0, 0.0, 0.0]")
        ),
        &dir,
    );
    // Each at its texture's name, as other warnings are at their place.
    let said = |text: &str, line: usize| {
        s.warnings
            .iter()
            .any(|w| w == text && w.location.is_some_and(|(l, _)| l == line))
    };
    let lines = common::camera("[0.0, 0.0, 5.0]", "[0.0, 0.0, 0.0]")
        .lines()
        .count();
    assert!(said("texture \"lonely\" is on no material", lines + 1));
    assert!(said(
        "texture \"hidden\" is on material \"unused\", which no object wears",
        lines + 3
    ));
    // So is the material itself, at its table, and a mesh no object uses; those an object
    // uses are not (the control).
    assert!(said("material \"unused\" is worn by no object", lines + 5));
    let s = load(
        &format!(
            "{}[materials.worn]
[materials.spare]
[meshes.ico]
icosphere = 1
[meshes.spare]
icosphere = 1
             [[objects]]
type = \"mesh\"
mesh = \"ico\"
material = \"worn\"
{}",
            common::camera("[0.0, 0.0, 5.0]", "[0.0, 0.0, 0.0]"),
            common::light("[1.0, 2.0, 3.0]")
        ),
        &dir,
    );
    let texts: Vec<&str> = s.warnings.iter().map(|w| w.text.as_str()).collect();
    assert_eq!(
        texts,
        [
            "material \"spare\" is worn by no object",
            "mesh \"spare\" is used by no object: it is built all the same"
        ]
    );
    assert_eq!(s.warnings[0].location.map(|l| l.0), Some(lines + 2));
    assert_eq!(s.warnings[1].location.map(|l| l.0), Some(lines + 5));
}

#[test]
fn a_missing_texture_file_exits_2_and_writes_nothing() {
    let dir = temp_dir("texture-cli");
    let scene = dir.join("s.toml");
    std::fs::write(
        &scene,
        format!(
            "{}[textures.p]\ntype = \"image\"\nfile = \"gone.png\"\n",
            common::camera("[0.0, 0.0, 5.0]", "[0.0, 0.0, 0.0]")
        ),
    )
    .unwrap();
    let out = dir.join("out.png");
    let o = traco(&[
        "render",
        scene.to_str().unwrap(),
        "-o",
        out.to_str().unwrap(),
        "--quiet",
    ]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    let e = stderr(&o);
    assert_eq!(e.lines().count(), 1, "{e}");
    assert!(e.contains("s.toml:6:8: cannot read image"), "{e}");
    assert!(!out.exists());
}

#[test]
fn an_image_beyond_the_gpu_limits_is_refused_before_rendering() {
    let dir = temp_dir("texture-limits");
    photo(&dir);
    let s = combination_scene(&dir, "planar", "nearest", "repeat");
    // Parts of at most 512 bytes: 37 × 23 texels of 16 bytes need 27 of them, beyond 15.
    let options = traco::RenderOptions {
        part_limit: Some(512),
        ..Default::default()
    };
    let Err(e) = traco::gpu::render(&s, &options, &|_| {}) else {
        panic!("rendered beyond the limits");
    };
    assert!(e
        .downcast_ref::<traco::gpu::binding::BeyondAdapter>()
        .is_some());
    assert!(
        e.to_string()
            == "the texture texels would take 13.3 KiB: more than 15 storage buffers of 512 bytes",
        "{e}"
    );
}

#[test]
fn a_texture_transform_beyond_f32_is_refused_by_the_gpu_path_only() {
    let dir = temp_dir("texture-f32");
    let s = load(
        &format!(
            "{}[textures.c]\ntype = \"checker\"\ntransform = [{{ scale = 1e-20 }}]\n\
             [materials.m]\ncolor_texture = \"c\"\nambient = 1.0\n\
             [[objects]]\ntype = \"sphere\"\ncenter = [0.0, 0.0, 0.0]\nradius = 1.0\nmaterial = \"m\"\n",
            common::camera("[0.0, 0.0, 5.0]", "[0.0, 0.0, 0.0]")
        ),
        &dir,
    );
    assert_eq!(cpu(&s).non_finite_count(), 0);
    let Err(e) = traco::gpu::render(&s, &Default::default(), &|_| {}) else {
        panic!("the GPU rendered a texture it cannot hold");
    };
    assert!(e
        .downcast_ref::<traco::gpu::binding::BeyondAdapter>()
        .is_some());
    assert!(
        e.to_string()
            .starts_with("a texture's transform has a value beyond"),
        "{e}"
    );
}

/// Drawn byte edits of a PNG and an EXR texture (most in their headers, where the sizes and
/// channel lists are): each scene loads, or is refused in one line at the texture's `file`;
/// no decoder panics or allocates what a header claims without bound.
#[test]
fn mutated_texture_images_load_or_are_refused_in_one_line() {
    const CASES: u64 = 300;
    let dir = temp_dir("mutated-textures");
    let mut film = Film::new(64, 48);
    for (i, p) in film.pixels.iter_mut().enumerate() {
        *p = [(i % 7) as f32 / 7.0, (i % 5) as f32 / 5.0, 0.5];
    }
    let camera = common::camera("[0.0, 0.0, 5.0]", "[0.0, 0.0, 0.0]");
    for ext in ["png", "exr"] {
        let original = dir.join(format!("original.{ext}"));
        film.write(&original).unwrap();
        let original = std::fs::read(&original).unwrap();
        // Cases whose image decodes (those that load and those refused for their texels), and
        // refusals past the format's signature.
        let (mut decoded, mut refused, mut past_signature) = (0, 0, 0);
        for case in 0..CASES {
            let mut rng = traco::rng::SplitMix64(case);
            let mut bytes = original.clone();
            for _ in 0..1 + rng.below(3) {
                let within = if rng.chance(0.5) { 400 } else { bytes.len() };
                let at = rng.below(within.min(bytes.len()) - 4);
                match rng.below(4) {
                    0 => bytes[at] = rng.next_u64() as u8,
                    1 => {
                        let word = [0u32, 1, u32::MAX, 1 << 31, 1 << 16, 1 << 24][rng.below(6)];
                        bytes[at..at + 4].copy_from_slice(&word.to_le_bytes());
                    }
                    2 => drop(bytes.drain(at..at + 1 + rng.below(4))),
                    _ => bytes.insert(at, rng.next_u64() as u8),
                }
            }
            let file = format!("case-{case}.{ext}");
            std::fs::write(dir.join(&file), &bytes).unwrap();
            let text = format!(
                "{camera}[textures.t]\ntype = \"image\"\nfile = \"{file}\"\n\
                 [materials.m]\ncolor_texture = \"t\"\n\
                 [[objects]]\ntype = \"sphere\"\ncenter = [0.0, 0.0, 0.0]\nradius = 1.0\nmaterial = \"m\"\n"
            );
            // A panic is the case's: its number names a case that fails everywhere.
            let loaded = std::panic::catch_unwind(|| try_load(&text, &dir));
            match loaded.unwrap_or_else(|_| panic!("{file}: the loader panicked")) {
                Ok(_) => decoded += 1,
                Err(e) => {
                    let said = e.to_string();
                    assert!(
                        said.contains("t.toml:6:8: ") && said.lines().count() == 1,
                        "{file}: {said}"
                    );
                    refused += 1;
                    decoded += said.contains("has a texel that is") as u64;
                    past_signature += !said.contains("format could not be determined") as u64;
                }
            }
        }
        eprintln!(
            "{ext}: {decoded} decoded, {refused} refused, {past_signature} past the signature"
        );
        // Edits that broke nothing would prove nothing, and so would edits that all stopped at
        // the format's signature. A PNG's edits break its deflate stream or its rows' filters,
        // so that none decodes; an EXR's also reach its texels (38 of the 300 cases).
        assert!(refused >= CASES / 10, "{ext}: {refused} refused");
        assert!(
            past_signature >= CASES / 10,
            "{ext}: {past_signature} past the signature"
        );
        if ext == "exr" {
            assert!(decoded >= CASES / 50, "{ext}: {decoded} decoded");
        }
    }
}
