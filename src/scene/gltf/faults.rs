//! Faults of a glTF file as a whole, in its own terms: nodes placed in ways the format leaves
//! to the reader, and a GLB container's faults.

/// Which nodes the scene rendered (the default, else the first) reaches. Indices out of range
/// are passed over: before the validation (`node_faults`), they are the validation's to name.
pub(super) fn rendered_nodes(root: &gltf::json::Root) -> Vec<bool> {
    let mut shown = vec![false; root.nodes.len()];
    let scene = root.scene.map_or(0, |s| s.value());
    let mut pending: Vec<usize> = root
        .scenes
        .get(scene)
        .map_or(Vec::new(), |s| s.nodes.iter().map(|n| n.value()).collect());
    while let Some(i) = pending.pop() {
        if shown.get(i) == Some(&false) {
            shown[i] = true;
            pending.extend(root.nodes[i].children.iter().flatten().map(|c| c.value()));
        }
    }
    shown
}

/// Nodes whose placement the format leaves to the reader: a matrix beside translation,
/// rotation or scale (glTF allows one; the matrix is taken), or a projective matrix (traco
/// takes its affine part).
pub(super) fn node_faults(root: &gltf::json::Root, file: &str) -> Vec<String> {
    let shown = rendered_nodes(root);
    let mut out = Vec::new();
    for (i, n) in root.nodes.iter().enumerate().filter(|&(i, _)| shown[i]) {
        let Some(m) = n.matrix else { continue };
        let name = n
            .name
            .as_ref()
            .map_or_else(|| i.to_string(), |s| format!("{s:?}"));
        if n.translation.is_some() || n.rotation.is_some() || n.scale.is_some() {
            out.push(format!(
                "{file}: node {name} has a matrix and translation, rotation or scale, which glTF does not allow: the matrix is taken"
            ));
        }
        // Column-major: the bottom row is elements 3, 7, 11 and 15.
        if [m[3], m[7], m[11], m[15]] != [0.0, 0.0, 0.0, 1.0] {
            out.push(format!(
                "{file}: node {name}'s matrix is projective (its bottom row is {:?}): its affine part is taken",
                [m[3], m[7], m[11], m[15]]
            ));
        }
    }
    out
}

/// What is wrong with a binary glTF file of `len` bytes, in its own terms.
pub(super) fn glb_fault(e: &gltf::binary::Error, len: usize) -> String {
    use gltf::binary::{ChunkType, Error};
    let chunk = |ty: &ChunkType| match ty {
        ChunkType::Json => "JSON",
        ChunkType::Bin => "BIN",
    };
    match e {
        Error::Io(_) => format!(
            "a GLB file cut short: its header or a chunk's header runs past its {len} bytes"
        ),
        Error::Version(v) => format!("a GLB file of version {v}; traco reads version 2"),
        Error::Magic(m) => format!("not a GLB file (it begins {m:?}, not \"glTF\")"),
        // `length` is the header's less its own 12 bytes (at least 12: checked before).
        Error::Length { length, .. } => format!(
            "a GLB file whose header declares {} bytes, where the file has {len}",
            *length as u64 + 12
        ),
        Error::ChunkLength {
            ty,
            length,
            length_read,
        } => format!(
            "a GLB file whose {} chunk declares {length} bytes, where {length_read} remain",
            chunk(ty)
        ),
        Error::ChunkType(ty) => {
            format!("a GLB file with a {} chunk where none belongs", chunk(ty))
        }
        Error::UnknownChunkType(t) => format!(
            "a GLB file with a chunk of unknown type {:?} (a chunk length off by some bytes reads one)",
            String::from_utf8_lossy(t)
        ),
    }
}

/// A JSON fault as the parser says it, in JSON's words (not Rust's types) and its echo of a long
/// value short, and for "trailing characters", which it also says of an array longer than its
/// type (a matrix of 17 numbers), what that means.
pub(super) fn json_fault(e: &gltf::json::Error) -> String {
    // The place is told as the message's line and column, before it: not again in it.
    let text = e.to_string();
    let text = match text.rfind(" at line ") {
        Some(at) => text[..at].to_string(),
        None => text,
    };
    let text = match text.strip_prefix("trailing characters") {
        Some(rest) => {
            format!("more than belongs here (an array too long, or text after the end){rest}")
        }
        None => text,
    };
    let text = super::super::error::in_format_words(&text, "an object");
    // In JSON an index is a whole number, 0 or more.
    let text = text.replace(
        "expected index into child of root",
        "expected an index (a whole number, 0 or more)",
    );
    super::super::error::shortened_literals(&text)
}
