//! Adapter and device selection. Works on any wgpu backend, software ones included
//! (Mesa lavapipe through Vulkan, llvmpipe through EGL/GL).

use crate::error::{Error, Result};
use std::fmt;

/// Which wgpu backend to use.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum BackendChoice {
    /// `WGPU_BACKEND` if set, else the best adapter of Vulkan, Metal, DX12, then GL.
    #[default]
    Auto,
    /// Vulkan (lavapipe on a machine without a GPU).
    Vulkan,
    /// OpenGL / GLES through EGL (llvmpipe on a machine without a GPU).
    Gl,
    /// Metal (macOS; wgpu's `metal` backend, compiled on Apple platforms only).
    Metal,
    /// DirectX 12 (Windows; wgpu's `dx12` backend, compiled on Windows only).
    Dx12,
}

impl std::str::FromStr for BackendChoice {
    type Err = Error;
    fn from_str(s: &str) -> Result<Self> {
        match s.to_ascii_lowercase().as_str() {
            "auto" => Ok(Self::Auto),
            "vulkan" | "vk" => Ok(Self::Vulkan),
            "gl" | "gles" | "opengl" => Ok(Self::Gl),
            "metal" | "mtl" => Ok(Self::Metal),
            "dx12" | "d3d12" => Ok(Self::Dx12),
            _ => Err(Error::Invalid(format!(
                "unknown backend '{s}' (expected auto, vulkan, gl, metal or dx12)"
            ))),
        }
    }
}

impl BackendChoice {
    fn backends(self) -> wgpu::Backends {
        match self {
            Self::Auto => wgpu::Backends::from_env().unwrap_or(wgpu::Backends::all()),
            Self::Vulkan => wgpu::Backends::VULKAN,
            Self::Gl => wgpu::Backends::GL,
            Self::Metal => wgpu::Backends::METAL,
            Self::Dx12 => wgpu::Backends::DX12,
        }
    }
}

/// An adapter, its device and queue, and what lightwarp asked of it.
pub struct Gpu {
    /// The adapter that was picked.
    pub adapter: wgpu::Adapter,
    /// The logical device.
    pub device: wgpu::Device,
    /// Its queue.
    pub queue: wgpu::Queue,
    /// Adapter name, backend and driver.
    pub info: wgpu::AdapterInfo,
}

impl fmt::Debug for Gpu {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "Gpu({})", self.describe())
    }
}

impl Gpu {
    /// Opens a device on the best adapter of `choice`; `WGPU_ADAPTER_NAME` (a substring of
    /// the adapter's name, case-insensitive) narrows the choice.
    pub fn new(choice: BackendChoice) -> Result<Gpu> {
        let backends = choice.backends();
        // GL only when nothing else answers: probing EGL is slow and noisy on headless hosts.
        let adapter = match pick(backends - wgpu::Backends::GL) {
            Some(a) => a,
            None => pick(backends & wgpu::Backends::GL).ok_or_else(|| no_adapter(choice))?,
        };
        Gpu::open(adapter)
    }

    /// Opens a device on the best adapter of `choice` that can present to `window`, and
    /// the window's surface (for the viewer: one device draws the frames and the UI).
    pub fn for_window(
        choice: BackendChoice,
        window: std::sync::Arc<impl wgpu::WindowHandle + wgpu::wgt::WgpuHasDisplayHandle + 'static>,
    ) -> Result<(Gpu, wgpu::Surface<'static>)> {
        let backends = choice.backends();
        let mut desc = wgpu::InstanceDescriptor::new_with_display_handle(Box::new(window.clone()));
        desc.backends = backends;
        desc.flags = wgpu::InstanceFlags::from_env_or_default();
        let instance = wgpu::Instance::new(desc);
        let surface = instance
            .create_surface(window)
            .map_err(|e| Error::Gpu(format!("could not draw into the window: {e}")))?;
        let adapters = pollster::block_on(instance.enumerate_adapters(backends));
        let adapter = usable(adapters)
            .filter(|a| a.is_surface_supported(&surface))
            .min_by_key(|a| rank(&a.get_info()))
            .ok_or_else(|| no_adapter(choice))?;
        Ok((Gpu::open(adapter)?, surface))
    }

    /// Opens the device of `adapter`, with its own limits and timestamps where it has them.
    fn open(adapter: wgpu::Adapter) -> Result<Gpu> {
        let info = adapter.get_info();
        let limits = adapter.limits();
        let mut features = wgpu::Features::empty();
        if adapter.features().contains(wgpu::Features::TIMESTAMP_QUERY) {
            features |= wgpu::Features::TIMESTAMP_QUERY;
        }
        let (device, queue) = pollster::block_on(adapter.request_device(&wgpu::DeviceDescriptor {
            label: Some("lightwarp"),
            required_features: features,
            required_limits: limits,
            experimental_features: wgpu::ExperimentalFeatures::disabled(),
            memory_hints: wgpu::MemoryHints::Performance,
            trace: wgpu::Trace::Off,
        }))
        .map_err(|e| Error::Gpu(format!("could not open a device on {}: {e}", info.name)))?;
        Ok(Gpu { adapter, device, queue, info })
    }

