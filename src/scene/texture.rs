//! Textures: a colour at each surface point, from a solid checker or an image. The lookup
//! itself is `cpu/texture.rs` (and `shaders/texture.wgsl`); this file holds what the loader
//! builds and the decoding of image files to linear RGB.

use super::Transform;
use crate::film::srgb_to_linear;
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
/// caller, which also fingerprints them); the format is told by the contents. 8- and 16-bit
/// images are sRGB-encoded and decoded here; EXR is linear already. Alpha is ignored; grey
/// images become grey RGB.
pub fn decode_image(path: &Path, bytes: &[u8]) -> Result<Image, String> {
    let what = |e: &dyn std::fmt::Display| format!("cannot read image {}: {e}", path.display());
    let mut reader = image::ImageReader::new(std::io::Cursor::new(bytes))
        .with_guessed_format()
        .map_err(|e| what(&e))?;
    reader.limits(crate::files::image_limits(MAX_TEXTURE_SIDE));
    let linear = reader.format() == Some(image::ImageFormat::OpenExr);
    let refused = |e| match e {
        image::ImageError::Limits(_) => what(&format!(
            "wider or taller than {MAX_TEXTURE_SIDE} texels, or too large to decode"
        )),
        e => what(&e),
    };
    // The decoder reads the header once; its size is refused by name beyond the limit, and
    // otherwise the decoded image (up to 16 bytes a texel), its f32 RGB copy and the texels (12
    // each) are asked of the allocator first: a small file may hold a 16384² image of one colour.
    let decoded = match reader.into_decoder() {
        Ok(decoder) => {
            let (w, h) = image::ImageDecoder::dimensions(&decoder);
            let need = w as u64 * h as u64 * (16 + 12 + 12);
            if !crate::files::can_allocate(need) {
                return Err(what(&format!(
                    "its {w}x{h} texels need about {:.1} GiB to decode, which this machine cannot allocate",
                    need as f64 / (1u64 << 30) as f64
                )));
            }
            image::DynamicImage::from_decoder(decoder).map_err(refused)
        }
        Err(e) => Err(refused(e)),
    };
    let image = match decoded {
        Ok(decoded) => from_rgb32f(&decoded.to_rgb32f(), !linear),
        // The image crate reads only RGB from EXR: a grey one (a Y channel) is read here.
        Err(e) if linear => grey_exr(bytes).ok_or(e)?.map_err(|e| what(&e))?,
        Err(e) => return Err(e),
    };
    if !image
        .texels
        .iter()
        .flatten()
        .all(|&x| x.is_finite() && (0.0..=super::MAX_RADIANCE as f32).contains(&x))
    {
        return Err(format!(
            "image {} has a texel that is negative, not finite or above {:e}",
            path.display(),
            super::MAX_RADIANCE
        ));
    }
    Ok(image)
}

/// A grey EXR, its `Y` channel as grey RGB; None where it has no `Y` channel.
fn grey_exr(bytes: &[u8]) -> Option<Result<self::Image, String>> {
    use exr::prelude::*;
    if let Err(e) = crate::files::exr_within(bytes, MAX_TEXTURE_SIDE as usize) {
        return Some(Err(e));
    }
    // Luminance and chroma (Y, RY, BY) is colour, which its Y channel alone would make grey.
    let meta = exr::meta::MetaData::read_from_buffered(std::io::Cursor::new(bytes), false).ok()?;
    let named = |name: &str| {
        (meta.headers.iter().flat_map(|h| h.channels.list.iter()))
            .any(|c| c.name.to_string() == name)
    };
    if !named("Y") {
        return None;
    }
    if named("RY") || named("BY") {
        return Some(Err(
            "an EXR of luminance and chroma (Y, RY, BY), which traco does not read: save it as RGB"
                .into(),
        ));
    }
    let image = read()
        .no_deep_data()
        .largest_resolution_level()
        .specific_channels()
        .required("Y")
        .collect_pixels(
            |size, _| (size.width(), vec![[0f32; 3]; size.area()]),
            |(width, texels): &mut (usize, Vec<[f32; 3]>), p: Vec2<usize>, (y,): (f32,)| {
                texels[p.y() * *width + p.x()] = [y; 3];
            },
        )
        .first_valid_layer()
        .all_attributes()
        .from_buffered(std::io::Cursor::new(bytes));
    let image = match image {
        Ok(image) => image,
        Err(e) => return Some(Err(e.to_string())),
    };
    // The image crate maps an RGB EXR by its display window: a grey one whose data window is
    // another would be mapped otherwise, so it is refused.
    let window = image.attributes.display_window;
    let layer = &image.layer_data.attributes;
    if window.position != layer.layer_position || window.size != image.layer_data.size {
        return Some(Err(
            "a grey EXR whose data window is not its display window, which traco does not read"
                .into(),
        ));
    }
    let size = image.layer_data.size;
    Some(Ok(self::Image {
        width: size.width() as u32,
        height: size.height() as u32,
        texels: image.layer_data.channel_data.pixels.1,
    }))
}

/// From RGB in 0..=1 (`srgb`: encoded, decoded here) or linear.
fn from_rgb32f(rgb: &image::Rgb32FImage, srgb: bool) -> Image {
    let decode = |x: f32| if srgb { srgb_to_linear(x) } else { x };
    Image {
        width: rgb.width(),
        height: rgb.height(),
        texels: rgb.pixels().map(|p| p.0.map(decode)).collect(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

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
        assert!(e.contains("wider or taller than 16384 texels"), "{e}");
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
        // Its size is read from the headers before its pixels are: a side beyond the limit is
        // refused with nothing allocated (here 2 texels against a limit of 1).
        let bytes = std::fs::read(&exr).unwrap();
        assert_eq!(crate::files::exr_within(&bytes, 2), Ok(()));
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
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
