//! The GPU path against the CPU reference, on whatever adapter is present (lavapipe in CI).
//! These tests fail, never skip, without an adapter: `./test.sh` installs lavapipe.

mod common;
use common::{cpu, gpu, load_small, scene, shipped_scenes};
use traco::compare::{compare, Tolerance};
use traco::gpu::adapter::AdapterFacts;
use traco::gpu::interface::Counter;
use traco::gpu::plan::{Batching, Plan};
use traco::gpu::{probe, tiles, upload::UploadedScene, Gpu};

fn device() -> std::sync::Arc<Gpu> {
    Gpu::get(None).unwrap_or_else(|e| panic!("{e}"))
}

#[test]
fn an_adapter_is_found() {
    let gpu = device();
    eprintln!(
        "GPU tests run on: {} ({:?})",
        gpu.info.name, gpu.info.backend
    );
    assert!(!traco::gpu::device::adapters().is_empty());
}

#[test]
fn every_shipped_scene_matches_the_cpu_reference() {
    for path in shipped_scenes() {
        let stem = path.file_stem().unwrap().to_string_lossy();
        if common::HARD.iter().any(|(name, _)| *name == stem) {
            continue; // checked with 4 samples and its own tolerance in tests/robustness.rs
        }
        let scene = load_small(&path, 160);
        let (reference, test) = (cpu(&scene), gpu(&scene));
        let c = compare(&reference, &test);
        eprintln!("{}: {c}", path.file_name().unwrap().to_string_lossy());
        assert_eq!(c.non_finite_test, 0, "{}", path.display());
        c.check(Tolerance::CROSS_PRECISION)
            .unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    }
}

#[test]
fn negative_control_a_moved_light_or_a_changed_material_is_rejected() {
    let path = common::repo().join("scenes/showcase.toml");
    let original = load_small(&path, 160);
    let reference = cpu(&original);
    let mut moved = original.clone();
    moved.lights[0].position.x += 0.5;
    let c = compare(&reference, &gpu(&moved));
    assert!(
        c.check(Tolerance::CROSS_PRECISION).is_err(),
        "moved light accepted: {c}"
    );
    let mut recoloured = original.clone();
    recoloured.materials[5].color.y *= 0.8; // gold
    let c = compare(&reference, &gpu(&recoloured));
    assert!(
        c.check(Tolerance::CROSS_PRECISION).is_err(),
        "changed material accepted: {c}"
    );
}

