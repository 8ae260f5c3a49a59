//! Adapters and the device: choose the best (or a named) adapter, open it once per process, and
//! turn wgpu's asynchronous errors into ordinary ones.

use anyhow::{anyhow, bail, Context, Result};
use std::collections::HashMap;
use std::sync::{Arc, Mutex, OnceLock};

/// What opening a CPU device (lavapipe) is asked to leave free, measured on 2 cores: the render
/// of a sphere faulted in wgpu's device creation under `ulimit -v 950000` and ran under 1000000.
const DEVICE_MARGIN: u64 = 576 << 20;

/// The most bytes `Gpu::buffer_with` stages at once.
pub const WRITE_PIECE: usize = 64 << 20;

pub const NO_ADAPTER_HINT: &str =
    "no GPU adapter found (for a CPU-based Vulkan device install Mesa's lavapipe: apt-get install mesa-vulkan-drivers)";

fn instance() -> wgpu::Instance {
    let mut desc = wgpu::InstanceDescriptor::new_without_display_handle_from_env();
    if desc.backends.is_empty() || desc.backends == wgpu::Backends::all() {
        desc.backends = wgpu::Backends::PRIMARY;
    }
    wgpu::Instance::new(desc)
}

/// The adapters enumerated last, until a device is opened (or tried) on one of them: each
/// enumeration loads every Vulkan driver again (0.05 s of a render's start on lavapipe), so
/// `auto`'s choice and the device it then opens, or `traco info`'s list and choice, share one.
/// wgpu lets an adapter open one device, so opening one forgets them (`adapter_to_open`).
static SEEN: Mutex<Option<Vec<wgpu::Adapter>>> = Mutex::new(None);

fn enumerate() -> Vec<wgpu::Adapter> {
    pollster::block_on(instance().enumerate_adapters(wgpu::Backends::PRIMARY))
}

/// Every adapter, to look at: no device may be opened on these (`Gpu::get` opens them).
pub fn adapters() -> Vec<wgpu::Adapter> {
    let mut seen = SEEN.lock().unwrap_or_else(|e| e.into_inner());
    seen.get_or_insert_with(enumerate).clone()
}

/// Discrete first, then integrated, virtual, and CPU-based devices such as lavapipe.
fn rank(t: wgpu::DeviceType) -> u32 {
    match t {
        wgpu::DeviceType::DiscreteGpu => 0,
        wgpu::DeviceType::IntegratedGpu => 1,
        wgpu::DeviceType::VirtualGpu => 2,
        wgpu::DeviceType::Cpu => 3,
        wgpu::DeviceType::Other => 4,
    }
}

/// What the best adapter is, or the first whose name contains `name` (case-insensitive): its
/// info only, since a device is opened by `Gpu::get` alone.
pub fn select_adapter(name: Option<&str>) -> Result<wgpu::AdapterInfo> {
    choose(adapters(), name).map(|a| a.get_info())
}

/// `select_adapter`'s, to open a device on: taken from those seen, which are then forgotten.
fn adapter_to_open(name: Option<&str>) -> Result<wgpu::Adapter> {
    let seen = SEEN.lock().unwrap_or_else(|e| e.into_inner()).take();
    choose(seen.unwrap_or_else(enumerate), name)
}

fn choose(mut all: Vec<wgpu::Adapter>, name: Option<&str>) -> Result<wgpu::Adapter> {
    if all.is_empty() {
        bail!(NO_ADAPTER_HINT);
    }
    all.sort_by_key(|a| rank(a.get_info().device_type));
    match name {
        None => Ok(all.remove(0)),
        Some(want) => {
            let lower = want.to_lowercase();
            let names: Vec<String> = all.iter().map(|a| a.get_info().name).collect();
            all.into_iter()
                .find(|a| a.get_info().name.to_lowercase().contains(&lower))
                .ok_or_else(|| anyhow!("no adapter matches {want:?} (have: {})", names.join(", ")))
        }
    }
}

/// An error wgpu reported outside any error scope.
#[derive(Debug, Clone)]
struct Failure {
    message: String,
    lost: bool,
}

