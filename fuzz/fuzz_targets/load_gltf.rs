//! Any bytes given as a glTF file (binary or JSON, told by the contents): importing never
//! panics, and an error is one line naming the file.
#![no_main]

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    // A file of its own per process: `load_file` reads a path, as traco does.
    let path = std::env::temp_dir().join(format!("traco-fuzz-{}.glb", std::process::id()));
    std::fs::write(&path, data).unwrap();
    if let Err(e) = traco::scene::load_file(&path) {
        let e = e.to_string();
        assert!(e.starts_with(&*path.to_string_lossy()), "{e}");
        assert_eq!(e.lines().count(), 1, "{e}");
    }
});
