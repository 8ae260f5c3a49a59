//! What a render is asked to do and what it gives back, below both backends.

use crate::film::Film;
use crate::geometry::Crop;
use crate::geometry::RayCounts;
use std::time::Duration;

/// Which renderer traces the image.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Backend {
    /// The f64 CPU reference renderer.
    Cpu,
    /// The WGSL kernel on a GPU adapter.
    Gpu,
    /// A hardware GPU when one exists, else the CPU path.
    Auto,
}

impl Backend {
    pub const ALL: [Backend; 3] = [Backend::Cpu, Backend::Gpu, Backend::Auto];

    pub fn name(self) -> &'static str {
        ["cpu", "gpu", "auto"][self as usize]
    }
}

/// For command lines: an unknown name is answered with the list of known ones.
impl std::str::FromStr for Backend {
    type Err = String;

    fn from_str(name: &str) -> Result<Backend, String> {
        crate::flags::choice("backend", &Backend::ALL, Backend::name, name)
    }
}

#[derive(Debug, Clone)]
pub struct RenderOptions {
    /// Worker threads of the CPU path (default: one per core).
    pub threads: Option<usize>,
    /// Substring of the adapter name to use on the GPU path.
    pub adapter: Option<String>,
    /// Compile a GPU kernel holding only the code paths the scene uses (else the generic one).
    pub specialize: bool,
    /// The most bytes of one part of the GPU's vertex and triangle arrays, which are bound in
    /// parts when larger (default and ceiling: the adapter's storage binding limit; lower it to
    /// test the split).
    pub part_limit: Option<u64>,
    /// Sum the GPU's ray counts over subgroups where the adapter can (off: one atomic per
    /// invocation, as on adapters without subgroup operations).
    pub subgroups: bool,
    /// Render only these pixels of the full image (None: all of them); each keeps its bits.
    pub crop: Option<Crop>,
}

impl RenderOptions {
    /// The crop asked for, or the whole image; one outside the image is an error.
    pub fn checked_crop(&self, scene: &crate::scene::Scene) -> anyhow::Result<Crop> {
        let (w, h) = (scene.render.width, scene.render.height);
        let crop = self.crop.unwrap_or(Crop::whole(w, h));
        if !crop.fits(w, h) {
            anyhow::bail!("crop {crop} is empty or outside the {w}x{h} image");
        }
        Ok(crop)
    }
}

impl Default for RenderOptions {
    fn default() -> Self {
        RenderOptions {
            threads: None,
            adapter: None,
            specialize: true,
            part_limit: None,
            subgroups: true,
            crop: None,
        }
    }
}

/// Told each piece of work as it is finished; a render's pieces add up to its crop × samples.
pub type Progress<'a> = &'a (dyn Fn(Done) + Sync);

/// `samples` more samples of every pixel of `region` (full-image coordinates) are done.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Done {
    pub region: Crop,
    pub samples: u32,
}

impl Done {
    /// Row `y` of `crop`.
    pub fn row(crop: &Crop, y: u32, samples: u32) -> Done {
        Done {
            region: Crop {
                y0: y,
                y1: y + 1,
                ..*crop
            },
            samples,
        }
    }

    pub fn pixel_samples(&self) -> u64 {
        self.region.pixels() * self.samples as u64
    }
}

pub struct RenderOutput {
    /// The pixels of `crop`.
    pub film: Film,
    /// Where the film lies in the full image (the whole image unless a crop was asked for).
    pub crop: Crop,
    pub counts: RayCounts,
    /// Which backend and device rendered, for the summary line.
    pub device: String,
    /// What the pixels' bits depend on: `cpu`, or the GPU adapter with its driver. Pieces of a
    /// frame are merged only when theirs agree.
    pub renderer: String,
    /// Whether meshes were traced by the adapter's ray queries (`--traversal auto` may take
    /// them or not, by the host: `gpu::plan::hardware_traversal`); false on the CPU path.
    pub ray_queries: bool,
    pub elapsed: Duration,
    /// Until the first rows (CPU) or the first tile (GPU) were done: on the GPU this includes
    /// opening the device and the driver's shader compile.
    pub first_pixel: Duration,
    /// GPU invocations (each a pixel's batch of samples) that ran close to lavapipe's
    /// per-invocation loop limit, where its driver may have cut them short (always 0 elsewhere).
    pub near_loop_limit: u64,
    /// Sample batches that lost camera rays to lavapipe's loop limit and were rendered again
    /// with smaller ones (time lost, not quality: 0 when the batches were sized right). The
    /// adaptive sampler's refining passes, a sample per invocation, are never rendered again.
    pub rerendered_batches: u64,
}
