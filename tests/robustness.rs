//! Numerical stability: the showcase moved to other scales and far from the origin must render
//! as the original.

mod common;
use common::sphere;
use glam::{DAffine3, DVec3};
use traco::compare::{compare, speckles, Tolerance};
use traco::film::Film;
use traco::scene::{Falloff, Scene, Transform};

/// The scene with every position mapped by x ↦ s·x + t; inverse-square lights are brightened by s²
/// so that the image stays the same.
fn moved(scene: &Scene, s: f64, t: DVec3) -> Scene {
    let w = DAffine3::from_translation(t) * DAffine3::from_scale(DVec3::splat(s));
    let mut out = transformed(scene, w);
    for l in &mut out.lights {
        if l.falloff == Falloff::InverseSquare {
            l.emission *= s * s;
        }
    }
    out
}

/// The scene with every shape, the camera and the lights mapped by `w`.
fn transformed(scene: &Scene, w: DAffine3) -> Scene {
    let mut out = scene.clone();
    for inst in &mut out.instances {
        inst.transform = Transform::new(w * inst.transform.object_to_world()).expect("invertible");
    }
    out.camera.position = w.transform_point3(out.camera.position);
    out.camera.look_at = w.transform_point3(out.camera.look_at);
    out.camera.up = w.transform_vector3(out.camera.up);
    for l in &mut out.lights {
        l.position = w.transform_point3(l.position);
    }
    out.build_tlas();
    out
}

/// Scale s and translation t of the showcase.
const CASES: [(f64, DVec3); 6] = [
    (1e-4, DVec3::ZERO),
    (1e-2, DVec3::ZERO),
    (1e2, DVec3::ZERO),
    (1e4, DVec3::ZERO),
    (1.0, DVec3::splat(1e3)),
    (1.0, DVec3::splat(1e5)),
];

/// Whole scenes far smaller than the CPU path's absolute step near the origin (2⁻⁴⁵), which
/// its offsets take at the scene's own scale.
const TINY: [(f64, DVec3); 3] = [
    (1e-13, DVec3::ZERO),
    (1e-20, DVec3::ZERO),
    (1e-100, DVec3::ZERO),
];

#[test]
fn the_cpu_path_is_invariant_under_scale_and_translation() {
    let original = common::load_small(&common::repo().join("scenes/showcase.toml"), 120);
    let reference = common::cpu(&original);
    for (s, t) in CASES.into_iter().chain(TINY) {
        let c = compare(&reference, &common::cpu(&moved(&original, s, t)));
        eprintln!("cpu scale {s:e} translate {:e}: {c}", t.x);
        assert!(c.share_within() >= 0.995, "scale {s:e}, translate {t}: {c}");
        assert_eq!(c.non_finite_test, 0);
    }
    // The control: the scene moved by half a unit and its lights with it, the
    // camera left where it was, is another picture, which the same bar refuses (so `moved`
    // moves, and the bar sees it).
    let mut control = moved(&original, 1.0, DVec3::new(0.5, 0.0, 0.0));
    control.camera = original.camera.clone();
    let c = compare(&reference, &common::cpu(&control));
    assert!(c.share_within() < 0.995, "{c}");
}

/// A red sphere on a slab and its light, every length times `s`, the sphere's centre `away` from
/// the origin in its own space and moved back by its transform.
fn sphere_on_slab(s: f64, away: f64) -> Scene {
    let v = |x: f64, y: f64, z: f64| format!("[{:?}, {:?}, {:?}]", x * s, y * s, z * s);
    let text = format!(
        "[render]\nwidth = 64\nheight = 36\nsamples = 1\nmax_depth = 2\nambient_light = [1.0, 1.0, 1.0]\n\
         [camera]\nposition = {}\nlook_at = [0.0, 0.0, 0.0]\nfov = 50.0\n\
         [materials.red]\ncolor = [0.85, 0.12, 0.1]\nambient = 0.1\ndiffuse = 0.8\nspecular = 0.5\nshininess = 40\nreflection = 0.2\n\
         [materials.floor]\ncolor = [0.7, 0.7, 0.7]\nambient = 0.1\ndiffuse = 0.8\n\
         [[lights]]\nposition = {}\nintensity = 1.0\nfalloff = \"none\"\n\
         [[objects]]\ntype = \"sphere\"\ncenter = [{away:?}, 0.0, 0.0]\nradius = {:?}\nmaterial = \"red\"\n\
         transform = [{{ translate = [{:?}, 0.0, 0.0] }}]\n\
         [[objects]]\ntype = \"box\"\nmin = {}\nmax = {}\nmaterial = \"floor\"\n",
        v(0.0, 1.5, 6.0),
        v(3.0, 5.0, 4.0),
        s,
        -away,
        v(-4.0, -2.0, -4.0),
        v(4.0, -1.0, 4.0),
    );
    traco::scene::load_str(
        &text,
        std::path::Path::new("t.toml"),
        std::path::Path::new("."),
    )
    .unwrap_or_else(|e| panic!("{e}"))
}

/// A scene 1e-9 across whose sphere lies 1 from the origin in its own space: its points err by
/// f64's rounding at 1, which a step scaled to the scene's size (2⁻⁷⁵) would not cover. It
/// keeps the unscaled step and renders as at unit size; so does the same scene near the origin,
/// and 1e-4 away from it, with the scaled one.
#[test]
fn a_tiny_scene_keeps_the_step_its_largest_numbers_need() {
    let reference = common::cpu(&sphere_on_slab(1.0, 0.0));
    for (s, away) in [(1e-9, 1.0), (1e-7, 1.0), (1e-9, 0.0), (1e-13, 0.0)] {
        let c = compare(&reference, &common::cpu(&sphere_on_slab(s, away)));
        eprintln!("scale {s:e}, centre {away} away: {c}");
        assert_eq!(c.max_steps, 0, "scale {s:e}, centre {away} away: {c}");
    }
    // The scene 1e-13 across moved 1e-4 from the origin: its numbers reach 1e-4, its step is
    // scaled to that, far below the unscaled 2⁻⁴⁵ that would cover a fifth of it.
    let off = moved(&sphere_on_slab(1e-13, 0.0), 1.0, DVec3::splat(1e-4));
    let c = compare(&reference, &common::cpu(&off));
    eprintln!("scale 1e-13 at 1e-4: {c}");
    assert_eq!(c.max_steps, 0, "{c}");
}

