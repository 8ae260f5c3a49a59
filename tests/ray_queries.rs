//! `--traversal hardware`: meshes through the adapter's ray queries (Mesa 25's lavapipe has
//! them in software), against the CPU path like every other kernel.

mod common;
use common::{cpu, load_small, shipped_scenes, stderr, traco};
use traco::compare::{compare, Tolerance};
use traco::film::Film;
use traco::scene::{Scene, Shape, Traversal};

fn gpu_with(scene: &Scene, traversal: Traversal) -> traco::RenderOutput {
    let mut s = scene.clone();
    s.render.traversal = traversal;
    traco::gpu::render(&s, &Default::default(), &|_| {})
        .unwrap_or_else(|e| panic!("GPU render ({traversal:?}) failed: {e:#}"))
}

fn hardware(scene: &Scene) -> Film {
    let out = gpu_with(scene, Traversal::Hardware);
    // Said of the render, as `traco bench` shows it, for a scene with meshes.
    assert_eq!(out.ray_queries, has_meshes(scene));
    out.film
}

fn has_meshes(s: &Scene) -> bool {
    s.instances
        .iter()
        .any(|i| matches!(i.shape, Shape::Mesh { .. }))
}

#[test]
fn the_adapter_has_ray_queries() {
    let gpu = traco::gpu::Gpu::get(None).expect("an adapter");
    assert!(
        gpu.ray_query,
        "{} offers no ray queries: these tests need Mesa 25's lavapipe or a GPU that has them",
        gpu.info.name
    );
}

/// Every shipped scene with meshes, the stress scenes included: within what the kernel's own
/// walk reaches on the same scene (the bar of every other comparison where that is met).
#[test]
fn every_shipped_scene_with_meshes_matches_the_cpu_reference_through_ray_queries() {
    let mut checked = 0;
    for path in shipped_scenes() {
        let mut scene = load_small(&path, 160);
        if !has_meshes(&scene) {
            continue;
        }
        if scene.triangle_count() > 100_000 {
            scene = load_small(&path, 64);
        }
        let name = path.file_name().unwrap().to_string_lossy().into_owned();
        let reference = cpu(&scene);
        let walked = gpu_with(&scene, Traversal::Software);
        assert!(!walked.ray_queries, "{name}");
        let software = compare(&reference, &walked.film);
        let c = compare(&reference, &hardware(&scene));
        eprintln!("{name}: ray queries {c}; the kernel's walk {software}");
        assert_eq!(c.non_finite_test, 0, "{name}");
        let stem = path.file_stem().unwrap().to_string_lossy();
        c.check(bar(&stem, &software))
            .unwrap_or_else(|e| panic!("{name}: {e}"));
        checked += 1;
    }
    assert!(checked >= 6, "only {checked} scenes with meshes");
}

/// A scene's bar through ray queries: its own tolerance, or where the kernel's walks are below
/// that, as close as they are.
fn bar(stem: &str, software: &traco::compare::Comparison) -> Tolerance {
    let base = common::HARD
        .iter()
        .find(|(n, _)| *n == stem)
        .map_or(Tolerance::CROSS_PRECISION, |(_, t)| *t);
    Tolerance {
        min_share_within: base.min_share_within.min(software.share_within() - 0.0005),
        ..base
    }
}

#[test]
fn negative_control_a_moved_mesh_or_another_mesh_material_is_caught() {
    let scene = load_small(&common::repo().join("scenes/instancing.toml"), 160);
    let reference = cpu(&scene);
    // The bar the scene's ray-query render is held to above, not a stricter one.
    let software = compare(&reference, &gpu_with(&scene, Traversal::Software).film);
    let bar = bar("instancing", &software);
    let mut moved = scene.clone();
    let i = moved
        .instances
        .iter()
        .position(|i| matches!(i.shape, Shape::Mesh { .. }))
        .unwrap();
    moved.instances[i].transform = traco::scene::Transform::new(
        glam::DAffine3::from_translation(glam::DVec3::new(0.05, 0.0, 0.0))
            * moved.instances[i].transform.object_to_world(),
    )
    .unwrap();
    moved.build_tlas();
    let c = compare(&reference, &hardware(&moved));
    assert!(c.check(bar).is_err(), "moved mesh accepted: {c}");
    let mut recoloured = scene.clone();
    let m = recoloured.instances[i].material as usize;
    recoloured.materials[m].color *= 0.8;
    let c = compare(&reference, &hardware(&recoloured));
    assert!(c.check(bar).is_err(), "changed material accepted: {c}");
}

