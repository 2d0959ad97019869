//! The wgpu backend: the per-env step of `decide()` as a WGSL compute kernel (`kernels/decide.wgsl`), on
//! any Vulkan adapter (NVIDIA, or Mesa's lavapipe on CPU-only machines). Bit-identical to the CPU backend:
//! the same Philox streams and the same integer decisions.
//!
//! What lives where:
//! - On the device, for the explorer's lifetime: `env_task`, the env state (`hold`, `head`), the task
//!   table, and the `resample` output. The `head` state buffer *is* the `head` output (after a step each
//!   env's state head is the head that acts), so the step copies it straight to the readback.
//! - Per step, host → device: 16 bytes of step parameters, the reset flags (only when some are given),
//!   and the task table (only when its version moved). Device → host: `head` and `resample`.
//! - A ring of `RING` slots, each with one upload buffer (MAP_WRITE) and two readback buffers
//!   (MAP_READ). A step writes into slot s's upload buffer, which is already mapped (it was re-mapped
//!   asynchronously after its last use), and reads its outputs from slot s's readback buffers, which were
//!   unmapped just before the copy into them. Nothing is allocated per step.
//!
//! Outputs without another copy: `Outputs` points straight into slot s's mapped readback memory, which
//! stays mapped until slot s comes round again, `RING` steps later. So the outputs of a step stay intact
//! through the next `RING - 1` steps (the API promises one). Reading an older view never crashes: on
//! Vulkan, wgpu-hal's allocator maps host-visible memory persistently when the buffer is created and
//! unmaps it only when the buffer is freed (`Buffer::unmap` only hands access back to the GPU), and the
//! buffers live as long as the backend; such a view just sees later steps' values.

use std::sync::atomic::{AtomicU8, Ordering};
use std::sync::{Arc, Mutex};
use std::time::Duration;

use crate::backend::{Backend, EnvStates, Outputs};
use crate::error::{Error, Result};
use crate::tasks::TaskTable;

/// Name (case-insensitive substring) of the adapter to use, "software" for the CPU one (lavapipe), or
/// "pci:<bus id>" for the adapter at that PCI address (e.g. CUDA's "00000000:3B:00", for one GPU per shard).
pub const ADAPTER_ENV: &str = "MTLEVY_WGPU_ADAPTER";
/// Seconds a step may wait for the device before it fails (default `DEFAULT_TIMEOUT`).
pub const TIMEOUT_ENV: &str = "MTLEVY_WGPU_TIMEOUT_S";
/// Testing aids: pretend the adapter allows at most this many bytes per buffer / per storage binding.
pub const MAX_BUFFER_ENV: &str = "MTLEVY_WGPU_MAX_BUFFER_BYTES";
pub const MAX_BINDING_ENV: &str = "MTLEVY_WGPU_MAX_BINDING_BYTES";
/// "0": build Philox's multiply from 16-bit halves even where the adapter has 64-bit integers.
pub const INT64_ENV: &str = "MTLEVY_WGPU_INT64";

const DEFAULT_TIMEOUT: Duration = Duration::from_secs(60);
/// Slots of the staging ring. Two suffice for a step that waits for its own results; three keep a step's
/// outputs intact for two more steps, a margin for callers that hold on to a view a little too long.
pub const RING: usize = 3;
/// Invocations per workgroup; keep equal to WORKGROUP in kernels/decide.wgsl.
const WORKGROUP: u32 = 128;
/// Envs per invocation (one quad).
const QUAD: usize = 4;
/// Bytes of the per-step parameters at the start of each upload buffer (struct Step in decide.wgsl).
const STEP_BYTES: u64 = 16;
/// Bytes of the per-chunk constants (struct Chunk in decide.wgsl).
const CHUNK_BYTES: u64 = 32;
/// Bytes of the two kernel timestamps at the end of each `resample` readback buffer.
const TIMESTAMP_BYTES: u64 = 16;

const MULHI_U32_WGSL: &str = include_str!("../kernels/mulhi_u32.wgsl");
const MULHI_U64_WGSL: &str = include_str!("../kernels/mulhi_u64.wgsl");
const PHILOX_WGSL: &str = include_str!("../kernels/philox.wgsl");
const DECIDE_WGSL: &str = include_str!("../kernels/decide.wgsl");
const KAT_WGSL: &str = include_str!("../kernels/philox_kat.wgsl");

/// A kernel's full source: `mulhi` (one wide multiply where the device has 64-bit integers, 16-bit
/// halves elsewhere; the same bits either way), Philox, then the kernel itself.
fn kernel_source(int64: bool, kernel: &str) -> String {
    let mulhi = if int64 {
        MULHI_U64_WGSL
    } else {
        MULHI_U32_WGSL
    };
    [mulhi, PHILOX_WGSL, kernel].concat()
}

/// Bindings of `kernels/decide.wgsl`, group 0 (the numbers must match the kernel's comments).
#[repr(u32)]
#[derive(Clone, Copy)]
enum DecideBinding {
    /// uniform: step counter (lo, hi) and whether reset flags came; copied from the upload ring.
    Step = 0,
    /// uniform: key, first env, env count and table shape of one chunk; written at construction.
    Chunk = 1,
    /// storage, read: the task of each env.
    EnvTask = 2,
    /// storage, rw: `EnvState::hold` of each env.
    Hold = 3,
    /// storage, rw: `EnvState::head` of each env, which is also the `head` output.
    Head = 4,
    /// storage, rw: the `resample` output, one 0/1 byte per env.
    Resample = 5,
    /// storage, read: the reset flags, one 0/1 byte per env.
    Reset = 6,
    /// storage, read: the task table, cand_len | cand | thresholds.
    Table = 7,
}

/// How to open the device. `from_env` fills what the caller left open from the environment.
#[derive(Clone, Debug, PartialEq)]
pub struct GpuOptions {
    /// Adapter name (case-insensitive substring), "software" (or "cpu") for a CPU adapter,
    /// "pci:<domain>:<bus>:<device>[.<function>]" (hex) for the adapter at that PCI address, `None`: the
    /// best one (discrete, integrated, virtual, other, then CPU).
    pub adapter: Option<String>,
    /// Refuse software adapters unless one was named (what backend "auto" asks).
    pub hardware_only: bool,
    /// Longest wait for the device in one call before it fails (a hung device never hangs the caller).
    pub timeout: Duration,
    /// Cap on the adapter's `max_buffer_size` (testing: simulate a smaller adapter).
    pub max_buffer_bytes: Option<u64>,
    /// Cap on the adapter's `max_storage_buffer_binding_size` (testing: forces several dispatches).
    pub max_binding_bytes: Option<u64>,
    /// Cap on `max_compute_workgroups_per_dimension` (testing: forces 2-D grids and more chunks).
    pub max_workgroups_per_dim: Option<u32>,
    /// Use 64-bit integers for Philox's multiply where the adapter has them (`MTLEVY_WGPU_INT64=0`: never).
    pub int64: bool,
}

