//! Bad and malformed glTF input: one clear error, no panic; what traco does not read is said.

use crate::builder::{coloured_by, import_error, Gltf, HEADER, WEDGE, WEDGE_FACES};
use crate::common::{stderr, temp_dir, traco};
use serde_json::{json, Value};
use traco::scene;

#[test]
fn bad_gltf_input_is_one_clear_error() {
    let dir = temp_dir("gltf-bad");
    std::fs::write(
        dir.join("broken.gltf"),
        "{\n  \"asset\": {\"version\": \"2.0\"},\n  \"nodes\": [ { \"mesh\": } ]\n}\n",
    )
    .unwrap();
    let e = scene::load_file(&dir.join("broken.gltf")).unwrap_err();
    assert_eq!(e.line(), Some(3), "{e}");
    assert!(e.to_string().contains("invalid glTF JSON"), "{e}");
    // The column counts characters, in a .gltf and in a GLB's JSON chunk alike: "é" is two
    // bytes, and the `}` at fault is the line's 40th character, its 41st byte.
    let json = "{\n  \"asset\": {\"version\": \"2.0\"},\n  \"nodes\": [ { \"name\": \"café\", \"mesh\": } ]\n}\n";
    std::fs::write(dir.join("named.gltf"), json).unwrap();
    let mut chunk = json.as_bytes().to_vec();
    chunk.resize(chunk.len().next_multiple_of(4), b' ');
    let mut glb = b"glTF".to_vec();
    glb.extend(2u32.to_le_bytes());
    glb.extend((20 + chunk.len() as u32).to_le_bytes());
    glb.extend((chunk.len() as u32).to_le_bytes());
    glb.extend(b"JSON");
    glb.extend(&chunk);
    std::fs::write(dir.join("named.glb"), glb).unwrap();
    for file in ["named.gltf", "named.glb"] {
        let e = scene::load_file(&dir.join(file)).unwrap_err().to_string();
        let at = format!("{}:3:40: invalid glTF JSON", dir.join(file).display());
        assert!(e.starts_with(&at), "{e}");
    }
    // A matrix of 17 numbers: the parser's "trailing characters", at its place, said plainly.
    let mut g = Gltf::new();
    let mesh = g.mesh(&WEDGE, None, None, Some(&WEDGE_FACES), None, 4);
    g.root(json!({ "mesh": mesh, "matrix": vec![1.0; 17] }));
    let e = scene::load_file(&g.write_gltf(&dir, "long-matrix")).unwrap_err();
    assert!(e.line().is_some(), "{e}");
    assert!(
        e.to_string()
            .ends_with("more than belongs here (an array too long, or text after the end)"),
        "{e}"
    );
    // The place once, before the message: not again inside it.
    assert!(!e.to_string().contains(" at line "), "{e}");
    // serde's Rust types said in JSON's words: a negative index, a name for a number, an
    // object for an array (a negative offset: `malformed_files_are_refused_without_a_panic`).
    for (node, words) in [
        (
            json!({ "mesh": -1 }),
            "invalid type: integer `-1`, expected an index (a whole number, 0 or more)",
        ),
        (
            json!({ "mesh": mesh, "scale": [1.0, "x", 1.0] }),
            "invalid type: string \"x\", expected a number",
        ),
        (
            json!({ "mesh": mesh, "children": { "a": 1 } }),
            "invalid type: an object, expected an array",
        ),
    ] {
        let mut g = Gltf::new();
        g.mesh(&WEDGE, None, None, Some(&WEDGE_FACES), None, 4);
        g.root(node);
        let e = scene::load_file(&g.write_gltf(&dir, "typed"))
            .unwrap_err()
            .to_string();
        assert!(e.ends_with(words), "{e}");
        for rust in ["u64", "u32", "f32", "child of root", "sequence", "map"] {
            assert!(!e.contains(rust), "{e}");
        }
    }
    // An OBJ file imported, or a glTF file as a mesh's file, is named for what it is.
    std::fs::write(dir.join("m.obj"), "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n").unwrap();
    let e = import_error(&dir, "m.obj");
    assert!(
        e.contains("t.toml:15:8: m.obj: `[[imports]]` take glTF files"),
        "{e}"
    );
    let mesh = |file: &str| {
        let text = format!(
            "{HEADER}[meshes.m]\nfile = \"{file}\"\n[[objects]]\ntype = \"mesh\"\nmesh = \"m\"\n"
        );
        scene::load_str(&text, &dir.join("t.toml"), &dir).map(|_| ())
    };
    let e = mesh("broken.gltf").unwrap_err().to_string();
    assert!(
        e.contains("t.toml:15:8: broken.gltf: a mesh's `file` is an OBJ file"),
        "{e}"
    );
    // Negative control: the OBJ file as a mesh loads.
    mesh("m.obj").unwrap();
    // Imported, the error names the glTF file and the place in it, after the import's line.
    let e = import_error(&dir, "broken.gltf");
    assert!(
        e.contains(&format!(
            "t.toml:15:8: {}:3:",
            dir.join("broken.gltf").display()
        )) && e.contains("invalid glTF JSON"),
        "{e}"
    );
    let e = scene::load_file(&dir.join("absent.glb"))
        .unwrap_err()
        .to_string();
    assert!(e.contains("cannot read") && e.contains("absent.glb"), "{e}");
    std::fs::write(dir.join("short.glb"), b"glTF\x02\0\0\0").unwrap();
    let e = scene::load_file(&dir.join("short.glb"))
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("a GLB file cut short: its header or a chunk's header runs past its 8 bytes"),
        "{e}"
    );
    // A whole GLB cut short, or of another length than it declares, is named so; so is an
    // empty file and a file of another major version.
    let mut g = Gltf::new();
    let mesh = g.mesh(&WEDGE, None, None, Some(&WEDGE_FACES), None, 4);
    g.root(json!({ "mesh": mesh }));
    let whole = std::fs::read(g.write_glb(&dir, "whole")).unwrap();
    // Negative control: the whole file loads.
    scene::load_file(&dir.join("whole.glb")).unwrap();
    let glb_error = |bytes: &[u8], name: &str| {
        std::fs::write(dir.join(name), bytes).unwrap();
        scene::load_file(&dir.join(name)).unwrap_err().to_string()
    };
    let e = glb_error(&whole[..whole.len() - 5], "cut.glb");
    let want = format!(
        "cut.glb: a GLB file whose header declares {} bytes, where the file has {}",
        whole.len(),
        whole.len() - 5
    );
    assert!(e.contains(&want), "{e}");
    let mut short = whole.clone();
    short[8..12].copy_from_slice(&5u32.to_le_bytes());
    let e = glb_error(&short, "five.glb");
    assert!(
        e.contains("a GLB file whose header declares 5 bytes, less than the header's own 12"),
        "{e}"
    );
    let e = glb_error(b"", "empty.glb");
    assert!(e.contains("empty.glb: the file is empty"), "{e}");
    // A GLB whose magic is wrong is named so, not read as JSON; a .glb holding JSON is read as
    // the .gltf it is (the control).
    let mut wrong = whole.clone();
    wrong[..4].copy_from_slice(b"gltf");
    let e = glb_error(&wrong, "magic.glb");
    assert!(
        e.contains("magic.glb: not a GLB file (it begins \"gltf\", not \"glTF\")"),
        "{e}"
    );
    let mut j = Gltf::new();
    let mesh = j.mesh(&WEDGE, None, None, Some(&WEDGE_FACES), None, 4);
    j.root(json!({ "mesh": mesh }));
    let json_path = j.write_gltf(&dir, "json-in-glb");
    std::fs::copy(&json_path, dir.join("json-in-glb.glb")).unwrap();
    scene::load_file(&dir.join("json-in-glb.glb")).unwrap();
    // A byte-order mark before the JSON, which the JSON parser refuses, is skipped.
    let mut bom = b"\xef\xbb\xbf".to_vec();
    bom.extend(std::fs::read(&json_path).unwrap());
    for name in ["bom.gltf", "bom.glb"] {
        std::fs::write(dir.join(name), &bom).unwrap();
    }
    scene::load_file(&dir.join("bom.gltf")).unwrap();
    scene::load_file(&dir.join("bom.glb")).unwrap();
    // Before a binary GLB it is no JSON's: the file is not a GLB, and is named so.
    let mut bom_glb = b"\xef\xbb\xbf".to_vec();
    bom_glb.extend(&whole);
    let e = glb_error(&bom_glb, "bom-binary.glb");
    assert!(
        e.contains("bom-binary.glb: not a GLB file (it begins"),
        "{e}"
    );
    // A mesh no node of the scene uses is not read, nor are its accessors' types checked; the
    // same mesh on a node is (the control).
    let mut u = Gltf::new();
    let used = u.mesh(&WEDGE, None, None, Some(&WEDGE_FACES), None, 4);
    let normals: Vec<f32> = [0.0, 1.0].repeat(4);
    let unused = u.mesh(&WEDGE, None, None, Some(&WEDGE_FACES), None, 4);
    let n = u.floats(&normals, "VEC2", false);
    u.json["meshes"][unused]["primitives"][0]["attributes"]["NORMAL"] = json!(n);
    u.root(json!({ "mesh": used }));
    scene::load_file(&u.write_gltf(&dir, "unused-mesh")).unwrap();
    u.root(json!({ "mesh": unused }));
    let e = scene::load_file(&u.write_gltf(&dir, "used-mesh"))
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("mesh 1, primitive 0: NORMAL is a VEC2 of FLOAT, not a VEC3 of FLOAT"),
        "{e}"
    );
    g.json["asset"]["version"] = json!("3.0");
    let path = g.write_gltf(&dir, "v3");
    let e = scene::load_file(&path).unwrap_err().to_string();
    assert!(
        e.contains("a glTF file of version \"3.0\"; traco reads glTF 2"),
        "{e}"
    );
    // A later minor version loads, unless its minVersion says a 2.0 reader may not read it.
    let versioned = |version: &str, min: Option<&str>| {
        let mut g = Gltf::new();
        let mesh = g.mesh(&WEDGE, None, None, Some(&WEDGE_FACES), None, 4);
        g.root(json!({ "mesh": mesh }));
        g.json["asset"]["version"] = json!(version);
        if let Some(min) = min {
            g.json["asset"]["minVersion"] = json!(min);
        }
        scene::load_file(&g.write_gltf(&dir, &format!("v{version}-min{}", min.unwrap_or("none"))))
    };
    versioned("2.1", None).unwrap();
    versioned("2.1", Some("2.0")).unwrap();
    versioned("2.0", Some("1.0")).unwrap();
    let e = versioned("2.1", Some("2.1")).unwrap_err().to_string();
    assert!(
        e.contains("a glTF file whose minVersion is \"2.1\"; traco reads glTF 2.0"),
        "{e}"
    );
    // Float indices are named as such, not as indices beyond their view (their extent reckoned
    // at four bytes each).
    let mut g = Gltf::new();
    let mesh = g.mesh(&WEDGE, None, None, Some(&WEDGE_FACES), None, 4);
    g.root(json!({ "mesh": mesh }));
    let indices = g.json["meshes"][0]["primitives"][0]["indices"]
        .as_u64()
        .unwrap() as usize;
    g.json["accessors"][indices]["componentType"] = json!(5126);
    let e = scene::load_file(&g.write_gltf(&dir, "float-indices"))
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("mesh 0, primitive 0: the indices accessor is a SCALAR of FLOAT, not a SCALAR of UNSIGNED_BYTE, UNSIGNED_SHORT or UNSIGNED_INT"),
        "{e}"
    );
    // An index beyond the vertices.
    let mut g = Gltf::new();
    let mesh = g.mesh(&WEDGE, None, None, Some(&[0, 1, 7]), None, 4);
    g.root(json!({ "mesh": mesh }));
    let path = g.write_gltf(&dir, "index");
    let e = scene::load_file(&path).unwrap_err().to_string();
    assert!(e.contains("index 7 out of range (4 vertices)"), "{e}");
    // In a scene file the error points at the import.
    let e = import_error(&dir, "index.gltf");
    assert!(
        e.contains("t.toml:15:8:") && e.contains("out of range"),
        "{e}"
    );
    // From the command line: exit 2, one line, nothing written.
    let out = dir.join("out.png");
    let o = traco(&[
        "render",
        path.to_str().unwrap(),
        "-o",
        out.to_str().unwrap(),
        "--quiet",
    ]);
    assert_eq!(o.status.code(), Some(2));
    assert_eq!(stderr(&o).lines().count(), 1, "{}", stderr(&o));
    assert!(!out.exists());
}