/// The GPU path on scenes whose shapes are tiny in their own numbers (a sphere of radius 1e-13
/// written as such, not a unit sphere under a scale): their object spaces are folded to size 1,
/// or the kernel's f32 squares there underflow.
#[test]
fn the_gpu_path_renders_shapes_tiny_in_their_own_numbers() {
    let reference = common::cpu(&sphere_on_slab(1.0, 0.0));
    for s in [1e-13, 1e-20] {
        let c = compare(&reference, &common::gpu(&sphere_on_slab(s, 0.0)));
        eprintln!("gpu, every number times {s:e}: {c}");
        assert!(c.share_within() >= 0.995, "{s:e}: {c}");
    }
}

/// The same cases, and the tiny scenes, on the GPU. It works in f32 in a view frame (camera at the origin, the scene
/// scaled by a power of two to a size near 1), so neither translation nor scale costs precision.
#[test]
fn the_gpu_path_is_invariant_under_scale_and_translation() {
    let original = common::load_small(&common::repo().join("scenes/showcase.toml"), 120);
    let reference = common::cpu(&original);
    for (s, t) in CASES.into_iter().chain(TINY) {
        let c = compare(&reference, &common::gpu(&moved(&original, s, t)));
        eprintln!("gpu scale {s:e} translate {:e}: {c}", t.x);
        assert_eq!(c.non_finite_test, 0, "scale {s:e}, translate {t}");
        assert!(c.share_within() >= 0.995, "scale {s:e}, translate {t}: {c}");
    }
}

/// Pixels of `test` darker than `reference` by more than 10 % and by more than 1/255 in a channel.
fn darker_pixels(reference: &Film, test: &Film) -> usize {
    reference
        .pixels
        .iter()
        .zip(&test.pixels)
        .filter(|(r, t)| (0..3).any(|c| r[c] - t[c] > (0.1 * r[c]).max(1.0 / 255.0)))
        .count()
}

fn unshadowed(scene: &Scene) -> Scene {
    let mut s = scene.clone();
    s.render.shadows = false;
    s
}

fn grazing(name: &str) -> Scene {
    let path = format!("scenes/stress/grazing-{name}.toml");
    common::load_small(&common::repo().join(path), 160)
}

/// Each grazing scene holds one convex shape, which cannot shadow itself where it faces a light:
/// rendered with shadow rays it must match the render without them. A darker pixel is acne.
#[test]
fn grazing_lights_cause_no_acne_on_either_path() {
    for name in ["plane", "sphere", "box", "mesh"] {
        let scene = grazing(name);
        let reference = common::cpu(&unshadowed(&scene));
        let cpu = darker_pixels(&reference, &common::cpu(&scene));
        let gpu = common::gpu(&scene);
        let gpu_own = darker_pixels(&common::gpu(&unshadowed(&scene)), &gpu);
        let gpu_vs_f64 = darker_pixels(&reference, &gpu);
        eprintln!(
            "acne {name}: cpu {cpu} px, gpu {gpu_own} px (against the f64 reference {gpu_vs_f64} px) of {}",
            reference.pixels.len()
        );
        assert_eq!(cpu, 0, "{name}: acne on the CPU path");
        assert_eq!(gpu_own, 0, "{name}: acne on the GPU path");
    }
}