/// A glass mesh between a light and the floor: its shadow is kt² (two crossings) of the light,
/// through the candidates of a ray query that commits none.
#[test]
fn shadows_through_a_transmissive_mesh_multiply_kt_at_each_crossing() {
    let text = format!(
        "[render]\nwidth = 96\nheight = 72\nsampler = \"grid\"\n{}{}\
         [materials.glass]\ncolor = [1.0, 1.0, 1.0]\ndiffuse = 0.0\ntransmission = 0.5\n\
         [materials.floor]\ndiffuse = 1.0\n\
         [meshes.ball]\nicosphere = 3\n\
         [[objects]]\ntype = \"plane\"\npoint = [0.0, 0.0, 0.0]\nnormal = [0.0, 1.0, 0.0]\nmaterial = \"floor\"\n\
         [[objects]]\ntype = \"mesh\"\nmesh = \"ball\"\nmaterial = \"glass\"\n\
         transform = [{{ scale = 0.5 }}, {{ translate = [0.0, 1.5, 0.0] }}]\n",
        common::camera("[0.0, 6.0, 0.01]", "[0.0, 0.0, 0.0]"),
        common::light("[0.0, 4.0, 0.0]")
    );
    let scene = common::scene(&text);
    let (reference, h) = (cpu(&scene), hardware(&scene));
    let c = compare(&reference, &h);
    eprintln!("glass mesh shadow: {c}");
    c.check(Tolerance::CROSS_PRECISION).unwrap();
    // Straight below the ball (seen past its rim): the floor at the image's edge is lit in full,
    // the floor under the ball's shadow, beside the ball's image, at a quarter.
    let mut open = scene.clone();
    open.materials[scene
        .instances
        .iter()
        .find(|i| matches!(i.shape, Shape::Mesh { .. }))
        .unwrap()
        .material as usize]
        .transmission = 1.0;
    let lit = hardware(&open);
    // A floor pixel in the shadow but outside the ball's own image: the ball (radius 0.5 at
    // height 1.5) is seen within 0.5 / 4.5 of the axis, its shadow reaches 0.5 × 4 / 2.5.
    let (x, y) = (55, 36);
    let (shadowed, full) = (h.get(x, y)[0], lit.get(x, y)[0]);
    assert!(full > 0.0);
    let ratio = shadowed / full;
    assert!(
        (ratio - 0.25).abs() < 1e-3,
        "shadowed / unshadowed = {ratio}, kt² = 0.25"
    );
}

