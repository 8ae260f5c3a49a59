//! Base colour textures and the texture transform extension.

use crate::builder::{assert_same_image, checker_png, import_error, load, toml_mesh, Gltf, HEADER};
use crate::common::{cpu, temp_dir};
use serde_json::{json, Value};
use traco::compare::compare;
use traco::scene;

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
        let mut material = json!({ "pbrMetallicRoughness": {
            "baseColorTexture": { "index": 0 }, "metallicFactor": 0.0 } });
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
    assert_eq!(w, ["material 0 has a normal map, which traco ignores"]);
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
        [format!(
            "{}: material 0: its base colour texture reads TEXCOORD_1; traco reads \
             TEXCOORD_0, without the texture's KHR_texture_transform",
            dir.join("fallback.gltf").display()
        )]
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
