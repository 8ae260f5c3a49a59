//! The glTF crate's validation faults in the file's own terms: the JSON path as the file names
//! it (the crate names extensions by its Rust fields, `khrLightsPunctual`), what is wrong in
//! words, and the line and column where the path lies in the JSON.

use gltf::json::validation::Error;

/// One line for the crate's faults, and the place of the first: "lights[1].spot: missing".
pub(super) fn validation_fault(
    json: Option<&[u8]>,
    faults: &[(gltf::json::Path, Error)],
) -> (String, Option<(usize, usize)>) {
    let said: Vec<String> = faults
        .iter()
        .map(|(path, e)| {
            // The crate reports a camera without its projection at the camera itself.
            let camera = path
                .to_string()
                .strip_prefix("cameras[")
                .is_some_and(|rest| {
                    rest.strip_suffix(']')
                        .is_some_and(|i| i.bytes().all(|b| b.is_ascii_digit()))
                });
            let what = match e {
                Error::IndexOutOfBounds => "an index beyond its array",
                Error::Invalid => "a value glTF does not allow here",
                Error::Missing if camera => {
                    "neither `perspective` nor `orthographic`, one of which glTF requires"
                }
                Error::Missing => "missing, and glTF requires it",
                Error::Oversize => "a size beyond this machine's",
                Error::Unsupported => "a required extension traco does not read",
            };
            format!("{}: {what}", file_path(&path.to_string()))
        })
        .collect();
    let place = match (json, faults.first()) {
        (Some(json), Some((path, _))) => locate(json, &file_path(&path.to_string())),
        _ => None,
    };
    (format!("invalid glTF: {}", said.join("; ")), place)
}

/// The crate's name of an extension's field → the extension's name in the file, for the
/// extensions Cargo.toml enables (the crate compiles the others' fields out).
const EXTENSIONS: [(&str, &str); 5] = [
    ("khrLightsPunctual", "KHR_lights_punctual"),
    ("ior", "KHR_materials_ior"),
    (
        "pbrSpecularGlossiness",
        "KHR_materials_pbrSpecularGlossiness",
    ),
    ("transmission", "KHR_materials_transmission"),
    ("textureTransform", "KHR_texture_transform"),
];

/// `path` with each key right after `extensions` named as the file names it.
fn file_path(path: &str) -> String {
    let mut out = String::new();
    let mut after_extensions = false;
    for (i, key) in path.split('.').enumerate() {
        if i > 0 {
            out.push('.');
        }
        let (name, rest) = key.split_at(key.find(['[', ' ']).unwrap_or(key.len()));
        let named = EXTENSIONS.iter().find(|(field, _)| *field == name);
        match named {
            Some((_, file)) if after_extensions => out.push_str(file),
            _ => out.push_str(name),
        }
        out.push_str(rest);
        after_extensions = name == "extensions" && rest.is_empty();
    }
    out
}

enum Step {
    Key(String),
    Index(usize),
}

/// The keys and indices of a path (`a.b[2].c`), without what follows its value (` = "EXT_x"`).
fn steps(path: &str) -> Vec<Step> {
    let path = path.split(" = ").next().unwrap_or(path);
    let mut steps = Vec::new();
    for key in path.split('.') {
        let mut parts = key.split('[');
        if let Some(name) = parts.next().filter(|n| !n.is_empty()) {
            steps.push(Step::Key(name.to_string()));
        }
        for index in parts {
            if let Ok(i) = index.trim_end_matches(']').parse() {
                steps.push(Step::Index(i));
            }
        }
    }
    steps
}

