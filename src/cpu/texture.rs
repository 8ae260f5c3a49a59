//! The colour of a texture at a surface point: the CPU port of `shaders/texture.wgsl`. The
//! arithmetic is the contract in docs/scene-format.md, step by step.

use crate::scene::{Filter, Image, Mapping, Scene, Texture, TextureKind, Wrap};
use glam::{DVec2, DVec3};

/// Keeps a floor that runs through a cell border of the checker free of noise.
pub const CHECKER_NUDGE: f64 = 1e-6;

/// The value of texture `t` at `local` (the hit point in its object's space), with the mesh's
/// interpolated texture coordinates `uv` (zero where it has none).
pub fn texture_value(scene: &Scene, t: &Texture, local: DVec3, uv: DVec2) -> DVec3 {
    let q = t.transform.world_to_object().transform_point3(local);
    match t.kind {
        TextureKind::Checker { colors } => colors[checker_index(q)],
        TextureKind::Image {
            image,
            mapping,
            filter,
            wrap,
        } => {
            let uv = match mapping {
                Mapping::Planar => DVec2::new(q.x, q.y),
                Mapping::Spherical => spherical_uv(q),
                Mapping::Uv => uv,
            };
            image_value(&scene.images[image as usize], uv, filter, wrap)
        }
    }
}

/// (⌊q.x + 1e-6⌋ + ⌊q.y + 1e-6⌋ + ⌊q.z + 1e-6⌋) mod 2.
pub fn checker_index(q: DVec3) -> usize {
    let s = (q.x + CHECKER_NUDGE).floor()
        + (q.y + CHECKER_NUDGE).floor()
        + (q.z + CHECKER_NUDGE).floor();
    (s - 2.0 * (s * 0.5).floor()) as usize & 1
}

/// Longitude about +y from +z, and latitude: u = 0.5 + atan2(d.x, d.z)/2π, v = 0.5 + asin(d.y)/π
/// with d = q/|q| (d = +z at q = 0).
pub fn spherical_uv(q: DVec3) -> DVec2 {
    let len = q.length();
    let d = if len > 0.0 { q / len } else { DVec3::Z };
    DVec2::new(
        0.5 + d.x.atan2(d.z) / std::f64::consts::TAU,
        0.5 + d.y.clamp(-1.0, 1.0).asin() / std::f64::consts::PI,
    )
}

/// repeat: x − ⌊x⌋; clamp: into [0, 1].
pub fn wrap_coordinate(x: f64, wrap: Wrap) -> f64 {
    match wrap {
        Wrap::Repeat => x - x.floor(),
        Wrap::Clamp => x.clamp(0.0, 1.0),
    }
}

/// A texel index one outside 0..n (a bilinear neighbour) brought back in: around for repeat, to
/// the edge for clamp.
pub fn wrap_index(i: f64, n: u32, wrap: Wrap) -> u32 {
    let last = n as f64 - 1.0;
    let i = match wrap {
        Wrap::Repeat if i < 0.0 => last,
        Wrap::Repeat if i > last => 0.0,
        _ => i.clamp(0.0, last),
    };
    i as u32
}

