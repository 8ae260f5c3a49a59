//! glTF 2.0 import: hand-built files, each checked against the TOML scene that says the same
//! thing, rendered by traco: the same image.

mod common;
use common::{cpu, gpu, stderr, temp_dir, traco};
use glam::DVec3;
use serde_json::{json, Value};
use std::path::{Path, PathBuf};
use traco::compare::{compare, Tolerance};
use traco::film::Film;
use traco::scene::{self, Scene};

/// A glTF document under construction: its JSON and one binary buffer.
struct Gltf {
    json: Value,
    bin: Vec<u8>,
}

impl Gltf {
    fn new() -> Gltf {
        Gltf {
            json: json!({
                "asset": { "version": "2.0" },
                "scene": 0,
                "scenes": [{ "nodes": [] }],
                "nodes": [], "meshes": [], "accessors": [], "bufferViews": [],
                "materials": [],
            }),
            bin: Vec::new(),
        }
    }

    fn push(&mut self, key: &str, v: Value) -> usize {
        if self.json.get(key).is_none() {
            self.json[key] = json!([]);
        }
        let a = self.json[key].as_array_mut().unwrap();
        a.push(v);
        a.len() - 1
    }

    /// Bytes as a buffer view of their own, 4-aligned.
    fn view(&mut self, bytes: &[u8], stride: Option<usize>) -> usize {
        while !self.bin.len().is_multiple_of(4) {
            self.bin.push(0);
        }
        let offset = self.bin.len();
        self.bin.extend_from_slice(bytes);
        let mut v = json!({ "buffer": 0, "byteOffset": offset, "byteLength": bytes.len() });
        if let Some(s) = stride {
            v["byteStride"] = json!(s);
        }
        self.push("bufferViews", v)
    }

    fn floats(&mut self, data: &[f32], kind: &str, minmax: bool) -> usize {
        let n = data.len() / components(kind);
        let view = self.view(bytemuck::cast_slice(data), None);
        let mut a = json!({ "bufferView": view, "componentType": 5126, "count": n, "type": kind });
        if minmax {
            let (lo, hi) = bounds(data, components(kind));
            a["min"] = json!(lo);
            a["max"] = json!(hi);
        }
        self.push("accessors", a)
    }

    fn indices(&mut self, data: &[u16]) -> usize {
        let view = self.view(bytemuck::cast_slice(data), None);
        self.push(
            "accessors",
            json!({ "bufferView": view, "componentType": 5123, "count": data.len(), "type": "SCALAR" }),
        )
    }

    /// A mesh of one primitive: positions, optional normals and uvs, optional indices.
    fn mesh(
        &mut self,
        positions: &[f32],
        normals: Option<&[f32]>,
        uvs: Option<&[f32]>,
        indices: Option<&[u16]>,
        material: Option<usize>,
        mode: u32,
    ) -> usize {
        let mut attributes = json!({ "POSITION": self.floats(positions, "VEC3", true) });
        if let Some(n) = normals {
            attributes["NORMAL"] = json!(self.floats(n, "VEC3", false));
        }
        if let Some(t) = uvs {
            attributes["TEXCOORD_0"] = json!(self.floats(t, "VEC2", false));
        }
        let mut p = json!({ "attributes": attributes, "mode": mode });
        if let Some(i) = indices {
            p["indices"] = json!(self.indices(i));
        }
        if let Some(m) = material {
            p["material"] = json!(m);
        }
        self.push("meshes", json!({ "primitives": [p] }))
    }

    fn root(&mut self, node: Value) -> usize {
        let i = self.push("nodes", node);
        self.json["scenes"][0]["nodes"]
            .as_array_mut()
            .unwrap()
            .push(json!(i));
        i
    }

    /// As `name.gltf` beside `name.bin` (and any images already in `dir`).
    fn write_gltf(&mut self, dir: &Path, name: &str) -> PathBuf {
        let bin = format!("{name}.bin");
        std::fs::write(dir.join(&bin), &self.bin).unwrap();
        // A buffer the caller set is kept (a broken one, in the tests of errors).
        if self.json.get("buffers").is_none() {
            self.json["buffers"] = json!([{ "uri": bin, "byteLength": self.bin.len() }]);
        }
        let path = dir.join(format!("{name}.gltf"));
        std::fs::write(&path, serde_json::to_string_pretty(&self.json).unwrap()).unwrap();
        path
    }

    /// As one binary `name.glb`: header, JSON chunk, BIN chunk.
    fn write_glb(&mut self, dir: &Path, name: &str) -> PathBuf {
        let mut bin = self.bin.clone();
        while !bin.len().is_multiple_of(4) {
            bin.push(0);
        }
        self.json["buffers"] = json!([{ "byteLength": bin.len() }]);
        let mut text = serde_json::to_vec(&self.json).unwrap();
        while !text.len().is_multiple_of(4) {
            text.push(b' ');
        }
        let total = 12 + 8 + text.len() + 8 + bin.len();
        let mut out = Vec::new();
        out.extend_from_slice(b"glTF");
        out.extend_from_slice(&2u32.to_le_bytes());
        out.extend_from_slice(&(total as u32).to_le_bytes());
        out.extend_from_slice(&(text.len() as u32).to_le_bytes());
        out.extend_from_slice(b"JSON");
        out.extend_from_slice(&text);
        out.extend_from_slice(&(bin.len() as u32).to_le_bytes());
        out.extend_from_slice(b"BIN\0");
        out.extend_from_slice(&bin);
        let path = dir.join(format!("{name}.glb"));
        std::fs::write(&path, out).unwrap();
        path
    }
}

fn components(kind: &str) -> usize {
    match kind {
        "VEC2" => 2,
        "VEC3" => 3,
        _ => 1,
    }
}

fn bounds(data: &[f32], n: usize) -> (Vec<f32>, Vec<f32>) {
    let mut lo = vec![f32::INFINITY; n];
    let mut hi = vec![f32::NEG_INFINITY; n];
    for v in data.chunks_exact(n) {
        for k in 0..n {
            lo[k] = lo[k].min(v[k]);
            hi[k] = hi[k].max(v[k]);
        }
    }
    (lo, hi)
}

/// A tetrahedron-like wedge: four vertices, four faces, no two faces coplanar.
const WEDGE: [f32; 12] = [
    -0.6, 0.0, -0.4, 0.7, 0.0, -0.3, 0.0, 0.0, 0.7, 0.1, 0.9, 0.0,
];
const WEDGE_FACES: [u16; 12] = [0, 2, 1, 0, 1, 3, 1, 2, 3, 2, 0, 3];

/// The same positions and triangles as TOML text.
fn toml_mesh(name: &str, positions: &[f32], faces: &[u16], uvs: Option<&[f32]>) -> String {
    let p: Vec<String> = positions
        .chunks_exact(3)
        .map(|v| format!("[{:?}, {:?}, {:?}]", v[0] as f64, v[1] as f64, v[2] as f64))
        .collect();
    let t: Vec<String> = faces
        .chunks_exact(3)
        .map(|f| format!("[{}, {}, {}]", f[0], f[1], f[2]))
        .collect();
    let mut s = format!(
        "[meshes.{name}]\npositions = [{}]\ntriangles = [{}]\n",
        p.join(", "),
        t.join(", ")
    );
    if let Some(uvs) = uvs {
        // glTF's v runs down the image; traco's up.
        let t: Vec<String> = uvs
            .chunks_exact(2)
            .map(|t| format!("[{:?}, {:?}]", t[0] as f64, 1.0 - t[1] as f64))
            .collect();
        s += &format!("uvs = [{}]\n", t.join(", "));
    }
    s
}

const HEADER: &str = "[render]\nwidth = 80\nheight = 60\nsamples = 4\nsampler = \"grid\"\n\
                      ambient_light = [0.1, 0.1, 0.1]\nbackground = [0.05, 0.05, 0.1]\n\
                      [camera]\nposition = [0.5, 1.5, 4.0]\nlook_at = [0.0, 0.4, 0.0]\n\
                      [[lights]]\nposition = [2.0, 4.0, 3.0]\nintensity = 0.8\n";

/// The error of a scene file that imports `file` (its line 15 holds the import's `file`).
fn import_error(dir: &Path, file: &str) -> String {
    scene::load_str(
        &format!("{HEADER}[[imports]]\nfile = \"{file}\"\n"),
        &dir.join("t.toml"),
        dir,
    )
    .map(|_| ())
    .unwrap_err()
    .to_string()
}

