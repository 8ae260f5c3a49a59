//! Reads a scene file, validates every rule of the format, and builds the scene model.

mod context;
mod materials;
mod meshes;
mod objects;
mod placement;
mod textures;

use super::parts::Parts;
use super::raw::*;
use super::{
    settings_fault, Camera, FovAxis, Material, RenderSettings, Scene, SceneError, Setting, Warning,
    MAX_IMAGE_SIDE, MAX_RAY_DEPTH, MAX_SAMPLES,
};
use context::{LoadResult, Loader};
use glam::DVec3;
use std::collections::HashMap;
use std::path::Path;
use toml::Spanned;

/// A scene file, or a glTF file (`.glb`, `.gltf`) as a scene of its own.
pub fn load_file(path: &Path) -> Result<Scene, SceneError> {
    if super::gltf::is_gltf(path) {
        return super::gltf::load(path);
    }
    let text = scene_text(path)?;
    let base = path.parent().unwrap_or(Path::new(".")).to_path_buf();
    load_str(&text, path, &base)
}

/// The `[render]` settings of the TOML scene at `path`, read without building the scene (a
/// 10-million-triangle mesh takes seconds), so that a command line can be checked against them
/// first. None for a glTF file, or where the file does not read: its load says why.
pub fn settings_file(path: &Path) -> Option<RenderSettings> {
    if super::gltf::is_gltf(path) {
        return None;
    }
    let text = scene_text(path).ok()?;
    let raw: RawScene = toml::from_str(&text).ok()?;
    Loader::new(path, &text, Path::new("."))
        .render(raw.render)
        .ok()
}

/// The text of the TOML scene at `path`: refused where it is a mesh, an image, not UTF-8, or
/// glTF (JSON or binary) under another name.
fn scene_text(path: &Path) -> Result<String, SceneError> {
    // A mesh or an image given as the scene would be read as TOML and fail on its first line
    // with a TOML message; say what it is instead.
    let ext = path
        .extension()
        .and_then(|e| e.to_str())
        .map(str::to_ascii_lowercase);
    let what = match ext.as_deref() {
        Some("obj" | "mtl") => Some("a mesh, which a scene names in a [meshes.NAME]"),
        Some("png" | "jpg" | "jpeg" | "exr" | "hdr" | "tga" | "bmp" | "webp") => {
            Some("an image, which a scene names in a [textures.NAME]")
        }
        _ => None,
    };
    // A directory is said to be one by the read below, whatever its name.
    if let Some(what) = what.filter(|_| !path.is_dir()) {
        return Err(SceneError::new(
            path,
            format!("not a scene (.toml, .glb or .gltf) but {what}"),
        ));
    }
    let bytes = crate::files::read_file(path)
        .map_err(|e| SceneError::new(path, format!("cannot read scene: {e}")))?;
    // A byte that is not UTF-8 (a Latin-1 "é" in a comment) is named by its line and column;
    // a binary glTF under another name, by its magic.
    let text = String::from_utf8(bytes).map_err(|e| {
        if e.as_bytes().starts_with(b"glTF") {
            return SceneError::new(
                path,
                "a binary glTF file (it begins with `glTF`), read as a TOML scene by its name: a glTF file is read as one when its name ends in .gltf or .glb",
            );
        }
        let at = e.utf8_error().valid_up_to();
        let before = std::str::from_utf8(&e.as_bytes()[..at]).expect("valid up to there");
        SceneError::at(path, before, at..at, "not UTF-8 text")
    })?;
    // glTF JSON under another name (.json, .txt) would fail on its first `{` with a TOML
    // message: what traco reads by the name is said instead.
    let json = text.trim_start().starts_with('{');
    if json && ext.as_deref() != Some("toml") {
        let at = text.len() - text.trim_start().len();
        return Err(SceneError::at(
            path,
            &text,
            at..at,
            "read as a TOML scene, which cannot begin with `{`: a glTF file is read as one when its name ends in .gltf or .glb",
        ));
    }
    Ok(text)
}

