//! `traco check`: validate a scene and summarise it.

use super::progress::{self, Mode};
use super::settings::SettingArgs;
use super::{counted, Failure};
use std::path::Path;
use traco::scene::{self, ShapeKind};

pub fn run(path: &Path, settings: &SettingArgs) -> Result<(), Failure> {
    // Before the scene is built, as `render` checks them.
    if let Some(mut early) = scene::settings_file(path) {
        settings.apply_checked(path, &mut early)?;
    }
    let mut scene = scene::load_file(path).map_err(|e| Failure::Input(e.to_string()))?;
    settings.apply_checked(path, &mut scene.render)?;
    progress::say_loaded(Mode::Plain, path, &scene);
    for w in settings.ignored(&scene.render) {
        progress::say(Mode::Plain, "warning", &w);
    }
    let probed = probe(&scene, None);
    let worst = scene::WorstCase::of(&scene);
    super::print_out(&summary(&scene, &worst, &probed));
    // Bounded by the flags where the depth or the weight came from them.
    let remedy = match settings.max_depth.is_some() || settings.min_weight.is_some() {
        true => scene::Remedy::Flags,
        false => scene::Remedy::SceneKeys,
    };
    if let Some(w) = unbounded_work(&scene, worst, None, Some(probed), remedy) {
        progress::say(Mode::Plain, "warning", &w);
    }
    Ok(())
}

/// The scene's contents and features, and what its render costs (`worst`: the scene's
/// `WorstCase`; `probed`: `probe`'s).
pub fn summary(scene: &scene::Scene, worst: &scene::WorstCase, probed: &scene::Probed) -> String {
    let count = |k: ShapeKind| {
        scene
            .instances
            .iter()
            .filter(|i| i.shape.kind() == k)
            .count()
    };
    let kinds: Vec<String> = ShapeKind::ALL
        .iter()
        .map(|&k| of_kind(count(k) as u64, k))
        .collect();
    let r = &scene.render;
    [
        format!("{}: ok", scene.source.display()),
        format!(
            "  image      {}x{}, {} ({}), max depth {}, min weight {:?}, seed {}{}{}",
            r.width,
            r.height,
            counted(r.samples as u64, "sample"),
            r.sampler.name(),
            r.max_depth,
            // Shortest form: 1e-300, not three hundred decimals.
            r.min_weight,
            r.seed,
            if r.shadows { "" } else { ", no shadows" },
            if r.exposure == 1.0 {
                String::new()
            } else {
                // Small values in exponent form: 1e-18, not eighteen decimals.
                format!(", exposure {:?}", r.exposure)
            }
        ),
        format!(
            "  objects    {}: {}; {}",
            counted(scene.instances.len() as u64, "instance"),
            kinds.join(", "),
            if scene.uses_tlas() {
                format!("top-level BVH of {} nodes", scene.tlas().len())
            } else if !r.bvh {
                "BVHs off".to_string()
            } else {
                "no top-level BVH".to_string()
            }
        ),
        format!(
            "  meshes     {} ({} triangles stored, {} instanced)",
            scene.meshes.len(),
            scene.triangle_count(),
            scene
                .instances
                .iter()
                .map(|i| match i.shape {
                    scene::Shape::Mesh { mesh } => scene.meshes[mesh as usize].triangles().len(),
                    _ => 0,
                })
                .sum::<usize>()
        ),
        format!("  lights     {}", scene.lights.len()),
        format!("  materials  {}", scene.materials.len()),
        format!(
            "  textures   {} ({}, {})",
            scene.textures.len(),
            counted(scene.images.len() as u64, "image"),
            counted(
                scene.images.iter().map(|i| i.texels.len() as u64).sum(),
                "texel"
            )
        ),
        format!("  features   {}", scene.features()),
        format!(
            "  work       at most {} rays per sample, {} in all; {}",
            scene::shown_amount(worst.rays_per_sample),
            scene::shown_amount(worst.rays),
            probe_line(probed)
        ),
    ]
    .join("\n")
}