impl Default for GpuOptions {
    fn default() -> Self {
        Self {
            adapter: None,
            hardware_only: false,
            timeout: DEFAULT_TIMEOUT,
            max_buffer_bytes: None,
            max_binding_bytes: None,
            max_workgroups_per_dim: None,
            int64: true,
        }
    }
}

impl GpuOptions {
    /// `adapter` (if given) wins over `MTLEVY_WGPU_ADAPTER`; the other fields come from their variables.
    pub fn from_env(adapter: Option<String>) -> Result<Self> {
        let var = |name: &str| std::env::var(name).ok().filter(|v| !v.trim().is_empty());
        let number = |name: &'static str| -> Result<Option<u64>> {
            var(name)
                .map(|v| {
                    v.trim()
                        .parse::<u64>()
                        .map_err(|_| crate::error::invalid(name, "a whole number of bytes", v))
                })
                .transpose()
        };
        let timeout = match var(TIMEOUT_ENV) {
            None => DEFAULT_TIMEOUT,
            Some(v) => match v.trim().parse::<f64>() {
                Ok(s) if s.is_finite() && s > 0.0 => Duration::from_secs_f64(s),
                _ => {
                    return Err(crate::error::invalid(
                        TIMEOUT_ENV,
                        "a positive number of seconds",
                        v,
                    ))
                }
            },
        };
        Ok(Self {
            adapter: adapter
                .filter(|a| !a.trim().is_empty())
                .or_else(|| var(ADAPTER_ENV)),
            hardware_only: false,
            timeout,
            max_buffer_bytes: number(MAX_BUFFER_ENV)?,
            max_binding_bytes: number(MAX_BINDING_ENV)?,
            max_workgroups_per_dim: None,
            int64: var(INT64_ENV).is_none_or(|v| v.trim() != "0"),
        })
    }
}

fn device_type_name(t: wgpu::DeviceType) -> &'static str {
    match t {
        wgpu::DeviceType::DiscreteGpu => "discrete",
        wgpu::DeviceType::IntegratedGpu => "integrated",
        wgpu::DeviceType::VirtualGpu => "virtual",
        wgpu::DeviceType::Cpu => "cpu",
        wgpu::DeviceType::Other => "other",
    }
}

fn instance() -> wgpu::Instance {
    let mut desc = wgpu::InstanceDescriptor::new_without_display_handle();
    desc.backends = wgpu::Backends::VULKAN;
    desc.flags = wgpu::InstanceFlags::empty().with_env();
    wgpu::Instance::new(desc)
}

/// The Vulkan adapters wgpu sees on this machine: (name, device type, driver), where the device type is
/// "discrete", "integrated", "virtual", "cpu" or "other".
pub fn adapters() -> Vec<(String, String, String)> {
    pollster::block_on(instance().enumerate_adapters(wgpu::Backends::VULKAN))
        .iter()
        .map(|a| {
            let info = a.get_info();
            let driver = format!("{} {}", info.driver, info.driver_info)
                .trim()
                .to_string();
            (
                info.name,
                device_type_name(info.device_type).to_string(),
                driver,
            )
        })
        .collect()
}

/// A PCI address "domain:bus:device[.function]" (hex, any width or case) as (domain, bus, device); the
/// function is ignored. wgpu writes "0000:3b:00.0", CUDA (and Warp) "00000000:3B:00".
fn parse_pci(s: &str) -> Option<(u32, u32, u32)> {
    let s = s.trim();
    let s = s.split_once('.').map_or(s, |(head, _)| head);
    let mut parts = s.split(':').map(|p| u32::from_str_radix(p, 16).ok());
    let (d, b, v) = (parts.next()??, parts.next()??, parts.next()??);
    parts.next().is_none().then_some((d, b, v))
}

fn pick_adapter(instance: &wgpu::Instance, options: &GpuOptions) -> Result<wgpu::Adapter> {
    let all = pollster::block_on(instance.enumerate_adapters(wgpu::Backends::VULKAN));
    let listing = all
        .iter()
        .map(|a| {
            let i = a.get_info();
            format!("{:?} ({})", i.name, device_type_name(i.device_type))
        })
        .collect::<Vec<_>>()
        .join(", ");
    if all.is_empty() {
        return Err(Error::NoAdapter(
            "no Vulkan adapter found (no Vulkan driver? On a CPU-only machine install Mesa's lavapipe: \
             apt-get install mesa-vulkan-drivers libvulkan1)"
                .into(),
        ));
    }
    let is_cpu = |a: &wgpu::Adapter| a.get_info().device_type == wgpu::DeviceType::Cpu;
    let found = match options.adapter.as_deref().map(str::trim) {
        Some(s) if s.eq_ignore_ascii_case("software") || s.eq_ignore_ascii_case("cpu") => all
            .into_iter()
            .find(is_cpu)
            .ok_or_else(|| format!("no software (CPU) adapter among {listing}")),
        Some(s) if s.len() > 4 && s[..4].eq_ignore_ascii_case("pci:") => match parse_pci(&s[4..]) {
            None => Err(format!(
                "adapter {s:?}: expected pci:<domain>:<bus>:<device>[.<function>] in hex"
            )),
            Some(want) => {
                let buses = all
                    .iter()
                    .map(|a| format!("{:?}", a.get_info().device_pci_bus_id))
                    .collect::<Vec<_>>()
                    .join(", ");
                all.into_iter()
                    .find(|a| parse_pci(&a.get_info().device_pci_bus_id) == Some(want))
                    .ok_or_else(|| {
                        format!("no adapter at PCI address {s:?} among {listing} (bus ids {buses})")
                    })
            }
        },
        Some(name) => {
            let want = name.to_lowercase();
            all.into_iter()
                .find(|a| a.get_info().name.to_lowercase().contains(&want))
                .ok_or_else(|| format!("no adapter whose name contains {name:?} among {listing}"))
        }
        None => {
            let rank = |a: &wgpu::Adapter| match a.get_info().device_type {
                wgpu::DeviceType::DiscreteGpu => 0,
                wgpu::DeviceType::IntegratedGpu => 1,
                wgpu::DeviceType::VirtualGpu => 2,
                wgpu::DeviceType::Other => 3,
                wgpu::DeviceType::Cpu => 4,
            };
            let best = all.into_iter().min_by_key(rank).expect("not empty");
            if options.hardware_only && is_cpu(&best) {
                Err(format!("no GPU adapter, only software ones: {listing}"))
            } else {
                Ok(best)
            }
        }
    };
    found.map_err(Error::NoAdapter)
}