/// What the glTF crate's validation finds is said in the file's names and in words, at the
/// place of the path in the file: not its Rust field names and "Missing data;".
#[test]
fn a_fault_the_crate_finds_is_said_at_its_place_in_the_files_names() {
    let dir = temp_dir("gltf-validation");
    let wedge = || {
        let mut g = Gltf::new();
        let mesh = g.mesh(&WEDGE, None, None, Some(&WEDGE_FACES), None, 4);
        g.root(json!({ "mesh": mesh }));
        g
    };
    let mut g = wedge();
    g.json["extensionsUsed"] = json!(["KHR_lights_punctual"]);
    g.json["extensions"] = json!({ "KHR_lights_punctual": { "lights": [
        { "type": "point" }, { "type": "spot" }
    ] } });
    let path = g.write_gltf(&dir, "spot");
    let e = scene::load_file(&path).unwrap_err();
    let text = std::fs::read_to_string(&path).unwrap();
    // The second light's object, which lacks `spot`: pretty-printed, its `{` stands on the
    // line before its `"type": "spot"`.
    let lines: Vec<&str> = text.lines().collect();
    let spot = lines.iter().position(|l| l.contains("\"spot\"")).unwrap();
    assert_eq!(lines[spot - 1].trim(), "{");
    let column = lines[spot - 1].find('{').unwrap() + 1;
    assert_eq!(e.location, Some((spot, column)), "{e}");
    assert!(
        e.to_string().ends_with(
            "invalid glTF: extensions.KHR_lights_punctual.lights[1].spot: missing, and glTF requires it"
        ),
        "{e}"
    );
    let mut g = wedge();
    g.json["extensionsRequired"] = json!(["EXT_foo"]);
    g.json["extensionsUsed"] = json!(["EXT_foo"]);
    let path = g.write_gltf(&dir, "required");
    let e = scene::load_file(&path).unwrap_err();
    let text = std::fs::read_to_string(&path).unwrap();
    let lines: Vec<&str> = text.lines().collect();
    // extensionsRequired's entry, not extensionsUsed's of the same name.
    let required = lines
        .iter()
        .position(|l| l.contains("\"extensionsRequired\""))
        .unwrap();
    let entry = (required..lines.len()).find(|&i| lines[i].trim() == "\"EXT_foo\"");
    assert_eq!(e.line(), Some(entry.unwrap() + 1), "{e}");
    assert!(
        e.to_string().ends_with(
            "invalid glTF: extensionsRequired[0] = \"EXT_foo\": a required extension traco does not read"
        ),
        "{e}"
    );
    // The same in a GLB: placed in its JSON chunk, one line, at the name's column.
    let path = g.write_glb(&dir, "required");
    let e = scene::load_file(&path).unwrap_err();
    let bytes = std::fs::read(&path).unwrap();
    let json = &bytes[20..20 + u32::from_le_bytes(bytes[12..16].try_into().unwrap()) as usize];
    let key = b"\"extensionsRequired\":[";
    let column = json.windows(key.len()).position(|w| w == key).unwrap() + key.len() + 1;
    assert_eq!(e.location, Some((1, column)), "{e}");
    // Negative control: the spot with its `spot` loads.
    let mut g = wedge();
    g.json["extensionsUsed"] = json!(["KHR_lights_punctual"]);
    g.json["extensions"] =
        json!({ "KHR_lights_punctual": { "lights": [{ "type": "spot", "spot": {} }] } });
    scene::load_file(&g.write_gltf(&dir, "spot-whole")).unwrap();
    // A camera without its projection is said so, at the camera (the crate's path stops there);
    // with one it loads (the control).
    let camera = |projection: Option<Value>| {
        let mut g = wedge();
        let mut c = json!({ "type": "perspective" });
        if let Some(p) = projection {
            c["perspective"] = p;
        }
        g.json["cameras"] = json!([c]);
        g.root(json!({ "camera": 0 }));
        g
    };
    let e = scene::load_file(&camera(None).write_gltf(&dir, "no-projection")).unwrap_err();
    assert!(
        e.to_string().ends_with(
            "invalid glTF: cameras[0]: neither `perspective` nor `orthographic`, one of which glTF requires"
        ),
        "{e}"
    );
    let p = json!({ "yfov": 0.8, "znear": 0.1 });
    scene::load_file(&camera(Some(p)).write_gltf(&dir, "projection")).unwrap();
}

