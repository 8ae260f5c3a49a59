//! `traco-harness adapter-facts`: the behaviour of a Vulkan adapter that the kernel's design
//! rests on, each measured by a small compute shader of its own: the loop budget, NaN, branches
//! under a mask, loops that no lane enters, `return` in loops, uniform against storage arrays.
//! The table says what was measured, on which driver, so that each workaround of the kernel can
//! be kept or dropped by a number (docs/ARCHITECTURE.md, "lavapipe").

use crate::input;
use anyhow::Context;
use std::fmt::Write as _;
use std::path::PathBuf;
use std::time::Instant;
use traco::flags::{whole, MAX_RUNS};
use traco::gpu::Gpu;
use traco::measure::median;
use wgpu::util::DeviceExt;

/// The most invocations a timed dispatch may have: one word each fits a binding of 64 MiB,
/// below every adapter's storage-binding limit that traco runs on (lavapipe's is 128 MiB).
const MAX_INVOCATIONS: u32 = 1 << 24;

#[derive(clap::Args)]
pub struct AdapterFactsArgs {
    /// Use the adapter whose name contains this text (default: the one `--backend gpu` takes).
    #[arg(long)]
    pub adapter: Option<String>,
    /// Timed dispatches of each shader after one warm-up, 1..=1000.
    #[arg(long, default_value_t = 5, allow_negative_numbers = true, value_parser = whole::<usize>(1, MAX_RUNS))]
    pub runs: usize,
    /// Invocations of each timed dispatch, 64..=16777216.
    #[arg(long, default_value_t = 1 << 16, allow_negative_numbers = true, value_parser = whole::<u32>(64, MAX_INVOCATIONS))]
    pub invocations: u32,
    /// Also write the table to this Markdown file.
    #[arg(long)]
    pub out: Option<PathBuf>,
}

/// Every shader: `p` the parameters, `out` one word per invocation, `table` the array read by
/// the uniform-against-storage pair, `work` a chain of dependent arithmetic no compiler folds.
const COMMON: &str = "
@group(0) @binding(0) var<uniform> p: vec4<u32>;
@group(0) @binding(1) var<storage, read_write> out: array<u32>;
fn work(seed: u32, n: u32) -> u32 {
    var x = seed | 1u;
    for (var i = 0u; i < n; i += 1u) { x = x * 747796405u + 2891336453u; x ^= x >> 13u; }
    return x;
}
";

const TABLE_WORDS: u32 = 1024;

/// `Shader::table` for the table as a texture array's layer instead of a buffer.
const TEXTURE: &str = "texture";

/// One shader: its body (`id` is the invocation index; it sets `r`, stored in `out[id]`), and how
/// `table` is declared, if it reads one.
struct Shader {
    body: &'static str,
    table: Option<&'static str>,
    functions: &'static str,
}

impl Shader {
    /// A shader with no table and no functions of its own.
    fn plain(body: &'static str) -> Shader {
        Shader {
            body,
            table: None,
            functions: "",
        }
    }

    fn source(&self) -> String {
        let table = match self.table {
            // The same words as a 32 × 32 texel layer of a 2D texture array, read by textureLoad.
            Some(TEXTURE) => {
                "@group(0) @binding(2) var table: texture_2d_array<u32>;\n".to_string()
            }
            Some(space) => format!(
                "@group(0) @binding(2) var<{space}> table: array<vec4<u32>, {TABLE_WORDS}>;\n"
            ),
            None => String::new(),
        };
        format!(
            "{COMMON}{table}{}\n@compute @workgroup_size(64)\nfn main(@builtin(global_invocation_id) gid: vec3<u32>) {{\n    let id = gid.x;\n    var r = 0u;\n{}\n    out[id] = r;\n}}\n",
            self.functions,
            self.body
        )
    }
}