/// Device errors reported from wgpu's callbacks (another thread, possibly), drained after each wait.
#[derive(Default)]
struct ErrorSink {
    lost: Mutex<Option<String>>,
    errors: Mutex<Vec<wgpu::Error>>,
}

/// Maps a wgpu error to ours: out-of-memory, or a backend error with wgpu's description.
fn classify(e: &wgpu::Error, doing: &str) -> Error {
    match e {
        wgpu::Error::OutOfMemory { .. } => {
            Error::OutOfMemory(format!("the GPU ran out of memory {doing}"))
        }
        wgpu::Error::Validation { description, .. } => Error::Gpu(format!(
            "wgpu rejected a command {doing} (a bug in mtlevy): {description}"
        )),
        wgpu::Error::Internal { description, .. } => {
            Error::Gpu(format!("wgpu failed {doing}: {description}"))
        }
    }
}

/// A device, its queue, and how its errors reach us.
struct Gpu {
    device: wgpu::Device,
    queue: wgpu::Queue,
    info: wgpu::AdapterInfo,
    limits: wgpu::Limits,
    sink: Arc<ErrorSink>,
    timestamps: bool,
    /// The kernels use 64-bit integers (SHADER_INT64).
    int64: bool,
    timeout: Duration,
}

impl Gpu {
    fn open(options: &GpuOptions) -> Result<Self> {
        let instance = instance();
        let adapter = pick_adapter(&instance, options)?;
        let info = adapter.get_info();
        // Ask for everything the adapter allows: large N needs large buffers.
        let limits = adapter.limits();
        let timestamps = adapter.features().contains(wgpu::Features::TIMESTAMP_QUERY);
        let int64 = options.int64 && adapter.features().contains(wgpu::Features::SHADER_INT64);
        let mut features = wgpu::Features::empty();
        features.set(wgpu::Features::TIMESTAMP_QUERY, timestamps);
        features.set(wgpu::Features::SHADER_INT64, int64);
        let desc = wgpu::DeviceDescriptor {
            label: Some("mtlevy"),
            required_features: features,
            required_limits: limits.clone(),
            ..Default::default()
        };
        let (device, queue) = pollster::block_on(adapter.request_device(&desc)).map_err(|e| {
            Error::NoAdapter(format!("cannot open a device on {:?}: {e}", info.name))
        })?;
        let sink = Arc::new(ErrorSink::default());
        // wgpu's default handler panics; ours records the error for the next check instead.
        let errors = Arc::clone(&sink);
        device.on_uncaptured_error(Arc::new(move |e| {
            errors
                .errors
                .lock()
                .unwrap_or_else(|p| p.into_inner())
                .push(e)
        }));
        let lost = Arc::clone(&sink);
        device.set_device_lost_callback(move |reason, message| {
            *lost.lost.lock().unwrap_or_else(|p| p.into_inner()) =
                Some(format!("{reason:?}: {message}"));
        });
        let mut limits = device.limits();
        if let Some(cap) = options.max_buffer_bytes {
            limits.max_buffer_size = limits.max_buffer_size.min(cap);
        }
        if let Some(cap) = options.max_workgroups_per_dim {
            limits.max_compute_workgroups_per_dimension =
                limits.max_compute_workgroups_per_dimension.min(cap.max(1));
        }
        if let Some(cap) = options.max_binding_bytes {
            limits.max_storage_buffer_binding_size =
                limits.max_storage_buffer_binding_size.min(cap);
        }
        Ok(Self {
            device,
            queue,
            info,
            limits,
            sink,
            timestamps,
            int64,
            timeout: options.timeout,
        })
    }

    /// The first error the device reported since the last check, if any.
    fn check(&self, doing: &str) -> Result<()> {
        if let Some(why) = self
            .sink
            .lost
            .lock()
            .unwrap_or_else(|p| p.into_inner())
            .clone()
        {
            return Err(Error::DeviceLost(format!(
                "the GPU device {:?} was lost ({why})",
                self.info.name
            )));
        }
        let mut errors = self.sink.errors.lock().unwrap_or_else(|p| p.into_inner());
        match errors.first() {
            Some(e) => {
                let err = classify(e, doing);
                errors.clear();
                Err(err)
            }
            None => Ok(()),
        }
    }

    /// Blocks until `index` has run (or, with `None`, all work so far), at most `timeout`.
    fn wait(&self, index: Option<wgpu::SubmissionIndex>, doing: &str) -> Result<()> {
        let poll = self.device.poll(wgpu::PollType::Wait {
            submission_index: index,
            timeout: Some(self.timeout),
        });
        if poll.is_err() {
            // A failed wait skips wgpu's maintenance, which is what reports a destroyed device as lost.
            let _ = self.device.poll(wgpu::PollType::Poll);
        }
        self.check(doing)?;
        match poll {
            Ok(_) => Ok(()),
            // Our own fresh index is unknown only when wgpu refused the submission.
            Err(wgpu::PollError::WrongSubmissionIndex(..)) => Err(Error::DeviceLost(format!(
                "the GPU device {:?} refused work {doing}; it is probably lost",
                self.info.name
            ))),
            Err(wgpu::PollError::Timeout) => Err(Error::Gpu(format!(
                "the GPU device {:?} did not finish {doing} within {:.1} s (set {TIMEOUT_ENV} to wait longer)",
                self.info.name,
                self.timeout.as_secs_f64()
            ))),
        }
    }

    /// Runs `create` inside out-of-memory and validation error scopes, and returns what they caught.
    fn scoped<T>(&self, doing: &str, create: impl FnOnce() -> T) -> Result<T> {
        let oom = self.device.push_error_scope(wgpu::ErrorFilter::OutOfMemory);
        let validation = self.device.push_error_scope(wgpu::ErrorFilter::Validation);
        let value = create();
        let invalid = pollster::block_on(validation.pop());
        let out_of_memory = pollster::block_on(oom.pop());
        match out_of_memory.or(invalid) {
            Some(e) => Err(classify(&e, doing)),
            None => self.check(doing).map(|()| value),
        }
    }

    fn buffer(
        &self,
        label: &str,
        size: u64,
        usage: wgpu::BufferUsages,
        mapped: bool,
    ) -> Result<wgpu::Buffer> {
        if size > self.limits.max_buffer_size {
            return Err(Error::BufferTooLarge {
                what: label.to_string(),
                bytes: size,
                limit: self.limits.max_buffer_size,
                limit_name: "max_buffer_size",
                adapter: self.info.name.clone(),
            });
        }
        Ok(self.device.create_buffer(&wgpu::BufferDescriptor {
            label: Some(label),
            size,
            usage,
            mapped_at_creation: mapped,
        }))
    }