    /// "adapter name (backend, device type, driver)".
    pub fn describe(&self) -> String {
        let i = &self.info;
        let driver = if i.driver_info.is_empty() {
            i.driver.clone()
        } else {
            format!("{} {}", i.driver, i.driver_info)
        };
        format!("{} ({:?}, {:?}, {})", i.name, i.backend, i.device_type, driver.trim())
    }

    /// Largest square image side the device accepts.
    pub fn max_image_side(&self) -> u32 {
        self.device.limits().max_texture_dimension_2d
    }

    /// Waits until all submitted work is done.
    pub fn wait(&self) {
        // A lost device surfaces as errors on the next use; nothing to do here.
        let _ = self.device.poll(wgpu::PollType::wait_indefinitely());
    }
}

/// The best adapter among `backends` that runs compute shaders.
fn pick(backends: wgpu::Backends) -> Option<wgpu::Adapter> {
    if backends.is_empty() {
        return None;
    }
    let mut desc = wgpu::InstanceDescriptor::new_without_display_handle();
    desc.backends = backends;
    desc.flags = wgpu::InstanceFlags::from_env_or_default();
    let instance = wgpu::Instance::new(desc);
    let adapters = pollster::block_on(instance.enumerate_adapters(backends));
    usable(adapters).min_by_key(|a| rank(&a.get_info()))
}

/// The adapters that can run the pipeline (compute shaders), narrowed by
/// `WGPU_ADAPTER_NAME` (a substring of the name, case-insensitive) when it is set.
fn usable(adapters: Vec<wgpu::Adapter>) -> impl Iterator<Item = wgpu::Adapter> {
    let name = std::env::var("WGPU_ADAPTER_NAME").ok().map(|n| n.to_lowercase());
    adapters.into_iter().filter(move |a| {
        let named = name.as_ref().is_none_or(|n| a.get_info().name.to_lowercase().contains(n));
        named && a.get_downlevel_capabilities().flags.contains(wgpu::DownlevelFlags::COMPUTE_SHADERS)
    })
}

/// Lower is better: real GPUs first, then Vulkan before the others.
fn rank(info: &wgpu::AdapterInfo) -> (u8, u8) {
    let kind = match info.device_type {
        wgpu::DeviceType::DiscreteGpu => 0,
        wgpu::DeviceType::IntegratedGpu => 1,
        wgpu::DeviceType::VirtualGpu => 2,
        wgpu::DeviceType::Cpu => 3,
        wgpu::DeviceType::Other => 4,
    };
    let backend = match info.backend {
        wgpu::Backend::Vulkan | wgpu::Backend::Metal | wgpu::Backend::Dx12 => 0,
        _ => 1,
    };
    (kind, backend)
}

fn no_adapter(choice: BackendChoice) -> Error {
    Error::Gpu(format!(
        "no GPU adapter with compute shaders found (backend: {choice:?}). Install a software one: \
         `apt-get install mesa-vulkan-drivers` (Vulkan, lavapipe) or `apt-get install libegl-mesa0 \
         libgl1-mesa-dri` (GL, llvmpipe); or pick another with --backend / WGPU_BACKEND"
    ))
}

/// The `lightwarp info` text: adapter, backend, driver and the limits lightwarp relies on.
pub fn report(gpu: &Gpu) -> String {
    let l = gpu.device.limits();
    let i = &gpu.info;
    format!(
        "adapter:  {}\nbackend:  {:?}\ntype:     {:?}\ndriver:   {} {}\nlimits:\n  max_texture_dimension_2d        {}\n  max_storage_buffer_binding_size {}\n  max_buffer_size                 {}\n  max_compute_workgroup_size      {}x{}x{}\n  max_compute_invocations         {}\ntimestamps: {}\n",
        i.name,
        i.backend,
        i.device_type,
        i.driver,
        i.driver_info,
        l.max_texture_dimension_2d,
        l.max_storage_buffer_binding_size,
        l.max_buffer_size,
        l.max_compute_workgroup_size_x,
        l.max_compute_workgroup_size_y,
        l.max_compute_workgroup_size_z,
        l.max_compute_invocations_per_workgroup,
        gpu.device.features().contains(wgpu::Features::TIMESTAMP_QUERY),
    )
}

/// Points `XDG_RUNTIME_DIR` at the temporary folder when it is unset or not a folder
/// (containers, cron, CI), so that Mesa's Vulkan window-system code does not print
/// "XDG_RUNTIME_DIR is invalid or not set" twice before lightwarp's own output. Call it
/// first thing in `main`, before any thread starts (changing the environment is only sound
/// while one thread runs).
pub fn quiet_mesa_wsi() {
    let set = std::env::var_os("XDG_RUNTIME_DIR").is_some_and(|d| std::path::Path::new(&d).is_dir());
    if !set {
        std::env::set_var("XDG_RUNTIME_DIR", std::env::temp_dir());
    }
}
