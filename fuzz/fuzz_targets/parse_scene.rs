//! Any text given as a scene: loading never panics, and an error is one line naming the file.
#![no_main]

use libfuzzer_sys::fuzz_target;
use std::path::Path;

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../scenes");
    if let Err(e) = traco::scene::load_str(text, Path::new("fuzz.toml"), &dir) {
        let e = e.to_string();
        assert!(e.starts_with("fuzz.toml"), "{e}");
        assert_eq!(e.lines().count(), 1, "{e}");
    }
});