/// A light's range ends it alike on both paths, at any scale of the scene (the GPU path's view
/// frame scales the range with the positions), and the shadow rays beyond it are not traced.
#[test]
fn a_light_range_ends_the_light_alike_on_both_paths() {
    let at = |k: f64, range: Option<f64>| {
        let v = |x: f64, y: f64, z: f64| format!("[{:?}, {:?}, {:?}]", x * k, y * k, z * k);
        let range = range.map_or(String::new(), |r| format!("range = {r:?}\n"));
        scene(&format!(
            "[render]\nwidth = 64\nheight = 48\nambient_light = [0.2, 0.2, 0.2]\n\
             [camera]\nposition = {}\nlook_at = {}\n\
             [[lights]]\nposition = {}\nintensity = {:?}\nfalloff = \"inverse_square\"\n{range}\
             [[lights]]\nposition = {}\ncolor = [0.3, 0.3, 0.5]\n{range}\
             [materials.m]\ncolor = [0.8, 0.7, 0.6]\ndiffuse = 0.9\nspecular = 0.3\nshininess = 20\n\
             [[objects]]\ntype = \"plane\"\npoint = {}\nnormal = [0.0, 1.0, 0.0]\nmaterial = \"m\"\n\
             [[objects]]\ntype = \"sphere\"\ncenter = {}\nradius = {:?}\nmaterial = \"m\"\n",
            v(0.0, 3.0, 6.0),
            v(0.0, 0.0, 0.0),
            v(-1.0, 3.0, 0.0),
            12.0 * k * k,
            v(2.0, 1.0, 1.0),
            v(0.0, 0.0, 0.0),
            v(0.0, 1.0, 0.0),
            k
        ))
    };
    for k in [1.0, 1e-6, 1e6] {
        let ranged = at(k, Some(4.0 * k));
        let cpu_out = traco::render_cpu(&ranged, &Default::default(), &|_| {}).unwrap();
        let gpu_out = traco::gpu::render(&ranged, &Default::default(), &|_| {}).unwrap();
        let c = compare(&cpu_out.film, &gpu_out.film);
        c.check(Tolerance::CROSS_PRECISION)
            .unwrap_or_else(|e| panic!("scale {k}: {e}"));
        let unranged = traco::render_cpu(&at(k, None), &Default::default(), &|_| {}).unwrap();
        // The range ends the light inside the image: fewer shadow rays, the same on both paths.
        let shadow = (cpu_out.counts.shadow, gpu_out.counts.shadow);
        assert!(
            shadow.0 < unranged.counts.shadow * 9 / 10,
            "scale {k}: {shadow:?} shadow rays, {} without the range",
            unranged.counts.shadow
        );
        assert!(
            shadow.0.abs_diff(shadow.1) <= shadow.0 / 1000,
            "scale {k}: {shadow:?}"
        );
        // Negative control: the light without its range is another image.
        assert!(
            compare(&unranged.film, &gpu_out.film)
                .check(Tolerance::CROSS_PRECISION)
                .is_err(),
            "scale {k}"
        );
    }
    // Ranges beyond f32's normal numbers in the view frame: a tiny one darkens every point on
    // both paths, a huge one lights as no range does.
    let unranged = traco::render_cpu(&at(1.0, None), &Default::default(), &|_| {}).unwrap();
    for (range, lit) in [(1e-30, false), (1e-300, false), (1e30, true), (1e300, true)] {
        let s = at(1.0, Some(range));
        let (c, g) = (
            traco::render_cpu(&s, &Default::default(), &|_| {}).unwrap(),
            traco::gpu::render(&s, &Default::default(), &|_| {}).unwrap(),
        );
        compare(&c.film, &g.film)
            .check(Tolerance::CROSS_PRECISION)
            .unwrap_or_else(|e| panic!("range {range}: {e}"));
        let want = if lit { unranged.counts.shadow } else { 0 };
        assert_eq!(
            (c.counts.shadow, g.counts.shadow),
            (want, want),
            "range {range}"
        );
    }
    // On the CPU path at scales whose squares leave f64 (a light 1e155 away, or 1e-162): the
    // same points lit as at scale 1.
    let far = |k: f64| {
        scene(&format!(
            "[render]\nwidth = 32\nheight = 24\n\
             [camera]\nposition = [0.0, {:?}, {:?}]\nlook_at = [0.0, 0.0, 0.0]\n\
             [[lights]]\nposition = [{:?}, {:?}, 0.0]\nrange = {:?}\n\
             [materials.m]\ndiffuse = 0.9\n\
             [[objects]]\ntype = \"plane\"\npoint = [0.0, 0.0, 0.0]\nnormal = [0.0, 1.0, 0.0]\nmaterial = \"m\"\n",
            3.0 * k,
            6.0 * k,
            -k,
            3.0 * k,
            4.0 * k
        ))
    };
    let one = traco::render_cpu(&far(1.0), &Default::default(), &|_| {}).unwrap();
    assert!(one.counts.shadow > 0 && one.counts.shadow < 32 * 24);
    for k in [1e155, 1e-162] {
        let out = traco::render_cpu(&far(k), &Default::default(), &|_| {}).unwrap();
        assert_eq!(out.counts.shadow, one.counts.shadow, "scale {k}");
        compare(&one.film, &out.film)
            .check(Tolerance::CROSS_PRECISION)
            .unwrap_or_else(|e| panic!("scale {k}: {e}"));
    }
}

/// An error wgpu reports outside any error scope fails the check that finds it, not every later
/// render of the process, whose device is shared.
#[test]
fn a_gpu_error_fails_its_render_and_not_the_next() {
    // A device of its own (opened by the adapter's name), so that no other test sees the error.
    let name = device().info.name.clone();
    let gpu = Gpu::get(Some(&name)).unwrap();
    assert!(!std::sync::Arc::ptr_eq(&gpu, &device()));
    gpu.check().unwrap();
    // MAP_READ with STORAGE is invalid: a validation error no scope catches.
    let _invalid = gpu.device.create_buffer(&wgpu::BufferDescriptor {
        label: None,
        size: 16,
        usage: wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::STORAGE,
        mapped_at_creation: false,
    });
    let e = gpu.check().unwrap_err().to_string();
    assert!(e.starts_with("GPU error: "), "{e}");
    gpu.check().unwrap();
    let s = scene(&format!(
        "[render]\nwidth = 8\nheight = 6\n{}{}{}",
        common::camera("[0.0, 0.0, 3.0]", "[0.0, 0.0, 0.0]"),
        common::light("[1.0, 2.0, 3.0]"),
        common::sphere("[0.0, 0.0, 0.0]", "1.0")
    ));
    let options = traco::RenderOptions {
        adapter: Some(name),
        ..Default::default()
    };
    traco::gpu::render(&s, &options, &|_| {}).unwrap();
}