    fn describe(&self) -> String {
        format!(
            "wgpu ({}, {})",
            self.info.name,
            device_type_name(self.info.device_type)
        )
    }
}

/// Map state of a staging buffer, set by its `map_async` callback.
const PENDING: u8 = 0;
const MAPPED: u8 = 1;
const FAILED: u8 = 2;

fn map(buffer: &wgpu::Buffer, mode: wgpu::MapMode, state: &Arc<AtomicU8>) {
    state.store(PENDING, Ordering::Release);
    let s = Arc::clone(state);
    buffer.map_async(mode, .., move |r| {
        s.store(if r.is_ok() { MAPPED } else { FAILED }, Ordering::Release)
    });
}

/// One slot of the staging ring.
struct Slot {
    /// Host → device: step parameters | task table | reset flags (layout in `UploadLayout`).
    upload: wgpu::Buffer,
    upload_state: Arc<AtomicU8>,
    /// Device → host: `head` (u32 per env) and `resample` (byte per env, then the two timestamps).
    head: wgpu::Buffer,
    head_state: Arc<AtomicU8>,
    resample: wgpu::Buffer,
    resample_state: Arc<AtomicU8>,
    /// The readback buffers are mapped for read (holding an earlier step's outputs).
    read_mapped: bool,
}

/// Byte offsets in an upload buffer.
#[derive(Clone, Copy)]
struct UploadLayout {
    table: u64,
    table_bytes: u64,
    reset: u64,
    reset_bytes: u64,
    total: u64,
}

/// One dispatch over a contiguous range of envs (a chunk), so that no storage binding exceeds the
/// adapter's `max_storage_buffer_binding_size`.
struct Chunk {
    bind_group: wgpu::BindGroup,
    /// Workgroups in x and y (a 2-D grid beyond `max_compute_workgroups_per_dimension`).
    groups: (u32, u32),
    _constants: wgpu::Buffer,
}

pub struct GpuBackend {
    gpu: Gpu,
    n: usize,
    /// Envs rounded up to whole quads: the length of every per-env device array.
    n_quad_envs: usize,
    pipeline: wgpu::ComputePipeline,
    chunks: Vec<Chunk>,
    step_params: wgpu::Buffer,
    table: wgpu::Buffer,
    hold: wgpu::Buffer,
    head: wgpu::Buffer,
    resample: wgpu::Buffer,
    reset: wgpu::Buffer,
    queries: Option<(wgpu::QuerySet, wgpu::Buffer)>,
    layout: UploadLayout,
    ring: Vec<Slot>,
    next: usize,
    /// `TaskTable::version` of the table on the device.
    table_version: Option<u64>,
    /// Outputs of the last step: pointers into a mapped readback slot.
    out_head: *const u32,
    out_resample: *const bool,
    last_kernel_ns: Option<f64>,
    /// After a device error, every later call fails with it (the device state is unknown).
    broken: Option<Error>,
}

// The raw pointers point into buffers this backend owns and are read only through `&mut self` (`step`);
// every wgpu type is Send + Sync on native targets.
unsafe impl Send for GpuBackend {}
unsafe impl Sync for GpuBackend {}

fn as_bytes(v: &[u32]) -> &[u8] {
    // SAFETY: u32 has no padding and every byte of it is initialised.
    unsafe { std::slice::from_raw_parts(v.as_ptr().cast(), std::mem::size_of_val(v)) }
}

fn round_up(x: usize, to: usize) -> usize {
    x.div_ceil(to) * to
}

/// The table as the kernel reads it: cand_len[T] | cand[T * n] | thresholds[T * K] (see tasks.rs).
fn table_words(table: &TaskTable) -> (usize, usize) {
    let cand_off = table.n_tasks();
    (cand_off, cand_off + table.cand().len())
}

fn write_table(view: &mut wgpu::BufferViewMut, at: u64, table: &TaskTable) {
    let (cand_off, thr_off) = table_words(table);
    let at = at as usize;
    for (off, part) in [
        (0, table.cand_len()),
        (cand_off, table.cand()),
        (thr_off, table.thresholds()),
    ] {
        let start = at + 4 * off;
        view.slice(start..start + 4 * part.len())
            .copy_from_slice(as_bytes(part));
    }
}

impl GpuBackend {
    /// Opens the device and uploads `env_task`; `table` fixes the table's shape (T, n, K).
    pub fn new(
        env_task: &[u32],
        key: [u32; 2],
        table: &TaskTable,
        options: &GpuOptions,
    ) -> Result<Self> {
        let n = env_task.len();
        if n == 0 || n > u32::MAX as usize {
            return Err(crate::error::invalid("env_task", "1 to 2^32 - 1 envs", n));
        }
        let gpu = Gpu::open(options)?;
        let n_quad_envs = round_up(n, QUAD);
        let (cand_off, thr_off) = table_words(table);
        let table_len = thr_off + table.thresholds().len();
        let table_bytes = 4 * table_len as u64;
        let reset_bytes = n_quad_envs as u64;
        let layout = UploadLayout {
            table: STEP_BYTES,
            table_bytes,
            reset: STEP_BYTES + table_bytes,
            reset_bytes,
            total: STEP_BYTES + table_bytes + reset_bytes,
        };
        let limits = gpu.limits.clone();
        let too_large =
            |what: &str, bytes: u64, limit: u64, limit_name: &'static str| Error::BufferTooLarge {
                what: what.to_string(),
                bytes,
                limit,
                limit_name,
                adapter: gpu.info.name.clone(),
            };
        let max_binding = limits.max_storage_buffer_binding_size;
        if table_bytes > max_binding {
            return Err(too_large(
                "the task table",
                table_bytes,
                max_binding,
                "max_storage_buffer_binding_size",
            ));
        }
        // Chunks start at multiples of `align` envs, so every binding offset (4 bytes per env for the u32
        // arrays, 1 for the byte arrays) meets min_storage_buffer_offset_alignment.
        let align = (limits.min_storage_buffer_offset_alignment as usize).max(256);
        let max_groups = u64::from(limits.max_compute_workgroups_per_dimension);
        let dispatch_envs = max_groups * max_groups * u64::from(WORKGROUP) * QUAD as u64;
        let chunk_envs = ((max_binding / 4).min(dispatch_envs) as usize / align) * align;
        if chunk_envs == 0 {
            return Err(too_large(
                "a chunk of envs",
                4 * align as u64,
                max_binding,
                "max_storage_buffer_binding_size",
            ));
        }

