//! Ray/shape intersection in object space (sphere, box, plane, triangle): the CPU port of
//! `shaders/shapes.wgsl`.
//!
//! Rays are carried into each instance's object space unnormalised, so a distance t means the same
//! point in both spaces and non-uniform scale stays exact.

use crate::geometry::max_axis;
use glam::DVec3;

/// Both distances where the line meets the sphere, nearest first (Ray Tracing Gems, ch. 7).
/// Inlined into the instance tests: as a call it took 16 % of the showcase's CPU time
/// (docs/BENCHMARKS.md, "The sphere test inlined").
#[inline(always)]
pub fn sphere_roots(o: DVec3, d: DVec3, center: DVec3, radius: f64) -> Option<(f64, f64)> {
    let a = d.dot(d);
    // A direction whose square overflows or underflows (an instance scaled by 1e±150), or whose
    // square times the radius's does (radius 1e-85 under a scale of 1e85: the discriminant's
    // terms), is solved at unit size and its distances scaled back; other rays take the
    // kernel's formula as is.
    let holds = crate::geometry::square_holds;
    let r2 = radius * radius;
    if !holds(a) || !holds(a * r2) {
        return unit_sphere_roots(o, d, center, r2);
    }
    roots(o, d, a, center, r2)
}

/// `sphere_roots` of a direction whose square, or its square times the radius's, fails: out of
/// line, since no ray of a scene within the kernel's bounds takes it.
#[cold]
#[inline(never)]
fn unit_sphere_roots(o: DVec3, d: DVec3, center: DVec3, r2: f64) -> Option<(f64, f64)> {
    let m = d.abs().max_element();
    if m == 0.0 || !m.is_finite() {
        return None;
    }
    // Once, not recursively: at unit size a radius whose own square fails stays so.
    let d = d / m;
    let (t0, t1) = roots(o, d, d.dot(d), center, r2)?;
    Some((t0 / m, t1 / m))
}

/// `sphere_roots` by the kernel's formula, for a direction `d` whose square is `a` and a radius
/// whose square is `r2`.
#[inline(always)]
fn roots(o: DVec3, d: DVec3, a: f64, center: DVec3, r2: f64) -> Option<(f64, f64)> {
    let f = o - center;
    let b = f.dot(d);
    let c = f.dot(f) - r2;
    // |f - (b/a) d| is the distance of the centre from the line, free of the cancellation in b² - ac.
    let l = f - (b / a) * d;
    let disc = a * (r2 - l.dot(l));
    if disc < 0.0 {
        return None;
    }
    let q = -(b + disc.sqrt().copysign(b));
    if q == 0.0 {
        return None;
    }
    let (t0, t1) = (c / q, q / a);
    // Inputs near the f64 limits overflow into ∞ − ∞ (found by fuzzing); the kernel's inputs are
    // bounded (1e18), so only the CPU needs the guard.
    if t0.is_nan() || t1.is_nan() {
        return None;
    }
    Some((t0.min(t1), t0.max(t1)))
}

/// The lesser of two distances that are not NaN, by one comparison: `f64::min` must also return
/// the operand that is not NaN, a test per call that cost the showcase's CPU render 1.2×.
#[inline(always)]
pub fn lesser(a: f64, b: f64) -> f64 {
    if a < b {
        a
    } else {
        b
    }
}

/// The greater of two distances that are not NaN (see `lesser`).
#[inline(always)]
pub fn greater(a: f64, b: f64) -> f64 {
    if a > b {
        a
    } else {
        b
    }
}

