//! How much work a render can be, worst case, from the scene's features alone: so that a render
//! that cannot finish in reasonable time is said to be one before it starts.

use super::{features::worn, Scene};

/// The rays one camera ray can become, worst case, and the render's total.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WorstCase {
    /// Surface hits a camera ray's tree can hold: every reflected and transmitted ray down to
    /// the depth that can matter, pruned by `min_weight`, as if every surface were the scene's
    /// most branching material.
    pub hits_per_sample: f64,
    /// Camera, shadow and secondary rays per sample: each hit also sends a shadow ray to each
    /// light.
    pub rays_per_sample: f64,
    /// `rays_per_sample` × pixels × samples.
    pub rays: f64,
    /// Samples per pixel.
    pub samples: f64,
    /// The fewest samples a pixel may take: 1 under the adaptive sampler (its first pass), else
    /// `samples`.
    pub fewest_samples: f64,
}

/// How a warning's reader bounds the work: by the command's flags (`render`, and `check` given
/// `--max-depth` or `--min-weight`), or by the scene's keys.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Remedy {
    Flags,
    SceneKeys,
}

/// Rays per second that a warning's time estimate assumes: the CPU path's rate on the showcase
/// on one core of the development machine (docs/BENCHMARKS.md), times the cores here.
pub const RAYS_PER_SECOND_PER_CORE: f64 = 4e6;

/// A render whose worst case takes longer than this (at `RAYS_PER_SECOND_PER_CORE`) is warned of.
pub const WARN_SECONDS: f64 = 3600.0;

impl WorstCase {
    pub fn of(scene: &Scene) -> WorstCase {
        let r = &scene.render;
        let depth = scene.features().depth;
        let lights = if r.shadows { scene.lights.len() } else { 0 } as f64;
        // A tree grows with either weight, so only the pairs of weights that objects wear and
        // that no other worn pair matches or exceeds in both (one of equal pairs) need theirs:
        // one tree, of 66³ cells at depth 64, for a crowd of one glass, not one per instance.
        let mut weights: Vec<(f64, f64)> = scene
            .materials
            .iter()
            .zip(worn(scene.materials.len(), &scene.instances))
            .filter(|&(_, worn)| worn)
            .map(|(m, _)| (m.reflection, m.transmission))
            .collect();
        weights.sort_by(|a, b| b.0.total_cmp(&a.0).then(b.1.total_cmp(&a.1)));
        let mut most_kt = f64::NEG_INFINITY;
        weights.retain(|&(_, kt)| {
            let beyond = kt > most_kt;
            most_kt = most_kt.max(kt);
            beyond
        });
        let hits = weights
            .iter()
            .map(|&(kr, kt)| tree_hits(kr, kt, depth, r.min_weight))
            .fold(1.0, f64::max);
        let rays_per_sample = hits * (1.0 + lights);
        WorstCase {
            hits_per_sample: hits,
            rays_per_sample,
            rays: rays_per_sample * r.width as f64 * r.height as f64 * r.samples as f64,
            samples: r.samples as f64,
            fewest_samples: match r.sampler {
                crate::scene::SamplerKind::Adaptive => 1.0,
                _ => r.samples as f64,
            },
        }
    }

    /// The same worst case for a render of `pixels` (a piece of the frame).
    pub fn for_pixels(self, pixels: u64) -> WorstCase {
        WorstCase {
            rays: self.rays_per_sample * pixels as f64 * self.samples,
            ..self
        }
    }

    /// Seconds the worst case takes at `RAYS_PER_SECOND_PER_CORE` on `cores`.
    pub fn seconds(&self, cores: usize) -> f64 {
        self.rays / (RAYS_PER_SECOND_PER_CORE * cores.max(1) as f64)
    }

    /// Whether the worst case takes longer than `WARN_SECONDS` on `cores`: only then is a
    /// warning, and a probe to decide it, worth making.
    pub fn is_long(&self, cores: usize) -> bool {
        self.seconds(cores) > WARN_SECONDS
    }

    /// The pixel samples the worst case is for.
    fn pixel_samples(&self) -> f64 {
        self.rays / self.rays_per_sample
    }