        use wgpu::BufferUsages as U;
        let quad_bytes = 4 * n_quad_envs as u64;
        // Device arrays (task, hold, head, resample, reset, table) and the staging ring.
        let total = 3 * quad_bytes + 2 * reset_bytes + table_bytes;
        let total = total + RING as u64 * (layout.total + quad_bytes + reset_bytes);
        let doing = format!(
            "creating the GPU buffers ({:.1} MiB for {n} envs)",
            total as f64 / 1048576.0
        );
        let created = gpu.scoped(&doing, || -> Result<_> {
            let storage = U::STORAGE | U::COPY_DST | U::COPY_SRC;
            let task_buf = gpu.buffer("env_task", quad_bytes, storage, false)?;
            let hold = gpu.buffer("hold", quad_bytes, storage, false)?;
            let head = gpu.buffer("head", quad_bytes, storage, false)?;
            let resample = gpu.buffer("resample", reset_bytes, storage, false)?;
            let reset = gpu.buffer("reset", reset_bytes, U::STORAGE | U::COPY_DST, false)?;
            let table_buf = gpu.buffer("table", table_bytes, U::STORAGE | U::COPY_DST, false)?;
            let step_params = gpu.buffer("step", STEP_BYTES, U::UNIFORM | U::COPY_DST, false)?;
            let mut ring = Vec::with_capacity(RING);
            for s in 0..RING {
                let name = |what: &str| format!("{what} staging {s}");
                ring.push(Slot {
                    upload: gpu.buffer(
                        &name("upload"),
                        layout.total.next_multiple_of(8),
                        U::MAP_WRITE | U::COPY_SRC,
                        true,
                    )?,
                    upload_state: Arc::new(AtomicU8::new(MAPPED)),
                    head: gpu.buffer(
                        &name("head"),
                        quad_bytes,
                        U::MAP_READ | U::COPY_DST,
                        false,
                    )?,
                    head_state: Arc::new(AtomicU8::new(PENDING)),
                    resample: gpu.buffer(
                        &name("resample"),
                        reset_bytes + TIMESTAMP_BYTES,
                        U::MAP_READ | U::COPY_DST,
                        false,
                    )?,
                    resample_state: Arc::new(AtomicU8::new(PENDING)),
                    read_mapped: false,
                });
            }
            let queries = gpu.timestamps.then(|| {
                let set = gpu.device.create_query_set(&wgpu::QuerySetDescriptor {
                    label: Some("decide timestamps"),
                    ty: wgpu::QueryType::Timestamp,
                    count: 2,
                });
                let resolve = gpu.device.create_buffer(&wgpu::BufferDescriptor {
                    label: Some("timestamp resolve"),
                    size: TIMESTAMP_BYTES,
                    usage: U::QUERY_RESOLVE | U::COPY_SRC,
                    mapped_at_creation: false,
                });
                (set, resolve)
            });
            Ok((
                task_buf,
                hold,
                head,
                resample,
                reset,
                table_buf,
                step_params,
                ring,
                queries,
            ))
        })??;
        let (task_buf, hold, head, resample, reset, table_buf, step_params, ring, queries) =
            created;

