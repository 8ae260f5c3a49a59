//! Textures: a colour at each surface point, from a solid checker or an image. The lookup
//! itself is `cpu/texture.rs` (and `shaders/texture.wgsl`); this file holds what the loader
//! builds.

use super::Transform;
use glam::DVec3;
use std::path::Path;

#[derive(Debug, Clone, PartialEq)]
pub struct Texture {
    pub name: String,
    pub kind: TextureKind,
    /// Texture space to the object's space: the lookup point is taken through its inverse.
    pub transform: Transform,
}

#[derive(Debug, Clone, Copy, PartialEq)]
pub enum TextureKind {
    /// Colour index (⌊q.x + 1e-6⌋ + ⌊q.y + 1e-6⌋ + ⌊q.z + 1e-6⌋) mod 2.
    Checker { colors: [DVec3; 2] },
    Image {
        /// Index into `Scene::images`.
        image: u32,
        mapping: Mapping,
        filter: Filter,
        wrap: Wrap,
    },
}

/// How a point becomes image coordinates (u, v).
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Mapping {
    /// (q.x, q.y).
    Planar,
    /// Longitude and latitude of q / |q| about the y axis.
    Spherical,
    /// The mesh's interpolated per-vertex texture coordinates.
    Uv,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Filter {
    Bilinear,
    Nearest,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Wrap {
    Repeat,
    Clamp,
}

/// The kinds of the scene format (`type = "checker"`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum TextureType {
    Checker,
    Image,
}

/// An image in linear RGB, row 0 at the top (v = 1). Texels are f32 on both paths, so the two
/// filter the same values.
#[derive(Debug, Clone, PartialEq)]
pub struct Image {
    pub width: u32,
    pub height: u32,
    /// Row by row from the top, `width × height` of them.
    pub texels: Vec<[f32; 3]>,
}

impl Image {
    pub fn texel(&self, x: u32, y: u32) -> DVec3 {
        let t = self.texels[(y * self.width + x) as usize];
        DVec3::new(t[0] as f64, t[1] as f64, t[2] as f64)
    }
}

/// The largest image side accepted: as for renders.
pub const MAX_TEXTURE_SIDE: u32 = super::MAX_IMAGE_SIDE;

/// Decodes the PNG, JPEG or EXR file `path` whose contents are `bytes` (read once by the
/// caller, which also fingerprints them) to linear RGB (`images::decode`), and refuses a texel
/// no surface can reflect.
pub fn decode_image(path: &Path, bytes: &[u8]) -> Result<Image, String> {
    let image = format!("image {}", path.display());
    decode_named(&image, &format!("cannot read {image}"), bytes)
}

/// `decode_image` for an image that messages call `named`, and whose undecodable bytes they
/// say so of as `unreadable` (a glTF file's image, which may have no file of its own).
pub fn decode_named(named: &str, unreadable: &str, bytes: &[u8]) -> Result<Image, String> {
    let decoded = crate::images::decode(bytes, MAX_TEXTURE_SIDE, "texels")
        .map_err(|e| format!("{unreadable}: {e}"))?;
    let image = Image {
        width: decoded.width,
        height: decoded.height,
        texels: decoded.pixels,
    };
    if !image
        .texels
        .iter()
        .flatten()
        .all(|&x| x.is_finite() && (0.0..=super::MAX_RADIANCE as f32).contains(&x))
    {
        return Err(format!(
            "{named} has a texel that is negative, not finite or above {:e}",
            super::MAX_RADIANCE
        ));
    }
    Ok(image)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::images::srgb_to_linear;

    #[test]
    fn an_image_beyond_the_side_limit_is_refused_by_name() {
        let encode = |w: u32| {
            let mut bytes = Vec::new();
            image::RgbImage::new(w, 1)
                .write_to(
                    &mut std::io::Cursor::new(&mut bytes),
                    image::ImageFormat::Png,
                )
                .unwrap();
            bytes
        };
        let p = Path::new("wide.png");
        let e = decode_image(p, &encode(MAX_TEXTURE_SIDE + 1))
            .err()
            .unwrap();
        assert!(
            e.contains("its 16385x1 texels are wider or taller than 16384"),
            "{e}"
        );
        // Negative control: at the limit it is read.
        assert_eq!(
            decode_image(p, &encode(MAX_TEXTURE_SIDE)).unwrap().width,
            16384
        );
    }

    #[test]
    fn png_and_jpeg_are_decoded_from_srgb_and_exr_is_linear() {
        let read_image = |p: &Path| decode_image(p, &std::fs::read(p).unwrap());
        let dir = std::env::temp_dir().join(format!("traco-texture-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let png = dir.join("t.png");
        let mut img = image::RgbaImage::new(2, 1);
        img.put_pixel(0, 0, image::Rgba([188, 0, 255, 7]));
        img.put_pixel(1, 0, image::Rgba([10, 20, 30, 255]));
        img.save(&png).unwrap();
        let read = read_image(&png).unwrap();
        assert_eq!((read.width, read.height), (2, 1));
        let t = read.texel(0, 0);
        assert_eq!(t.x, srgb_to_linear(188.0 / 255.0) as f64);
        assert!((t.x - 0.5029).abs() < 1e-4);
        assert_eq!((t.y, t.z), (0.0, 1.0));
        let exr = dir.join("t.exr");
        let mut lin = image::Rgb32FImage::new(1, 1);
        lin.put_pixel(0, 0, image::Rgb([0.25, 2.0, 0.5]));
        lin.save(&exr).unwrap();
        assert_eq!(
            read_image(&exr).unwrap().texel(0, 0),
            DVec3::new(0.25, 2.0, 0.5)
        );
        // A grey EXR, one Y channel: grey RGB, linear too.
        let grey = dir.join("y.exr");
        let channels = exr::prelude::SpecificChannels::build()
            .with_channel("Y")
            .with_pixel_fn(|p| (0.25 + p.x() as f32,));
        exr::prelude::WritableImage::write(&exr::prelude::Image::from_channels((2, 1), channels))
            .to_file(&grey)
            .unwrap();
        let read = read_image(&grey).unwrap();
        assert_eq!(read.texel(1, 0), DVec3::splat(1.25));
        // Negative control: one of another channel alone is still refused.
        let other = exr::prelude::SpecificChannels::build()
            .with_channel("Z")
            .with_pixel_fn(|_| (0.5f32,));
        exr::prelude::WritableImage::write(&exr::prelude::Image::from_channels((2, 1), other))
            .to_file(&grey)
            .unwrap();
        assert!(read_image(&grey).unwrap_err().contains("cannot read image"));
        // Luminance and chroma is colour: refused, not read as grey.
        let chroma = exr::prelude::SpecificChannels::build()
            .with_channel("BY")
            .with_channel("RY")
            .with_channel("Y")
            .with_pixel_fn(|_| (0.1f32, 0.2f32, 0.5f32));
        exr::prelude::WritableImage::write(&exr::prelude::Image::from_channels((2, 1), chroma))
            .to_file(&grey)
            .unwrap();
        assert!(read_image(&grey)
            .unwrap_err()
            .contains("luminance and chroma"));
        // A grey one cut short is named so, not as an image without RGB.
        let channels = exr::prelude::SpecificChannels::build()
            .with_channel("Y")
            .with_pixel_fn(|p| (p.x() as f32,));
        exr::prelude::WritableImage::write(&exr::prelude::Image::from_channels((64, 64), channels))
            .to_file(&grey)
            .unwrap();
        let bytes = std::fs::read(&grey).unwrap();
        let e = decode_image(&grey, &bytes[..bytes.len() / 2]).unwrap_err();
        assert!(
            e.contains("cannot read image") && !e.contains("rgb channels"),
            "{e}"
        );
        // A piece of a frame (`render --tile`) would be the frame, black outside the piece: refused,
        // RGB or grey. Control: the same film written as a whole frame is read.
        let film = crate::film::Film {
            width: 2,
            height: 1,
            pixels: vec![[0.5; 3]; 2],
        };
        let piece = dir.join("piece.exr");
        let framing = |crop| crate::film::Framing {
            frame: (2, 3),
            crop,
            provenance: None,
        };
        let crop = crate::geometry::Crop {
            x0: 0,
            y0: 1,
            x1: 2,
            y1: 2,
        };
        film.write_framed(&piece, &framing(crop)).unwrap();
        let e = read_image(&piece).unwrap_err();
        assert!(
            e.contains("data window (2x1 at (0, 1)) is not its display window (2x3 at (0, 0))"),
            "{e}"
        );
        let channels = exr::prelude::SpecificChannels::build()
            .with_channel("Y")
            .with_pixel_fn(|_| (0.5f32,));
        let mut offset = exr::prelude::Image::from_channels((2, 1), channels);
        offset.layer_data.attributes.layer_position = exr::prelude::Vec2(0, 1);
        offset.attributes.display_window = exr::meta::attribute::IntegerBounds::new((0, 0), (2, 3));
        exr::prelude::WritableImage::write(&offset)
            .to_file(&grey)
            .unwrap();
        assert!(read_image(&grey)
            .unwrap_err()
            .contains("is not its display window"));
        let whole = crate::film::Framing {
            frame: (2, 1),
            ..framing(crate::geometry::Crop::whole(2, 1))
        };
        film.write_framed(&piece, &whole).unwrap();
        assert_eq!(read_image(&piece).unwrap().texel(1, 0), DVec3::splat(0.5));
        // Its size is read from the headers before its pixels are: a side beyond the limit is
        // refused with nothing allocated (here 2 texels against a limit of 1).
        let bytes = std::fs::read(&exr).unwrap();
        assert!(crate::files::exr_within(&bytes, 2).is_ok_and(|m| m.is_some()));
        let e = crate::files::exr_within(&bytes, 0).unwrap_err();
        assert_eq!(e, "a layer of 1x1 pixels, beyond 0 a side");
        // 16-bit PNG: sRGB too, at 16-bit resolution.
        let png16 = dir.join("t16.png");
        let mut deep = image::ImageBuffer::<image::Rgb<u16>, Vec<u16>>::new(1, 1);
        deep.put_pixel(0, 0, image::Rgb([32768, 0, 65535]));
        deep.save(&png16).unwrap();
        let t = read_image(&png16).unwrap().texel(0, 0);
        assert_eq!(t.x, srgb_to_linear(32768.0 / 65535.0) as f64);
        assert_eq!((t.y, t.z), (0.0, 1.0));
        // JPEG: sRGB, lossy; a flat grey stays near its value.
        let jpg = dir.join("t.jpg");
        image::RgbImage::from_pixel(8, 8, image::Rgb([188, 188, 188]))
            .save(&jpg)
            .unwrap();
        let t = read_image(&jpg).unwrap().texel(3, 3);
        assert!((t.x - 0.5029).abs() < 0.02 && t.x == t.y, "{t}");
        let bad = dir.join("bad.png");
        std::fs::write(&bad, b"not a png").unwrap();
        assert!(read_image(&bad).unwrap_err().contains("cannot read image"));
        // A damaged chunk is named by its type, as the PNG format names it.
        let mut png = std::fs::read(&png16).unwrap();
        png[29] ^= 0xff; // a byte of IHDR's CRC
        std::fs::write(&bad, &png).unwrap();
        let e = read_image(&bad).unwrap_err();
        assert!(
            e.contains("CRC error") && e.contains("decoding IHDR chunk"),
            "{e}"
        );
        assert!(!e.contains("ChunkType") && !e.contains("critical"), "{e}");
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