    /// A warning when the worst case takes longer than `WARN_SECONDS` on `cores`, unless a
    /// probe of the render's trees (`cpu::cost::probe`) says that the render itself does not:
    /// the worst case assumes every surface is the most branching material, which scenes seldom
    /// come near. The probe's trees count as traced, those beyond its cap at the worst case;
    /// counted just past the cap instead (and each pixel at its fewest samples), they give an
    /// estimate of the least, said beside it: the probe sees sample 0 of a grid of pixels, so
    /// neither end is a bound.
    pub fn warning(&self, cores: usize, probed: Option<&Probed>, remedy: Remedy) -> Option<String> {
        let rate = RAYS_PER_SECOND_PER_CORE * cores.max(1) as f64;
        let speed = format!("at {} M rays/s on {cores} core(s)", rate / 1e6);
        let at = |rays: f64| format!("{} {speed}", duration(rays / rate));
        if !self.is_long(cores) {
            return None;
        }
        // Without secondary rays only the pixels and samples make the work.
        let (cause, remedy) = if self.hits_per_sample > 1.0 {
            (
                "every reflection and refraction kept, a sample can become",
                match remedy {
                    Remedy::Flags => "a lower --max-depth or a higher --min-weight bounds it",
                    Remedy::SceneKeys => {
                        "a lower max_depth or a higher min_weight in [render] bounds it"
                    }
                },
            )
        } else {
            ("a sample is", "fewer pixels or samples bound it")
        };
        let worst = format!("{cause} {} rays", shown_amount(self.rays_per_sample));
        let start = "this render may not finish in reasonable time";
        let Some(p) = probed.filter(|p| p.traced() > 0) else {
            let all = format!("{} in all, {}", shown_amount(self.rays), at(self.rays));
            return Some(format!("{start}: {worst} ({all}); {remedy}"));
        };
        let per_sample =
            (p.rays as f64 + p.capped as f64 * self.rays_per_sample) / p.traced() as f64;
        let rays = per_sample * self.pixel_samples();
        if rays / rate <= WARN_SECONDS {
            return None;
        }
        Some(if p.capped == 0 {
            let all = format!("{} in all, {}", shown_amount(rays), at(rays));
            format!(
                "{start}: a probe of {} pixels traced {} rays per sample ({all}); fewer pixels \
                 or samples bound it",
                p.pixels,
                shown_amount(per_sample)
            )
        } else {
            // Those trees hold more than the cap and at most the worst case: the probe says
            // the render's work lies about between, and both ends are said.
            let least = (p.rays as f64 + p.capped as f64 * (p.tree_cap + 1) as f64)
                / p.traced() as f64
                * self.pixel_samples()
                * (self.fewest_samples / self.samples);
            format!(
                "{start}: in a probe of {} pixels {} ray trees passed {} rays, and {worst}; \
                 counting those just past the cap, about {} in all, and at that, up to {}: {} \
                 to {} {speed}; {remedy}",
                p.pixels,
                p.capped,
                p.tree_cap,
                shown_amount(least),
                shown_amount(rays),
                duration(least / rate),
                duration(rays / rate),
            )
        })
    }
}

/// A number of rays as a reader takes it: whole below a million (`126`, a mean `5.5`), beyond
/// in exponent form with three decimals (`1.161e8`).
pub fn shown_amount(v: f64) -> String {
    match v < 1e6 {
        true if v.fract() == 0.0 => format!("{v:.0}"),
        true => format!("{v:.1}"),
        false => format!("{v:.3e}"),
    }
}

/// What a probe of a render found: sample 0 of `pixels` pixels spread over the frame, of which
/// `finished` had their trees traced whole, with `rays` rays in all, and `capped` passed
/// `tree_cap` rays; the rest were left when their row's share of the budget ran out.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Probed {
    pub pixels: u64,
    pub tree_cap: u64,
    pub finished: u64,
    pub rays: u64,
    pub capped: u64,
}

impl Probed {
    /// The probed trees: finished or capped.
    pub fn traced(&self) -> u64 {
        self.finished + self.capped
    }
}

