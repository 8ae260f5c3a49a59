//! Pieces of a frame: a crop, and every tile of a split, hold the whole render's bits, on both
//! paths and with every sampler (the adaptive one looks at neighbours: a halo keeps its
//! decisions).

mod common;
use common::{capped, load_small, stderr, temp_dir, traco};
use std::ffi::OsStr;
use traco::film::Film;
use traco::piece::{self, Crop};
use traco::scene::SamplerKind;
use traco::{Backend, RenderOptions, Scene};

fn render(scene: &Scene, backend: Backend, crop: Option<Crop>) -> Film {
    let options = RenderOptions {
        crop,
        ..Default::default()
    };
    let out = traco::render(scene, backend, &options, &|_| {}).expect("render");
    assert_eq!(
        out.crop,
        crop.unwrap_or(Crop::whole(scene.render.width, scene.render.height))
    );
    out.film
}

/// The pixels of `crop` cut out of `whole`.
fn cut(whole: &Film, crop: &Crop) -> Vec<[u32; 3]> {
    (crop.y0..crop.y1)
        .flat_map(|y| (crop.x0..crop.x1).map(move |x| (x, y)))
        .map(|(x, y)| whole.get(x, y).map(f32::to_bits))
        .collect()
}

fn bits(film: &Film) -> Vec<[u32; 3]> {
    film.pixels.iter().map(|p| p.map(f32::to_bits)).collect()
}

#[test]
fn crops_and_tiles_hold_the_whole_renders_bits_on_both_paths_with_every_sampler() {
    let base = load_small(&common::repo().join("scenes/showcase.toml"), 96);
    let cases = [
        (SamplerKind::Uniform, 3),
        (SamplerKind::Stratified, 4),
        (SamplerKind::Grid, 9),
        (SamplerKind::Adaptive, 16),
    ];
    let odd = Crop {
        x0: 13,
        y0: 7,
        x1: 61,
        y1: 40,
    };
    for (sampler, samples) in cases {
        let mut scene = base.clone();
        scene.render.sampler = sampler;
        scene.render.samples = samples;
        let backends: &[Backend] = &[Backend::Cpu, Backend::Gpu];
        for &backend in backends {
            let whole = render(&scene, backend, None);
            let mut pieces = piece::bands(&scene, 3).unwrap();
            pieces.push(odd);
            for crop in pieces {
                let part = render(&scene, backend, Some(crop));
                assert_eq!((part.width, part.height), (crop.width(), crop.height()));
                assert!(
                    bits(&part) == cut(&whole, &crop),
                    "{sampler:?} on {backend:?}: crop {crop} differs from the whole render"
                );
            }
            // Negative control: the same comparison sees a crop one pixel off.
            let shifted = Crop {
                x0: odd.x0 + 1,
                x1: odd.x1 + 1,
                ..odd
            };
            assert!(bits(&render(&scene, backend, Some(odd))) != cut(&whole, &shifted));
        }
    }
}

#[test]
fn a_crop_outside_the_image_is_an_error() {
    let scene = load_small(&common::repo().join("scenes/showcase.toml"), 32);
    for backend in [Backend::Cpu, Backend::Gpu] {
        let options = RenderOptions {
            crop: Some(Crop {
                x0: 0,
                y0: 0,
                x1: 33,
                y1: 5,
            }),
            ..Default::default()
        };
        let e = traco::render(&scene, backend, &options, &|_| {})
            .err()
            .expect("refused");
        assert!(e.to_string().contains("outside"), "{e}");
    }
}