/// Files the `gltf` crate reads on trust: a cycle of nodes, accessors of the wrong type or
/// beyond their views, views beyond their buffers, an index it follows unchecked, URIs naming
/// what is not there or not a file. Each is one line and exit 2, never a panic or an endless
/// walk or read.
#[test]
fn malformed_files_are_refused_without_a_panic() {
    let dir = temp_dir("gltf-malformed");
    let wedge = || {
        let mut g = Gltf::new();
        let mesh = g.mesh(&WEDGE, None, Some(&[0.0; 8]), Some(&WEDGE_FACES), None, 4);
        g.root(json!({ "mesh": mesh }));
        g
    };
    // A case's name, how it breaks the file, and what the error must say.
    type Case = (&'static str, fn(&mut Value), &'static str);
    let cases: [Case; 29] = [
        (
            "cycle",
            |j| j["nodes"][0]["children"] = json!([0]),
            "node 0 is reached twice",
        ),
        (
            "float-indices",
            |j| j["meshes"][0]["primitives"][0]["indices"] = json!(0),
            "the indices accessor is a VEC3 of FLOAT, not a SCALAR of UNSIGNED_BYTE, UNSIGNED_SHORT or UNSIGNED_INT",
        ),
        (
            "uv-type",
            |j| j["meshes"][0]["primitives"][0]["attributes"]["TEXCOORD_0"] = json!(0),
            "TEXCOORD_0 is a VEC3 of FLOAT, not a VEC2",
        ),
        (
            // A named mesh is named by its name, and still placed.
            "named-uv-type",
            |j| {
                j["meshes"][0]["name"] = json!("wheel");
                j["meshes"][0]["primitives"][0]["attributes"]["TEXCOORD_0"] = json!(0);
            },
            "mesh \"wheel\", primitive 0: TEXCOORD_0 is a VEC3 of FLOAT",
        ),
        (
            // Of no accessor at all.
            "no-accessors",
            |j| j["accessors"] = json!([]),
            "POSITION is accessor 0, but the file has no accessors",
        ),
        (
            "negative-offset",
            |j| j["accessors"][0]["byteOffset"] = json!(-4),
            "invalid value: integer `-4`, expected a whole number, 0 or more",
        ),
        (
            "beyond",
            |j| j["accessors"][0]["count"] = json!(400),
            "accessor 0 (400 elements of 12 bytes from byte 0) ends beyond buffer view 0's",
        ),
        (
            // The elements fit packed; spaced by a stride they do not, and the stride is said.
            "stride-beyond",
            |j| j["bufferViews"][0]["byteStride"] = json!(16),
            "elements of 12 bytes from byte 0, 16 apart by the view's byteStride: ",
        ),
        (
            "indices-beyond",
            |j| {
                let i = j["meshes"][0]["primitives"][0]["indices"].as_u64().unwrap() as usize;
                j["accessors"][i]["count"] = json!(300)
            },
            "(300 elements of 2 bytes from byte 0) ends beyond buffer view",
        ),
        (
            "view-beyond",
            |j| j["bufferViews"][0]["byteLength"] = json!(1_000_000),
            "buffer view 0 ends beyond buffer 0's",
        ),
        (
            "position-index",
            |j| j["meshes"][0]["primitives"][0]["attributes"]["POSITION"] = json!(99),
            "POSITION is accessor 99, but the file has only accessors 0 to",
        ),
        (
            // The buffer's file is named, being the one that is short.
            "short-buffer",
            |j| j["buffers"] = json!([{ "uri": "short-buffer.bin", "byteLength": 1_000_000 }]),
            "short-buffer.bin) has 104 bytes of the 1000000 it declares",
        ),
        (
            "one-element",
            |j| {
                j["accessors"][0]["count"] = json!(1);
                j["accessors"][0]["byteOffset"] = json!(1_000);
            },
            "accessor 0 (1 element of 12 bytes from byte 1000) ends beyond buffer view 0's",
        ),
        (
            "missing-buffer",
            |j| j["buffers"] = json!([{ "uri": "absent.bin", "byteLength": 100_000 }]),
            "buffer 0: cannot read",
        ),
        (
            "not-a-file",
            |j| j["buffers"] = json!([{ "uri": "file:///dev/zero", "byteLength": 100_000 }]),
            "buffer 0: cannot read /dev/zero: not a regular file",
        ),
        (
            "bad-escape",
            |j| j["buffers"] = json!([{ "uri": "a%FF.bin", "byteLength": 100_000 }]),
            "is not UTF-8 once decoded",
        ),
        (
            "too-many-sparse",
            |j| {
                j["accessors"][0]["sparse"] = json!({ "count": 9,
                    "indices": { "bufferView": 0, "componentType": 5125 },
                    "values": { "bufferView": 0 } })
            },
            "accessor 0's sparse values (9 elements of 12 bytes from byte 0) ends beyond",
        ),
        (
            // Within its views, but more substitutes than the accessor's three elements.
            "sparse-count",
            |j| {
                j["accessors"][0]["count"] = json!(3);
                j["accessors"][0]["sparse"] = json!({ "count": 4,
                    "indices": { "bufferView": 0, "componentType": 5125 },
                    "values": { "bufferView": 0 } })
            },
            "sparse substitutes more elements than it has",
        ),
        (
            // Indices 1, 3, 1 from the faces: 3 is beyond the accessor's three elements.
            "sparse-index",
            |j| {
                j["accessors"][0]["count"] = json!(3);
                j["accessors"][0]["sparse"] = json!({ "count": 3,
                    "indices": { "bufferView": 2, "byteOffset": 10, "componentType": 5123 },
                    "values": { "bufferView": 0 } })
            },
            "accessor 0's sparse index 3 is beyond its 3 elements",
        ),
        (
            // Indices 0, 2, 1 from the faces: each inside, but not increasing, as glTF's are.
            "sparse-order",
            |j| {
                j["accessors"][0]["count"] = json!(3);
                j["accessors"][0]["sparse"] = json!({ "count": 3,
                    "indices": { "bufferView": 2, "componentType": 5123 },
                    "values": { "bufferView": 0 } })
            },
            "accessor 0's sparse indices do not increase: 1 follows 2",
        ),
        (
            // No view: 2⁴⁰ zeros, which the reader would make, from a file of a few bytes.
            "sparse-without-view",
            |j| {
                j["accessors"][0]["count"] = json!(1u64 << 40);
                j["accessors"][0].as_object_mut().unwrap().remove("bufferView");
                j["accessors"][0]["sparse"] = json!({ "count": 3,
                    "indices": { "bufferView": 2, "componentType": 5123 },
                    "values": { "bufferView": 0 } })
            },
            "accessor 0 has 1099511627776 elements and no buffer view: about 36864.0 GiB to read, which this machine cannot allocate",
        ),
        (
            "small-stride",
            |j| j["bufferViews"][0]["byteStride"] = json!(4),
            "buffer view 0's byteStride 4 is less than its element's 12 bytes",
        ),
        (
            "no-elements",
            |j| j["accessors"][0]["count"] = json!(0),
            "accessor 0 has no elements",
        ),
        (
            "missing-image",
            |j| coloured_by(j, json!({ "uri": "absent.png" })),
            "image 0: cannot read",
        ),
        (
            "empty-image",
            |j| coloured_by(j, json!({})),
            "image 0 has neither a uri nor a bufferView",
        ),
        // Bytes that are no image: said as a file that cannot be read is, or of the bytes.
        (
            "undecodable-image",
            |j| coloured_by(j, json!({ "uri": "undecodable-image.bin" })),
            "undecodable-image.bin: ",
        ),
        (
            "undecodable-data",
            |j| coloured_by(j, json!({ "uri": "data:image/png;base64,AAAA" })),
            "image 0: cannot decode its bytes: ",
        ),
        // A data URI not in base64, and base64 that is not: said as such, in a clause.
        (
            "plain-data",
            |j| coloured_by(j, json!({ "uri": "data:image/png,abc" })),
            "image 0's data URI is not base64 (`data:TYPE;base64,…`)",
        ),
        (
            "bad-base64",
            |j| coloured_by(j, json!({ "uri": "data:image/png;base64,!!!!" })),
            "image 0's data URI: invalid byte 33, offset 0",
        ),
    ];
    for (name, break_it, want) in cases {
        let mut g = wedge();
        break_it(&mut g.json);
        let path = g.write_gltf(&dir, name);
        let out = dir.join(format!("{name}.png"));
        let o = traco(&[
            "render",
            path.to_str().unwrap(),
            "-o",
            out.to_str().unwrap(),
            "--quiet",
        ]);
        let e = stderr(&o);
        assert_eq!(o.status.code(), Some(2), "{name}: {e}");
        assert_eq!(e.lines().count(), 1, "{name}: {e}");
        assert!(e.contains(want), "{name}: {e}");
        assert!(!out.exists(), "{name}");
        // A fault of a part of the JSON is placed at it; those found later, reading the nodes
        // or decoding an image, name the part alone.
        let placed = e.contains(&format!("{name}.gltf:"))
            && e.split(".gltf:")
                .nth(1)
                .is_some_and(|r| r.starts_with(|c: char| c.is_ascii_digit()));
        let later = ["cycle", "undecodable-image", "undecodable-data"].contains(&name);
        assert_eq!(placed, !later, "{name}: {e}");
    }
}

