//! Meshes made from a formula instead of a file: a subdivided icosphere and a torus, for scenes
//! that need many triangles at a fixed screen coverage (the scaling and robustness suites).

use glam::DVec3;
use std::collections::HashMap;

/// The deepest subdivision accepted: 20·4⁸ = 1,310,720 triangles.
pub const MAX_ICOSPHERE_SUBDIVISIONS: u32 = 8;

/// A unit sphere about the origin: an icosahedron whose faces are split in four `subdivisions`
/// times, new vertices pushed onto the sphere. 20·4^subdivisions triangles, wound outwards;
/// with `smooth`, each vertex's normal is its position.
pub fn icosphere(subdivisions: u32, smooth: bool) -> super::mesh::ObjData {
    let t = (1.0 + 5f64.sqrt()) / 2.0;
    let mut positions: Vec<DVec3> = [
        [-1.0, t, 0.0],
        [1.0, t, 0.0],
        [-1.0, -t, 0.0],
        [1.0, -t, 0.0],
        [0.0, -1.0, t],
        [0.0, 1.0, t],
        [0.0, -1.0, -t],
        [0.0, 1.0, -t],
        [t, 0.0, -1.0],
        [t, 0.0, 1.0],
        [-t, 0.0, -1.0],
        [-t, 0.0, 1.0],
    ]
    .iter()
    .map(|&p| DVec3::from_array(p).normalize())
    .collect();
    let mut triangles: Vec<[u32; 3]> = vec![
        [0, 11, 5],
        [0, 5, 1],
        [0, 1, 7],
        [0, 7, 10],
        [0, 10, 11],
        [1, 5, 9],
        [5, 11, 4],
        [11, 10, 2],
        [10, 7, 6],
        [7, 1, 8],
        [3, 9, 4],
        [3, 4, 2],
        [3, 2, 6],
        [3, 6, 8],
        [3, 8, 9],
        [4, 9, 5],
        [2, 4, 11],
        [6, 2, 10],
        [8, 6, 7],
        [9, 8, 1],
    ];
    for _ in 0..subdivisions {
        // Each edge's midpoint is made once, so that neighbouring faces share it exactly.
        let mut midpoints: HashMap<(u32, u32), u32> = HashMap::new();
        let mut midpoint = |a: u32, b: u32, positions: &mut Vec<DVec3>| {
            *midpoints.entry((a.min(b), a.max(b))).or_insert_with(|| {
                let m = ((positions[a as usize] + positions[b as usize]) * 0.5).normalize();
                positions.push(m);
                positions.len() as u32 - 1
            })
        };
        let mut next = Vec::with_capacity(triangles.len() * 4);
        for [a, b, c] in triangles {
            let ab = midpoint(a, b, &mut positions);
            let bc = midpoint(b, c, &mut positions);
            let ca = midpoint(c, a, &mut positions);
            next.extend([[a, ab, ca], [b, bc, ab], [c, ca, bc], [ab, bc, ca]]);
        }
        triangles = next;
    }
    super::mesh::ObjData {
        normals: smooth.then(|| positions.clone()),
        positions,
        uvs: None,
        triangles,
    }
}

/// The most triangles a torus may have: 2·ring·tube ≤ 16,777,216 (the 10-million-triangle scale
/// scene fits).
pub const MAX_TORUS_TRIANGLES: u64 = 1 << 24;
/// What building a torus's mesh and its BVH takes at its peak, in bytes a triangle, measured
/// with `traco check scenes/scale/torus-10m.toml`: 177 resident, but under `ulimit -v` it needs
/// 1.9–2.0 GB of address space for ten million (the parallel build's threads and scratch).
pub const BUILD_BYTES_PER_TRIANGLE: u64 = 210;
/// The tube's radius; the ring's is 1.
pub const TORUS_TUBE_RADIUS: f64 = 0.4;