fn load(dir: &Path, text: &str) -> Scene {
    scene::load_str(text, &dir.join("t.toml"), dir).unwrap_or_else(|e| panic!("{e}"))
}

/// The two scenes say the same: within f64's last bits, on the CPU, and the GPU agrees.
fn assert_same_image(a: &Scene, b: &Scene, what: &str) {
    let (fa, fb) = (cpu(a), cpu(b));
    let c = compare(&fa, &fb);
    assert!(c.max_linear < 1e-6, "{what}: {c}");
    c.check(Tolerance::CROSS_PRECISION).unwrap();
    let g = compare(&fa, &gpu(a));
    g.check(Tolerance::CROSS_PRECISION)
        .unwrap_or_else(|e| panic!("{what}, gpu: {e}"));
    assert!(fa.pixels.iter().any(|p| p[0] > 0.1), "{what}: a dark image");
}

fn matte() -> Value {
    json!({ "pbrMetallicRoughness": { "baseColorFactor": [0.8, 0.5, 0.3, 1.0],
            "metallicFactor": 0.0, "roughnessFactor": 1.0 } })
}

/// The TOML material that the glTF `matte()` maps to.
const MATTE: &str = "[materials.m]\ncolor = [0.800000011920929, 0.5, 0.30000001192092896]\n\
                     ambient = 1.0\ndiffuse = 1.0\nspecular = 0.0\nshininess = 0.0\n";

#[test]
fn a_node_hierarchy_becomes_instances_of_a_mesh_stored_once() {
    let dir = temp_dir("gltf-nodes");
    let mut g = Gltf::new();
    let m = g.push("materials", matte());
    let mesh = g.mesh(&WEDGE, None, None, Some(&WEDGE_FACES), Some(m), 4);
    // A parent scaled and moved, two children: one turned about y, one moved.
    let a = g.push(
        "nodes",
        json!({ "mesh": mesh, "rotation": [0.0, 0.258819, 0.0, 0.9659258] }),
    );
    let b = g.push(
        "nodes",
        json!({ "mesh": mesh, "translation": [1.2, 0.0, -0.5] }),
    );
    g.root(
        json!({ "children": [a, b], "scale": [0.9, 0.9, 0.9], "translation": [-0.4, 0.0, 0.0] }),
    );
    g.write_gltf(&dir, "nodes");
    let imported = load(
        &dir,
        &format!("{HEADER}[[imports]]\nfile = \"nodes.gltf\"\n"),
    );
    assert_eq!(imported.meshes.len(), 1, "the mesh is stored once");
    assert_eq!(imported.instances.len(), 2);
    // The same through TOML: the node's rotation is 30° about y (its quaternion, in f32).
    let q = glam::DQuat::from_xyzw(0.0, 0.258819f32 as f64, 0.0, 0.9659258f32 as f64);
    let (axis, angle) = q.to_axis_angle();
    let toml = format!(
        "{HEADER}{MATTE}{}\
         [[objects]]\ntype = \"mesh\"\nmesh = \"w\"\nmaterial = \"m\"\n\
         transform = [{{ rotate = {{ axis = [{:?}, {:?}, {:?}], degrees = {:?} }} }}, {{ scale = 0.8999999761581421 }}, {{ translate = [-0.4000000059604645, 0.0, 0.0] }}]\n\
         [[objects]]\ntype = \"mesh\"\nmesh = \"w\"\nmaterial = \"m\"\n\
         transform = [{{ translate = [1.2000000476837158, 0.0, -0.5] }}, {{ scale = 0.8999999761581421 }}, {{ translate = [-0.4000000059604645, 0.0, 0.0] }}]\n",
        toml_mesh("w", &WEDGE, &WEDGE_FACES, None),
        axis.x, axis.y, axis.z, angle.to_degrees()
    );
    assert_same_image(&imported, &load(&dir, &toml), "hierarchy");
    // The import's own transform goes on top of the file's.
    let moved = load(
        &dir,
        &format!("{HEADER}[[imports]]\nfile = \"nodes.gltf\"\ntransform = [{{ translate = [0.0, 0.3, 0.0] }}]\n"),
    );
    assert_ne!(cpu(&moved).pixels, cpu(&imported).pixels);
}

/// A file imported twice is read once and stored once: its mesh, material and image once, its
/// instances and lights once per import, its warnings once. The image is the one two copies of
/// the file (stored twice) give, bit for bit; a copy placed elsewhere is another image.
#[test]
fn a_file_imported_twice_is_stored_once_and_placed_twice() {
    let dir = temp_dir("gltf-twice");
    checker_png(&dir.join("tex.png"));
    let mut g = Gltf::new();
    g.push("images", json!({ "uri": "tex.png" }));
    g.push("textures", json!({ "source": 0 }));
    let m = g.push(
        "materials",
        json!({ "pbrMetallicRoughness": { "baseColorTexture": { "index": 0 }, "metallicFactor": 0.0 } }),
    );
    let uvs: Vec<f32> = WEDGE.chunks(3).flat_map(|p| [p[0], p[2]]).collect();
    let mesh = g.mesh(&WEDGE, None, Some(&uvs), Some(&WEDGE_FACES), Some(m), 4);
    g.root(json!({ "mesh": mesh, "scale": [0.6, 0.6, 0.6] }));
    g.json["extensionsUsed"] = json!(["KHR_lights_punctual", "KHR_materials_unlit"]);
    g.json["extensions"] =
        json!({ "KHR_lights_punctual": { "lights": [{ "type": "point", "intensity": 4.0 }] } });
    g.root(json!({ "extensions": { "KHR_lights_punctual": { "light": 0 } }, "translation": [0.0, 2.0, 1.0] }));
    g.write_gltf(&dir, "a");
    std::fs::copy(dir.join("a.gltf"), dir.join("b.gltf")).unwrap();
    let scene = |first: &str, second: &str, x: f64| {
        load(
            &dir,
            &format!(
                "{HEADER}[[imports]]\nfile = \"{first}\"\ntransform = [{{ translate = [-0.8, 0.0, 0.0] }}]\n\
                 [[imports]]\nfile = \"{second}\"\ntransform = [{{ translate = [{x:?}, 0.0, 0.0] }}]\n"
            ),
        )
    };
    let twice = scene("a.gltf", "a.gltf", 0.8);
    let copies = scene("a.gltf", "b.gltf", 0.8);
    assert_eq!(
        (
            twice.meshes.len(),
            twice.materials.len(),
            twice.images.len()
        ),
        (1, 1, 1)
    );
    assert_eq!(
        (
            copies.meshes.len(),
            copies.materials.len(),
            copies.images.len()
        ),
        (2, 2, 2)
    );
    assert_eq!((twice.instances.len(), twice.lights.len()), (2, 3));
    assert_eq!((copies.instances.len(), copies.lights.len()), (2, 3));
    let unread = |s: &Scene| {
        s.warnings
            .iter()
            .filter(|w| w.contains("KHR_materials_unlit"))
            .count()
    };
    assert_eq!((unread(&twice), unread(&copies)), (1, 2));
    let image = cpu(&twice);
    assert!(image.pixels.iter().any(|p| p[0] > 0.1), "a dark image");
    assert_eq!(image.pixels, cpu(&copies).pixels);
    assert_ne!(image.pixels, cpu(&scene("a.gltf", "a.gltf", 0.9)).pixels);
    // Another spelling of the same path is the same file; a link to it from another folder,
    // whose image beside it is another, is another file.
    std::fs::create_dir_all(dir.join("sub")).unwrap();
    let spelled = scene("a.gltf", "./sub/../a.gltf", 0.8);
    assert_eq!((spelled.meshes.len(), spelled.images.len()), (1, 1));
    std::os::unix::fs::symlink(dir.join("a.gltf"), dir.join("sub/a.gltf")).unwrap();
    std::os::unix::fs::symlink(dir.join("a.bin"), dir.join("sub/a.bin")).unwrap();
    image::RgbImage::from_pixel(4, 4, image::Rgb([200, 30, 30]))
        .save(dir.join("sub/tex.png"))
        .unwrap();
    let linked = scene("a.gltf", "sub/a.gltf", 0.8);
    assert_eq!((linked.meshes.len(), linked.images.len()), (2, 2));
    assert_ne!(cpu(&linked).pixels, image.pixels);
}