        let pipeline_parts = gpu.scoped("building the decide kernel", || {
            let module = gpu
                .device
                .create_shader_module(wgpu::ShaderModuleDescriptor {
                    label: Some("decide.wgsl"),
                    source: wgpu::ShaderSource::Wgsl(kernel_source(gpu.int64, DECIDE_WGSL).into()),
                });
            let entry =
                |b: DecideBinding, ty: wgpu::BufferBindingType| wgpu::BindGroupLayoutEntry {
                    binding: b as u32,
                    visibility: wgpu::ShaderStages::COMPUTE,
                    ty: wgpu::BindingType::Buffer {
                        ty,
                        has_dynamic_offset: false,
                        min_binding_size: None,
                    },
                    count: None,
                };
            let read = wgpu::BufferBindingType::Storage { read_only: true };
            let rw = wgpu::BufferBindingType::Storage { read_only: false };
            let uniform = wgpu::BufferBindingType::Uniform;
            let bgl = gpu
                .device
                .create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
                    label: Some("decide bindings"),
                    entries: &[
                        entry(DecideBinding::Step, uniform),
                        entry(DecideBinding::Chunk, uniform),
                        entry(DecideBinding::EnvTask, read),
                        entry(DecideBinding::Hold, rw),
                        entry(DecideBinding::Head, rw),
                        entry(DecideBinding::Resample, rw),
                        entry(DecideBinding::Reset, read),
                        entry(DecideBinding::Table, read),
                    ],
                });
            let layout = gpu
                .device
                .create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
                    label: Some("decide"),
                    bind_group_layouts: &[Some(&bgl)],
                    immediate_size: 0,
                });
            let pipeline = gpu
                .device
                .create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
                    label: Some("decide"),
                    layout: Some(&layout),
                    module: &module,
                    entry_point: Some("decide"),
                    compilation_options: Default::default(),
                    cache: None,
                });
            (bgl, pipeline)
        })?;
        let (bgl, pipeline) = pipeline_parts;

        let chunks = gpu.scoped("binding the GPU buffers", || -> Result<Vec<Chunk>> {
            let mut chunks = Vec::new();
            for first in (0..n).step_by(chunk_envs) {
                let len = chunk_envs.min(n - first);
                let padded = round_up(len, QUAD) as u64;
                let words = [
                    key[0],
                    key[1],
                    first as u32,
                    len as u32,
                    table.n_neighbors() as u32,
                    table.n_thresholds() as u32,
                    cand_off as u32,
                    thr_off as u32,
                ];
                let constants =
                    gpu.buffer("chunk", CHUNK_BYTES, U::UNIFORM | U::COPY_DST, false)?;
                gpu.queue.write_buffer(&constants, 0, as_bytes(&words));
                fn range(
                    b: &wgpu::Buffer,
                    first: usize,
                    padded: u64,
                    bytes_per_env: u64,
                ) -> wgpu::BindingResource<'_> {
                    wgpu::BindingResource::Buffer(wgpu::BufferBinding {
                        buffer: b,
                        offset: first as u64 * bytes_per_env,
                        size: wgpu::BufferSize::new(padded * bytes_per_env),
                    })
                }
                let range = |b, bytes_per_env| range(b, first, padded, bytes_per_env);
                let at = |b: DecideBinding, resource| wgpu::BindGroupEntry {
                    binding: b as u32,
                    resource,
                };
                let bind_group = gpu.device.create_bind_group(&wgpu::BindGroupDescriptor {
                    label: Some("decide chunk"),
                    layout: &bgl,
                    entries: &[
                        at(DecideBinding::Step, step_params.as_entire_binding()),
                        at(DecideBinding::Chunk, constants.as_entire_binding()),
                        at(DecideBinding::EnvTask, range(&task_buf, 4)),
                        at(DecideBinding::Hold, range(&hold, 4)),
                        at(DecideBinding::Head, range(&head, 4)),
                        at(DecideBinding::Resample, range(&resample, 1)),
                        at(DecideBinding::Reset, range(&reset, 1)),
                        at(DecideBinding::Table, table_buf.as_entire_binding()),
                    ],
                });
                let groups = (padded / QUAD as u64).div_ceil(u64::from(WORKGROUP));
                let x = groups.min(max_groups);
                chunks.push(Chunk {
                    bind_group,
                    groups: (x as u32, groups.div_ceil(x) as u32),
                    _constants: constants,
                });
            }
            Ok(chunks)
        })??;

        // The env tasks, once; the state buffers start zeroed (wgpu zero-initialises every buffer).
        gpu.queue.write_buffer(&task_buf, 0, as_bytes(env_task));
        let index = gpu.queue.submit([]);
        gpu.wait(Some(index), "uploading the env tasks")?;
        drop(task_buf); // The bind groups keep it alive.

        Ok(Self {
            gpu,
            n,
            n_quad_envs,
            pipeline,
            chunks,
            step_params,
            table: table_buf,
            hold,
            head,
            resample,
            reset,
            queries,
            layout,
            ring,
            next: 0,
            table_version: None,
            out_head: std::ptr::null(),
            out_resample: std::ptr::null(),
            last_kernel_ns: None,
            broken: None,
        })
    }

    /// The adapter's name (as the driver reports it).
    pub fn adapter_name(&self) -> &str {
        &self.gpu.info.name
    }

    /// Whether the kernel multiplies with 64-bit integers (else with 16-bit halves; same results).
    pub fn uses_int64(&self) -> bool {
        self.gpu.int64
    }

    /// Kernel time of the last step from GPU timestamps (ns), where the adapter supports them.
    pub fn last_kernel_ns(&self) -> Option<f64> {
        self.last_kernel_ns
    }

    /// Dispatches per step (more than one where a binding would exceed the adapter's limit).
    pub fn n_dispatches(&self) -> usize {
        self.chunks.len()
    }

    /// Loses the device on purpose (tests of the error path): every later call must fail cleanly.
    #[doc(hidden)]
    pub fn destroy_device(&self) {
        self.gpu.device.destroy();
    }

    /// Waits (at most the timeout) until a staging buffer's `map_async` has completed.
    fn wait_mapped(&self, state: &AtomicU8, doing: &str) -> Result<()> {
        if state.load(Ordering::Acquire) == PENDING {
            self.gpu.wait(None, doing)?;
        }
        match state.load(Ordering::Acquire) {
            MAPPED => Ok(()),
            PENDING => Err(Error::Gpu(format!(
                "a staging buffer was not mapped after {doing}"
            ))),
            _ => {
                self.gpu.check(doing)?;
                Err(Error::DeviceLost(format!(
                    "mapping a staging buffer of {:?} failed {doing}; the device is probably lost",
                    self.gpu.info.name
                )))
            }
        }
    }

    fn step_inner(
        &mut self,
        step: u64,
        episode_start: Option<&[bool]>,
        table: &TaskTable,
    ) -> Result<()> {
        self.gpu.check("before the step")?;
        let doing = "running a step";
        let slot = &self.ring[self.next];
        let layout = self.layout;
        let new_table = self.table_version != Some(table.version());

        // 1. Fill the upload buffer (mapped since its last use) and hand it back to the GPU.
        self.wait_mapped(&slot.upload_state, doing)?;
        {
            let mut view = slot
                .upload
                .get_mapped_range_mut(..)
                .map_err(|e| Error::Gpu(format!("cannot write the upload buffer: {e}")))?;
            let has_reset = u32::from(episode_start.is_some());
            view.slice(..STEP_BYTES as usize)
                .copy_from_slice(as_bytes(&[step as u32, (step >> 32) as u32, has_reset, 0]));
            if new_table {
                write_table(&mut view, layout.table, table);
            }
            if let Some(starts) = episode_start {
                // SAFETY: bool is one byte, 0 or 1.
                let bytes = unsafe {
                    std::slice::from_raw_parts(starts.as_ptr().cast::<u8>(), starts.len())
                };
                let at = layout.reset as usize;
                view.slice(at..at + bytes.len()).copy_from_slice(bytes);
            }
        }
        slot.upload.unmap();
        // 2. The readback buffers go back to the GPU (their outputs are RING - 1 steps old).
        if slot.read_mapped {
            slot.head.unmap();
            slot.resample.unmap();
        }
        let slot = &mut self.ring[self.next];
        slot.read_mapped = false;

        // 3. Copy in, decide, copy out: one submission.
        let device = &self.gpu.device;
        let mut enc = device.create_command_encoder(&wgpu::CommandEncoderDescriptor {
            label: Some("step"),
        });
        enc.copy_buffer_to_buffer(&slot.upload, 0, &self.step_params, 0, STEP_BYTES);
        if new_table {
            enc.copy_buffer_to_buffer(
                &slot.upload,
                layout.table,
                &self.table,
                0,
                layout.table_bytes,
            );
        }
        if episode_start.is_some() {
            enc.copy_buffer_to_buffer(
                &slot.upload,
                layout.reset,
                &self.reset,
                0,
                layout.reset_bytes,
            );
        }
        {
            let timestamp_writes =
                self.queries
                    .as_ref()
                    .map(|(set, _)| wgpu::ComputePassTimestampWrites {
                        query_set: set,
                        beginning_of_pass_write_index: Some(0),
                        end_of_pass_write_index: Some(1),
                    });
            let mut pass = enc.begin_compute_pass(&wgpu::ComputePassDescriptor {
                label: Some("decide"),
                timestamp_writes,
            });
            pass.set_pipeline(&self.pipeline);
            for chunk in &self.chunks {
                pass.set_bind_group(0, &chunk.bind_group, &[]);
                pass.dispatch_workgroups(chunk.groups.0, chunk.groups.1, 1);
            }
        }
        let quad_bytes = 4 * self.n_quad_envs as u64;
        enc.copy_buffer_to_buffer(&self.head, 0, &slot.head, 0, quad_bytes);
        enc.copy_buffer_to_buffer(&self.resample, 0, &slot.resample, 0, layout.reset_bytes);
        if let Some((set, resolve)) = &self.queries {
            enc.resolve_query_set(set, 0..2, resolve, 0);
            enc.copy_buffer_to_buffer(
                resolve,
                0,
                &slot.resample,
                layout.reset_bytes,
                TIMESTAMP_BYTES,
            );
        }
        let index = self.gpu.queue.submit([enc.finish()]);
        // The maps complete when this submission has run; the upload buffer's is awaited RING steps later.
        map(&slot.upload, wgpu::MapMode::Write, &slot.upload_state);
        map(&slot.head, wgpu::MapMode::Read, &slot.head_state);
        map(&slot.resample, wgpu::MapMode::Read, &slot.resample_state);

        // 4. Wait for the outputs and point at them.
        self.gpu.wait(Some(index), doing)?;
        let slot = &self.ring[self.next];
        self.wait_mapped(&slot.head_state, doing)?;
        self.wait_mapped(&slot.resample_state, doing)?;
        let slot = &mut self.ring[self.next];
        slot.read_mapped = true;
        let head_view = slot
            .head
            .get_mapped_range(..)
            .map_err(|e| Error::Gpu(format!("reading head: {e}")))?;
        let res_view = slot
            .resample
            .get_mapped_range(..)
            .map_err(|e| Error::Gpu(format!("reading resample: {e}")))?;
        if head_view.as_ptr().align_offset(std::mem::align_of::<u32>()) != 0 {
            return Err(Error::Gpu(
                "the head readback buffer is not 4-byte aligned".into(),
            ));
        }
        // The pointers outlive the views: the mapping lasts until `unmap` (see the module doc), and a view
        // alive at `unmap` would make wgpu panic.
        self.out_head = head_view.as_ptr().cast();
        self.out_resample = res_view.as_ptr().cast();
        self.last_kernel_ns = self.queries.as_ref().map(|_| {
            let at = layout.reset_bytes as usize;
            let word = |i: usize| {
                u64::from_le_bytes(
                    res_view[at + 8 * i..at + 8 * i + 8]
                        .try_into()
                        .expect("8 bytes"),
                )
            };
            word(1).wrapping_sub(word(0)) as f64 * f64::from(self.gpu.queue.get_timestamp_period())
        });
        drop((head_view, res_view));
        self.table_version = Some(table.version());
        self.next = (self.next + 1) % RING;
        Ok(())
    }

    /// Copies one device array of u32 (the first N) back to the host. Not for the hot path.
    fn read_u32s(&self, buffer: &wgpu::Buffer, what: &str) -> Result<Vec<u32>> {
        let bytes = 4 * self.n_quad_envs as u64;
        let staging = self.gpu.scoped("reading the env states", || {
            self.gpu.buffer(
                what,
                bytes,
                wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
                false,
            )
        })??;
        let mut enc = self.gpu.device.create_command_encoder(&Default::default());
        enc.copy_buffer_to_buffer(buffer, 0, &staging, 0, bytes);
        let index = self.gpu.queue.submit([enc.finish()]);
        let state = Arc::new(AtomicU8::new(PENDING));
        map(&staging, wgpu::MapMode::Read, &state);
        self.gpu.wait(Some(index), "reading the env states")?;
        self.wait_mapped(&state, "reading the env states")?;
        let view = staging
            .get_mapped_range(..)
            .map_err(|e| Error::Gpu(format!("reading {what}: {e}")))?;
        let out = view
            .chunks_exact(4)
            .take(self.n)
            .map(|b| u32::from_le_bytes(b.try_into().expect("4")))
            .collect();
        drop(view);
        staging.unmap();
        Ok(out)
    }

    fn fail(&mut self, e: Error) -> Error {
        // A wrong-length argument leaves the device as it was; anything else may not have.
        if !matches!(e, Error::Length { .. }) {
            self.broken = Some(e.clone());
        }
        e
    }
}