/// A torus about the z axis, ring radius 1 and tube radius 0.4: `ring` segments around the axis,
/// `tube` around the tube, each quad split in two: exactly 2·ring·tube triangles, wound outwards,
/// so any count from 18 up is reached to within a few percent. With `smooth`, normals point
/// away from the ring's centre line.
pub fn torus(ring: u32, tube: u32, smooth: bool) -> super::mesh::ObjData {
    let (ring_f, tube_f) = (ring as f64, tube as f64);
    let mut positions = Vec::with_capacity((ring * tube) as usize);
    let mut normals = Vec::with_capacity(positions.capacity());
    for i in 0..ring {
        let (su, cu) = (std::f64::consts::TAU * i as f64 / ring_f).sin_cos();
        for j in 0..tube {
            let (sv, cv) = (std::f64::consts::TAU * j as f64 / tube_f).sin_cos();
            let n = DVec3::new(cv * cu, cv * su, sv);
            positions.push(DVec3::new(cu, su, 0.0) + TORUS_TUBE_RADIUS * n);
            normals.push(n);
        }
    }
    let index = |i: u32, j: u32| (i % ring) * tube + (j % tube);
    let mut triangles = Vec::with_capacity(2 * (ring * tube) as usize);
    for i in 0..ring {
        for j in 0..tube {
            let (a, b, c, d) = (
                index(i, j),
                index(i + 1, j),
                index(i + 1, j + 1),
                index(i, j + 1),
            );
            triangles.push([a, b, c]);
            triangles.push([a, c, d]);
        }
    }
    super::mesh::ObjData {
        normals: smooth.then_some(normals),
        positions,
        uvs: None,
        triangles,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_torus_is_closed_outward_and_on_its_surface() {
        for (ring, tube) in [(3, 3), (25, 20), (64, 9)] {
            let m = torus(ring, tube, true);
            assert_eq!(m.triangles.len(), 2 * (ring * tube) as usize);
            let mut edges = std::collections::HashSet::new();
            for t in &m.triangles {
                for k in 0..3 {
                    assert!(edges.insert((t[k], t[(k + 1) % 3])), "edge used twice");
                }
            }
            assert!(edges.iter().all(|&(a, b)| edges.contains(&(b, a))), "open");
            let normals = m.normals.as_ref().unwrap();
            for t in &m.triangles {
                let [a, b, c] = t.map(|i| m.positions[i as usize]);
                let n = t.map(|i| normals[i as usize]);
                assert!(
                    (b - a).cross(c - a).dot(n[0] + n[1] + n[2]) > 0.0,
                    "wound inwards"
                );
            }
            for p in &m.positions {
                // Distance from the ring's centre line is the tube radius.
                let ring_point = DVec3::new(p.x, p.y, 0.0).normalize();
                assert!(((*p - ring_point).length() - TORUS_TUBE_RADIUS).abs() < 1e-15);
            }
        }
    }

    #[test]
    fn an_icosphere_is_closed_outward_and_on_the_unit_sphere() {
        for s in 0..4 {
            let m = icosphere(s, false);
            assert_eq!(m.triangles.len(), 20 * 4usize.pow(s));
            // Euler: V − E + F = 2 for a closed genus-0 surface, E = 3F/2.
            let f = m.triangles.len() as i64;
            assert_eq!(m.positions.len() as i64 - 3 * f / 2 + f, 2);
            // Every edge is used once in each direction: closed and consistently wound.
            let mut edges = std::collections::HashSet::new();
            for t in &m.triangles {
                for k in 0..3 {
                    assert!(edges.insert((t[k], t[(k + 1) % 3])), "edge used twice");
                }
            }
            assert!(edges.iter().all(|&(a, b)| edges.contains(&(b, a))));
            for t in &m.triangles {
                let [a, b, c] = t.map(|i| m.positions[i as usize]);
                assert!((b - a).cross(c - a).dot(a + b + c) > 0.0, "wound inwards");
            }
            assert!(m.positions.iter().all(|p| (p.length() - 1.0).abs() < 1e-15));
        }
    }
}
