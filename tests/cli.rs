//! The `traco` command line: exit codes, one-line errors, and no partial output files.

mod common;
use common::{stderr, temp_dir, traco};
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

/// `traco render SCENE -o OUT ARGS…`.
fn render(scene: &Path, out: &Path, args: &[&str]) -> Output {
    let mut all = vec![
        "render",
        scene.to_str().unwrap(),
        "-o",
        out.to_str().unwrap(),
    ];
    all.extend(args);
    traco(&all)
}

/// The stderr of a run refused as bad input: exit 2 and one line.
fn refused(o: &Output) -> String {
    let err = stderr(o);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert_eq!(err.lines().count(), 1, "{err}");
    err
}

fn write(dir: &Path, name: &str, text: &str) -> PathBuf {
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    p
}

/// A 16×12 render of the unit sphere, lit from the front right.
fn small() -> String {
    "[render]\nwidth = 16\nheight = 12\n".to_string()
        + &common::camera("[0.0, 0.0, 3.0]", "[0.0, 0.0, 0.0]")
        + &common::light("[1.0, 2.0, 3.0]")
        + &common::sphere("[0.0, 0.0, 0.0]", "1.0")
}

#[test]
fn renders_png_and_exr_and_prints_a_summary() {
    let dir = temp_dir("ok");
    let scene = write(&dir, "s.toml", &small());
    for ext in ["png", "exr"] {
        let out = dir.join(format!("s.{ext}"));
        let o = render(&scene, &out, &["--backend", "cpu"]);
        assert!(o.status.success(), "{}", stderr(&o));
        assert!(out.exists());
        let err = stderr(&o);
        assert!(
            err.contains("16x12, 1 spp (uniform), cpu") && err.contains("camera"),
            "{err}"
        );
    }
    // Without -o the image goes next to the scene.
    let o = traco(&[
        "render",
        scene.to_str().unwrap(),
        "--backend",
        "cpu",
        "--samples",
        "4",
        "--sampler",
        "grid",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let img = traco::film::Film::read(&dir.join("s.png")).unwrap();
    assert_eq!((img.width, img.height), (16, 12));
}

/// `--adaptive-threshold` reaches the sampler: a coarser threshold refines fewer pixels, so it
/// traces fewer camera rays than the scene's own threshold, and a finer one more.
#[test]
fn the_adaptive_threshold_can_be_set_on_the_command_line() {
    let dir = temp_dir("threshold");
    // The scene's own threshold between the two the command line gives.
    let text = small().replacen("[render]\n", "[render]\nadaptive_threshold = 0.125\n", 1);
    let scene = write(&dir, "s.toml", &text);
    let camera_rays = |threshold: Option<&str>| {
        let out = dir.join("a.exr");
        let mut args = vec![
            "--backend",
            "cpu",
            "--sampler",
            "adaptive",
            "--samples",
            "16",
        ];
        if let Some(t) = threshold {
            args.extend(["--adaptive-threshold", t]);
        }
        let o = render(&scene, &out, &args);
        assert!(o.status.success(), "{}", stderr(&o));
        let err = stderr(&o);
        let rays = err.split("rays ").nth(1).and_then(|r| r.split(' ').next());
        rays.and_then(|r| r.parse::<u64>().ok()).expect(&err)
    };
    let (own, coarse, fine) = (
        camera_rays(None),
        camera_rays(Some("1")),
        camera_rays(Some("0")),
    );
    // Threshold 1 takes no pixel past four samples (encoded values differ by at most 1), and
    // only those whose single samples differ by an eighth of it to four; 0 refines every one
    // that varies at all.
    assert!((16 * 12..16 * 12 * 4).contains(&coarse), "{coarse}");
    assert!(coarse < own && own < fine, "{coarse} {own} {fine}");
}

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
    let recent = !traco::gpu::plan::has_loop_budget(&gpu.info);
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

/// An output that names a file the scene reads (its texture) is refused before any work, and
/// the file is left as it was; the same render to another name is written.
#[test]
fn an_output_over_one_of_the_scenes_files_is_refused() {
    let dir = temp_dir("over-input");
    image::RgbImage::from_pixel(4, 4, image::Rgb([200, 100, 50]))
        .save(dir.join("tex.png"))
        .unwrap();
    let before = std::fs::read(dir.join("tex.png")).unwrap();
    let scene = write(
        &dir,
        "s.toml",
        &(small()
            + "[textures.t]\ntype = \"image\"\nfile = \"tex.png\"\n\
               [materials.m]\ncolor_texture = \"t\"\n")
            .replace("radius = 1.0", "radius = 1.0\nmaterial = \"m\""),
    );
    // Named through another path to the same file, and through a hard link to it.
    std::fs::hard_link(dir.join("tex.png"), dir.join("link.png")).unwrap();
    for over in [dir.join(".").join("tex.png"), dir.join("link.png")] {
        let e = refused(&render(&scene, &over, &["--backend", "cpu"]));
        assert!(
            e.contains("is one of the files the scene reads") && e.contains("tex.png"),
            "{e}"
        );
    }
    assert_eq!(std::fs::read(dir.join("tex.png")).unwrap(), before);
    // The control: another name renders.
    let o = render(&scene, &dir.join("out.png"), &["--backend", "cpu"]);
    assert!(o.status.success(), "{}", stderr(&o));
}

#[test]
fn an_unknown_output_extension_is_refused_before_rendering() {
    let dir = temp_dir("ext");
    let scene = write(
        &dir,
        "s.toml",
        &small()
            .replace("width = 16", "width = 16000")
            .replace("height = 12", "height = 16000"),
    );
    // Refused in its one line: a render would have said what it took and what it traced.
    let o = render(&scene, &dir.join("s.jpg"), &[]);
    let e = refused(&o);
    assert!(e.contains("unknown output format"), "{e}");
    assert!(o.stdout.is_empty());
    // A name that is only an extension is named as such, and nothing is written.
    let o = render(&scene, &dir.join(".png"), &[]);
    let e = refused(&o);
    assert!(
        e.contains("is only an extension: name the file, as in out.png"),
        "{e}"
    );
    assert!(!dir.join(".png").exists());
}

/// A material whose reflection and transmission add energy is warned of at the depth the
/// render takes, the command line's where it sets one.
#[test]
fn the_energy_warning_follows_the_depth_of_the_render() {
    let dir = temp_dir("energy");
    let scene = |depth: u32| {
        // The sphere is the last table: it wears the material.
        let text = small().replace("[render]\n", &format!("[render]\nmax_depth = {depth}\n"))
            + "material = \"glass\"\n[materials.glass]\nreflection = 0.8\ntransmission = 0.8\n";
        write(&dir, &format!("d{depth}.toml"), &text)
    };
    let warned = |scene: &Path, args: &[&str]| {
        let mut all = vec!["--backend", "cpu"];
        all.extend(args);
        let o = render(scene, &dir.join("e.png"), &all);
        assert!(o.status.success(), "{}", stderr(&o));
        stderr(&o).contains("reflection + transmission = 1.6 > 1 adds energy")
    };
    let (flat, deep) = (scene(0), scene(1));
    assert!(warned(&deep, &[]));
    assert!(!warned(&flat, &[]));
    assert!(warned(&flat, &["--max-depth", "3"]));
    assert!(!warned(&deep, &["--max-depth", "0"]));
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
    // The message says where the fault is: the command line, not the scene it overrides.
    let e = refused(&traco(&["render", s, "--width", "0"]));
    assert!(e.contains("with the command line's settings: width"), "{e}");
    // A value beyond the flag's type (a sign, too many digits) is refused by the flag's rule.
    for (flag, value, rule) in [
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
        ("--adaptive-threshold", "", "not a number"),
        ("--tile", "-1/4", "--tile -1/4: expected I/N"),
        (
            "--crop",
            "-1,0,4,4",
            "--crop -1,0,4,4: expected X0,Y0,X1,Y1",
        ),
    ] {
        let e = refused(&traco(&["render", s, flag, value]));
        assert!(e.contains(rule), "{flag} {value}: {e}");
    }
    let e = refused(&traco(&["render", s, "--threads", "100000"]));
    assert!(
        e.contains("--threads must be in 1..=1024, not 100000"),
        "{e}"
    );
    let e = refused(&traco(&["check", "/dev/zero"]));
    assert!(e.contains("not a regular file"), "{e}");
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
    let e = refused(&traco(&["render", "photo.PNG"]));
    assert!(
        e.contains("photo.PNG: not a scene (.toml, .glb or .gltf) but an image"),
        "{e}"
    );
    // A missing argument is named, with the usage, in the one line.
    let e = refused(&traco(&["render"]));
    assert!(
        e.contains("not provided: <SCENE> (usage: traco render"),
        "{e}"
    );
    let e = refused(&traco(&["merge", "a.exr"]));
    assert!(e.contains("--output <OUTPUT>"), "{e}");
    // An override's error gives the value; a negative exposure is a value, not a flag.
    let e = refused(&traco(&["render", s, "--width", "16385"]));
    assert!(e.contains("not 16385x12"), "{e}");
    let e = refused(&traco(&["render", s, "--exposure", "-1"]));
    assert!(e.contains("exposure must be positive"), "{e}");
    // Positive but no normal f32: every pixel would be black.
    let e = refused(&traco(&["render", s, "--exposure", "1e-320"]));
    assert!(e.contains("from 1e-18 to 1e18, not 1e-320"), "{e}");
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

/// An output that cannot be written is refused before anything renders (a long render must
/// never end in "cannot write"): exit 2, no file, no summary.
#[test]
fn an_unwritable_output_is_refused_before_rendering() {
    let dir = temp_dir("unwritable");
    let scene = write(&dir, "s.toml", &small());
    let out = dir.join("missing-dir").join("s.png");
    let o = render(&scene, &out, &["--backend", "cpu"]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("does not exist"), "{}", stderr(&o));
    assert!(!stderr(&o).contains("rays"), "it rendered: {}", stderr(&o));
    assert!(!out.exists());
    // An output path that is a directory: refused the same way.
    let taken = dir.join("taken.png");
    std::fs::create_dir_all(&taken).unwrap();
    let o = render(&scene, &taken, &[]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("is a directory"), "{}", stderr(&o));
    // Under a file: that is no directory, not a missing one.
    let o = render(&scene, &taken.join("..").join("s.toml").join("x.png"), &[]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("s.toml is not a directory"),
        "{}",
        stderr(&o)
    );
}

#[test]
fn check_summarises_the_showcase() {
    let path = common::repo().join("scenes/showcase.toml");
    let o = traco(&["check", path.to_str().unwrap()]);
    assert!(o.status.success(), "{}", stderr(&o));
    let text = String::from_utf8_lossy(&o.stdout);
    for want in [
        "1 plane",
        "3 mesh",
        "lights     2",
        "reflection",
        "refraction",
        "smooth normals",
    ] {
        assert!(text.contains(want), "{want:?} not in\n{text}");
    }
}

#[test]
fn compare_accepts_the_same_image_and_rejects_a_different_one() {
    let dir = temp_dir("compare");
    let scene = write(&dir, "s.toml", &small());
    let moved = write(
        &dir,
        "m.toml",
        &small().replace("position = [1.0, 2.0, 3.0]", "position = [-2.0, 2.0, 3.0]"),
    );
    let (a, b) = (dir.join("a.exr"), dir.join("b.exr"));
    for (s, out) in [(&scene, &a), (&moved, &b)] {
        let o = render(s, out, &["--backend", "cpu"]);
        assert!(o.status.success(), "{}", stderr(&o));
    }
    let same = traco(&["compare", a.to_str().unwrap(), a.to_str().unwrap()]);
    assert!(same.status.success(), "{}", stderr(&same));
    let diff = dir.join("diff.png");
    let other = traco(&[
        "compare",
        a.to_str().unwrap(),
        b.to_str().unwrap(),
        "--diff",
        diff.to_str().unwrap(),
    ]);
    assert_eq!(other.status.code(), Some(1));
    assert!(diff.exists());
    // The failure says what the tolerance is, in words.
    let e = stderr(&other);
    assert!(
        e.contains("(at least 99.9% of pixels within 1/255, mean FLIP at most"),
        "{e}"
    );
    // A --diff that cannot be written is refused before comparing: exit 2, not 1.
    let nowhere = dir.join("missing-dir").join("d.png");
    let e = refused(&traco(&[
        "compare",
        a.to_str().unwrap(),
        b.to_str().unwrap(),
        "--diff",
        nowhere.to_str().unwrap(),
    ]));
    assert!(e.contains("does not exist"), "{e}");
    // A piece of a frame is no whole image: refused, not compared as black outside it.
    let piece = dir.join("piece.exr");
    let o = render(&scene, &piece, &["--backend", "cpu", "--crop", "3,2,10,5"]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("7x3 piece 3,2,10,5 of 16x12, 1 spp"),
        "{}",
        stderr(&o)
    );
    let e = refused(&traco(&[
        "compare",
        a.to_str().unwrap(),
        piece.to_str().unwrap(),
    ]));
    assert!(e.contains("a piece (3,2,10,5) of a 16x12 frame"), "{e}");
    // A diff over either image would lose it: refused, the image left as it was.
    let kept = std::fs::read(&a).unwrap();
    let e = refused(&traco(&[
        "compare",
        a.to_str().unwrap(),
        a.to_str().unwrap(),
        "--diff",
        a.to_str().unwrap(),
    ]));
    assert!(e.contains("is one of the images compared"), "{e}");
    assert_eq!(std::fs::read(&a).unwrap(), kept);
    // A FIFO would block the read forever: refused, as every input that is not a regular file.
    let fifo = dir.join("fifo.exr");
    let made = Command::new("mkfifo")
        .arg(&fifo)
        .status()
        .expect("run mkfifo");
    assert!(made.success());
    for args in [
        vec!["compare", a.to_str().unwrap(), fifo.to_str().unwrap()],
        vec![
            "merge",
            "-o",
            diff.to_str().unwrap(),
            fifo.to_str().unwrap(),
        ],
    ] {
        let e = refused(&traco(&args));
        assert!(e.contains("not a regular file"), "{e}");
    }
}

/// `merge -o` and `bench --out` check their output as `render` does, before any work.
#[test]
fn unwritable_outputs_of_merge_and_bench_are_refused_first() {
    let dir = temp_dir("unwritable-others");
    let nowhere = dir.join("missing-dir");
    let piece = dir.join("piece.exr");
    let frame = nowhere.join("f.png");
    let e = refused(&traco(&[
        "merge",
        "-o",
        frame.to_str().unwrap(),
        piece.to_str().unwrap(),
    ]));
    assert!(e.contains("does not exist"), "{e}");
    let table = nowhere.join("bench.md");
    let o = traco(&["bench", "--out", table.to_str().unwrap()]);
    // No table on stdout: it refused before timing anything.
    assert!(o.stdout.is_empty(), "it benchmarked first");
    let e = refused(&o);
    assert!(e.contains("does not exist"), "{e}");
    // Its default scene is the repository's: elsewhere the error says so.
    let o = Command::new(env!("CARGO_BIN_EXE_traco"))
        .args(["bench", "--runs", "1"])
        .current_dir(&dir)
        .output()
        .unwrap();
    let e = refused(&o);
    assert!(
        e.contains("the default scene: run from traco's repository"),
        "{e}"
    );
    // Negative control: a scene named but absent gets no such hint.
    let e = refused(&traco(&[
        "bench",
        dir.join("absent.toml").to_str().unwrap(),
    ]));
    assert!(!e.contains("default scene"), "{e}");
}

/// `traco check scene | head -0`: a reader that closed the pipe is no reason to panic.
#[test]
fn a_closed_stdout_is_not_a_panic() {
    let dir = temp_dir("pipe");
    let scene = write(&dir, "s.toml", &small());
    let mut child = Command::new(env!("CARGO_BIN_EXE_traco"))
        .args(["check", scene.to_str().unwrap()])
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .expect("run traco");
    drop(child.stdout.take()); // the reader goes away before traco writes
    let o = child.wait_with_output().unwrap();
    assert!(!stderr(&o).contains("panicked"), "{}", stderr(&o));
    assert_eq!(o.status.code(), Some(0));
}

/// A texture whose decoded texels the machine cannot hold (a PNG of a few bytes may declare
/// 8192² of them) is refused in one line before decoding, not an abort inside the decoder.
#[test]
fn a_texture_the_machine_cannot_hold_is_refused_before_decoding() {
    let dir = temp_dir("texture-memory");
    // A PNG's signature, its header for 8192x8192 8-bit grey, the start of its image data
    // and its end: the header gives the size.
    let crc = |bytes: &[u8]| {
        let mut c = !0u32;
        for &b in bytes {
            c ^= b as u32;
            for _ in 0..8 {
                c = if c & 1 == 1 {
                    0xedb8_8320 ^ (c >> 1)
                } else {
                    c >> 1
                };
            }
        }
        !c
    };
    let chunk = |kind: &[u8], data: &[u8]| {
        let mut body = kind.to_vec();
        body.extend_from_slice(data);
        let mut out = (data.len() as u32).to_be_bytes().to_vec();
        out.extend_from_slice(&body);
        out.extend_from_slice(&crc(&body).to_be_bytes());
        out
    };
    let side = 8192u32.to_be_bytes();
    let header = [&side[..], &side[..], &[8, 0, 0, 0, 0]].concat();
    let png = [
        &b"\x89PNG\r\n\x1a\n"[..],
        &chunk(b"IHDR", &header),
        &chunk(b"IDAT", &[0x78, 0x9c]),
        &chunk(b"IEND", &[]),
    ]
    .concat();
    std::fs::write(dir.join("big.png"), png).unwrap();
    let textured = small().replace(
        "[[objects]]",
        "[textures.t]\ntype = \"image\"\nfile = \"big.png\"\n\
         [materials.m]\ncolor_texture = \"t\"\n[[objects]]\nmaterial = \"m\"\n",
    );
    let scene = write(&dir, "s.toml", &textured);
    let o = Command::new("sh")
        .arg("-c")
        .arg("ulimit -v 2000000 && exec \"$0\" check \"$1\"")
        .arg(env!("CARGO_BIN_EXE_traco"))
        .arg(&scene)
        .output()
        .expect("run sh");
    let e = refused(&o);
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

/// A log that cannot be written (stderr a closed pipe, or `/dev/full`) costs a render neither
/// its image nor its exit status; a primary output that cannot be written (stdout on a full
/// disk) is an error, status 1.
#[test]
fn a_lost_log_keeps_the_image_and_lost_output_is_status_1() {
    use std::process::Stdio;
    let dir = temp_dir("lost-log");
    let scene = write(&dir, "s.toml", &small());
    let bad = write(&dir, "bad.toml", "[camera]\nposition = 1\n");
    let full = || Stdio::from(std::fs::File::create("/dev/full").unwrap());
    let spawn = |args: &[&str], stdout: Stdio, stderr: Stdio| {
        Command::new(env!("CARGO_BIN_EXE_traco"))
            .args(args)
            .stdout(stdout)
            .stderr(stderr)
            .spawn()
            .expect("run traco")
    };
    let out = dir.join("o.png");
    let render = [
        "render",
        scene.to_str().unwrap(),
        "-o",
        out.to_str().unwrap(),
        "--backend",
        "cpu",
    ];
    // stderr a pipe its reader closed before traco wrote its summary, then a full disk.
    let mut child = spawn(&render, Stdio::null(), Stdio::piped());
    drop(child.stderr.take());
    assert_eq!(child.wait().unwrap().code(), Some(0));
    assert!(out.is_file(), "the image was lost with the log");
    std::fs::remove_file(&out).unwrap();
    let status = spawn(&render, Stdio::null(), full()).wait().unwrap();
    assert_eq!(status.code(), Some(0));
    assert!(out.is_file(), "the image was lost with the log");
    // A bad scene is still status 2 with nowhere to say why.
    let check_bad = ["check", bad.to_str().unwrap()];
    let status = spawn(&check_bad, Stdio::null(), full()).wait().unwrap();
    assert_eq!(status.code(), Some(2));
    // Output lost on a full disk: status 1, and said on stderr; a closed pipe is no error.
    let check = ["check", scene.to_str().unwrap()];
    let o = spawn(&check, full(), Stdio::piped())
        .wait_with_output()
        .unwrap();
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    assert!(
        stderr(&o).starts_with("error: cannot write the output to stdout"),
        "{}",
        stderr(&o)
    );
    let status = spawn(&["--help"], full(), Stdio::null()).wait().unwrap();
    assert_eq!(status.code(), Some(1));
    // Negative control: the same commands with somewhere to write succeed.
    let status = spawn(&["--help"], Stdio::null(), Stdio::null())
        .wait()
        .unwrap();
    assert_eq!(status.code(), Some(0));
    let o = spawn(&check, Stdio::piped(), Stdio::piped())
        .wait_with_output()
        .unwrap();
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
}

/// `traco info` lists every adapter with the limits that matter, and the one `--backend gpu`
/// takes: in CI that is lavapipe, with its subgroups of 8 and, from Mesa 25 on, ray queries.
#[test]
fn info_lists_the_lavapipe_adapter() {
    let gpu = traco::gpu::Gpu::get(None).expect("an adapter");
    let recent = !traco::gpu::plan::has_loop_budget(&gpu.info);
    let o = traco(&["info"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let out = String::from_utf8_lossy(&o.stdout);
    let lavapipe = out
        .lines()
        .find(|l| l.starts_with("llvmpipe"))
        .unwrap_or_else(|| panic!("no llvmpipe line in:\n{out}"));
    for field in [
        "| Vulkan | Cpu |",
        "max storage binding",
        "subgroups of 8..8",
        // Mesa 25's lavapipe implements VK_KHR_ray_query in software; 22.3.6 does not.
        if recent {
            "ray queries yes"
        } else {
            "ray queries no"
        },
    ] {
        assert!(lavapipe.contains(field), "{field} missing: {lavapipe}");
    }
    assert!(
        out.lines().any(|l| l.starts_with("--backend gpu uses: ")),
        "{out}"
    );
}

/// `--backend auto` without a hardware GPU: the CPU path for small renders, and Mesa 25's
/// lavapipe from `AUTO_LAVAPIPE_PIXEL_SAMPLES` on (older lavapipe: the CPU path always). The
/// notice says which.
#[test]
fn auto_takes_recent_lavapipe_only_for_large_renders() {
    let gpu = traco::gpu::Gpu::get(None).expect("an adapter");
    assert_eq!(
        gpu.info.device_type,
        wgpu::DeviceType::Cpu,
        "CI runs on lavapipe"
    );
    let recent = !traco::gpu::plan::has_loop_budget(&gpu.info);
    let dir = temp_dir("auto");
    let scene = write(&dir, "s.toml", &small());
    let notice = |size: &str| {
        let out = dir.join(format!("{size}.png"));
        let o = render(
            &scene,
            &out,
            &["--width", size, "--height", size, "--quiet"],
        );
        assert!(o.status.success(), "{}", stderr(&o));
        stderr(&o).lines().next().unwrap_or("").to_string()
    };
    let small_render = notice("64");
    assert!(
        small_render.contains("rendering on the CPU path"),
        "{small_render}"
    );
    // 2000 × 2000 × 1 sample: at the threshold.
    assert_eq!(traco::backend::AUTO_LAVAPIPE_PIXEL_SAMPLES, 4_000_000);
    let large = notice("2000");
    let want = if recent {
        "rendering on the GPU"
    } else {
        "rendering on the CPU path"
    };
    assert!(large.contains(want), "{large}");
}

/// A render killed however the test that started it ends: the render itself never does.
struct Killed(std::process::Child);

impl Drop for Killed {
    fn drop(&mut self) {
        let _ = self.0.kill();
        let _ = self.0.wait();
    }
}

/// Nested glass at depth 64 without pruning, on the CPU path, to `out`, its stderr piped.
fn endless_render(out: &Path, args: &[&str]) -> Killed {
    let scene = common::repo().join("scenes/stress/nested-glass.toml");
    let base = [
        "render",
        scene.to_str().unwrap(),
        "--max-depth",
        "64",
        "--min-weight",
        "0",
    ];
    let child = Command::new(env!("CARGO_BIN_EXE_traco"))
        .args(base)
        .args(["--backend", "cpu", "-o", out.to_str().unwrap()])
        .args(args)
        .stderr(std::process::Stdio::piped())
        .stdout(std::process::Stdio::null())
        .spawn()
        .expect("run traco");
    Killed(child)
}

/// A render whose ray tree has no bound (nested glass, depth 64, no pruning: up to 2⁶⁵ rays per
/// sample) is warned of before it starts; the warning names what bounds it. The render itself
/// is stopped as soon as the warning is read.
#[test]
fn a_render_that_cannot_finish_is_warned_of_before_it_starts() {
    use std::io::{BufRead, BufReader};
    let scene = common::repo().join("scenes/stress/nested-glass.toml");
    let mut child = endless_render(&temp_dir("never").join("never.png"), &[]);
    let first = BufReader::new(child.0.stderr.take().unwrap())
        .lines()
        .next()
        .and_then(Result::ok)
        .unwrap_or_default();
    drop(child);
    assert!(
        first.starts_with("warning: ") && first.contains("may not finish"),
        "{first}"
    );
    assert!(
        first.contains("--max-depth") && first.contains("years"),
        "{first}"
    );
    // `check` says it too, and the shipped scene as it is gets no warning.
    let o = traco(&["check", scene.to_str().unwrap()]);
    assert!(
        o.status.success() && !stderr(&o).contains("may not finish"),
        "{}",
        stderr(&o)
    );
    assert!(String::from_utf8_lossy(&o.stdout).contains("rays per sample"));
    // The warning names what the probe saw: trees beyond its cap.
    assert!(first.contains("ray trees passed 16384 rays"), "{first}");
    // Mirrors at depth 64 with an energy-adding material: hours by the bound, cleared by the
    // probe, which `check` reports.
    let mirrors = common::repo().join("scenes/stress/mirrors.toml");
    let o = traco(&["check", mirrors.to_str().unwrap()]);
    let out = String::from_utf8_lossy(&o.stdout);
    assert!(
        o.status.success() && !stderr(&o).contains("may not finish"),
        "{}",
        stderr(&o)
    );
    // The bound is the scene's worst case, as the library works it out (its rule is tested
    // beside it, in scene::work); here, that `check` prints it and the probe.
    let worst = traco::scene::WorstCase::of(&traco::scene::load_file(&mirrors).unwrap());
    let bound = format!("{:.3e} rays per sample", worst.rays_per_sample);
    assert!(worst.rays_per_sample > 1e5, "{bound}");
    assert!(
        out.contains(&bound) && out.contains("a probe of 1024 pixels traced"),
        "{bound}: {out}"
    );
}

/// The same endless render goes on saying that it runs: its coarse pass for the progress's row
/// weights ends (each tree counted to a cap), and while no piece of work finishes a progress line
/// still comes every second under `--progress json`, the same count of pixel samples with more
/// time elapsed. Killed, it leaves no image.
#[test]
fn an_endless_render_still_shows_that_it_runs() {
    use std::io::{BufRead, BufReader};
    let out = temp_dir("endless").join("never.png");
    let mut child = endless_render(&out, &["--threads", "1", "--progress", "json"]);
    let stderr = child.0.stderr.take().unwrap();
    let (send, lines) = std::sync::mpsc::channel();
    std::thread::spawn(move || {
        for line in BufReader::new(stderr).lines().map_while(Result::ok) {
            if send.send(line).is_err() {
                break;
            }
        }
    });
    // Progress lines by their count of pixel samples, until four share one.
    let mut same: std::collections::HashMap<u64, Vec<f64>> = Default::default();
    let deadline = std::time::Instant::now() + std::time::Duration::from_secs(90);
    let mut seen = Vec::new();
    while same.values().all(|t| t.len() < 4) {
        let left = deadline.saturating_duration_since(std::time::Instant::now());
        let Ok(line) = lines.recv_timeout(left) else {
            break;
        };
        let v: serde_json::Value = serde_json::from_str(&line).expect("a JSON line");
        if v["event"] == "progress" {
            assert!(v["fraction"].as_f64().unwrap() < 1.0, "{line}");
            let done = v["pixel_samples"].as_u64().unwrap();
            same.entry(done)
                .or_default()
                .push(v["elapsed_s"].as_f64().unwrap());
        }
        seen.push(line);
    }
    drop(child);
    let stalled = same.values().find(|t| t.len() >= 4);
    let Some(times) = stalled else {
        panic!("no four progress lines at one count: {seen:?}");
    };
    assert!(times.windows(2).all(|w| w[1] > w[0] + 0.5), "{times:?}");
    assert!(
        seen.iter().any(|l| l.contains("may not finish")),
        "{seen:?}"
    );
    assert!(!out.exists());
}

/// `traco bench`'s rows, as (backend, spp, Mrays/s), in the table's order.
fn bench_rows(table: &str) -> Vec<(String, u32, f64)> {
    table
        .lines()
        .filter(|l| l.starts_with("| cpu") || l.starts_with("| gpu"))
        .map(|l| {
            let cells: Vec<&str> = l.split('|').map(str::trim).collect();
            (
                cells[1].to_string(),
                cells[4].parse().unwrap(),
                cells[7].parse().unwrap(),
            )
        })
        .collect()
}

#[test]
fn bench_times_every_backend_and_sample_count_in_rounds() {
    let dir = temp_dir("bench");
    let scene = write(&dir, "s.toml", &small());
    let out = dir.join("bench.md");
    let bench = |args: &[&str]| traco(&[&["bench", scene.to_str().unwrap()], args].concat());
    let o = bench(&[
        "--width",
        "16",
        "--height",
        "12",
        "--samples",
        "1,4",
        "--runs",
        "2",
        "--backends",
        "cpu,gpu",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let table = String::from_utf8_lossy(&o.stdout);
    assert!(table.contains("median of 2 warm runs"), "{table}");
    assert!(table.contains("in rounds"), "{table}");
    let written = std::fs::read_to_string(&out).unwrap();
    assert_eq!(written.trim_end(), table.trim_end());
    let rows = bench_rows(&table);
    let order: Vec<(&str, u32)> = rows.iter().map(|(b, n, _)| (b.as_str(), *n)).collect();
    // Rows stay grouped by backend, though the runs went in rounds over them.
    assert_eq!(order, [("cpu", 1), ("cpu", 4), ("gpu", 1), ("gpu", 4)]);
    // The device is named as the adapter names itself; the CPU path has no traversal.
    for row in table.lines().filter(|l| l.starts_with("| cpu")) {
        assert_eq!(row.split('|').nth(3).map(str::trim), Some("–"), "{row}");
    }
    assert!(
        table.contains("(LLVM ") || !table.contains("llvmpipe"),
        "{table}"
    );
    assert!(rows.iter().all(|r| r.2 > 0.0), "{table}");
    // The parser sees a row out of place (negative control).
    let mut lines: Vec<&str> = table.lines().collect();
    let first = lines.iter().position(|l| l.starts_with("| cpu")).unwrap();
    lines.swap(first, first + 2);
    assert_ne!(bench_rows(&lines.join("\n")), rows);
    assert!(refused(&bench(&["--runs", "0"])).contains("--runs"));
    // Counts are refused by their flags' own rules, negative ones too.
    for (flag, value, rule) in [
        ("--samples", "1,0", "samples must be in 1..=65536, not 0"),
        ("--height", "0", "width and height must be in 1..=16384"),
        ("--width", "-1", "--width <WIDTH>': -1 is not in 1..=16384"),
        ("--runs", "-2", "--runs <RUNS>': -2 is not in 1..=1000"),
    ] {
        let e = refused(&bench(&[flag, value]));
        assert!(e.contains(rule), "{flag} {value}: {e}");
    }
    // A table over the scene would lose it; a traversal asked of the CPU path alone would be
    // timed as another.
    let e = refused(&bench(&["--out", scene.to_str().unwrap()]));
    assert!(e.contains("is one of the files the scene reads"), "{e}");
    assert!(std::fs::read_to_string(&scene)
        .unwrap()
        .starts_with("[render]"));
    let e = refused(&bench(&["--backends", "cpu", "--traversal", "hardware"]));
    assert!(e.contains("--traversal is the GPU path's"), "{e}");
    let e = refused(&bench(&["--backends", "cpu", "--no-specialize"]));
    assert!(e.contains("--no-specialize is the GPU path's"), "{e}");
    // A list naming one thing twice would time it twice.
    for (flag, list, what) in [
        ("--samples", "1,4,1", "--samples names 1 twice"),
        ("--backends", "cpu,cpu", "--backends names cpu twice"),
        (
            "--traversal",
            "software,software",
            "--traversal names software twice",
        ),
    ] {
        let e = refused(&bench(&[flag, list]));
        assert!(e.contains(what), "{flag} {list}: {e}");
    }
    // A count the scene's sampler cannot take (the grid's are squares) says which timed it.
    let grid = write(
        &dir,
        "grid.toml",
        &small().replace("height = 12\n", "height = 12\nsampler = \"grid\"\n"),
    );
    let o = traco(&[
        "bench",
        grid.to_str().unwrap(),
        "--width",
        "16",
        "--height",
        "12",
        "--samples",
        "4,5",
        "--backends",
        "cpu",
        "--runs",
        "1",
    ]);
    let table = String::from_utf8_lossy(&o.stdout);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(
        table.contains("| 4 |") && table.contains("| 5 (uniform) |"),
        "{table}"
    );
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
    let o = Command::new("sh")
        .arg("-c")
        .arg("ulimit -v 3000000 && exec \"$0\" render \"$1\" --backend cpu -o \"$2\"")
        .arg(env!("CARGO_BIN_EXE_traco"))
        .arg(&scene)
        .arg(&out)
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

/// An output name as long as the file system allows (255 bytes) is written, through a
/// temporary of its own bounded name; a longer one is refused before any work, nothing left.
#[test]
fn the_longest_output_name_is_written_and_a_longer_one_refused_first() {
    let dir = temp_dir("long-name");
    let scene = write(&dir, "s.toml", &small());
    let longest = dir.join(format!("{}.png", "a".repeat(251)));
    let o = render(&scene, &longest, &["--backend", "cpu"]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(longest.exists());
    let too_long = dir.join(format!("{}.png", "b".repeat(252)));
    let e = refused(&render(&scene, &too_long, &["--backend", "cpu"]));
    assert!(
        e.contains("cannot write in") && e.contains("too long"),
        "{e}"
    );
    let mut left: Vec<String> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|f| f.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    left.sort();
    assert_eq!(
        left,
        [longest.file_name().unwrap().to_str().unwrap(), "s.toml"]
    );
}

/// `compare` reads any image it decodes, told by its contents (a JPEG as sRGB, as a PNG is),
/// and images of different sizes are refused naming both files.
#[test]
fn compare_reads_a_jpeg_and_names_both_files_of_different_sizes() {
    let dir = temp_dir("compare-jpeg");
    let jpeg = dir.join("a.jpg");
    image::RgbImage::from_pixel(4, 4, image::Rgb([120, 60, 30]))
        .save(&jpeg)
        .unwrap();
    let o = traco(&["compare", jpeg.to_str().unwrap(), jpeg.to_str().unwrap()]);
    assert!(o.status.success(), "{}", stderr(&o));
    let png = dir.join("b.png");
    image::RgbImage::from_pixel(5, 4, image::Rgb([120, 60, 30]))
        .save(&png)
        .unwrap();
    let e = refused(&traco(&[
        "compare",
        jpeg.to_str().unwrap(),
        png.to_str().unwrap(),
    ]));
    assert!(
        e.contains("a.jpg is 4x4") && e.contains("b.png is 5x4"),
        "{e}"
    );
}
