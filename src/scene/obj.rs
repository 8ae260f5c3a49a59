//! Wavefront OBJ files: the part of the format a triangle mesh needs (`v`, `vt`, `vn`, `f`),
//! read in f64 like the rest of the scene, every fault placed at its line and column.

use super::mesh::ObjData;
use glam::{DVec2, DVec3};
use std::collections::{BTreeMap, HashMap};
use std::path::Path;

/// Statements that say nothing about the mesh's shape: names, groups, smoothing groups and
/// materials (traco's come from the scene).
const IGNORED: [&[u8]; 5] = [b"o", b"g", b"s", b"usemtl", b"mtllib"];

/// The OBJ file `path` whose contents are `bytes` (read once by the caller, which also
/// fingerprints them), every model merged into one mesh and each face a fan of triangles; with
/// the warnings it gives. Its material libraries are not read.
pub fn read_obj(path: &Path, bytes: &[u8]) -> Result<(ObjData, Vec<String>), String> {
    let name = path.display();
    let mut reader = Reader::default();
    // Windows tools may begin the file with a byte-order mark; old Mac ones end lines with CR
    // alone, which is a line end wherever no LF follows it.
    let bytes = bytes.strip_prefix(b"\xef\xbb\xbf").unwrap_or(bytes);
    let ends =
        |i: usize| bytes[i] == b'\n' || (bytes[i] == b'\r' && bytes.get(i + 1) != Some(&b'\n'));
    let mut start = 0;
    let lines = (0..=bytes.len())
        .filter(|&i| i == bytes.len() || ends(i))
        .map(|i| {
            let line = &bytes[start..i];
            start = i + 1;
            line
        });
    // A statement goes on past a line that ends in a backslash (outside a comment), joined to
    // the next by a space; faults are placed on the line where their byte lies.
    let mut statement = Vec::new();
    let mut lines = lines.enumerate().peekable();
    while let Some((l, line)) = lines.next() {
        let trimmed = line.trim_ascii_end();
        let joins = trimmed.ends_with(b"\\") && !line.contains(&b'#');
        reader.parts.push((l + 1, statement.len()));
        match joins {
            true => {
                statement.extend_from_slice(&trimmed[..trimmed.len() - 1]);
                statement.push(b' ');
            }
            false => statement.extend_from_slice(line),
        }
        if joins && lines.peek().is_some() {
            continue;
        }
        reader.line(&statement).map_err(|(at, fault)| {
            format!("OBJ file {name}:{}: {fault}", reader.place(&statement, at))
        })?;
        statement.clear();
        reader.parts.clear();
    }
    // Positive indices count from the file's start, so a face may name what comes after it.
    let counts = [
        reader.positions.len(),
        reader.uvs.len(),
        reader.normals.len(),
    ];
    for (k, ahead) in reader.ahead.iter().enumerate() {
        if let Some((index, place, text)) = ahead {
            if *index as usize > counts[k] {
                let kind = ["vertex", "texture coordinate", "normal"][k];
                return Err(format!(
                    "OBJ file {name}:{place}: face {kind} {text:?} {}",
                    not_one_of(counts[k], false)
                ));
            }
        }
    }
    let skipped: Vec<String> = (reader.skipped.iter())
        .map(|(k, n)| format!("{n} `{}`", String::from_utf8_lossy(k)))
        .collect();
    if reader.triangles.is_empty() {
        let only = match skipped.is_empty() {
            true => String::new(),
            false => format!(
                " (only statements traco does not render: {})",
                skipped.join(", ")
            ),
        };
        return Err(format!("OBJ file {name} has no faces{only}"));
    }
    let mut warnings = Vec::new();
    let not_simple = reader.clip_polygons();
    if not_simple > 0 {
        warnings.push(format!(
            "OBJ file {name}: {not_simple} face(s) cross themselves (or are concave with more than {} corners): filled as fans about their first corner",
            super::polygon::MAX_CLIPPED_CORNERS
        ));
    }
    if reader.weighted > 0 {
        warnings.push(format!(
            "OBJ file {name}: {} position(s) carry a weight w other than 1, which traco ignores (OBJ's w is for rational curves)",
            reader.weighted
        ));
    }
    if !skipped.is_empty() {
        warnings.push(format!(
            "OBJ file {name}: skipped statements traco does not render: {}",
            skipped.join(", ")
        ));
    }
    // An attribute on every face vertex, or on none: where only some name one, it is dropped.
    let mut every = |what: &str, missing: usize| {
        if missing > 0 && missing < reader.face_vertices {
            warnings.push(format!(
                "OBJ file {name}: {missing} of {} face vertices name no {what}, so the mesh has none",
                reader.face_vertices
            ));
        }
        missing == 0
    };
    let has_uvs = every("texture coordinate (`vt`)", reader.missing[0]);
    let has_normals = every("normal (`vn`)", reader.missing[1]);
    let data = ObjData {
        positions: (reader.vertices.iter())
            .map(|v| reader.positions[v[0] as usize])
            .collect(),
        uvs: has_uvs.then(|| {
            (reader.vertices.iter())
                .map(|v| reader.uvs[v[1] as usize - 1])
                .collect()
        }),
        normals: has_normals.then(|| {
            (reader.vertices.iter())
                .map(|v| reader.normals[v[2] as usize - 1])
                .collect()
        }),
        triangles: reader.triangles,
    };
    Ok((data, warnings))
}