/// A node of the wedge's faces over the positions accessor `pos`, in material `m`.
fn wedge_of(g: &mut Gltf, pos: usize, m: usize) {
    let idx = g.indices(&WEDGE_FACES);
    let mesh = g.push(
        "meshes",
        json!({ "primitives": [{ "attributes": { "POSITION": pos }, "indices": idx, "material": m }] }),
    );
    g.root(json!({ "mesh": mesh }));
}

#[test]
fn interleaved_sparse_and_unindexed_data_and_strips_and_fans_read_as_plain_triangles() {
    let dir = temp_dir("gltf-layouts");
    // The reference: the wedge, indexed, plain.
    let mut plain = Gltf::new();
    let m = plain.push("materials", matte());
    let mesh = plain.mesh(&WEDGE, None, None, Some(&WEDGE_FACES), Some(m), 4);
    plain.root(json!({ "mesh": mesh }));
    plain.write_gltf(&dir, "plain");
    let reference = cpu(&load(
        &dir,
        &format!("{HEADER}[[imports]]\nfile = \"plain.gltf\"\n"),
    ));
    assert!(
        reference.pixels.iter().any(|p| p[0] > 0.1),
        "a dark reference"
    );
    let same = |name: &str, what: &str| {
        let s = load(&dir, &format!("{HEADER}[[imports]]\nfile = \"{name}\"\n"));
        let c = compare(&reference, &cpu(&s));
        assert!(c.max_linear < 1e-6, "{what}: {c}");
        s
    };
    // Unindexed: the faces' vertices written out one by one.
    let flat: Vec<f32> = WEDGE_FACES
        .iter()
        .flat_map(|&i| WEDGE[3 * i as usize..3 * i as usize + 3].to_vec())
        .collect();
    let mut g = Gltf::new();
    let m = g.push("materials", matte());
    let mesh = g.mesh(&flat, None, None, None, Some(m), 4);
    g.root(json!({ "mesh": mesh }));
    g.write_gltf(&dir, "unindexed");
    same("unindexed.gltf", "unindexed");
    // Interleaved: position and a dummy normal in one strided view.
    let mut g = Gltf::new();
    let m = g.push("materials", matte());
    let mut inter = Vec::new();
    for v in WEDGE.chunks_exact(3) {
        inter.extend_from_slice(v);
        inter.extend_from_slice(&[9.0, 9.0, 9.0]);
    }
    let view = g.view(bytemuck::cast_slice(&inter), Some(24));
    let (lo, hi) = bounds(&WEDGE, 3);
    let pos = g.push(
        "accessors",
        json!({ "bufferView": view, "byteOffset": 0, "componentType": 5126, "count": 4, "type": "VEC3", "min": lo, "max": hi }),
    );
    wedge_of(&mut g, pos, m);
    g.write_gltf(&dir, "interleaved");
    same("interleaved.gltf", "interleaved");
    // Sparse: a base of zeros with every vertex substituted.
    let mut g = Gltf::new();
    let m = g.push("materials", matte());
    let zeros = g.view(bytemuck::cast_slice(&[0f32; 12]), None);
    let which = g.view(bytemuck::cast_slice(&[0u16, 1, 2, 3]), None);
    let values = g.view(bytemuck::cast_slice(&WEDGE), None);
    let pos = g.push(
        "accessors",
        json!({ "bufferView": zeros, "componentType": 5126, "count": 4, "type": "VEC3", "min": lo, "max": hi,
                "sparse": { "count": 4, "indices": { "bufferView": which, "componentType": 5123 },
                            "values": { "bufferView": values } } }),
    );
    wedge_of(&mut g, pos, m);
    g.write_gltf(&dir, "sparse");
    same("sparse.gltf", "sparse");
    // A fan about vertex 3 makes three of the faces, a strip over 0 1 2 the fourth.
    let mut g = Gltf::new();
    let m = g.push("materials", matte());
    let fan = g.mesh(&WEDGE, None, None, Some(&[3, 0, 1, 2, 0]), Some(m), 6);
    let strip = g.mesh(&WEDGE, None, None, Some(&[0, 2, 1]), Some(m), 5);
    let lines = g.mesh(&WEDGE, None, None, Some(&[0, 1, 1, 2]), Some(m), 1);
    for mesh in [fan, strip, lines] {
        g.root(json!({ "mesh": mesh }));
    }
    g.write_gltf(&dir, "fan");
    let s = same("fan.gltf", "fan and strip");
    assert!(
        s.warnings
            .contains(&"fan.gltf: skipped 1 primitive(s) of points or lines".to_string()),
        "{:?}",
        s.warnings
    );
}

#[test]
fn metallic_roughness_maps_to_the_phong_contract() {
    let dir = temp_dir("gltf-materials");
    let mut g = Gltf::new();
    let gold = g.push(
        "materials",
        json!({ "pbrMetallicRoughness": { "baseColorFactor": [1.0, 0.8, 0.3, 0.5],
                "metallicFactor": 0.75, "roughnessFactor": 0.5 } }),
    );
    let glass = g.push(
        "materials",
        json!({ "pbrMetallicRoughness": { "baseColorFactor": [0.9, 1.0, 0.95, 0.5],
                "metallicFactor": 0.0, "roughnessFactor": 0.0 },
                "extensions": { "KHR_materials_transmission": { "transmissionFactor": 0.9 },
                                "KHR_materials_ior": { "ior": 1.45 } },
                "emissiveFactor": [1.0, 0.0, 0.0], "alphaMode": "BLEND" }),
    );
    // A transmissive metal: the extension transmits through the dielectric share only.
    let mirror = g.push(
        "materials",
        json!({ "pbrMetallicRoughness": { "metallicFactor": 1.0, "roughnessFactor": 0.0 },
                "extensions": { "KHR_materials_transmission": { "transmissionFactor": 1.0 } } }),
    );
    g.json["extensionsUsed"] = json!(["KHR_materials_transmission", "KHR_materials_ior"]);
    let d = g.mesh(&WEDGE, None, None, Some(&WEDGE_FACES), Some(mirror), 4);
    g.root(json!({ "mesh": d, "translation": [0.0, 0.0, -2.0] }));
    let a = g.mesh(&WEDGE, None, None, Some(&WEDGE_FACES), Some(gold), 4);
    let b = g.mesh(&WEDGE, None, None, Some(&WEDGE_FACES), Some(glass), 4);
    let c = g.mesh(&WEDGE, None, None, Some(&WEDGE_FACES), None, 4);
    g.root(json!({ "mesh": a, "translation": [-0.9, 0.0, 0.0] }));
    g.root(json!({ "mesh": b, "translation": [0.5, 0.0, 0.5] }));
    g.root(json!({ "mesh": c, "translation": [0.9, 0.0, -1.0] }));
    g.write_gltf(&dir, "materials");
    let s = load(
        &dir,
        &format!("{HEADER}[[imports]]\nfile = \"materials.gltf\"\n"),
    );
    let by_name = |n: &str| {
        let i = s
            .material_names
            .iter()
            .position(|m| m == n)
            .unwrap_or_else(|| panic!("{n}: {:?}", s.material_names));
        s.materials[i]
    };
    let m = by_name("materials.gltf#0");
    let cd = DVec3::new(1.0, 0.8f32 as f64, 0.3f32 as f64);
    assert_eq!(m.color, cd);
    assert_eq!(m.ambient, 1.0);
    assert_eq!(m.diffuse, 0.25);
    assert_eq!(m.specular, 0.5);
    assert_eq!(m.specular_color, DVec3::ONE.lerp(cd, 0.75));
    // α = roughness² = 0.25: n = 2/α² − 2 = 30.
    assert_eq!(m.shininess, 30.0);
    assert_eq!(m.reflection, 0.375);
    assert_eq!((m.transmission, m.ior), (0.0, 1.5));
    let mirror = by_name("materials.gltf#2");
    assert_eq!(
        (mirror.reflection, mirror.transmission, mirror.diffuse),
        (1.0, 0.0, 0.0)
    );
    assert_eq!(s.energy_warnings(), Vec::<String>::new());
    let glass = by_name("materials.gltf#1");
    assert_eq!(glass.diffuse, 1.0 * (1.0 - 0.9f32 as f64));
    assert_eq!(glass.transmission, 0.9f32 as f64);
    assert_eq!(glass.ior, 1.45f32 as f64);
    // Roughness 0: α = 1e-3, n capped at 10,000.
    assert_eq!(glass.shininess, 10_000.0);
    assert_eq!(glass.specular, 1.0);
    // Metallic 0: the base colour, a white highlight, no mirror term.
    let glass_cd = DVec3::new(0.9f32 as f64, 1.0, 0.95f32 as f64);
    assert_eq!(
        (
            glass.color,
            glass.ambient,
            glass.specular_color,
            glass.reflection
        ),
        (glass_cd, 1.0, DVec3::ONE, 0.0)
    );
    // No material: glTF's default (white, metallic 1, roughness 1).
    let default = by_name("materials.gltf#default");
    assert_eq!(
        (default.diffuse, default.specular, default.reflection),
        (0.0, 0.0, 0.0)
    );
    assert_eq!(
        (
            default.color,
            default.ambient,
            default.specular_color,
            default.transmission
        ),
        (DVec3::ONE, 1.0, DVec3::ONE, 0.0)
    );
    assert!(
        s.warnings
            .iter()
            .any(|w| w.contains("has emission, which traco ignores")),
        "{:?}",
        s.warnings
    );
    // Alpha is said to be ignored where it would show (BLEND or MASK, with an alpha below 1 or a
    // texture), not under OPAQUE, which ignores it by the glTF format's own rule (the gold's
    // alpha of 0.5).
    let alpha: Vec<_> = s.warnings.iter().filter(|w| w.contains("alpha")).collect();
    assert!(
        alpha.len() == 1 && alpha[0].contains("material \"1\" has alpha (alphaMode BLEND)"),
        "{:?}",
        s.warnings
    );
    // The render is the TOML scene with those materials.
    let mat = |name: &str, m: &traco::scene::Material| {
        format!(
            "[materials.{name}]\ncolor = [{:?}, {:?}, {:?}]\nambient = {:?}\ndiffuse = {:?}\nspecular = {:?}\n\
             specular_color = [{:?}, {:?}, {:?}]\nshininess = {:?}\nreflection = {:?}\ntransmission = {:?}\nior = {:?}\n",
            m.color.x, m.color.y, m.color.z, m.ambient, m.diffuse, m.specular,
            m.specular_color.x, m.specular_color.y, m.specular_color.z, m.shininess, m.reflection,
            m.transmission, m.ior
        )
    };
    let object = |material: &str, t: &str| {
        format!("[[objects]]\ntype = \"mesh\"\nmesh = \"w\"\nmaterial = \"{material}\"\ntransform = [{{ translate = {t} }}]\n")
    };
    let toml = format!(
        "{HEADER}{}{}{}{}{}{}{}{}{}",
        toml_mesh("w", &WEDGE, &WEDGE_FACES, None),
        mat("mirror", &mirror),
        mat("gold", &m),
        mat("glass", &glass),
        mat("plain", &default),
        object("mirror", "[0.0, 0.0, -2.0]"),
        object("gold", "[-0.8999999761581421, 0.0, 0.0]"),
        object("glass", "[0.5, 0.0, 0.5]"),
        object("plain", "[0.8999999761581421, 0.0, -1.0]"),
    );
    assert_same_image(&s, &load(&dir, &toml), "materials");
}