/// The grazing scenes turned, stretched and moved whole (each shape stays convex, so none may
/// shadow itself where it faces a light) keep no acne on either path: the GPU's offsets of
/// `OFFSET_INT_SCALE` f32 ULPs hold with normals off the axes and under scales of the shape that
/// differ by axis. Moved far or scaled, the CPU's coordinates are large or small (the GPU's view
/// frame takes them back near the camera and size 1); so a plane tilted 0.57° off an axis is
/// also seen 1e5 away along its tilt, where the view frame's coordinates are large too, with a
/// light 6e-5 rad above it there. (The grazing scenes use no inverse-square falloff, so that
/// `transformed` changes no light's intensity.)
#[test]
fn grazing_scenes_turned_stretched_and_moved_keep_no_acne() {
    let turn = DAffine3::from_axis_angle(DVec3::new(1.0, 2.0, 3.0).normalize(), 0.65);
    let stretch = DAffine3::from_scale(DVec3::new(3.0, 0.5, 1.0));
    let motions = [
        ("turned", turn),
        ("turned and stretched", turn * stretch),
        ("stretched and turned", stretch * turn),
        (
            "turned, 1e4 away",
            DAffine3::from_translation(DVec3::new(1e4, -3e3, 5e3)) * turn,
        ),
        (
            "turned, 1e3 times the size",
            DAffine3::from_scale(DVec3::splat(1e3)) * turn,
        ),
        (
            "turned, 1e-3 times the size",
            DAffine3::from_scale(DVec3::splat(1e-3)) * turn,
        ),
    ];
    let far = |shadows: bool| {
        common::scene(&format!(
            "[render]\nwidth = 160\nheight = 120\nshadows = {shadows}\n{}fov = 0.2\n{}\
             [[objects]]\ntype = \"plane\"\npoint = [0.0, -1.0, 0.0]\nnormal = [0.01, 1.0, 0.0]\n\
             [[lights]]\nposition = [200000.0, -1995.0, 300.0]\nintensity = 8000.0\n",
            common::camera("[0.0, 0.0, 0.0]", "[100000.0, -1001.0, 0.0]"),
            common::sphere("[0.0, 5.0, 0.0]", "0.5")
        ))
    };
    let lit = common::gpu(&far(false));
    assert!(lit.pixels.iter().filter(|p| p[0] > 0.2).count() > 5000);
    assert_eq!(
        darker_pixels(&lit, &common::gpu(&far(true))),
        0,
        "the far plane"
    );
    assert_eq!(
        darker_pixels(&common::cpu(&far(false)), &common::cpu(&far(true))),
        0,
        "the far plane on the CPU path"
    );
    // A plane stretched by 16.7, 1840 and 43.7 between two turns, three lights of one channel
    // each: where the frame followed the projection's rounding alone, the transform's products
    // (larger than the world coordinates they make) let 84 pixels of acne through on the GPU.
    let stretched = |shadows: bool| {
        common::scene(&format!(
            "[render]\nwidth = 160\nheight = 120\nsampler = \"grid\"\nshadows = {shadows}\n\
             [camera]\nposition = [1048.4845620729145, -588.5640530964478, 475.2164369284811]\n\
             look_at = [1045.9873896463903, -598.6547481207392, 469.18128185587955]\n\
             up = [-0.8266949517438358, 0.349775013221717, 0.4407186141825698]\n\
             fov = 32.50332650335473\n[[objects]]\ntype = \"plane\"\npoint = [0.0, 0.0, 0.0]\n\
             normal = [0.0, 1.0, 0.0]\ntransform = [ {{ rotate = {{ axis = [-0.2904355942118976, \
             -0.4322138713953088, 0.853720290837849], degrees = -141.13630788644826 }} }}, \
             {{ scale = [16.699530460866075, 1839.7243632894556, 43.728369770188856] }}, \
             {{ rotate = {{ axis = [0.32307855946156155, 0.14104420573658705, -0.9358027444095136], \
             degrees = -63.40646673764712 }} }} ]\n\
             [[lights]]\nposition = [-6698.819261725833, 4319.081159763975, -1910.1883044886763]\n\
             color = [1.0, 0.0, 0.0]\nintensity = 5728.781394644138\n\
             [[lights]]\nposition = [26021.00161503095, -4309.109428552149, 44168.57688485292]\n\
             color = [0.0, 1.0, 0.0]\nintensity = 53703.4080005172\n\
             [[lights]]\nposition = [863.3340333884156, -1555.691284189953, -2912.6265325864115]\n\
             color = [0.0, 0.0, 1.0]\nintensity = 48205.879650185605\n"
        ))
    };
    let lit = common::gpu(&stretched(false));
    assert!(
        lit.pixels
            .iter()
            .filter(|p| p[0] + p[1] + p[2] > 0.2)
            .count()
            > 5000
    );
    assert_eq!(
        darker_pixels(&lit, &common::gpu(&stretched(true))),
        0,
        "the stretched plane"
    );
    for name in ["plane", "sphere", "box", "mesh"] {
        for (what, w) in motions {
            let scene = transformed(&grazing(name), w);
            let cpu = darker_pixels(&common::cpu(&unshadowed(&scene)), &common::cpu(&scene));
            let gpu = common::gpu(&scene);
            let gpu_own = darker_pixels(&common::gpu(&unshadowed(&scene)), &gpu);
            eprintln!("acne {name} {what}: cpu {cpu} px, gpu {gpu_own} px");
            assert_eq!(cpu, 0, "{name} {what}: acne on the CPU path");
            assert_eq!(gpu_own, 0, "{name} {what}: acne on the GPU path");
        }
    }
}

/// A sphere written with its `center` 1.4e4 from the origin and a radius of 4.7e-4, no transform,
/// lit at a grazing angle: the GPU path moves such a centre into the instance's transform at
/// packing, since in f32 it would round by more than the radius's offset frame covers (2,615 of
/// 19,200 pixels of acne, and 79.7 % of pixels within 1/255 of the CPU path's, before).
#[test]
fn a_sphere_far_from_its_own_origin_keeps_no_acne_on_the_gpu_path() {
    let far = |shadows: bool| {
        common::scene(&format!(
            "[render]\nwidth = 160\nheight = 120\nsampler = \"grid\"\nshadows = {shadows}\n\
             [camera]\nposition = [13590.200753876474, -1500.9939790819496, -910.2837425032088]\n\
             look_at = [13590.199752158816, -1500.994037022233, -910.284456427623]\n\
             up = [0.9107323194587654, 0.15230488929797967, 0.3838878260497293]\nfov = 50.0\n\
             [[objects]]\ntype = \"sphere\"\n\
             center = [13590.199752158816, -1500.994037022233, -910.284456427623]\n\
             radius = 0.000469700714216162\n\
             [[lights]]\nposition = [13590.211570277032, -1500.9500786897406, -910.2875099182613]\n\
             color = [1.0, 0.0, 0.0]\nintensity = 64190.09356660057\n"
        ))
    };
    let lit = common::gpu(&far(false));
    assert!(lit.pixels.iter().filter(|p| p[0] > 0.2).count() > 2000);
    assert_eq!(darker_pixels(&lit, &common::gpu(&far(true))), 0);
    let c = compare(&common::cpu(&far(true)), &common::gpu(&far(true)));
    assert!(c.share_within() >= 0.999, "{c}");
}