/// Why a face's index names nothing: `n` defined in the file, or before the face (`before`, for
/// a negative index, which counts back from it).
fn not_one_of(n: usize, before: bool) -> String {
    let which = match before {
        true => "defined before it",
        false => "the file defines",
    };
    match (n, before) {
        (0, true) => "is not one: none is defined before it".into(),
        (0, false) => "is not one: the file defines none".into(),
        (1, _) => format!("is not the one {which}"),
        (n, _) => format!("is not one of the {n} {which}"),
    }
}

/// The 1-based column, in characters, of byte `at` of `line`.
fn column(line: &[u8], at: usize) -> usize {
    String::from_utf8_lossy(&line[..at.min(line.len())])
        .chars()
        .count()
        + 1
}

#[derive(Default)]
struct Reader {
    positions: Vec<DVec3>,
    uvs: Vec<DVec2>,
    normals: Vec<DVec3>,
    /// Each distinct (position, texture coordinate + 1, normal + 1) a face names, 0 for none:
    /// the mesh's vertices, in the order first named.
    vertices: Vec<[u32; 3]>,
    index_of: HashMap<[u32; 3], u32>,
    triangles: Vec<[u32; 3]>,
    face_vertices: usize,
    /// Face vertices without a texture coordinate, and without a normal.
    missing: [usize; 2],
    /// Statements of other kinds, by keyword.
    skipped: BTreeMap<Vec<u8>, usize>,
    /// The statement being read: each of its lines' number, from 1, and where the line
    /// begins in the statement (more than one where a backslash continues it).
    parts: Vec<(usize, usize)>,
    /// Positions with a weight w other than 1.
    weighted: usize,
    /// For each kind of index, the largest positive one beyond what was defined when a face
    /// named it, with its place and text: checked once the whole file is read.
    ahead: [Option<(i64, String, String)>; 3],
    /// Faces of more than three corners: their fan's first triangle and their corner count.
    polygons: Vec<(usize, usize)>,
}

/// A fault at a byte offset of its line.
type Fault = (usize, String);

impl Reader {
    /// "L:C", the line and column of byte `at` of the statement `line`: after the file's name,
    /// as every other place traco names.
    fn place(&self, line: &[u8], at: usize) -> String {
        let &(number, start) = (self.parts.iter())
            .rfind(|&&(_, start)| start <= at)
            .unwrap_or(&(0, 0));
        let column = column(&line[start.min(line.len())..], at.saturating_sub(start));
        format!("{number}:{column}")
    }