/// What a file uses that traco does not read is said once, with what it does to the image: an
/// extension it may ignore; and where nothing is left to render, the error says why.
#[test]
fn what_traco_does_not_read_is_said() {
    let dir = temp_dir("gltf-unread");
    let in_material = |material: Option<Value>| {
        let mut g = Gltf::new();
        let m = material.map(|m| g.push("materials", m));
        let mesh = g.mesh(&WEDGE, None, None, Some(&WEDGE_FACES), m, 4);
        g.root(json!({ "mesh": mesh }));
        g
    };
    let wedge = || in_material(Some(crate::builder::matte()));
    let warnings = |g: &mut Gltf, name: &str| {
        let path = g.write_gltf(&dir, name);
        scene::load_file(&path).unwrap().warnings
    };
    // Negative control: the plain wedge loads without a word.
    assert_eq!(warnings(&mut wedge(), "plain"), Vec::<String>::new());
    // glTF's default material, a rough metal, keeps nothing of the Phong contract but the
    // ambient term: said, as is any such material.
    let dark = "a metal of roughness 1, keeps only the ambient term of traco's Phong mapping: \
                it is black but for `ambient_light`";
    assert_eq!(
        warnings(&mut in_material(None), "default"),
        [format!("the default material, {dark}")]
    );
    let metal = json!({ "pbrMetallicRoughness": { "roughnessFactor": 1.0 } });
    assert_eq!(
        warnings(&mut in_material(Some(metal)), "rough-metal"),
        [format!("material 0, {dark}")]
    );
    // An emissive texture is scaled by its factor, glTF's default [0, 0, 0]: emission is said
    // to be ignored only where the factor gives some (its image, unread, may be missing).
    let emissive = |factor: Option<[f64; 3]>| {
        let mut g = wedge();
        g.push("images", json!({ "uri": "unread.png" }));
        g.push("textures", json!({ "source": 0 }));
        let mut material = crate::builder::matte();
        material["emissiveTexture"] = json!({ "index": 0 });
        if let Some(f) = factor {
            material["emissiveFactor"] = json!(f);
        }
        g.json["materials"][0] = material;
        g
    };
    assert_eq!(
        warnings(&mut emissive(None), "dark-emission"),
        Vec::<String>::new()
    );
    assert_eq!(
        warnings(&mut emissive(Some([0.0, 0.0, 0.0])), "zero-emission"),
        Vec::<String>::new()
    );
    assert_eq!(
        warnings(&mut emissive(Some([0.0, 0.5, 0.0])), "emission"),
        ["material 0 has emission, which traco ignores"]
    );
    // A point light's range must be positive (the schema's rule): else it is said to be dropped.
    let ranged = |range: f64| {
        let mut g = wedge();
        g.json["extensionsUsed"] = json!(["KHR_lights_punctual"]);
        g.json["extensions"] = json!({ "KHR_lights_punctual": { "lights": [
            { "type": "point", "range": range }] } });
        g.root(json!({ "extensions": { "KHR_lights_punctual": { "light": 0 } } }));
        g
    };
    assert_eq!(warnings(&mut ranged(2.0), "ranged"), Vec::<String>::new());
    let path = ranged(0.0).write_gltf(&dir, "zero-range");
    let s = scene::load_file(&path).unwrap();
    assert_eq!(
        s.warnings,
        ["node 1: a point light's range of 0 is not positive: the light reaches everywhere"]
    );
    assert_eq!(s.lights[0].range, None);
    // A light placed beyond f32 (1e39 reads as infinity) is skipped as such a mesh is, and said;
    // the same light placed within range is kept (the control).
    let mut far = ranged(2.0);
    far.json["nodes"][1]["translation"] = json!([1e39, 0.0, 0.0]);
    let path = far.write_gltf(&dir, "far-light");
    let s = scene::load_file(&path).unwrap();
    assert_eq!(
        s.warnings,
        ["node 1 has a transform with a number beyond f32's range or a product that overflows: its light is skipped"]
    );
    // Only the light that shines from the camera when a file has none.
    assert_eq!(s.lights.len(), 1);
    assert_eq!(s.lights[0].position, s.camera.position);
    let mut near = ranged(2.0);
    near.json["nodes"][1]["translation"] = json!([1e30, 0.0, 0.0]);
    assert_eq!(warnings(&mut near, "near-light"), Vec::<String>::new());
    let mut g = wedge();
    // Named once however often the file lists it.
    g.json["extensionsUsed"] = json!([
        "KHR_materials_unlit",
        "KHR_materials_ior",
        "KHR_texture_transform",
        "KHR_materials_unlit"
    ]);
    assert_eq!(
        warnings(&mut g, "used"),
        ["uses KHR_materials_unlit, which traco does not read: unlit materials are shaded by the lights"]
    );
    // A node's matrix beside its TRS, or projective; a triangle list of 14 indices.
    let mut g = wedge();
    g.json["nodes"][0]["matrix"] =
        json!([1.0, 0.0, 0.0, 0.5, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 1.0]);
    g.json["nodes"][0]["scale"] = json!([2.0, 2.0, 2.0]);
    let w = warnings(&mut g, "matrix");
    assert_eq!(
        w,
        [
            "node 0 has a matrix and translation, rotation or scale, which glTF does not allow: the matrix is taken",
            "node 0's matrix is projective (its bottom row is [0.5, 0.0, 0.0, 1.0]): its affine part is taken"
        ]
    );
    // A rotation that is not a unit quaternion would scale the mesh: it is normalised, and said.
    let turned = |q: [f32; 4], name: &str| {
        let mut g = wedge();
        g.json["nodes"][0]["rotation"] = json!(q);
        let path = g.write_gltf(&dir, name);
        let s = scene::load_file(&path).unwrap();
        (s.instances[0].transform, s.warnings)
    };
    let h = std::f32::consts::FRAC_1_SQRT_2;
    let (unit, w) = turned([0.0, 0.0, h, h], "unit-rotation");
    assert_eq!(w, Vec::<String>::new());
    let (long, w) = turned([0.0, 0.0, 1.0, 1.0], "long-rotation");
    assert_eq!(
        w,
        ["node 0's rotation [0.0, 0.0, 1.0, 1.0] is not a unit quaternion: it is normalised"]
    );
    let (a, b) = (
        unit.object_to_world().matrix3,
        long.object_to_world().matrix3,
    );
    assert!(a.abs_diff_eq(b, 1e-7), "{a} against {b}");
    assert!((b.determinant() - 1.0).abs() < 1e-6, "{b}");
    let (none, w) = turned([0.0; 4], "zero-rotation");
    assert_eq!(
        w,
        ["node 0's rotation [0.0, 0.0, 0.0, 0.0] is not a unit quaternion: no rotation is taken"]
    );
    assert_eq!(none.object_to_world().matrix3, glam::DMat3::IDENTITY);
    // A node outside the scene rendered is not warned of.
    let mut g = wedge();
    g.push(
        "nodes",
        json!({ "matrix": [1.0, 0.0, 0.0, 0.5, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 1.0] }),
    );
    assert_eq!(warnings(&mut g, "unused-node"), Vec::<String>::new());
    // A GLB longer than its header declares: the bytes beyond are named.
    let path = wedge().write_glb(&dir, "trailing");
    let mut bytes = std::fs::read(&path).unwrap();
    let declared = bytes.len();
    bytes.extend_from_slice(&[0; 8]);
    std::fs::write(&path, &bytes).unwrap();
    assert_eq!(
        scene::load_file(&path).unwrap().warnings,
        [format!("a GLB file of {} bytes whose header declares {declared}: the 8 bytes beyond are ignored", declared + 8)]
    );
    // A header that understates its own chunks: they are read as they lie, and that is said.
    let path = wedge().write_glb(&dir, "understated");
    let mut bytes = std::fs::read(&path).unwrap();
    let length = bytes.len() as u32 - 8;
    bytes[8..12].copy_from_slice(&length.to_le_bytes());
    std::fs::write(&path, &bytes).unwrap();
    assert_eq!(
        scene::load_file(&path).unwrap().warnings,
        [format!("a GLB file of {} bytes whose header declares {length}, less than its chunks hold: they are read as they lie", bytes.len())]
    );
    // A header that ends at the JSON chunk, leaving the BIN chunk out: read as the chunks lie.
    let path = wedge().write_glb(&dir, "json-only-length");
    let mut bytes = std::fs::read(&path).unwrap();
    let json_chunk = u32::from_le_bytes(bytes[12..16].try_into().unwrap());
    let length = 12 + 8 + json_chunk;
    bytes[8..12].copy_from_slice(&length.to_le_bytes());
    std::fs::write(&path, &bytes).unwrap();
    assert_eq!(
        scene::load_file(&path).unwrap().warnings,
        [format!("a GLB file of {} bytes whose header declares {length}, less than its chunks hold: they are read as they lie", bytes.len())]
    );
    for (extra, said) in [
        (
            &[0, 1][..],
            "14 vertices for a triangle list, not a multiple of 3: the last two are ignored",
        ),
        (
            &[0],
            "13 vertices for a triangle list, not a multiple of 3: the last one is ignored",
        ),
    ] {
        let mut g = Gltf::new();
        let faces: Vec<u16> = WEDGE_FACES.iter().chain(extra).copied().collect();
        let m = g.push("materials", crate::builder::matte());
        let mesh = g.mesh(&WEDGE, None, None, Some(&faces), Some(m), 4);
        g.root(json!({ "mesh": mesh }));
        assert_eq!(
            warnings(&mut g, "leftover"),
            [format!("mesh 0, primitive 0: {said}")]
        );
    }
    // Nothing left to render: the error holds the warnings that say why.
    let mut g = wedge();
    g.json["nodes"][0]["translation"] = json!([1e39, 0.0, 0.0]);
    let path = g.write_gltf(&dir, "beyond-f32");
    let e = scene::load_file(&path).unwrap_err().to_string();
    assert!(
        e.contains(
            "no triangles to render (node 0 has a transform with a number beyond f32's range"
        ),
        "{e}"
    );
}