/// KHR_materials_pbrSpecularGlossiness read term by term: a dielectric (F0 0.04) is its
/// metallic-roughness twin of metallic 0 and roughness 1 − glossiness, field for field and image
/// for image; a metal (F0 its colour, diffuse black) reflects and highlights in F0's hue. Its
/// diffuse texture is the colour texture; its specular-glossiness texture is warned of.
#[test]
fn specular_glossiness_maps_as_its_metallic_roughness_twin() {
    let dir = temp_dir("gltf-specular-glossiness");
    checker_png(&dir.join("tex.png"));
    let sg = |diffuse: [f32; 4], specular: [f32; 3], glossiness: f32| {
        json!({ "extensions": { "KHR_materials_pbrSpecularGlossiness": {
            "diffuseFactor": diffuse, "specularFactor": specular, "glossinessFactor": glossiness } } })
    };
    let file = |name: &str, material: Value| {
        let mut g = Gltf::new();
        g.json["extensionsUsed"] = json!(["KHR_materials_pbrSpecularGlossiness"]);
        g.push("images", json!({ "uri": "tex.png" }));
        g.push("textures", json!({ "source": 0 }));
        let m = g.push("materials", material);
        let uvs = [0.0, 0.0, 1.0, 0.0, 0.5, 1.0, 0.5, 0.5f32];
        let mesh = g.mesh(&WEDGE, None, Some(&uvs), Some(&WEDGE_FACES), Some(m), 4);
        g.root(json!({ "mesh": mesh }));
        g.write_gltf(&dir, name);
        load(
            &dir,
            &format!("{HEADER}[[imports]]\nfile = \"{name}.gltf\"\n"),
        )
    };
    let dielectric = file("dielectric", sg([0.8, 0.5, 0.3, 1.0], [0.04; 3], 0.5));
    assert_eq!(dielectric.warnings, Vec::<String>::new());
    let twin = file(
        "twin",
        json!({ "pbrMetallicRoughness": { "baseColorFactor": [0.8, 0.5, 0.3, 1.0],
                "metallicFactor": 0.0, "roughnessFactor": 0.5 } }),
    );
    assert_eq!(
        format!("{:?}", dielectric.materials),
        format!("{:?}", twin.materials)
    );
    assert_same_image(&dielectric, &twin, "the dielectric and its twin");
    // Control: read as metallic-roughness, the material would be glTF's default (white,
    // metallic 1), which the twin is not.
    let default = file("default", json!({}));
    assert_ne!(
        format!("{:?}", default.materials),
        format!("{:?}", twin.materials)
    );
    let metal = file("metal", sg([0.0, 0.0, 0.0, 1.0], [1.0, 0.8, 0.3], 0.75)).materials[0];
    assert_eq!(metal.color, DVec3::ZERO);
    assert!((metal.reflection - 0.75).abs() < 1e-12, "{metal:?}");
    assert!((metal.specular - 0.75).abs() < 1e-12, "{metal:?}");
    let hue = DVec3::new(1.0, 0.8f32 as f64, 0.3f32 as f64);
    assert!(
        (metal.specular_color - hue).abs().max_element() < 1e-12,
        "{metal:?}"
    );
    let mut textured = sg([1.0; 4], [0.04; 3], 0.0);
    let ext = &mut textured["extensions"]["KHR_materials_pbrSpecularGlossiness"];
    ext["diffuseTexture"] = json!({ "index": 0 });
    ext["specularGlossinessTexture"] = json!({ "index": 0 });
    let s = file("textured", textured);
    assert!(s.materials[0].color_texture.is_some());
    assert_eq!(
        s.warnings,
        ["textured.gltf: material \"0\" has a specular-glossiness texture, which traco ignores"]
    );
}

fn checker_png(path: &Path) {
    image::RgbImage::from_fn(4, 4, |x, y| {
        if (x + y) % 2 == 0 {
            image::Rgb([230, 200, 40])
        } else {
            image::Rgb([20, 60, 200])
        }
    })
    .save(path)
    .unwrap();
}

