//! glTF materials mapped to the Phong contract.

use crate::builder::{
    assert_same_image, checker_png, load, toml_mesh, Gltf, HEADER, WEDGE, WEDGE_FACES,
};
use crate::common::temp_dir;
use glam::DVec3;
use serde_json::{json, Value};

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
        alpha.len() == 1 && alpha[0].contains("material 1 has alpha (alphaMode BLEND)"),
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
    let s = file("textured", textured.clone());
    assert!(s.materials[0].color_texture.is_some());
    assert_eq!(
        s.warnings,
        [format!(
            "{}: material 0 has a specular-glossiness texture, which traco ignores",
            dir.join("textured.gltf").display()
        )]
    );
    // A material with a name is named by it, in quotes.
    textured["name"] = json!("Leaf");
    let s = file("named", textured);
    assert!(
        s.warnings[0].ends_with(
            ": material \"Leaf\" has a specular-glossiness texture, which traco ignores"
        ),
        "{:?}",
        s.warnings
    );
}
