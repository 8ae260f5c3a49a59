//! Image comparison for tests and tools: how many pixels agree after sRGB encoding, the largest
//! difference, the mean FLIP error, and where the differences are.

use crate::film::{linear_to_srgb, srgb8, Film};
use std::fmt;

/// A pixel whose 8-bit sRGB codes differ by more than one step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Difference {
    pub x: u32,
    pub y: u32,
    /// The largest channel difference in 8-bit steps.
    pub steps: u8,
}

#[derive(Debug, Clone)]
pub struct Comparison {
    pub width: u32,
    pub height: u32,
    /// Pixels whose every channel is within 1/255 after sRGB encoding.
    pub within: usize,
    /// The largest channel difference, in 8-bit sRGB steps.
    pub max_steps: u8,
    /// The largest channel difference of the linear values.
    pub max_linear: f32,
    /// Mean FLIP error (Andersson et al. 2020), 0 for identical images.
    pub flip_mean: f32,
    pub non_finite_reference: usize,
    pub non_finite_test: usize,
    pub differences: Vec<Difference>,
}

/// What a comparison must meet to pass.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Tolerance {
    pub min_share_within: f64,
    pub max_flip_mean: f32,
}

impl std::fmt::Display for Tolerance {
    fn fmt(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
        write!(
            f,
            "(at least {}% of pixels within 1/255, mean FLIP at most {}, every pixel finite)",
            self.share_percent(),
            self.max_flip_mean
        )
    }
}

impl Tolerance {
    /// The share of pixels within 1/255 it asks, in percent as written: 0.999 × 100 is
    /// 99.89999999999999 in f64, so four decimals, trailing zeros cut.
    fn share_percent(&self) -> String {
        let share = format!("{:.4}", self.min_share_within * 100.0);
        share
            .trim_end_matches('0')
            .trim_end_matches('.')
            .to_string()
    }

    /// f32 against f64 differs only at silhouettes and shadow edges.
    pub const CROSS_PRECISION: Tolerance = Tolerance {
        min_share_within: 0.999,
        max_flip_mean: 0.005,
    };
}

pub fn compare(reference: &Film, test: &Film) -> Comparison {
    assert_eq!(
        (reference.width, reference.height),
        (test.width, test.height),
        "image sizes differ"
    );
    let mut c = Comparison {
        width: reference.width,
        height: reference.height,
        within: 0,
        max_steps: 0,
        max_linear: 0.0,
        flip_mean: 0.0,
        non_finite_reference: reference.non_finite_count(),
        non_finite_test: test.non_finite_count(),
        differences: Vec::new(),
    };
    for (i, (a, b)) in reference.pixels.iter().zip(&test.pixels).enumerate() {
        let mut steps = 0u8;
        for ch in 0..3 {
            steps = steps.max(srgb8(a[ch]).abs_diff(srgb8(b[ch])));
            let linear = (a[ch] - b[ch]).abs();
            c.max_linear = c.max_linear.max(if linear.is_nan() {
                f32::INFINITY
            } else {
                linear
            });
        }
        c.max_steps = c.max_steps.max(steps);
        if steps <= 1 {
            c.within += 1;
        } else {
            let w = reference.width as usize;
            c.differences.push(Difference {
                x: (i % w) as u32,
                y: (i / w) as u32,
                steps,
            });
        }
    }
    c.flip_mean = flip_mean(reference, test);
    c
}

/// Root-mean-square difference of the linear values over every channel.
pub fn rmse(reference: &Film, test: &Film) -> f64 {
    let sum: f64 = reference
        .pixels
        .iter()
        .zip(&test.pixels)
        .flat_map(|(a, b)| (0..3).map(move |c| (a[c] as f64 - b[c] as f64).powi(2)))
        .sum();
    (sum / (3 * reference.pixels.len().max(1)) as f64).sqrt()
}

/// Peak signal-to-noise ratio in dB for a peak of 1 (linear); infinite for identical images.
pub fn psnr(rmse: f64) -> f64 {
    -20.0 * rmse.log10()
}

pub fn flip_mean(reference: &Film, test: &Film) -> f32 {
    let img = |f: &Film| nv_flip::FlipImageRgb8::with_data(f.width, f.height, &f.to_srgb8());
    let map = nv_flip::flip(
        img(reference),
        img(test),
        nv_flip::DEFAULT_PIXELS_PER_DEGREE,
    );
    let values = map.to_vec();
    (values.iter().map(|&v| v as f64).sum::<f64>() / values.len() as f64) as f32
}

impl Comparison {
    pub fn share_within(&self) -> f64 {
        self.within as f64 / (self.width as f64 * self.height as f64)
    }

