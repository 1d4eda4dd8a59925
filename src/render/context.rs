//! The wgpu instance, adapter, device and queue.

use super::RenderError;

/// A device to render with, and what it is.
#[derive(Clone)]
pub struct GpuContext {
    pub adapter: wgpu::Adapter,
    pub device: wgpu::Device,
    pub queue: wgpu::Queue,
    pub info: wgpu::AdapterInfo,
}

/// The names `WGPU_BACKEND` may list (comma-separated, case-insensitive), as wgpu 30's
/// `Backends::from_comma_list` reads them, each with the backend it picks; all but `noop`
/// (see [`NOOP`]).
pub const BACKEND_NAMES: [(&str, wgpu::Backends); 10] = [
    ("vulkan", wgpu::Backends::VULKAN),
    ("vk", wgpu::Backends::VULKAN),
    ("gl", wgpu::Backends::GL),
    ("gles", wgpu::Backends::GL),
    ("opengl", wgpu::Backends::GL),
    ("metal", wgpu::Backends::METAL),
    ("mtl", wgpu::Backends::METAL),
    ("dx12", wgpu::Backends::DX12),
    ("d3d12", wgpu::Backends::DX12),
    ("webgpu", wgpu::Backends::BROWSER_WEBGPU),
];

/// wgpu's `noop` backend: a device that accepts every command and draws nothing (for testing
/// wgpu itself). Refused by name: accepted, it would find no adapter (wgpu offers it only when
/// asked in code) and the error would send the user looking for a driver.
pub const NOOP: &str = "noop";

/// Backends to try when `WGPU_BACKEND` is unset or empty.
pub const DEFAULT_BACKENDS: wgpu::Backends = wgpu::Backends::PRIMARY.union(wgpu::Backends::GL);

/// Parses a `WGPU_BACKEND` value. Unlike wgpu, which skips unknown names with a log warning
/// (and with none left finds no adapter), an unknown name is an error naming it.
pub fn parse_backends(value: &str) -> Result<wgpu::Backends, RenderError> {
    if value.trim().is_empty() {
        return Ok(DEFAULT_BACKENDS);
    }
    let names = || {
        let names: Vec<&str> = BACKEND_NAMES.iter().map(|(n, _)| *n).collect();
        format!(
            "accepted: {} (comma-separated), or unset for the best available",
            names.join(", ")
        )
    };
    let mut backends = wgpu::Backends::empty();
    for name in value.split(',').map(str::trim) {
        if name.eq_ignore_ascii_case(NOOP) {
            return Err(RenderError::Backend(format!(
                "WGPU_BACKEND = {value:?}: the {name:?} backend draws nothing (it stands in \
                 for a device in wgpu's own tests); {}",
                names()
            )));
        }
        let known = BACKEND_NAMES
            .iter()
            .find(|(n, _)| n.eq_ignore_ascii_case(name));
        match known {
            Some((_, b)) => backends |= *b,
            None => {
                return Err(RenderError::Backend(format!(
                    "WGPU_BACKEND = {value:?}: unknown backend {name:?}; {}",
                    names()
                )));
            }
        }
    }
    Ok(backends)
}

/// The backends `WGPU_BACKEND` asks for, or the default when it is unset or empty.
pub fn backends_from_env() -> Result<wgpu::Backends, RenderError> {
    match std::env::var_os("WGPU_BACKEND") {
        None => Ok(DEFAULT_BACKENDS),
        Some(v) => match v.to_str() {
            Some(v) => parse_backends(v),
            None => Err(RenderError::Backend(format!(
                "WGPU_BACKEND = {v:?}: not valid UTF-8"
            ))),
        },
    }
}

/// Prepares the environment of a headless run. Without a valid `XDG_RUNTIME_DIR`, Mesa's
/// Vulkan device-selection layer (an implicit layer that looks for the GPU of a Wayland
/// display, because wgpu enables `VK_KHR_wayland_surface`) makes libwayland print "error:
/// XDG_RUNTIME_DIR is invalid or not set in the environment." on every successful run. A
/// headless renderer has no display to match, so the layer is then switched off with its own
/// `NODEVICE_SELECT=1`, unless the user chose a device with `MESA_VK_DEVICE_SELECT` or
/// `DRI_PRIME` or set `NODEVICE_SELECT` already.
///
/// # Safety
/// Changes the process environment: call it before any other thread exists (first thing in
/// `main`).
pub unsafe fn prepare_headless_env() {
    let runtime_dir_ok =
        std::env::var_os("XDG_RUNTIME_DIR").is_some_and(|d| std::path::Path::new(&d).is_absolute());
    let chosen = ["MESA_VK_DEVICE_SELECT", "DRI_PRIME", "NODEVICE_SELECT"]
        .iter()
        .any(|v| std::env::var_os(v).is_some());
    if !runtime_dir_ok && !chosen {
        // SAFETY: the caller guarantees that no other thread runs yet.
        unsafe { std::env::set_var("NODEVICE_SELECT", "1") };
    }
}

/// How to install a driver when there is none.
pub const NO_ADAPTER_HELP: &str = "no graphics adapter found. Install Mesa's software Vulkan driver \
     (Debian/Ubuntu: apt-get install mesa-vulkan-drivers libvulkan1) or a GPU driver; \
     WGPU_BACKEND=vulkan|gl picks a backend";

impl GpuContext {
    /// An adapter without a window: `WGPU_BACKEND` if set, else the best available (on a
    /// machine without a GPU, Mesa's lavapipe through Vulkan or llvmpipe through EGL/GL).
    pub fn headless() -> Result<GpuContext, RenderError> {
        let backends = backends_from_env()?;
        let desc = wgpu::InstanceDescriptor {
            backends,
            ..wgpu::InstanceDescriptor::new_without_display_handle()
        };
        let instance = wgpu::Instance::new(desc);
        let adapter = pollster::block_on(instance.request_adapter(&wgpu::RequestAdapterOptions {
            power_preference: wgpu::PowerPreference::HighPerformance,
            ..Default::default()
        }))
        .map_err(|e| RenderError::NoAdapter(format!("{NO_ADAPTER_HELP} ({e})")))?;
        Self::from_adapter(adapter)
    }

    /// Opens a device on an adapter.
    pub fn from_adapter(adapter: wgpu::Adapter) -> Result<GpuContext, RenderError> {
        let info = adapter.get_info();
        let (device, queue) = pollster::block_on(adapter.request_device(&wgpu::DeviceDescriptor {
            label: Some("peri"),
            required_limits: wgpu::Limits::downlevel_defaults().using_resolution(adapter.limits()),
            ..Default::default()
        }))
        .map_err(|e| RenderError::Device(e.to_string()))?;
        Ok(GpuContext {
            adapter,
            device,
            queue,
            info,
        })
    }

    /// "name (backend, device type)".
    pub fn describe(&self) -> String {
        format!(
            "{} ({:?}, {:?})",
            self.info.name, self.info.backend, self.info.device_type
        )
    }

    /// Largest square texture this device can render.
    pub fn max_texture_side(&self) -> u32 {
        self.device.limits().max_texture_dimension_2d
    }

    /// MSAA sample count for a colour format: 4 where supported, else 1.
    pub fn msaa_samples(&self, format: wgpu::TextureFormat) -> u32 {
        let color = self.adapter.get_texture_format_features(format).flags;
        let depth = self
            .adapter
            .get_texture_format_features(super::renderer::DEPTH_FORMAT)
            .flags;
        if color.sample_count_supported(4) && depth.sample_count_supported(4) {
            4
        } else {
            1
        }
    }
}