/// `traco render --tile I/N` for every I, then `traco merge`: the bytes of the whole render, in
/// PNG and EXR. Pieces of another render, overlapping pieces, a missing piece, a file that is
/// not a piece: exit 2, one line saying why, and nothing written.
#[test]
fn tiles_merge_to_the_whole_renders_bytes_and_bad_sets_are_refused() {
    let dir = temp_dir("merge");
    let scene = common::repo().join("scenes/showcase.toml");
    let scene = scene.to_str().unwrap();
    let size = [
        "--width",
        "96",
        "--height",
        "54",
        "--samples",
        "4",
        // A sampler that draws by the seed (the showcase's own grid draws nothing).
        "--sampler",
        "stratified",
        "--quiet",
    ];
    let path = |name: &str| dir.join(name).to_str().unwrap().to_string();
    let render = |extra: &[&str], out: &str| {
        let mut args = vec!["render", scene, "--backend", "cpu", "-o"];
        let out = path(out);
        args.push(&out);
        args.extend(size);
        args.extend(extra);
        let o = traco(&args);
        assert!(o.status.success(), "{}", stderr(&o));
    };
    render(&[], "whole.exr");
    render(&[], "whole.png");
    let pieces: Vec<String> = (0..3)
        .map(|i| {
            let name = format!("t{i}.exr");
            render(&["--tile", &format!("{i}/3")], &name);
            path(&name)
        })
        .collect();
    for ext in ["exr", "png"] {
        let out = path(&format!("merged.{ext}"));
        let mut args = vec!["merge", "-o", &out];
        args.extend(pieces.iter().map(String::as_str));
        let o = traco(&args);
        assert!(o.status.success(), "{}", stderr(&o));
        assert_eq!(
            std::fs::read(path(&format!("whole.{ext}"))).unwrap(),
            std::fs::read(&out).unwrap(),
            "merged.{ext} differs from whole.{ext}"
        );
    }

    // A setting that changes no pixel under this sampler (the adaptive sampler's threshold)
    // does not keep a piece from its frame.
    render(
        &["--tile", "1/3", "--adaptive-threshold", "0.1"],
        "threshold.exr",
    );
    let out = path("merged-threshold.exr");
    let threshold = path("threshold.exr");
    let o = traco(&["merge", "-o", &out, &pieces[0], &threshold, &pieces[2]]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert_eq!(
        std::fs::read(path("whole.exr")).unwrap(),
        std::fs::read(&out).unwrap()
    );

    // Under the grid sampler, which draws nothing, pieces rendered with different seeds are
    // pieces of one frame: the split (by a probe of the rows' cost) does not follow the seed.
    let grid = |extra: &[&str], out: &str| {
        let out = path(out);
        let mut args = vec!["render", scene, "--backend", "cpu", "--sampler", "grid"];
        args.extend([
            "--width",
            "64",
            "--height",
            "36",
            "--samples",
            "4",
            "--quiet",
            "-o",
        ]);
        args.push(&out);
        args.extend(extra);
        let o = traco(&args);
        assert!(o.status.success(), "{}", stderr(&o));
        out
    };
    let whole_grid = grid(&[], "grid.exr");
    let seeded: Vec<String> = (0..3)
        .map(|i| {
            let seed = (7 * i + 5).to_string();
            grid(
                &["--tile", &format!("{i}/3"), "--seed", &seed],
                &format!("g{i}.exr"),
            )
        })
        .collect();
    let out = path("merged-grid.exr");
    let mut args = vec!["merge", "-o", out.as_str()];
    args.extend(seeded.iter().map(String::as_str));
    let o = traco(&args);
    assert!(o.status.success(), "{}", stderr(&o));
    assert_eq!(
        std::fs::read(&whole_grid).unwrap(),
        std::fs::read(&out).unwrap()
    );

    // A crop to PNG is the crop as a small image, for previews.
    render(&["--crop", "10,5,40,25"], "preview.png");
    let preview = image::open(path("preview.png")).unwrap();
    assert_eq!((preview.width(), preview.height()), (30, 20));

    // Bad sets of pieces.
    render(&["--tile", "1/3", "--seed", "7"], "other-seed.exr");
    // The same piece from the GPU path: bits of another renderer.
    let gpu_piece = path("gpu-t1.exr");
    let mut args = vec![
        "render",
        scene,
        "--backend",
        "gpu",
        "--tile",
        "1/3",
        "-o",
        &gpu_piece,
    ];
    args.extend(size);
    assert!(traco(&args).status.success());
    render(&["--crop", "0,10,96,30"], "overlap.exr");
    std::fs::write(path("corrupt.exr"), b"not an exr").unwrap();
    // A piece whose copy stopped part way, and one that never began.
    let whole_piece = std::fs::read(&pieces[1]).unwrap();
    std::fs::write(path("cut.exr"), &whole_piece[..whole_piece.len() / 2]).unwrap();
    std::fs::write(path("empty.exr"), b"").unwrap();
    let (cut, empty) = (path("cut.exr"), path("empty.exr"));
    // Another spelling of t1.exr (`.` would be read away as a path's component).
    let up = dir.file_name().unwrap().to_str().unwrap();
    let same = format!("{}/../{up}/t1.exr", dir.display());
    let linked = path("linked.exr");
    std::fs::hard_link(&pieces[1], &linked).unwrap();
    let png_piece = path("whole.png");
    // An EXR of another writer: told by its header, without decoding its pixels.
    let foreign = path("foreign.exr");
    image::Rgb32FImage::from_pixel(96, 54, image::Rgb([0.25; 3]))
        .save(&foreign)
        .unwrap();
    let (overlap, other_seed, corrupt) = (
        path("overlap.exr"),
        path("other-seed.exr"),
        path("corrupt.exr"),
    );
    let cases: [(&str, Vec<&str>, &str); 12] = [
        (
            "one file by a hard link",
            vec![&pieces[0], &pieces[1], &linked, &pieces[2]],
            "linked.exr are one file, named twice",
        ),
        (
            "cut short",
            vec![&pieces[0], &cut, &pieces[2]],
            "cut.exr: not a readable EXR piece (cut short or damaged: its ",
        ),
        (
            "empty",
            vec![&pieces[0], &empty],
            "empty.exr: not an EXR piece: the file is empty",
        ),
        (
            "named twice",
            vec![&pieces[0], &pieces[1], &pieces[1], &pieces[2]],
            "t1.exr is named twice",
        ),
        (
            "one file by two names",
            vec![&pieces[0], &pieces[1], &same, &pieces[2]],
            "are one file, named twice",
        ),
        (
            "another renderer",
            vec![&pieces[0], &gpu_piece, &pieces[2]],
            "renderer: cpu",
        ),
        ("missing", vec![&pieces[0], &pieces[2]], "in no piece"),
        (
            "overlap",
            vec![&pieces[0], &pieces[1], &pieces[2], &overlap],
            "overlap",
        ),
        (
            "other settings",
            vec![&pieces[0], &other_seed, &pieces[2]],
            // The field that differs, not the whole settings line.
            "different renders: `seed: ",
        ),
        (
            "corrupt",
            vec![&pieces[0], &corrupt],
            "not a readable EXR piece",
        ),
        ("not a piece", vec![&png_piece], "not a readable EXR piece"),
        (
            "another writer's EXR",
            vec![&pieces[0], &foreign],
            "foreign.exr: no `traco` attribute: not a piece rendered by traco",
        ),
    ];
    for (what, files, why) in cases {
        let out = path("bad.png");
        let mut args = vec!["merge", "-o", out.as_str()];
        args.extend(files);
        let o = traco(&args);
        assert_eq!(o.status.code(), Some(2), "{what}: {}", stderr(&o));
        assert!(stderr(&o).contains(why), "{what}: {}", stderr(&o));
        assert_eq!(stderr(&o).lines().count(), 1, "{what}: {}", stderr(&o));
        assert!(!dir.join("bad.png").exists(), "{what} wrote a file");
    }
    // An output that is one of the pieces is refused, and the piece is left as it was.
    let before = std::fs::read(&pieces[0]).unwrap();
    let mut args = vec!["merge", "-o", pieces[0].as_str()];
    args.extend(pieces.iter().map(String::as_str));
    let o = traco(&args);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("is one of the pieces"),
        "{}",
        stderr(&o)
    );
    assert_eq!(std::fs::read(&pieces[0]).unwrap(), before);
}

