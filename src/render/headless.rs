//! Rendering without a window: the same `Renderer` into an offscreen texture, then a
//! texture-to-buffer copy (rows padded to 256 bytes) and a read-back.

use super::RenderError;
use super::context::GpuContext;
use super::renderer::Renderer;
use crate::scene::SceneData;
use crate::scene::camera::Camera;
use std::sync::{Arc, Mutex, PoisonError};

/// Colour format of offscreen frames (sRGB-encoded RGBA8, as PNG expects).
pub const OFFSCREEN_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Rgba8UnormSrgb;

/// The offscreen format without sRGB decoding (see [`Headless::display_view`]).
const DISPLAY_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Rgba8Unorm;

/// The colour target as a compositor samples it to show it on a window.
#[derive(Debug, Clone)]
pub struct DisplayView {
    pub view: wgpu::TextureView,
    /// Sampling `view` decodes the target's sRGB bytes to linear values: the device cannot
    /// view an sRGB texture as plain RGBA8 (no `DownlevelFlags::VIEW_FORMATS`, as on GL), so
    /// this is the target's own sRGB view. A compositor that writes gamma-encoded bytes must
    /// encode them again; where this is false, it copies the bytes as they are.
    pub decodes_srgb: bool,
}

/// Largest accepted image side, px.
pub const MAX_SIDE: u32 = 8192;

/// A frame on its way back from the GPU (see [`Headless::start_read`]), in a read-back buffer
/// of its own: the target may be resized meanwhile.
pub struct PendingRead {
    mapped: Arc<Mutex<Option<Result<(), wgpu::BufferAsyncError>>>>,
    size: (u32, u32),
    buffer: wgpu::Buffer,
    padded_row: u32,
}

impl PendingRead {
    /// The frame's size in pixels.
    pub fn size(&self) -> (u32, u32) {
        self.size
    }
}

/// An offscreen renderer of a fixed size.
pub struct Headless {
    pub ctx: GpuContext,
    pub renderer: Renderer,
    /// The same pipelines without multisampling, made on first use: a window's frames while
    /// the scene moves, on an adapter where 4× MSAA costs (a CPU rasteriser).
    fast: Option<Renderer>,
    width: u32,
    height: u32,
    texture: wgpu::Texture,
    view: wgpu::TextureView,
    readback: wgpu::Buffer,
    padded_row: u32,
    /// The colour target viewed without sRGB decoding, for a compositor that samples it as
    /// gamma-encoded data; the sRGB view where the device cannot reinterpret formats.
    display_view: DisplayView,
    /// Where the device cannot view the target without decoding (WebGL2) and a UI asked for a
    /// gamma view ([`Headless::gamma_view`]): a plain RGBA8 copy, encoded again after every
    /// draw.
    gamma: Option<GammaCopy>,
}

/// A plain RGBA8 texture holding the target's sRGB bytes, written by a full-viewport pass that
/// samples the target through its sRGB view (decoded to linear) and encodes the values again.
struct GammaCopy {
    // Kept with its view (the view alone would keep it alive too; this says whose it is).
    _texture: wgpu::Texture,
    view: wgpu::TextureView,
    pipeline: wgpu::RenderPipeline,
    bind_group: wgpu::BindGroup,
}

impl GammaCopy {
    fn new(ctx: &GpuContext, source: &wgpu::TextureView, (width, height): (u32, u32)) -> Self {
        let device = &ctx.device;
        let texture = device.create_texture(&wgpu::TextureDescriptor {
            label: Some("gamma copy"),
            size: wgpu::Extent3d {
                width,
                height,
                depth_or_array_layers: 1,
            },
            mip_level_count: 1,
            sample_count: 1,
            dimension: wgpu::TextureDimension::D2,
            format: DISPLAY_FORMAT,
            usage: wgpu::TextureUsages::RENDER_ATTACHMENT | wgpu::TextureUsages::TEXTURE_BINDING,
            view_formats: &[],
        });
        let view = texture.create_view(&Default::default());
        let shader = super::compose::ComposeShader::new(device);
        let pipeline = shader.pipeline(
            device,
            &shader.with_source,
            "fs_copy_srgb",
            DISPLAY_FORMAT,
            None,
        );
        let bind_group = shader.bind_source(device, source);
        GammaCopy {
            _texture: texture,
            view,
            pipeline,
            bind_group,
        }
    }

