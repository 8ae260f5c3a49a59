//! glTF 2.0 (`.glb`, or `.gltf` with its buffers and images): imported into a scene file by
//! `[[imports]]`, or rendered directly. The mapping of every glTF concept to traco's is the
//! table in docs/scene-format.md.

mod bytes;
mod faults;
mod importer;
mod json_path;
mod material;
mod primitive;

pub use importer::ImportError;
use importer::Importer;

use super::parts::Parts;
use super::{Camera, Falloff, FovAxis, Light, RenderSettings, Scene, SceneError, Sources, Warning};
use glam::{DAffine3, DMat4, DVec3};
use std::collections::HashMap;
use std::path::{Path, PathBuf};

/// The glTF files a scene has imported, each read once and kept with what of it is stored: a
/// file imported many times (a forest of one tree) has its meshes, materials and images in the
/// scene once, its instances and lights once per import. A file's bytes stay in memory until
/// the scene's imports are done (some 20 bytes a triangle, against the 171 its mesh takes).
#[derive(Default)]
pub struct Imports {
    files: HashMap<PathBuf, File>,
}

/// A glTF file as read and checked, and what of it the parts hold.
struct File {
    /// The path read, which messages name it by, as they name every file traco reads.
    name: String,
    /// The file's name, which names its materials and textures (`scene.gltf#0`).
    id: String,
    doc: gltf::Document,
    /// The scene rendered: the default, else the first.
    scene: usize,
    buffers: Vec<bytes::Bytes>,
    images: Vec<bytes::Bytes>,
    stored: importer::Stored,
}

/// Whether `path` names a glTF file (by its extension).
pub fn is_gltf(path: &Path) -> bool {
    path.extension()
        .and_then(|e| e.to_str())
        .is_some_and(|e| e.eq_ignore_ascii_case("glb") || e.eq_ignore_ascii_case("gltf"))
}

/// Imports the default scene of `path` into `parts`, every node placed by `placement` first;
/// the file is read the first time `imports` meets it. Returns the first perspective camera met
/// (depth first, in node order), if any.
pub fn import(
    path: &Path,
    placement: &DAffine3,
    parts: &mut Parts,
    warnings: &mut Vec<String>,
    sources: &mut Sources,
    imports: &mut Imports,
) -> Result<Option<Camera>, ImportError> {
    // By its folder and name as given: its buffers and images are found beside that spelling,
    // so a link to the file from another folder is another file.
    let folder = path.parent().filter(|p| !p.as_os_str().is_empty());
    let key = std::fs::canonicalize(folder.unwrap_or(Path::new(".")))
        .map(|f| f.join(path.file_name().unwrap_or_default()))
        .unwrap_or_else(|_| path.to_path_buf());
    let file = match imports.files.entry(key) {
        std::collections::hash_map::Entry::Occupied(e) => e.into_mut(),
        std::collections::hash_map::Entry::Vacant(e) => e.insert(read(path, warnings, sources)?),
    };
    let File {
        name,
        id,
        doc,
        scene,
        buffers,
        images,
        stored,
    } = file;
    let mut import = Importer::new(name, id, buffers, images, parts, stored);
    let roots = doc.scenes().nth(*scene).expect("chosen by read").nodes();
    import.nodes(roots, DMat4::from(*placement))?;
    let (camera, import_warnings) = import.finish();
    // A file imported again says again what it said the first time: the scene's loader keeps
    // one of each (`Loader::warn_at`).
    warnings.extend(import_warnings);
    Ok(camera)
}