/// Objects of size 6e-3 and 0.8 placed 3e4 from the world's origin, seen and lit from close by
/// (scenes the random sweep of docs/ROBUSTNESS.md drew): the CPU path carries a ray into object
/// space as M⁻¹(o − T), exact where o lies near T; as M⁻¹o + t its two terms of 5e7 rounded by
/// their ULPs in every turned object axis, beyond what a step of the point's own world ULPs
/// covers where the normal lies across the large coordinate (467 and 1,107 of 19,200 pixels of
/// acne, in bands, before). And a sphere of radius 4e-4 at y = -8.3e4 (`traco-harness acne`, seed
/// 11): where the normal's y was below 1/256, y moved by no ULP though its rounding erred along
/// the normal by more than x's and z's steps (1 pixel with M⁻¹(o − T) alone, 259 before it).
#[test]
fn small_objects_far_from_the_origin_keep_no_acne_on_either_path() {
    let sphere =
        "[camera]\nposition = [0.06947157676892791, -30181.73905016016, 7.034930618771266]\n\
         look_at = [0.06420236223992598, -30181.737029481937, 7.047454957851061]\n\
         up = [-0.36609082928890935, 0.8262972365866361, -0.42803081842298146]\n\
         fov = 12.933922914914337\n[[objects]]\ntype = \"sphere\"\n\
         center = [-1.2874743027165367, -0.5392206382808973, -1.2479961267439585]\n\
         radius = 9.81347573806398\ntransform = [ { rotate = { axis = [-0.817026292715696, \
         -0.3985221326636272, -0.41671110710956577], degrees = -35.8480369647113 } }, \
         { scale = [0.0006056015421602264, 0.0006056015421602264, 0.0006056015421602264] }, \
         { rotate = { axis = [0.2967614377751935, 0.8744053717292788, -0.3838592123950938], \
         degrees = -145.42892827136714 } }, \
         { translate = [0.06101909213545944, -30181.735948082223, 7.05270070454608] } ]\n\
         [[lights]]\nposition = [0.15865586968589893, -30181.580754728802, 7.063104604813169]\n\
         color = [1.0, 0.0, 0.0]\nintensity = 3247.2618111401616\n";
    let mesh =
        "[camera]\nposition = [-30392.772962476352, -2.831462921615966, -2.0276065439167215]\n\
         look_at = [-30392.91344484847, -2.9541856753702405, -1.7421504890257085]\n\
         up = [0.7812198205308446, -0.4074632156896496, -0.4729369089737076]\n\
         fov = 34.88084569477458\n[meshes.ico]\nicosphere = 3\n[[objects]]\ntype = \"mesh\"\n\
         mesh = \"ico\"\ntransform = [ { rotate = { axis = [0.050968974473735454, \
         -0.9914383346277867, 0.12021727110351697], degrees = 61.62172366083314 } }, \
         { scale = [0.7619673294031223, 0.7619673294031223, 0.7619673294031223] }, \
         { rotate = { axis = [0.6113376990797649, -0.3653700363823778, 0.7019764627092555], \
         degrees = -164.821841736529 } }, \
         { translate = [-30392.98547204054, -2.961778008829535, -0.9836330856966943] } ]\n\
         [[lights]]\nposition = [-30377.740785293452, -2.084817179000054, -0.2954052322503604]\n\
         color = [1.0, 0.0, 0.0]\nintensity = 254310.03150986676\n\
         [[lights]]\nposition = [-30405.165043259356, 17.57311797877339, -13.150166205592754]\n\
         color = [0.0, 1.0, 0.0]\nintensity = 34265.229970124405\n\
         [[lights]]\nposition = [-30387.087685974908, -2.9229348984822185, -1.1993436987859587]\n\
         color = [0.0, 0.0, 1.0]\nintensity = 2311.951643374476\n";
    let stretched = "[camera]\n\
         position = [-0.05507998574079135, -83480.11052782193, 1.6655580167493877]\n\
         look_at = [-0.055483946145094616, -83480.1105277854, 1.665601224067877]\n\
         up = [0.7908640935763004, 0.3418890288701256, 0.5075882952058483]\n\
         fov = 46.31548760913546\n\
         [[objects]]\n\
         type = \"sphere\"\n\
         center = [0.0, 0.0, 0.0]\n\
         radius = 1.0\n\
         transform = [ { rotate = { axis = [0.1919515392768674, 0.3119243897223907, \
         0.9305147938993528], degrees = -114.81106179963672 } }, { scale = \
         [0.00039124397556266217, 0.00044569054207961465, 0.00044632949136578327] }, \
         { rotate = { axis = [0.8804079777439933, 0.3871746985101821, 0.2738202796694973], \
         degrees = 67.29078483609925 } }, \
         { translate = [-0.05578802596590476, -83480.11045331386, 1.6658776051537858] } ]\n\
         [[lights]]\n\
         position = [-0.05949313579201784, -83480.1120998071, 1.6606049416237711]\n\
         color = [1.0, 0.0, 0.0]\n\
         intensity = 15608.838828216098\n\
         [[lights]]\n\
         position = [-0.0557023202249096, -83480.10992350533, 1.6652489841364684]\n\
         color = [0.0, 1.0, 0.0]\n\
         intensity = 11491.199824214935\n";
    for (name, body) in [
        ("sphere", sphere),
        ("mesh", mesh),
        ("stretched sphere", stretched),
    ] {
        assert_no_acne_on_either_path(name, body, 5000);
    }
}

/// A one-shape scene (160×120, grid) from `body`, its camera, object and lights: rendered with
/// shadow rays, no pixel on either path is darker than without them, and more than `lit` are lit.
fn assert_no_acne_on_either_path(name: &str, body: &str, lit: usize) {
    let scene = common::scene(&format!(
        "[render]\nwidth = 160\nheight = 120\nsampler = \"grid\"\n{body}"
    ));
    let reference = common::cpu(&unshadowed(&scene));
    let bright = |p: &&[f32; 3]| p[0] + p[1] + p[2] > 0.2;
    let count = reference.pixels.iter().filter(bright).count();
    assert!(count > lit, "{name}: {count} lit pixels");
    let cpu = darker_pixels(&reference, &common::cpu(&scene));
    let gpu = darker_pixels(&common::gpu(&unshadowed(&scene)), &common::gpu(&scene));
    eprintln!("acne {name}: cpu {cpu} px, gpu {gpu} px");
    assert_eq!(cpu, 0, "{name}: acne on the CPU path");
    assert_eq!(gpu, 0, "{name}: acne on the GPU path");
}