/// The place in `json` of what a message of traco's own checks names first ("accessor 3 …" is
/// at `accessors[3]`, "mesh 0, primitive 1: …" at `meshes[0].primitives[1]`): the JSON is text,
/// so its faults found after parsing have a line and column too.
pub(super) fn place_named(json: Option<&[u8]>, message: &str) -> Option<(usize, usize)> {
    // What the messages of `bytes`' checks begin with.
    const ARRAYS: [(&str, &str); 5] = [
        ("buffer view ", "bufferViews"),
        ("buffer ", "buffers"),
        ("accessor ", "accessors"),
        ("mesh ", "meshes"),
        ("image ", "images"),
    ];
    let json = json?;
    let (rest, array) = ARRAYS
        .iter()
        .find_map(|(word, array)| message.strip_prefix(word).map(|rest| (rest, array)))?;
    fn index(text: &str) -> Option<(usize, &str)> {
        let digits = text.bytes().take_while(u8::is_ascii_digit).count();
        text[..digits].parse().ok().map(|i| (i, &text[digits..]))
    }
    let (i, rest) = index(rest)?;
    let mut path = format!("{array}[{i}]");
    if let Some((p, _)) = rest.strip_prefix(", primitive ").and_then(index) {
        path += &format!(".primitives[{p}]");
    }
    locate(json, &path)
}

/// The place in `json` of the value at `path` (`meshes[0].primitives[1]`).
pub(super) fn place_of(json: Option<&[u8]>, path: &str) -> Option<(usize, usize)> {
    locate(json?, path)
}

/// Line and column (from 1, in characters) of the deepest value of `path` that `json` holds: a field
/// that is missing is placed at the object that lacks it. The JSON has parsed already.
fn locate(json: &[u8], path: &str) -> Option<(usize, usize)> {
    let mut at = skip_space(json, 0);
    for step in steps(path) {
        match find(json, at, &step) {
            Some(next) => at = next,
            None => break,
        }
    }
    let before = &json[..at.min(json.len())];
    let line = before.iter().filter(|&&b| b == b'\n').count() + 1;
    let start = before
        .iter()
        .rposition(|&b| b == b'\n')
        .map_or(0, |n| n + 1);
    Some((line, characters(&before[start..]) + 1))
}

/// serde_json's place of a fault, whose column counts the line's bytes through the one at
/// fault, with the column in characters as the scene files' messages count it.
pub(super) fn parser_place(json: Option<&[u8]>, line: usize, byte_column: usize) -> (usize, usize) {
    let column = json
        .and_then(|json| {
            let mut start = 0;
            for _ in 1..line {
                start += json.get(start..)?.iter().position(|&b| b == b'\n')? + 1;
            }
            let end = (start + byte_column).min(json.len());
            Some(characters(&json[start..end]))
        })
        .unwrap_or(byte_column);
    (line, column.max(1))
}

/// Characters in `bytes`, a sequence that is not UTF-8 counted as one.
fn characters(bytes: &[u8]) -> usize {
    String::from_utf8_lossy(bytes).chars().count()
}

/// Where the value of `step` begins inside the object or array at `at`.
fn find(json: &[u8], at: usize, step: &Step) -> Option<usize> {
    let open = *json.get(at)?;
    let mut i = skip_space(json, at + 1);
    let mut index = 0;
    loop {
        match json.get(i)? {
            b'}' | b']' => return None,
            b',' => i = skip_space(json, i + 1),
            _ => {}
        }
        let value = match (open, step) {
            (b'{', Step::Key(want)) => {
                let end = skip_string(json, i)?;
                let key = json.get(i + 1..end - 1)?;
                let colon = skip_space(json, end);
                let value = skip_space(json, colon + 1);
                if key == want.as_bytes() {
                    return Some(value);
                }
                value
            }
            (b'[', Step::Index(want)) => {
                if index == *want {
                    return Some(i);
                }
                index += 1;
                i
            }
            _ => return None,
        };
        i = skip_space(json, skip_value(json, value)?);
    }
}

fn skip_space(json: &[u8], mut i: usize) -> usize {
    while json.get(i).is_some_and(|b| b.is_ascii_whitespace()) {
        i += 1;
    }
    i
}