/// A dispatch's words and the median seconds of `runs` timed dispatches.
fn run(
    gpu: &Gpu,
    shader: &Shader,
    params: [u32; 4],
    invocations: u32,
    runs: usize,
) -> anyhow::Result<(Vec<u32>, f64)> {
    let source = shader.source();
    let device = &gpu.device;
    let pipeline = gpu.scoped("compiling a probe shader", || {
        let module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
            label: Some("adapter fact"),
            source: wgpu::ShaderSource::Wgsl(source.as_str().into()),
        });
        device.create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
            label: Some("adapter fact"),
            layout: None,
            module: &module,
            entry_point: Some("main"),
            compilation_options: Default::default(),
            cache: None,
        })
    })?;
    let uniform = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
        label: Some("p"),
        contents: bytemuck::cast_slice(&params),
        usage: wgpu::BufferUsages::UNIFORM,
    });
    let out = device.create_buffer(&wgpu::BufferDescriptor {
        label: Some("out"),
        size: invocations as u64 * 4,
        usage: wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_SRC,
        mapped_at_creation: false,
    });
    let words: Vec<u32> = (0..TABLE_WORDS * 4)
        .map(|i| i.wrapping_mul(2654435761))
        .collect();
    let table = shader.table.filter(|&t| t != TEXTURE).map(|space| {
        device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
            label: Some("table"),
            contents: bytemuck::cast_slice(&words),
            usage: if space == "uniform" {
                wgpu::BufferUsages::UNIFORM
            } else {
                wgpu::BufferUsages::STORAGE
            },
        })
    });
    let texture = (shader.table == Some(TEXTURE)).then(|| {
        device
            .create_texture_with_data(
                &gpu.queue,
                &wgpu::TextureDescriptor {
                    label: Some("table"),
                    size: wgpu::Extent3d {
                        width: 32,
                        height: TABLE_WORDS / 32,
                        depth_or_array_layers: 1,
                    },
                    mip_level_count: 1,
                    sample_count: 1,
                    dimension: wgpu::TextureDimension::D2,
                    format: wgpu::TextureFormat::Rgba32Uint,
                    usage: wgpu::TextureUsages::TEXTURE_BINDING,
                    view_formats: &[],
                },
                wgpu::util::TextureDataOrder::LayerMajor,
                bytemuck::cast_slice(&words),
            )
            .create_view(&wgpu::TextureViewDescriptor {
                dimension: Some(wgpu::TextureViewDimension::D2Array),
                ..Default::default()
            })
    });
    let mut entries = vec![
        wgpu::BindGroupEntry {
            binding: 0,
            resource: uniform.as_entire_binding(),
        },
        wgpu::BindGroupEntry {
            binding: 1,
            resource: out.as_entire_binding(),
        },
    ];
    if let Some(t) = &table {
        entries.push(wgpu::BindGroupEntry {
            binding: 2,
            resource: t.as_entire_binding(),
        });
    }
    if let Some(view) = &texture {
        entries.push(wgpu::BindGroupEntry {
            binding: 2,
            resource: wgpu::BindingResource::TextureView(view),
        });
    }
    let bind_group = device.create_bind_group(&wgpu::BindGroupDescriptor {
        label: Some("adapter fact"),
        layout: &pipeline.get_bind_group_layout(0),
        entries: &entries,
    });
    let mut seconds = Vec::new();
    for i in 0..=runs {
        let start = Instant::now();
        let mut encoder = device.create_command_encoder(&Default::default());
        {
            let mut pass = encoder.begin_compute_pass(&Default::default());
            pass.set_pipeline(&pipeline);
            pass.set_bind_group(0, &bind_group, &[]);
            pass.dispatch_workgroups(invocations.div_ceil(64), 1, 1);
        }
        gpu.queue.submit([encoder.finish()]);
        gpu.wait()?;
        if i > 0 {
            seconds.push(start.elapsed().as_secs_f64());
        }
    }
    let words = traco::gpu::readback::read_back(gpu, &out)?;
    Ok((words, median(&mut seconds)))
}