#[test]
fn a_base_colour_texture_is_an_image_texture_on_texcoord_0() {
    let dir = temp_dir("gltf-texture");
    checker_png(&dir.join("tex.png"));
    let quad = [
        -1.0, 0.0, -1.0, 1.0, 0.0, -1.0, 1.0, 0.0, 1.0, -1.0, 0.0, 1.0f32,
    ];
    let uvs = [0.0, 0.0, 2.0, 0.0, 2.0, 2.0, 0.0, 2.0f32];
    let faces = [0u16, 2, 1, 0, 3, 2];
    for (filter, wrap, mag, mode) in [
        ("nearest", "repeat", 9728, 10497),
        ("bilinear", "clamp", 9729, 33071),
    ] {
        let mut g = Gltf::new();
        g.push("images", json!({ "uri": "tex.png" }));
        g.push(
            "samplers",
            json!({ "magFilter": mag, "wrapS": mode, "wrapT": mode }),
        );
        g.push("textures", json!({ "source": 0, "sampler": 0 }));
        let m = g.push(
            "materials",
            json!({ "pbrMetallicRoughness": { "baseColorFactor": [1.0, 0.9, 0.8, 1.0],
                    "baseColorTexture": { "index": 0 }, "metallicFactor": 0.0, "roughnessFactor": 1.0 } }),
        );
        let mesh = g.mesh(&quad, None, Some(&uvs), Some(&faces), Some(m), 4);
        g.root(json!({ "mesh": mesh, "translation": [0.0, 0.2, 0.0] }));
        g.write_glb(&dir, "textured");
        let s = load(
            &dir,
            &format!("{HEADER}[[imports]]\nfile = \"textured.glb\"\n"),
        );
        assert_eq!(s.images.len(), 1);
        let toml = format!(
            "{HEADER}[textures.t]\ntype = \"image\"\nfile = \"tex.png\"\nmapping = \"uv\"\nfilter = \"{filter}\"\nwrap = \"{wrap}\"\n\
             [materials.m]\ncolor = [1.0, 0.8999999761581421, 0.800000011920929]\nambient = 1.0\ndiffuse = 1.0\n\
             specular = 0.0\nshininess = 0.0\ncolor_texture = \"t\"\n{}\
             [[objects]]\ntype = \"mesh\"\nmesh = \"q\"\nmaterial = \"m\"\ntransform = [{{ translate = [0.0, 0.2, 0.0] }}]\n",
            toml_mesh("q", &quad, &faces, Some(&uvs))
        );
        assert_same_image(&s, &load(&dir, &toml), filter);
    }
    // The image the file names beside it belongs to the scene's fingerprint (which tells a
    // farm's pieces of one frame apart from another's), through glTF and through TOML alike.
    let imported = format!("{HEADER}[[imports]]\nfile = \"textured.glb\"\n");
    let named = format!("{HEADER}[textures.t]\ntype = \"image\"\nfile = \"tex.png\"\n");
    let before = [&imported, &named].map(|t| load(&dir, t).fingerprint);
    assert_eq!(
        before,
        [&imported, &named].map(|t| load(&dir, t).fingerprint)
    );
    image::RgbImage::from_pixel(4, 4, image::Rgb([1, 2, 3]))
        .save(dir.join("tex.png"))
        .unwrap();
    let after = [&imported, &named].map(|t| load(&dir, t).fingerprint);
    assert!(
        before[0] != after[0] && before[1] != after[1],
        "{before:?} {after:?}"
    );
    // An image embedded in a GLB's buffer is covered by the file's own bytes: another texel,
    // another fingerprint; the same bytes, the same one.
    let embedded = |rgb: [u8; 3]| {
        let mut png = Vec::new();
        image::RgbImage::from_pixel(2, 2, image::Rgb(rgb))
            .write_to(&mut std::io::Cursor::new(&mut png), image::ImageFormat::Png)
            .unwrap();
        let mut g = Gltf::new();
        let v = g.view(&png, None);
        g.push(
            "images",
            json!({ "bufferView": v, "mimeType": "image/png" }),
        );
        g.push("textures", json!({ "source": 0 }));
        let m = g.push(
            "materials",
            json!({ "pbrMetallicRoughness": { "baseColorTexture": { "index": 0 } } }),
        );
        let mesh = g.mesh(&quad, None, Some(&uvs), Some(&faces), Some(m), 4);
        g.root(json!({ "mesh": mesh }));
        g.write_glb(&dir, "embedded");
        load(
            &dir,
            &format!("{HEADER}[[imports]]\nfile = \"embedded.glb\"\n"),
        )
        .fingerprint
    };
    let grey = embedded([9, 9, 9]);
    assert_eq!(grey, embedded([9, 9, 9]));
    assert_ne!(grey, embedded([9, 9, 10]));
    checker_png(&dir.join("tex.png"));
    // A normal map's image, which traco ignores, is not read: a missing one is no error, where
    // the same image missing for the base colour is (the control).
    let missing = |slot: &str| {
        let mut g = Gltf::new();
        g.push("images", json!({ "uri": "tex.png" }));
        g.push("images", json!({ "uri": "gone.png" }));
        g.push("textures", json!({ "source": 0 }));
        g.push("textures", json!({ "source": 1 }));
        let mut material =
            json!({ "pbrMetallicRoughness": { "baseColorTexture": { "index": 0 } } });
        match slot {
            "normal" => material["normalTexture"] = json!({ "index": 1 }),
            _ => material["pbrMetallicRoughness"]["baseColorTexture"] = json!({ "index": 1 }),
        }
        let m = g.push("materials", material);
        let mesh = g.mesh(&quad, None, Some(&uvs), Some(&faces), Some(m), 4);
        g.root(json!({ "mesh": mesh }));
        g.write_gltf(&dir, slot);
        scene::load_file(&dir.join(format!("{slot}.gltf")))
    };
    let w = missing("normal").unwrap().warnings;
    assert_eq!(w, ["material \"0\" has a normal map, which traco ignores"]);
    let e = missing("colour").unwrap_err().to_string();
    assert!(e.contains("gone.png"), "{e}");
    // A texture on a primitive without TEXCOORD_0 is refused.
    let mut g = Gltf::new();
    g.push("images", json!({ "uri": "tex.png" }));
    g.push("textures", json!({ "source": 0 }));
    let m = g.push(
        "materials",
        json!({ "pbrMetallicRoughness": { "baseColorTexture": { "index": 0 } } }),
    );
    let mesh = g.mesh(&quad, None, None, Some(&faces), Some(m), 4);
    g.root(json!({ "mesh": mesh }));
    g.write_gltf(&dir, "no-uv");
    let e = import_error(&dir, "no-uv.gltf");
    assert!(
        e.contains("t.toml:15:8") && e.contains("has a base colour texture but no TEXCOORD_0"),
        "{e}"
    );
}