/// Scenes whose transform's products dwarf the point they make (`traco-harness acne`, seeds 1323
/// and 5946): a box stretched to 881 × 162,524 × 2,630 whose face is seen from 500 while its
/// origin lies 2.5e5 from the camera, and a sphere stretched 500 to 1. In the GPU's view frame
/// the point is M p + t with terms near 1.8e5 summing to 500 (or products 500 times the point),
/// so f32 rounds it by their ULPs; such a coordinate now steps by them (`offset_from_terms`):
/// 765 and 62 of 19,200 pixels of acne on the GPU path before.
#[test]
fn points_made_of_far_larger_terms_keep_no_acne_on_either_path() {
    let stretched_box = "[camera]\n\
         position = [-184341.76980576484, 174403.2702933908, -67539.09739384447]\n\
         look_at = [-184560.42350006252, 174803.7088243673, -67865.3965526502]\n\
         up = [0.20294545700828684, 0.5522060462162478, 0.8086294726275544]\n\
         fov = 40.40868601069871\n\
         [[objects]]\n\
         type = \"box\"\n\
         min = [-0.2132317473229292, -0.6740256773763769, -0.6816647265548144]\n\
         max = [-0.09117958176899553, 1.7309110901016507, 1.0213798348411156]\n\
         transform = [ { rotate = { axis = [0.05060743743268668, 0.6699980725346252, \
         -0.7406358552462767], degrees = -11.812338916722922 } }, { scale = [881.1610868923003, \
         162524.13631764366, 2629.722536446231] }, { rotate = { axis = [-0.5148071279507078, \
         0.6843920528709797, 0.516314961024944], degrees = 66.8664619384931 } }, \
         { translate = [-4718.397250518529, 0.9794981796076271, -18.06390483204773] } ]\n\
         [[lights]]\n\
         position = [-548842.3755080209, -444294.77415534493, -578861.1285344628]\n\
         color = [1.0, 0.0, 0.0]\n\
         intensity = 70049.43446464479\n\
         [[lights]]\n\
         position = [2796940.021847228, -3956377.2944200695, 591348.1177864908]\n\
         color = [0.0, 1.0, 0.0]\n\
         intensity = 91873.33866600526\n\
        ";
    let stretched_sphere = "[camera]\n\
         position = [-42.82126547692487, 4.30283589106281, -122.48019134754395]\n\
         look_at = [-42.82126617149559, 4.302844805082721, -122.4801981630021]\n\
         up = [-0.36937491451228266, -0.8632162417868425, 0.34412191508888684]\n\
         fov = 12.130707618442816\n\
         [[objects]]\n\
         type = \"sphere\"\n\
         center = [0.578411156549155, 0.7831543529735319, -0.9138700804270354]\n\
         radius = 1.0\n\
         transform = [ { rotate = { axis = [0.6700653665836672, 0.1557313023061043, \
         -0.7257824508674346], degrees = 29.016085703776042 } }, \
         { scale = [0.007790074972699564, 0.0008447699851249519, 1.5310378749107622e-5] }, \
         { rotate = { axis = [0.7850280177265055, -0.6094442121664178, 0.11094486757506007], \
         degrees = -86.0694643215757 } }, { translate = [-42.82798718412219, 4.308678612590895, \
         -122.47460785479508] } ]\n\
         [[lights]]\n\
         position = [-42.80813660943489, 4.287850562724455, -122.44255571762864]\n\
         color = [1.0, 0.0, 0.0]\n\
         intensity = 33581.75844664357\n\
         [[lights]]\n\
         position = [-42.856659882606166, 4.357807595339557, -122.78381409884474]\n\
         color = [0.0, 1.0, 0.0]\n\
         intensity = 22912.118685793197\n\
         [[lights]]\n\
         position = [-42.969934711148966, 4.456942720839919, -122.71951206385678]\n\
         color = [0.0, 0.0, 1.0]\n\
         intensity = 27669.234249964822\n\
        ";
    for (name, body) in [("box", stretched_box), ("sphere", stretched_sphere)] {
        assert_no_acne_on_either_path(name, body, 2000);
    }
}

#[test]
fn the_acne_count_sees_a_real_shadow() {
    let mut scene = grazing("sphere");
    let reference = common::cpu(&unshadowed(&scene));
    assert_eq!(darker_pixels(&reference, &common::cpu(&scene)), 0);
    // A second sphere between the first and one of its lights.
    let mut blocker = scene.instances[0];
    blocker.transform = Transform::new(DAffine3::from_scale_rotation_translation(
        DVec3::splat(0.5),
        glam::DQuat::IDENTITY,
        DVec3::new(3.0, 0.0, 0.0),
    ))
    .unwrap();
    scene.instances.push(blocker);
    scene.build_tlas();
    let reference = common::cpu(&unshadowed(&scene));
    assert!(darker_pixels(&reference, &common::cpu(&scene)) > 100);
}

fn bits(film: &Film) -> Vec<[u32; 3]> {
    film.pixels.iter().map(|p| p.map(f32::to_bits)).collect()
}

/// Every hard configuration renders with no non-finite pixel and no speckle, to the same bits on
/// every run (and whatever the CPU thread count), and the two paths agree. 4 stratified samples
/// per pixel, so that a lone sample on a silhouette's corner does not look like a speckle. A
/// scene with a looser bar than the cross-precision one has its negative control: its lights
/// dimmed fail that bar.
#[test]
fn hard_configurations_are_finite_speckle_free_repeatable_and_agree() {
    let mut failures = Vec::new();
    for (name, tolerance) in common::HARD {
        let path = common::repo().join(format!("scenes/stress/{name}.toml"));
        let mut scene = common::load_small(&path, 160);
        scene.render.samples = 4;
        scene.render.sampler = traco::scene::SamplerKind::Stratified;
        let cpu = common::cpu_threads(&scene, Some(2));
        assert_eq!(
            bits(&cpu),
            bits(&common::cpu_threads(&scene, Some(1))),
            "{name}: cpu runs differ"
        );
        let gpu = common::gpu(&scene);
        assert_eq!(
            bits(&gpu),
            bits(&common::gpu(&scene)),
            "{name}: gpu runs differ"
        );
        let c = compare(&cpu, &gpu);
        let (sc, sg) = (speckles(&cpu), speckles(&gpu));
        eprintln!("hard {name}: speckles cpu {sc:?} gpu {sg:?}; {c}");
        assert_eq!(cpu.non_finite_count() + gpu.non_finite_count(), 0, "{name}");
        if !(sc.is_empty() && sg.is_empty()) {
            failures.push(format!("{name}: speckles cpu {sc:?} gpu {sg:?}"));
        }
        if let Err(e) = c.check(tolerance) {
            failures.push(format!("{name}: {e}"));
        }
        // A scene's own looser bar still tells another picture apart: its lights dimmed to 0.7.
        if tolerance != traco::compare::Tolerance::CROSS_PRECISION {
            let mut dimmed = scene.clone();
            for l in &mut dimmed.lights {
                l.emission *= 0.7;
            }
            let c = compare(&cpu, &common::gpu(&dimmed));
            if c.check(tolerance).is_ok() {
                failures.push(format!("{name}: dimmed lights passed its bar: {c}"));
            }
        }
    }
    assert!(failures.is_empty(), "{failures:#?}");
}