/// Past the string that begins at `i`.
fn skip_string(json: &[u8], mut i: usize) -> Option<usize> {
    i += 1;
    loop {
        match json.get(i)? {
            b'\\' => i += 2,
            b'"' => return Some(i + 1),
            _ => i += 1,
        }
    }
}

/// Past the value that begins at `i`.
fn skip_value(json: &[u8], i: usize) -> Option<usize> {
    match json.get(i)? {
        b'"' => skip_string(json, i),
        b'{' | b'[' => {
            let (mut depth, mut j) = (0usize, i);
            loop {
                match json.get(j)? {
                    b'"' => {
                        j = skip_string(json, j)?;
                        continue;
                    }
                    b'{' | b'[' => depth += 1,
                    b'}' | b']' => {
                        depth -= 1;
                        if depth == 0 {
                            return Some(j + 1);
                        }
                    }
                    _ => {}
                }
                j += 1;
            }
        }
        _ => {
            let mut j = i;
            while json
                .get(j)
                .is_some_and(|b| !matches!(b, b',' | b'}' | b']') && !b.is_ascii_whitespace())
            {
                j += 1;
            }
            Some(j)
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn extension_fields_are_named_as_the_file_names_them() {
        assert_eq!(
            file_path("extensions.khrLightsPunctual.lights[1].spot"),
            "extensions.KHR_lights_punctual.lights[1].spot"
        );
        assert_eq!(
            file_path("materials[0].extensions.pbrSpecularGlossiness"),
            "materials[0].extensions.KHR_materials_pbrSpecularGlossiness"
        );
        // Negative control: a key of that name elsewhere is the file's own.
        assert_eq!(file_path("nodes[0].ior"), "nodes[0].ior");
    }

    #[test]
    fn a_path_is_placed_at_its_deepest_value_in_the_json() {
        let json = br#"{
  "asset": {"version": "2.0"},
  "lights": [ {"type": "point"}, {"a": [1, "x]}"], "type": "spot"} ],
  "extensionsRequired": ["EXT_foo"]
}"#;
        // Line 3: the second light's object, which lacks `spot`.
        assert_eq!(locate(json, "lights[1].spot"), Some((3, 34)));
        assert_eq!(locate(json, "lights[1].type"), Some((3, 60)));
        assert_eq!(
            locate(json, "extensionsRequired[0] = \"EXT_foo\""),
            Some((4, 26))
        );
        // Nothing of the path found: the document itself.
        assert_eq!(locate(json, "cameras[0]"), Some((1, 1)));
    }

    #[test]
    fn columns_count_characters_not_bytes() {
        // "é" and "→" are two and three bytes: the columns that follow them count one each.
        let json = "{\n  \"nodes\": [{\"name\": \"café→\", \"mesh\": x}]\n}".as_bytes();
        assert_eq!(locate(json, "nodes[0].mesh"), Some((2, 39)));
        let Err(gltf::Error::Deserialize(e)) = gltf::Gltf::from_slice(json) else {
            panic!("the JSON is invalid at its x");
        };
        assert_eq!(parser_place(Some(json), e.line(), e.column()), (2, 39));
        // Negative control: the parser's own column counts the three bytes more.
        assert_eq!((e.line(), e.column()), (2, 42));
        // Without the text, or at a line the text lacks, the parser's column stands.
        assert_eq!(parser_place(None, 2, 42), (2, 42));
        assert_eq!(parser_place(Some(json), 9, 5), (9, 5));
        // The end of the text: the parser's column 0 of the line after the last newline.
        let Err(gltf::Error::Deserialize(e)) = gltf::Gltf::from_slice(b"{\n") else {
            panic!("the JSON ends inside its object");
        };
        assert_eq!((e.line(), e.column()), (2, 0));
        assert_eq!(parser_place(Some(b"{\n"), 2, 0), (2, 1));
    }
}