#[test]
fn sample_positions_match_the_cpu_bit_for_bit() {
    let gpu = device();
    for (sampler, samples, seed) in [
        ("uniform", 7, 3),
        ("stratified", 16, 11),
        ("grid", 9, 0),
        ("grid", 1, 0),
        ("adaptive", 16, 4),
        ("adaptive", 64, 5),
        ("adaptive", 144, 2),
    ] {
        let mut s = scene(&format!(
            "[render]\nsamples = {samples}\nsampler = \"{sampler}\"\nseed = {seed}\n[camera]\nposition = [0.0, 0.0, 1.0]\nlook_at = [0.0, 0.0, 0.0]\n"
        ));
        s.render.width = 4096;
        let pixels = 3000;
        let got = probe::sample_offsets(&gpu, &s.render, pixels).unwrap();
        let settings = traco::cpu::sampler::SamplerSettings::of(&s.render);
        for (i, g) in got.iter().enumerate() {
            let (p, k) = (i as u32 / samples, i as u32 % samples);
            let stratum = match settings.kind {
                traco::scene::SamplerKind::Adaptive => {
                    traco::cpu::sampler::adaptive_stratum(p, k, &settings)
                }
                _ => k,
            };
            let want = traco::cpu::sampler::sample_offset(p, stratum, &settings);
            assert_eq!(
                g.map(f32::to_bits),
                want.map(f32::to_bits),
                "{sampler}: pixel {p} sample {k}"
            );
        }
    }
}

/// The ray counters are 64-bit: a word and its carry. 64 invocations adding at once to a count
/// just below 2³² carry exactly once, whichever add passes it; the word keeps the rest.
#[test]
fn ray_counts_carry_past_two_to_the_thirty_two() {
    let gpu = device();
    let adds: Vec<u32> = (1..=64).map(|i| i * 1000 + i % 7).collect();
    let total: u64 = adds.iter().map(|&n| n as u64).sum();
    for start in [u32::MAX - 5, u32::MAX - 100_000, 0x8000_0000] {
        let (word, carry) = probe::carried_sum(&gpu, start, &adds).unwrap();
        let want = start as u64 + total;
        assert_eq!(
            (carry as u64) << 32 | word as u64,
            want,
            "from {start:#x}: word {word:#x}, carry {carry}"
        );
    }
    // Negative control: far from 2³² nothing carries, and the word is the plain sum.
    assert_eq!(
        probe::carried_sum(&gpu, 7, &adds).unwrap(),
        (7 + total as u32, 0)
    );
    // The readback joins them.
    let mut slot = [0u32; traco::gpu::interface::COUNTER_WORDS];
    slot[Counter::Shadow as usize] = 5;
    slot[Counter::ShadowCarry as usize] = 2;
    assert_eq!(Counter::Shadow.wide(&slot), (2 << 32) + 5);
    assert_eq!(Counter::NearLoopLimit.wide(&slot), 0);
}