#[test]
fn hardware_traversal_where_the_adapter_has_none_is_an_input_error() {
    let scene = load_small(&common::repo().join("scenes/instancing.toml"), 32);
    let facts = traco::gpu::adapter::AdapterFacts {
        name: "a GPU without them".into(),
        limits: wgpu::Limits::default(),
        loop_budget: false,
        subgroups: false,
        tlas_above: 32,
        ray_query: false,
        cpu_based: false,
        host_avx512: false,
    };
    let mut s = scene.clone();
    s.render.traversal = Traversal::Hardware;
    let e = traco::gpu::plan::hardware_traversal(&s, &facts).unwrap_err();
    assert!(e
        .downcast_ref::<traco::gpu::binding::BeyondAdapter>()
        .is_some());
    assert!(
        e.to_string()
            .contains("needs ray queries, which a GPU without them does not offer"),
        "{e}"
    );
    s.render.traversal = Traversal::Auto;
    assert!(!traco::gpu::plan::hardware_traversal(&s, &facts).unwrap());
    // Auto takes them on a hardware GPU that has them, on lavapipe on a CPU with AVX-512 from
    // two mesh instances on, and never without meshes.
    let pays = traco::gpu::adapter::AdapterFacts {
        ray_query: true,
        ..facts
    };
    assert!(traco::gpu::plan::hardware_traversal(&s, &pays).unwrap());
    let lavapipe = traco::gpu::adapter::AdapterFacts {
        cpu_based: true,
        host_avx512: true,
        ..pays.clone()
    };
    assert!(traco::gpu::plan::hardware_traversal(&s, &lavapipe).unwrap());
    let without_avx512 = traco::gpu::adapter::AdapterFacts {
        host_avx512: false,
        ..lavapipe.clone()
    };
    assert!(!traco::gpu::plan::hardware_traversal(&s, &without_avx512).unwrap());
    // The host's AVX-512 says nothing about a hardware GPU's ray queries.
    let gpu_without_host_avx512 = traco::gpu::adapter::AdapterFacts {
        cpu_based: false,
        ..without_avx512
    };
    assert!(traco::gpu::plan::hardware_traversal(&s, &gpu_without_host_avx512).unwrap());
    let one = common::scene(&format!(
        "[render]\ntraversal = \"auto\"\n{}[meshes.box]\n{}\n[[objects]]\ntype = \"mesh\"\nmesh = \"box\"\n",
        common::camera("[0.0, 0.0, 5.0]", "[0.0, 0.0, 0.0]"),
        common::box_mesh(glam::DVec3::splat(-1.0), glam::DVec3::ONE)
    ));
    assert_eq!(one.render.traversal, Traversal::Auto);
    assert!(!traco::gpu::plan::hardware_traversal(&one, &lavapipe).unwrap());
    assert!(traco::gpu::plan::hardware_traversal(&one, &pays).unwrap());
    let spheres = common::scene(&format!(
        "[render]\ntraversal = \"auto\"\n{}{}",
        common::camera("[0.0, 0.0, 5.0]", "[0.0, 0.0, 0.0]"),
        common::sphere("[0.0, 0.0, 0.0]", "1.0")
    ));
    assert!(!traco::gpu::plan::hardware_traversal(&spheres, &pays).unwrap());
}

#[test]
fn traversal_is_a_render_setting_and_a_flag() {
    let s = common::scene(&format!(
        "[render]\ntraversal = \"hardware\"\n{}",
        common::camera("[0.0, 0.0, 5.0]", "[0.0, 0.0, 0.0]")
    ));
    assert_eq!(s.render.traversal, Traversal::Hardware);
    let e = common::try_scene(&format!(
        "[render]\ntraversal = \"rtx\"\n{}",
        common::camera("[0.0, 0.0, 5.0]", "[0.0, 0.0, 0.0]")
    ))
    .unwrap_err()
    .to_string();
    assert!(
        e.contains("test.toml:2:13") && e.contains("unknown variant `rtx`"),
        "{e}"
    );
    let path = common::repo().join("scenes/seed-room.toml");
    let o = traco(&[
        "render",
        path.to_str().unwrap(),
        "--traversal",
        "rtx",
        "-o",
        "/dev/null",
    ]);
    assert_eq!(o.status.code(), Some(2));
    assert!(
        stderr(&o).contains("unknown traversal \"rtx\""),
        "{}",
        stderr(&o)
    );
}

/// The renderer a piece records says how its meshes were traced: the two traversals agree with
/// the CPU path, not bit for bit with each other, and `--traversal auto` may choose differently
/// on another host's lavapipe, so `traco merge` must not join their pieces.
#[test]
fn the_renderer_names_the_traversal() {
    let scene = load_small(&common::repo().join("scenes/instancing.toml"), 32);
    let by_queries = gpu_with(&scene, Traversal::Hardware).renderer;
    let by_walks = gpu_with(&scene, Traversal::Software).renderer;
    assert!(
        by_queries.ends_with(", meshes by ray queries"),
        "{by_queries}"
    );
    assert!(
        by_walks.ends_with(", meshes by the kernel's walks"),
        "{by_walks}"
    );
}
