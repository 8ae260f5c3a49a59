//! `traco compare`: the same image accepted, a different one refused, each file named.

use crate::common::{stderr, temp_dir, traco};
use crate::run::{declared_png, refused, render, small, write};
use std::process::Command;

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
    // The failure says, in words, which part of the tolerance missed and by what; the whole
    // comparison is the output, not said again in the error.
    let e = stderr(&other);
    assert!(
        e.starts_with("error: the images differ beyond tolerance: ")
            && e.contains("% of pixels within 1/255, not at least 99.9%"),
        "{e}"
    );
    assert!(!e.contains("steps of 255"), "{e}");
    let out = String::from_utf8_lossy(&other.stdout);
    assert!(out.contains("steps of 255"), "{out}");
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
    // An image cut short, or empty, is said to be so, not in the decoder's words.
    let bytes = std::fs::read(&a).unwrap();
    let cut = write(&dir, "cut.exr", "");
    for (len, said) in [
        (bytes.len() / 2, "cut.exr: cut short or damaged: its "),
        (0, "the file is empty"),
    ] {
        std::fs::write(&cut, &bytes[..len]).unwrap();
        let e = refused(&traco(&[
            "compare",
            a.to_str().unwrap(),
            cut.to_str().unwrap(),
        ]));
        assert!(e.contains(said), "{e}");
    }
    // One that fails as it is written (a full disk): exit 2 too, the images' verdict printed.
    let full = dir.join("full.png");
    std::os::unix::fs::symlink("/dev/full", &full).unwrap();
    let o = traco(&[
        "compare",
        a.to_str().unwrap(),
        a.to_str().unwrap(),
        "--diff",
        full.to_str().unwrap(),
    ]);
    let e = refused(&o);
    assert!(e.contains("No space left on device"), "{e}");
    let out = String::from_utf8_lossy(&o.stdout);
    assert!(out.contains("100.000% within 1/255"), "{out}");
    // So is a summary lost on the way to stdout.
    let o = Command::new(env!("CARGO_BIN_EXE_traco"))
        .args(["compare", a.to_str().unwrap(), a.to_str().unwrap()])
        .stdout(std::fs::File::create("/dev/full").unwrap())
        .output()
        .unwrap();
    let e = refused(&o);
    assert!(e.contains("cannot write the output to stdout"), "{e}");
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

