//! Output files: refused before any work where they cannot be written, never left partial.

use crate::common::{stderr, temp_dir, traco};
use crate::run::{refused, render, small, write};
use std::process::Command;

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
    // Named as a directory (`out/`), it is one, not a name of unknown format.
    let mut slashed = dir.clone().into_os_string();
    slashed.push("/");
    let o = render(&scene, std::path::Path::new(&slashed), &[]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("it is a directory"), "{}", stderr(&o));
    let mut absent = dir.join("absent").into_os_string();
    absent.push("/");
    let o = render(&scene, std::path::Path::new(&absent), &[]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("absent/: names a directory, which does not exist"),
        "{}",
        stderr(&o)
    );
    // Under a file: that is no directory, not a missing one.
    let o = render(&scene, &taken.join("..").join("s.toml").join("x.png"), &[]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("s.toml is not a directory"),
        "{}",
        stderr(&o)
    );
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
    for asked in ["--help", "--version"] {
        let o = spawn(&[asked], full(), Stdio::piped())
            .wait_with_output()
            .unwrap();
        assert_eq!(o.status.code(), Some(1), "{asked}");
        assert!(
            stderr(&o).starts_with("error: cannot write the output to stdout"),
            "{asked}: {}",
            stderr(&o)
        );
    }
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