#[test]
fn ray_offsets_match_the_cpu_f32_version_bit_for_bit() {
    let gpu = device();
    let mut cases = Vec::new();
    let mut h = 12345u32;
    let mut next = || {
        h = traco::cpu::sampler::hash_u32(h);
        h
    };
    for _ in 0..4096 {
        // Magnitudes from 1e-6 to 1e6 on both sides of the origin threshold, random normals.
        let p: [f32; 3] = std::array::from_fn(|_| {
            let e = (next() % 13) as i32 - 6;
            let m = traco::cpu::sampler::unit_f32(next()) * 2.0 - 1.0;
            m * 10f32.powi(e)
        });
        let n = glam::Vec3::from_array(std::array::from_fn(|_| {
            traco::cpu::sampler::unit_f32(next()) - 0.5
        }))
        .normalize_or(glam::Vec3::Y);
        cases.push([p, n.to_array(), [0.0; 3]]);
    }
    // Normals with components below 4/256 (moved by OFFSET_MIN_ULPS), subnormal (0 on a device
    // that flushes them) and zero, of either sign.
    for k in 0..256 {
        let p = cases[k][0];
        let sign = if k % 2 == 0 { 1.0 } else { -1.0 };
        let small = sign
            * if k % 16 == 5 {
                1e-40
            } else {
                (k as f32 + 1.0) * 6e-5
            };
        let n = [[1.0, small, 0.0], [small, -0.0, -1.0], [-small, 1.0, small]][k % 3];
        cases.push([
            p,
            glam::Vec3::from_array(n).normalize().to_array(),
            [0.0; 3],
        ]);
    }
    // Terms from 1/16 to 64 times each coordinate, of random significands (offset_from_terms steps
    // by their ULPs above OFFSET_TERMS_RATIO times it, off the absolute step's region), and 0.
    for k in 0..1024 {
        let [p, n, _] = cases[k];
        let terms = p.map(|x| {
            let m = 1.0 + traco::cpu::sampler::unit_f32(next());
            x.abs() * m * 2f32.powi((next() % 10) as i32 - 4)
        });
        cases.push([p, n, if k % 64 == 0 { [0.0; 3] } else { terms }]);
    }
    let got = probe::offsets(&gpu, &cases).unwrap();
    let plain = |[p, n, _]: [[f32; 3]; 3]| traco::cpu::offset::offset_ray_origin_f32(p, n);
    let mut by_terms = 0;
    for (&[p, n, terms], g) in cases.iter().zip(&got) {
        let want = traco::cpu::offset::offset_from_terms_f32(p, n, terms);
        by_terms += (want != plain([p, n, terms])) as usize;
        assert_eq!(
            g.map(f32::to_bits),
            want.map(f32::to_bits),
            "p {p:?} n {n:?} terms {terms:?}"
        );
    }
    assert!(by_terms > 100, "{by_terms} cases stepped by their terms");
}

/// ≥ 10,000 instances, and a ≥ 100,000-triangle mesh instanced several times, on both paths.
#[test]
fn large_buffers_render_the_same_on_both_paths() {
    let mut text = String::from(
        "[render]\nwidth = 40\nheight = 30\nsamples = 1\nbackground = [0.1, 0.1, 0.1]\nambient_light = [0.2, 0.2, 0.2]\n\
         [camera]\nposition = [0.0, 30.0, 60.0]\nlook_at = [0.0, 0.0, 0.0]\nfov = 60.0\n\
         [[lights]]\nposition = [10.0, 40.0, 30.0]\n[materials.a]\ncolor = [0.9, 0.4, 0.3]\nambient = 0.3\n\
         [materials.b]\ncolor = [0.3, 0.5, 0.9]\nambient = 0.3\nspecular = 0.5\n",
    );
    // A 100 × 100 grid of small spheres.
    for i in 0..10_000 {
        let (x, z) = ((i % 100) as f64 * 0.8 - 40.0, (i / 100) as f64 * 0.8 - 40.0);
        text += &format!(
            "[[objects]]\ntype = \"sphere\"\ncenter = [{x}, 0.0, {z}]\nradius = 0.3\nmaterial = \"{}\"\n",
            if i % 3 == 0 { "a" } else { "b" }
        );
    }
    // A 224 × 224-cell height field: 100,352 triangles, instanced three times.
    let n = 224;
    let mut positions = Vec::new();
    for j in 0..=n {
        for i in 0..=n {
            let (u, v) = (i as f64 / n as f64, j as f64 / n as f64);
            positions.push(format!(
                "[{:.5}, {:.5}, {:.5}]",
                u * 8.0 - 4.0,
                0.5 * ((u * 19.0).sin() * (v * 13.0).cos()),
                v * 8.0 - 4.0
            ));
        }
    }
    let mut tris = Vec::new();
    for j in 0..n {
        for i in 0..n {
            let a = j * (n + 1) + i;
            tris.push(format!("[{a}, {}, {}]", a + n + 1, a + 1));
            tris.push(format!("[{}, {}, {}]", a + 1, a + n + 1, a + n + 2));
        }
    }
    text += &format!(
        "[meshes.field]\npositions = [{}]\ntriangles = [{}]\n",
        positions.join(","),
        tris.join(",")
    );
    for (k, x) in [-14.0, 0.0, 14.0].iter().enumerate() {
        text += &format!(
            "[[objects]]\ntype = \"mesh\"\nmesh = \"field\"\nmaterial = \"b\"\ntransform = [{{ rotate_y = {} }}, {{ translate = [{x}, 3.0, 10.0] }}]\n",
            k * 40
        );
    }
    let s = scene(&text);
    assert_eq!(s.instances.len(), 10_003);
    assert!(s.meshes[0].triangles().len() >= 100_000);
    let c = compare(&cpu(&s), &gpu(&s));
    eprintln!("stress: {c}");
    c.check(Tolerance::CROSS_PRECISION).unwrap();
}