/// Hits in the ray tree of one camera ray, at most, when every hit reflects with weight `kr`
/// and transmits with weight `kt`, within `depth` and `min_weight`: each hit either splits in
/// two (kr, kt) or, under total internal reflection, reflects alone with kr + kt (at most 1),
/// whichever makes the larger tree below it.
fn tree_hits(kr: f64, kt: f64, depth: u32, min_weight: f64) -> f64 {
    let d = depth.min(crate::scene::MAX_RAY_DEPTH) as usize;
    // A ray's weight is kr^a · kt^b · (kr + kt)^c after a reflections, b transmissions and c
    // total internal reflections: the most hits below it depend on (a, b, c) alone.
    let n = d + 2;
    let mut memo = vec![f64::NAN; n * n * n];
    // k^i for i in 0..n, each made once: `k[j][i]` is `k_j.powi(i)`, so a weight is the
    // product of three `powi`s, in every cell the same bits.
    let powers = |k: f64| (0..n as i32).map(|i| k.powi(i)).collect::<Vec<f64>>();
    fn below(
        abc: [usize; 3],
        k: &[Vec<f64>; 3],
        d: usize,
        min_weight: f64,
        memo: &mut [f64],
        n: usize,
    ) -> f64 {
        let [a, b, c] = abc;
        let at = (a * n + b) * n + c;
        if !memo[at].is_nan() {
            return memo[at];
        }
        let mut most = 1.0;
        if a + b + c < d {
            let mut child = |step: usize, exists: bool| {
                let mut next = abc;
                next[step] += 1;
                let weight = k[0][next[0]] * k[1][next[1]] * k[2][next[2]];
                if exists && weight >= min_weight && weight > 0.0 {
                    below(next, k, d, min_weight, memo, n)
                } else {
                    0.0
                }
            };
            let split = child(0, k[0][1] > 0.0) + child(1, k[1][1] > 0.0);
            let total_internal = child(2, k[1][1] > 0.0);
            most += split.max(total_internal);
        }
        memo[at] = most;
        most
    }
    // An energy-adding material (kr + kt > 1) would let a totally reflected ray grow without
    // bound; its weight is counted as at most 1, as any ray's that reflects or transmits alone.
    let total = (kr + kt).min(1.0).max(kr).max(kt);
    let k = [powers(kr), powers(kt), powers(total)];
    below([0, 0, 0], &k, d, min_weight, &mut memo, n)
}

