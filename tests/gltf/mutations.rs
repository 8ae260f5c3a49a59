//! Drawn mutations of a real glTF file (`scenes/still-life.glb`: meshes, materials, an embedded
//! texture, a camera and lights), as .gltf and as GLB: each loads, or is refused in one line that
//! names the file; none panics. The hand-picked faults are in `faults.rs`; these reach the
//! combinations nobody thought of.

use crate::common::temp_dir;
use serde_json::{json, Value};
use traco::rng::SplitMix64;
use traco::scene;

const CASES: u64 = 400;

/// The GLB's JSON and binary chunks.
fn chunks(glb: &[u8]) -> (Value, Vec<u8>) {
    let word = |at: usize| u32::from_le_bytes(glb[at..at + 4].try_into().unwrap()) as usize;
    let json_len = word(12);
    let json = serde_json::from_slice(&glb[20..20 + json_len]).unwrap();
    let bin_at = 20 + json_len;
    (json, glb[bin_at + 8..bin_at + 8 + word(bin_at)].to_vec())
}

fn glb(json: &Value, bin: &[u8]) -> Vec<u8> {
    let mut text = serde_json::to_vec(json).unwrap();
    text.resize(text.len().next_multiple_of(4), b' ');
    let mut out = b"glTF".to_vec();
    out.extend(2u32.to_le_bytes());
    out.extend((28 + text.len() as u32 + bin.len() as u32).to_le_bytes());
    for (kind, data) in [(b"JSON", &text[..]), (b"BIN\0", bin)] {
        out.extend((data.len() as u32).to_le_bytes());
        out.extend(kind);
        out.extend(data);
    }
    out
}

/// The JSON pointer of every value in `v` below `at`.
fn pointers(v: &Value, at: String, out: &mut Vec<String>) {
    let children: Vec<(String, &Value)> = match v {
        Value::Object(m) => m
            .iter()
            .map(|(k, c)| (k.replace('~', "~0").replace('/', "~1"), c))
            .collect(),
        Value::Array(a) => a
            .iter()
            .enumerate()
            .map(|(i, c)| (i.to_string(), c))
            .collect(),
        _ => Vec::new(),
    };
    for (key, child) in children {
        let p = format!("{at}/{key}");
        out.push(p.clone());
        pointers(child, p, out);
    }
}

/// One edit at a drawn place: a value replaced by one a loader must doubt (out of range, of
/// another type, a component type or target's code), a number moved a little, a member
/// removed, or an element repeated.
fn mutate(json: &mut Value, rng: &mut SplitMix64) {
    let mut all = Vec::new();
    pointers(json, String::new(), &mut all);
    let at = &all[rng.below(all.len())];
    let (parent, key) = at.rsplit_once('/').unwrap();
    let strange = [
        json!(-1),
        json!(0),
        json!(1),
        json!(3),
        json!(4_294_967_296u64),
        json!(1e308),
        json!(-1e308),
        json!(0.5),
        json!("x"),
        Value::Null,
        json!([]),
        json!({}),
        json!(true),
        json!(5126),
        json!(5121),
        json!(34963),
        json!(65536),
    ];
    match rng.below(4) {
        0 => *json.pointer_mut(at).unwrap() = strange[rng.below(strange.len())].clone(),
        1 => {
            let v = json.pointer_mut(at).unwrap();
            if let Some(n) = v.as_i64() {
                *v = json!(n + [-1, 1, -4, 4, 1000][rng.below(5)]);
            }
        }
        2 => match json.pointer_mut(parent).unwrap() {
            Value::Object(m) => {
                m.remove(&key.replace("~1", "/").replace("~0", "~"));
            }
            Value::Array(a) => {
                a.remove(key.parse().unwrap());
            }
            _ => unreachable!("a pointer's parent holds it"),
        },
        _ => {
            if let Some(a) = json.pointer_mut(parent).and_then(Value::as_array_mut) {
                let repeated = a[key.parse::<usize>().unwrap()].clone();
                a.push(repeated);
            }
        }
    }
}

#[test]
fn mutated_gltf_files_load_or_are_refused_in_one_line() {
    let dir = temp_dir("gltf-mutations");
    let root = env!("CARGO_MANIFEST_DIR");
    let (original, bin) = chunks(&std::fs::read(format!("{root}/scenes/still-life.glb")).unwrap());
    std::fs::write(dir.join("still-life.bin"), &bin).unwrap();
    let (mut loaded, mut refused) = (0, 0);
    for case in 0..CASES {
        let mut rng = SplitMix64(case);
        let as_glb = rng.chance(1.0 / 3.0);
        let mut json = original.clone();
        if !as_glb {
            json["buffers"][0]["uri"] = json!("still-life.bin");
        }
        for _ in 0..1 + rng.below(3) {
            mutate(&mut json, &mut rng);
        }
        let path = dir.join(format!(
            "case-{case}.{}",
            if as_glb { "glb" } else { "gltf" }
        ));
        let mut bytes = if as_glb {
            glb(&json, &bin)
        } else {
            serde_json::to_vec_pretty(&json).unwrap()
        };
        // Now and then a GLB's header or chunk lengths lie too.
        if as_glb && rng.chance(0.2) {
            let json_length = u32::from_le_bytes(bytes[12..16].try_into().unwrap()) as usize;
            let at = [8, 12, 20 + json_length][rng.below(3)].min(bytes.len() - 4);
            let lie = [0u32, 1, 7, u32::MAX, bytes.len() as u32 + 4][rng.below(5)];
            bytes[at..at + 4].copy_from_slice(&lie.to_le_bytes());
        }
        std::fs::write(&path, &bytes).unwrap();
        // A panic is the case's: its number names a case that fails everywhere.
        let loaded_file = std::panic::catch_unwind(|| scene::load_file(&path));
        match loaded_file.unwrap_or_else(|_| panic!("case {case}: the loader panicked")) {
            Ok(_) => loaded += 1,
            Err(e) => {
                let said = e.to_string();
                let named = said.starts_with(&path.display().to_string());
                assert!(
                    named && said.lines().count() == 1,
                    "case {case}: not one line at {}: {said}",
                    path.display()
                );
                refused += 1;
            }
        }
    }
    eprintln!("{loaded} loaded, {refused} refused of {CASES}");
    // The mutations reach both ends: an edit that broke nothing, or one that broke every file
    // at its first byte, would make this sweep prove nothing.
    assert!(
        loaded >= CASES / 10 && refused >= CASES / 10,
        "{loaded} loaded, {refused} refused of {CASES}"
    );
}