/// max_depth over its whole range, with pruning (the default) and without it where the ray tree
/// stays small: finite, the same on both paths, and converged (depth 63 looks like depth 64).
#[test]
fn every_max_depth_from_0_to_64_renders_alike_on_both_paths() {
    let path = common::repo().join("scenes/stress/mirrors.toml");
    let base = common::load_small(&path, 160);
    let mut previous: Option<Film> = None;
    for depth in [0, 1, 2, 3, 5, 8, 12, 16, 24, 32, 48, 63, 64] {
        for min_weight in [base.render.min_weight, 0.0] {
            if min_weight == 0.0 && depth > 8 {
                continue; // unpruned, the tree doubles with every level
            }
            let mut scene = base.clone();
            scene.render.max_depth = depth;
            scene.render.min_weight = min_weight;
            let cpu = common::cpu(&scene);
            let c = compare(&cpu, &common::gpu(&scene));
            eprintln!("depth {depth}, min_weight {min_weight}: {c}");
            assert_eq!(
                cpu.non_finite_count() + c.non_finite_test,
                0,
                "depth {depth}"
            );
            c.check(Tolerance::CROSS_PRECISION)
                .unwrap_or_else(|e| panic!("depth {depth}, min_weight {min_weight}: {e}"));
            if min_weight > 0.0 {
                if depth == 64 {
                    let tail = compare(previous.as_ref().unwrap(), &cpu);
                    assert_eq!(tail.share_within(), 1.0, "depth 63 to 64: {tail}");
                }
                previous = Some(cpu);
            }
        }
    }
}

/// What an extreme input must do, as docs/ROBUSTNESS.md's table says.
#[derive(Debug, PartialEq)]
enum Outcome {
    /// Both paths render it, with finite pixels.
    Both,
    /// The CPU path renders it; the GPU path refuses it as beyond its f32, in one line.
    GpuRefuses,
    /// Refused at load, in one line at its place.
    Refused,
}

/// Extreme inputs each do what docs/ROBUSTNESS.md's table says: fail to load with a one-line
/// error that names the file, render on both paths with finite pixels, or render on the CPU path
/// while the GPU path refuses them in one line as beyond its f32. Never a panic.
#[test]
fn extreme_inputs_fail_clearly_or_render_finite_pixels() {
    use Outcome::*;
    let cases: Vec<(Outcome, &str, String, String)> = vec![
        (GpuRefuses, "radius 1e300", String::new(), sphere("[0.0, 0.0, 0.0]", "1e300")),
        // Its radius is the instance's scale (1e-300), beyond the GPU path's f32.
        (GpuRefuses, "radius 1e-300", String::new(), sphere("[0.0, 0.0, 0.0]", "1e-300")),
        (Both, "radius 1e-30", String::new(), sphere("[0.0, 0.0, 0.0]", "1e-30")),
        (GpuRefuses, "centre 1e307", String::new(), sphere("[1e307, 0.0, 0.0]", "1.0")),
        (GpuRefuses, "centre 1e30", String::new(), sphere("[0.0, 0.0, -1e30]", "5e29")),
        (
            Both,
            "box 1e-300 wide",
            String::new(),
            "[[objects]]\ntype = \"box\"\nmin = [0.0, 0.0, 0.0]\nmax = [1e-300, 1e-300, 1e-300]\n".into(),
        ),
        (
            Both,
            "near-singular shear",
            String::new(),
            format!(
                "{}transform = [ {{ matrix = [[1.0, 1.0, 0.0, 0.0], [1.0, 1.0000000001, 0.0, 0.0], [0.0, 0.0, 1.0, 0.0], [0.0, 0.0, 0.0, 1.0]] }} ]\n",
                sphere("[0.0, 0.0, 0.0]", "1.0")
            ),
        ),
        (
            Both,
            "scale 1e-150 then 1e150",
            String::new(),
            format!(
                "{}transform = [ {{ scale = 1e-150 }}, {{ scale = 1e150 }} ]\n",
                sphere("[0.0, 0.0, 0.0]", "1.0")
            ),
        ),
        (
            GpuRefuses,
            "scale 1e-200",
            String::new(),
            format!("{}transform = [ {{ scale = 1e-200 }} ]\n", sphere("[0.0, 0.0, 0.0]", "1.0")),
        ),
        (
            Refused,
            "light 1e300 away, 1e300 bright",
            String::new(),
            format!(
                "{}[[lights]]\nposition = [1e300, 1e300, 0.0]\nintensity = 1e300\nfalloff = \"inverse_square\"\n",
                sphere("[0.0, 0.0, 0.0]", "1.0")
            ),
        ),
        (
            Refused,
            "intensity 1e300",
            String::new(),
            format!("{}[[lights]]\nposition = [0.0, 3.0, 3.0]\nintensity = 1e300\n", sphere("[0.0, 0.0, 0.0]", "1.0")),
        ),
        (
            GpuRefuses,
            "ior 1e300",
            String::new(),
            format!("{}[materials.m]\ntransmission = 1.0\nior = 1e300\n", sphere("[0.0, 0.0, 0.0]", "1.0").replace("radius = 1.0\n", "radius = 1.0\nmaterial = \"m\"\n")),
        ),
        (Both, "65536 samples", "samples = 65536\nsampler = \"grid\"".into(), sphere("[0.0, 0.0, 0.0]", "1.0")),
        (Refused, "65537 samples", "samples = 65537".into(), sphere("[0.0, 0.0, 0.0]", "1.0")),
    ];
    for (want, what, render, objects) in cases {
        let text = format!(
            "[render]\nwidth = 8\nheight = 6\n{render}\n{}{}{objects}",
            common::camera("[0.0, 1.0, 5.0]", "[0.0, 0.0, 0.0]"),
            common::light("[2.0, 5.0, 3.0]")
        );
        let scene = match common::try_scene(&text) {
            Err(e) => {
                let e = e.to_string();
                eprintln!("extreme {what}: refused: {e}");
                assert!(
                    e.starts_with("test.toml:") && e.lines().count() == 1,
                    "{what}: {e}"
                );
                assert_eq!(want, Refused, "{what}: refused at load: {e}");
                continue;
            }
            Ok(s) => s,
        };
        assert_ne!(want, Refused, "{what}: loaded");
        let cpu = common::cpu(&scene);
        assert_eq!(cpu.non_finite_count(), 0, "{what}: cpu");
        match traco::gpu::render(&scene, &traco::RenderOptions::default(), &|_| {}) {
            Ok(out) => {
                let c = compare(&cpu, &out.film);
                eprintln!("extreme {what}: rendered; {c}");
                assert_eq!(out.film.non_finite_count(), 0, "{what}: gpu");
                assert_eq!(want, Both, "{what}: the GPU path rendered it");
            }
            Err(e) => {
                // Refused as beyond its f32, the refusal `auto` may leave for the CPU path.
                let beyond = e.downcast_ref::<traco::gpu::binding::BeyondAdapter>();
                assert!(beyond.is_some_and(|b| b.beyond_f32), "{what}: {e:#}");
                let e = format!("{e:#}");
                eprintln!("extreme {what}: cpu rendered, gpu refused: {e}");
                assert_eq!(e.lines().count(), 1, "{what}: {e}");
                assert_eq!(want, GpuRefuses, "{what}: the GPU path refused it: {e}");
            }
        }
    }
}