/// A directory that is there but takes no new files (/proc) is said to be one, not missing.
#[test]
fn a_directory_that_takes_no_files_is_named_for_it() {
    let dir = temp_dir("proc");
    let scene = write(&dir, "s.toml", &small());
    let e = refused(&render(
        &scene,
        std::path::Path::new("/proc/x.png"),
        &["--backend", "cpu"],
    ));
    assert!(
        e.contains("/proc/x.png: cannot write in /proc: it takes no new files"),
        "{e}"
    );
    // Control: a directory that is missing is said to be missing.
    let e = refused(&render(
        &scene,
        &dir.join("no/x.png"),
        &["--backend", "cpu"],
    ));
    assert!(
        e.contains("does not exist") && !e.contains("takes no new files"),
        "{e}"
    );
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

/// A render ended by SIGTERM (a farm's time limit), SIGINT or SIGHUP while it writes its output
/// leaves neither the output nor its hidden temporary, and is ended by the signal, as without
/// traco's handler. The signal is sent as soon as the temporary appears. A signal the parent
/// ignores (`nohup`) stays ignored: the render finishes.
#[cfg(unix)]
#[test]
fn a_signal_while_writing_leaves_no_file() {
    use std::os::unix::process::ExitStatusExt;
    let dir = temp_dir("signal-while-writing");
    let scene = write(&dir, "s.toml", &small());
    let temporaries = |dir: &std::path::Path| -> Vec<String> {
        let names = std::fs::read_dir(dir).unwrap().flatten();
        let names = names.map(|e| e.file_name().to_string_lossy().into_owned());
        names.filter(|n| n.ends_with(".tmp")).collect()
    };
    let traco = env!("CARGO_BIN_EXE_traco");
    for (signal, number, ignore, log) in [
        ("TERM", 15, false, "plain"),
        ("TERM", 15, false, "json"),
        ("INT", 2, false, "plain"),
        ("HUP", 1, false, "plain"),
        ("HUP", 1, true, "plain"),
    ] {
        let out = dir.join(format!("{signal}-{ignore}-{log}.exr"));
        let trap = if ignore { "trap '' HUP; " } else { "" };
        let mut child = Command::new("sh")
            .arg("-c")
            .arg(format!(
                "{trap}exec '{traco}' render '{}' --backend cpu --quiet --progress {log} --width 4096 --height 4096 -o '{}'",
                scene.display(),
                out.display()
            ))
            .stderr(std::process::Stdio::piped())
            .spawn()
            .unwrap();
        // Negative control of the wait: the temporary is seen while it is written.
        let start = std::time::Instant::now();
        while temporaries(&dir).is_empty() {
            assert!(
                child.try_wait().unwrap().is_none(),
                "it ended before writing"
            );
            assert!(
                start.elapsed().as_secs() < 120,
                "no temporary in two minutes"
            );
            std::thread::sleep(std::time::Duration::from_millis(2));
        }
        let pid = child.id().to_string();
        assert!(Command::new("kill")
            .args(["-s", signal, &pid])
            .status()
            .unwrap()
            .success());
        let ended = child.wait_with_output().unwrap();
        let (status, log_text) = (ended.status, String::from_utf8_lossy(&ended.stderr));
        // The log's last line says why it ended, in the log's own form.
        let last = log_text.lines().last().unwrap_or("");
        if ignore {
            assert!(status.success(), "SIG{signal} ignored: {status:?}");
            assert!(out.exists(), "SIG{signal} ignored: no output");
            assert!(!log_text.contains("ended by"), "{log_text}");
        } else {
            assert_eq!(status.signal(), Some(number), "SIG{signal}: {status:?}");
            assert!(!out.exists(), "SIG{signal}: a partial output");
            let said = match log {
                "json" => format!(r#"{{"event":"error","message":"ended by SIG{signal}"}}"#),
                _ => format!("error: ended by SIG{signal}"),
            };
            assert_eq!(last, said, "{log_text}");
        }
        assert!(
            temporaries(&dir).is_empty(),
            "SIG{signal}: {:?} left",
            temporaries(&dir)
        );
    }
}

/// An output that is a FIFO or a device (`--out /dev/null`) is written in place, and one that
/// is a symbolic link where it leads: a temporary renamed over either would put a file where
/// the node or the link was (as root, `bench --out /dev/null` replaced the machine's
/// /dev/null). A plain name is still written whole (the control).
#[test]
fn an_output_through_a_fifo_or_a_link_keeps_the_node_and_the_link() {
    use std::os::unix::fs::FileTypeExt;
    let dir = temp_dir("output-nodes");
    let scene = write(&dir, "s.toml", &small());
    let bench = |out: &std::path::Path| {
        let o = traco(&[
            "bench",
            scene.to_str().unwrap(),
            "--width",
            "8",
            "--height",
            "6",
            "--samples",
            "1",
            "--runs",
            "1",
            "--backends",
            "cpu",
            "--out",
            out.to_str().unwrap(),
        ]);
        assert!(o.status.success(), "{}", stderr(&o));
    };
    let fifo = dir.join("fifo.md");
    let made = Command::new("mkfifo").arg(&fifo).status().expect("mkfifo");
    assert!(made.success());
    let reading = fifo.clone();
    let reader = std::thread::spawn(move || std::fs::read_to_string(&reading).unwrap());
    bench(&fifo);
    // Before the reader is waited for: where the FIFO was renamed over, it waits for ever.
    let kind = std::fs::symlink_metadata(&fifo).unwrap().file_type();
    assert!(kind.is_fifo(), "{kind:?}");
    let read = reader.join().unwrap();
    assert!(read.contains("| cpu |"), "{read}");
    // A link to a table, and a link to no file yet: the link stays, its target is written.
    for (link, target) in [("old.md", "table.md"), ("new.md", "later.md")] {
        let (link, target) = (dir.join(link), dir.join(target));
        if link.ends_with("old.md") {
            std::fs::write(&target, "old").unwrap();
        }
        std::os::unix::fs::symlink(target.file_name().unwrap(), &link).unwrap();
        bench(&link);
        assert!(std::fs::symlink_metadata(&link).unwrap().is_symlink());
        let table = std::fs::read_to_string(&target).unwrap();
        assert!(table.contains("| cpu |"), "{table}");
    }
    let plain = dir.join("plain.md");
    bench(&plain);
    assert!(std::fs::metadata(&plain).unwrap().is_file());
}

/// An output whose symbolic links loop leads to no file: refused before the render, as `open`
/// would refuse it, and the links left as they were (a temporary renamed over the last link
/// read would have ended the loop with a file).
#[test]
fn an_output_through_links_that_loop_is_refused_and_the_links_kept() {
    let dir = temp_dir("output-loops");
    let scene = write(&dir, "s.toml", &small());
    let (a, b) = (dir.join("a.png"), dir.join("b.png"));
    std::os::unix::fs::symlink("a.png", &a).unwrap();
    std::os::unix::fs::symlink("b2.png", &b).unwrap();
    std::os::unix::fs::symlink("b.png", dir.join("b2.png")).unwrap();
    // And a folder of the path that loops.
    let folder = dir.join("folder");
    std::os::unix::fs::symlink("folder", &folder).unwrap();
    let inside = folder.join("c.png");
    for link in [&a, &b, &inside] {
        let err = refused(&render(&scene, link, &["--backend", "cpu"]));
        assert!(err.contains("symbolic links loop"), "{err}");
    }
    for link in [&a, &b, &folder] {
        assert!(std::fs::symlink_metadata(link).unwrap().is_symlink());
    }
    // The control: a link to no file yet is written where it leads.
    let c = dir.join("c.png");
    std::os::unix::fs::symlink("d.png", &c).unwrap();
    let o = render(&scene, &c, &["--backend", "cpu"]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(std::fs::metadata(dir.join("d.png")).unwrap().is_file());
}