    pub fn check(&self, tol: Tolerance) -> Result<(), String> {
        match self.missed(tol).is_empty() {
            true => Ok(()),
            false => Err(format!("images differ beyond tolerance {tol}: {self}")),
        }
    }

    /// The share within 1/255 in percent as said, to 3 decimals, and the mean FLIP, to 5: each
    /// rounded away from its bound, so that a miss never reads as the bound itself, and said
    /// alike in the summary and in what missed.
    fn shown_percent_within(&self) -> f64 {
        (100_000.0 * self.share_within()).floor() / 1000.0
    }

    fn shown_flip_mean(&self) -> f64 {
        (self.flip_mean as f64 * 1e5).ceil() / 1e5
    }

    /// Each part of `tol` the images miss, with the measure that misses it: what `traco
    /// compare` says in its error, the whole comparison being its output already.
    pub fn missed(&self, tol: Tolerance) -> Vec<String> {
        let mut missed = Vec::new();
        if self.share_within() < tol.min_share_within {
            missed.push(format!(
                "{:.3}% of pixels within 1/255, not at least {}%",
                self.shown_percent_within(),
                tol.share_percent()
            ));
        }
        if self.flip_mean > tol.max_flip_mean {
            missed.push(format!(
                "mean FLIP {:.5}, not at most {}",
                self.shown_flip_mean(),
                tol.max_flip_mean
            ));
        }
        for (count, image) in [
            (self.non_finite_reference, "the first"),
            (self.non_finite_test, "the second"),
        ] {
            if count > 0 {
                missed.push(format!("{count} pixel(s) of {image} image not finite"));
            }
        }
        missed
    }
}

impl fmt::Display for Comparison {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "{:.3}% within 1/255 ({} of {} differ), max {} steps of 255 once clamped and encoded, max {} in linear light, mean FLIP {:.5}, non-finite {}+{}",
            self.shown_percent_within(),
            self.differences.len(),
            self.width * self.height,
            self.max_steps,
            // A NaN's difference counts as infinite, so that no tolerance passes it.
            match self.max_linear.is_finite() {
                true => format!("{:.2e}", self.max_linear),
                false => "not finite".to_string(),
            },
            self.shown_flip_mean(),
            self.non_finite_reference,
            self.non_finite_test
        )?;
        if !self.differences.is_empty() {
            let shown: Vec<String> = self
                .differences
                .iter()
                .take(8)
                .map(|d| format!("({},{}):{}", d.x, d.y, d.steps))
                .collect();
            write!(f, "; at {}", shown.join(" "))?;
            if self.differences.len() > 8 {
                write!(f, " …")?;
            }
        }
        Ok(())
    }
}