/// A glTF file read and checked, its file-level warnings (nodes the format leaves to the reader,
/// a GLB's length, the extensions it uses that traco ignores) added to `warnings`.
fn read(
    path: &Path,
    warnings: &mut Vec<String>,
    sources: &mut Sources,
) -> Result<File, ImportError> {
    let bytes = crate::files::read_file(path)
        .map_err(|e| ImportError::new(format!("cannot read {}: {e}", path.display())))?;
    sources.read(path, &bytes);
    let name = path.display().to_string();
    let id = path
        .file_name()
        .map_or_else(String::new, |n| n.to_string_lossy().into_owned());
    // The crate's own validation after the indices it trusts are checked; the buffers and images
    // read by `bytes`, every offset and length in bounds.
    let base = path.parent().unwrap_or(Path::new("."));
    if bytes.is_empty() {
        return Err(ImportError::new(format!("{name}: the file is empty")));
    }
    // A .glb that is not JSON either (which the crate also reads) is a GLB whose magic is
    // wrong: said so, not as JSON invalid at its first byte.
    let glb = path
        .extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("glb"));
    // A byte-order mark before JSON, which the JSON parser refuses, is skipped.
    let whole = bytes;
    let looks_json = |b: &[u8]| b.iter().find(|b| !b.is_ascii_whitespace()) == Some(&b'{');
    let bytes: &[u8] = match whole.strip_prefix(b"\xef\xbb\xbf") {
        Some(rest) if looks_json(rest) => rest,
        _ => &whole,
    };
    let json = looks_json(bytes);
    if glb && !json && !bytes.starts_with(b"glTF") {
        let start = String::from_utf8_lossy(&bytes[..bytes.len().min(4)]).into_owned();
        return Err(ImportError::new(format!(
            "{name}: not a GLB file (it begins {start:?}, not \"glTF\")"
        )));
    }
    // A GLB header's length counts the header's own 12 bytes: the crate subtracts them
    // unchecked (an overflow, in a build that checks).
    let declared = (bytes.starts_with(b"glTF") && bytes.len() >= 12)
        .then(|| u32::from_le_bytes([bytes[8], bytes[9], bytes[10], bytes[11]]));
    if let Some(length) = declared.filter(|&l| l < 12) {
        return Err(ImportError::new(format!(
            "{name}: a GLB file whose header declares {length} bytes, less than the header's own 12"
        )));
    }
    // A GLB's header length is the file's: bytes beyond it are read only where the header
    // understates its own chunks (which the crate would read as they lie), and either is said.
    // A header ending at its JSON chunk (an exporter's slip) leaves the BIN chunk out: that too
    // is an understatement, read as the chunks lie.
    let within = declared.map_or(bytes.len(), |l| (l as usize).min(bytes.len()));
    let parse = gltf::Gltf::from_slice_without_validation;
    let mut parsed = parse(&bytes[..within]);
    let mut understated = false;
    if within < bytes.len() && !matches!(&parsed, Ok(g) if g.blob.is_some()) {
        if let Ok(whole) = parse(bytes) {
            if parsed.is_err() || whole.blob.is_some() {
                understated = true;
                parsed = Ok(whole);
            }
        }
    }
    let gltf::Gltf { document, blob } = parsed.map_err(|e| match e {
        gltf::Error::Deserialize(j) => ImportError {
            message: format!("invalid glTF JSON: {}", faults::json_fault(&j)),
            // The parse that failed read the bytes the header declares.
            location: Some(json_path::parser_place(
                json_text(&bytes[..within], declared.is_some()),
                j.line(),
                j.column(),
            )),
        },
        gltf::Error::Binary(b) => {
            ImportError::new(format!("{name}: {}", faults::glb_fault(&b, bytes.len())))
        }
        e => ImportError::new(format!("{name}: cannot import: {e}")),
    })?;
    // Prefixed by the file's name, which `load` strips where the error names the file already;
    // placed in the JSON where it names a part of it.
    let json = json_text(
        if understated { bytes } else { &bytes[..within] },
        declared.is_some(),
    );
    let cannot = |e: &dyn std::fmt::Display| {
        let message = e.to_string();
        match json_path::place_named(json, &message) {
            Some(at) => ImportError {
                message,
                location: Some(at),
            },
            None => ImportError::new(format!("{name}: {message}")),
        }
    };
    bytes::check_indices(document.as_json()).map_err(|e| cannot(&e))?;
    // glTF 2.x files may be read by any 2.x reader, unless their minVersion asks for a later
    // minor version than 2.0, which traco reads; another major version may not be read.
    let asset = &document.as_json().asset;
    if asset.version.split('.').next() != Some("2") {
        return Err(cannot(&format!(
            "a glTF file of version {:?}; traco reads glTF 2",
            asset.version
        )));
    }
    // As numbers: "1.0" or "2.0" asks nothing more of a 2.0 reader; "2.1" or "3.0" does.
    let later = |v: &str| {
        let mut parts = v.split('.').map(|p| p.trim().parse::<u64>().ok());
        match (parts.next().flatten(), parts.next().flatten(), parts.next()) {
            (Some(major), Some(minor), None) => (major, minor) > (2, 0),
            _ => true,
        }
    };
    if let Some(min) = asset.min_version.as_ref().filter(|m| later(m)) {
        return Err(cannot(&format!(
            "a glTF file whose minVersion is {min:?}; traco reads glTF 2.0"
        )));
    }
    let mut node_warnings = faults::node_faults(document.as_json(), &name);
    if let Some(length) = declared.filter(|&l| (l as usize) < bytes.len()) {
        let beyond = bytes.len() - length as usize;
        node_warnings.push(match understated {
            true => format!(
                "{name}: a GLB file of {} bytes whose header declares {length}, less than its chunks hold: they are read as they lie",
                bytes.len()
            ),
            false => format!(
                "{name}: a GLB file of {} bytes whose header declares {length}: the {beyond} bytes beyond are ignored",
                bytes.len()
            ),
        });
    }
    let doc = gltf::Document::from_json(document.into_json()).map_err(|e| match e {
        gltf::Error::Validation(faults) => match json_path::validation_fault(json, &faults) {
            (message, Some(location)) => ImportError {
                message,
                location: Some(location),
            },
            (message, None) => cannot(&message),
        },
        e => cannot(&e),
    })?;
    // The accessors of each primitive the scene rendered uses of the types its reader takes,
    // before the extents, which are reckoned by those types (float indices would read as
    // indices beyond their view).
    let shown = faults::rendered_nodes(doc.as_json());
    let meshes: std::collections::HashSet<usize> = doc
        .nodes()
        .filter(|n| shown[n.index()])
        .filter_map(|n| n.mesh().map(|m| m.index()))
        .collect();
    primitive::check_types(&doc, &meshes).map_err(|(message, at)| {
        match json_path::place_of(json, &at) {
            Some(at) => ImportError {
                message,
                location: Some(at),
            },
            None => cannot(&message),
        }
    })?;
    bytes::check_extents(&doc).map_err(|e| cannot(&e))?;
    let buffers = bytes::buffers(&doc, base, blob).map_err(|e| cannot(&e))?;
    bytes::check_sparse_indices(&doc, &buffers).map_err(|e| cannot(&e))?;
    // Only the images of colour textures are read: a normal map, which traco ignores, may be
    // missing without stopping the import.
    let needed: std::collections::HashSet<usize> = doc
        .materials()
        .filter_map(|m| material::colour_texture(&m))
        .map(|info| info.texture().source().index())
        .collect();
    let images =
        bytes::images(&doc, base, &buffers, &|i| needed.contains(&i)).map_err(|e| cannot(&e))?;
    // Bytes without a path of their own (a GLB's blob, data URIs, images in buffer views) lie
    // inside a file fingerprinted already.
    for b in buffers.iter().chain(&images) {
        if let Some(p) = &b.path {
            sources.read(p, &b.data);
        }
    }
    let Some(scene) = doc.default_scene().or_else(|| doc.scenes().next()) else {
        return Err(ImportError::new(format!("{name}: the file has no scene")));
    };
    let scene = scene.index();
    // Extensions it may use without requiring them (a reader may ignore those): each named once,
    // with what ignoring it does to the image.
    for e in doc.extensions_used() {
        let effect = match e {
            "KHR_lights_punctual"
            | "KHR_materials_transmission"
            | "KHR_materials_ior"
            | "KHR_texture_transform"
            | "KHR_materials_pbrSpecularGlossiness" => continue,
            "KHR_materials_unlit" => "unlit materials are shaded by the lights",
            "KHR_materials_emissive_strength" => "emission is ignored in any case",
            _ => "what it adds is not rendered",
        };
        let w = format!("{name}: uses {e}, which traco does not read: {effect}");
        if !node_warnings.contains(&w) {
            node_warnings.push(w);
        }
    }
    warnings.extend(node_warnings);
    Ok(File {
        name,
        id,
        doc,
        scene,
        buffers,
        images,
        stored: importer::Stored::default(),
    })
}