#[test]
fn every_specialised_kernel_renders_what_the_generic_kernel_renders() {
    let generic = traco::RenderOptions {
        specialize: false,
        ..Default::default()
    };
    for path in shipped_scenes() {
        let deep = load_small(&path, 96);
        // At depth 0 the specialised kernel drops reflection and refraction but keeps the
        // shadows through glass.
        let mut flat = deep.clone();
        flat.render.max_depth = 0;
        for (scene, depth) in [(deep, "its depth"), (flat, "depth 0")] {
            let a = gpu(&scene);
            let b = traco::gpu::render(&scene, &generic, &|_| {}).unwrap().film;
            let c = compare(&a, &b);
            // The same f32 arithmetic in both: any difference is a specialisation bug.
            assert_eq!(
                c.within,
                a.pixels.len(),
                "{} at {depth}: {c}",
                path.display()
            );
            assert!(c.max_linear < 1e-5, "{} at {depth}: {c}", path.display());
        }
    }
}

/// The accumulator holds one tile, so an image whose whole accumulator would exceed the largest
/// storage buffer (128 MiB on lavapipe: 8,388,608 pixels) still renders, and matches the CPU.
#[test]
fn an_image_beyond_one_storage_buffer_renders() {
    let limit = device().limits.max_storage_buffer_binding_size / 16;
    let mut s = scene(
        &("[render]\nsampler = \"grid\"\n".to_string()
            + &common::camera("[0.0, 0.0, 4.0]", "[0.0, 0.0, 0.0]")
            + &common::light("[2.0, 3.0, 4.0]")
            + &common::sphere("[0.0, 0.0, 0.0]", "1.0")),
    );
    s.render.width = 4200;
    s.render.height = (limit / 4200 + 1).min(16384) as u32;
    assert!(s.render.width as u64 * s.render.height as u64 > limit);
    let c = compare(&cpu(&s), &gpu(&s));
    eprintln!("{}x{}: {c}", s.render.width, s.render.height);
    c.check(Tolerance::CROSS_PRECISION).unwrap();
}

/// Many samples of a mesh-heavy scene in one invocation run into lavapipe's loop budget: every
/// camera ray must still be traced, no batch may need rendering again, and the image must
/// match the CPU's.
#[test]
fn sixty_four_samples_of_a_mesh_heavy_scene_are_all_traced() {
    let mut s = load_small(&common::repo().join("scenes/instancing.toml"), 160);
    s.render.samples = 64;
    let out = traco::gpu::render(&s, &traco::RenderOptions::default(), &|_| {}).unwrap();
    let pixels = s.render.width as u64 * s.render.height as u64;
    assert_eq!(out.counts.camera, pixels * 64);
    // The batches are sized from the kernel's own count of loop iterations: one that falls
    // short of what lavapipe counts loses samples, which costs a whole batch again.
    assert_eq!(out.rerendered_batches, 0, "batches sized too large");
    let c = compare(&cpu(&s), &out.film);
    eprintln!("instancing at 64 spp: {c}");
    c.check(Tolerance::CROSS_PRECISION).unwrap();
}

