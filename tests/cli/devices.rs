//! `traco info` and what `--backend auto` takes.

use crate::common::{stderr, temp_dir, traco};
use crate::run::{render, small, write};

/// `traco info` lists every adapter with the limits that matter, and the one `--backend gpu`
/// takes: in CI that is lavapipe, with its subgroups of 8 and, from Mesa 25 on, ray queries.
#[test]
fn info_lists_the_lavapipe_adapter() {
    let gpu = traco::gpu::Gpu::get(None).expect("an adapter");
    let recent = !traco::gpu::adapter::has_loop_budget(&gpu.info);
    let o = traco(&["info"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let out = String::from_utf8_lossy(&o.stdout);
    let lavapipe = out
        .lines()
        .find(|l| l.starts_with("llvmpipe"))
        .unwrap_or_else(|| panic!("no llvmpipe line in:\n{out}"));
    for field in [
        "| Vulkan | Cpu |",
        "max storage binding",
        "subgroups of 8..8",
        // Mesa 25's lavapipe implements VK_KHR_ray_query in software; 22.3.6 does not.
        if recent {
            "ray queries yes"
        } else {
            "ray queries no"
        },
    ] {
        assert!(lavapipe.contains(field), "{field} missing: {lavapipe}");
    }
    assert!(
        out.lines().any(|l| l.starts_with("--backend gpu uses: ")),
        "{out}"
    );
}

/// `--backend auto` without a hardware GPU: the CPU path for small renders, and Mesa 25's
/// lavapipe from `AUTO_LAVAPIPE_PIXEL_SAMPLES` on (older lavapipe: the CPU path always), and
/// lavapipe for any render asked a traversal or the generic kernel. The notice says which.
#[test]
fn auto_takes_recent_lavapipe_for_large_renders_and_what_only_the_gpu_path_does() {
    let gpu = traco::gpu::Gpu::get(None).expect("an adapter");
    assert_eq!(
        gpu.info.device_type,
        wgpu::DeviceType::Cpu,
        "CI runs on lavapipe"
    );
    let recent = !traco::gpu::adapter::has_loop_budget(&gpu.info);
    let dir = temp_dir("auto");
    let scene = write(&dir, "s.toml", &small());
    let notice_with = |size: &str, more: &[&str]| {
        let out = dir.join(format!("{size}{}.png", more.len()));
        let mut args = vec!["--width", size, "--height", size, "--quiet"];
        args.extend(more);
        let o = render(&scene, &out, &args);
        assert!(o.status.success(), "{}", stderr(&o));
        stderr(&o).lines().next().unwrap_or("").to_string()
    };
    let notice = |size: &str| notice_with(size, &[]);
    let small_render = notice("64");
    assert!(
        small_render.contains("rendering on the CPU path"),
        "{small_render}"
    );
    // What only the GPU path takes is not ignored: the small render goes to it.
    for (more, asked) in [
        (&["--traversal", "software"][..], "traversal \"software\""),
        (&["--no-specialize"][..], "--no-specialize"),
    ] {
        let n = notice_with("64", more);
        assert!(n.contains("rendering on the GPU"), "{more:?}: {n}");
        assert!(
            n.contains(&format!("as {asked} asks for the GPU path")),
            "{n}"
        );
    }
    // 2000 × 2000 × 1 sample: at the threshold.
    assert_eq!(traco::backend::AUTO_LAVAPIPE_PIXEL_SAMPLES, 4_000_000);
    let large = notice("2000");
    let want = if recent {
        "rendering on the GPU"
    } else {
        "rendering on the CPU path"
    };
    assert!(large.contains(want), "{large}");
}