    fn line(&mut self, line: &[u8]) -> Result<(), Fault> {
        // A comment ends the line's statement.
        let end = line.iter().position(|&b| b == b'#').unwrap_or(line.len());
        let mut words = words(&line[..end]);
        let Some((_, keyword)) = words.next() else {
            return Ok(());
        };
        let rest: Vec<(usize, &[u8])> = words.collect();
        match keyword {
            b"v" => {
                let n = numbers(&rest, "position")?;
                // x y z, then an optional weight w (for rational curves) or a colour r g b.
                if ![3, 4, 6].contains(&n.len()) {
                    return Err((
                        0,
                        format!(
                            "a position of {} numbers, not 3 (x y z), 4 (with w) or 6 (with a colour)",
                            n.len()
                        ),
                    ));
                }
                self.positions.push(DVec3::new(n[0], n[1], n[2]));
                self.weighted += usize::from(n.len() == 4 && n[3] != 1.0);
            }
            b"vt" => {
                let n = numbers(&rest, "texture coordinate")?;
                if !(1..=3).contains(&n.len()) {
                    return Err((
                        0,
                        format!("a texture coordinate of {} numbers, not 1 to 3", n.len()),
                    ));
                }
                self.uvs
                    .push(DVec2::new(n[0], n.get(1).copied().unwrap_or(0.0)));
            }
            b"vn" => {
                let n = numbers(&rest, "normal")?;
                if n.len() != 3 {
                    return Err((0, format!("a normal of {} numbers, not 3", n.len())));
                }
                self.normals.push(DVec3::new(n[0], n[1], n[2]));
            }
            b"f" => self.face(line, &rest)?,
            k if IGNORED.contains(&k) => {}
            // A statement of another kind (`l`, `p`, curves, surfaces) has a name of letters,
            // digits and `_`: anything else is no OBJ (a binary file, say).
            k if k.iter().all(|b| b.is_ascii_alphanumeric() || *b == b'_') => {
                *self.skipped.entry(k.to_vec()).or_default() += 1
            }
            _ => return Err((0, "not an OBJ statement".into())),
        }
        Ok(())
    }

    /// Each polygon of more than three corners, as its fan's first triangle and its corners'
    /// count, triangulated by `polygon::triangulate`. Returns how many are not simple (filled
    /// as fans).
    fn clip_polygons(&mut self) -> usize {
        let mut not_simple = 0;
        for &(first, n) in &self.polygons {
            let fan = &self.triangles[first..first + n - 2];
            let corners: Vec<u32> = [fan[0][0], fan[0][1]]
                .into_iter()
                .chain(fan.iter().map(|t| t[2]))
                .collect();
            let at: Vec<DVec3> = (corners.iter())
                .map(|&c| self.positions[self.vertices[c as usize][0] as usize])
                .collect();
            match super::polygon::triangulate(&at) {
                Some(triangles) => {
                    for (slot, t) in self.triangles[first..].iter_mut().zip(triangles) {
                        *slot = t.map(|k| corners[k]);
                    }
                }
                None => not_simple += 1,
            }
        }
        not_simple
    }

    /// A polygon as a fan of triangles about its first vertex.
    fn face(&mut self, line: &[u8], refs: &[(usize, &[u8])]) -> Result<(), Fault> {
        if refs.len() < 3 {
            return Err((
                0,
                format!("a face of {} vertices, not at least 3", refs.len()),
            ));
        }
        let mut corners = Vec::with_capacity(refs.len());
        for &(at, word) in refs {
            let key = self.vertex(line, at, word)?;
            self.face_vertices += 1;
            self.missing[0] += usize::from(key[1] == 0);
            self.missing[1] += usize::from(key[2] == 0);
            let next = self.vertices.len() as u32;
            let index = *self.index_of.entry(key).or_insert(next);
            if index == next {
                if next == u32::MAX {
                    return Err((at, "more vertices than a mesh holds (2^32 - 1)".into()));
                }
                self.vertices.push(key);
            }
            corners.push(index);
        }
        // A fan for now: where the polygon is concave its triangles are replaced once every
        // position is known (`clip_polygons`), a face naming later lines too.
        if corners.len() > 3 {
            self.polygons.push((self.triangles.len(), corners.len()));
        }
        for pair in corners[1..].windows(2) {
            self.triangles.push([corners[0], pair[0], pair[1]]);
        }
        Ok(())
    }