/// Ray counts summed over subgroups (lavapipe has them, in subgroups of 8) are the counts of one
/// atomic per invocation, and the CPU's to within the f32 decisions at edges.
#[test]
fn ray_counts_are_the_same_with_and_without_subgroups() {
    assert!(
        device().subgroups,
        "{} offers no subgroup operations",
        device().info.name
    );
    for name in ["showcase", "instancing"] {
        let s = load_small(&common::repo().join(format!("scenes/{name}.toml")), 64);
        let summed = traco::gpu::render(&s, &traco::RenderOptions::default(), &|_| {}).unwrap();
        let atomic = traco::RenderOptions {
            subgroups: false,
            ..Default::default()
        };
        let each = traco::gpu::render(&s, &atomic, &|_| {}).unwrap();
        assert_eq!(summed.counts, each.counts, "{name}");
        assert_eq!(
            common::differing_pixels(&summed.film, &each.film),
            0,
            "{name}"
        );
        let reference = traco::render_cpu(&s, &Default::default(), &|_| {})
            .unwrap()
            .counts;
        eprintln!("{name}: gpu {:?}, cpu {reference:?}", summed.counts);
        assert_eq!(summed.counts.camera, reference.camera, "{name}");
        for (gpu, cpu) in [
            (summed.counts.shadow, reference.shadow),
            (summed.counts.secondary, reference.secondary),
        ] {
            assert!(
                gpu.abs_diff(cpu) * 100 <= cpu,
                "{name}: {gpu} against {cpu}"
            );
        }
    }
}

#[test]
fn the_top_level_bvh_renders_what_brute_force_renders() {
    let mut crowd = common::crowd();
    crowd.render.width = 96;
    crowd.render.height = 96;
    let instancing = load_small(&common::repo().join("scenes/instancing.toml"), 96);
    for (name, scene) in [("crowd", crowd), ("instancing", instancing)] {
        assert!(
            traco::gpu::plan::uses_tlas(&scene, &AdapterFacts::of(&device())),
            "{name} must use the top-level BVH"
        );
        let mut brute = scene.clone();
        brute.render.bvh = false;
        let (tree, all) = (gpu(&scene), gpu(&brute));
        let differ = common::differing_pixels(&tree, &all);
        assert_eq!(differ, 0, "{name}: {differ} pixels differ without the BVHs");
        let c = compare(&cpu(&scene), &tree);
        eprintln!("{name}: {c}");
        c.check(Tolerance::CROSS_PRECISION)
            .unwrap_or_else(|e| panic!("{name}: {e}"));
    }
}

/// Vertices and triangles larger than one storage binding are bound in parts: with parts of
/// 4 KiB the showcase (per-kind loops) splits both arrays, and with 1 KiB the instancing scene
/// (top-level BVH) its vertices and nodes; each renders exactly what one binding each renders.
#[test]
fn vertex_and_triangle_arrays_split_across_bindings_render_the_same() {
    let size = |a: &[[f32; 4]]| std::mem::size_of_val(a);
    for (name, part) in [("showcase", 4096), ("instancing", 1024)] {
        let s = load_small(&common::repo().join(format!("scenes/{name}.toml")), 64);
        let packed = traco::gpu::pack::pack(
            &s,
            traco::gpu::plan::uses_tlas(&s, &AdapterFacts::of(&device())),
        );
        assert!(
            size(&packed.arrays.geometry) > 2 * part,
            "{name}: geometry in 3 or more parts"
        );
        if name == "showcase" {
            assert!(std::mem::size_of_val(packed.arrays.triangles.as_slice()) > part);
        }
        let split = traco::RenderOptions {
            part_limit: Some(part as u64),
            ..Default::default()
        };
        let parts = traco::gpu::render(&s, &split, &|_| {}).unwrap().film;
        let differ = common::differing_pixels(&gpu(&s), &parts);
        assert_eq!(differ, 0, "{name}: {differ} pixels differ when split");
    }
}

