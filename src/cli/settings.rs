//! The scene's settings a command line changes, for `render` and for `check`, which checks
//! them as a render would: the same flags, rules and warnings.

use super::Failure;
use std::path::Path;
use traco::flags::{number_in, whole};
use traco::scene::{
    self, RenderSettings, EXPOSURE, FRACTION, MAX_IMAGE_SIDE, MAX_RAY_DEPTH, MAX_SAMPLES,
};

// Numbers take a sign (`--seed -1`): a negative value is then refused as a value, with the
// rule it breaks, not as an unknown flag.
#[derive(clap::Args)]
pub struct SettingArgs {
    /// Image width in pixels, 1..=16384 (default: the scene's).
    #[arg(long, allow_negative_numbers = true, value_parser = whole::<u32>(1, MAX_IMAGE_SIDE))]
    pub width: Option<u32>,
    /// Image height in pixels, 1..=16384 (default: the scene's).
    #[arg(long, allow_negative_numbers = true, value_parser = whole::<u32>(1, MAX_IMAGE_SIDE))]
    pub height: Option<u32>,
    /// Samples per pixel, 1..=65536 (default: the scene's).
    #[arg(long, allow_negative_numbers = true, value_parser = whole::<u32>(1, MAX_SAMPLES))]
    pub samples: Option<u32>,
    /// uniform, stratified, grid or adaptive.
    #[arg(long)]
    pub sampler: Option<traco::scene::SamplerKind>,
    /// The adaptive sampler's threshold, in 0..=1: how far apart (sRGB-encoded) samples or
    /// neighbouring pixels may be before a pixel gets more samples.
    #[arg(long, allow_negative_numbers = true, value_parser = number_in(FRACTION))]
    pub adaptive_threshold: Option<f64>,
    /// Reflection and refraction bounces a ray may take, 0..=64 (0: direct light only).
    #[arg(long, allow_negative_numbers = true, value_parser = whole::<u32>(0, MAX_RAY_DEPTH))]
    pub max_depth: Option<u32>,
    /// Seed of the samplers' hashed positions, 0..=4294967295; the same seed gives the same
    /// image.
    #[arg(long, allow_negative_numbers = true, value_parser = whole::<u32>(0, u32::MAX))]
    pub seed: Option<u32>,
    /// Secondary rays lighter than this, in 0..=1, are not traced (0: trace every ray to max
    /// depth).
    #[arg(long, allow_negative_numbers = true, value_parser = number_in(FRACTION))]
    pub min_weight: Option<f64>,
    /// A linear factor on every pixel, from 1e-18 to 1e18 (for photometric lights, as glTF
    /// files have).
    #[arg(long, allow_negative_numbers = true, value_parser = number_in(EXPOSURE))]
    pub exposure: Option<f64>,
}

impl SettingArgs {
    /// The settings given, over the scene's.
    pub fn apply(&self, r: &mut RenderSettings) {
        r.width = self.width.unwrap_or(r.width);
        r.height = self.height.unwrap_or(r.height);
        r.samples = self.samples.unwrap_or(r.samples);
        r.max_depth = self.max_depth.unwrap_or(r.max_depth);
        r.seed = self.seed.unwrap_or(r.seed);
        r.min_weight = self.min_weight.unwrap_or(r.min_weight);
        r.exposure = self.exposure.unwrap_or(r.exposure);
        r.sampler = self.sampler.unwrap_or(r.sampler);
        r.adaptive_threshold = self.adaptive_threshold.unwrap_or(r.adaptive_threshold);
    }

    /// The settings given, over the scene's, refused as the scene's own rules refuse them.
    pub fn apply_checked(&self, scene: &Path, r: &mut RenderSettings) -> Result<(), Failure> {
        self.apply(r);
        scene::check_settings(r).map_err(|e| Failure::of_command_line(scene, e))
    }

    /// The settings given that change nothing under `r`'s sampler: accepted, so that a farm's
    /// pieces may share one command line, but said.
    pub fn ignored(&self, r: &RenderSettings) -> Vec<String> {
        let mut said = Vec::new();
        if self.adaptive_threshold.is_some() && r.sampler != scene::SamplerKind::Adaptive {
            said.push(format!(
                "--adaptive-threshold: the {} sampler takes no threshold; it is ignored",
                r.sampler.name()
            ));
        }
        if self.seed.is_some() && r.sampler == scene::SamplerKind::Grid {
            said.push(
                "--seed: the grid sampler draws no positions, so no seed changes its image; it \
                 is ignored"
                    .to_string(),
            );
        }
        said
    }
}