/// Images the machine cannot decode, or compare once decoded, are one line and exit 2 before
/// the work (under `ulimit -v` of 1.5 GB), not an abort inside the decoder or FLIP's C++; an
/// image wider than the limit is refused by name; a comparison of 16 million pixels or more
/// says first that it will take a while.
#[test]
fn a_comparison_the_machine_cannot_hold_is_refused_before_it_starts() {
    let dir = temp_dir("compare-memory");
    let capped = |a: &std::path::Path, b: &std::path::Path| {
        let args = [
            std::ffi::OsStr::new("compare"),
            a.as_os_str(),
            b.as_os_str(),
        ];
        crate::common::capped(1_500_000, &args)
            .output()
            .expect("run sh")
    };
    let one_colour = |name: &str, side: u32| {
        let p = dir.join(name);
        image::RgbImage::from_pixel(side, side, image::Rgb([120, 60, 30]))
            .save(&p)
            .unwrap();
        p
    };
    // 4096²: the two films (0.4 GB) fit, FLIP's maps and the differences (1.5 GB more) do not.
    let large = one_colour("large.png", 4096);
    let e = refused(&capped(&large, &large));
    assert!(
        e.contains("comparing two 4096x4096 images needs about 1.5 GiB more"),
        "{e}"
    );
    // Negative control: 1024² under the same cap is compared.
    let small_image = one_colour("small.png", 1024);
    let o = capped(&small_image, &small_image);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(!stderr(&o).contains("notice"), "{}", stderr(&o));
    // A header of 8192² with no pixel data: its decoding is asked of the allocator first.
    let big = dir.join("big.png");
    std::fs::write(&big, declared_png(8192, 8192)).unwrap();
    let o = capped(&big, &big);
    let e = stderr(&o);
    assert_eq!((o.status.code(), e.lines().count()), (Some(2), 1), "{e}");
    assert!(
        e.contains("big.png: its 8192x8192 pixels need about 2.5 GiB to decode"),
        "{e}"
    );
    // Negative control: with the memory, the same file is refused for what it lacks.
    let e = refused(&traco(&[
        "compare",
        big.to_str().unwrap(),
        big.to_str().unwrap(),
    ]));
    assert!(e.contains("big.png") && !e.contains("GiB"), "{e}");
    let wide = dir.join("wide.png");
    std::fs::write(&wide, declared_png(16385, 1)).unwrap();
    let e = refused(&traco(&[
        "compare",
        wide.to_str().unwrap(),
        wide.to_str().unwrap(),
    ]));
    assert!(
        e.contains("wide.png: its 16385x1 pixels are wider or taller than 16384"),
        "{e}"
    );
    // An EXR whose header declares 16384² (a 4×4 render's windows widened): its pixels, 3 GiB,
    // are asked of the allocator from the header, before the decoder makes them.
    let exr = dir.join("huge.exr");
    let o = render(
        &write(&dir, "s.toml", &small()),
        &exr,
        &["--width", "4", "--height", "4"],
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let mut bytes = std::fs::read(&exr).unwrap();
    for name in [&b"dataWindow\0box2i\0"[..], b"displayWindow\0box2i\0"] {
        let at = bytes.windows(name.len()).position(|w| w == name).unwrap() + name.len() + 4;
        let window = [0i32, 0, 16383, 16383].map(i32::to_le_bytes).concat();
        bytes[at..at + 16].copy_from_slice(&window);
    }
    std::fs::write(&exr, bytes).unwrap();
    let e = refused(&capped(&exr, &exr));
    assert!(
        e.contains("huge.exr: a layer of 16384x16384 pixels needs about 6.0 GiB to read"),
        "{e}"
    );
    // Negative control: with the memory, it is not refused for it.
    let e = refused(&traco(&[
        "compare",
        exr.to_str().unwrap(),
        exr.to_str().unwrap(),
    ]));
    assert!(
        e.contains("huge.exr") && !e.contains("6.0 GiB to read"),
        "{e}"
    );
    // Uncapped, 4096² is compared, and said to take a while before it starts.
    let o = traco(&["compare", large.to_str().unwrap(), large.to_str().unwrap()]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(
        stderr(&o).starts_with("notice: comparing two 4096x4096 images: FLIP's error runs"),
        "{}",
        stderr(&o)
    );
}

/// Images to compare are read by the textures' decoder: a grey EXR (one Y channel) as grey RGB;
/// and a pixel that is not finite is kept, for the comparison to count and fail.
#[test]
fn compare_reads_a_grey_exr_and_counts_pixels_that_are_not_finite() {
    let dir = temp_dir("compare-grey");
    let grey = dir.join("grey.exr");
    let channels = exr::prelude::SpecificChannels::build()
        .with_channel("Y")
        .with_pixel_fn(|_| (0.25f32,));
    exr::prelude::WritableImage::write(&exr::prelude::Image::from_channels((4, 4), channels))
        .to_file(&grey)
        .unwrap();
    let rgb = |name: &str, value: [f32; 3]| {
        let p = dir.join(name);
        image::Rgb32FImage::from_pixel(4, 4, image::Rgb(value))
            .save(&p)
            .unwrap();
        p
    };
    let same = rgb("same.exr", [0.25; 3]);
    // An EXR of another writer whose data window is not its display window is no whole image.
    let partial = dir.join("partial.exr");
    let channels = exr::prelude::SpecificChannels::build()
        .with_channel("Y")
        .with_pixel_fn(|_| (0.25f32,));
    let mut image = exr::prelude::Image::from_channels((4, 2), channels);
    image.attributes.display_window = exr::meta::attribute::IntegerBounds::new((0, 0), (4, 4));
    exr::prelude::WritableImage::write(&image)
        .to_file(&partial)
        .unwrap();
    let e = refused(&traco(&[
        "compare",
        partial.to_str().unwrap(),
        same.to_str().unwrap(),
    ]));
    assert!(
        e.contains("partial.exr: an EXR whose data window (4x2 at (0, 0)) is not its display window (4x4 at (0, 0))"),
        "{e}"
    );
    let o = traco(&["compare", grey.to_str().unwrap(), same.to_str().unwrap()]);
    assert!(o.status.success(), "{}", stderr(&o));
    // Negative control: another grey differs.
    let other = rgb("other.exr", [0.5; 3]);
    let o = traco(&["compare", grey.to_str().unwrap(), other.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    let mut nan = image::Rgb32FImage::from_pixel(4, 4, image::Rgb([0.25; 3]));
    nan.put_pixel(1, 2, image::Rgb([f32::NAN, 0.25, 0.25]));
    let nan_path = dir.join("nan.exr");
    nan.save(&nan_path).unwrap();
    let o = traco(&[
        "compare",
        same.to_str().unwrap(),
        nan_path.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    let out = String::from_utf8_lossy(&o.stdout);
    assert!(out.contains("non-finite 0+1"), "{out}");
    assert!(
        stderr(&o).contains("1 pixel(s) of the second image not finite"),
        "{}",
        stderr(&o)
    );
}