/// The parser's bare "duplicate key" with what is given twice: a table's header, or a key.
fn duplicated(text: &str, span: std::ops::Range<usize>, message: &str) -> Option<String> {
    if message != "duplicate key" {
        return None;
    }
    let key = text.get(span.clone())?.trim();
    let start = text[..span.start].rfind('\n').map_or(0, |n| n + 1);
    let line = text[start..].lines().next().unwrap_or("").trim();
    // A header names its table whole (`[materials.m]`), where the span is its last key.
    match line.strip_prefix('[').and_then(|l| l.split(']').next()) {
        Some(header) => {
            let table = header.trim();
            Some(format!(
                "the table `{table}` is given twice: its keys belong in one `[{table}]`"
            ))
        }
        None => Some(format!("the key `{key}` is given twice in its table")),
    }
}

/// `file` names the scene in messages; OBJ paths are resolved against `base_dir`.
pub fn load_str(text: &str, file: &Path, base_dir: &Path) -> Result<Scene, SceneError> {
    let raw: RawScene = toml::from_str(text).map_err(|e| {
        if let Some((at, message)) = misplaced_header(text) {
            return SceneError::at(file, text, at..at, message);
        }
        let message = plain_types(e.message());
        // Last, so that what the steps quote of the file is said short too.
        let short = |m: &str| super::error::shortened_literals(m);
        match e.span() {
            Some(span) => {
                let message = needs(text, span.start, &message).unwrap_or(message);
                let message = dated(text, span.clone(), &message).unwrap_or(message);
                let message = duplicated(text, span.clone(), &message).unwrap_or(message);
                match unreadable(text, span.start, &message) {
                    Some((at, message)) => SceneError::at(file, text, at..at, short(&message)),
                    None => SceneError::at(file, text, span, short(&message)),
                }
            }
            None => SceneError::new(file, short(&message)),
        }
    })?;
    Loader::new(file, text, base_dir).scene(raw)
}

/// TOML's parser names a value it cannot read by its grammar's cases ("invalid float, expected
/// `nan`" for `fov = nope` or `material = ivory`, "invalid boolean" for `type = torus`, "string
/// values must be quoted, expected literal string" for `fov = 55 deg`, `fov = 55mm` or `fov =`,
/// "invalid literal string" for `{ scale = }`): said instead as what was written, and what a
/// value is, at where it begins.
fn unreadable(text: &str, at: usize, message: &str) -> Option<(usize, String)> {
    let grammar = [
        "invalid float",
        "invalid fraction",
        "invalid exponent",
        "invalid mantissa",
        "invalid integer",
        "invalid boolean",
    ];
    // The rest of the line, to its end or comment (at the file's end, nothing).
    let rest = text.get(at..)?.lines().next().unwrap_or("");
    let rest = rest.split('#').next().unwrap_or("").trim_end();
    // An inline table's key without a value reads to the parser as an empty literal string.
    let empty = message.starts_with("invalid literal string")
        && (rest.trim().is_empty() || rest.trim_start().starts_with(['}', ',']));
    let unquoted = empty || message.starts_with("string values must be quoted");
    if !unquoted && !grammar.iter().any(|g| message.starts_with(g)) {
        return None;
    }
    let (start, value) = match unquoted {
        true => (at, rest.split([',', ']', '}']).next().unwrap_or("").trim()),
        // The parser may stop inside the word (`1.2.3` at its second dot): the whole word.
        false => {
            let word = |c: char| !(c.is_whitespace() || "=,[]{}#".contains(c));
            let line_start = text.get(..at)?.rfind('\n').map_or(0, |n| n + 1);
            let start = text
                .get(line_start..at)?
                .char_indices()
                .rev()
                .find(|&(_, c)| !word(c))
                .map_or(line_start, |(k, c)| line_start + k + c.len_utf8());
            let end = at + rest.find(|c: char| !word(c)).unwrap_or(rest.len());
            (start, text.get(start..end)?)
        }
    };
    let message = if value.is_empty() {
        "a key without a value: write one after `=`".to_string()
    } else if !value.contains(char::is_whitespace)
        && value.starts_with(|c: char| c.is_ascii_digit() || "+-.".contains(c))
    {
        // One word that begins as a number does (a digit, a sign or a point), whichever way
        // the parser took it (`55deg` as a float, `55mm` as text).
        format!("`{value}` is not a number: written like `1.5`, `-2` or `1e-3`")
    } else {
        // Any other word, or words (`55 deg`), is text left unquoted or a number with more:
        // quoted here as every message quotes a name.
        format!(
            "`{value}` is not a value: a number stands alone (`1.5`), text is quoted \
             (`{value:?}`), a boolean is `true` or `false`"
        )
    };
    Some((start, message))
}