/// What follows the adapter must change speed only: the same frame through the top-level BVH
/// and through the unrolled per-kind loops, its samples batched as for lavapipe's loop budget
/// (one, then as many as fit; the adaptive sampler's refining passes: all at once) and as
/// elsewhere (one sample, then batches from the measured time), gives the same bits.
#[test]
fn the_tree_or_the_loops_and_any_batching_give_the_same_bits() {
    let gpu = device();
    // 20 spheres and boxes, some of them glass, in front of a wall.
    let mut text = "[render]\nwidth = 48\nheight = 36\nsamples = 16\n".to_string()
        + &common::camera("[0.0, 0.0, 9.0]", "[0.0, 0.0, 0.0]")
        + &common::light("[3.0, 4.0, 8.0]")
        + "[materials.glass]\ntransmission = 0.8\n[materials.mirror]\nreflection = 0.5\n\
           [[objects]]\ntype = \"plane\"\npoint = [0.0, 0.0, -3.0]\nnormal = [0.0, 0.0, 1.0]\n";
    for i in 0..20 {
        let (x, y) = ((i % 5) as f64 - 2.0, (i / 5) as f64 - 1.5);
        let material = ["glass", "mirror"][i % 2];
        text += &if i % 3 == 0 {
            format!("[[objects]]\ntype = \"box\"\nmin = [{x:?}, {y:?}, -0.4]\nmax = [{:?}, {:?}, 0.4]\nmaterial = \"{material}\"\n", x + 0.7, y + 0.7)
        } else {
            format!("[[objects]]\ntype = \"sphere\"\ncenter = [{x:?}, {y:?}, 0.0]\nradius = 0.45\nmaterial = \"{material}\"\n")
        };
    }
    let scene = scene(&text);
    let render = |scene: &traco::Scene, tlas_above: u32, batching: Batching| {
        let facts = AdapterFacts {
            tlas_above,
            loop_budget: batching == Batching::Lavapipe,
            cpu_based: batching != Batching::Timed,
            ..AdapterFacts::of(&gpu)
        };
        let plan = Plan::new(scene, &Default::default(), &facts).unwrap();
        assert_eq!(plan.batching, batching);
        assert_eq!(
            traco::gpu::plan::uses_tlas(scene, &facts),
            tlas_above < 20,
            "tlas_above {tlas_above}"
        );
        let uploaded = UploadedScene::new(&gpu, &plan).unwrap();
        let start = std::time::Instant::now();
        if scene.render.sampler == traco::scene::SamplerKind::Adaptive {
            let batches = tiles::Batches::new(&gpu, &uploaded, &plan, start, &|_| {});
            traco::gpu::adaptive::render(batches).unwrap()
        } else {
            tiles::render(&gpu, &uploaded, &plan, start, &|_| {}).unwrap()
        }
    };
    // The kernel counts its loops only where lavapipe's budget needs the count (Mesa below 25).
    let (with, without) = (
        render(&scene, 32, Batching::Lavapipe).most_iterations,
        render(&scene, 32, Batching::Timed).most_iterations,
    );
    assert!(with > 20, "{with} loop iterations a sample");
    assert_eq!(without, 0, "counted without a loop budget");
    // The loops with lavapipe's batches, then every other way: the same bits.
    let same_every_way = |scene: &traco::Scene, what: &str| {
        let loops = render(scene, 32, Batching::Lavapipe).film;
        let others = [
            (32, Batching::Cpu),
            (32, Batching::Timed),
            (12, Batching::Lavapipe),
            (12, Batching::Timed),
        ];
        for (tlas_above, batching) in others {
            let other = render(scene, tlas_above, batching).film;
            let differ = common::differing_pixels(&loops, &other);
            assert_eq!(
                differ, 0,
                "{what}, tlas_above {tlas_above}, {batching:?}: {differ} pixels differ"
            );
        }
        loops
    };
    // The adaptive sampler's refining passes too: their batches (a sample per invocation,
    // as many samples per dispatch as the batching gives) are summed in sample order.
    let mut adaptive = scene.clone();
    adaptive.render.sampler = traco::scene::SamplerKind::Adaptive;
    adaptive.render.samples = 64;
    adaptive.render.adaptive_threshold = 0.02;
    let first = same_every_way(&adaptive, "adaptive");
    // Negative control: the comparison sees another threshold's decisions.
    let mut coarser = adaptive.clone();
    coarser.render.adaptive_threshold = 0.1;
    assert!(common::differing_pixels(&first, &render(&coarser, 32, Batching::Lavapipe).film) > 10);
    let loops = same_every_way(&scene, "the scene's sampler");
    // Negative control: the comparison sees a change of the sample positions.
    let mut reseeded = scene.clone();
    reseeded.render.seed += 1;
    assert!(
        common::differing_pixels(&loops, &render(&reseeded, 32, Batching::Lavapipe).film) > 100
    );
}

