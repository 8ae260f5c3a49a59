//! traco: a Whitted-style ray tracer with a WGSL compute kernel on wgpu and an f64 CPU reference.
//!
//! Data flow: scene file → [`scene`] (the validated model) → [`cpu`] tracer or [`gpu`] packer +
//! kernel (`shaders/`) → [`film::Film`] → PNG/EXR.
//!
//! ```
//! let scene = traco::load_str(
//!     "[render]\nwidth = 32\nheight = 24\n\
//!      [camera]\nposition = [0.0, 0.0, 5.0]\nlook_at = [0.0, 0.0, 0.0]\n\
//!      [[lights]]\nposition = [2.0, 2.0, 5.0]\n\
//!      [[objects]]\ntype = \"sphere\"\ncenter = [0.0, 0.0, 0.0]\nradius = 1.0\n",
//!     std::path::Path::new("inline.toml"),
//!     std::path::Path::new("."),
//! )?;
//! let options = traco::RenderOptions { threads: Some(1), ..Default::default() };
//! let out = traco::render(&scene, traco::Backend::Cpu, &options, &|_pixel_samples| {})?;
//! assert_eq!((out.film.width, out.film.height), (32, 24));
//! // The centre pixel sees the lit sphere, a corner the black background.
//! assert!(out.film.get(16, 12)[0] > 0.0 && out.film.get(0, 0) == [0.0; 3]);
//! let same = traco::compare(&out.film, &out.film);
//! assert!(same.check(traco::Tolerance::CROSS_PRECISION).is_ok());
//! # Ok::<(), anyhow::Error>(())
//! ```

pub mod backend;
pub mod bvh;
pub mod compare;
pub mod cpu;
pub mod files;
pub mod film;
pub mod flags;
pub mod geometry;
pub mod gpu;
pub mod images;
pub mod measure;
pub mod merge;
pub mod options;
pub mod outputs;
pub mod piece;
pub mod rng;
pub mod scene;

pub use backend::{render, render_cpu};
pub use compare::{compare, Comparison, Tolerance};
pub use film::Film;
pub use options::{Backend, RenderOptions, RenderOutput};
pub use scene::{load_file, load_str, Scene, SceneError};