/// Pieces of another scene are refused: the fingerprint covers the scene file and its meshes.
#[test]
fn pieces_of_another_scene_are_refused() {
    let dir = temp_dir("scenes");
    let text = std::fs::read_to_string(common::repo().join("scenes/showcase.toml")).unwrap();
    std::fs::create_dir_all(dir.join("meshes")).unwrap();
    for entry in std::fs::read_dir(common::repo().join("scenes/meshes")).unwrap() {
        let entry = entry.unwrap();
        std::fs::copy(entry.path(), dir.join("meshes").join(entry.file_name())).unwrap();
    }
    let a = dir.join("a.toml");
    let b = dir.join("b.toml");
    std::fs::write(&a, &text).unwrap();
    // The same scene but one number: a different fingerprint.
    std::fs::write(&b, text.replacen("fov = ", "fov = 1", 1)).unwrap();
    let fingerprint = |p: &std::path::Path| traco::load_file(p).unwrap().fingerprint;
    let before = fingerprint(&a);
    assert_ne!(before, fingerprint(&b));
    // A mesh file it loads changed: another fingerprint too.
    let obj = dir.join("meshes/icosahedron.obj");
    let mut mesh = std::fs::read_to_string(&obj).unwrap();
    mesh.push_str("# edited\n");
    std::fs::write(&obj, mesh).unwrap();
    assert_ne!(before, fingerprint(&a));
    let piece = |scene: &std::path::Path, tile: &str, out: &str| {
        let out = dir.join(out);
        let o = traco(&[
            "render",
            scene.to_str().unwrap(),
            "--backend",
            "cpu",
            "--width",
            "32",
            "--height",
            "18",
            "--tile",
            tile,
            "-o",
            out.to_str().unwrap(),
            "--quiet",
        ]);
        assert!(o.status.success(), "{}", stderr(&o));
        out
    };
    let (p0, p1) = (piece(&a, "0/2", "a0.exr"), piece(&b, "1/2", "b1.exr"));
    let out = dir.join("ab.exr");
    let o = traco(&[
        "merge",
        p0.to_str().unwrap(),
        p1.to_str().unwrap(),
        "-o",
        out.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("scene: "), "{}", stderr(&o));
    assert!(!out.exists());
}

/// `--progress json`: every line of stderr is a JSON object; the fractions rise to 1 and a
/// summary object ends it; each line's eta extrapolates the progress so far.
#[test]
fn json_progress_lines_parse_reach_one_and_extrapolate_the_eta() {
    let dir = temp_dir("json");
    let out = dir.join("p.png");
    let scene = common::repo().join("scenes/showcase.toml");
    // The showcase's JSON log at this size, each line parsed.
    let json_log = |args: &[&str]| -> Vec<serde_json::Value> {
        let (s, o) = (scene.to_str().unwrap(), out.to_str().unwrap());
        let base = ["render", s, "--progress", "json", "-o", o, "--samples"];
        let o = traco(&[&base[..], args].concat());
        assert!(o.status.success(), "{}", stderr(&o));
        stderr(&o)
            .lines()
            .map(|l| serde_json::from_str(l).unwrap_or_else(|e| panic!("{l:?}: {e}")))
            .collect()
    };
    let lines = json_log(&[
        "16",
        "--backend",
        "cpu",
        "--width",
        "640",
        "--height",
        "360",
    ]);
    let progress: Vec<&serde_json::Value> =
        lines.iter().filter(|l| l["event"] == "progress").collect();
    let fractions: Vec<f64> = progress
        .iter()
        .map(|l| l["fraction"].as_f64().unwrap())
        .collect();
    assert!(fractions.windows(2).all(|f| f[0] <= f[1]), "{fractions:?}");
    assert_eq!(fractions.last(), Some(&1.0));
    let done = lines.last().unwrap();
    assert_eq!(done["event"], "done");
    assert_eq!(done["rays"]["camera"], 640 * 360 * 16);
    // The eta extrapolates the rate since the first piece of work: (elapsed − started) ×
    // (1 − fraction) / (fraction − started_fraction) on every line (a check of the time it
    // predicts would fail on a machine shared with other work).
    let total = done["seconds"].as_f64().unwrap();
    let early: Vec<&&serde_json::Value> = progress
        .iter()
        .filter(|l| l["fraction"].as_f64() < Some(1.0))
        .collect();
    assert!(
        total < 1.5 || !early.is_empty(),
        "a render of {total:.1} s wrote no progress line before its end"
    );
    let mut checked = 0;
    for l in early {
        let (f, elapsed) = (
            l["fraction"].as_f64().unwrap(),
            l["elapsed_s"].as_f64().unwrap(),
        );
        // Null before the first piece of work is done, and the eta with them.
        let (Some(started), Some(f0)) = (l["started_s"].as_f64(), l["started_fraction"].as_f64())
        else {
            assert!(
                l["started_s"].is_null() && l["started_fraction"].is_null(),
                "{l}"
            );
            assert!(l["eta_s"].is_null(), "{l}");
            continue;
        };
        assert!(started <= elapsed && f0 <= f && f0 < 1.0, "{l}");
        // Unknown (null) while the first piece of work is all there is.
        if f == f0 {
            assert!(l["eta_s"].is_null(), "{l}");
            continue;
        }
        let eta = l["eta_s"].as_f64().unwrap();
        let want = (elapsed - started) * (1.0 - f) / (f - f0);
        assert!((eta - want).abs() < 1e-9 * (1.0 + eta), "{l}");
        // elapsed counts from before the render (the rows' cost estimate comes first).
        assert!(elapsed <= total + 1.0, "{l} after a render of {total} s");
        checked += 1;
    }
    // A line a second: a render of seconds has lines after its second piece of work, whose
    // eta the formula above checked.
    assert!(
        total < 2.5 || checked > 0,
        "no eta checked in a render of {total:.1} s"
    );
    // One clock for the lines and the summary under `auto` too, whose choice of backend (tens
    // of milliseconds probing the adapters) is part of the render's time: the last line's
    // elapsed is not past the summary's seconds (the reporter starts a moment before the render).
    let lines = json_log(&["1", "--width", "16", "--height", "9"]);
    let last = lines.iter().rfind(|l| l["event"] == "progress").unwrap();
    let done = lines.last().unwrap();
    let (elapsed, seconds) = (
        last["elapsed_s"].as_f64().unwrap(),
        done["seconds"].as_f64().unwrap(),
    );
    assert!(elapsed <= seconds + 0.01, "{last} then {done}");
}

/// A farm's log under `--progress json` parses line by line to its end: a tile's rows, `auto`'s
/// notice, a scene's warnings and an error are objects too. `--quiet` keeps only warnings,
/// notices and errors: no piece line and no summary.
#[test]
fn a_json_log_is_json_to_its_last_line_and_quiet_is_quiet() {
    let dir = temp_dir("json-log");
    // An unused texture is warned of.
    let scene = dir.join("s.toml");
    let text = "[render]\nwidth = 96\nheight = 54\n".to_string()
        + &common::camera("[0.0, 0.0, 3.0]", "[0.0, 0.0, 0.0]")
        + &common::light("[1.0, 2.0, 3.0]")
        + &common::sphere("[0.0, 0.0, 0.0]", "1.0")
        + "\n[textures.unused]\ntype = \"checker\"\n";
    std::fs::write(&scene, text).unwrap();
    let run = |extra: &[&str], out: &str| {
        let out = dir.join(out);
        let mut args = vec![
            "render",
            scene.to_str().unwrap(),
            "--width",
            "96",
            "--height",
            "54",
            "--samples",
            "1",
            "--tile",
            "1/4",
            "-o",
            out.to_str().unwrap(),
        ];
        args.extend(extra);
        traco(&args)
    };
    let events = |o: &std::process::Output| -> Vec<String> {
        stderr(o)
            .lines()
            .map(|l| {
                let v: serde_json::Value =
                    serde_json::from_str(l).unwrap_or_else(|e| panic!("{l:?}: {e}"));
                v["event"].as_str().unwrap().to_string()
            })
            .collect()
    };
    let o = run(&["--progress", "json"], "p.exr");
    assert!(o.status.success(), "{}", stderr(&o));
    let e = events(&o);
    for kind in ["warning", "piece", "notice", "progress", "done"] {
        assert!(e.iter().any(|k| k == kind), "no {kind} in {e:?}");
    }
    assert_eq!(e.last().map(String::as_str), Some("done"));
    // An error, too, is an object: exit 2 and one line.
    for bad in ["--sampler=adaptive", "--frobnicate"] {
        let o = run(&["--progress", "json", bad], "q.exr");
        assert_eq!(o.status.code(), Some(2), "{bad}");
        assert_eq!(events(&o), ["error"], "{bad}");
    }
    // Negative control: the plain log is not JSON.
    let o = run(&["--progress", "plain"], "r.exr");
    assert!(stderr(&o).lines().any(|l| l.starts_with("piece: tile 1/4")));
    assert!(serde_json::from_str::<serde_json::Value>(stderr(&o).lines().next().unwrap()).is_err());
    // Quiet keeps a JSON log JSON: only its warnings and notices, each an object.
    let o = run(&["--quiet", "--progress", "json"], "t.exr");
    assert!(o.status.success(), "{}", stderr(&o));
    let e = events(&o);
    assert!(e.iter().any(|k| k == "warning"), "{e:?}");
    assert!(e.iter().all(|k| k == "warning" || k == "notice"), "{e:?}");
    let o = run(&["--quiet", "--progress", "json", "--frobnicate"], "u.exr");
    assert_eq!(events(&o), ["error"]);
    let o = run(&["--quiet"], "s.exr");
    assert!(o.status.success(), "{}", stderr(&o));
    let log = stderr(&o);
    let kinds: Vec<&str> = log.lines().map(|l| l.split(':').next().unwrap()).collect();
    assert!(kinds.contains(&"warning"), "{}", stderr(&o));
    assert!(
        kinds.iter().all(|k| *k == "warning" || *k == "notice"),
        "{}",
        stderr(&o)
    );
}

/// One machine, several processes: the pieces with `xargs -P` as docs/FARM.md shows, merged,
/// equal to the whole render byte for byte.
#[test]
fn pieces_rendered_by_xargs_in_parallel_merge_to_the_whole_render() {
    let dir = temp_dir("xargs");
    let scene = common::repo().join("scenes/instancing.toml");
    let traco_bin = env!("CARGO_BIN_EXE_traco");
    let settings = "--width 120 --height 68 --backend cpu --threads 1 --quiet";
    let script = format!(
        "set -e; cd '{dir}'; \
         seq 0 3 | xargs -P 4 -I{{}} '{traco_bin}' render '{scene}' --tile {{}}/4 {settings} -o piece-{{}}.exr; \
         '{traco_bin}' merge piece-*.exr -o frame.png; \
         '{traco_bin}' render '{scene}' {settings} -o whole.png",
        dir = dir.display(),
        scene = scene.display(),
    );
    let o = std::process::Command::new("sh")
        .args(["-c", &script])
        .output()
        .expect("sh");
    assert!(o.status.success(), "{}", stderr(&o));
    assert_eq!(
        std::fs::read(dir.join("frame.png")).unwrap(),
        std::fs::read(dir.join("whole.png")).unwrap()
    );
}

/// The Slurm submitter refuses the options its render script sets for each piece before it
/// queues anything (every task would fail on its own), and names the one given; another option
/// is passed on to the array job (a stand-in `sbatch` records what it is asked).
#[test]
fn the_slurm_submitter_refuses_the_options_each_piece_is_given() {
    let dir = temp_dir("submit");
    let submit = common::repo().join("examples/slurm/submit.sh");
    let scene = common::repo().join("scenes/showcase.toml");
    let bin = dir.join("bin");
    std::fs::create_dir_all(&bin).unwrap();
    let sbatch = bin.join("sbatch");
    std::fs::write(
        &sbatch,
        "#!/bin/sh\necho \"$@\" >> \"$SBATCH_LOG\"\necho 42\n",
    )
    .unwrap();
    use std::os::unix::fs::PermissionsExt;
    std::fs::set_permissions(&sbatch, std::fs::Permissions::from_mode(0o755)).unwrap();
    let log = dir.join("sbatch.log");
    let run = |option: &[&str]| {
        let out = dir.join("out");
        std::process::Command::new("bash")
            .arg(&submit)
            .args([
                scene.to_str().unwrap(),
                "4",
                out.to_str().unwrap(),
                "frame.png",
            ])
            .args(option)
            .env("PATH", format!("{}:/usr/bin:/bin", bin.display()))
            .env("SBATCH_LOG", &log)
            .output()
            .expect("bash")
    };
    for option in [
        &["--threads", "2"][..],
        &["--progress", "plain"],
        &["--tile=0/2"],
        &["-o", "x.exr"],
    ] {
        let o = run(option);
        let err = stderr(&o);
        assert_eq!(o.status.code(), Some(2), "{option:?}: {err}");
        let name = option[0].split('=').next().unwrap();
        assert!(
            err.contains(&format!(
                "submit.sh: {name} is set by render.sbatch for each piece"
            )),
            "{err}"
        );
        assert!(!dir.join("out").exists(), "{option:?}: OUTDIR made");
        assert!(!log.exists(), "{option:?}: sbatch called");
    }
    // The control: --backend passes on to the array job, and the merge waits for it.
    let o = run(&["--backend", "cpu"]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert_eq!(String::from_utf8_lossy(&o.stdout).trim(), "42 42");
    let calls = std::fs::read_to_string(&log).unwrap();
    let calls: Vec<&str> = calls.lines().collect();
    assert_eq!(calls.len(), 2, "{calls:?}");
    assert!(
        calls[0].starts_with("--parsable --array=0-3 ") && calls[0].ends_with(" --backend cpu"),
        "{}",
        calls[0]
    );
    assert!(calls[1].contains("--dependency=afterok:42"), "{}", calls[1]);
}

/// Provenance is compared line for line, all of it: a piece that says less than another is of
/// another render. A frame larger than traco renders is refused, not allocated.
#[test]
fn merge_compares_the_whole_provenance_and_bounds_the_frame() {
    use traco::film::Framing;
    use traco::merge::{merge, read_piece};
    let dir = temp_dir("provenance");
    let film = Film::new(4, 2);
    let piece = |name: &str, crop: Crop, provenance: String, frame: (u32, u32)| {
        let path = dir.join(name);
        film.write_framed(
            &path,
            &Framing {
                frame,
                crop,
                provenance: Some(provenance),
            },
        )
        .unwrap();
        path
    };
    let top = Crop {
        x0: 0,
        y0: 0,
        x1: 4,
        y1: 2,
    };
    let bottom = Crop {
        x0: 0,
        y0: 2,
        x1: 4,
        y1: 4,
    };
    let full = "traco: 0.1.0\nscene: 1\nsettings: s\nrenderer: cpu\n";
    let a = piece("a.exr", top, format!("{full}piece: {top}"), (4, 4));
    let b = piece("b.exr", bottom, format!("{full}piece: {bottom}"), (4, 4));
    let bare = piece("bare.exr", bottom, format!("piece: {bottom}"), (4, 4));
    let read = |p: &std::path::Path| read_piece(p).unwrap();
    assert!(merge(&[read(&a), read(&b)]).is_ok());
    let e = merge(&[read(&a), read(&bare)]).err().unwrap();
    assert!(e.contains("different renders"), "{e}");
    let e = merge(&[read(&bare), read(&a)]).err().unwrap();
    assert!(e.contains("different renders"), "{e}");
    let huge = piece(
        "huge.exr",
        top,
        format!("{full}piece: {top}"),
        (1_000_000, 4),
    );
    let e = read_piece(&huge).err().unwrap();
    assert!(e.contains("beyond"), "{e}");
}

/// Pixels in no piece are told from the pieces' rectangles, before the frame's film is made: a
/// piece of one pixel of a 16384² frame is refused in one line under a 1.5 GB address-space cap
/// (the frame's film alone would take 3 GiB), and the first and last pixels missing are found
/// across rows and between pieces.
#[test]
fn missing_pixels_are_told_before_the_frames_film_is_made() {
    use traco::film::Framing;
    use traco::merge::{merge, read_piece};
    let dir = temp_dir("missing-before-film");
    let provenance = "traco: 0.1.0\nscene: 1\nsettings: s\nrenderer: cpu\n";
    let piece = |name: &str, (x0, y0, x1, y1): (u32, u32, u32, u32), frame: (u32, u32)| {
        let path = dir.join(name);
        let crop = Crop { x0, y0, x1, y1 };
        let framing = Framing {
            frame,
            crop,
            provenance: Some(format!("{provenance}piece: {crop}")),
        };
        let film = Film::new(x1 - x0, y1 - y0);
        film.write_framed(&path, &framing).unwrap();
        path
    };
    // A 4×4 frame without (2, 1) and (1, 3).
    let parts = [
        ("a.exr", (0, 0, 4, 1)),
        ("b.exr", (0, 1, 2, 2)),
        ("c.exr", (3, 1, 4, 2)),
        ("d.exr", (0, 2, 4, 3)),
        ("e.exr", (0, 3, 1, 4)),
        ("f.exr", (2, 3, 4, 4)),
    ];
    let pieces: Vec<_> = parts
        .iter()
        .map(|(name, crop)| read_piece(&piece(name, *crop, (4, 4))).unwrap())
        .collect();
    let e = merge(&pieces).err().unwrap();
    assert!(
        e.contains("2 pixel(s) of the 4x4 frame are in no piece, from (2, 1) to (1, 3)"),
        "{e}"
    );
    // Negative control: the two missing pixels given, the frame merges.
    let mut all = pieces;
    all.push(read_piece(&piece("g.exr", (2, 1, 3, 2), (4, 4))).unwrap());
    all.push(read_piece(&piece("h.exr", (1, 3, 2, 4), (4, 4))).unwrap());
    assert!(merge(&all).is_ok());

    let corner = piece("corner.exr", (0, 0, 1, 1), (16384, 16384));
    let merged = dir.join("m.png");
    // One reading thread: a many-core host's thread stacks stay out of the cap.
    let args = [
        OsStr::new("merge"),
        OsStr::new("-o"),
        merged.as_os_str(),
        corner.as_os_str(),
    ];
    let o = capped(1_500_000, &args)
        .env("RAYON_NUM_THREADS", "1")
        .output()
        .unwrap();
    let e = stderr(&o);
    assert_eq!(o.status.code(), Some(2), "{e}");
    assert_eq!(e.lines().count(), 1, "{e}");
    assert!(
        e.contains("268435455 pixel(s) of the 16384x16384 frame are in no piece, from (1, 0) to (16383, 16383)"),
        "{e}"
    );
    assert!(!merged.exists());
}

/// `traco merge` under any cap of its address space merges or is refused in one line (exit 2)
/// by what it could not allocate, asked first: a piece's pixels, from its header, with the
/// decoder's buffers beside them, then the frame's film. Never an abort inside the EXR decoder,
/// as a 4096×2048 piece under `ulimit -v 400000` was. Two halves of a 4096² frame, caps from 300
/// to 800 MB.
#[test]
fn a_merge_under_a_memory_cap_merges_or_is_refused_in_one_line() {
    let dir = temp_dir("merge-memory");
    let scene = dir.join("s.toml");
    let text = "[render]\nwidth = 16\nheight = 12\n".to_string()
        + &common::camera("[0.0, 0.0, 3.0]", "[0.0, 0.0, 0.0]")
        + &common::light("[1.0, 2.0, 3.0]")
        + &common::sphere("[0.0, 0.0, 0.0]", "1.0");
    std::fs::write(&scene, text).unwrap();
    let pieces: Vec<_> = (0..2).map(|i| dir.join(format!("p{i}.exr"))).collect();
    for (i, p) in pieces.iter().enumerate() {
        let o = traco(&[
            "render",
            scene.to_str().unwrap(),
            "--width",
            "4096",
            "--height",
            "4096",
            "--samples",
            "1",
            "--backend",
            "cpu",
            "--quiet",
            "--tile",
            &format!("{i}/2"),
            "-o",
            p.to_str().unwrap(),
        ]);
        assert!(o.status.success(), "{}", stderr(&o));
    }
    let merged = dir.join("m.exr");
    let mut seen = std::collections::BTreeSet::new();
    for cap in (300..=800).step_by(50) {
        let _ = std::fs::remove_file(&merged);
        // One reading thread: a many-core host's thread stacks stay out of the cap.
        let args = ["merge".as_ref(), "-o".as_ref(), merged.as_os_str()];
        let args: Vec<&OsStr> = args
            .into_iter()
            .chain(pieces.iter().map(|p| p.as_os_str()))
            .collect();
        let o = capped(cap * 1000, &args)
            .env("RAYON_NUM_THREADS", "1")
            .output()
            .unwrap();
        let e = stderr(&o);
        if o.status.success() {
            assert!(merged.exists(), "cap {cap} MB: no output");
            seen.insert("merged");
            continue;
        }
        assert_eq!(
            (o.status.code(), e.lines().count()),
            (Some(2), 1),
            "cap {cap} MB: {e}"
        );
        assert!(e.contains("cannot allocate"), "cap {cap} MB: {e}");
        assert!(!merged.exists(), "cap {cap} MB: an output beside a refusal");
        seen.insert(match e.contains("for its film") {
            true => "film",
            false => "piece",
        });
    }
    // Negative control of the range: it reaches the film's refusal and a merge.
    assert!(seen.contains("film") && seen.contains("merged"), "{seen:?}");
}