/// Warnings of what a scene file names (a mesh, its OBJ file, an import) are said at that place
/// in the scene file, as its errors are; a file imported twice is warned of once, at the first.
/// What has no one place (a texture on no material) is said after the file's name alone.
#[test]
fn warnings_are_said_at_the_place_in_the_scene_file_they_are_of() {
    let dir = temp_dir("gltf-located-warnings");
    let mut g = Gltf::new();
    let m = g.push("materials", crate::builder::matte());
    let wedge = g.mesh(&WEDGE, None, None, Some(&WEDGE_FACES), Some(m), 4);
    let lines = g.mesh(&WEDGE, None, None, Some(&[0, 1, 1, 2]), Some(m), 1);
    g.root(json!({ "mesh": wedge }));
    g.root(json!({ "mesh": lines }));
    g.write_gltf(&dir, "lines");
    std::fs::write(
        dir.join("a.obj"),
        "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\nl 1 2\n",
    )
    .unwrap();
    let text = "[camera]\nposition = [0.0, 0.0, 5.0]\nlook_at = [0.0, 0.0, 0.0]\n\
                [textures.lonely]\ntype = \"checker\"\n\
                [meshes.flat]\npositions = [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [2.0, 0.0, 0.0], \
                [0.0, 1.0, 0.0]]\ntriangles = [[0, 1, 2], [0, 1, 3]]\n\
                [meshes.obj]\nfile = \"a.obj\"\n\
                [[objects]]\ntype = \"mesh\"\nmesh = \"flat\"\n\
                [[objects]]\ntype = \"mesh\"\nmesh = \"obj\"\n\
                [[imports]]\nfile = \"lines.gltf\"\n\
                [[imports]]\nfile = \"lines.gltf\"\n\
                [[lights]]\nposition = [1.0, 2.0, 3.0]\n";
    let scene = dir.join("scene.toml");
    std::fs::write(&scene, text).unwrap();
    // Each mesh keeps its place for what refuses it after loading (the ray queries' limits):
    // its table, or the first import that brought it.
    let loaded = scene::load_file(&scene).unwrap();
    let places: Vec<_> = loaded.meshes.iter().map(|m| m.place).collect();
    assert!(places.len() >= 3, "{places:?}");
    assert_eq!(places[..2], [Some((6, 9)), Some((9, 9))]);
    assert!(
        places[2..].iter().all(|&p| p == Some((18, 8))),
        "{places:?}"
    );
    let out = traco(&["check", scene.to_str().unwrap()]);
    assert!(out.status.success(), "{}", stderr(&out));
    let said: Vec<String> = stderr(&out)
        .lines()
        .filter(|l| l.starts_with("warning: "))
        .map(String::from)
        .collect();
    let s = scene.display();
    let gltf = dir.join("lines.gltf");
    assert_eq!(
        said,
        [
            format!("warning: {s}:6:9: mesh \"flat\": dropped 1 zero-area triangle(s)"),
            format!(
                "warning: {s}:10:8: OBJ file {}: skipped statements traco does not render: 1 `l`",
                dir.join("a.obj").display()
            ),
            format!("warning: {s}:4:11: texture \"lonely\" is on no material"),
            format!(
                "warning: {s}:18:8: {}: skipped 1 primitive(s) of points or lines",
                gltf.display()
            ),
        ],
        "{}",
        stderr(&out)
    );
}