/// The image at (u, v), v = 1 the top row: the nearest texel, or the four around the point
/// weighted in linear RGB.
pub fn image_value(img: &Image, uv: DVec2, filter: Filter, wrap: Wrap) -> DVec3 {
    let (w, h) = (img.width as f64, img.height as f64);
    let u = wrap_coordinate(uv.x, wrap);
    let v = wrap_coordinate(uv.y, wrap);
    match filter {
        Filter::Nearest => {
            let x = (u * w).floor().min(w - 1.0).max(0.0);
            let y = ((1.0 - v) * h).floor().min(h - 1.0).max(0.0);
            img.texel(x as u32, y as u32)
        }
        Filter::Bilinear => {
            let x = u * w - 0.5;
            let y = (1.0 - v) * h - 0.5;
            let (x0, y0) = (x.floor(), y.floor());
            let (fx, fy) = (x - x0, y - y0);
            let (i0, i1) = (
                wrap_index(x0, img.width, wrap),
                wrap_index(x0 + 1.0, img.width, wrap),
            );
            let (j0, j1) = (
                wrap_index(y0, img.height, wrap),
                wrap_index(y0 + 1.0, img.height, wrap),
            );
            (1.0 - fx) * (1.0 - fy) * img.texel(i0, j0)
                + fx * (1.0 - fy) * img.texel(i1, j0)
                + (1.0 - fx) * fy * img.texel(i0, j1)
                + fx * fy * img.texel(i1, j1)
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scene::Transform;

    fn image(w: u32, h: u32) -> Image {
        // Texel (x, y) holds (x, y, 0).
        let texels = (0..h)
            .flat_map(|y| (0..w).map(move |x| [x as f32, y as f32, 0.0]))
            .collect();
        Image {
            width: w,
            height: h,
            texels,
        }
    }

    #[test]
    fn the_checker_alternates_by_the_sum_of_the_cell_indices() {
        assert_eq!(checker_index(DVec3::new(0.5, 0.5, 0.5)), 0);
        assert_eq!(checker_index(DVec3::new(1.5, 0.5, 0.5)), 1);
        assert_eq!(checker_index(DVec3::new(-0.5, 0.5, 0.5)), 1);
        assert_eq!(checker_index(DVec3::new(-0.5, -0.5, 0.5)), 0);
        // A floor at y = 0 exactly, or a hair below it, stays in cell 0 of y.
        assert_eq!(checker_index(DVec3::new(0.5, 0.0, 0.5)), 0);
        assert_eq!(checker_index(DVec3::new(0.5, -1e-9, 0.5)), 0);
        assert_eq!(checker_index(DVec3::new(0.5, -1e-3, 0.5)), 1);
    }

    #[test]
    fn nearest_picks_the_texel_and_row_zero_is_the_top() {
        let img = image(4, 2);
        let at = |u, v, wrap| image_value(&img, DVec2::new(u, v), Filter::Nearest, wrap);
        assert_eq!(at(0.1, 0.9, Wrap::Repeat), DVec3::new(0.0, 0.0, 0.0));
        assert_eq!(at(0.9, 0.1, Wrap::Repeat), DVec3::new(3.0, 1.0, 0.0));
        // u = 1 clamps to the last column; repeat takes 1.1 to 0.1.
        assert_eq!(at(1.0, 0.9, Wrap::Clamp).x, 3.0);
        assert_eq!(at(1.1, 0.9, Wrap::Repeat).x, 0.0);
        assert_eq!(at(-0.2, 0.9, Wrap::Clamp).x, 0.0);
    }

    #[test]
    fn bilinear_weighs_the_four_texels_around_the_point() {
        let img = image(4, 2);
        let at = |u, v, wrap| image_value(&img, DVec2::new(u, v), Filter::Bilinear, wrap);
        // The centre of texel (1, 0) is u = 1.5/4, v = 1 − 0.5/2.
        assert_eq!(at(1.5 / 4.0, 0.75, Wrap::Clamp), DVec3::new(1.0, 0.0, 0.0));
        // Half way between texels 1 and 2 of the top row.
        assert_eq!(at(0.5, 0.75, Wrap::Clamp), DVec3::new(1.5, 0.0, 0.0));
        // Left of the first centre: repeat mixes in the last column, clamp does not.
        assert_eq!(at(0.0, 0.75, Wrap::Repeat).x, 1.5);
        assert_eq!(at(0.0, 0.75, Wrap::Clamp).x, 0.0);
    }

    #[test]
    fn spherical_mapping_is_longitude_and_latitude() {
        let uv = spherical_uv(DVec3::Z);
        assert_eq!(uv, DVec2::new(0.5, 0.5));
        assert_eq!(spherical_uv(DVec3::Y * 3.0).y, 1.0);
        assert!((spherical_uv(DVec3::X).x - 0.75).abs() < 1e-15);
        assert_eq!(spherical_uv(DVec3::ZERO), uv);
    }

    #[test]
    fn the_lookup_point_goes_through_the_inverse_of_the_texture_transform() {
        let scene = crate::scene::load_str(
            "[camera]\nposition = [0.0, 0.0, 5.0]\nlook_at = [0.0, 0.0, 0.0]\n",
            std::path::Path::new("t.toml"),
            std::path::Path::new("."),
        )
        .unwrap();
        let t = Texture {
            name: "c".into(),
            kind: TextureKind::Checker {
                colors: [DVec3::ONE, DVec3::ZERO],
            },
            transform: Transform::new(glam::DAffine3::from_scale(DVec3::splat(0.5))).unwrap(),
        };
        // Cells of 0.5: x = 0.75 is in cell 1.
        let at = |x| texture_value(&scene, &t, DVec3::new(x, 0.25, 0.25), DVec2::ZERO);
        assert_eq!(at(0.25), DVec3::ONE);
        assert_eq!(at(0.75), DVec3::ZERO);
    }
}