/// A sphere whose radius squared overflows or underflows f64 (1e155, 1e-200) renders as one of
/// radius 1e150 does: the loader moves such a radius into the instance's transform, and the
/// intersection solves a direction of such a size at unit size.
#[test]
fn a_sphere_of_a_radius_whose_square_overflows_renders_as_a_smaller_one() {
    let at = |e: i32| {
        common::scene(&format!(
            "[render]\nwidth = 32\nheight = 24\nambient_light = [1.0, 1.0, 1.0]\n{}\
             [materials.m]\nambient = 1.0\n[[objects]]\ntype = \"sphere\"\ncenter = [0.0, 0.0, -2e{e}]\n\
             radius = 1e{e}\nmaterial = \"m\"\n",
            common::camera("[0.0, 0.0, 0.0]", "[0.0, 0.0, -1.0]")
        ))
    };
    let reference = common::cpu(&at(150));
    let lit = reference.pixels.iter().filter(|p| p[0] > 0.5).count();
    assert!(lit > 300, "{lit}");
    for e in [155, 200, 300, -100, -150, -200] {
        let film = common::cpu(&at(e));
        assert_eq!(common::differing_pixels(&reference, &film), 0, "1e{e}");
    }
    // Negative control: the comparison sees a sphere half the size.
    let mut half = at(150);
    if let traco::scene::Shape::Sphere { radius, .. } = &mut half.instances[0].shape {
        *radius *= 0.5;
    }
    assert!(common::differing_pixels(&reference, &common::cpu(&half)) > 50);
}

