//! Every kernel function has its CPU twin of the same name, in the same order, or is listed
//! with the reason it has none: the ports are kept side by side, file by file.

use super::kernel::MODULES;

/// Each WGSL file and its CPU port, and the GPU-only files.
const PORTS: [(&str, Option<&str>); 18] = [
    ("layout.wgsl", None),
    ("sampler.wgsl", Some(include_str!("../cpu/sampler.rs"))),
    ("camera.wgsl", Some(include_str!("../cpu/camera.rs"))),
    ("offset.wgsl", Some(include_str!("../cpu/offset.rs"))),
    ("shapes.wgsl", Some(include_str!("../cpu/shapes.rs"))),
    ("traverse.wgsl", Some(include_str!("../cpu/traverse.rs"))),
    ("mesh_walks.wgsl", None),
    ("ray_query.wgsl", None),
    ("no_ray_query.wgsl", None),
    ("shadows.wgsl", Some(include_str!("../cpu/shadows.rs"))),
    ("surface.wgsl", Some(include_str!("../cpu/surface.rs"))),
    ("texture.wgsl", Some(include_str!("../cpu/texture.rs"))),
    ("shade.wgsl", Some(include_str!("../cpu/shade.rs"))),
    ("trace.wgsl", Some(include_str!("../cpu/trace.rs"))),
    ("counters.wgsl", None),
    ("counters_subgroup.wgsl", None),
    ("render.wgsl", Some(include_str!("../cpu/render.rs"))),
    ("probe.wgsl", None),
];

/// Functions with no twin of the same name on the other side, and why.
const UNPAIRED: [(&str, &str); 51] = [
    (
        "loops_bound",
        "hit_bound by the scene's order for the kernel's per-kind loops; the CPU's instances keep that order",
    ),
    (
        "far_factor",
        "a constant's formula: the kernel's FAR_FACTOR is generated from it (interface.rs)",
    ),
    (
        "offset_near_origin",
        "the CPU's step near the origin scaled with a tiny scene; the kernel works in a view frame near size 1",
    ),
    (
        "roots",
        "sphere_roots' formula, which the CPU also applies to a direction scaled to unit size (f64's squares near its limits)",
    ),
    (
        "unit_sphere_roots",
        "sphere_roots at unit size, out of line: the kernel's inputs are bounded (1e18)",
    ),
    (
        "lesser",
        "WGSL's min is the hardware's; Rust's f64::min tests for NaN",
    ),
    ("greater", "WGSL's max; see lesser"),
    (
        "leaving",
        "Surface's above and below: the CPU makes the side not facing the ray on demand",
    ),
    (
        "triangle_pair",
        "triangle_watertight of two triangles in SSE2's lanes; a GPU's lanes are pixels",
    ),
    ("leaf_hits", "the kernel's loops over a leaf's triangles"),
    (
        "start",
        "a thread's workspace seeded with a camera ray: render.wgsl's push_camera_ray",
    ),
    (
        "lanes",
        "an SSE2 register's two f64s, for triangle_pair and sibling_entries",
    ),
    (
        "origin_on_side",
        "the kernel's lines making above and below",
    ),
    (
        "sibling_entries",
        "node_entry of two siblings in SSE2's lanes; a GPU's lanes are pixels",
    ),
    (
        "levels",
        "the adaptive sampler's levels, for the host's passes (gpu/plan.rs)",
    ),
    (
        "level_strata",
        "a level's adaptive_stratum in one go: the kernel traces a sample per invocation",
    ),
    (
        "of",
        "SamplerSettings::of: the kernel reads the same settings from params",
    ),
    (
        "offset_f64",
        "per component: the kernel offsets a vec3 at once",
    ),
    ("offset_f32", "per component, for offset_ray_origin_f32"),
    (
        "offset_ray_origin_f32",
        "the f32 twin that tests compare the kernel's bits with",
    ),
    (
        "offset_from_terms_f32",
        "the f32 twin that tests compare the kernel's bits with",
    ),
    ("flushed", "a device that flushes subnormals does it unasked"),
    ("power_of_two_near", "shared with the host: src/geometry.rs"),
    ("axis_vector", "one-hot axes: the CPU indexes components"),
    ("max_axis", "src/geometry.rs"),
    ("transform_point", "glam's DAffine3::transform_point3"),
    ("transform_vector", "glam's DAffine3::transform_vector3"),
    (
        "uses_tlas",
        "Scene::uses_tlas, and on the GPU plan::uses_tlas",
    ),
    ("next_up", "f64::next_up"),
    ("tlas_push", "push_ordered"),
    ("bvh_push", "push_ordered"),
    ("push_ordered", "the kernel's tlas_push and bvh_push"),
    ("new_bvh_stack", "the kernel's stacks are private arrays"),
    ("take_nearest", "inline in the CPU's intersect_instance"),
    ("mesh_triangle", "inline in the CPU's triangle loops"),
    ("load_node", "the CPU's nodes are BvhNode structs"),
    (
        "intersect_mesh_brute_force",
        "the reference that BVH traversal is tested against",
    ),
    ("kt_power", "f64::powi in instance_transmittance"),
    (
        "mesh_transmittance",
        "a match arm of the CPU's instance_transmittance",
    ),
    (
        "crossing_factor",
        "inline in the CPU's instance_transmittance",
    ),
    (
        "inside_segment",
        "a closure in the CPU's instance_transmittance",
    ),
    ("normal_to_world", "Transform::normal_to_world"),
    ("safe_normalize", "glam's normalize_or_zero"),
    (
        "new",
        "Workspace::new: the kernel's stack is a private array",
    ),
    (
        "stack_size",
        "the host sizes the kernel's STACK_SIZE with it",
    ),
    ("trace_ray", "merged into render.wgsl's loop over samples"),
    (
        "render_pixel",
        "one pixel for tests; the kernel runs one invocation per pixel",
    ),
    (
        "pixel",
        "a pixel's samples: the kernel's invocation (render)",
    ),
    ("push_camera_ray", "inline in the CPU's pixel loop"),
    ("texel", "Image::texel in src/scene/texture.rs"),
    ("count_loop", "lavapipe's loop budget: the CPU has none"),
];

