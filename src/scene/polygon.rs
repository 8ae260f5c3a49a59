//! Polygons as triangles: as a fan about the first corner wherever that fan lies inside the
//! polygon (every convex one, as OBJ readers do, so that such meshes keep their triangles),
//! otherwise by ear clipping, so that a concave face is filled where it lies and not across
//! its notch.

use crate::geometry::max_axis;
use glam::{DVec2, DVec3};

/// The most corners a concave polygon may have for ear clipping (its cost grows with the
/// square); a larger one is filled as a fan, and counted as not simple.
pub const MAX_CLIPPED_CORNERS: usize = 4096;

/// The triangles of the polygon whose corners lie at `points`, in its order, as indices into
/// `points`, each wound as the polygon is. None where ear clipping finds no ear (the polygon
/// crosses itself) or the polygon is too large to clip, for the caller to fill as a fan.
pub fn triangulate(points: &[DVec3]) -> Option<Vec<[usize; 3]>> {
    let n = points.len();
    let fan = || (1..n - 1).map(|k| [0, k, k + 1]).collect::<Vec<_>>();
    if n == 3 {
        return Some(fan());
    }
    // Seen along its Newell normal, from its first corner (far from the origin, absolute
    // coordinates would cancel): the plane the polygon best lies in, counter-clockwise.
    let at: Vec<DVec3> = points.iter().map(|p| *p - points[0]).collect();
    let mut normal = DVec3::ZERO;
    for i in 1..n - 1 {
        normal += at[i].cross(at[i + 1]);
    }
    let axis = max_axis(normal.abs());
    let (u, v) = ((axis + 1) % 3, (axis + 2) % 3);
    let flip = if normal[axis] < 0.0 { -1.0 } else { 1.0 };
    let flat: Vec<DVec2> = at.iter().map(|p| DVec2::new(p[u], flip * p[v])).collect();
    // The fan lies inside the polygon where its triangles all turn the polygon's way: the
    // corners then go round the first one in order. A corner on an edge gives a triangle of
    // rounding-sized area either way, which counts as turning right.
    let fits = (1..n - 1).all(|k| {
        let (a, b) = (flat[k], flat[k + 1]);
        a.perp_dot(b) >= -1e-9 * a.length() * b.length()
    });
    if fits {
        return Some(fan());
    }
    if n > MAX_CLIPPED_CORNERS {
        return None;
    }
    ear_clip(&flat)
}