struct Row {
    fact: &'static str,
    measured: String,
    verdict: String,
}

pub fn run_all(args: AdapterFactsArgs) -> anyhow::Result<()> {
    if let Some(path) = &args.out {
        crate::report::check_file(path, "--out")?;
    }
    // A named adapter that is not there is the user's to fix, as with `traco render`.
    if let Some(name) = &args.adapter {
        traco::gpu::device::select_adapter(Some(name))
            .map_err(|e| input(format!("--adapter {name}: {e}")))?;
    }
    let gpu = Gpu::get(args.adapter.as_deref())?;
    let (n, runs) = (args.invocations, args.runs);
    let mut rows = Vec::new();

    // The loop budget: one loop asked for 100,000 iterations, and two loops of 40,000 each.
    let one = Shader::plain("    loop { if r >= p.x { break; } r += 1u; }");
    let two = Shader::plain("    var a = 0u;\n    loop { if a >= p.x { break; } a += 1u; }\n    var b = 0u;\n    loop { if b >= p.x { break; } b += 1u; }\n    r = a + b;");
    let (words, _) = run(&gpu, &one, [100_000, 0, 0, 0], 64, 1)?;
    let (both, _) = run(&gpu, &two, [40_000, 0, 0, 0], 64, 1)?;
    let (lo, lo2) = (words.iter().min().copied(), both.iter().min().copied());
    rows.push(Row {
        fact: "loop budget per invocation",
        measured: format!(
            "a loop of 100,000 iterations ran {}; two of 40,000 ran {} in all",
            lo.unwrap_or(0),
            lo2.unwrap_or(0)
        ),
        verdict: if lo == Some(100_000) && lo2 == Some(80_000) {
            "no budget: every loop runs to its end".into()
        } else {
            format!(
                "loops end after {} iterations in all",
                lo.unwrap_or(0).max(lo2.unwrap_or(0))
            )
        },
    });

    // NaN: a quiet NaN read from a buffer, compared with itself.
    let nan = Shader::plain(
        "    let x = bitcast<f32>(p.y);\n    r = select(0u, 1u, x != x) + select(0u, 2u, x == x);",
    );
    let (words, _) = run(&gpu, &nan, [0, 0x7fc0_0000, 0, 0], 64, 1)?;
    rows.push(Row {
        fact: "NaN in WGSL",
        measured: format!(
            "for a quiet NaN: x != x is {}, x == x is {}",
            words[0] & 1 == 1,
            words[0] & 2 == 2
        ),
        verdict: if words[0] == 1 {
            "detectable (x != x)".into()
        } else {
            "not detectable: the kernel must make none".into()
        },
    });

    // Branches: the same work taken by no lane, by every other lane (each side of the branch
    // doing it), and by every lane.
    let branch = Shader::plain("    let odd = (id & 1u) == 1u;\n    if (p.z == 2u) || (p.z == 1u && !odd) { r = work(id, p.x); } else if p.z == 1u { r = work(id + 7u, p.x); }");
    let iters = 2000;
    let (_, none) = run(&gpu, &branch, [iters, 0, 0, 0], n, runs)?;
    let (_, half) = run(&gpu, &branch, [iters, 0, 1, 0], n, runs)?;
    let (_, all) = run(&gpu, &branch, [iters, 0, 2, 0], n, runs)?;
    rows.push(Row {
        fact: "a branch no lane takes",
        measured: format!(
            "{:.2} ms, against {:.2} ms when every lane takes it",
            none * 1e3,
            all * 1e3
        ),
        verdict: if none < 0.25 * all {
            "skipped: its code costs nothing".into()
        } else {
            "runs anyway, under a mask".into()
        },
    });
    rows.push(Row {
        fact: "both sides of a divergent branch",
        measured: format!(
            "lanes split between two sides of equal work: {:.2} ms; all lanes on one side: {:.2} ms ({:.2}×)",
            half * 1e3,
            all * 1e3,
            half / all
        ),
        verdict: if half > 1.6 * all {
            "both sides run, one after the other".into()
        } else {
            "only the sides some lane takes cost".into()
        },
    });

    // The same, decided per lane: no lane's index passes `p.y`, but the compiler cannot know.
    let lane_branch = Shader::plain("    if id >= p.y { r = work(id, p.x); }");
    let (_, lane_none) = run(&gpu, &lane_branch, [iters, u32::MAX, 0, 0], n, runs)?;
    let (_, lane_all) = run(&gpu, &lane_branch, [iters, 0, 0, 0], n, runs)?;
    rows.push(Row {
        fact: "a branch no lane takes, decided per lane",
        measured: format!(
            "{:.2} ms, against {:.2} ms when every lane takes it",
            lane_none * 1e3,
            lane_all * 1e3
        ),
        verdict: if lane_none < 0.25 * lane_all {
            "skipped: its code costs nothing".into()
        } else {
            "runs anyway, under a mask".into()
        },
    });

    // A loop that no lane enters, around the same work: its trip count uniform, then per lane.
    let empty_loop =
        Shader::plain("    for (var i = 0u; i < p.w; i += 1u) { r += work(id + i, p.x); }");
    let lane_loop = Shader::plain("    let trips = select(0u, p.w, id >= p.y);\n    for (var i = 0u; i < trips; i += 1u) { r += work(id + i, p.x); }");
    let (_, zero) = run(&gpu, &empty_loop, [iters, 0, 0, 0], n, runs)?;
    let (_, once) = run(&gpu, &empty_loop, [iters, 0, 0, 1], n, runs)?;
    let (_, lane_zero) = run(&gpu, &lane_loop, [iters, u32::MAX, 0, 1], n, runs)?;
    let (_, lane_once) = run(&gpu, &lane_loop, [iters, 0, 0, 1], n, runs)?;
    for (fact, zero, once) in [
        ("a loop no lane enters", zero, once),
        (
            "a loop no lane enters, decided per lane",
            lane_zero,
            lane_once,
        ),
    ] {
        rows.push(Row {
            fact,
            measured: format!(
                "{:.2} ms, against {:.2} ms for one trip",
                zero * 1e3,
                once * 1e3
            ),
            verdict: if zero < 0.25 * once {
                "skipped".into()
            } else {
                "its body runs once anyway".into()
            },
        });
    }

    // `return` inside a loop against the same exit by `break`.
    let by_return = Shader {
        body: "    r = find_return(id, p.x);",
        table: None,
        functions: "fn find_return(id: u32, n: u32) -> u32 {\n    var x = id | 1u;\n    for (var i = 0u; i < n; i += 1u) { x = x * 747796405u + 2891336453u; if (x & 0xffffu) == 7u { return i; } }\n    return n;\n}",
    };
    let by_break = Shader {
        body: "    r = find_break(id, p.x);",
        table: None,
        functions: "fn find_break(id: u32, n: u32) -> u32 {\n    var x = id | 1u;\n    var found = n;\n    for (var i = 0u; i < n; i += 1u) { x = x * 747796405u + 2891336453u; if (x & 0xffffu) == 7u { found = i; break; } }\n    return found;\n}",
    };
    let (w_return, t_return) = run(&gpu, &by_return, [20_000, 0, 0, 0], n, runs)?;
    let (w_break, t_break) = run(&gpu, &by_break, [20_000, 0, 0, 0], n, runs)?;
    anyhow::ensure!(w_return == w_break, "the return and break shaders disagree");
    rows.push(Row {
        fact: "`return` inside a loop",
        measured: format!(
            "{:.2} ms, against {:.2} ms for `break` ({:.2}×)",
            t_return * 1e3,
            t_break * 1e3,
            t_return / t_break
        ),
        verdict: if t_return > 1.03 * t_break {
            format!(
                "costs {:.0} % more than `break`",
                (t_return / t_break - 1.0) * 100.0
            )
        } else {
            "costs the same as `break`".into()
        },
    });

    // The same gathers from a 16 KiB array bound as uniform and as storage.
    let gathers =
        "    for (var k = 0u; k < p.x; k += 1u) { r += table[(id * 7u + k * 13u + r) & 1023u].x; }";
    let uniform = Shader {
        body: gathers,
        table: Some("uniform"),
        functions: "",
    };
    let storage = Shader {
        body: gathers,
        table: Some("storage, read"),
        functions: "",
    };
    let (w_u, t_u) = run(&gpu, &uniform, [500, 0, 0, 0], n, runs)?;
    let (w_s, t_s) = run(&gpu, &storage, [500, 0, 0, 0], n, runs)?;
    anyhow::ensure!(w_u == w_s, "the uniform and storage shaders disagree");
    rows.push(Row {
        fact: "uniform against storage arrays",
        measured: format!(
            "500 dependent gathers per invocation: uniform {:.2} ms, storage {:.2} ms ({:.2}×)",
            t_u * 1e3,
            t_s * 1e3,
            t_s / t_u
        ),
        verdict: if t_s > 1.03 * t_u {
            format!("uniform is {:.0} % faster", (t_s / t_u - 1.0) * 100.0)
        } else {
            "the same".into()
        },
    });

    // Texels: the same gathers from a storage array (how the kernel holds them) and from a
    // texture array's layer by textureLoad (the alternative with one layer size for all images).
    let texel_gathers = "    for (var k = 0u; k < p.x; k += 1u) { let i = (id * 7u + k * 13u + r) & 1023u; r += table[i].x; }";
    let texture_gathers = "    for (var k = 0u; k < p.x; k += 1u) { let i = (id * 7u + k * 13u + r) & 1023u; r += textureLoad(table, vec2<u32>(i % 32u, i / 32u), 0u, 0).x; }";
    let in_storage = Shader {
        body: texel_gathers,
        table: Some("storage, read"),
        functions: "",
    };
    let in_texture = Shader {
        body: texture_gathers,
        table: Some(TEXTURE),
        functions: "",
    };
    let (w_s, t_s) = run(&gpu, &in_storage, [500, 0, 0, 0], n, runs)?;
    let (w_t, t_t) = run(&gpu, &in_texture, [500, 0, 0, 0], n, runs)?;
    anyhow::ensure!(w_s == w_t, "the storage and texture shaders disagree");
    rows.push(Row {
        fact: "texels: storage array against texture array",
        measured: format!(
            "500 dependent texel loads per invocation: storage {:.2} ms, textureLoad {:.2} ms ({:.2}×)",
            t_s * 1e3,
            t_t * 1e3,
            t_t / t_s
        ),
        verdict: if t_t > 1.03 * t_s {
            format!("storage is {:.0} % faster", (t_t / t_s - 1.0) * 100.0)
        } else if t_s > 1.03 * t_t {
            format!("the texture is {:.0} % faster", (t_s / t_t - 1.0) * 100.0)
        } else {
            "the same".into()
        },
    });

    let info = &gpu.info;
    let mut table = format!(
        "Adapter `{}` ({:?}), driver `{} {}`; {} invocations per dispatch, median of {} dispatches.\n\n\
         | fact | measured | verdict |\n|---|---|---|\n",
        info.name, info.device_type, info.driver, info.driver_info, n, runs
    );
    for r in &rows {
        let _ = writeln!(table, "| {} | {} | {} |", r.fact, r.measured, r.verdict);
    }
    println!("{table}");
    if let Some(path) = &args.out {
        std::fs::write(path, &table).with_context(|| format!("cannot write {}", path.display()))?;
    }
    Ok(())
}
