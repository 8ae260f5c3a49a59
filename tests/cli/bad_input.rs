//! Bad scenes, overrides and usage, and sizes the machine cannot hold: exit 2, one line.

use crate::common::capped;
use crate::common::{self, stderr, temp_dir, traco};
use crate::run::{declared_png, refused, render, small, write};
use std::ffi::OsStr;

#[test]
fn a_bad_scene_exits_2_with_one_located_line_and_writes_nothing() {
    let dir = temp_dir("bad");
    let scene = write(
        &dir,
        "bad.toml",
        &small().replace("radius = 1.0", "radius = -1.0"),
    );
    let out = dir.join("bad.png");
    let err = refused(&render(&scene, &out, &[]));
    assert!(
        err.contains("bad.toml:12:10: radius must be positive"),
        "{err}"
    );
    assert!(!out.exists());
    assert_eq!(
        std::fs::read_dir(&dir).unwrap().count(),
        1,
        "no stray files"
    );
    // A byte that is not UTF-8 (Latin-1's "é" in a comment on line 2) is named by line and
    // column, not by its offset in the file.
    let mut latin1 = b"[render]\n# caf".to_vec();
    latin1.extend([0xe9, b'\n']);
    latin1.extend(small().trim_start_matches("[render]\n").as_bytes());
    let scene = dir.join("latin1.toml");
    std::fs::write(&scene, latin1).unwrap();
    let err = refused(&render(&scene, &out, &[]));
    assert!(err.contains("latin1.toml:2:6: not UTF-8 text"), "{err}");
    assert!(!out.exists());
}