/// Ear clipping of a counter-clockwise simple polygon: n − 2 triangles, or None where no ear
/// is left (the polygon crosses itself).
fn ear_clip(p: &[DVec2]) -> Option<Vec<[usize; 3]>> {
    let area = |a: usize, b: usize, c: usize| (p[b] - p[a]).perp_dot(p[c] - p[a]);
    let mut left: Vec<usize> = (0..p.len()).collect();
    let mut out = Vec::with_capacity(p.len() - 2);
    let (mut i, mut tried) = (0, 0);
    while left.len() > 3 {
        let m = left.len();
        let (a, b, c) = (left[(i + m - 1) % m], left[i % m], left[(i + 1) % m]);
        // An ear turns left and holds no other corner (on its edges counts: a corner there
        // would be cut off).
        let holds = |q: usize| {
            let at = p[q];
            at != p[a]
                && at != p[b]
                && at != p[c]
                && area(a, b, q) >= 0.0
                && area(b, c, q) >= 0.0
                && area(c, a, q) >= 0.0
        };
        if area(a, b, c) > 0.0 && !left.iter().any(|&q| holds(q)) {
            out.push([a, b, c]);
            left.remove(i % m);
            i %= m - 1;
            tried = 0;
        } else {
            i = (i + 1) % m;
            tried += 1;
            if tried > m {
                return None;
            }
        }
    }
    out.push([left[0], left[1], left[2]]);
    Some(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn area(points: &[DVec3], t: &[[usize; 3]]) -> DVec3 {
        t.iter()
            .map(|&[a, b, c]| 0.5 * (points[b] - points[a]).cross(points[c] - points[a]))
            .sum()
    }

    #[test]
    fn a_convex_polygon_is_a_fan_and_a_concave_one_is_filled_where_it_lies() {
        let quad = [DVec3::ZERO, DVec3::X, DVec3::new(1.0, 1.0, 0.0), DVec3::Y];
        assert_eq!(triangulate(&quad).unwrap(), [[0, 1, 2], [0, 2, 3]]);
        // An arrowhead whose first corner is convex, its notch at corner 1: a fan about corner
        // 0 would cover the notch (its triangles overlap, their areas summing past the
        // polygon's).
        let arrow = [
            DVec3::new(-1.0, -1.0, 0.0),
            DVec3::new(0.0, -0.2, 0.0),
            DVec3::new(1.0, -1.0, 0.0),
            DVec3::new(0.0, 1.0, 0.0),
        ];
        let t = triangulate(&arrow).unwrap();
        assert_eq!(t.len(), 2);
        let want = 0.5 * 2.0 * 2.0 - 0.5 * 2.0 * 0.8;
        // The triangles' unsigned areas sum to the polygon's: none overlaps another.
        let unsigned = |t: &[[usize; 3]]| {
            t.iter()
                .map(|&tri| area(&arrow, &[tri]).z.abs())
                .sum::<f64>()
        };
        assert!((unsigned(&t) - want).abs() < 1e-12, "{t:?}");
        // Negative control: the fan's do not (one triangle is the notch, wound backwards).
        assert!((unsigned(&[[0, 1, 2], [0, 2, 3]]) - want).abs() > 0.1);
        // Every triangle is wound as the polygon, in any plane and either way round.
        for normal in [
            DVec3::X,
            DVec3::NEG_Y,
            DVec3::new(0.3, -0.5, 0.8).normalize(),
        ] {
            let (a, b) = normal.any_orthonormal_pair();
            let placed: Vec<DVec3> = (arrow.iter())
                .map(|p| 3.0 * normal + p.x * a + p.y * b)
                .collect();
            for points in [placed.clone(), placed.into_iter().rev().collect()] {
                let t = triangulate(&points).unwrap();
                let whole = area(&points, &[[0, 1, 2], [0, 2, 3]]).normalize();
                for tri in &t {
                    assert!(area(&points, &[*tri]).dot(whole) > 0.0, "{tri:?}");
                }
                assert!((area(&points, &t).length() - want).abs() < 1e-12);
            }
        }
    }

    /// A corner on an edge (its turn rounds to ±1e-16) keeps the fan; so do faces a centimetre
    /// across far from the origin, where absolute coordinates would cancel the normal.
    #[test]
    fn a_straight_corner_and_a_far_face_keep_their_fan() {
        let t_junction = [
            DVec3::new(-3.98, -2.51, 0.0),
            DVec3::new(-2.4075, -2.1125, 0.0),
            DVec3::new(2.31, -0.92, 0.0),
            DVec3::new(4.16, 2.66, 0.0),
        ];
        assert_eq!(triangulate(&t_junction).unwrap(), [[0, 1, 2], [0, 2, 3]]);
        let far = DVec3::new(5e5, 4e6, 100.0);
        let square: Vec<DVec3> = [[0.0, 0.0], [0.01, 0.0], [0.01, 0.01], [0.0, 0.01]]
            .iter()
            .map(|&[x, y]| far + DVec3::new(x, y, 0.0))
            .collect();
        assert_eq!(triangulate(&square).unwrap(), [[0, 1, 2], [0, 2, 3]]);
        // The arrowhead there, a centimetre across, is still clipped inside its outline.
        let arrow: Vec<DVec3> = [[-0.01, -0.01], [0.0, -0.002], [0.01, -0.01], [0.0, 0.01]]
            .iter()
            .map(|&[x, y]| far + DVec3::new(x, y, 0.0))
            .collect();
        let t = triangulate(&arrow).unwrap();
        for tri in &t {
            assert!(area(&arrow, &[*tri]).z > 0.0, "{t:?}");
        }
        assert!((area(&arrow, &t).z - 1.2e-4).abs() < 1e-9, "{t:?}");
    }

    #[test]
    fn a_comb_is_clipped_into_its_teeth() {
        // A comb of five teeth: 12 corners, every other one concave.
        let mut comb = vec![DVec3::new(5.0, 0.0, 0.0), DVec3::new(5.0, 2.0, 0.0)];
        for k in (0..5).rev() {
            let x = k as f64;
            comb.push(DVec3::new(x + 0.5, 1.0, 0.0));
            comb.push(DVec3::new(x, 2.0, 0.0));
        }
        comb.push(DVec3::new(0.0, 0.0, 0.0));
        let t = triangulate(&comb).unwrap();
        assert_eq!(t.len(), comb.len() - 2);
        let want = 5.0 * 1.0 + 5.0 * 0.5;
        assert!((area(&comb, &t).z - want).abs() < 1e-12, "{t:?}");
        for tri in &t {
            assert!(area(&comb, &[*tri]).z > 0.0);
        }
        // A polygon that crosses itself has no ears left at some point: for a fan.
        let crossed = [
            DVec3::ZERO,
            DVec3::new(2.0, 2.0, 0.0),
            DVec3::new(2.0, 0.0, 0.0),
            DVec3::new(0.0, 2.0, 0.0),
            DVec3::new(1.0, 3.0, 0.0),
            DVec3::new(-1.0, 1.0, 0.0),
        ];
        assert!(triangulate(&crossed).is_none());
    }
}