/// An open device, shared by every render of the process.
pub struct Gpu {
    pub info: wgpu::AdapterInfo,
    pub limits: wgpu::Limits,
    pub device: wgpu::Device,
    pub queue: wgpu::Queue,
    /// Whether the device was opened with subgroup operations (`Features::SUBGROUP`).
    pub subgroups: bool,
    /// Whether it was opened with ray queries (`Features::EXPERIMENTAL_RAY_QUERY`).
    pub ray_query: bool,
    /// The first error wgpu reported outside an error scope since the last `check`, or a lost
    /// device (which stays lost).
    failure: Arc<Mutex<Option<Failure>>>,
    /// The bytes `buffer_with` has staged since it last waited for them.
    staged: Mutex<u64>,
    /// Tells devices apart, for the kernels compiled for each (`pipeline`).
    pub id: u64,
}

impl Gpu {
    /// Opens the adapter with its real limits (not wgpu's defaults), so that large scenes fit.
    fn open(name: Option<&str>) -> Result<Gpu> {
        let adapter = adapter_to_open(name)?;
        let info = adapter.get_info();
        let limits = adapter.limits();
        // Where the allocator cannot grant what opening a CPU device takes (its threads, wgpu's
        // first staging buffers), wgpu writes into a staging buffer it could not map: a
        // segmentation fault. So the margin is asked first (`DEVICE_MARGIN`).
        if info.device_type == wgpu::DeviceType::Cpu && !crate::files::can_allocate(DEVICE_MARGIN) {
            bail!(
                "opening {} needs about {} more, which this machine cannot allocate",
                info.name,
                crate::files::gib(DEVICE_MARGIN)
            );
        }
        let wanted = wgpu::Features::SUBGROUP | wgpu::Features::EXPERIMENTAL_RAY_QUERY;
        let (device, queue) = pollster::block_on(adapter.request_device(&wgpu::DeviceDescriptor {
            label: Some("traco"),
            required_limits: limits.clone(),
            required_features: adapter.features() & wanted,
            // SAFETY: wgpu asks its user to accept that experimental features (here ray queries)
            // may misbehave; every kernel that uses them is checked against the CPU path in the
            // tests, and `--traversal software` avoids them.
            experimental_features: unsafe { wgpu::ExperimentalFeatures::enabled() },
            ..Default::default()
        }))
        .with_context(|| format!("cannot open {}", info.name))?;
        let failure = Arc::new(Mutex::new(None));
        let f = failure.clone();
        device.on_uncaptured_error(Arc::new(move |e: wgpu::Error| {
            f.lock().unwrap().get_or_insert(Failure {
                message: e.to_string().replace('\n', " "),
                lost: false,
            });
        }));
        let f = failure.clone();
        device.set_device_lost_callback(move |reason, message| {
            // A lost device outranks an error it may have caused.
            *f.lock().unwrap() = Some(Failure {
                message: format!("GPU device lost ({reason:?}): {message}"),
                lost: true,
            });
        });
        Ok(Gpu {
            info,
            limits,
            subgroups: device.features().contains(wgpu::Features::SUBGROUP),
            ray_query: device
                .features()
                .contains(wgpu::Features::EXPERIMENTAL_RAY_QUERY),
            device,
            queue,
            failure,
            staged: Mutex::new(0),
            id: {
                static NEXT: std::sync::atomic::AtomicU64 = std::sync::atomic::AtomicU64::new(0);
                NEXT.fetch_add(1, std::sync::atomic::Ordering::Relaxed)
            },
        })
    }

    /// The shared device for `name` (None: the best adapter), opened on first use.
    pub fn get(name: Option<&str>) -> Result<Arc<Gpu>> {
        static OPEN: OnceLock<Mutex<HashMap<Option<String>, Arc<Gpu>>>> = OnceLock::new();
        // A panic while a device opened (wgpu documents some) leaves the map whole.
        let mut open = OPEN
            .get_or_init(Default::default)
            .lock()
            .unwrap_or_else(|e| e.into_inner());
        let key = name.map(str::to_lowercase);
        if let Some(gpu) = open.get(&key) {
            return Ok(gpu.clone());
        }
        let gpu = Arc::new(Gpu::open(name)?);
        open.insert(key, gpu.clone());
        Ok(gpu)
    }