impl Backend for GpuBackend {
    fn describe(&self) -> String {
        self.gpu.describe()
    }

    fn step(
        &mut self,
        step: u64,
        episode_start: Option<&[bool]>,
        table: &TaskTable,
    ) -> Result<Outputs<'_>> {
        if let Some(e) = &self.broken {
            return Err(e.clone());
        }
        if let Some(starts) = episode_start.filter(|s| s.len() != self.n) {
            return Err(Error::Length {
                name: "episode_start",
                expected: self.n,
                got: starts.len(),
            });
        }
        if let Err(e) = self.step_inner(step, episode_start, table) {
            return Err(self.fail(e));
        }
        // SAFETY: both point into a mapped readback slot that this backend owns and that the GPU does not
        // write again before the slot's next turn, RING steps from now; `Outputs` borrows `self` mutably,
        // so in Rust no step can run while they are alive. The kernel writes only 0 or 1 to resample bytes.
        unsafe {
            Ok(Outputs {
                head: std::slice::from_raw_parts(self.out_head, self.n),
                resample: std::slice::from_raw_parts(self.out_resample, self.n),
            })
        }
    }

    fn env_states(&self) -> Result<EnvStates> {
        if let Some(e) = &self.broken {
            return Err(e.clone());
        }
        Ok(EnvStates {
            hold: self.read_u32s(&self.hold, "hold")?,
            head: self.read_u32s(&self.head, "head")?,
        })
    }

    fn set_env_states(&mut self, states: &EnvStates) -> Result<()> {
        if let Some(e) = &self.broken {
            return Err(e.clone());
        }
        for (name, v) in [("hold", &states.hold), ("head", &states.head)] {
            if v.len() != self.n {
                return Err(Error::Length {
                    name,
                    expected: self.n,
                    got: v.len(),
                });
            }
        }
        self.gpu
            .queue
            .write_buffer(&self.hold, 0, as_bytes(&states.hold));
        self.gpu
            .queue
            .write_buffer(&self.head, 0, as_bytes(&states.head));
        let index = self.gpu.queue.submit([]);
        self.gpu
            .wait(Some(index), "restoring the env states")
            .map_err(|e| self.fail(e))
    }
}

/// Measured copy bandwidths of an adapter, in bytes per second (for the benchmark's floors).
#[derive(Clone, Copy, Debug)]
pub struct Bandwidth {
    /// Device memory: a device-to-device copy reads and writes each byte (both counted).
    pub device: f64,
    /// Device → host-visible staging memory (the readback path of `head` and `resample`).
    pub to_host: f64,
    /// Host-visible staging memory → device (the upload path of the reset flags).
    pub to_device: f64,
}

