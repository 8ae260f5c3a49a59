//! traco's binned-SAH BVH builder against the `obvhs` crate's PLOC builders, on tori of 10,000 to
//! 1,000,000 triangles: build time, SAH cost, and the time traco's own traversal takes through
//! each tree (the same f64 ray/triangle code, so only the tree differs).
//!
//!     cargo run --release --example bvh_builders
//!
//! obvhs builds single-threaded here (its `parallel` feature is off), as traco's builder does.

use glam::DVec3;
use std::time::{Duration, Instant};
use traco::bvh::BvhNode;
use traco::cpu::traverse::{intersect_mesh, new_bvh_stack};
use traco::geometry::Aabb;
use traco::scene::{procedural, Mesh};

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

fn timed<T>(runs: usize, mut f: impl FnMut() -> T) -> (f64, T) {
    let mut out = None;
    let times = (0..runs)
        .map(|_| {
            let start = Instant::now();
            out = Some(f());
            start.elapsed().as_secs_f64()
        })
        .collect();
    (median(times), out.unwrap())
}

fn half_area(min: DVec3, max: DVec3) -> f64 {
    let e = (max - min).max(DVec3::ZERO);
    e.x * e.y + e.y * e.z + e.z * e.x
}

/// Expected cost of a random ray through the tree (MacDonald & Booth): each node's surface area
/// relative to the root's, one unit per interior node and one per triangle of a leaf.
fn sah_cost(nodes: &[BvhNode]) -> f64 {
    let root = half_area(nodes[0].min, nodes[0].max);
    nodes
        .iter()
        .map(|n| half_area(n.min, n.max) / root * if n.count > 0 { n.count as f64 } else { 1.0 })
        .sum()
}

/// obvhs's tree in traco's layout: the same node order (children at `first_index` and the next),
/// triangles stored in its leaf order. Its f32 boxes are grown by a few ulps to hold the f64
/// triangles.
fn from_obvhs(bvh: &obvhs::bvh2::Bvh2, positions: &[DVec3], triangles: &[[u32; 3]]) -> Mesh {
    let grow = |v: glam_obvhs::Vec3A, s: f64| {
        let d = DVec3::new(v.x as f64, v.y as f64, v.z as f64);
        d + s * (d.abs() * 1e-6 + 1e-9)
    };
    let nodes = bvh
        .nodes
        .iter()
        .map(|n| BvhNode {
            min: grow(n.aabb.min, -1.0),
            max: grow(n.aabb.max, 1.0),
            start: n.first_index,
            count: n.prim_count,
        })
        .collect();
    let stored = bvh
        .primitive_indices
        .iter()
        .map(|&i| triangles[i as usize])
        .collect();
    Mesh::with_bvh("torus", positions.to_vec(), stored, nodes)
        .unwrap_or_else(|e| panic!("obvhs's tree does not hold the torus: {e}"))
}

/// Seconds for `rays` rays from a sphere around the torus towards points near it.
fn trace_seconds(mesh: &Mesh, rays: u32) -> (f64, u32) {
    let mut stack = new_bvh_stack();
    timed(5, || {
        let mut hits = 0;
        for i in 0..rays {
            let h = |k: u32| {
                traco::cpu::sampler::unit_f32(traco::cpu::sampler::random_u32(i, k, 1, 0)) as f64
            };
            let origin = DVec3::new(h(0) - 0.5, h(1) - 0.5, h(2) - 0.5).normalize_or_zero() * 4.0;
            let target = DVec3::new(h(3) - 0.5, h(4) - 0.5, (h(5) - 0.5) * 0.4) * 2.4;
            let hit = intersect_mesh(
                mesh,
                origin,
                target - origin,
                f64::INFINITY,
                true,
                &mut stack.mesh,
            );
            hits += hit.is_some() as u32;
        }
        hits
    })
}

fn main() {
    let runs = 5;
    let rays = 200_000;
    println!(
        "| triangles | builder | build (s) | SAH cost | nodes | trace {rays} rays (s) | hits |"
    );
    println!("|---:|---|---:|---:|---:|---:|---:|");
    for (ring, tube) in [(100, 50), (316, 158), (1000, 500)] {
        let data = procedural::torus(ring, tube, false);
        let bounds = Aabb::of_triangles(&data.positions, &data.triangles);
        let (build, (nodes, order)) = timed(runs, || {
            traco::bvh::build(&bounds, traco::bvh::TRIANGLE_LEAVES)
        });
        let stored = order.iter().map(|&i| data.triangles[i as usize]).collect();
        let mesh = Mesh::with_bvh("torus", data.positions.clone(), stored, nodes)
            .expect("traco's own tree holds the torus");
        let n = mesh.triangles().len();
        let (trace, hits) = trace_seconds(&mesh, rays);
        println!(
            "| {n} | traco binned SAH | {build:.4} | {:.1} | {} | {trace:.3} | {hits} |",
            sah_cost(mesh.bvh()),
            mesh.bvh().len()
        );
        let tris: Vec<obvhs::triangle::Triangle> = data
            .triangles
            .iter()
            .map(|t| {
                let [v0, v1, v2] = t.map(|v| {
                    let p = data.positions[v as usize].as_vec3();
                    glam_obvhs::Vec3A::new(p.x, p.y, p.z)
                });
                obvhs::triangle::Triangle { v0, v1, v2 }
            })
            .collect();
        for (name, params) in [
            (
                "obvhs fastest_build",
                obvhs::BvhBuildParams::fastest_build(),
            ),
            ("obvhs medium_build", obvhs::BvhBuildParams::medium_build()),
            (
                "obvhs very_slow_build",
                obvhs::BvhBuildParams::very_slow_build(),
            ),
        ] {
            // Spatial pre-splits duplicate triangles; traco stores each once.
            let params = obvhs::BvhBuildParams {
                pre_split: false,
                max_prims_per_leaf: 4,
                ..params
            };
            let (build, bvh) = timed(runs, || {
                let mut core_time = Duration::ZERO;
                obvhs::bvh2::builder::build_bvh2_from_tris(&tris, params, &mut core_time)
            });
            let theirs = from_obvhs(&bvh, &data.positions, &data.triangles);
            let (trace, hits) = trace_seconds(&theirs, rays);
            println!(
                "| {n} | {name} | {build:.4} | {:.1} | {} | {trace:.3} | {hits} |",
                sah_cost(theirs.bvh()),
                theirs.bvh().len()
            );
        }
    }
}