/// KHR_texture_transform on the base colour texture maps the uvs as the extension's own example
/// reads: offset [0, 1], a quarter turn and scale 0.5 take the image's lower left quadrant,
/// turned; the same quad with those uvs written out renders the same. A turn the other way and
/// no transform at all are other images (the controls).
#[test]
fn a_texture_transform_maps_the_uvs_as_the_extension_says() {
    let dir = temp_dir("gltf-texture-transform");
    image::RgbImage::from_fn(8, 8, |x, y| {
        image::Rgb([(100 + x * 20) as u8, (40 + y * 25) as u8, 90])
    })
    .save(dir.join("ramp.png"))
    .unwrap();
    let quad = [
        -1.0, 0.0, -1.0, 1.0, 0.0, -1.0, 1.0, 0.0, 1.0, -1.0, 0.0, 1.0f32,
    ];
    let uvs = [0.0, 0.0, 1.0, 0.0, 1.0, 1.0, 0.0, 1.0f32];
    let faces = [0u16, 2, 1, 0, 3, 2];
    // Bilinear and clamped: f32's rounding of the turn moves a uv by 1e-8, not a texel.
    let ramp = |g: &mut Gltf| {
        g.push("images", json!({ "uri": "ramp.png" }));
        g.push(
            "samplers",
            json!({ "magFilter": 9729, "wrapS": 33071, "wrapT": 33071 }),
        );
        g.push("textures", json!({ "source": 0, "sampler": 0 }));
    };
    let file = |name: &str, transform: Option<Value>| {
        let mut g = Gltf::new();
        ramp(&mut g);
        let mut info = json!({ "index": 0 });
        if let Some(t) = transform {
            info["extensions"] = json!({ "KHR_texture_transform": t });
            g.json["extensionsUsed"] = json!(["KHR_texture_transform"]);
        }
        let m = g.push(
            "materials",
            json!({ "pbrMetallicRoughness": { "baseColorTexture": info,
                    "metallicFactor": 0.0, "roughnessFactor": 1.0 } }),
        );
        let mesh = g.mesh(&quad, None, Some(&uvs), Some(&faces), Some(m), 4);
        g.root(json!({ "mesh": mesh, "translation": [0.0, 0.2, 0.0] }));
        g.write_gltf(&dir, name);
        let s = load(
            &dir,
            &format!("{HEADER}[[imports]]\nfile = \"{name}.gltf\"\n"),
        );
        assert_eq!(s.warnings, Vec::<String>::new(), "{name}");
        s
    };
    let turn = |r: f64| json!({ "offset": [0.0, 1.0], "rotation": r, "scale": [0.5, 0.5] });
    let transformed = file("quadrant", Some(turn(std::f64::consts::FRAC_PI_2)));
    // (u, v) ↦ (v/2, 1 − u/2), in glTF's uv space.
    let written = [0.0, 1.0, 0.0, 0.5, 0.5, 0.5, 0.5, 1.0f32];
    let toml = format!(
        "{HEADER}[textures.t]\ntype = \"image\"\nfile = \"ramp.png\"\nmapping = \"uv\"\nfilter = \"bilinear\"\nwrap = \"clamp\"\n\
         [materials.m]\ncolor = [1.0, 1.0, 1.0]\nambient = 1.0\ndiffuse = 1.0\n\
         specular = 0.0\nshininess = 0.0\ncolor_texture = \"t\"\n{}\
         [[objects]]\ntype = \"mesh\"\nmesh = \"q\"\nmaterial = \"m\"\ntransform = [{{ translate = [0.0, 0.2, 0.0] }}]\n",
        toml_mesh("q", &quad, &faces, Some(&written))
    );
    assert_same_image(&transformed, &load(&dir, &toml), "the extension's example");
    // A scale that is not uniform tells T·R·S from T·S·R: (u, v) ↦ (v/4, 1 − u/2).
    let uneven = file(
        "uneven",
        Some(
            json!({ "offset": [0.0, 1.0], "rotation": std::f64::consts::FRAC_PI_2, "scale": [0.5, 0.25] }),
        ),
    );
    let written = [0.0, 1.0, 0.0, 0.5, 0.25, 0.5, 0.25, 1.0f32];
    assert_same_image(
        &uneven,
        &load(
            &dir,
            &toml.replace(
                &toml_mesh(
                    "q",
                    &quad,
                    &faces,
                    Some(&[0.0, 1.0, 0.0, 0.5, 0.5, 0.5, 0.5, 1.0]),
                ),
                &toml_mesh("q", &quad, &faces, Some(&written)),
            ),
        ),
        "a scale that is not uniform",
    );
    // The layout the extension recommends to exporters: the texture names the set with the
    // transform applied (here TEXCOORD_0, the written-out uvs), the extension the set without
    // it. traco reads TEXCOORD_0 as it is, and says so.
    let mut g = Gltf::new();
    ramp(&mut g);
    let mut t = turn(std::f64::consts::FRAC_PI_2);
    t["texCoord"] = json!(1);
    let m = g.push(
        "materials",
        json!({ "pbrMetallicRoughness": { "baseColorTexture": { "index": 0, "extensions": { "KHR_texture_transform": t } },
                "metallicFactor": 0.0, "roughnessFactor": 1.0 } }),
    );
    let example = [0.0, 1.0, 0.0, 0.5, 0.5, 0.5, 0.5, 1.0f32];
    let mesh = g.mesh(&quad, None, Some(&example), Some(&faces), Some(m), 4);
    let t1 = g.floats(&uvs, "VEC2", false);
    g.json["meshes"][mesh]["primitives"][0]["attributes"]["TEXCOORD_1"] = json!(t1);
    g.root(json!({ "mesh": mesh, "translation": [0.0, 0.2, 0.0] }));
    g.write_gltf(&dir, "fallback");
    let fallback = load(
        &dir,
        &format!("{HEADER}[[imports]]\nfile = \"fallback.gltf\"\n"),
    );
    assert_eq!(
        fallback.warnings,
        ["fallback.gltf: material \"0\": its base colour texture reads TEXCOORD_1; traco reads TEXCOORD_0, without the texture's KHR_texture_transform"]
    );
    assert_same_image(&fallback, &transformed, "the exporter's fallback set");
    // The texture's own set 1, its transform not overriding it: TEXCOORD_0 is read as it is too.
    g.json["materials"][0]["pbrMetallicRoughness"]["baseColorTexture"] = json!({ "index": 0, "texCoord": 1,
        "extensions": { "KHR_texture_transform": turn(std::f64::consts::FRAC_PI_2) } });
    g.write_gltf(&dir, "own-set");
    let own = load(
        &dir,
        &format!("{HEADER}[[imports]]\nfile = \"own-set.gltf\"\n"),
    );
    assert_same_image(&own, &transformed, "the texture's own set");
    let reference = cpu(&transformed);
    for (what, other) in [
        (
            "turned the other way",
            file("backwards", Some(turn(-std::f64::consts::FRAC_PI_2))),
        ),
        ("without the extension", file("plain", None)),
    ] {
        // The quad covers about a fifth of the frame.
        let c = compare(&reference, &cpu(&other));
        eprintln!("{what}: {c}");
        assert!(c.share_within() < 0.98, "{what}: {c}");
    }
}