/// serde's "missing field `position`" for a table, said as objects say theirs ("sphere needs
/// `radius`"): "`[[lights]]` needs `position`", the table named by its header at `at`.
fn needs(text: &str, at: usize, message: &str) -> Option<String> {
    let field = message.strip_prefix("missing field `")?.strip_suffix('`')?;
    let header = text.get(at..)?.lines().next()?.trim();
    let header = header.split('#').next()?.trim_end();
    header
        .starts_with('[')
        .then(|| format!("`{header}` needs `{field}`"))
}

/// TOML's dates and times reach serde as tables of one private key, so a date where a number
/// belongs (`radius = 1979-05-27`) would be called a table, and one where a table belongs would
/// be an unknown field of that key's name: each is named as what it is. A value other than a
/// string where a name belongs (`type = 5`) is named too: the parser says only "wanted string
/// or table".
fn dated(text: &str, span: std::ops::Range<usize>, message: &str) -> Option<String> {
    let value = text.get(span)?.trim();
    // 1979-05-27 or 07:32:00, and what follows them: never a number.
    let b = value.as_bytes();
    let date = b.first().is_some_and(u8::is_ascii_digit)
        && (b.get(4) == Some(&b'-') || b.get(2) == Some(&b':'));
    let what = match date {
        true => format!("a date or time `{value}`"),
        false => format!("`{value}`"),
    };
    if let Some(rest) = message
        .strip_prefix("invalid type: a table")
        .filter(|_| date)
    {
        return Some(format!("invalid type: {what}{rest}"));
    }
    if message.starts_with("unknown field `$__toml_private_datetime`") {
        return Some(format!("invalid type: {what}, expected a table"));
    }
    (message == "wanted string or table")
        .then(|| format!("invalid type: {what}, expected a name in quotes"))
}

/// A parse error in the scene format's words, not Rust's: serde names the field's Rust type
/// ("invalid type: floating point `64.0`, expected i64"), and an integer beyond 64 bits by the
/// 128-bit type it was read as.
fn plain_types(message: &str) -> String {
    let m = message;
    if let Some(at) = m
        .find(" as i128, expected ")
        .or(m.find(" as u128, expected "))
    {
        let number = m[..at].rsplit('`').nth(1).unwrap_or("").to_string();
        return match m.ends_with("expected f64") {
            true => format!("integer `{number}` is beyond 64 bits, expected a number (write it with a decimal point)"),
            false => format!("integer `{number}` is beyond 64 bits, expected a whole number"),
        };
    }
    super::error::in_format_words(m, "a table")
}

/// In a scene that does not parse, a table header of the wrong kind, which serde would report
/// by the first field it then missed ("invalid type: map, expected i64" for `[[render]]`): the
/// byte offset of the first such header, and what it should be.
fn misplaced_header(text: &str) -> Option<(usize, String)> {
    let single = ["render", "camera"];
    let named = ["materials", "meshes", "textures"];
    let arrays = ["lights", "objects", "imports"];
    let mut offset = 0;
    for line in text.split_inclusive('\n') {
        let at = offset + line.len() - line.trim_start().len();
        offset += line.len();
        let header = line.split('#').next().unwrap_or("").trim();
        let message = if let Some(name) =
            header.strip_prefix("[[").and_then(|h| h.strip_suffix("]]"))
        {
            let name = name.trim();
            let table = name.split('.').next().unwrap_or("").trim();
            if single.contains(&name) {
                format!("`[[{name}]]` makes an array of tables: a scene has one `[{name}]`")
            } else if named.contains(&name) {
                format!("`[[{name}]]` makes an array of tables: a scene's {name} are tables by name, each `[{name}.NAME]`")
            } else if named.contains(&table) && name.contains('.') {
                format!("`[[{name}]]` makes an array of tables: each of a scene's {table} is one table, `[{name}]`")
            } else {
                continue;
            }
        } else if let Some(name) = header.strip_prefix('[').and_then(|h| h.strip_suffix(']')) {
            let name = name.trim();
            let table = name.split('.').next().unwrap_or("").trim();
            if !arrays.contains(&table) {
                continue;
            }
            format!("`[{name}]` is one table: a scene's {table} are an array of tables, each `[[{table}]]`")
        } else {
            continue;
        };
        return Some((at, message));
    }
    None
}