    fn encode(&self, encoder: &mut wgpu::CommandEncoder) {
        let mut pass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
            label: Some("gamma copy"),
            color_attachments: &[Some(wgpu::RenderPassColorAttachment {
                view: &self.view,
                resolve_target: None,
                depth_slice: None,
                ops: wgpu::Operations {
                    load: wgpu::LoadOp::Clear(wgpu::Color::TRANSPARENT),
                    store: wgpu::StoreOp::Store,
                },
            })],
            depth_stencil_attachment: None,
            timestamp_writes: None,
            occlusion_query_set: None,
            multiview_mask: None,
        });
        pass.set_pipeline(&self.pipeline);
        pass.set_bind_group(0, &self.bind_group, &[]);
        pass.draw(0..3, 0..1);
    }
}

/// Checks an image size against the limits and the device.
pub fn check_size(width: u32, height: u32, max: u32) -> Result<(), RenderError> {
    let max = max.min(MAX_SIDE);
    if width == 0 || height == 0 || width > max || height > max {
        return Err(RenderError::Size(format!(
            "{width}x{height}: each side must be 1..={max} pixels"
        )));
    }
    Ok(())
}

impl Headless {
    /// Opens a headless device and prepares a `width` × `height` target.
    pub fn new(width: u32, height: u32) -> Result<Headless, RenderError> {
        check_size(width, height, MAX_SIDE)?;
        let ctx = GpuContext::headless()?;
        Self::with_context(ctx, width, height)
    }

    pub fn with_context(ctx: GpuContext, width: u32, height: u32) -> Result<Headless, RenderError> {
        check_size(width, height, ctx.max_texture_side())?;
        let samples = ctx.msaa_samples(OFFSCREEN_FORMAT);
        let renderer = Renderer::new(&ctx, OFFSCREEN_FORMAT, samples);
        Ok(Self::with_renderers(ctx, (renderer, None), width, height))
    }

    fn with_renderers(
        ctx: GpuContext,
        (renderer, fast): (Renderer, Option<Renderer>),
        width: u32,
        height: u32,
    ) -> Headless {
        let (texture, view, readback, padded_row, display_view) =
            Self::targets(&ctx, width, height);
        Headless {
            ctx,
            renderer,
            fast,
            width,
            height,
            texture,
            view,
            readback,
            padded_row,
            display_view,
            gamma: None,
        }
    }

    /// Another `width` × `height` target on the same device with this one's pipelines (none
    /// compiled again), e.g. a recording's beside a window's view.
    pub fn sibling(&self, width: u32, height: u32) -> Result<Headless, RenderError> {
        let ctx = self.ctx.clone();
        check_size(width, height, ctx.max_texture_side())?;
        let renderers = (
            self.renderer.sibling(&ctx),
            self.fast.as_ref().map(|f| f.sibling(&ctx)),
        );
        Ok(Self::with_renderers(ctx, renderers, width, height))
    }

