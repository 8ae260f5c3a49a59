//! The rendered image in linear f32 RGB, and its output files (the same code for every backend).

use crate::geometry::Crop;
use anyhow::{bail, Context, Result};
use std::io::Write;
use std::path::Path;

#[derive(Debug, Clone, PartialEq)]
pub struct Film {
    pub width: u32,
    pub height: u32,
    /// Row-major, top row first, linear RGB.
    pub pixels: Vec<[f32; 3]>,
}

impl Film {
    /// Bytes a film of `pixels` and its encoded copy take at most (f32 RGB each): what a render
    /// or a merge asks of the allocator before it starts.
    pub fn bytes_for(pixels: u64) -> u64 {
        pixels.saturating_mul(2 * 12)
    }

    pub fn new(width: u32, height: u32) -> Film {
        Film {
            width,
            height,
            pixels: vec![[0.0; 3]; width as usize * height as usize],
        }
    }

    pub fn get(&self, x: u32, y: u32) -> [f32; 3] {
        self.pixels[(y * self.width + x) as usize]
    }

    /// Every pixel times `exposure` (in f32, as both paths' films are); 1 changes no bit.
    pub fn expose(&mut self, exposure: f64) {
        if exposure != 1.0 {
            let k = exposure as f32;
            for p in &mut self.pixels {
                *p = p.map(|c| c * k);
            }
        }
    }

    /// Pixels with a NaN or infinite channel: the kernel must never make any.
    pub fn non_finite_count(&self) -> usize {
        self.pixels.iter().filter(|p| !is_finite(p)).count()
    }

    /// The index of the first pixel that is not finite, if any.
    pub fn first_non_finite(&self) -> Option<usize> {
        self.pixels.iter().position(|p| !is_finite(p))
    }

    pub fn to_srgb8(&self) -> Vec<u8> {
        self.pixels.iter().flatten().map(|&c| srgb8(c)).collect()
    }

    /// Writes by extension, through a temporary file renamed into place, so that a failure never
    /// leaves a partial image behind.
    pub fn write(&self, path: &Path) -> Result<()> {
        self.write_framed(path, &Framing::whole(self))
    }

    /// Writes the film as the `crop` of a frame: a PNG holds the film as it is; an EXR's display
    /// window is the frame, its data window the crop, and its `traco` attribute says what
    /// rendered it.
    pub fn write_framed(&self, path: &Path, framing: &Framing) -> Result<()> {
        let format = OutputFormat::of(path)?;
        crate::outputs::write_whole(path, |out| {
            match format {
                OutputFormat::Png => {
                    let img = image::RgbImage::from_raw(self.width, self.height, self.to_srgb8())
                        .expect("buffer size");
                    img.write_to(out, image::ImageFormat::Png)?;
                }
                // EXR needs a seekable writer: the BufWriter over a file is one.
                OutputFormat::Exr => self.write_exr(out, framing)?,
            }
            Ok(())
        })
    }

    fn write_exr(&self, out: &mut (impl Write + std::io::Seek), framing: &Framing) -> Result<()> {
        use exr::prelude::*;
        let crop = framing.crop;
        let mut attributes = LayerAttributes {
            layer_position: Vec2(crop.x0 as i32, crop.y0 as i32),
            ..Default::default()
        };
        if let Some(text) = &framing.provenance {
            attributes.other.insert(
                Text::from(PROVENANCE_ATTRIBUTE),
                AttributeValue::Text(Text::from(text.as_str())),
            );
        }
        let width = self.width as usize;
        let layer = Layer::new(
            (width, self.height as usize),
            attributes,
            Encoding::FAST_LOSSLESS,
            SpecificChannels::rgb(|p: Vec2<usize>| {
                let [r, g, b] = self.pixels[p.y() * width + p.x()];
                (r, g, b)
            }),
        );
        let mut image = Image::from_layer(layer);
        image.attributes.display_window =
            IntegerBounds::new((0, 0), (framing.frame.0 as usize, framing.frame.1 as usize));
        // One thread: the blocks in order, so the same film always gives the same bytes.
        image
            .write()
            .non_parallel()
            .to_buffered(out)
            .map_err(|e| anyhow::anyhow!("{e}"))
    }

    /// Reads a PNG or JPEG (sRGB, decoded to linear) or EXR (linear) image, told by its contents.
    pub fn read(path: &Path) -> Result<Film> {
        let bytes = crate::files::read_file(path)
            .with_context(|| format!("cannot read {}", path.display()))?;
        // What `render` writes is read back, whatever its size.
        let image = crate::images::decode(&bytes, crate::scene::MAX_IMAGE_SIDE, "pixels")
            .map_err(|e| anyhow::anyhow!("cannot read {}: {e}", path.display()))?;
        Ok(Film {
            width: image.width,
            height: image.height,
            pixels: image.pixels,
        })
    }
}