impl Loader<'_> {
    fn scene(mut self, raw: RawScene) -> LoadResult<Scene> {
        let render = self.render(raw.render)?;
        let Some(camera) = raw.camera else {
            return Err(SceneError::new(self.file, "missing [camera] table"));
        };
        let camera = self.camera(&camera)?;
        let textures = self.textures(&raw.textures)?;

        let mut materials = Vec::new();
        let mut material_names = Vec::new();
        let mut material_places = Vec::new();
        let mut material_index = HashMap::new();
        for (name, m) in in_file_order(&raw.materials) {
            material_index.insert(name.get_ref().clone(), materials.len() as u32);
            materials.push(self.material(m, &textures.index)?);
            material_names.push(name.get_ref().clone());
            material_places.push(Some(super::error::line_column(
                self.text,
                name.span().start,
            )));
        }

        let lights = raw
            .lights
            .iter()
            .map(|l| self.light(l))
            .collect::<LoadResult<Vec<_>>>()?;

        let mut meshes = Vec::new();
        let mut mesh_index = HashMap::new();
        let mut mesh_names = Vec::new();
        for (name, m) in in_file_order(&raw.meshes) {
            mesh_index.insert(name.get_ref().clone(), meshes.len() as u32);
            meshes.push(self.mesh(name, m)?);
            mesh_names.push(name);
        }

        let mut instances = Vec::new();
        let mut default_material = None;
        for object in &raw.objects {
            let material = match &object.get_ref().material {
                Some(name) => match material_index.get(name.get_ref()) {
                    Some(&i) => i,
                    None => {
                        return self.err(
                            name.span(),
                            format!("unknown material {:?}", name.get_ref()),
                        )
                    }
                },
                // Objects without a material get the format's default one, added once.
                None => *default_material.get_or_insert_with(|| {
                    materials.push(Material::default());
                    material_names.push("(default)".to_string());
                    material_places.push(None);
                    materials.len() as u32 - 1
                }),
            };
            let instance = self.object(object, material, &mesh_index)?;
            self.texture_coordinates(
                object,
                &instance,
                &materials[material as usize],
                &textures,
                &meshes,
            )?;
            instances.push(instance);
        }
        // Which materials an object wears: a texture or a material no object wears shows nothing.
        let worn = super::features::worn(materials.len(), &instances);
        self.warn_of_unused_textures(&textures, &materials, &worn, &material_names);
        // A material or mesh no object uses shows nothing, as such a texture does: likely a
        // name mistyped at the object, said at the table.
        for (i, name) in material_names.iter().enumerate() {
            if let (false, Some(at)) = (worn[i], material_places[i]) {
                self.warnings.push(Warning {
                    text: format!("material {name:?} is worn by no object"),
                    location: Some(at),
                });
            }
        }
        // Without shadow rays a light shines through every surface: none is shut in.
        if render.shadows {
            self.warn_of_shut_lights(&raw.lights, &raw.objects, &lights, &instances, &materials);
        }
        let mut used = vec![false; mesh_names.len()];
        for o in &instances {
            if let super::Shape::Mesh { mesh } = o.shape {
                used[mesh as usize] = true;
            }
        }
        for (name, _) in mesh_names.iter().zip(&used).filter(|(_, &u)| !u) {
            self.warn(
                name.span(),
                format!(
                    "mesh {:?} is used by no object: it is built all the same",
                    name.get_ref()
                ),
            );
        }
        let mut parts = Parts {
            materials,
            material_names,
            material_places,
            textures: textures.textures,
            images: textures.images,
            meshes,
            instances,
            lights,
        };
        for import in &raw.imports {
            self.import(import, &mut parts)?;
        }
        self.warn_of_darkness(&raw.lights, &parts, &render);
        // The imported files' bytes are not needed for the top-level BVH the scene builds.
        drop(std::mem::take(&mut self.imports));
        Ok(parts.into_scene(self.file, render, camera, self.warnings, self.sources))
    }

    /// What renders black though the file seems to ask for light: a light of no light (colour
    /// or intensity 0), a scene that nothing lights (no such light, no `ambient_light`), and
    /// where lights there are, a material of the ambient term alone while `ambient_light` is 0.
    fn warn_of_darkness(
        &mut self,
        raw_lights: &[Spanned<RawLight>],
        parts: &Parts,
        render: &RenderSettings,
    ) {
        for (l, light) in raw_lights.iter().zip(&parts.lights) {
            if light.emission == DVec3::ZERO {
                self.warn(
                    l.span(),
                    "the light's color × intensity is 0: it lights nothing",
                );
            }
        }
        let unlit = render.ambient_light == DVec3::ZERO;
        let lit = parts.lights.iter().any(|l| l.emission != DVec3::ZERO);
        if !lit && unlit && !parts.instances.is_empty() {
            self.warnings.push(Warning {
                text: "nothing lights the scene: no light gives light and `ambient_light` is 0, so every \
                       surface is black but for the background it reflects or transmits"
                    .to_string(),
                location: None,
            });
            return;
        }
        let worn = super::features::worn(parts.materials.len(), &parts.instances);
        for (i, m) in parts.materials.iter().enumerate() {
            if let (true, true, true, Some(at)) = (
                worn[i],
                unlit,
                m.only_ambient() && m.ambient > 0.0,
                parts.material_places[i],
            ) {
                self.warnings.push(Warning {
                    text: format!(
                        "material {:?} has only an ambient term, and `ambient_light` is 0: it is \
                         black (give [render] an ambient_light)",
                        parts.material_names[i]
                    ),
                    location: Some(at),
                });
            }
        }
    }

    /// A light shut inside an opaque sphere or box lights only its inside: likely a light
    /// misplaced, said at the light. One on the surface is not inside (a margin of 1e-9 of the
    /// shape's size keeps the transform's rounding from putting it there).
    fn warn_of_shut_lights(
        &mut self,
        raw_lights: &[Spanned<RawLight>],
        objects: &[Spanned<RawObject>],
        lights: &[super::Light],
        instances: &[super::Instance],
        materials: &[Material],
    ) {
        use super::Shape;
        for (l, light) in raw_lights.iter().zip(lights) {
            let shut = (objects.iter().zip(instances)).find(|(_, inst)| {
                let p = inst.transform.point_to_object(light.position);
                let opaque = materials[inst.material as usize].transmission == 0.0;
                opaque
                    && match inst.shape {
                        Shape::Sphere { center, radius } => {
                            (p - center).length() < radius * (1.0 - 1e-9)
                        }
                        Shape::Box { min, max } => {
                            let margin = (max - min) * 1e-9;
                            p.cmpgt(min + margin).all() && p.cmplt(max - margin).all()
                        }
                        _ => false,
                    }
            });
            if let Some((o, inst)) = shut {
                let (line, _) = super::error::line_column(self.text, o.span().start);
                self.warn(
                    l.span(),
                    format!(
                        "the light is inside the opaque {0} at line {line}: it lights only the {0}'s inside",
                        inst.shape.kind().name()
                    ),
                );
            }
        }
    }

    fn render(&self, raw: Option<RawRender>) -> LoadResult<RenderSettings> {
        let d = RenderSettings::default();
        let Some(r) = raw else { return Ok(d) };
        let side = MAX_IMAGE_SIDE as i64;
        let settings = RenderSettings {
            width: self.int_in(&r.width, "width", 1, side, d.width)?,
            height: self.int_in(&r.height, "height", 1, side, d.height)?,
            samples: self.int_in(&r.samples, "samples", 1, MAX_SAMPLES as i64, d.samples)?,
            sampler: r.sampler.as_ref().map_or(d.sampler, |s| *s.get_ref()),
            max_depth: self.int_in(
                &r.max_depth,
                "max_depth",
                0,
                MAX_RAY_DEPTH as i64,
                d.max_depth,
            )?,
            seed: self.int_in(&r.seed, "seed", 0, u32::MAX as i64, d.seed)?,
            background: self.color(&r.background, "background", d.background)?,
            ambient_light: self.color(&r.ambient_light, "ambient_light", d.ambient_light)?,
            shadows: r.shadows.as_ref().map_or(d.shadows, |s| *s.get_ref()),
            min_weight: self.non_negative(&r.min_weight, "min_weight", d.min_weight)?,
            bvh: r.bvh.as_ref().map_or(d.bvh, |s| *s.get_ref()),
            adaptive_threshold: self.non_negative(
                &r.adaptive_threshold,
                "adaptive_threshold",
                d.adaptive_threshold,
            )?,
            traversal: r.traversal.as_ref().map_or(d.traversal, |t| *t.get_ref()),
            exposure: match &r.exposure {
                None => d.exposure,
                Some(e) => self.finite(e, "exposure")?,
            },
        };
        if let Err((setting, message)) = settings_fault(&settings) {
            let at = |key: &Option<Spanned<f64>>| key.as_ref().map(|s| s.span());
            let at_int = |key: &Option<Spanned<i64>>| key.as_ref().map(|s| s.span());
            // Width, height, samples and max_depth were range-checked at their keys above.
            let span = match setting {
                Setting::Size => at_int(&r.width).or_else(|| at_int(&r.height)),
                Setting::Samples => at_int(&r.samples),
                Setting::SamplesForSampler => {
                    at_int(&r.samples).or_else(|| r.sampler.as_ref().map(|s| s.span()))
                }
                Setting::AdaptiveThreshold => at(&r.adaptive_threshold),
                Setting::Exposure => at(&r.exposure),
                Setting::MaxDepth => at_int(&r.max_depth),
                Setting::MinWeight => at(&r.min_weight),
            };
            return self.err(span.unwrap_or(0..0), message);
        }
        Ok(settings)
    }

    fn camera(&self, c: &Spanned<RawCamera>) -> LoadResult<Camera> {
        let raw = c.get_ref();
        let position = self.vec3(&raw.position, "camera position")?;
        let look_at = self.vec3(&raw.look_at, "camera look_at")?;
        let up = self.opt_vec3(&raw.up, "camera up", DVec3::Y)?;
        let forward = look_at - position;
        if !forward.is_finite() {
            return self.err(
                raw.look_at.span(),
                "camera look_at is too far from position: their difference overflows f64",
            );
        }
        // Directions as the camera's frame finds them (`geometry::unit`), at any scale.
        let Some(forward) = crate::geometry::unit(forward) else {
            return self.err(
                raw.look_at.span(),
                "camera look_at must differ from position",
            );
        };
        let up_span = raw.up.as_ref().map_or(c.span(), |u| u.span());
        let Some(up_dir) = crate::geometry::unit(up) else {
            return self.err(up_span, "camera up must be non-zero");
        };
        let right = forward.cross(up_dir);
        if right.length() < 1e-9 {
            return self.err(
                up_span,
                "camera up must not be parallel to the view direction",
            );
        }
        let fov = match &raw.fov {
            None => 60.0,
            Some(f) => {
                let v = self.finite(f, "fov")?;
                if v <= 0.0 || v >= 180.0 {
                    return self.err(
                        f.span(),
                        "fov must be between 0 and 180 degrees (exclusive)",
                    );
                }
                v
            }
        };
        let fov_axis = raw
            .fov_axis
            .as_ref()
            .map_or(FovAxis::Vertical, |a| *a.get_ref());
        Ok(Camera {
            position,
            look_at,
            up,
            fov,
            fov_axis,
        })
    }
}