    /// One `v`, `v/vt`, `v//vn` or `v/vt/vn` of a face: indices from 1, negative ones counted
    /// back from the last defined before the face.
    fn vertex(&mut self, line: &[u8], at: usize, word: &[u8]) -> Result<[u32; 3], Fault> {
        let fields: Vec<&[u8]> = word.split(|&b| b == b'/').collect();
        if fields.len() > 3 {
            return Err((
                at,
                format!(
                    "face vertex {:?} has more than three indices",
                    String::from_utf8_lossy(word)
                ),
            ));
        }
        let counts = [self.positions.len(), self.uvs.len(), self.normals.len()];
        let mut key = [0u32; 3];
        let mut offset = at;
        for (k, field) in fields.iter().enumerate() {
            if field.is_empty() && k > 0 {
                offset += 1;
                continue;
            }
            // Where the word is "4" its index is too; an empty one names the word.
            let (place, text) = if field.is_empty() {
                (at, word)
            } else {
                (offset, *field)
            };
            let kind = ["vertex", "texture coordinate", "normal"][k];
            let parsed = std::str::from_utf8(text)
                .ok()
                .and_then(|t| t.parse::<i64>().ok());
            let digits = text.iter().all(u8::is_ascii_digit) && !text.is_empty();
            if parsed.is_none() && digits {
                return Err((
                    place,
                    format!(
                        "face {kind} {:?} is beyond any index a mesh holds",
                        String::from_utf8_lossy(text)
                    ),
                ));
            }
            let Some(i) = parsed.filter(|&i| i != 0) else {
                return Err((
                    place,
                    format!(
                        "face {kind} {:?} is not an index (a whole number: from 1, or back from -1)",
                        String::from_utf8_lossy(text)
                    ),
                ));
            };
            let count = counts[k] as i64;
            let resolved = if i < 0 { count + i } else { i - 1 };
            if i > count {
                if self.ahead[k].as_ref().is_none_or(|a| i > a.0) {
                    let place = self.place(line, place);
                    self.ahead[k] = Some((i, place, String::from_utf8_lossy(text).into_owned()));
                }
            } else if resolved < 0 {
                return Err((
                    place,
                    format!(
                        "face {kind} {:?} {}",
                        String::from_utf8_lossy(text),
                        not_one_of(count as usize, true)
                    ),
                ));
            }
            // Texture coordinates and normals are stored 1-based, 0 meaning none. An index
            // beyond u32 is beyond the file too, which is refused once it is read.
            key[k] = (resolved.min(i64::from(u32::MAX) - 1) as u32) + u32::from(k > 0);
            offset += field.len() + 1;
        }
        Ok(key)
    }
}

/// The words of a line, each with its byte offset.
fn words(line: &[u8]) -> impl Iterator<Item = (usize, &[u8])> {
    let start = line.as_ptr() as usize;
    line.split(|b| b.is_ascii_whitespace())
        .filter(|w| !w.is_empty())
        .map(move |w| (w.as_ptr() as usize - start, w))
}