    /// The colour target (also bindable as a texture, so a window can show it), its view and
    /// the read-back buffer of a `width` × `height` frame.
    fn targets(
        ctx: &GpuContext,
        width: u32,
        height: u32,
    ) -> (
        wgpu::Texture,
        wgpu::TextureView,
        wgpu::Buffer,
        u32,
        DisplayView,
    ) {
        let reinterpret = ctx
            .adapter
            .get_downlevel_capabilities()
            .flags
            .contains(wgpu::DownlevelFlags::VIEW_FORMATS);
        let display_formats: &[wgpu::TextureFormat] =
            if reinterpret { &[DISPLAY_FORMAT] } else { &[] };
        let texture = ctx.device.create_texture(&wgpu::TextureDescriptor {
            label: Some("offscreen"),
            size: wgpu::Extent3d {
                width,
                height,
                depth_or_array_layers: 1,
            },
            mip_level_count: 1,
            sample_count: 1,
            dimension: wgpu::TextureDimension::D2,
            format: OFFSCREEN_FORMAT,
            usage: wgpu::TextureUsages::RENDER_ATTACHMENT
                | wgpu::TextureUsages::COPY_SRC
                | wgpu::TextureUsages::TEXTURE_BINDING,
            view_formats: display_formats,
        });
        let view = texture.create_view(&Default::default());
        let display_view = DisplayView {
            view: if reinterpret {
                texture.create_view(&wgpu::TextureViewDescriptor {
                    format: Some(DISPLAY_FORMAT),
                    ..Default::default()
                })
            } else {
                view.clone()
            },
            decodes_srgb: !reinterpret,
        };
        let padded_row = (width * 4).next_multiple_of(wgpu::COPY_BYTES_PER_ROW_ALIGNMENT);
        let readback = ctx.device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("read-back"),
            size: padded_row as u64 * height as u64,
            usage: wgpu::BufferUsages::COPY_DST | wgpu::BufferUsages::MAP_READ,
            mapped_at_creation: false,
        });
        (texture, view, readback, padded_row, display_view)
    }

    /// Changes the frame size (a window's 3D view being resized); a no-op at the same size.
    pub fn resize(&mut self, width: u32, height: u32) -> Result<(), RenderError> {
        if (width, height) == (self.width, self.height) {
            return Ok(());
        }
        check_size(width, height, self.ctx.max_texture_side())?;
        (
            self.texture,
            self.view,
            self.readback,
            self.padded_row,
            self.display_view,
        ) = Self::targets(&self.ctx, width, height);
        (self.width, self.height) = (width, height);
        if self.gamma.is_some() {
            self.gamma = Some(GammaCopy::new(&self.ctx, &self.view, (width, height)));
        }
        Ok(())
    }

    /// The colour target for display by a compositor: the same bytes viewed as plain RGBA8,
    /// or where the device cannot do that, its sRGB view (see [`DisplayView::decodes_srgb`]).
    pub fn display_view(&self) -> &DisplayView {
        &self.display_view
    }

    /// The colour target's own (sRGB) view: sampling it decodes to linear values.
    pub fn color_view(&self) -> &wgpu::TextureView {
        &self.view
    }

    /// The colour target for a UI that samples its textures as gamma-encoded bytes and shows
    /// them as they are (egui: its textures are plain RGBA8 holding sRGB bytes): the target's
    /// own bytes viewed without decoding where the device can, else a copy made after every
    /// draw from the next one on (sampling the sRGB view itself would show the linear values,
    /// every colour too dark). Draw again after the first call.
    pub fn gamma_view(&mut self) -> &wgpu::TextureView {
        if !self.display_view.decodes_srgb {
            return &self.display_view.view;
        }
        let (ctx, view, size) = (&self.ctx, &self.view, (self.width, self.height));
        &self
            .gamma
            .get_or_insert_with(|| GammaCopy::new(ctx, view, size))
            .view
    }

    /// Renders one frame into the colour target without reading it back (a window shows it).
    pub fn draw(&mut self, scene: &SceneData, camera: &Camera) {
        let encoder = self.encode(scene, camera, false);
        self.ctx.queue.submit([encoder.finish()]);
    }

    /// As `draw`, without multisampling (about half the time on a CPU rasteriser).
    pub fn draw_fast(&mut self, scene: &SceneData, camera: &Camera) {
        let encoder = self.encode(scene, camera, true);
        self.ctx.queue.submit([encoder.finish()]);
    }

    /// Records the draw of one frame into the colour target.
    fn encode(&mut self, scene: &SceneData, camera: &Camera, fast: bool) -> wgpu::CommandEncoder {
        let mut encoder = self
            .ctx
            .device
            .create_command_encoder(&wgpu::CommandEncoderDescriptor {
                label: Some("frame"),
            });
        let renderer = if fast {
            self.fast
                .get_or_insert_with(|| Renderer::new(&self.ctx, OFFSCREEN_FORMAT, 1))
        } else {
            &mut self.renderer
        };
        renderer.render(
            &self.ctx,
            &mut encoder,
            &self.view,
            (self.width, self.height),
            scene,
            camera,
        );
        if let Some(g) = &self.gamma {
            g.encode(&mut encoder);
        }
        encoder
    }

    pub fn size(&self) -> (u32, u32) {
        (self.width, self.height)
    }

    /// Renders one frame and returns its pixels, RGBA8, rows top to bottom without padding.
    pub fn render(&mut self, scene: &SceneData, camera: &Camera) -> Result<Vec<u8>, RenderError> {
        let mut out = vec![0u8; (self.width * self.height * 4) as usize];
        self.render_into(scene, camera, &mut out)?;
        Ok(out)
    }

    /// As `render`, into a caller's buffer of width × height × 4 bytes.
    pub fn render_into(
        &mut self,
        scene: &SceneData,
        camera: &Camera,
        out: &mut [u8],
    ) -> Result<(), RenderError> {
        let pending = self.start_read(scene, camera);
        self.ctx
            .device
            .poll(wgpu::PollType::wait_indefinitely())
            .map_err(|e| RenderError::Device(e.to_string()))?;
        self.finish_read(&pending, out).unwrap_or_else(|| {
            Err(RenderError::Device(
                "the read-back did not finish after waiting for the GPU".into(),
            ))
        })
    }

    /// Renders one frame and starts copying it back without waiting for the GPU (a browser
    /// page cannot wait): [`Headless::finish_read`] on a later frame gives the pixels.
    pub fn start_read(&mut self, scene: &SceneData, camera: &Camera) -> PendingRead {
        let mut encoder = self.encode(scene, camera, false);
        encoder.copy_texture_to_buffer(
            wgpu::TexelCopyTextureInfo {
                texture: &self.texture,
                mip_level: 0,
                origin: wgpu::Origin3d::ZERO,
                aspect: wgpu::TextureAspect::All,
            },
            wgpu::TexelCopyBufferInfo {
                buffer: &self.readback,
                layout: wgpu::TexelCopyBufferLayout {
                    offset: 0,
                    bytes_per_row: Some(self.padded_row),
                    rows_per_image: Some(self.height),
                },
            },
            wgpu::Extent3d {
                width: self.width,
                height: self.height,
                depth_or_array_layers: 1,
            },
        );
        self.ctx.queue.submit([encoder.finish()]);
        let mapped = Arc::new(Mutex::new(None));
        let m = Arc::clone(&mapped);
        self.readback
            .slice(..)
            .map_async(wgpu::MapMode::Read, move |r| {
                *m.lock().unwrap_or_else(PoisonError::into_inner) = Some(r);
            });
        PendingRead {
            mapped,
            size: self.size(),
            buffer: self.readback.clone(),
            padded_row: self.padded_row,
        }
    }

    /// The pixels of a read-back started by [`Headless::start_read`], RGBA8 rows top to
    /// bottom, into `out` (`width × height × 4` bytes of [`PendingRead::size`]): `None` while
    /// they are on their way (it polls the device, never waits).
    pub fn finish_read(
        &mut self,
        pending: &PendingRead,
        out: &mut [u8],
    ) -> Option<Result<(), RenderError>> {
        let _ = self.ctx.device.poll(wgpu::PollType::Poll);
        let mapped = pending
            .mapped
            .lock()
            .unwrap_or_else(PoisonError::into_inner)
            .take()?;
        Some(Self::copy_mapped(pending, mapped, out))
    }

    fn copy_mapped(
        pending: &PendingRead,
        mapped: Result<(), wgpu::BufferAsyncError>,
        out: &mut [u8],
    ) -> Result<(), RenderError> {
        mapped.map_err(|e| RenderError::Device(e.to_string()))?;
        let (width, height) = pending.size;
        let result = if out.len() != (width * height * 4) as usize {
            Err(RenderError::Device(format!(
                "a {width}x{height} image needs {} bytes, not {}",
                width * height * 4,
                out.len()
            )))
        } else {
            let slice = pending.buffer.slice(..);
            slice
                .get_mapped_range()
                .map(|data| {
                    let row = (width * 4) as usize;
                    for (y, dst) in out.chunks_exact_mut(row).enumerate() {
                        let start = y * pending.padded_row as usize;
                        dst.copy_from_slice(&data[start..start + row]);
                    }
                })
                .map_err(|e| RenderError::Device(e.to_string()))
        };
        pending.buffer.unmap();
        result
    }
}
