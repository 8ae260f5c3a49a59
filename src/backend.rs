//! One entry point for every backend: choose, render, time.

use crate::options::{Backend, Progress, RenderOptions, RenderOutput};
use crate::scene::Scene;
use anyhow::Result;
use std::time::Instant;

/// Renders on the CPU path.
pub fn render_cpu(
    scene: &Scene,
    options: &RenderOptions,
    progress: Progress,
) -> Result<RenderOutput> {
    let start = Instant::now();
    let crop = options.checked_crop(scene)?;
    let mut builder = rayon::ThreadPoolBuilder::new();
    if let Some(n) = options.threads {
        builder = builder.num_threads(n);
    }
    let pool = builder.build()?;
    let threads = pool.current_num_threads();
    let first = std::sync::OnceLock::new();
    let report = |n: crate::options::Done| {
        first.get_or_init(|| start.elapsed());
        progress(n)
    };
    let (mut film, counts) = pool.install(|| crate::cpu::render(scene, &crop, &report));
    film.expose(scene.render.exposure);
    Ok(RenderOutput {
        film,
        crop,
        counts,
        device: format!(
            "cpu ({threads} thread{})",
            if threads == 1 { "" } else { "s" }
        ),
        renderer: "cpu".into(),
        ray_queries: false,
        elapsed: start.elapsed(),
        first_pixel: first.get().copied().unwrap_or_default(),
        near_loop_limit: 0,
        rerendered_batches: 0,
    })
}

/// From this many pixel samples (width × height × samples of the whole frame) `auto` takes Mesa 25's lavapipe over
/// the CPU path when there is no hardware GPU. Measured on 2 cores (docs/BENCHMARKS.md, "Which
/// backend `auto` takes"): warm, lavapipe 25 renders every shipped scene 1.2–2.4× faster than the
/// CPU path, but a process pays 1–3.4 s to compile its kernel where Mesa's shader cache is cold
/// and 0.1–0.5 s where it is warm; from the showcase's 8.3 M pixel samples lavapipe wins or ties
/// either way, below 1.7 M the CPU path wins or ties with a cold cache.
pub const AUTO_LAVAPIPE_PIXEL_SAMPLES: u64 = 4_000_000;

/// Renders with the chosen backend. `auto` takes a hardware GPU when there is one; without one,
/// lavapipe from Mesa 25 on for renders of `AUTO_LAVAPIPE_PIXEL_SAMPLES` or more, and otherwise
/// the CPU path; and any adapter where only the GPU path can do what was asked (`gpu_asked`).
/// It says on stderr which one it took (`render_noting` says it elsewhere).
pub fn render(
    scene: &Scene,
    backend: Backend,
    options: &RenderOptions,
    progress: Progress,
) -> Result<RenderOutput> {
    render_noting(scene, backend, options, progress, &|n| {
        // A log that went away must not cost the render.
        use std::io::Write;
        let _ = writeln!(std::io::stderr().lock(), "notice: {n}");
    })
}

/// `render`, telling `notice` which backend `auto` took, and why, before it renders.
pub fn render_noting(
    scene: &Scene,
    backend: Backend,
    options: &RenderOptions,
    progress: Progress,
    notice: &dyn Fn(&str),
) -> Result<RenderOutput> {
    match backend {
        Backend::Cpu => render_cpu(scene, options, progress),
        Backend::Gpu => crate::gpu::render(scene, options, progress),
        Backend::Auto => {
            // The choice (probing the adapters, a GPU attempt that fell back) is part of the
            // render's time, as opening the device is of `--backend gpu`'s: one clock with the
            // progress lines'.
            let start = Instant::now();
            let mut out = render_auto(scene, options, progress, notice)?;
            let total = start.elapsed();
            out.first_pixel += total.saturating_sub(out.elapsed);
            out.elapsed = total;
            Ok(out)
        }
    }
}

/// `render_noting` for `auto`: the choice, then the render.
fn render_auto(
    scene: &Scene,
    options: &RenderOptions,
    progress: Progress,
    notice: &dyn Fn(&str),
) -> Result<RenderOutput> {
    match crate::gpu::device::select_adapter(options.adapter.as_deref()) {
        Ok(info) => {
            let adapter = AdapterKind {
                name: &info.name,
                cpu_based: info.device_type == wgpu::DeviceType::Cpu,
                recent_lavapipe: crate::gpu::adapter::is_recent_lavapipe(&info),
                asked: gpu_asked(scene, options),
            };
            match auto_choice(&adapter, pixel_samples(scene)) {
                Choice::Gpu(why) => {
                    let on_gpu = || {
                        notice(&format!("rendering on the GPU ({}){why}", info.name));
                    };
                    let out = crate::gpu::render_planned(scene, options, progress, &on_gpu);
                    // A scene beyond the GPU path (a value past f32's range) is the CPU
                    // path's, unless the user chose the adapter or its ray queries. The
                    // scene decides it, so every piece of a frame decides alike.
                    match out
                        .as_ref()
                        .err()
                        .and_then(|e| beyond_f32(scene, options, e))
                    {
                        Some(why) => {
                            notice(&format!(
                                "the GPU path cannot render this scene ({why}); rendering on the CPU path"
                            ));
                            render_cpu(scene, options, progress)
                        }
                        None => out,
                    }
                }
                Choice::Cpu(why) => {
                    notice(&format!("{why}; rendering on the CPU path"));
                    render_cpu(scene, options, progress)
                }
            }
        }
        // An adapter the user named is not traded for the CPU path.
        Err(e) if options.adapter.is_some() => Err(e),
        Err(e) => {
            notice(&format!("no GPU ({e}); rendering on the CPU path"));
            render_cpu(scene, options, progress)
        }
    }
}