/// An exact tie in t between shapes of different kinds goes to the earlier instance in the scene's
/// order on both paths, through the kernel's tree and through its per-kind loops (which meet the
/// instances sorted by kind), specialised or not. coplanar.toml's thin box, whose top lies in the
/// ground plane, is not seen: each image is bit for bit the one without it. A mesh quad in a box's
/// top, the mesh first, is seen wherever f32 ties there (the specialised kernel's walk of every
/// mesh at once, the generic kernel's loop over them). With ties to the earlier kind, as before,
/// 420 of coplanar's pixels differ through the loops.
#[test]
fn exact_ties_between_kinds_go_by_the_scene_order_on_every_path() {
    let gpu = device();
    let small = |text: &str| {
        let mut s = scene(text);
        s.render.width = 160;
        s.render.height = 120;
        // The kernel's walks: an adapter's ray queries take the driver's t for triangles.
        s.render.traversal = traco::scene::Traversal::Software;
        s
    };
    let render = |scene: &traco::Scene, tlas_above: u32, specialize: bool| {
        let facts = AdapterFacts {
            tlas_above,
            ..AdapterFacts::of(&gpu)
        };
        assert_eq!(
            traco::gpu::plan::uses_tlas(scene, &facts),
            tlas_above == 0,
            "tlas_above {tlas_above}"
        );
        let options = traco::RenderOptions {
            specialize,
            ..Default::default()
        };
        let plan = Plan::new(scene, &options, &facts).unwrap();
        let uploaded = UploadedScene::new(&gpu, &plan).unwrap();
        let start = std::time::Instant::now();
        tiles::render(&gpu, &uploaded, &plan, start, &|_| {})
            .unwrap()
            .film
    };
    let every_way = [(0, true), (32, true), (32, false)];
    let text = std::fs::read_to_string(common::repo().join("scenes/stress/coplanar.toml")).unwrap();
    let green_box = "[[objects]]\ntype = \"box\"\nmin = [-3.5, -0.2, 1.0]\nmax = [-2.0, 0.0, 2.5]\nmaterial = \"green\"\n";
    assert!(text.contains(green_box));
    let (tied, without) = (small(&text), small(&text.replace(green_box, "")));
    let raised = small(&text.replace("max = [-2.0, 0.0, 2.5]", "max = [-2.0, 0.01, 2.5]"));
    let cpu_differ = common::differing_pixels(&cpu(&tied), &cpu(&without));
    assert_eq!(cpu_differ, 0, "CPU path: {cpu_differ} pixels differ");
    let reference = render(&without, 32, true);
    for (tlas_above, specialize) in every_way {
        let differ = common::differing_pixels(&reference, &render(&tied, tlas_above, specialize));
        assert_eq!(
            differ, 0,
            "tlas_above {tlas_above}, specialised {specialize}: {differ} pixels differ"
        );
    }
    // Negative control: the box's top, raised out of the plane, is seen on both paths.
    assert!(common::differing_pixels(&cpu(&without), &cpu(&raised)) > 100);
    assert!(common::differing_pixels(&reference, &render(&raised, 32, true)) > 100);

    // The mesh first, then the box: too few for a tree, which would order them by its leaves.
    let quad = "[meshes.quad]\npositions = [[-0.5, 1.0, -0.5], [0.5, 1.0, -0.5], [0.5, 1.0, 0.5], [-0.5, 1.0, 0.5]]\n\
                triangles = [[0, 2, 1], [0, 3, 2]]\n\
                [materials.green]\ncolor = [0.2, 0.8, 0.3]\n[materials.red]\ncolor = [0.9, 0.2, 0.15]\n";
    let mesh = "[[objects]]\ntype = \"mesh\"\nmesh = \"quad\"\nmaterial = \"green\"\n";
    let cube = "[[objects]]\ntype = \"box\"\nmin = [-1.0, 0.0, -1.0]\nmax = [1.0, 1.0, 1.0]\nmaterial = \"red\"\n";
    let head = common::camera("[0.3, 4.0, 3.0]", "[0.0, 1.0, 0.0]")
        + &common::light("[-4.0, 7.0, 5.0]")
        + quad;
    let mesh_first = small(&format!("{head}{mesh}{cube}"));
    let cube_first = small(&format!("{head}{cube}{mesh}"));
    let first = render(&mesh_first, 32, true);
    let differ = common::differing_pixels(&first, &render(&mesh_first, 32, false));
    assert_eq!(
        differ, 0,
        "mesh first, generic kernel: {differ} pixels differ"
    );
    // The order decides where f32 ties: there the mesh first shows green, the box first red
    // (negative control: ties exist, and go the right way).
    let second = render(&cube_first, 32, true);
    let tied: Vec<_> = first
        .pixels
        .iter()
        .zip(&second.pixels)
        .filter(|(a, b)| a != b)
        .collect();
    assert!(tied.len() > 100, "{} pixels tie", tied.len());
    for (mesh, cube) in tied {
        assert!(
            mesh[1] > mesh[0] && cube[0] > cube[1],
            "{mesh:?} against {cube:?}"
        );
    }
}
