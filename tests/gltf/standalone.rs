//! A glTF file rendered on its own: its camera, its lights, or traco's framing.

use crate::builder::{lit_file, load, toml_mesh, MATTE, WEDGE, WEDGE_FACES};
use crate::common::{cpu, gpu, stderr, temp_dir, traco};
use glam::DVec3;
use std::path::Path;
use traco::compare::{compare, Tolerance};
use traco::film::Film;
use traco::scene;

#[test]
fn a_gltf_file_renders_on_its_own_with_its_camera_and_point_lights() {
    let dir = temp_dir("gltf-direct");
    let path = lit_file(&dir, true, true);
    let mut direct = scene::load_file(&path).unwrap();
    assert!(direct.notices.is_empty(), "{:?}", direct.notices);
    assert_eq!(
        direct.lights.len(),
        1,
        "spot and directional lights are skipped"
    );
    assert!(direct
        .warnings
        .iter()
        .any(|w| w.contains("a spot light, which traco does not have")));
    assert!(direct
        .warnings
        .iter()
        .any(|w| w.contains("a directional light")));
    // The range ends the light 3 from it: the wedge's far side, 2.5 away, gets half its light.
    assert_eq!(direct.lights[0].range, Some(3.0));
    assert!(!direct.warnings.iter().any(|w| w.contains("range")));
    direct.render.width = 90;
    direct.render.height = 60;
    // The quaternion as the file holds it, read as f32.
    let f32_of = |t: &str| t.parse::<f32>().unwrap() as f64;
    let q = glam::DQuat::from_xyzw(f32_of("-0.17364818"), 0.0, 0.0, f32_of("0.98480775"));
    let forward = q * DVec3::NEG_Z;
    let up = q * DVec3::Y;
    let toml = format!(
        "[render]\nwidth = 90\nheight = 60\n\
         [camera]\nposition = [0.0, 1.0, 3.0]\nlook_at = [{:?}, {:?}, {:?}]\nup = [{:?}, {:?}, {:?}]\nfov = {:?}\n\
         [[lights]]\nposition = [1.5, 2.0, 1.0]\ncolor = [1.0, 0.8999999761581421, 0.800000011920929]\nintensity = 12.0\nfalloff = \"inverse_square\"\nrange = 3.0\n\
         {MATTE}{}[[objects]]\ntype = \"mesh\"\nmesh = \"w\"\nmaterial = \"m\"\n",
        forward.x, 1.0 + forward.y, 3.0 + forward.z, up.x, up.y, up.z,
        (0.8f32 as f64).to_degrees(),
        toml_mesh("w", &WEDGE, &WEDGE_FACES, None)
    );
    let c = compare(&cpu(&direct), &cpu(&load(&dir, &toml)));
    // The camera's frame is rebuilt from a look-at point: equal to f64's rounding.
    assert!(c.max_linear < 1e-5, "{c}");
    c.check(Tolerance::CROSS_PRECISION).unwrap();
    compare(&cpu(&direct), &gpu(&direct))
        .check(Tolerance::CROSS_PRECISION)
        .unwrap();
    // Negative control: the light without its range is another image.
    let unranged = load(&dir, &toml.replace("range = 3.0\n", ""));
    assert!(compare(&cpu(&direct), &cpu(&unranged))
        .check(Tolerance::CROSS_PRECISION)
        .is_err());
    // Negative control: a brighter light is another image.
    let mut brighter = direct.clone();
    brighter.lights[0].emission *= 1.3;
    assert!(compare(&cpu(&direct), &cpu(&brighter))
        .check(Tolerance::CROSS_PRECISION)
        .is_err());
}

