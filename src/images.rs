//! Decoding the image files a user names, textures and images to compare, to linear RGB: the
//! format told by the contents, the size limited, the memory asked of the allocator first.

/// An image in linear RGB, row by row from the top.
#[derive(Debug, Clone, PartialEq)]
pub struct Linear {
    pub width: u32,
    pub height: u32,
    /// `width × height` of them.
    pub pixels: Vec<[f32; 3]>,
}

/// The PNG decoder names a chunk by Rust's `Debug` of its type (`ChunkType { type: IHDR,
/// critical: true, … }`): said by its four letters, as the PNG format names it.
fn png_chunks_named(message: &str) -> String {
    let mut out = message.to_string();
    while let Some(at) = out.find("ChunkType { type: ") {
        let rest = &out[at + "ChunkType { type: ".len()..];
        // The type's letters may be any bytes (a damaged chunk): the fields after it end it.
        let Some(fields) = rest.find(", critical: ") else {
            break;
        };
        let Some(end) = rest[fields..].find('}').map(|e| fields + e) else {
            break;
        };
        let name = rest[..fields].trim().to_string();
        out = format!("{}{name}{}", &out[..at], &rest[end + 1..]);
    }
    out
}

/// Decodes a PNG, JPEG or EXR file's contents, at most `side` pixels a side (`unit` names them
/// in messages: "texels", "pixels"). 8- and 16-bit images are sRGB-encoded and decoded here;
/// EXR is linear already. Alpha is ignored; grey images become grey RGB. The message names the
/// reason alone, for the caller to name the file.
pub fn decode(bytes: &[u8], side: u32, unit: &str) -> Result<Linear, String> {
    crate::files::not_empty(bytes)?;
    let reader = || {
        image::ImageReader::new(std::io::Cursor::new(bytes))
            .with_guessed_format()
            .map_err(|e| e.to_string())
    };
    // The size, from the header alone, named where it is beyond the side.
    if let Ok((w, h)) = reader()?.into_dimensions() {
        if w > side || h > side {
            return Err(format!(
                "its {w}x{h} {unit} are wider or taller than {side}"
            ));
        }
    }
    let mut reader = reader()?;
    reader.limits(crate::files::image_limits(side));
    let linear = reader.format() == Some(image::ImageFormat::OpenExr);
    if linear {
        whole_exr(bytes)?;
    }
    let refused = |e| match e {
        image::ImageError::Limits(_) => {
            format!("wider or taller than {side} {unit}, or too large to decode")
        }
        e if linear => crate::files::exr_fault(e, bytes),
        e => png_chunks_named(&e.to_string()),
    };
    // Within the side (checked above, and by the decoder's limits where the header could not
    // be read alone), the decoded image (up to 16 bytes a pixel), its f32 RGB copy and the
    // linear pixels (12 each) are asked of the allocator first: a small file may hold a 16384²
    // image of one colour.
    let decoded = match reader.into_decoder() {
        Ok(decoder) => {
            let (w, h) = image::ImageDecoder::dimensions(&decoder);
            let need = w as u64 * h as u64 * (16 + 12 + 12);
            if !crate::files::can_allocate(need) {
                return Err(format!(
                    "its {w}x{h} {unit} need about {} to decode, which this machine \
                     cannot allocate",
                    crate::files::gib(need)
                ));
            }
            image::DynamicImage::from_decoder(decoder).map_err(refused)
        }
        Err(e) => Err(refused(e)),
    };
    match decoded {
        Ok(decoded) => Ok(from_rgb32f(&decoded.to_rgb32f(), !linear)),
        // The image crate reads only RGB from EXR: a grey one (a Y channel) is read here.
        Err(e) if linear => grey_exr(bytes, side).unwrap_or(Err(e)),
        Err(e) => Err(e),
    }
}

/// A grey EXR, its `Y` channel as grey RGB; None where it has no `Y` channel.
fn grey_exr(bytes: &[u8], side: u32) -> Option<Result<Linear, String>> {
    use exr::prelude::*;
    if let Err(e) = crate::files::exr_within(bytes, side as usize) {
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
            |(width, pixels): &mut (usize, Vec<[f32; 3]>), p: Vec2<usize>, (y,): (f32,)| {
                pixels[p.y() * *width + p.x()] = [y; 3];
            },
        )
        .first_valid_layer()
        .all_attributes()
        .from_buffered(std::io::Cursor::new(bytes));
    let image = match image {
        Ok(image) => image,
        Err(e) => return Some(Err(e.to_string())),
    };
    let size = image.layer_data.size;
    Some(Ok(Linear {
        width: size.width() as u32,
        height: size.height() as u32,
        pixels: image.layer_data.channel_data.pixels.1,
    }))
}

/// Refuses an EXR whose data window is not its display window (a piece of a frame that
/// `render --tile` or `--crop` wrote, an overscan): the image crate maps it by its display
/// window, black where there is no data, and a texture or an image to compare would be that.
/// A header that cannot be read is left for the decoder to name.
fn whole_exr(bytes: &[u8]) -> Result<(), String> {
    let Ok(meta) = exr::meta::MetaData::read_from_buffered(std::io::Cursor::new(bytes), false)
    else {
        return Ok(());
    };
    // Every part: the decoders read the first with the channels they want, not the first.
    let partial = meta
        .headers
        .iter()
        .find(|h| h.data_window() != h.shared_attributes.display_window);
    let Some(header) = partial else {
        return Ok(());
    };
    let (data, display) = (
        header.data_window(),
        header.shared_attributes.display_window,
    );
    let bounds = |b: exr::meta::attribute::IntegerBounds| {
        format!(
            "{}x{} at ({}, {})",
            b.size.0, b.size.1, b.position.0, b.position.1
        )
    };
    Err(format!(
        "an EXR whose data window ({}) is not its display window ({}), as a piece of a frame's \
         is: traco reads whole images (`traco merge` joins pieces)",
        bounds(data),
        bounds(display)
    ))
}

/// From RGB in 0..=1 (`srgb`: encoded, decoded here) or linear.
fn from_rgb32f(rgb: &image::Rgb32FImage, srgb: bool) -> Linear {
    let decode = |x: f32| if srgb { srgb_to_linear(x) } else { x };
    Linear {
        width: rgb.width(),
        height: rgb.height(),
        pixels: rgb.pixels().map(|p| p.0.map(decode)).collect(),
    }
}

/// sRGB's decoding, from an encoded value in 0..=1 to linear light.
pub fn srgb_to_linear(s: f32) -> f32 {
    if s <= 0.040_45 {
        s / 12.92
    } else {
        ((s + 0.055) / 1.055).powf(2.4)
    }
}