/// The JSON that faults' places lie in: the JSON chunk of the GLB that `read` is, or `read`.
fn json_text(read: &[u8], glb: bool) -> Option<&[u8]> {
    match glb {
        true => gltf::binary::Glb::from_slice(read)
            .ok()
            .and_then(|g| match g.json {
                std::borrow::Cow::Borrowed(json) => Some(json),
                std::borrow::Cow::Owned(_) => None,
            }),
        false => Some(read),
    }
}

/// `message` without the path an import prefixes it with, where the file is the scene and so
/// named before it already.
fn unprefixed(path: &Path, message: &str) -> String {
    match message.strip_prefix(&format!("{}: ", path.display())) {
        Some(rest) => rest.to_string(),
        None => message.to_string(),
    }
}

/// A glTF file as a whole scene: its first camera (or one framing the scene's bounds) and its
/// point lights (or one at the camera), each fallback said in a notice.
pub fn load(path: &Path) -> Result<Scene, SceneError> {
    let mut parts = Parts::default();
    let mut warnings = Vec::new();
    let mut sources = Sources::default();
    let camera = import(
        path,
        &DAffine3::IDENTITY,
        &mut parts,
        &mut warnings,
        &mut sources,
        &mut Imports::default(),
    )
    .map_err(|e| SceneError {
        file: path.to_path_buf(),
        location: e.location,
        message: unprefixed(path, &e.message),
    })?;
    // Its warnings are printed after the file's path too.
    let warnings: Vec<String> = warnings.iter().map(|w| unprefixed(path, w)).collect();
    if parts.instances.is_empty() {
        // What was skipped says why (lines only, a singular node).
        let why = match warnings.is_empty() {
            true => String::new(),
            false => format!(" ({})", warnings.join("; ")),
        };
        return Err(SceneError::new(
            path,
            format!("the glTF scene has no triangles to render{why}"),
        ));
    }
    let mut notices = Vec::new();
    let framed = camera.is_none();
    // A placeholder until the scene's bounds are known.
    let placeholder = Camera {
        position: DVec3::Z,
        look_at: DVec3::ZERO,
        up: DVec3::Y,
        fov: 45.0,
        fov_axis: FovAxis::Vertical,
    };
    let mut scene = parts.into_scene(
        path,
        RenderSettings::default(),
        camera.unwrap_or(placeholder),
        warnings.into_iter().map(Warning::new).collect(),
        sources,
    );
    if framed {
        scene.camera = framing_camera(&scene);
        notices.push(format!(
            "the scene rendered has no perspective camera: one at {} looks at the middle of its bounds",
            fmt3(scene.camera.position)
        ));
    }
    if scene.lights.is_empty() {
        scene.lights.push(Light {
            position: scene.camera.position,
            emission: DVec3::ONE,
            falloff: Falloff::None,
            range: None,
        });
        notices.push(
            "the scene rendered has no point light: one of intensity 1 shines from the camera"
                .into(),
        );
    }
    scene.notices = notices;
    Ok(scene)
}

/// From above and in front (+z), far enough that the bounding sphere fills most of a 45° view.
fn framing_camera(scene: &Scene) -> Camera {
    let b = scene.finite_bounds().expect("a scene of meshes is bounded");
    let center = (b.min + b.max) * 0.5;
    let radius = ((b.max - b.min).length() * 0.5).max(1e-9);
    let fov: f64 = 45.0;
    let distance = radius / (fov.to_radians() * 0.5).sin() * 1.1;
    Camera {
        position: center + DVec3::new(0.0, 0.5, 1.0).normalize() * distance,
        look_at: center,
        up: DVec3::Y,
        fov,
        fov_axis: FovAxis::Vertical,
    }
}

fn fmt3(v: DVec3) -> String {
    format!("[{:.3}, {:.3}, {:.3}]", v.x, v.y, v.z)
}