/// A shape made tiny or huge in its own space and scaled back by its transform (a sphere of
/// radius 1e-85 under a scale of 1e85, a plane under 1e±200, a box and a mesh 1e-150 across under
/// 1e150) renders on the CPU path as the same shape at unit size does: the object-space ray's
/// squares, the normals' and the ray offsets' frames are solved at a size where they hold.
#[test]
fn a_shape_scaled_back_by_its_transform_renders_as_at_unit_size() {
    let frame = |objects: &str| {
        common::scene(&format!(
            "[render]\nwidth = 48\nheight = 32\n{}{}{objects}",
            common::camera("[0.3, 1.5, 5.0]", "[0.0, 0.0, 0.0]"),
            common::light("[2.0, 5.0, 3.0]")
        ))
    };
    let plane = |transform: &str| {
        format!("[[objects]]\ntype = \"plane\"\npoint = [0.0, -1.0, 0.0]\nnormal = [0.0, 1.0, 0.0]\n{transform}")
    };
    let sphere =
        |r: &str, transform: &str| format!("{}{transform}", common::sphere("[0.0, 0.0, 0.0]", r));
    let cube = |s: f64, transform: &str| {
        format!(
            "[[objects]]\ntype = \"box\"\nmin = [{:?}, {:?}, {:?}]\nmax = [{:?}, {:?}, {:?}]\n{transform}",
            -s, -s, -s, s, s, s
        )
    };
    let mesh = |s: f64, transform: &str| {
        let m = common::box_mesh(glam::DVec3::splat(-s), glam::DVec3::splat(s));
        format!("[meshes.m]\n{m}\n[[objects]]\ntype = \"mesh\"\nmesh = \"m\"\n{transform}")
    };
    let by = |s: &str| format!("transform = [ {{ scale = {s} }} ]\n");
    let cases = [
        ("sphere", sphere("1.0", ""), sphere("1e-85", &by("1e85"))),
        ("sphere", sphere("1.0", ""), sphere("1e85", &by("1e-85"))),
        ("sphere", sphere("1.0", ""), sphere("1e78", &by("1e-78"))),
        (
            "plane",
            plane(""),
            plane(&by("1e200")).replace("-1.0", "-1e-200"),
        ),
        (
            "plane",
            plane(""),
            plane(&by("1e-200")).replace("-1.0", "-1e200"),
        ),
        ("box", cube(1.0, ""), cube(1e-150, &by("1e150"))),
        ("box", cube(1.0, ""), cube(1e200, &by("1e-200"))),
        ("mesh", mesh(1.0, ""), mesh(1e-150, &by("1e150"))),
        ("mesh", mesh(1.0, ""), mesh(1e-100, &by("1e100"))),
        ("mesh", mesh(1.0, ""), mesh(1e60, &by("1e-60"))),
    ];
    for (what, unit, scaled) in cases {
        let reference = common::cpu(&frame(&format!("{}{unit}", plane(""))));
        let film = common::cpu(&frame(&format!("{}{scaled}", plane(""))));
        assert_eq!(film.non_finite_count(), 0, "{what}: {scaled}");
        let differ = common::differing_pixels(&reference, &film);
        let c = compare(&reference, &film);
        eprintln!("{what} {scaled:?}: {differ} pixels differ; {c}");
        assert!(c.share_within() >= 0.999, "{what}: {scaled}: {c}");
    }
    // Smaller still, a mesh's cross products are subnormal and its hits would be wrong: it is
    // refused for what it is.
    let text = format!(
        "[render]\nwidth = 8\nheight = 6\n{}{}",
        common::camera("[0.3, 1.5, 5.0]", "[0.0, 0.0, 0.0]"),
        mesh(1e-160, &by("1e160"))
    );
    let e = common::try_scene(&text).unwrap_err().to_string();
    assert!(
        e.contains(
            "no triangle of non-zero, finite area f64 can intersect (edges below about 1e-154"
        ),
        "{e}"
    );
    // A light whose distance's square overflows lights as one nearer in its direction does.
    let lit = |at: &str| {
        common::cpu(&common::scene(&format!(
            "[render]\nwidth = 48\nheight = 32\n{}[[lights]]\nposition = [{at}, {at}, {at}]\n{}{}",
            common::camera("[0.3, 1.5, 5.0]", "[0.0, 0.0, 0.0]"),
            plane(""),
            sphere("1.0", "")
        )))
    };
    let near = lit("1e150");
    assert!(near.pixels.iter().filter(|p| p[0] > 0.1).count() > 300);
    assert_eq!(common::differing_pixels(&near, &lit("1e155")), 0);
    assert_eq!(common::differing_pixels(&near, &lit("1e300")), 0);
    // Negative control: the comparison sees the sphere at a tenth of the size.
    let reference = common::cpu(&frame(&format!("{}{}", plane(""), sphere("1.0", ""))));
    let smaller = common::cpu(&frame(&format!(
        "{}{}",
        plane(""),
        sphere("1e-86", &by("1e85"))
    )));
    assert!(compare(&reference, &smaller).share_within() < 0.99);
}

/// A plane under a scale huge along one of its own axes and tiny along another keeps the shadow
/// on it on both paths: its object-space points lie 1e15 from its `point`, but the projection
/// onto it errs along its normal only by its rounding there, which sizes its rays' offsets.
#[test]
fn a_plane_scaled_huge_and_tiny_along_its_axes_keeps_its_shadows() {
    let frame = |normal: &str, transform: &str| {
        common::scene(&format!(
            "[render]\nwidth = 64\nheight = 36\nmax_depth = 0\n{}{}{}[[objects]]\ntype = \
             \"plane\"\npoint = [0.0, -1.0, 0.0]\nnormal = {normal}\n{transform}",
            common::camera("[0.0, 2.0, 6.0]", "[0.0, 0.0, 0.0]"),
            common::light("[3.0, 5.0, 3.0]"),
            common::sphere("[0.0, 0.0, 0.0]", "1.0")
        ))
    };
    let by = |s: &str| format!("transform = [ {{ scale = {s} }} ]\n");
    // The plain plane, and the same world plane made of a scaled one (a world normal
    // (0, 1, 0.3) is (0, 1, 0.3e-15) in the space scaled by [1e15, 1, 1e-15]).
    let cases = [
        ("[0.0, 1.0, 0.0]", "[0.0, 1.0, 0.0]", "[1e15, 1, 1e-15]"),
        ("[0.0, 1.0, 0.0]", "[0.0, 1.0, 0.0]", "[1e-15, 1, 1e15]"),
        ("[0.0, 1.0, 0.0]", "[0.0, 1.0, 0.0]", "[1e-12, 1, 1e-12]"),
        ("[0.0, 1.0, 0.3]", "[0.0, 1.0, 0.3e-15]", "[1e15, 1, 1e-15]"),
        ("[0.3, 1.0, 0.0]", "[0.3e-15, 1.0, 0.0]", "[1e-15, 1, 1e15]"),
    ];
    for (world, object, scale) in cases {
        let plain = frame(world, "");
        let scaled = frame(object, &by(scale));
        // Every pixel within 1/255: the transform's rounding may move a bit of f32's shading.
        let cpu = common::cpu(&plain);
        let c = compare(&cpu, &common::cpu(&scaled));
        assert_eq!(c.share_within(), 1.0, "cpu: {object} under {scale}: {c}");
        let c = compare(&common::gpu(&plain), &common::gpu(&scaled));
        assert_eq!(c.share_within(), 1.0, "gpu: {object} under {scale}: {c}");
        // Negative control: the comparison sees the shadow lost (as it was, with offsets sized
        // by the distance: 21 of these 2,304 pixels off on the CPU path).
        let c = compare(&cpu, &common::cpu(&unshadowed(&plain)));
        assert!(c.share_within() < 0.995, "{world}: {c}");
    }
}