/// What the GPU path cannot hold (a value beyond its f32 range) is the user's input too: exit 2,
/// one line that names the file and the way out, nothing written; the CPU path renders it.
#[test]
fn a_scene_beyond_the_gpu_paths_limits_exits_2_on_the_gpu_only() {
    let dir = temp_dir("beyond");
    let scene = write(
        &dir,
        "far.toml",
        &small().replace("center = [0.0, 0.0, 0.0]", "center = [1e39, 0.0, 0.0]"),
    );
    let gpu_out = dir.join("gpu.png");
    let err = refused(&render(&scene, &gpu_out, &["--backend", "gpu"]));
    assert!(
        err.contains("far.toml") && err.contains("f32") && err.contains("--backend cpu"),
        "{err}"
    );
    assert!(!gpu_out.exists());
    // Negative control: the same scene is fine for the f64 path.
    let cpu_out = dir.join("cpu.png");
    let o = render(&scene, &cpu_out, &["--backend", "cpu"]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(cpu_out.exists());
    // `auto`, at a size where it would take lavapipe, renders it on the CPU path and says why;
    // with the adapter named it does not trade it for the CPU path.
    let gpu = traco::gpu::Gpu::get(None).expect("an adapter");
    let recent = !traco::gpu::adapter::has_loop_budget(&gpu.info);
    let auto_out = dir.join("auto.png");
    let large = ["--width", "2000", "--height", "2000"];
    let o = render(&scene, &auto_out, &large);
    let err = stderr(&o);
    assert!(o.status.success() && auto_out.exists(), "{err}");
    assert!(err.contains("rendering on the CPU path"), "{err}");
    if recent {
        assert!(
            err.contains("the GPU path cannot render this scene") && err.contains("f32"),
            "{err}"
        );
        let named = dir.join("named.png");
        let e = refused(&render(
            &scene,
            &named,
            &[&large[..], &["--adapter", &gpu.info.name]].concat(),
        ));
        assert!(e.contains("--backend cpu"), "{e}");
        assert!(!named.exists());
    }
}

#[test]
fn bad_overrides_and_usage_exit_2() {
    let dir = temp_dir("usage");
    let scene = write(&dir, "s.toml", &small());
    let s = scene.to_str().unwrap();
    for args in [
        vec!["render", s, "--sampler", "grid", "--samples", "5"],
        vec!["render", s, "--width", "0"],
        vec!["render", s, "--threads", "0"],
        vec!["render", s, "--sampler", "sobol"],
        vec![
            "render",
            s,
            "--sampler",
            "adaptive",
            "--adaptive-threshold",
            "1.5",
        ],
        vec!["render", s, "--frobnicate"],
        vec!["render", "/nonexistent/scene.toml"],
        vec!["render", "/dev/zero"],
    ] {
        eprintln!("{args:?}");
        refused(&traco(&args));
    }
    // A value beyond the flag's rule (zero, a sign, too many digits) is refused at the flag, not
    // as the scene's setting.
    for (flag, value, rule) in [
        (
            "--width",
            "0",
            "'0' for '--width <WIDTH>': 0 is not in 1..=16384",
        ),
        ("--height", "16385", "16385 is not in 1..=16384"),
        (
            "--samples",
            "0",
            "'0' for '--samples <SAMPLES>': 0 is not in 1..=65536",
        ),
        ("--max-depth", "65", "65 is not in 0..=64"),
        ("--threads", "0", "0 is not in 1..=1024"),
        ("--threads", "100000", "100000 is not in 1..=1024"),
        ("--samples", "-1", "-1 is not in 1..=65536"),
        (
            "--samples",
            "99999999999",
            "99999999999 is not in 1..=65536",
        ),
        ("--width", "-5", "-5 is not in 1..=16384"),
        ("--max-depth", "-1", "-1 is not in 0..=64"),
        ("--threads", "-1", "-1 is not in 1..=1024"),
        ("--seed", "-1", "-1 is not in 0..=4294967295"),
        ("--seed", "x", "not a whole number in 0..=4294967295"),
        (
            "--exposure",
            "abc",
            "'abc' for '--exposure <EXPOSURE>': not a number",
        ),
        ("--min-weight", "1/2", "not a number"),
        // Infinity once read: said at the flag, not as the setting's "not inf".
        ("--exposure", "1e400", "1e400 is beyond f64's range"),
        ("--adaptive-threshold", "", "not a number"),
        ("--tile", "-1/4", "--tile -1/4: expected I/N"),
        (
            "--tile",
            "0/91",
            "--tile 0/91: 91 pieces of an image of 12 rows",
        ),
        // A bound out of range, negative or far too large, is said to be one.
        ("--crop", "-1,0,4,4", "--crop -1,0,4,4: needs X0 < X1 <= 16"),
        (
            "--crop",
            "0,0,99999999999,4",
            "--crop 0,0,99999999999,4: needs X0 < X1 <= 16",
        ),
        ("--crop", "a,0,4,4", "--crop a,0,4,4: expected X0,Y0,X1,Y1"),
    ] {
        let e = refused(&traco(&["render", s, flag, value]));
        assert!(e.contains(rule), "{flag} {value}: {e}");
    }
    let e = refused(&traco(&["check", "/dev/zero"]));
    assert!(e.contains("not a regular file"), "{e}");
    let e = refused(&traco(&["check", "."]));
    assert!(e.contains("it is a directory"), "{e}");
    // An adapter named and not there is refused, under `auto` too, not traded for the CPU.
    let out = temp_dir("no-adapter").join("out.png");
    for backend in ["auto", "gpu"] {
        let o = traco(&[
            "render",
            s,
            "--adapter",
            "no-such-adapter",
            "--backend",
            backend,
            "-o",
            out.to_str().unwrap(),
        ]);
        let e = refused(&o);
        assert!(e.contains("--adapter no-such-adapter: "), "{backend}: {e}");
        assert!(!out.exists(), "{backend}");
    }
    // With the CPU path, which uses none, an adapter is refused whatever its name.
    let e = refused(&traco(&[
        "render",
        s,
        "--adapter",
        "llvmpipe",
        "--backend",
        "cpu",
        "-o",
        out.to_str().unwrap(),
    ]));
    assert!(e.contains("--backend cpu uses no GPU adapter"), "{e}");
    assert!(!out.exists());
    // So are the GPU path's other options; with `auto`, which may take the GPU, they are not.
    for flag in [&["--traversal", "hardware"][..], &["--no-specialize"]] {
        let cpu = [flag, &["--backend", "cpu", "-o", out.to_str().unwrap()]].concat();
        let e = refused(&traco(&[&["render", s][..], &cpu].concat()));
        assert!(
            e.contains(&format!("{}: it is the GPU path's", flag[0])),
            "{e}"
        );
        assert!(!out.exists());
        let auto = [
            flag,
            &["--width", "8", "--height", "8", "-o", out.to_str().unwrap()],
        ]
        .concat();
        let o = traco(&[&["render", s][..], &auto].concat());
        assert!(o.status.success(), "{}", stderr(&o));
        std::fs::remove_file(&out).unwrap();
    }
    // A mesh or an image given as the scene is named for what it is, not parsed as TOML.
    let mesh = common::repo().join("scenes/meshes/crate.obj");
    let e = refused(&traco(&["check", mesh.to_str().unwrap()]));
    assert!(
        e.contains("crate.obj: not a scene (.toml, .glb or .gltf) but a mesh"),
        "{e}"
    );
    // A directory is one, whatever its name says.
    std::fs::create_dir_all(dir.join("shots.png")).unwrap();
    let e = refused(&traco(&["check", dir.join("shots.png").to_str().unwrap()]));
    assert!(
        e.contains("shots.png: cannot read scene: it is a directory"),
        "{e}"
    );
    let e = refused(&traco(&["render", "photo.PNG"]));
    assert!(
        e.contains("photo.PNG: not a scene (.toml, .glb or .gltf) but an image"),
        "{e}"
    );
    // glTF JSON under another name is said to be read as TOML by its name; a TOML scene under
    // another name loads (the control).
    let json = dir.join("lit.txt");
    std::fs::write(&json, "\n  { \"asset\": { \"version\": \"2.0\" } }\n").unwrap();
    let e = refused(&traco(&["check", json.to_str().unwrap()]));
    assert!(
        e.contains("lit.txt:2:3: read as a TOML scene, which cannot begin with `{`: a glTF file is read as one when its name ends in .gltf or .glb"),
        "{e}"
    );
    // A GLB under another name, told by its magic (it would fail as UTF-8).
    let glb = common::repo().join("scenes/still-life.glb");
    let renamed = dir.join("still-life.toml");
    std::fs::copy(&glb, &renamed).unwrap();
    let e = refused(&traco(&["check", renamed.to_str().unwrap()]));
    assert!(
        e.contains("still-life.toml: a binary glTF file (it begins with `glTF`), read as a TOML scene by its name"),
        "{e}"
    );
    // The control: a TOML text that begins with the same four letters is read as TOML.
    let text = write(&dir, "glTF.toml", &format!("glTF = 1\n{}", small()));
    let e = refused(&traco(&["check", text.to_str().unwrap()]));
    assert!(
        e.contains("glTF.toml:1:1: unknown") && !e.contains("binary"),
        "{e}"
    );
    let toml = write(&dir, "scene.txt", &small());
    let o = traco(&["check", toml.to_str().unwrap()]);
    assert!(o.status.success(), "{}", stderr(&o));
    // A missing argument is named, with the usage, in the one line.
    let e = refused(&traco(&["render"]));
    assert!(
        e.contains("not provided: <SCENE> (usage: traco render"),
        "{e}"
    );
    let e = refused(&traco(&["merge", "a.exr"]));
    assert!(e.contains("--output <OUTPUT>"), "{e}");
    // A number out of its setting's range is refused at the flag, by the scene's own rule; a
    // negative exposure is a value, not a flag.
    let e = refused(&traco(&["render", s, "--exposure", "-1"]));
    assert!(
        e.contains("invalid value '-1' for '--exposure <EXPOSURE>': -1 is not in 1e-18..=1e18"),
        "{e}"
    );
    // Positive but no normal f32: every pixel would be black.
    let e = refused(&traco(&["render", s, "--exposure", "1e-320"]));
    assert!(e.contains("1e-320 is not in 1e-18..=1e18"), "{e}");
    let e = refused(&traco(&["render", s, "--min-weight", "2"]));
    assert!(
        e.contains("'--min-weight <MIN_WEIGHT>': 2 is not in 0..=1"),
        "{e}"
    );
    let e = refused(&traco(&["render", s, "--adaptive-threshold", "-0.1"]));
    assert!(e.contains("-0.1 is not in 0..=1"), "{e}");
    // Every choice flag answers an unknown name in the same words, with the names it takes.
    for (flag, what, names) in [
        ("--backend", "backend", "cpu, gpu, auto"),
        (
            "--sampler",
            "sampler",
            "uniform, stratified, grid, adaptive",
        ),
        ("--traversal", "traversal", "auto, software, hardware"),
        ("--progress", "progress mode", "auto, plain, json, none"),
    ] {
        let e = refused(&traco(&["render", s, flag, "Fast"]));
        let said = format!("unknown {what} \"Fast\" (expected one of {names})");
        assert!(e.contains(&said), "{flag}: {e}");
    }
    // A negative number is a value too: the rule it breaks is named.
    let e = refused(&traco(&["render", s, "--seed", "-1"]));
    assert!(e.contains("invalid value '-1' for '--seed"), "{e}");
    // An argument that is not UTF-8 is refused, not a panic.
    use std::os::unix::ffi::OsStrExt;
    let o = std::process::Command::new(env!("CARGO_BIN_EXE_traco"))
        .arg("render")
        .arg(&scene)
        .arg("--width")
        .arg(std::ffi::OsStr::from_bytes(b"\xff"))
        .args(["--progress", "json"])
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(
        stderr(&o).starts_with("{\"event\":\"error\""),
        "{}",
        stderr(&o)
    );
    // Bare `traco` lists the commands, and fails.
    let o = traco(&[]);
    assert_eq!(o.status.code(), Some(2));
    assert!(
        stderr(&o).contains("Commands:") && stderr(&o).contains("render"),
        "{}",
        stderr(&o)
    );
}

/// A texture whose decoded texels the machine cannot hold (a PNG of a few bytes may declare
/// 8192² of them) is refused in one line before decoding, not an abort inside the decoder.
#[test]
fn a_texture_the_machine_cannot_hold_is_refused_before_decoding() {
    let dir = temp_dir("texture-memory");
    std::fs::write(dir.join("big.png"), declared_png(8192, 8192)).unwrap();
    let textured = small().replace(
        "[[objects]]",
        "[textures.t]\ntype = \"image\"\nfile = \"big.png\"\n\
         [materials.m]\ncolor_texture = \"t\"\n[[objects]]\nmaterial = \"m\"\n",
    );
    let scene = write(&dir, "s.toml", &textured);
    let o = capped(2_000_000, &[OsStr::new("check"), scene.as_os_str()]).output();
    let e = refused(&o.expect("run sh"));
    assert!(
        e.contains("big.png") && e.contains("8192x8192 texels need about 2.5 GiB"),
        "{e}"
    );
    // Negative control: with the memory (2.5 GiB that the allocator grants, not yet used), the same file is refused by the decoder for what it
    // lacks (its image data), not for its size.
    let o = traco(&["check", scene.to_str().unwrap()]);
    let e = refused(&o);
    assert!(e.contains("big.png") && !e.contains("GiB"), "{e}");
}

/// An image the machine cannot hold is one line and exit 1 before any work, not an abort in
/// the middle of the render (memory limited with `ulimit -v` to 3 GB, the film needing 6).
#[test]
fn an_image_the_machine_cannot_hold_is_refused_before_any_work() {
    let dir = temp_dir("memory");
    let scene = write(
        &dir,
        "big.toml",
        &small().replace("width = 16\nheight = 12", "width = 16384\nheight = 16384"),
    );
    let out = dir.join("big.png");
    let args = [
        OsStr::new("render"),
        scene.as_os_str(),
        OsStr::new("--backend"),
    ];
    let o = capped(
        3_000_000,
        &[
            &args[..],
            &[OsStr::new("cpu"), OsStr::new("-o"), out.as_os_str()],
        ]
        .concat(),
    )
    .output()
    .expect("run sh");
    let e = stderr(&o);
    assert_eq!(o.status.code(), Some(1), "{e}");
    assert_eq!(e.lines().count(), 1, "{e}");
    assert!(
        e.contains("cannot allocate") && e.contains("6.0 GiB"),
        "{e}"
    );
    assert!(!out.exists());
}

/// A torus of the most triangles a line may ask for (16,777,216) is asked of the allocator
/// before it is built: under `ulimit -v` of 1.5 GB one line at the line, exit 2, not an abort
/// inside the BVH build.
#[test]
fn a_torus_the_machine_cannot_build_is_refused_at_its_line() {
    let dir = temp_dir("torus-memory");
    let torus = |size: &str| {
        format!(
            "[render]\nwidth = 16\nheight = 12\n{}{}[meshes.t]\ntorus = {size}\n\
             [[objects]]\ntype = \"mesh\"\nmesh = \"t\"\n",
            common::camera("[0.0, -3.0, 2.6]", "[0.0, 0.0, 0.0]"),
            common::light("[2.0, -3.0, 5.0]")
        )
    };
    let check = |scene: &std::path::Path| {
        let args = [OsStr::new("check"), scene.as_os_str()];
        capped(1_500_000, &args).output().expect("run sh")
    };
    let big = write(&dir, "big.toml", &torus("[4096, 2048]"));
    let e = refused(&check(&big));
    assert!(
        e.contains("big.toml:") && e.contains("its 16777216 triangles need about 3.3 GiB to build"),
        "{e}"
    );
    // Negative control: a torus of 20,000 triangles under the same cap is built.
    let o = check(&write(&dir, "small.toml", &torus("[100, 100]")));
    assert!(o.status.success(), "{}", stderr(&o));
}

/// A GPU render under any cap of the address space (`ulimit -v`) either finishes or is refused
/// in one line (exit 1) by what it could not allocate, asked first: opening the device,
/// compiling the kernel, packing the scene, its buffers (on lavapipe the device's memory is the
/// machine's). Never a segmentation fault inside wgpu's writes to staging buffers it could not
/// map, or inside lavapipe's compiler, as before. A 4096² texture, caps from 0.8 to 2.2 GB.
#[test]
fn a_gpu_render_under_a_memory_cap_finishes_or_is_refused_in_one_line() {
    let dir = temp_dir("upload-memory");
    image::RgbImage::from_pixel(4096, 4096, image::Rgb([200, 120, 40]))
        .save(dir.join("big.png"))
        .unwrap();
    let textured = small().replace(
        "[[objects]]",
        "[textures.t]\ntype = \"image\"\nfile = \"big.png\"\n\
         [materials.m]\ncolor_texture = \"t\"\n[[objects]]\nmaterial = \"m\"\n",
    );
    let scene = write(&dir, "s.toml", &textured);
    let out = dir.join("s.png");
    let refusals = [
        "texels need about",
        "opening llvmpipe",
        "compiling the kernel on",
        "the scene's meshes and textures need about",
        "the scene's buffers need about",
    ];
    let mut seen = std::collections::BTreeSet::new();
    for cap in (800..=2200).step_by(100) {
        let _ = std::fs::remove_file(&out);
        // The address space a process reserves grows with its threads (their stacks, malloc's
        // arenas): one of each, so that the caps mean the same on a machine of more cores.
        let args = [
            OsStr::new("render"),
            scene.as_os_str(),
            OsStr::new("-o"),
            out.as_os_str(),
        ];
        let gpu = ["--backend", "gpu", "--adapter", "llvmpipe", "--quiet"].map(OsStr::new);
        let o = capped(cap * 1000, &[&args[..], &gpu].concat())
            .env("RAYON_NUM_THREADS", "1")
            .env("LP_NUM_THREADS", "1")
            .env("MALLOC_ARENA_MAX", "1")
            .output()
            .expect("run sh");
        let e = stderr(&o);
        if o.status.success() {
            assert!(out.exists(), "cap {cap} MB: no output");
            seen.insert("rendered");
            continue;
        }
        // The texture's decoding is refused as bad input (exit 2), the rest as failures.
        let status = match e.contains("cannot read image") {
            true => 2,
            false => 1,
        };
        assert_eq!(
            (o.status.code(), e.lines().count()),
            (Some(status), 1),
            "cap {cap} MB: {e}"
        );
        let refusal = refusals.iter().find(|r| e.contains(*r));
        assert!(
            refusal.is_some() && e.contains("cannot allocate"),
            "cap {cap} MB: {e}"
        );
        assert!(!out.exists(), "cap {cap} MB: an output beside a refusal");
        // What the scene asks is told of the scene's file; the device's margins are the device's.
        if refusal.unwrap().starts_with("the scene's") {
            assert!(
                e.starts_with(&format!("error: {}: ", scene.display())),
                "cap {cap} MB: {e}"
            );
        }
        seen.insert(refusal.unwrap());
    }
    // Negative control of the range: it reaches the last refusal and a render.
    assert!(
        seen.contains("the scene's buffers need about") && seen.contains("rendered"),
        "{seen:?}"
    );
}

/// Inputs each within their bounds can multiply past f32's range: such an image is refused
/// (exit 2, one line naming the first pixel), never written with pixels no viewer shows.
#[test]
fn an_image_whose_light_overflows_is_refused_and_nothing_written() {
    let dir = temp_dir("overflow");
    let text = "[render]\nwidth = 16\nheight = 12\nambient_light = [1e18, 1e18, 1e18]\n\
                [materials.hot]\ncolor = [1e18, 1.0, 1.0]\nambient = 1.0\n"
        .to_string()
        + &common::camera("[0.0, 0.0, 3.0]", "[0.0, 0.0, 0.0]")
        + &common::light("[1.0, 2.0, 3.0]")
        + &common::sphere("[0.0, 0.0, 0.0]", "1.0")
        + "material = \"hot\"\n";
    let scene = write(&dir, "s.toml", &text);
    let out = dir.join("s.exr");
    let e = refused(&render(
        &scene,
        &out,
        &["--backend", "cpu", "--exposure", "1e18"],
    ));
    assert!(e.contains("pixel(s) are not finite, the first at ("), "{e}");
    assert!(!out.exists());
    // Negative control: the same scene within f32's range renders.
    let o = render(&scene, &out, &["--backend", "cpu"]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(out.exists());
}

/// A piece or a setting the command line gets wrong is refused from the file's `[render]`
/// alone, before the scene is built: on a farm a 10-million-triangle mesh takes each task
/// seconds and gigabytes. A mesh file that is missing shows the order: its error would come
/// from building.
#[test]
fn a_bad_piece_or_setting_is_refused_before_the_scene_is_built() {
    let dir = temp_dir("before-building");
    let text = small() + "[meshes.m]\nfile = \"missing.obj\"\n";
    let scene = write(&dir, "s.toml", &text);
    let s = scene.to_str().unwrap();
    let out = dir.join("out.png");
    let o = out.to_str().unwrap();
    for (args, said) in [
        (
            vec!["--crop", "0,0,99,1"],
            "--crop 0,0,99,1: needs X0 < X1 <= 16",
        ),
        (
            vec!["--tile", "0/13"],
            "--tile 0/13: 13 pieces of an image of 12 rows",
        ),
        (
            vec!["--sampler", "grid", "--samples", "5"],
            "s.toml with the command line's settings: sampler \"grid\" needs a perfect square",
        ),
        // The overrides come first: 12 rows, then 13 by --height.
        (vec!["--tile", "0/13", "--height", "13"], "missing.obj"),
        (vec![], "missing.obj"),
    ] {
        let e = refused(&traco(&[&["render", s, "-o", o][..], &args].concat()));
        assert!(e.contains(said), "{args:?}: {e}");
        assert!(!out.exists());
    }
    // `check` checks a render's settings as early.
    let e = refused(&traco(&["check", s, "--sampler", "grid", "--samples", "5"]));
    assert!(e.contains("needs a perfect square"), "{e}");
    // A glTF file as the scene has its settings only once loaded: its own fault comes first.
    let glb = write(&dir, "s.glb", "gltf");
    let e = refused(&traco(&[
        "render",
        glb.to_str().unwrap(),
        "-o",
        o,
        "--crop",
        "0,0,99,1",
    ]));
    assert!(e.contains("s.glb: not a GLB file"), "{e}");
}