/// Morph targets' displacements are added by weight, the node's weights before the mesh's; a
/// mesh is stored once for each set of weights its nodes give it. A weight of 0 leaves the base
/// shape (the control), and a target that does not cover the vertices is refused.
#[test]
fn morph_targets_are_blended_by_the_node_or_mesh_weights() {
    let dir = temp_dir("gltf-morph");
    // Two targets: the apex up and out, the base corners in.
    let up = [
        0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.5, 0.25, 0.0f32,
    ];
    let pinch = [
        0.25, 0.0, 0.0, -0.25, 0.0, 0.0, 0.0, 0.0, -0.25, 0.0, 0.0, 0.0f32,
    ];
    let file = |name: &str, mesh_w: &[f32], node_w: Option<&[f32]>| {
        let mut g = Gltf::new();
        let m = g.push("materials", matte());
        let mesh = g.mesh(&WEDGE, None, None, Some(&WEDGE_FACES), Some(m), 4);
        let (a, b) = (
            g.floats(&up, "VEC3", false),
            g.floats(&pinch, "VEC3", false),
        );
        g.json["meshes"][mesh]["primitives"][0]["targets"] =
            json!([{ "POSITION": a }, { "POSITION": b }]);
        g.json["meshes"][mesh]["weights"] = json!(mesh_w);
        let mut node = json!({ "mesh": mesh });
        if let Some(w) = node_w {
            node["weights"] = json!(w);
        }
        g.root(node);
        // A second node of the mesh's own weights, moved aside.
        g.root(json!({ "mesh": mesh, "translation": [1.5, 0.0, 0.0] }));
        g.write_gltf(&dir, name);
        load(
            &dir,
            &format!("{HEADER}[[imports]]\nfile = \"{name}.gltf\"\n"),
        )
    };
    let blended = |w: [f64; 2]| -> String {
        let p: Vec<String> = (0..4)
            .map(|v| {
                let c = |i: usize| {
                    WEDGE[3 * v + i] as f64
                        + w[0] * up[3 * v + i] as f64
                        + w[1] * pinch[3 * v + i] as f64
                };
                format!("[{:?}, {:?}, {:?}]", c(0), c(1), c(2))
            })
            .collect();
        let t: Vec<String> = WEDGE_FACES
            .chunks_exact(3)
            .map(|f| format!("[{}, {}, {}]", f[0], f[1], f[2]))
            .collect();
        format!(
            "positions = [{}]\ntriangles = [{}]\n",
            p.join(", "),
            t.join(", ")
        )
    };
    let toml = |node: [f64; 2], mesh: [f64; 2]| {
        format!(
            "{HEADER}{MATTE}[meshes.a]\n{}[meshes.b]\n{}\
             [[objects]]\ntype = \"mesh\"\nmesh = \"a\"\nmaterial = \"m\"\n\
             [[objects]]\ntype = \"mesh\"\nmesh = \"b\"\nmaterial = \"m\"\ntransform = [{{ translate = [1.5, 0.0, 0.0] }}]\n",
            blended(node),
            blended(mesh)
        )
    };
    let mesh_only = file("mesh-weights", &[0.5, 1.0], None);
    assert_eq!(mesh_only.meshes.len(), 1, "one set of weights, one mesh");
    assert_same_image(
        &mesh_only,
        &load(&dir, &toml([0.5, 1.0], [0.5, 1.0])),
        "mesh weights",
    );
    let by_node = file("node-weights", &[0.5, 1.0], Some(&[1.0, 0.0]));
    assert_eq!(by_node.meshes.len(), 2, "two sets of weights, two meshes");
    assert_same_image(
        &by_node,
        &load(&dir, &toml([1.0, 0.0], [0.5, 1.0])),
        "node weights",
    );
    // Control: weights of 0 are the base shape, which the blended image is not.
    let base = file("zero-weights", &[0.0, 0.0], None);
    assert_same_image(
        &base,
        &load(&dir, &toml([0.0, 0.0], [0.0, 0.0])),
        "zero weights",
    );
    let c = compare(&cpu(&base), &cpu(&mesh_only));
    assert!(c.share_within() < 0.99, "{c}");
    // Weights beyond the targets are unused, and -0 is 0: the same shape, the same mesh.
    let longer = file("longer-weights", &[0.5, 1.0], Some(&[0.5, 1.0, 7.0]));
    assert_eq!(longer.meshes.len(), 1, "{:?}", longer.meshes.len());
    // A weight beyond f32 is one line naming the node.
    let mut g = Gltf::new();
    let mesh = g.mesh(&WEDGE, None, None, Some(&WEDGE_FACES), None, 4);
    let a = g.floats(&up, "VEC3", false);
    g.json["meshes"][mesh]["primitives"][0]["targets"] = json!([{ "POSITION": a }]);
    g.root(json!({ "mesh": mesh, "weights": [1e39] }));
    g.write_gltf(&dir, "infinite-weight");
    let e = import_error(&dir, "infinite-weight.gltf");
    assert!(
        e.contains("node 0: morph weight 0 of mesh 0 is beyond f32's range"),
        "{e}"
    );
    // NORMAL displacements turn the smooth normals: the same as the blended normals written out.
    let normals = [
        0.0, 1.0, 0.0, 0.0, 1.0, 0.0, 0.0, 1.0, 0.0, 0.0, 1.0, 0.0f32,
    ];
    let tilt = [
        1.0, 0.0, 0.0, 0.0, 0.0, 1.0, -1.0, 0.0, 0.0, 0.0, 0.0, -1.0f32,
    ];
    let mut g = Gltf::new();
    let m = g.push("materials", matte());
    let mesh = g.mesh(&WEDGE, Some(&normals), None, Some(&WEDGE_FACES), Some(m), 4);
    let d = g.floats(&tilt, "VEC3", false);
    g.json["meshes"][mesh]["primitives"][0]["targets"] = json!([{ "NORMAL": d }]);
    g.json["meshes"][mesh]["weights"] = json!([0.5]);
    g.root(json!({ "mesh": mesh }));
    g.write_gltf(&dir, "morph-normals");
    let turned = load(
        &dir,
        &format!("{HEADER}[[imports]]\nfile = \"morph-normals.gltf\"\n"),
    );
    let n: Vec<String> = (0..4)
        .map(|v| {
            let c = |i: usize| normals[3 * v + i] as f64 + 0.5 * tilt[3 * v + i] as f64;
            format!("[{:?}, {:?}, {:?}]", c(0), c(1), c(2))
        })
        .collect();
    let toml_normals = format!(
        "{HEADER}{MATTE}{}normals = [{}]\n[[objects]]\ntype = \"mesh\"\nmesh = \"w\"\nmaterial = \"m\"\n",
        toml_mesh("w", &WEDGE, &WEDGE_FACES, None),
        n.join(", ")
    );
    assert_same_image(&turned, &load(&dir, &toml_normals), "morphed normals");
    // A target of 3 displacements for 4 vertices.
    let mut g = Gltf::new();
    let mesh = g.mesh(&WEDGE, None, None, Some(&WEDGE_FACES), None, 4);
    let short = g.floats(&up[..9], "VEC3", false);
    g.json["meshes"][mesh]["primitives"][0]["targets"] = json!([{ "POSITION": short }]);
    g.json["meshes"][mesh]["weights"] = json!([1.0]);
    g.root(json!({ "mesh": mesh }));
    g.write_gltf(&dir, "short-target");
    let e = import_error(&dir, "short-target.gltf");
    assert!(
        e.contains("morph target 0's POSITION has 3 values for 4 vertices"),
        "{e}"
    );
}

/// A file with a camera and a point light, rendered on its own.
fn lit_file(dir: &Path, with_camera: bool, with_light: bool) -> PathBuf {
    let mut g = Gltf::new();
    let m = g.push("materials", matte());
    let mesh = g.mesh(&WEDGE, None, None, Some(&WEDGE_FACES), Some(m), 4);
    g.root(json!({ "mesh": mesh }));
    if with_camera {
        g.push("cameras", json!({ "type": "perspective", "perspective": { "yfov": 0.8, "znear": 0.1, "aspectRatio": 3.0 } }));
        // At (0, 1, 3), turned down by 20° about x.
        g.root(json!({ "camera": 0, "translation": [0.0, 1.0, 3.0], "rotation": [-0.17364818, 0.0, 0.0, 0.98480775] }));
    }
    if with_light {
        g.json["extensionsUsed"] = json!(["KHR_lights_punctual"]);
        g.json["extensions"] = json!({ "KHR_lights_punctual": { "lights": [
            { "type": "point", "color": [1.0, 0.9, 0.8], "intensity": 12.0, "range": 50.0 },
            { "type": "spot", "intensity": 5.0, "spot": {} },
            { "type": "directional", "intensity": 5.0 } ] } });
        for l in 0..3 {
            g.root(json!({ "extensions": { "KHR_lights_punctual": { "light": l } }, "translation": [1.5, 2.0, 1.0] }));
        }
    }
    g.write_gltf(dir, &format!("lit-{with_camera}-{with_light}"))
}

#[test]
fn a_gltf_file_renders_on_its_own_with_its_camera_and_point_lights() {
    let dir = temp_dir("gltf-direct");
    let path = lit_file(&dir, true, true);
    let mut direct = scene::load_file(&path).unwrap();
    assert!(direct.notices.is_empty(), "{:?}", direct.notices);
    assert_eq!(
        direct.lights.len(),
        1,
        "spot and directional lights are skipped"
    );
    assert!(direct
        .warnings
        .iter()
        .any(|w| w.contains("a spot light, which traco does not have")));
    assert!(direct
        .warnings
        .iter()
        .any(|w| w.contains("a directional light")));
    assert!(
        direct
            .warnings
            .iter()
            .any(|w| w.contains("a point light's range of 50 is ignored: it lights beyond it")),
        "{:?}",
        direct.warnings
    );
    direct.render.width = 90;
    direct.render.height = 60;
    // The quaternion as the file holds it, read as f32.
    let f32_of = |t: &str| t.parse::<f32>().unwrap() as f64;
    let q = glam::DQuat::from_xyzw(f32_of("-0.17364818"), 0.0, 0.0, f32_of("0.98480775"));
    let forward = q * DVec3::NEG_Z;
    let up = q * DVec3::Y;
    let toml = format!(
        "[render]\nwidth = 90\nheight = 60\n\
         [camera]\nposition = [0.0, 1.0, 3.0]\nlook_at = [{:?}, {:?}, {:?}]\nup = [{:?}, {:?}, {:?}]\nfov = {:?}\n\
         [[lights]]\nposition = [1.5, 2.0, 1.0]\ncolor = [1.0, 0.8999999761581421, 0.800000011920929]\nintensity = 12.0\nfalloff = \"inverse_square\"\n\
         {MATTE}{}[[objects]]\ntype = \"mesh\"\nmesh = \"w\"\nmaterial = \"m\"\n",
        forward.x, 1.0 + forward.y, 3.0 + forward.z, up.x, up.y, up.z,
        (0.8f32 as f64).to_degrees(),
        toml_mesh("w", &WEDGE, &WEDGE_FACES, None)
    );
    let c = compare(&cpu(&direct), &cpu(&load(&dir, &toml)));
    // The camera's frame is rebuilt from a look-at point: equal to f64's rounding.
    assert!(c.max_linear < 1e-5, "{c}");
    c.check(Tolerance::CROSS_PRECISION).unwrap();
    // Negative control: a brighter light is another image.
    let mut brighter = direct.clone();
    brighter.lights[0].emission *= 1.3;
    assert!(compare(&cpu(&direct), &cpu(&brighter))
        .check(Tolerance::CROSS_PRECISION)
        .is_err());
}