/// 42 s, 3.5 h, 12 days, 4e9 years.
fn duration(seconds: f64) -> String {
    match seconds {
        s if s < 120.0 => format!("{s:.0} s"),
        s if s < 7200.0 => format!("{:.0} min", s / 60.0),
        s if s < 2.0 * 86400.0 => format!("{:.1} h", s / 3600.0),
        s if s < 2.0 * 365.0 * 86400.0 => format!("{:.0} days", s / 86400.0),
        s => format!("{:.1e} years", s / (365.0 * 86400.0)),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn amounts_are_whole_below_a_million_and_in_exponent_form_beyond() {
        assert_eq!(shown_amount(126.0), "126");
        assert_eq!(shown_amount(5.46), "5.5");
        assert_eq!(shown_amount(999_999.0), "999999");
        assert_eq!(shown_amount(1.161e8), "1.161e8");
        // Control: a million is no longer written whole.
        assert_eq!(shown_amount(1e6), "1.000e6");
    }

    #[test]
    fn the_tree_counts_every_path_within_depth_and_weight() {
        // No secondary rays: the camera ray's hit alone.
        assert_eq!(tree_hits(0.0, 0.0, 10, 0.0), 1.0);
        // A mirror: one ray per level.
        assert_eq!(tree_hits(0.5, 0.0, 10, 0.0), 11.0);
        // Glass that splits every ray: a full binary tree, 2^(d+1) − 1.
        assert_eq!(tree_hits(0.5, 0.5, 10, 0.0), 2047.0);
        let deep = tree_hits(0.5, 0.5, 64, 0.0);
        assert!((deep / 2f64.powi(65) - 1.0).abs() < 1e-12, "{deep}");
        // Pruning at 1/4 with kr = kt = 1/4: the camera hit and its two children (1/4 each), or
        // a totally reflected ray (1/2) and its own (1/4): three hits either way.
        assert_eq!(tree_hits(0.25, 0.25, 10, 0.25), 3.0);
        // Total internal reflection keeps a ray at kr + kt: a chain deeper than the split tree.
        let split = 57.0; // the paths of weight ≥ 0.05 from kr = 0.1, kt = 0.9
        assert!(tree_hits(0.1, 0.9, 64, 0.05) > split);
        assert!(tree_hits(0.1, 0.9, 64, 0.05) >= 64.0);
    }

    /// What lets the worst case skip every pair of weights that another exceeds in both.
    #[test]
    fn a_tree_grows_with_either_weight() {
        let ks = [0.0, 0.05, 0.1, 0.25, 0.5, 0.7, 0.9, 1.0, 1.5];
        for (depth, min_weight) in [(5, 0.0), (12, 0.01), (64, 0.05), (64, 1.0 / 1024.0)] {
            for (kr, kt) in ks.iter().flat_map(|&a| ks.iter().map(move |&b| (a, b))) {
                let at = tree_hits(kr, kt, depth, min_weight);
                for &(more_r, more_t) in &[(kr + 0.05, kt), (kr, kt + 0.05), (kr * 2.0, kt * 2.0)] {
                    let more = tree_hits(more_r, more_t, depth, min_weight);
                    assert!(
                        more >= at,
                        "({kr}, {kt}) {at} > ({more_r}, {more_t}) {more}"
                    );
                }
            }
        }
    }

    /// A scene of `count` spheres, sphere i wearing material `wears(i)` of `materials`.
    fn spheres(materials: &[(f64, f64)], count: usize, wears: impl Fn(usize) -> usize) -> Scene {
        let mut text = String::from(
            "[render]\nwidth = 64\nheight = 36\nmax_depth = 64\nmin_weight = 0.001\n\
             [camera]\nposition = [0.0, 0.0, 50.0]\nlook_at = [0.0, 0.0, 0.0]\n\
             [[lights]]\nposition = [2.0, 4.0, 30.0]\n",
        );
        for (i, (kr, kt)) in materials.iter().enumerate() {
            text += &format!("[materials.m{i}]\nreflection = {kr}\ntransmission = {kt}\n");
        }
        for i in 0..count {
            text += &format!(
                "[[objects]]\ntype = \"sphere\"\ncenter = [{}.0, {}.0, 0.0]\nradius = 0.3\n\
                 material = \"m{}\"\n",
                i % 60,
                i / 60,
                wears(i)
            );
        }
        let dir = std::path::Path::new(".");
        crate::scene::load_str(&text, &dir.join("t.toml"), dir).unwrap()
    }

    #[test]
    fn the_worst_case_is_the_largest_tree_of_a_worn_material() {
        // Each worn pair exceeds none of the others in both weights but (0.05, 0.5), which
        // (0.1, 0.9) does; (0.6, 0.6) is worn by nothing and would be the largest.
        let materials = [(0.1, 0.9), (0.5, 0.5), (0.9, 0.1), (0.05, 0.5), (0.6, 0.6)];
        let scene = spheres(&materials, 40, |i| i % 4);
        let one_by_one = scene
            .instances
            .iter()
            .map(|i| &scene.materials[i.material as usize])
            .map(|m| tree_hits(m.reflection, m.transmission, 64, 0.001))
            .fold(1.0, f64::max);
        assert_eq!(WorstCase::of(&scene).hits_per_sample, one_by_one);
        let unworn = tree_hits(0.6, 0.6, 64, 0.001);
        assert!(unworn > one_by_one, "{unworn} {one_by_one}");
        // The control: once an object wears it, it is the worst case.
        let worn = spheres(&materials, 40, |i| i % 5);
        assert_eq!(WorstCase::of(&worn).hits_per_sample, unworn);
    }

    /// 3,000 glass spheres of as many weights, each below the next, at depth 64: one tree of
    /// 66³ cells. A tree a sphere, or a sweep that kept each pair, takes seconds.
    #[test]
    fn a_crowd_of_glass_is_one_tree() {
        let materials: Vec<(f64, f64)> = (0..3000)
            .map(|i| (0.1, 0.5 + i as f64 / 10_000.0))
            .collect();
        let scene = spheres(&materials, 3000, |i| i);
        let start = std::time::Instant::now();
        let w = WorstCase::of(&scene);
        let seconds = start.elapsed().as_secs_f64();
        assert_eq!(w.hits_per_sample, tree_hits(0.1, 0.7999, 64, 0.001));
        assert!(seconds < 2.0, "{seconds} s");
    }

    /// The nested-glass scene as shipped, and at depth 64 without pruning.
    fn nested_and_deep() -> (Scene, Scene) {
        let nested =
            crate::scene::load_file(std::path::Path::new("scenes/stress/nested-glass.toml"))
                .unwrap();
        let mut deep = nested.clone();
        deep.render.max_depth = 64;
        deep.render.min_weight = 0.0;
        (nested, deep)
    }

    #[test]
    fn deep_glass_without_pruning_is_warned_of_and_the_showcase_is_not() {
        let (nested, deep) = nested_and_deep();
        let w = WorstCase::of(&deep);
        assert!(w.rays_per_sample > 1e18, "{w:?}");
        let warning = w.warning(2, None, Remedy::Flags).unwrap();
        assert!(warning.contains("years") && warning.contains("a lower --max-depth"));
        // A command without those flags names the scene's keys.
        let keys = w.warning(2, None, Remedy::SceneKeys).unwrap();
        assert!(
            keys.contains("a lower max_depth or a higher min_weight in [render]"),
            "{keys}"
        );
        assert!(WorstCase::of(&nested)
            .warning(2, None, Remedy::Flags)
            .is_none());
        // Without secondary rays depth is no remedy: the pixels and samples are.
        let mut flat = nested.clone();
        flat.render.max_depth = 0;
        flat.render.samples = 65536;
        flat.render.width = 16384;
        flat.render.height = 16384;
        let warning = WorstCase::of(&flat)
            .warning(2, None, Remedy::Flags)
            .unwrap();
        assert!(warning.contains("fewer pixels or samples"), "{warning}");
        let showcase =
            crate::scene::load_file(std::path::Path::new("scenes/showcase.toml")).unwrap();
        assert!(WorstCase::of(&showcase)
            .warning(2, None, Remedy::Flags)
            .is_none());
    }

    #[test]
    fn a_probe_decides_with_its_capped_trees_at_the_worst_case() {
        let (nested, deep) = nested_and_deep();
        let w = WorstCase::of(&deep);
        let probed = |rays: u64, capped: u64| Probed {
            pixels: 1024,
            tree_cap: 16384,
            finished: 1024 - capped,
            rays,
            capped,
        };
        // Ten rays a sample: the render is seconds, whatever the worst case.
        assert_eq!(w.warning(2, Some(&probed(10_240, 0)), Remedy::Flags), None);
        // Trees that fill more than the hour: warned of, by what the probe found.
        let pixel_samples = (deep.render.width * deep.render.height) as f64;
        let per_sample = 2.0 * WARN_SECONDS * RAYS_PER_SECOND_PER_CORE * 2.0 / pixel_samples;
        let heavy = w.warning(
            2,
            Some(&probed((per_sample * 1024.0) as u64, 0)),
            Remedy::Flags,
        );
        let heavy = heavy.unwrap();
        assert!(heavy.contains("a probe of 1024 pixels traced") && heavy.contains("2.0 h"));
        assert!(heavy.contains("fewer pixels or samples"), "{heavy}");
        // One tree past the cap counts at 2⁶⁵ hits: the worst case stands.
        let cut = w
            .warning(2, Some(&probed(10_000, 1)), Remedy::Flags)
            .unwrap();
        assert!(
            cut.contains("1 ray trees passed 16384 rays") && cut.contains("years"),
            "{cut}"
        );
        // And just past the cap: (10,000 + 16,385) / 1024 a sample over the frame's pixel
        // samples, the probe's estimate of the least.
        let least = (10_000.0 + 16_385.0) / 1024.0 * w.pixel_samples();
        let about = |least: f64| format!("just past the cap, about {} in all", shown_amount(least));
        assert!(cut.contains(&about(least)), "{cut}");
        // Under the adaptive sampler a pixel may take one sample of its 16: the least is 1/16.
        let mut adaptive = deep.clone();
        adaptive.render.sampler = crate::scene::SamplerKind::Adaptive;
        adaptive.render.samples = 16;
        let a = WorstCase::of(&adaptive);
        let cut = a
            .warning(2, Some(&probed(10_000, 1)), Remedy::Flags)
            .unwrap();
        assert!(cut.contains(&about(least)), "{cut}");
        assert_eq!(a.pixel_samples(), 16.0 * w.pixel_samples());
        assert!(cut.contains("a lower --max-depth"), "{cut}");
        // A probe never warns of a render whose worst case does not.
        let light = WorstCase::of(&nested);
        assert_eq!(
            light.warning(2, Some(&probed(10_000, 1)), Remedy::Flags),
            None
        );
        // Nothing probed: the worst case alone.
        let none = probed(0, 0);
        let none = Probed {
            finished: 0,
            ..none
        };
        assert_eq!(
            w.warning(2, Some(&none), Remedy::Flags),
            w.warning(2, None, Remedy::Flags)
        );
    }
}