/// Entry and exit distances of the line through the box; zero direction components need no division.
/// `far_factor` > 1 makes the test conservative for culling. For a finite origin and direction no
/// distance is NaN (a component divided is not zero, the corners are finite); an infinite one,
/// which only overflow makes, can give ∞/∞, and then the box is missed.
pub fn box_slab(o: DVec3, d: DVec3, min: DVec3, max: DVec3, far_factor: f64) -> Option<(f64, f64)> {
    let mut near = f64::NEG_INFINITY;
    let mut far = f64::INFINITY;
    for axis in 0..3 {
        if d[axis] == 0.0 {
            if o[axis] < min[axis] || o[axis] > max[axis] {
                return None;
            }
            continue;
        }
        // Division, not a reciprocal: (min - o) / d is never 0 × ∞.
        let t0 = (min[axis] - o[axis]) / d[axis];
        let t1 = (max[axis] - o[axis]) / d[axis];
        near = greater(near, lesser(t0, t1));
        far = lesser(far, greater(t0, t1) * far_factor);
    }
    (near <= far).then_some((near, far))
}

pub fn plane_t(o: DVec3, d: DVec3, point: DVec3, normal: DVec3) -> Option<f64> {
    let denom = d.dot(normal);
    let t = (point - o).dot(normal) / denom;
    (denom != 0.0 && !t.is_nan()).then_some(t)
}

/// The per-ray shear of the watertight ray/triangle test (Woop, Benthin & Wald, JCGT 2013).
#[derive(Debug, Clone, Copy)]
pub struct Shear {
    k: [usize; 3],
    s: DVec3,
}

pub fn ray_shear(d: DVec3) -> Shear {
    let kz = max_axis(d.abs());
    let mut kx = (kz + 1) % 3;
    let mut ky = (kx + 1) % 3;
    // Keep the winding, and so the sign of the determinant, independent of the direction's sign.
    if d[kz] < 0.0 {
        std::mem::swap(&mut kx, &mut ky);
    }
    Shear {
        k: [kx, ky, kz],
        s: DVec3::new(d[kx] / d[kz], d[ky] / d[kz], 1.0 / d[kz]),
    }
}

/// Distance and the barycentrics of v1 and v2; two-sided. Edges shared by two triangles are hit by
/// exactly one of them or both, never neither.
pub fn triangle_watertight(
    o: DVec3,
    sh: &Shear,
    v0: DVec3,
    v1: DVec3,
    v2: DVec3,
) -> Option<(f64, f64, f64)> {
    let [kx, ky, kz] = sh.k;
    let (a, b, c) = (v0 - o, v1 - o, v2 - o);
    let (ax, ay) = (a[kx] - sh.s.x * a[kz], a[ky] - sh.s.y * a[kz]);
    let (bx, by) = (b[kx] - sh.s.x * b[kz], b[ky] - sh.s.y * b[kz]);
    let (cx, cy) = (c[kx] - sh.s.x * c[kz], c[ky] - sh.s.y * c[kz]);
    let u = cx * by - cy * bx;
    let v = ax * cy - ay * cx;
    let w = bx * ay - by * ax;
    if (u < 0.0 || v < 0.0 || w < 0.0) && (u > 0.0 || v > 0.0 || w > 0.0) {
        return None;
    }
    let det = u + v + w;
    if det == 0.0 {
        return None;
    }
    let t = (u * sh.s.z * a[kz] + v * sh.s.z * b[kz] + w * sh.s.z * c[kz]) / det;
    let (b1, b2) = (v / det, w / det);
    (!(t.is_nan() || b1.is_nan() || b2.is_nan())).then_some((t, b1, b2))
}