#[test]
fn without_a_camera_or_a_light_traco_frames_the_scene_and_lights_it_from_the_camera() {
    let dir = temp_dir("gltf-fallbacks");
    let path = lit_file(&dir, false, false);
    let mut s = scene::load_file(&path).unwrap();
    assert_eq!(s.notices.len(), 2, "{:?}", s.notices);
    assert!(s.notices[0].contains("no perspective camera"));
    assert!(s.notices[1].contains("no point light"));
    assert_eq!(s.lights[0].position, s.camera.position);
    // Framed: the whole wedge is in view, in the middle of the image.
    s.render.width = 64;
    s.render.height = 48;
    let film = cpu(&s);
    let lit = |x: u32, y: u32| film.get(x, y)[0] > 0.0;
    assert!(lit(32, 24));
    assert!((0..64).all(|x| !lit(x, 0) && !lit(x, 47)));
    assert!((0..48).all(|y| !lit(0, y) && !lit(63, y)));
    // The CLI says so on stderr, as notices.
    let out = dir.join("out.png");
    let o = traco(&[
        "render",
        path.to_str().unwrap(),
        "-o",
        out.to_str().unwrap(),
        "--width",
        "32",
        "--height",
        "24",
        "--quiet",
        "--backend",
        "cpu",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert_eq!(stderr(&o).matches("notice: ").count(), 2, "{}", stderr(&o));
}

/// A camera traco cannot use is named by its fault, and the scene framed without it.
#[test]
fn a_camera_with_a_field_of_view_beyond_its_range_is_named_for_it() {
    let dir = temp_dir("gltf-bad-camera");
    let path = lit_file(&dir, true, true);
    let text = std::fs::read_to_string(&path).unwrap();
    assert_eq!(text.matches("\"yfov\": 0.8").count(), 1, "{text}");
    for yfov in ["0.8", "-1.0", "3.5"] {
        std::fs::write(
            &path,
            text.replace("\"yfov\": 0.8", &format!("\"yfov\": {yfov}")),
        )
        .unwrap();
        let s = scene::load_file(&path).unwrap();
        let named = s.warnings.iter().any(|w| {
            w.contains(&format!(
                "a camera with yfov {}, not in (0, π): not used",
                yfov.trim_end_matches(".0")
            ))
        });
        let framed = s
            .notices
            .iter()
            .any(|n| n.contains("no perspective camera"));
        // The control: the file's own field of view is its camera's.
        assert_eq!(
            (named, framed),
            (yfov != "0.8", yfov != "0.8"),
            "{yfov}: {:?} {:?}",
            s.warnings,
            s.notices
        );
    }
}

/// A point light of no light is kept, as the file has it, and warned of; one of some is not.
#[test]
fn a_point_light_of_intensity_zero_is_warned_of() {
    let dir = temp_dir("gltf-dark-light");
    let path = lit_file(&dir, true, true);
    let text = std::fs::read_to_string(&path).unwrap();
    assert_eq!(text.matches("\"intensity\": 12.0").count(), 1, "{text}");
    for intensity in ["12.0", "0.0"] {
        let changed = text.replace(
            "\"intensity\": 12.0",
            &format!("\"intensity\": {intensity}"),
        );
        std::fs::write(&path, changed).unwrap();
        let s = scene::load_file(&path).unwrap();
        let warned = s
            .warnings
            .iter()
            .any(|w| w.contains("the point light's color × intensity is 0: it lights nothing"));
        assert_eq!(warned, intensity == "0.0", "{intensity}: {:?}", s.warnings);
        assert_eq!(s.lights.len(), 1, "{intensity}");
    }
}

#[test]
fn exposure_scales_every_pixel_on_both_paths() {
    let dir = temp_dir("gltf-exposure");
    let path = lit_file(&dir, true, true);
    let mut s = scene::load_file(&path).unwrap();
    s.render.width = 40;
    s.render.height = 30;
    let base = (cpu(&s), gpu(&s));
    s.render.exposure = 0.5;
    let half = (cpu(&s), gpu(&s));
    let halved = |f: &Film| Film {
        pixels: f.pixels.iter().map(|p| p.map(|c| c * 0.5)).collect(),
        ..f.clone()
    };
    assert_eq!(half.0, halved(&base.0));
    assert_eq!(half.1, halved(&base.1));
    // Lit pixels on both paths, so that halving is not of a black film.
    for f in [&base.0, &base.1] {
        assert!(f.pixels.iter().any(|p| p.iter().any(|&c| c > 0.05)));
    }
    // From the command line and from the file.
    let out = dir.join("e.exr");
    let o = traco(&[
        "render",
        path.to_str().unwrap(),
        "-o",
        out.to_str().unwrap(),
        "--width",
        "40",
        "--height",
        "30",
        "--exposure",
        "0.5",
        "--quiet",
        "--backend",
        "cpu",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert_eq!(Film::read(&out).unwrap().pixels, half.0.pixels);
    let e = scene::load_str(
        "[render]\nexposure = 0.0\n[camera]\nposition = [0.0, 0.0, 1.0]\nlook_at = [0.0, 0.0, 0.0]\n",
        Path::new("x.toml"),
        &dir,
    )
    .unwrap_err();
    assert!(
        e.to_string()
            .contains("x.toml:2:12: exposure must be positive"),
        "{e}"
    );
}
