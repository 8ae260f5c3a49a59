//! A glTF material to the Phong contract (the tables in docs/scene-format.md).

use crate::scene::Material;
use glam::DVec3;

/// The largest specular exponent an imported material gets (roughness near 0).
pub const MAX_SHININESS: f64 = 10_000.0;

/// A glTF material as traco's, its base colour texture (`colour`) still to be stored.
pub(super) struct Phong<'a> {
    /// Without its texture.
    pub material: Material,
    /// Its name, else its index, else "default".
    pub label: String,
    /// How messages name it: `material "Red"`, `material 0` (it has no name), or `the default
    /// material`.
    pub said: String,
    pub colour: Option<gltf::texture::Info<'a>>,
    /// What it has that traco ignores, each a message.
    pub warnings: Vec<String>,
}

/// Metallic-roughness, or specular-glossiness where a material has it, to the Phong contract.
pub(super) fn convert<'a>(m: &gltf::Material<'a>) -> Phong<'a> {
    let pbr = m.pbr_metallic_roughness();
    let sg = m.pbr_specular_glossiness();
    let unit = |x: f32| (x as f64).clamp(0.0, 1.0);
    // Cd and its alpha; the metallic share; roughness; Cs; the share of kd left to Cd.
    let (cd, a, metallic, roughness, cs, diffuse_share) = match &sg {
        None => {
            let [r, g, b, a] = pbr.base_color_factor().map(f64::from);
            let cd = DVec3::new(r, g, b).clamp(DVec3::ZERO, DVec3::ONE);
            let metallic = unit(pbr.metallic_factor());
            let cs = DVec3::ONE.lerp(cd, metallic);
            (
                cd,
                a,
                metallic,
                unit(pbr.roughness_factor()),
                cs,
                1.0 - metallic,
            )
        }
        // A dielectric's F0 is about 0.04 and a metal's its colour: how far F0's peak lies
        // beyond 0.04 is the metallic share, F0's hue the metal's highlight. The diffuse
        // colour already leaves the metal out, so it keeps all of kd.
        Some(sg) => {
            let [r, g, b, a] = sg.diffuse_factor().map(f64::from);
            let cd = DVec3::new(r, g, b).clamp(DVec3::ZERO, DVec3::ONE);
            let f0 = DVec3::from_array(sg.specular_factor().map(unit));
            let peak = f0.max_element();
            let metallic = ((peak - 0.04) / 0.96).clamp(0.0, 1.0);
            let hue = if peak > 0.0 { f0 / peak } else { DVec3::ONE };
            let cs = DVec3::ONE.lerp(hue, metallic);
            (cd, a, metallic, 1.0 - unit(sg.glossiness_factor()), cs, 1.0)
        }
    };
    let transmission = m
        .transmission()
        .map_or(0.0, |t| t.transmission_factor() as f64)
        .clamp(0.0, 1.0);
    let ior = m.ior().map_or(1.5, f64::from);
    let alpha = (roughness * roughness).max(1e-3);
    let label = m.name().map_or_else(
        || m.index().map_or("default".into(), |i| i.to_string()),
        str::to_string,
    );
    let said = match (m.name(), m.index()) {
        (Some(name), _) => format!("material {name:?}"),
        (None, Some(i)) => format!("material {i}"),
        (None, None) => "the default material".into(),
    };
    let colour = colour_texture(m);
    let mut warnings = Vec::new();
    let alpha_may_show = a < 1.0 || colour.is_some();
    let ignored = [
        (
            // The texture is scaled by the factor: without one it gives nothing.
            m.emissive_factor() != [0.0; 3],
            "emission",
        ),
        (m.normal_texture().is_some(), "a normal map"),
        // Under OPAQUE the format itself ignores alpha; under MASK and BLEND it would show
        // where the factor is below 1 or a texture may hold it.
        (
            m.alpha_mode() == gltf::material::AlphaMode::Mask && alpha_may_show,
            "alpha (alphaMode MASK)",
        ),
        (
            m.alpha_mode() == gltf::material::AlphaMode::Blend && alpha_may_show,
            "alpha (alphaMode BLEND)",
        ),
        (m.occlusion_texture().is_some(), "an occlusion map"),
        (
            sg.is_none() && pbr.metallic_roughness_texture().is_some(),
            "a metallic-roughness texture",
        ),
        (
            sg.as_ref()
                .is_some_and(|sg| sg.specular_glossiness_texture().is_some()),
            "a specular-glossiness texture",
        ),
        (
            m.transmission()
                .is_some_and(|t| t.transmission_texture().is_some()),
            "a transmission texture",
        ),
    ];
    for (present, what) in ignored {
        if present {
            warnings.push(format!("{said} has {what}, which traco ignores"));
        }
    }
    if let Some(info) = &colour {
        let (set, transform) = colour_uvs(info);
        if set != 0 {
            warnings.push(format!(
                "{said}: its base colour texture reads TEXCOORD_{set}; traco reads TEXCOORD_0{}",
                if transform.is_some() {
                    ", without the texture's KHR_texture_transform"
                } else {
                    ""
                }
            ));
        }
    }
    let material = Material {
        color: cd,
        ambient: 1.0,
        diffuse: diffuse_share * (1.0 - transmission),
        specular: 1.0 - roughness,
        specular_color: cs,
        shininess: (2.0 / (alpha * alpha) - 2.0).min(MAX_SHININESS),
        reflection: metallic * (1.0 - roughness),
        // KHR_materials_transmission transmits through the dielectric share only: a metal
        // is opaque. So kr + kt never exceeds 1.
        transmission: transmission * (1.0 - metallic),
        ior: if ior > 0.0 && ior.is_finite() {
            ior
        } else {
            1.5
        },
        color_texture: None,
    };
    // A rough metal (glTF's default material is one: metallic 1, roughness 1) keeps no term of
    // the Phong contract but the ambient one, which the scene's `ambient_light` lights.
    if material.only_ambient() {
        warnings.push(format!(
            "{said}, a metal of roughness 1, keeps only the ambient term of traco's Phong \
             mapping: it is black but for `ambient_light`"
        ));
    }
    Phong {
        material,
        label,
        said,
        colour,
        warnings,
    }
}

/// The base colour texture of a material (specular-glossiness's diffuse texture where it has
/// that extension), as its uvs and its colour read it.
pub(super) fn colour_texture<'a>(m: &gltf::Material<'a>) -> Option<gltf::texture::Info<'a>> {
    match m.pbr_specular_glossiness() {
        Some(sg) => sg.diffuse_texture(),
        None => m.pbr_metallic_roughness().base_color_texture(),
    }
}

/// The uv set a colour texture reads (its transform's override, else its own) and its
/// transform: one answer for the uvs and for the warning.
pub(super) fn colour_uvs<'a>(
    info: &gltf::texture::Info<'a>,
) -> (u32, Option<gltf::texture::TextureTransform<'a>>) {
    let transform = info.texture_transform();
    let set = transform
        .as_ref()
        .and_then(|t| t.tex_coord())
        .unwrap_or(info.tex_coord());
    (set, transform)
}
