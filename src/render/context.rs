//! The wgpu instance, adapter, device and queue.

use super::RenderError;

/// A device to render with, and what it is.
pub struct GpuContext {
    pub adapter: wgpu::Adapter,
    pub device: wgpu::Device,
    pub queue: wgpu::Queue,
    pub info: wgpu::AdapterInfo,
}

/// How to install a driver when there is none.
pub const NO_ADAPTER_HELP: &str = "no graphics adapter found. Install Mesa's software Vulkan driver \
     (Debian/Ubuntu: apt-get install mesa-vulkan-drivers libvulkan1) or a GPU driver; \
     WGPU_BACKEND=vulkan|gl picks a backend";

impl GpuContext {
    /// An adapter without a window: `WGPU_BACKEND` if set, else the best available (on a
    /// machine without a GPU, Mesa's lavapipe through Vulkan or llvmpipe through EGL/GL).
    pub fn headless() -> Result<GpuContext, RenderError> {
        let backends =
            wgpu::Backends::from_env().unwrap_or(wgpu::Backends::PRIMARY | wgpu::Backends::GL);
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