/// What a probe found, in words.
fn probe_line(p: &scene::Probed) -> String {
    let mean = p.rays as f64 / p.finished.max(1) as f64;
    let left = p.pixels - p.traced();
    if p.capped == 0 && left == 0 {
        return format!(
            "a probe of {} pixels traced {mean:.1} rays per sample",
            p.pixels
        );
    }
    // Each of the probe's pixels is one of three: traced whole, past the cap, or left when
    // the probe's budget ran out.
    let mut line = format!(
        "a probe of {} pixels traced {} whole",
        p.pixels,
        counted(p.finished, "tree")
    );
    if p.finished > 0 {
        line += &format!(", {mean:.1} rays per sample");
    }
    if p.capped > 0 {
        line += &format!("; {} passed {} rays", p.capped, p.tree_cap);
    }
    if left > 0 {
        let were = if left == 1 { "was" } else { "were" };
        line += &format!("; {left} {were} left when its budget of rays ran out");
    }
    line
}

/// `cpu::cost::probe` of the render's trees, on `threads` (default: every core).
fn probe(scene: &scene::Scene, threads: Option<usize>) -> scene::Probed {
    use traco::cpu::cost::{PROBE_BUDGET, PROBE_TREE_CAP};
    let run = || traco::cpu::cost::probe(scene, PROBE_BUDGET, PROBE_TREE_CAP);
    match threads.and_then(|n| rayon::ThreadPoolBuilder::new().num_threads(n).build().ok()) {
        Some(pool) => pool.install(run),
        None => run(),
    }
}

/// What `check` and `render` warn of before any work when a render on `threads` (default:
/// every core) cannot finish in reasonable time: by `worst`, the worst case of its features
/// for its pixels (the frame's, or a piece's), unless a probe of its trees (`known`, or one
/// made here) says the render does not come near it.
pub fn unbounded_work(
    scene: &scene::Scene,
    worst: scene::WorstCase,
    threads: Option<usize>,
    known: Option<scene::Probed>,
    remedy: scene::Remedy,
) -> Option<String> {
    let cores =
        threads.unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get()));
    // The probe only where the worst case alone would warn: elsewhere it could not matter.
    if !worst.is_long(cores) {
        return None;
    }
    worst
        .warning(
            cores,
            Some(&known.unwrap_or_else(|| probe(scene, threads))),
            remedy,
        )
        .map(|w| format!("{}: {w}", scene.source.display()))
}

/// "1 box", "2 boxes", "3 spheres": a count of shapes of one kind, in words.
fn of_kind(n: u64, kind: ShapeKind) -> String {
    match kind {
        ShapeKind::Box | ShapeKind::Mesh if n != 1 => format!("{n} {}es", kind.name()),
        _ => counted(n, kind.name()),
    }
}

#[cfg(test)]
mod tests {
    use super::{of_kind, probe_line};
    use traco::scene::{Probed, ShapeKind};

    #[test]
    fn shapes_are_counted_in_words() {
        let said = [
            of_kind(1, ShapeKind::Box),
            of_kind(2, ShapeKind::Box),
            of_kind(3, ShapeKind::Mesh),
            of_kind(0, ShapeKind::Sphere),
            of_kind(1, ShapeKind::Plane),
        ];
        assert_eq!(
            said,
            ["1 box", "2 boxes", "3 meshes", "0 spheres", "1 plane"]
        );
    }

    #[test]
    fn a_probe_line_accounts_for_every_pixel() {
        let p = |finished, rays, capped| Probed {
            pixels: 1024,
            tree_cap: 16384,
            finished,
            rays,
            capped,
        };
        assert_eq!(
            probe_line(&p(1024, 5120, 0)),
            "a probe of 1024 pixels traced 5.0 rays per sample"
        );
        assert_eq!(
            probe_line(&p(1000, 5000, 24)),
            "a probe of 1024 pixels traced 1000 trees whole, 5.0 rays per sample; 24 passed 16384 rays"
        );
        // Past the cap and left by the budget: the three counts make the pixels.
        assert_eq!(
            probe_line(&p(0, 0, 128)),
            "a probe of 1024 pixels traced 0 trees whole; 128 passed 16384 rays; 896 were left when its budget of rays ran out"
        );
    }
}
