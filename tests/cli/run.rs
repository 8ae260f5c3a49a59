//! Running `traco` in the tests: a render, a refusal, a scene file.

use crate::common::{self, stderr, traco};
use std::path::{Path, PathBuf};
use std::process::Output;

/// `traco render SCENE -o OUT ARGS…`.
pub fn render(scene: &Path, out: &Path, args: &[&str]) -> Output {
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
pub fn refused(o: &Output) -> String {
    let err = stderr(o);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert_eq!(err.lines().count(), 1, "{err}");
    err
}

/// A PNG of a few bytes that declares `w`×`h` 8-bit grey pixels: its signature, its header, the
/// start of its image data and its end. The header gives the size; the data is missing.
pub fn declared_png(w: u32, h: u32) -> Vec<u8> {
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
    let header = [&w.to_be_bytes()[..], &h.to_be_bytes()[..], &[8, 0, 0, 0, 0]].concat();
    [
        &b"\x89PNG\r\n\x1a\n"[..],
        &chunk(b"IHDR", &header),
        &chunk(b"IDAT", &[0x78, 0x9c]),
        &chunk(b"IEND", &[]),
    ]
    .concat()
}

pub fn write(dir: &Path, name: &str, text: &str) -> PathBuf {
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    p
}

/// A 16×12 render of the unit sphere, lit from the front right.
pub fn small() -> String {
    "[render]\nwidth = 16\nheight = 12\n".to_string()
        + &common::camera("[0.0, 0.0, 3.0]", "[0.0, 0.0, 0.0]")
        + &common::light("[1.0, 2.0, 3.0]")
        + &common::sphere("[0.0, 0.0, 0.0]", "1.0")
}