/// Isolated outliers ("speckles"), as self-intersection or a leaking ray makes them: pixels whose
/// eight neighbours agree with each other (sRGB values within 0.05) while the pixel is more than
/// 0.2 away from their mean in some channel. Edges and textures are not smooth patches, so they
/// do not count. Their (x, y) positions.
pub fn speckles(film: &Film) -> Vec<(u32, u32)> {
    let (w, h) = (film.width as i64, film.height as i64);
    let srgb = |x: i64, y: i64| film.get(x as u32, y as u32).map(linear_to_srgb);
    let mut found = Vec::new();
    for y in 1..h - 1 {
        for x in 1..w - 1 {
            let p = srgb(x, y);
            let isolated = (0..3).any(|c| {
                let around: Vec<f32> = (-1..=1)
                    .flat_map(|dy| (-1..=1).map(move |dx| (dx, dy)))
                    .filter(|&d| d != (0, 0))
                    .map(|(dx, dy)| srgb(x + dx, y + dy)[c])
                    .collect();
                let (lo, hi) = around
                    .iter()
                    .fold((f32::MAX, f32::MIN), |(l, u), &v| (l.min(v), u.max(v)));
                let mean = around.iter().sum::<f32>() / 8.0;
                hi - lo <= 0.05 && (p[c] - mean).abs() > 0.2
            });
            if isolated {
                found.push((x as u32, y as u32));
            }
        }
    }
    found
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A miss just past the bound never reads as the bound: the share rounds down, FLIP up.
    #[test]
    fn a_miss_is_said_rounded_away_from_the_bound() {
        let c = Comparison {
            width: 4096,
            height: 4096,
            within: 16_760_438,
            max_steps: 1,
            max_linear: 0.0,
            flip_mean: 0.0050004,
            non_finite_reference: 0,
            non_finite_test: 2,
            differences: Vec::new(),
        };
        assert_eq!(
            c.missed(Tolerance::CROSS_PRECISION),
            [
                "99.899% of pixels within 1/255, not at least 99.9%",
                "mean FLIP 0.00501, not at most 0.005",
                "2 pixel(s) of the second image not finite",
            ]
        );
        // The summary says the same figures.
        let summary = c.to_string();
        assert!(summary.starts_with("99.899% within 1/255"), "{summary}");
        assert!(summary.contains("mean FLIP 0.00501,"), "{summary}");
        // Control: at the bounds nothing is missed.
        let at = Comparison {
            within: 16_760_439,
            flip_mean: 0.005,
            non_finite_test: 0,
            ..c
        };
        assert!(at.share_within() >= 0.999, "{}", at.share_within());
        assert_eq!(at.missed(Tolerance::CROSS_PRECISION), Vec::<String>::new());
    }

    fn gradient(w: u32, h: u32) -> Film {
        let mut f = Film::new(w, h);
        for (i, p) in f.pixels.iter_mut().enumerate() {
            let (x, y) = (
                (i as u32 % w) as f32 / w as f32,
                (i as u32 / w) as f32 / h as f32,
            );
            *p = [x, y, 0.5 * (x + y)];
        }
        f
    }

    #[test]
    fn identical_images_pass() {
        let a = gradient(32, 32);
        let c = compare(&a, &a);
        assert_eq!(c.within, 32 * 32);
        assert_eq!(c.flip_mean, 0.0);
        c.check(Tolerance::CROSS_PRECISION).unwrap();
    }

    #[test]
    fn sub_step_noise_passes() {
        let a = gradient(32, 32);
        let mut b = a.clone();
        for p in &mut b.pixels {
            p[0] *= 1.0 + 1e-5;
        }
        compare(&a, &b).check(Tolerance::CROSS_PRECISION).unwrap();
    }

    // Negative controls: visibly wrong images are rejected.
    #[test]
    fn a_brighter_image_is_rejected() {
        let a = gradient(32, 32);
        let mut b = a.clone();
        for p in &mut b.pixels {
            p[1] *= 1.1;
        }
        assert!(compare(&a, &b).check(Tolerance::CROSS_PRECISION).is_err());
    }

    #[test]
    fn a_small_wrong_patch_is_rejected_and_located() {
        let a = gradient(64, 64);
        let mut b = a.clone();
        for y in 10..13 {
            for x in 20..23 {
                b.pixels[y * 64 + x] = [1.0, 0.0, 1.0];
            }
        }
        let c = compare(&a, &b);
        assert!(c.check(Tolerance::CROSS_PRECISION).is_err());
        assert_eq!(c.differences.len(), 9);
        assert_eq!(
            c.differences[0],
            Difference {
                x: 20,
                y: 10,
                steps: c.differences[0].steps
            }
        );
    }

    #[test]
    fn a_non_finite_pixel_is_rejected() {
        let a = gradient(16, 16);
        let mut b = a.clone();
        b.pixels[5] = [f32::NAN, 0.0, 0.0];
        let c = compare(&a, &b);
        assert_eq!(c.non_finite_test, 1);
        assert!(c.check(Tolerance::CROSS_PRECISION).is_err());
        // Said as such, not as an infinite difference; a finite one keeps its number.
        assert!(
            c.to_string().contains("max not finite in linear light"),
            "{c}"
        );
        let finite = compare(&a, &a).to_string();
        assert!(finite.contains("max 0.00e0 in linear light"), "{finite}");
    }

    #[test]
    fn a_lone_outlier_is_a_speckle_and_an_edge_is_not() {
        let mut f = gradient(32, 32);
        assert!(speckles(&f).is_empty());
        // A hard vertical edge.
        for (i, p) in f.pixels.iter_mut().enumerate() {
            if i % 32 >= 16 {
                *p = [1.0; 3];
            }
        }
        assert!(speckles(&f).is_empty());
        f.pixels[10 * 32 + 20] = [0.0; 3];
        f.pixels[20 * 32 + 25] = [0.0, 1.0, 0.0];
        assert_eq!(speckles(&f), vec![(20, 10), (25, 20)]);
    }

    #[test]
    fn rmse_and_psnr_measure_a_known_difference() {
        let a = gradient(8, 8);
        assert_eq!(rmse(&a, &a), 0.0);
        assert_eq!(psnr(0.0), f64::INFINITY);
        let mut b = a.clone();
        for p in &mut b.pixels {
            p[0] += 0.1;
        }
        // One channel of three off by 0.1: sqrt(0.01 / 3).
        assert!((rmse(&a, &b) - (0.01f64 / 3.0).sqrt()).abs() < 1e-6);
        assert!((psnr(0.1) - 20.0).abs() < 1e-12);
    }
}