#[test]
fn without_a_camera_or_a_light_traco_frames_the_scene_and_lights_it_from_the_camera() {
    let dir = temp_dir("gltf-fallbacks");
    let path = lit_file(&dir, false, false);
    let mut s = scene::load_file(&path).unwrap();
    assert_eq!(s.notices.len(), 2, "{:?}", s.notices);
    assert!(s.notices[0].contains("no perspective camera"));
    assert!(s.notices[1].contains("no point light"));
    assert_eq!(s.lights[0].position, s.camera.position);
    // Framed: the whole wedge is in view, in the middle of the image.
    s.render.width = 64;
    s.render.height = 48;
    let film = cpu(&s);
    let lit = |x: u32, y: u32| film.get(x, y)[0] > 0.0;
    assert!(lit(32, 24));
    assert!((0..64).all(|x| !lit(x, 0) && !lit(x, 47)));
    assert!((0..48).all(|y| !lit(0, y) && !lit(63, y)));
    // The CLI says so on stderr, as notices.
    let out = dir.join("out.png");
    let o = traco(&[
        "render",
        path.to_str().unwrap(),
        "-o",
        out.to_str().unwrap(),
        "--width",
        "32",
        "--height",
        "24",
        "--quiet",
        "--backend",
        "cpu",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert_eq!(stderr(&o).matches("notice: ").count(), 2, "{}", stderr(&o));
}

#[test]
fn exposure_scales_every_pixel_on_both_paths() {
    let dir = temp_dir("gltf-exposure");
    let path = lit_file(&dir, true, true);
    let mut s = scene::load_file(&path).unwrap();
    s.render.width = 40;
    s.render.height = 30;
    let base = (cpu(&s), gpu(&s));
    s.render.exposure = 0.5;
    let half = (cpu(&s), gpu(&s));
    let halved = |f: &Film| Film {
        pixels: f.pixels.iter().map(|p| p.map(|c| c * 0.5)).collect(),
        ..f.clone()
    };
    assert_eq!(half.0, halved(&base.0));
    assert_eq!(half.1, halved(&base.1));
    // Lit pixels on both paths, so that halving is not of a black film.
    for f in [&base.0, &base.1] {
        assert!(f.pixels.iter().any(|p| p.iter().any(|&c| c > 0.05)));
    }
    // From the command line and from the file.
    let out = dir.join("e.exr");
    let o = traco(&[
        "render",
        path.to_str().unwrap(),
        "-o",
        out.to_str().unwrap(),
        "--width",
        "40",
        "--height",
        "30",
        "--exposure",
        "0.5",
        "--quiet",
        "--backend",
        "cpu",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert_eq!(Film::read(&out).unwrap().pixels, half.0.pixels);
    let e = scene::load_str(
        "[render]\nexposure = 0.0\n[camera]\nposition = [0.0, 0.0, 1.0]\nlook_at = [0.0, 0.0, 0.0]\n",
        Path::new("x.toml"),
        &dir,
    )
    .unwrap_err();
    assert!(
        e.to_string()
            .contains("x.toml:2:12: exposure must be positive"),
        "{e}"
    );
}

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
    // A matrix of 17 numbers: the parser's "trailing characters", at its place, said plainly.
    let mut g = Gltf::new();
    let mesh = g.mesh(&WEDGE, None, None, Some(&WEDGE_FACES), None, 4);
    g.root(json!({ "mesh": mesh, "matrix": vec![1.0; 17] }));
    let e = scene::load_file(&g.write_gltf(&dir, "long-matrix")).unwrap_err();
    assert!(e.line().is_some(), "{e}");
    assert!(
        e.to_string()
            .contains("more than belongs here (an array too long, or text after the end) at line"),
        "{e}"
    );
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
        e.contains("t.toml:15:8: broken.gltf:3:") && e.contains("invalid glTF JSON"),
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

/// A zero NORMAL (an exporter's mark of a vertex it could not average) is replaced by its faces'
/// normal with a warning, and the mesh stays smooth; a non-finite one is refused.
#[test]
fn a_zero_normal_is_replaced_and_a_non_finite_one_refused() {
    let dir = temp_dir("gltf-normals");
    let with_normals = |n: [f32; 12]| {
        let mut g = Gltf::new();
        let mesh = g.mesh(&WEDGE, Some(&n), None, Some(&WEDGE_FACES), None, 4);
        g.root(json!({ "mesh": mesh }));
        g
    };
    let mut n = WEDGE;
    n[3..6].copy_from_slice(&[0.0; 3]);
    let path = with_normals(n).write_gltf(&dir, "zero");
    let s = scene::load_file(&path).unwrap_or_else(|e| panic!("{e}"));
    let normals = s.meshes[0].normals().expect("the mesh is still smooth");
    assert!(normals.iter().all(|n| n.is_finite() && n.length() > 0.5));
    assert!(
        s.warnings
            .iter()
            .any(|w| w.contains("1 zero-length vertex normal(s) replaced")),
        "{:?}",
        s.warnings
    );
    // The file is the scene, named before each warning: not again inside it.
    assert!(
        !s.warnings.iter().any(|w| w.starts_with("zero.gltf: ")),
        "{:?}",
        s.warnings
    );
    // Negative control: the same file with every normal given warns of nothing.
    let s = scene::load_file(&with_normals(WEDGE).write_gltf(&dir, "given")).unwrap();
    assert!(
        !s.warnings.iter().any(|w| w.contains("normal")),
        "{:?}",
        s.warnings
    );
    n[4] = f32::NAN;
    let e = scene::load_file(&with_normals(n).write_gltf(&dir, "nan"))
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("NORMAL is not one finite vector per vertex"),
        "{e}"
    );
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
    let cases: [Case; 18] = [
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
            "beyond",
            |j| j["accessors"][0]["count"] = json!(400),
            "accessor 0 (400 elements of 12 bytes from byte 0) ends beyond buffer view 0's",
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
            "POSITION is accessor 99, but there are",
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
    }
}

/// The file's only mesh coloured by a texture of `image` (only colour textures' images are read).
fn coloured_by(j: &mut Value, image: Value) {
    j["images"] = json!([image]);
    j["textures"] = json!([{ "source": 0 }]);
    j["materials"] = json!([{ "pbrMetallicRoughness": { "baseColorTexture": { "index": 0 } } }]);
    j["meshes"][0]["primitives"][0]["material"] = json!(0);
}

/// What a file uses that traco does not read is said once, with what it does to the image: an
/// extension it may ignore; and where nothing is left to render, the error says why.
#[test]
fn what_traco_does_not_read_is_said() {
    let dir = temp_dir("gltf-unread");
    let wedge = || {
        let mut g = Gltf::new();
        let mesh = g.mesh(&WEDGE, None, None, Some(&WEDGE_FACES), None, 4);
        g.root(json!({ "mesh": mesh }));
        g
    };
    let warnings = |g: &mut Gltf, name: &str| {
        let path = g.write_gltf(&dir, name);
        scene::load_file(&path).unwrap().warnings
    };
    // Negative control: the plain wedge loads without a word.
    assert_eq!(warnings(&mut wedge(), "plain"), Vec::<String>::new());
    // An emissive texture is scaled by its factor, glTF's default [0, 0, 0]: emission is said
    // to be ignored only where the factor gives some (its image, unread, may be missing).
    let emissive = |factor: Option<[f64; 3]>| {
        let mut g = wedge();
        g.push("images", json!({ "uri": "unread.png" }));
        g.push("textures", json!({ "source": 0 }));
        let mut material = json!({ "emissiveTexture": { "index": 0 } });
        if let Some(f) = factor {
            material["emissiveFactor"] = json!(f);
        }
        let m = g.push("materials", material);
        g.json["meshes"][0]["primitives"][0]["material"] = json!(m);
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
        ["material \"0\" has emission, which traco ignores"]
    );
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
    let mut g = Gltf::new();
    let faces: Vec<u16> = WEDGE_FACES.iter().chain(&[0, 1]).copied().collect();
    let mesh = g.mesh(&WEDGE, None, None, Some(&faces), None, 4);
    g.root(json!({ "mesh": mesh }));
    assert_eq!(
        warnings(&mut g, "fourteen"),
        ["mesh 0, primitive 0: 14 vertices for a triangle list, not a multiple of 3: the 2 left over are ignored"]
    );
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