/// Why `auto` may take the CPU path after the GPU path refused `scene`: a scene beyond its f32
/// (not an adapter's limits, which a piece's size and the node decide), where neither the
/// adapter nor hardware traversal was asked for.
fn beyond_f32<'e>(scene: &Scene, options: &RenderOptions, e: &'e anyhow::Error) -> Option<&'e str> {
    let chosen =
        options.adapter.is_some() || scene.render.traversal == crate::scene::Traversal::Hardware;
    e.downcast_ref::<crate::gpu::binding::BeyondAdapter>()
        .filter(|b| b.beyond_f32 && !chosen)
        .map(|b| b.message.as_str())
}

/// What the GPU path alone was asked for, which `auto` then takes on any adapter: an adapter by
/// name, a traversal (the command line's or the scene's), or the generic kernel. On the CPU
/// path they would be ignored unseen (`--backend cpu` refuses the flags).
fn gpu_asked(scene: &Scene, options: &RenderOptions) -> Option<String> {
    use crate::scene::Traversal;
    if let Some(name) = &options.adapter {
        return Some(format!("--adapter {name}"));
    }
    match scene.render.traversal {
        Traversal::Auto if options.specialize => None,
        Traversal::Auto => Some("--no-specialize".into()),
        t => Some(format!("traversal \"{}\"", t.name())),
    }
}

/// The whole frame's, even for a piece: every piece of a frame must choose the same renderer,
/// or their bits (and `traco merge`) would not agree.
fn pixel_samples(scene: &Scene) -> u64 {
    let r = &scene.render;
    r.width as u64 * r.height as u64 * r.samples as u64
}

/// What `auto` takes, and the words that say why.
#[derive(Debug, PartialEq)]
enum Choice {
    Gpu(String),
    Cpu(String),
}

/// What `auto` needs to know of the best adapter.
struct AdapterKind<'a> {
    name: &'a str,
    cpu_based: bool,
    /// lavapipe from Mesa 25 on.
    recent_lavapipe: bool,
    /// What the GPU path alone was asked for (`gpu_asked`): the user chose it.
    asked: Option<String>,
}

fn auto_choice(adapter: &AdapterKind, pixel_samples: u64) -> Choice {
    if !adapter.cpu_based {
        return Choice::Gpu(String::new());
    }
    if let Some(asked) = &adapter.asked {
        return Choice::Gpu(format!(
            ", which runs on the CPU, as {asked} asks for the GPU path"
        ));
    }
    let recent_lavapipe = adapter.recent_lavapipe;
    if recent_lavapipe && pixel_samples >= AUTO_LAVAPIPE_PIXEL_SAMPLES {
        return Choice::Gpu(format!(
            ", which runs on the CPU but was measured to win or tie against the CPU path on the \
             shipped scenes from {} M pixel samples",
            AUTO_LAVAPIPE_PIXEL_SAMPLES / 1_000_000
        ));
    }
    Choice::Cpu(format!(
        "no hardware GPU (only {}, which runs on the CPU{})",
        adapter.name,
        if recent_lavapipe {
            format!(
                " and pays only from {} M pixel samples",
                AUTO_LAVAPIPE_PIXEL_SAMPLES / 1_000_000
            )
        } else {
            String::new()
        }
    ))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// An adapter, a traversal or the generic kernel asked for is the GPU path's, and nothing
    /// else is.
    #[test]
    fn the_gpu_paths_own_options_are_what_it_was_asked_for() {
        let path = std::path::Path::new("x.toml");
        let scene = crate::scene::load_str(
            "[camera]\nposition = [0.0, 0.0, 5.0]\nlook_at = [0.0, 0.0, 0.0]\n",
            path,
            std::path::Path::new("."),
        )
        .unwrap();
        let options = RenderOptions::default();
        assert_eq!(gpu_asked(&scene, &options), None);
        let named = RenderOptions {
            adapter: Some("llvmpipe".into()),
            ..RenderOptions::default()
        };
        assert_eq!(
            gpu_asked(&scene, &named).as_deref(),
            Some("--adapter llvmpipe")
        );
        let generic = RenderOptions {
            specialize: false,
            ..RenderOptions::default()
        };
        assert_eq!(
            gpu_asked(&scene, &generic).as_deref(),
            Some("--no-specialize")
        );
        let mut hardware = scene.clone();
        hardware.render.traversal = crate::scene::Traversal::Hardware;
        assert_eq!(
            gpu_asked(&hardware, &options).as_deref(),
            Some("traversal \"hardware\"")
        );
    }

    #[test]
    fn auto_takes_hardware_then_recent_lavapipe_for_large_renders_then_the_cpu() {
        let adapter = |cpu_based, recent_lavapipe, asked: bool| AdapterKind {
            name: "x",
            cpu_based,
            recent_lavapipe,
            asked: asked.then(|| "--adapter x".into()),
        };
        let big = AUTO_LAVAPIPE_PIXEL_SAMPLES;
        let is_gpu = |a: &AdapterKind, n| matches!(auto_choice(a, n), Choice::Gpu(_));
        assert!(is_gpu(&adapter(false, false, false), 1));
        assert!(
            is_gpu(&adapter(true, false, true), 1),
            "the GPU path's own options are the user's choice"
        );
        assert!(is_gpu(&adapter(true, true, false), big));
        assert!(!is_gpu(&adapter(true, true, false), big - 1));
        assert!(
            !is_gpu(&adapter(true, false, false), 100 * big),
            "old lavapipe"
        );
    }
}