    /// The error wgpu reported outside any error scope since the last check, if any (a render's
    /// own are caught by its scopes: `gpu::render`). It fails the check that finds it, not every
    /// later render of the process (the device is shared), unless the device is lost.
    pub fn check(&self) -> Result<()> {
        let mut failure = self.failure.lock().unwrap();
        let Some(f) = failure.clone() else {
            return Ok(());
        };
        if !f.lost {
            *failure = None;
        }
        bail!("GPU error: {}", f.message)
    }

    /// A buffer holding `contents`, made unmapped and filled through the queue, so that a buffer
    /// the device cannot make is an error of the caller's `scoped` (wgpu's `create_buffer_init`
    /// panics then). `contents` is a whole number of 4-byte words, as every array traco uploads.
    pub fn buffer_with(
        &self,
        label: &str,
        contents: &[u8],
        usage: wgpu::BufferUsages,
    ) -> wgpu::Buffer {
        debug_assert_eq!(contents.len() % 4, 0);
        let buffer = self.device.create_buffer(&wgpu::BufferDescriptor {
            label: Some(label),
            size: contents.len() as u64,
            usage: usage | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        // A piece at a time, submitted and waited for once a piece's worth is staged, over
        // this buffer and the ones before: wgpu holds what is written in a copy of its own until
        // then, so arrays of hundreds of MiB are not held twice more. At most two pieces staged.
        // Under the lock, so that writes from several threads are counted together.
        let mut staged = self.staged.lock().unwrap_or_else(|e| e.into_inner());
        for (k, piece) in contents.chunks(WRITE_PIECE).enumerate() {
            self.queue
                .write_buffer(&buffer, (k * WRITE_PIECE) as u64, piece);
            *staged += piece.len() as u64;
            if *staged >= WRITE_PIECE as u64 {
                self.queue.submit(None);
                // A lost device is told by the error scope or the next wait.
                let _ = self.device.poll(wgpu::PollType::Wait {
                    submission_index: None,
                    timeout: Some(std::time::Duration::from_secs(600)),
                });
                *staged = 0;
            }
        }
        buffer
    }

    /// Waits for all submitted work; a lost device or a timeout is an error, not a hang.
    pub fn wait(&self) -> Result<()> {
        self.device
            .poll(wgpu::PollType::Wait {
                submission_index: None,
                timeout: Some(std::time::Duration::from_secs(600)),
            })
            .map_err(|e| anyhow!("GPU wait failed: {e}"))?;
        self.check()
    }

    /// Runs `f` inside validation and out-of-memory error scopes and returns their first error.
    pub fn scoped<T>(&self, what: &str, f: impl FnOnce() -> T) -> Result<T> {
        let oom = self.device.push_error_scope(wgpu::ErrorFilter::OutOfMemory);
        let validation = self.device.push_error_scope(wgpu::ErrorFilter::Validation);
        let value = f();
        let errors = [
            pollster::block_on(validation.pop()),
            pollster::block_on(oom.pop()),
        ];
        if let Some(e) = errors.into_iter().flatten().next() {
            bail!("{what}: {}", e.to_string().replace('\n', " "));
        }
        self.check()?;
        Ok(value)
    }
}

/// One line per adapter for `traco info`.
pub fn describe(adapter: &wgpu::Adapter) -> String {
    let i = adapter.get_info();
    let l = adapter.limits();
    format!(
        "{} | {:?} | {:?} | driver {} {} | max storage binding {} MiB, max buffer {} MiB, storage buffers/stage {}, workgroup invocations {}, subgroups {}, ray queries {}",
        i.name,
        i.backend,
        i.device_type,
        i.driver,
        i.driver_info,
        l.max_storage_buffer_binding_size >> 20,
        l.max_buffer_size >> 20,
        l.max_storage_buffers_per_shader_stage,
        l.max_compute_invocations_per_workgroup,
        match adapter.features().contains(wgpu::Features::SUBGROUP) {
            true => format!("of {}..{}", i.subgroup_min_size, i.subgroup_max_size),
            false => "no".to_string(),
        },
        // Hardware ray tracing through inline ray queries (VK_KHR_ray_query on Vulkan).
        if adapter
            .features()
            .contains(wgpu::Features::EXPERIMENTAL_RAY_QUERY)
        {
            "yes"
        } else {
            "no"
        }
    )
}