/// The EXR header attribute that holds a film's provenance (`Framing::provenance`).
pub const PROVENANCE_ATTRIBUTE: &str = "traco";

/// Where a film lies in its frame, and what rendered it.
#[derive(Debug, Clone, PartialEq)]
pub struct Framing {
    /// The frame's width and height.
    pub frame: (u32, u32),
    /// The film's pixels in the frame.
    pub crop: Crop,
    /// Lines of `key: value`, written into EXR headers.
    pub provenance: Option<String>,
}

impl Framing {
    /// The film as a whole frame, of unstated origin.
    pub fn whole(film: &Film) -> Framing {
        Framing {
            frame: (film.width, film.height),
            crop: Crop::whole(film.width, film.height),
            provenance: None,
        }
    }
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum OutputFormat {
    Png,
    Exr,
}

impl OutputFormat {
    /// Chosen by extension; an unknown one is an error before anything renders.
    pub fn of(path: &Path) -> Result<OutputFormat> {
        let name = path.file_name().map(|n| n.to_string_lossy());
        let hidden = name.as_deref().map(str::to_ascii_lowercase);
        match path
            .extension()
            .and_then(|e| e.to_str())
            .map(|e| e.to_ascii_lowercase())
            .as_deref()
        {
            Some("png") => Ok(OutputFormat::Png),
            Some("exr") => Ok(OutputFormat::Exr),
            // ".png" is a hidden file without an extension: most likely the name was left out.
            None if matches!(hidden.as_deref(), Some(".png" | ".exr")) => bail!(
                "{}: the name is only an extension: name the file, as in out{}",
                path.display(),
                name.unwrap_or_default()
            ),
            _ => bail!(
                "{}: unknown output format (use .png or .exr)",
                path.display()
            ),
        }
    }
}

/// The exact piecewise sRGB curve, on [0, 1]-clamped linear values.
pub fn linear_to_srgb(c: f32) -> f32 {
    let c = if c.is_nan() { 0.0 } else { c.clamp(0.0, 1.0) };
    if c <= 0.003_130_8 {
        12.92 * c
    } else {
        1.055 * c.powf(1.0 / 2.4) - 0.055
    }
}

/// 8-bit sRGB, rounded to nearest.
pub fn srgb8(c: f32) -> u8 {
    (linear_to_srgb(c) * 255.0 + 0.5) as u8
}

fn is_finite(p: &[f32; 3]) -> bool {
    p.iter().all(|c| c.is_finite())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn srgb_curve_end_points_and_knee() {
        assert_eq!(srgb8(0.0), 0);
        assert_eq!(srgb8(1.0), 255);
        assert_eq!(srgb8(2.0), 255);
        assert_eq!(srgb8(-1.0), 0);
        assert_eq!(srgb8(f32::NAN), 0);
        // 18 % grey is sRGB 118 (0.4613 × 255 = 117.6).
        assert_eq!(srgb8(0.18), 118);
        assert!((linear_to_srgb(0.003_130_8) - 0.040_45).abs() < 1e-6);
        for s in [0.01f32, 0.2, 0.5, 0.9] {
            assert!((linear_to_srgb(crate::images::srgb_to_linear(s)) - s).abs() < 1e-6);
        }
    }

    #[test]
    fn unknown_extension_is_an_error() {
        assert!(OutputFormat::of(Path::new("a.jpg")).is_err());
        assert!(OutputFormat::of(Path::new("a")).is_err());
        assert_eq!(
            OutputFormat::of(Path::new("a.EXR")).unwrap(),
            OutputFormat::Exr
        );
    }

    #[test]
    fn png_and_exr_round_trip() {
        let dir = std::env::temp_dir().join(format!("traco-film-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let mut film = Film::new(3, 2);
        film.pixels[4] = [0.25, 0.5, 2.0];
        for ext in ["png", "exr"] {
            let path = dir.join(format!("t.{ext}"));
            film.write(&path).unwrap();
            let back = Film::read(&path).unwrap();
            assert_eq!((back.width, back.height), (3, 2));
            let p = back.get(1, 1);
            if ext == "exr" {
                assert_eq!(p, [0.25, 0.5, 2.0]);
            } else {
                assert_eq!(srgb8(p[0]), srgb8(0.25));
                assert_eq!(p[2], 1.0);
            }
        }
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