/// Every word a finite number.
fn numbers(words: &[(usize, &[u8])], kind: &str) -> Result<Vec<f64>, Fault> {
    (words.iter())
        .map(|&(at, word)| {
            let Ok(text) = std::str::from_utf8(word) else {
                return Err((at, "not UTF-8 text".to_string()));
            };
            match text.parse::<f64>() {
                Ok(x) if x.is_finite() => Ok(x),
                Ok(_) => Err((at, format!("{kind} {text:?} is not a finite number"))),
                Err(_) => Err((at, format!("{kind} {text:?} is not a number"))),
            }
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn read(obj: &str) -> Result<(ObjData, Vec<String>), String> {
        read_obj(Path::new("m.obj"), obj.as_bytes())
    }

    fn fault(obj: &[u8]) -> String {
        match read_obj(Path::new("m.obj"), obj) {
            Ok(_) => panic!("{:?} was read", String::from_utf8_lossy(obj)),
            Err(e) => e,
        }
    }

    const TRIANGLE: &str = "v 0 0 0\nv 1 0 0\nv 0 1 0\n";

    /// Lines drawn from OBJ's words and what breaks them: every file is read or refused in one
    /// line naming it, never a panic, and what is read is consistent (every triangle's indices
    /// in range, one normal and one uv per vertex where there are any, finite numbers).
    #[test]
    fn drawn_files_are_read_consistently_or_refused_in_one_line() {
        let numbers: [&[u8]; 6] = [b"0", b"1", b"-2", b"0.5", b"3", b"1e-300"];
        let refs: [&[u8]; 9] = [
            b"1", b"2", b"3", b"-1", b"1/1", b"1//1", b"2/2/2", b"4", b"-2/1",
        ];
        let odd: [&[u8]; 15] = [
            b"\\",
            b"1e309",
            b"nan",
            b"3/",
            b"//",
            b"1/1/1/1",
            b"99999999999",
            b"\xff",
            b"#",
            b"\t",
            b"\r",
            b"x",
            b"0",
            b"l",
            b"\xef\xbb\xbf",
        ];
        let mut state = 0x9e37_79b9_7f4a_7c15u64;
        let mut next = |n: usize| {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            (state % n as u64) as usize
        };
        let (mut read, mut refused) = (0, 0);
        for _ in 0..20_000 {
            // Mostly a start to build on: three positions, a uv and a normal.
            let start = "v 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nvn 0 0 1\n";
            let mut obj = if next(4) > 0 {
                start.as_bytes().to_vec()
            } else {
                Vec::new()
            };
            for _ in 0..1 + next(10) {
                let (keyword, from, count): (&[u8], &[&[u8]], usize) = match next(16) {
                    0..=4 => (b"v", &numbers, 3),
                    5 => (b"vt", &numbers, 2),
                    6 => (b"vn", &numbers, 3),
                    7..=12 => (b"f", &refs, 3 + next(3)),
                    13 => (b"l", &refs, 2),
                    _ => (odd[next(odd.len())], &odd, next(4)),
                };
                obj.extend_from_slice(keyword);
                for _ in 0..count {
                    obj.push(b' ');
                    // Now and then a word that breaks the line.
                    let word = match next(40) {
                        0 => odd[next(odd.len())],
                        _ => from[next(from.len())],
                    };
                    obj.extend_from_slice(word);
                }
                obj.push(b'\n');
            }
            match read_obj(Path::new("m.obj"), &obj) {
                Ok((data, _)) => {
                    read += 1;
                    let n = data.positions.len();
                    assert!(data.triangles.iter().flatten().all(|&i| (i as usize) < n));
                    assert!(data.positions.iter().all(|p| p.is_finite()));
                    assert!(data.normals.as_ref().is_none_or(|v| v.len() == n));
                    assert!(data.uvs.as_ref().is_none_or(|v| v.len() == n));
                }
                Err(e) => {
                    refused += 1;
                    assert!(
                        e.starts_with("OBJ file m.obj") && !e.contains('\n'),
                        "{e:?}"
                    );
                }
            }
        }
        // Negative control of the drawing itself: it makes both kinds of file.
        assert!(
            read > 2_000 && refused > 2_000,
            "{read} read, {refused} refused"
        );
    }

    #[test]
    fn a_line_at_fault_is_found_by_its_line_and_column() {
        let e = fault(b"v 0 0 0\nv 1 0 0\nv 0 1 0\nvn 0 0 1\nf 1 2 3\nf 1//1 2//1  4//1\n");
        assert_eq!(
            e,
            "OBJ file m.obj:6:14: face vertex \"4\" is not one of the 3 the file defines"
        );
        let e = fault(b"v 0 0 0\nv 1 0 0\nf 1 2\n");
        assert!(e.contains(":3:1: a face of 2 vertices"), "{e}");
        let e = fault(b"v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1/1 2/1 3/1\n");
        assert!(e.contains("face texture coordinate \"1\""), "{e}");
        // Indices of texture coordinates or normals in a file that defines none.
        for (face, at) in [
            ("1//7 2//7 3//7", "6: face normal \"7\""),
            ("1/5 2/5 3/5", "5: face texture coordinate \"5\""),
        ] {
            let e = fault(format!("{TRIANGLE}f {face}\n").as_bytes());
            let want = format!("OBJ file m.obj:4:{at} is not one: the file defines none");
            assert!(e.starts_with(&want), "{e}");
        }
        // What is no index at all is named so.
        for (face, at) in [
            ("0 1 2", "3: face vertex \"0\""),
            ("1/x 2 3", "5: face texture coordinate \"x\""),
            ("//1 2 3", "3: face vertex \"//1\""),
            ("1.5 2 3", "3: face vertex \"1.5\""),
        ] {
            let e = fault(format!("{TRIANGLE}f {face}\n").as_bytes());
            let want = format!("OBJ file m.obj:4:{at} is not an index");
            assert!(e.starts_with(&want), "{e}");
        }
        let e = fault(format!("{TRIANGLE}f 1 2 18446744073709551616\n").as_bytes());
        assert!(
            e.contains(
                ":4:7: face vertex \"18446744073709551616\" is beyond any index a mesh holds"
            ),
            "{e}"
        );
        // An index beyond what a mesh holds is beyond the file.
        let e = fault(format!("{TRIANGLE}f 1 2 99999999999999\n").as_bytes());
        assert!(
            e.contains(":4:7: face vertex \"99999999999999\" is not one of the 3 the file defines"),
            "{e}"
        );
        let e = fault(format!("{TRIANGLE}f 1/1/1/1 2 3\n").as_bytes());
        assert!(
            e.contains(":4:3: face vertex \"1/1/1/1\" has more than three"),
            "{e}"
        );
        // A number that is none, or not finite, too few or too many numbers, bytes that are
        // not text.
        let e = fault(b"v 0 0 0\nv 0 0 zz\n");
        assert_eq!(e, "OBJ file m.obj:2:7: position \"zz\" is not a number");
        for (obj, message) in [
            (
                &b"v 0 0 0\nvn inf 0 1\n"[..],
                ":2:4: normal \"inf\" is not a finite number",
            ),
            (b"v 0 0 0\nvn 0 1\n", ":2:1: a normal of 2 numbers, not 3"),
            (
                b"v 0 0 0 1 1\n",
                ":1:1: a position of 5 numbers, not 3 (x y z), 4 (with w) or 6 (with a colour)",
            ),
        ] {
            let e = fault(obj);
            assert!(e.ends_with(message), "{e}");
        }
        let e = fault(b"v 0 0 0\nv 1 \xff 0\n");
        assert!(e.ends_with(":2:5: not UTF-8 text"), "{e}");
        let e = fault(b"v 0 0 0\r\nvt 0 0 0 0\r\n");
        assert!(
            e.ends_with(":2:1: a texture coordinate of 4 numbers, not 1 to 3"),
            "{e}"
        );
    }

    #[test]
    fn a_backslash_continues_a_statement_and_faults_keep_their_line() {
        let (data, _) = read("v 0 0 \\\n 0\nv 1 0 0\nv 0 1 0\nv 1 1 0\nf 1 2 \\ \n3 4\\").unwrap();
        assert_eq!(data.positions[0], DVec3::ZERO);
        assert_eq!(data.triangles.len(), 2);
        // A backslash in a comment continues nothing.
        let (data, _) = read(&format!("# C:\\meshes\\\n{TRIANGLE}f 1 2 3\n")).unwrap();
        assert_eq!(data.triangles.len(), 1);
        // A fault on a continued line is placed on it, and so is a face index defined later.
        let e = fault(b"v 0 0 0\nv 1 0 0\nf 1 \\\n  2 x\n");
        assert_eq!(
            e,
            "OBJ file m.obj:4:5: face vertex \"x\" is not an index (a whole number: from 1, or back from -1)"
        );
        let e = fault(format!("{TRIANGLE}f 1 2 \\\n\\\n 9\n").as_bytes());
        assert!(
            e.starts_with("OBJ file m.obj:6:2: face vertex \"9\""),
            "{e}"
        );
    }

    #[test]
    fn what_the_format_allows_is_read() {
        // Comments after the numbers and the face, exponents and signs, a lone u, a weight and
        // a vertex colour, relative indices, CRLF line ends, names that are not UTF-8.
        let obj =
            "# a note\r\ng caf\u{e9}\r\nv 1e3 -2 +0.5 # x\r\nv 1 0 0 1\r\nv 0 1 0 0.5 0.5 0.5\r\n\
                   vt 0.5\r\nvt 0.25 1 0\r\nf -3/1 -2/2 -1/2 # the face\r\n";
        let (data, warnings) = read(obj).unwrap();
        assert!(warnings.is_empty(), "{warnings:?}");
        assert_eq!(data.positions[0], DVec3::new(1e3, -2.0, 0.5));
        assert_eq!(data.positions[1], DVec3::X);
        assert_eq!(data.positions[2], DVec3::Y);
        assert_eq!(
            data.uvs.unwrap(),
            vec![
                DVec2::new(0.5, 0.0),
                DVec2::new(0.25, 1.0),
                DVec2::new(0.25, 1.0)
            ]
        );
        assert_eq!(data.triangles, vec![[0, 1, 2]]);
        let mut latin1 = b"g caf\xe9\n".to_vec();
        latin1.extend_from_slice(TRIANGLE.as_bytes());
        latin1.extend_from_slice(b"f 1 2 3\n");
        assert!(read_obj(Path::new("m.obj"), &latin1).is_ok());
        // A byte-order mark, CR alone ending lines, tabs, empty index fields.
        let (data, _) = read(&format!("\u{feff}{TRIANGLE}f 1 2 3\n")).unwrap();
        assert_eq!(data.triangles.len(), 1);
        for cr in [
            "v 0 0 0\rv 1 0 0\rv 0 1 0\rf 1 2 3\r",
            "v 0 0 0\rv 1 0 0\r\nv 0 1 0\rf 1 2 3\n",
        ] {
            let (data, _) = read(cr).unwrap();
            assert_eq!(data.positions[1], DVec3::X);
        }
        let (data, _) = read("v\t0 0 0\nv 1\t0 0\nv 0 1 0\nf\t1/ 2/ 3/\n").unwrap();
        assert!(data.uvs.is_none() && data.normals.is_none() && data.triangles.len() == 1);
        // A weight other than 1 is ignored, and said to be.
        let (data, warnings) = read(&format!("v 2 4 6 2\n{TRIANGLE}f 1 2 3\n")).unwrap();
        assert_eq!(data.positions[0], DVec3::new(2.0, 4.0, 6.0));
        assert_eq!(
            warnings,
            ["OBJ file m.obj: 1 position(s) carry a weight w other than 1, which traco ignores (OBJ's w is for rational curves)"]
        );
    }

    #[test]
    fn texture_coordinates_and_normals_are_found_by_any_index() {
        // Negative ones back from the last before the face, positive ones ahead of it too.
        let obj = format!(
            "{TRIANGLE}vt 0 0\nvt 1 0\nvn 0 0 1\nf 1/-2/-1 2/-1/-1 3/3/2\nvt 0 1\nvn 0 0 -1\n"
        );
        let (data, _) = read(&obj).unwrap();
        assert_eq!(data.uvs.unwrap(), vec![DVec2::ZERO, DVec2::X, DVec2::Y]);
        assert_eq!(data.normals.unwrap(), vec![DVec3::Z, DVec3::Z, -DVec3::Z]);
        // Texture coordinates on some faces only: none, with a warning.
        let obj = format!("{TRIANGLE}v 1 1 0\nvt 0 0\nf 1/1 2/1 3/1\nf 2 4 3\n");
        let (data, warnings) = read(&obj).unwrap();
        assert!(data.uvs.is_none());
        assert_eq!(
            warnings,
            ["OBJ file m.obj: 3 of 6 face vertices name no texture coordinate (`vt`), so the mesh has none"]
        );
    }

    #[test]
    fn a_face_may_name_vertices_defined_after_it() {
        // Positive indices count from the file's start.
        let (data, _) = read(&format!("f 1 2 3\n{TRIANGLE}")).unwrap();
        assert_eq!(data.triangles, vec![[0, 1, 2]]);
        assert_eq!(data.positions[1], DVec3::X);
        // Negative control: one the whole file does not define is placed at its face.
        let e = fault(format!("f 1 2 9\nf 1 2 4\n{TRIANGLE}").as_bytes());
        assert_eq!(
            e,
            "OBJ file m.obj:1:7: face vertex \"9\" is not one of the 3 the file defines"
        );
        // Of none and of one, said so.
        let e = fault(b"f 1 2 3\n");
        assert_eq!(
            e,
            "OBJ file m.obj:1:7: face vertex \"3\" is not one: the file defines none"
        );
        let e = fault(b"v 0 0 0\nf 1 1 2\n");
        assert_eq!(
            e,
            "OBJ file m.obj:2:7: face vertex \"2\" is not the one the file defines"
        );
        // Negative indices count back from the face, so none may reach ahead.
        let e = fault(format!("f -1 -2 -3\n{TRIANGLE}").as_bytes());
        assert!(
            e.contains(":1:3: face vertex \"-1\" is not one: none is defined before it"),
            "{e}"
        );
    }

    #[test]
    fn positions_are_read_in_f64() {
        // Beyond f32's 24 bits, and beyond its range.
        let (data, _) =
            read("v 100000000 0 0\nv 100000001 0 0\nv 100000000 1 0\nv 1e39 0 0\nf 1 2 3 4\n")
                .unwrap();
        assert_eq!(data.positions[1].x, 100000001.0);
        assert_eq!(data.positions[3].x, 1e39);
    }

    #[test]
    fn convex_polygons_are_fans_concave_ones_are_clipped_and_vertices_are_shared() {
        let (data, _) =
            read("v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nv 0 2 0\nf 1 2 3 4 5\nf 1 3 4\n").unwrap();
        assert_eq!(
            data.triangles,
            vec![[0, 1, 2], [0, 2, 3], [0, 3, 4], [0, 2, 3]]
        );
        assert_eq!(data.positions.len(), 5);
        // A concave face is clipped into triangles that lie inside it, wound as it is, also
        // where it names positions defined after it; a fan would cover its notch.
        let (data, warnings) = read(
            "f 1 2 3 4
v -1 -1 0
v 0 -0.2 0
v 1 -1 0
v 0 1 0
",
        )
        .unwrap();
        assert!(warnings.is_empty(), "{warnings:?}");
        assert_eq!(data.triangles, vec![[3, 0, 1], [1, 2, 3]]);
        assert_ne!(data.triangles, vec![[0, 1, 2], [0, 2, 3]]);
        // One that crosses itself is a fan, with a warning.
        let (data, warnings) = read(
            "v 0 0 0
v 2 2 0
v 2 0 0
v 0 2 0
v 1 3 0
v -1 1 0
f 1 2 3 4 5 6
",
        )
        .unwrap();
        assert_eq!(data.triangles.len(), 4);
        assert_eq!(
            warnings,
            ["OBJ file m.obj: 1 face(s) cross themselves (or are concave with more than 4096 corners): filled as fans about their first corner"]
        );
        // The same position with another normal is another vertex.
        let obj = format!("{TRIANGLE}vn 0 0 1\nvn 0 0 -1\nf 1//1 2//1 3//1\nf 1//2 3//2 2//2\n");
        let (data, _) = read(&obj).unwrap();
        assert_eq!(data.positions.len(), 6);
        assert_eq!(data.normals.unwrap()[3], -DVec3::Z);
    }

    #[test]
    fn lines_points_and_curves_are_skipped_with_a_warning() {
        let (data, warnings) = read(&format!(
            "{TRIANGLE}v 0 0 1\nf 1 2 3\nl 1 2 4\np 4\nvp 0.5\nl 2 3\n"
        ))
        .unwrap();
        assert_eq!(data.triangles, vec![[0, 1, 2]]);
        assert_eq!(
            warnings,
            ["OBJ file m.obj: skipped statements traco does not render: 2 `l`, 1 `p`, 1 `vp`"]
        );
        // Negative control: names, groups, materials and smoothing groups are no warning.
        let (_, warnings) = read(&format!(
            "o a\ng b\ns 1\nmtllib x.mtl\nusemtl m\n{TRIANGLE}f 1 2 3\n"
        ))
        .unwrap();
        assert!(warnings.is_empty(), "{warnings:?}");
        // Lines alone are no mesh.
        assert_eq!(
            fault(format!("{TRIANGLE}l 1 2 3\n").as_bytes()),
            "OBJ file m.obj has no faces (only statements traco does not render: 1 `l`)"
        );
        // A statement whose name is no word is no OBJ: a binary file, say.
        let e = fault(b"v 0 0 0\n\x89PNG\r\n");
        assert_eq!(e, "OBJ file m.obj:2:1: not an OBJ statement");
    }

    #[test]
    fn normals_or_texture_coordinates_on_some_faces_only_are_dropped_with_a_warning() {
        let obj =
            format!("{TRIANGLE}v 1 1 0\nvn 0 0 1\nvt 0 0\nf 1/1/1 2/1/1 3/1/1\nf 2/1 4/1 3/1\n");
        let (data, warnings) = read(&obj).unwrap();
        assert!(data.normals.is_none() && data.uvs.is_some());
        assert_eq!(
            warnings,
            ["OBJ file m.obj: 3 of 6 face vertices name no normal (`vn`), so the mesh has none"]
        );
        // Negative control: on every face, smooth and without a word.
        let obj = format!("{TRIANGLE}v 1 1 0\nvn 0 0 1\nf 1//1 2//1 3//1\nf 2//1 4//1 3//1\n");
        let (data, warnings) = read(&obj).unwrap();
        assert!(data.normals.is_some() && data.uvs.is_none() && warnings.is_empty());
    }

    #[test]
    fn a_zero_normal_is_kept_for_repair_and_a_non_finite_one_refused() {
        let obj = format!("{TRIANGLE}vn 0 0 0\nvn 0 0 1\nf 1//1 2//2 3//2\n");
        let (data, _) = read(&obj).unwrap();
        assert_eq!(data.normals.as_ref().map(Vec::len), Some(3));
        let e = fault(format!("{TRIANGLE}vn nan 0 0\nvn 0 0 1\nf 1//1 2//2 3//2\n").as_bytes());
        assert_eq!(
            e,
            "OBJ file m.obj:4:4: normal \"nan\" is not a finite number"
        );
    }
}