/// Times buffer copies of `bytes` (best of a few rounds of several copies each) on the adapter that
/// `options` selects. Wall time from submit to completion, so it includes one submission's latency.
pub fn probe_bandwidth(options: &GpuOptions, bytes: u64) -> Result<Bandwidth> {
    use wgpu::BufferUsages as U;
    let gpu = Gpu::open(options)?;
    let bytes = bytes.min(gpu.limits.max_buffer_size / 2).max(1 << 20) / 256 * 256;
    let (a, b, down, up) = gpu.scoped("probing the bandwidth", || -> Result<_> {
        let a = gpu.buffer("probe a", bytes, U::COPY_SRC | U::COPY_DST, false)?;
        let b = gpu.buffer("probe b", bytes, U::COPY_SRC | U::COPY_DST, false)?;
        let down = gpu.buffer("probe down", bytes, U::MAP_READ | U::COPY_DST, false)?;
        let up = gpu.buffer("probe up", bytes, U::MAP_WRITE | U::COPY_SRC, true)?;
        Ok((a, b, down, up))
    })??;
    up.unmap();
    let time = |src: &wgpu::Buffer, dst: &wgpu::Buffer| -> Result<f64> {
        const COPIES: u32 = 4;
        let mut best = f64::INFINITY;
        for round in 0..4 {
            let mut enc = gpu.device.create_command_encoder(&Default::default());
            for _ in 0..COPIES {
                enc.copy_buffer_to_buffer(src, 0, dst, 0, bytes);
            }
            let start = std::time::Instant::now();
            let index = gpu.queue.submit([enc.finish()]);
            gpu.wait(Some(index), "probing the bandwidth")?;
            // The first round warms up (page faults, clocks).
            if round > 0 {
                best = best.min(start.elapsed().as_secs_f64());
            }
        }
        Ok(f64::from(COPIES) * bytes as f64 / best)
    };
    Ok(Bandwidth {
        device: 2.0 * time(&a, &b)?,
        to_host: time(&a, &down)?,
        to_device: time(&up, &a)?,
    })
}

/// Runs Philox4x32-10 on the GPU for each (counter, key): the known-answer check of `kernels/philox.wgsl`.
pub fn philox_on_gpu(
    inputs: &[([u32; 4], [u32; 2])],
    options: &GpuOptions,
) -> Result<Vec<[u32; 4]>> {
    use wgpu::BufferUsages as U;
    if inputs.is_empty() {
        return Ok(Vec::new());
    }
    let gpu = Gpu::open(options)?;
    let words: Vec<u32> = inputs
        .iter()
        .flat_map(|(c, k)| [c[0], c[1], c[2], c[3], k[0], k[1], 0, 0])
        .collect();
    let out_bytes = 16 * inputs.len() as u64;
    let groups = u32::try_from(inputs.len().div_ceil(64))
        .map_err(|_| crate::error::invalid("inputs", "fewer", inputs.len()))?;
    let (input, output, staging, pipeline) =
        gpu.scoped("running the Philox check", || -> Result<_> {
            let input = gpu.buffer(
                "kat in",
                4 * words.len() as u64,
                U::STORAGE | U::COPY_DST,
                false,
            )?;
            let output = gpu.buffer("kat out", out_bytes, U::STORAGE | U::COPY_SRC, false)?;
            let staging = gpu.buffer("kat staging", out_bytes, U::MAP_READ | U::COPY_DST, false)?;
            let module = gpu
                .device
                .create_shader_module(wgpu::ShaderModuleDescriptor {
                    label: Some("philox_kat.wgsl"),
                    source: wgpu::ShaderSource::Wgsl(kernel_source(gpu.int64, KAT_WGSL).into()),
                });
            let pipeline = gpu
                .device
                .create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
                    label: Some("kat"),
                    layout: None,
                    module: &module,
                    entry_point: Some("kat"),
                    compilation_options: Default::default(),
                    cache: None,
                });
            Ok((input, output, staging, pipeline))
        })??;
    gpu.queue.write_buffer(&input, 0, as_bytes(&words));
    let bind_group = gpu.scoped("binding the Philox check", || {
        gpu.device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("kat"),
            layout: &pipeline.get_bind_group_layout(0),
            entries: &[
                // 0: input (ctr, key) records; 1: output words (kernels/philox_kat.wgsl).
                wgpu::BindGroupEntry {
                    binding: 0,
                    resource: input.as_entire_binding(),
                },
                wgpu::BindGroupEntry {
                    binding: 1,
                    resource: output.as_entire_binding(),
                },
            ],
        })
    })?;
    let mut enc = gpu.device.create_command_encoder(&Default::default());
    {
        let mut pass = enc.begin_compute_pass(&Default::default());
        pass.set_pipeline(&pipeline);
        pass.set_bind_group(0, &bind_group, &[]);
        pass.dispatch_workgroups(groups, 1, 1);
    }
    enc.copy_buffer_to_buffer(&output, 0, &staging, 0, out_bytes);
    let index = gpu.queue.submit([enc.finish()]);
    let state = Arc::new(AtomicU8::new(PENDING));
    map(&staging, wgpu::MapMode::Read, &state);
    gpu.wait(Some(index), "running the Philox check")?;
    if state.load(Ordering::Acquire) != MAPPED {
        return Err(Error::Gpu(
            "the Philox check's output was not mapped".into(),
        ));
    }
    let view = staging
        .get_mapped_range(..)
        .map_err(|e| Error::Gpu(format!("reading the Philox check: {e}")))?;
    let word = |b: &[u8]| u32::from_le_bytes(b.try_into().expect("4 bytes"));
    let out = view
        .chunks_exact(16)
        .map(|q| {
            [
                word(&q[0..4]),
                word(&q[4..8]),
                word(&q[8..12]),
                word(&q[12..16]),
            ]
        })
        .collect();
    Ok(out)
}

#[cfg(test)]
mod unit {
    use super::*;

    #[test]
    fn pci_addresses_parse_in_wgpu_and_cuda_forms() {
        assert_eq!(parse_pci("0000:3b:00.0"), Some((0, 0x3b, 0)));
        assert_eq!(parse_pci("00000000:3B:00"), Some((0, 0x3b, 0)));
        assert_eq!(parse_pci(" 0001:c1:1f.7 "), Some((1, 0xc1, 0x1f)));
        for bad in ["", "3b:00", "0000:3b:00:00", "0000:zz:00.0", "nvidia"] {
            assert_eq!(parse_pci(bad), None, "{bad}");
        }
    }

    #[test]
    fn out_of_memory_is_named() {
        let e = wgpu::Error::OutOfMemory {
            source: "vkAllocateMemory".into(),
        };
        assert!(
            matches!(classify(&e, "creating"), Error::OutOfMemory(m) if m.contains("out of memory creating"))
        );
    }
}

#[cfg(test)]
#[path = "gpu_tests.rs"]
mod tests;