/// The functions a file declares, in order, outside its tests.
fn functions(text: &str) -> Vec<String> {
    let code = text.split("#[cfg(test)]").next().unwrap();
    code.lines()
        .filter_map(|l| {
            let l = l.trim_start();
            let l = ["pub(crate) ", "pub(super) ", "pub "]
                .iter()
                .find_map(|p| l.strip_prefix(p))
                .unwrap_or(l);
            l.strip_prefix("const ").unwrap_or(l).strip_prefix("fn ")
        })
        .filter_map(|l| l.split(['(', '<']).next())
        .map(str::to_string)
        .collect()
}

#[test]
fn every_kernel_function_has_its_cpu_twin_in_the_same_order() {
    assert_eq!(
        PORTS.map(|p| p.0),
        MODULES.map(|m| m.name),
        "PORTS lists every module"
    );
    let unpaired = |f: &String| UNPAIRED.iter().any(|(n, _)| n == f);
    let mut used = std::collections::BTreeSet::new();
    for (m, (_, rust)) in MODULES.iter().zip(PORTS) {
        let Some(rust) = rust else { continue };
        let (wgsl, cpu) = (functions(m.text), functions(rust));
        let shared: Vec<&String> = wgsl.iter().filter(|f| cpu.contains(f)).collect();
        assert!(
            !shared.is_empty(),
            "{} shares no function with its CPU port",
            m.name
        );
        let cpu_shared: Vec<&String> = cpu.iter().filter(|f| wgsl.contains(f)).collect();
        assert_eq!(
            shared, cpu_shared,
            "order of the functions in {} and its CPU port",
            m.name
        );
        for f in wgsl.iter().chain(&cpu) {
            if !(wgsl.contains(f) && cpu.contains(f)) {
                assert!(
                    unpaired(f),
                    "{f} ({}) has no twin and is not in UNPAIRED",
                    m.name
                );
                used.insert(f.clone());
            }
        }
    }
    for (name, _) in UNPAIRED {
        assert!(
            used.contains(name),
            "{name} is in UNPAIRED but has a twin or is gone"
        );
    }
}

#[test]
fn negative_control_a_function_without_a_twin_is_found() {
    let cpu = functions("pub fn a() {}\nfn b() {}\n#[cfg(test)]\nfn in_tests() {}\n");
    assert_eq!(cpu, ["a", "b"]);
    assert_eq!(functions("fn a(x: u32) {}\nfn c<T>() {}"), ["a", "c"]);
    assert_eq!(
        functions("pub(crate) fn d() {}\npub const fn e() {}\nconst F: u32 = 1;"),
        ["d", "e"]
    );
}