/// `triangle_watertight` of two triangles at once, in the two lanes of SSE2 (which every x86-64
/// has): each lane makes the scalar test's operations in its order, so the results are its bits,
/// and the sign tests that reject most triangles become masks instead of branches. Elsewhere the
/// scalar test, one triangle after the other.
pub fn triangle_pair(
    o: DVec3,
    sh: &Shear,
    first: [DVec3; 3],
    second: [DVec3; 3],
) -> [Option<(f64, f64, f64)>; 2] {
    #[cfg(not(target_arch = "x86_64"))]
    let hits = [first, second].map(|[v0, v1, v2]| triangle_watertight(o, sh, v0, v1, v2));
    #[cfg(target_arch = "x86_64")]
    // SAFETY: SSE2 is part of x86-64 itself, and no intrinsic here touches memory.
    let hits = unsafe {
        use std::arch::x86_64::*;
        let [kx, ky, kz] = sh.k;
        // Component `k` of vertex `i` less the origin's, both triangles in a register.
        let rel = |i: usize, k: usize| {
            _mm_sub_pd(_mm_set_pd(second[i][k], first[i][k]), _mm_set1_pd(o[k]))
        };
        let (sx, sy, sz) = (
            _mm_set1_pd(sh.s.x),
            _mm_set1_pd(sh.s.y),
            _mm_set1_pd(sh.s.z),
        );
        let (az, bz, cz) = (rel(0, kz), rel(1, kz), rel(2, kz));
        let sheared = |i: usize, z: __m128d| {
            (
                _mm_sub_pd(rel(i, kx), _mm_mul_pd(sx, z)),
                _mm_sub_pd(rel(i, ky), _mm_mul_pd(sy, z)),
            )
        };
        let ((ax, ay), (bx, by), (cx, cy)) = (sheared(0, az), sheared(1, bz), sheared(2, cz));
        let cross = |p: __m128d, q: __m128d, r: __m128d, s: __m128d| {
            _mm_sub_pd(_mm_mul_pd(p, q), _mm_mul_pd(r, s))
        };
        let u = cross(cx, by, cy, bx);
        let v = cross(ax, cy, ay, cx);
        let w = cross(bx, ay, by, ax);
        let zero = _mm_setzero_pd();
        let any = |f: unsafe fn(__m128d, __m128d) -> __m128d| {
            _mm_or_pd(_mm_or_pd(f(u, zero), f(v, zero)), f(w, zero))
        };
        let mixed = _mm_and_pd(any(_mm_cmplt_pd), any(_mm_cmpgt_pd));
        let det = _mm_add_pd(_mm_add_pd(u, v), w);
        let tz = |e: __m128d, z: __m128d| _mm_mul_pd(_mm_mul_pd(e, sz), z);
        let t = _mm_div_pd(_mm_add_pd(_mm_add_pd(tz(u, az), tz(v, bz)), tz(w, cz)), det);
        let (b1, b2) = (_mm_div_pd(v, det), _mm_div_pd(w, det));
        let nan = _mm_or_pd(
            _mm_cmpunord_pd(t, t),
            _mm_or_pd(_mm_cmpunord_pd(b1, b1), _mm_cmpunord_pd(b2, b2)),
        );
        let missed = _mm_or_pd(_mm_or_pd(mixed, _mm_cmpeq_pd(det, zero)), nan);
        let missed = _mm_movemask_pd(missed);
        let (t, b1, b2) = (lanes(t), lanes(b1), lanes(b2));
        [0, 1].map(|i| (missed >> i & 1 == 0).then_some((t[i], b1[i], b2[i])))
    };
    hits
}

/// The low and the high lane of an SSE2 register.
#[cfg(target_arch = "x86_64")]
pub fn lanes(x: std::arch::x86_64::__m128d) -> [f64; 2] {
    use std::arch::x86_64::*;
    // SAFETY: SSE2 is part of x86-64 itself, and no intrinsic here touches memory.
    unsafe { [_mm_cvtsd_f64(x), _mm_cvtsd_f64(_mm_unpackhi_pd(x, x))] }
}

/// The face normal of the box face nearest to `p` (object space).
pub fn box_normal(p: DVec3, min: DVec3, max: DVec3) -> DVec3 {
    let q = (p - 0.5 * (min + max)) / (0.5 * (max - min));
    let axis = max_axis(q.abs());
    let mut n = DVec3::ZERO;
    n[axis] = q[axis].signum();
    n
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn overflowing_inputs_give_no_nan_distance() {
        // ∞ − ∞ inside each routine (the first found by scripts/fuzz.sh).
        let o = DVec3::new(-1e-204, -9.1e303, 4.8e-317);
        let d = DVec3::new(-1e-200, 1e-300, -1e-299);
        let no_nan = |r: Option<(f64, f64)>| r.is_none_or(|(a, b)| !a.is_nan() && !b.is_nan());
        assert!(no_nan(sphere_roots(
            o,
            d,
            DVec3::new(1e300, 0.0, 0.0),
            1e300
        )));
        let big = DVec3::new(1e308, 0.0, 0.0);
        assert!(no_nan(sphere_roots(big, -DVec3::X, DVec3::ZERO, 1e308)));
        assert!(plane_t(
            big,
            DVec3::new(1e308, 1e308, 0.0),
            -big,
            DVec3::new(1e308, 1.0, 0.0)
        )
        .is_none_or(|t| !t.is_nan()));
        let h = triangle_watertight(
            big,
            &ray_shear(DVec3::X),
            -big,
            DVec3::Y * 1e308,
            DVec3::Z * 1e308,
        );
        assert!(h.is_none_or(|(t, b1, b2)| !(t.is_nan() || b1.is_nan() || b2.is_nan())));
    }

    #[test]
    fn sphere_roots_are_exact_far_from_the_sphere() {
        let (t0, t1) =
            sphere_roots(DVec3::new(0.0, 0.0, -1e9), DVec3::Z, DVec3::ZERO, 1.0).unwrap();
        assert_eq!((t0, t1), (1e9 - 1.0, 1e9 + 1.0));
        assert!(sphere_roots(DVec3::new(0.0, 2.0, -5.0), DVec3::Z, DVec3::ZERO, 1.0).is_none());
    }

    #[test]
    fn sphere_roots_are_alike_for_either_zero_of_b() {
        // From the centre b = f·d is a signed zero: copysign must not make q zero for either.
        let up = DVec3::new(0.0, 0.0, 2.0);
        let down = DVec3::new(-0.0, -0.0, -2.0);
        assert!(DVec3::ZERO.dot(up).is_sign_positive());
        assert!(DVec3::ZERO.dot(down).is_sign_negative());
        for d in [up, down] {
            assert_eq!(
                sphere_roots(DVec3::ZERO, d, DVec3::ZERO, 1.0),
                Some((-0.5, 0.5))
            );
        }
        // A sphere of radius 0 seen from its centre has no distance to give.
        assert_eq!(sphere_roots(DVec3::ZERO, down, DVec3::ZERO, 0.0), None);
    }

    /// The slab test with `f64::min` and `max`, as it was: `box_slab` must give its distances.
    fn box_slab_by_min_and_max(o: DVec3, d: DVec3, min: DVec3, max: DVec3) -> Option<(f64, f64)> {
        let (mut near, mut far) = (f64::NEG_INFINITY, f64::INFINITY);
        for axis in 0..3 {
            if d[axis] == 0.0 {
                if o[axis] < min[axis] || o[axis] > max[axis] {
                    return None;
                }
                continue;
            }
            let t0 = (min[axis] - o[axis]) / d[axis];
            let t1 = (max[axis] - o[axis]) / d[axis];
            near = near.max(t0.min(t1));
            far = far.min(t0.max(t1));
        }
        (near <= far).then_some((near, far))
    }

    #[test]
    fn box_slab_gives_the_distances_of_min_and_max() {
        // Components drawn from a few values that make ties, zeros, slab planes and overflow.
        let values = [
            0.0, -0.0, 1.0, -1.0, 0.5, 2.0, 1e-300, -1e300, 1e308, -1e308,
        ];
        let mut pick = crate::cpu::drawn_from(&values, 7);
        let mut hits = 0;
        for _ in 0..200_000 {
            let mut v = || DVec3::new(pick(), pick(), pick());
            let (o, d, a) = (v(), v(), v());
            let (min, max) = (a.min(DVec3::ZERO), a.max(DVec3::ZERO));
            let fast = box_slab(o, d, min, max, 1.0);
            assert_eq!(
                fast,
                box_slab_by_min_and_max(o, d, min, max),
                "{o} {d} {min} {max}"
            );
            hits += fast.is_some() as u32;
        }
        assert!(hits > 10_000, "{hits} hits");
        // An infinite direction (overflow) gives no NaN distance.
        let d = DVec3::new(1.0, 1.0, f64::INFINITY);
        let o = DVec3::new(0.5, 0.5, f64::INFINITY);
        assert!(box_slab(o, d, DVec3::ZERO, DVec3::ONE, 1.0)
            .is_none_or(|(a, b)| !a.is_nan() && !b.is_nan()));
    }

    type Hit = Option<(f64, f64, f64)>;

    fn hit_bits(h: Hit) -> Option<[u64; 3]> {
        h.map(|(t, b1, b2)| [t, b1, b2].map(f64::to_bits))
    }

    #[test]
    fn triangle_pair_gives_the_bits_of_triangle_watertight() {
        // Corners on a small lattice (shared edges, degenerate and edge-on triangles) and rays
        // through it along and off the axes, with the lattice's own values.
        let values = [0.0, -0.0, 1.0, -1.0, 0.5, 2.0, -3.0, 1e-300, 1e300];
        let mut pick = crate::cpu::drawn_from(&values, 5);
        let mut hits = 0;
        for _ in 0..100_000 {
            let mut v = || DVec3::new(pick(), pick(), pick());
            let (o, d) = (v(), v());
            if d == DVec3::ZERO {
                continue;
            }
            let sh = ray_shear(d);
            let (first, second) = ([v(), v(), v()], [v(), v(), v()]);
            let each = [first, second].map(|[a, b, c]| triangle_watertight(o, &sh, a, b, c));
            let pair = triangle_pair(o, &sh, first, second);
            assert_eq!(
                pair.map(hit_bits),
                each.map(hit_bits),
                "{o} {d} {first:?} {second:?}"
            );
            hits += pair.iter().filter(|h| h.is_some()).count();
        }
        assert!(hits > 10_000, "{hits} hits");
    }

    #[test]
    fn the_hit_comparison_sees_a_sign_and_an_ulp() {
        // Negative control of the test above: its comparison tells apart what `==` would not.
        let h = Some((1.0, 0.0, 0.5));
        assert_ne!(hit_bits(h), hit_bits(Some((1.0, -0.0, 0.5))));
        assert_ne!(hit_bits(h), hit_bits(Some((1.0f64.next_up(), 0.0, 0.5))));
        assert_ne!(hit_bits(h), hit_bits(None));
    }

    #[test]
    fn box_slab_handles_zero_direction_components_on_the_slab_plane() {
        // The origin lies exactly on the min.x plane with d.x = 0: a naive slab test makes 0 × ∞ = NaN.
        let hit = box_slab(
            DVec3::new(0.0, 0.5, -2.0),
            DVec3::Z,
            DVec3::ZERO,
            DVec3::ONE,
            1.0,
        );
        assert_eq!(hit, Some((2.0, 3.0)));
        assert!(box_slab(
            DVec3::new(-1e-300, 0.5, -2.0),
            DVec3::Z,
            DVec3::ZERO,
            DVec3::ONE,
            1.0
        )
        .is_none());
    }

    #[test]
    fn shared_edge_is_never_missed() {
        // Two triangles sharing the diagonal of a unit square; rays aimed exactly at the diagonal.
        let (a, b, c, d) = (DVec3::ZERO, DVec3::X, DVec3::new(1.0, 1.0, 0.0), DVec3::Y);
        for i in 1..100 {
            let s = i as f64 / 100.0;
            let o = DVec3::new(s, s, 1.0);
            let dir = DVec3::new(0.0, 0.0, -1.0);
            let sh = ray_shear(dir);
            let hits = triangle_watertight(o, &sh, a, b, c).is_some() as u32
                + triangle_watertight(o, &sh, a, c, d).is_some() as u32;
            assert!(hits >= 1, "ray {i} slipped through");
        }
    }

    #[test]
    fn triangle_barycentrics_and_distance() {
        let sh = ray_shear(DVec3::NEG_Z);
        let (t, b1, b2) = triangle_watertight(
            DVec3::new(0.25, 0.5, 2.0),
            &sh,
            DVec3::ZERO,
            DVec3::X,
            DVec3::Y,
        )
        .unwrap();
        assert_eq!((t, b1, b2), (2.0, 0.25, 0.5));
    }
}
