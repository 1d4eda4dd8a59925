//! Pipelines and per-frame drawing into any `TextureView` (window or offscreen alike).

use super::context::GpuContext;
use crate::scene::camera::Camera;
use crate::scene::{LineVertex, MeshVertex, SceneData};
use glam::Vec3;

/// Depth buffer format.
pub const DEPTH_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Depth32Float;

/// Background colour (linear).
pub const CLEAR: wgpu::Color = wgpu::Color {
    r: 0.92,
    g: 0.93,
    b: 0.95,
    a: 1.0,
};

/// The frame-global uniform, mirrored by `Frame` in the WGSL files.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, bytemuck::Pod, bytemuck::Zeroable)]
pub struct FrameUniform {
    pub view_proj: [[f32; 4]; 4],
    pub eye: [f32; 4],
    /// xyz: direction towards the light; w: ambient share.
    pub light: [f32; 4],
}

impl FrameUniform {
    pub fn new(camera: &Camera) -> Self {
        let light = Vec3::new(0.35, -0.55, 0.85).normalize();
        FrameUniform {
            view_proj: camera.view_proj().to_cols_array_2d(),
            eye: camera.eye().extend(1.0).to_array(),
            light: light.extend(0.38).to_array(),
        }
    }
}

/// A vertex buffer that is reused across frames and grows only when a frame needs more.
struct GrowableBuffer {
    label: &'static str,
    buffer: Option<wgpu::Buffer>,
    capacity: u64,
}

impl GrowableBuffer {
    fn new(label: &'static str) -> Self {
        GrowableBuffer {
            label,
            buffer: None,
            capacity: 0,
        }
    }

    /// Uploads `bytes`; returns true if the buffer had to be (re)allocated.
    fn upload(&mut self, ctx: &GpuContext, bytes: &[u8]) -> bool {
        let needed = (bytes.len() as u64)
            .max(4)
            .next_multiple_of(wgpu::COPY_BUFFER_ALIGNMENT);
        let grew = needed > self.capacity;
        if grew {
            self.capacity = needed.next_power_of_two();
            self.buffer = Some(ctx.device.create_buffer(&wgpu::BufferDescriptor {
                label: Some(self.label),
                size: self.capacity,
                usage: wgpu::BufferUsages::VERTEX | wgpu::BufferUsages::COPY_DST,
                mapped_at_creation: false,
            }));
        }
        if let (Some(b), false) = (&self.buffer, bytes.is_empty()) {
            ctx.queue.write_buffer(b, 0, bytes);
        }
        grew
    }
}

/// Where a pipeline draws: opaque (depth tested and written), translucent (alpha blended,
/// depth tested, not written) or overlay (alpha blended over everything, no depth test).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Layer {
    Opaque,
    Translucent,
    Overlay,
}

/// Render targets that depend on the output size: MSAA colour and depth.
struct Targets {
    size: (u32, u32),
    msaa: Option<wgpu::TextureView>,
    depth: wgpu::TextureView,
}

/// Counters of GPU uploads, to check that a steady scene does not re-upload or reallocate.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct UploadStats {
    pub uniform_writes: u64,
    pub buffer_allocations: u64,
    pub target_allocations: u64,
}

/// Holds the pipelines and the per-frame buffers; draws a `SceneData` with a `Camera`.
pub struct Renderer {
    format: wgpu::TextureFormat,
    samples: u32,
    pipes: Pipelines,
    uniform: wgpu::Buffer,
    bind_group: wgpu::BindGroup,
    last_uniform: Option<FrameUniform>,
    opaque: GrowableBuffer,
    marks: GrowableBuffer,
    translucent: GrowableBuffer,
    line_buf: GrowableBuffer,
    overlay: GrowableBuffer,
    overlay_lines: GrowableBuffer,
    targets: Option<Targets>,
    pub stats: UploadStats,
}

/// The WGSL sources, compiled into the binary.
pub const MESH_WGSL: &str = include_str!("../../shaders/mesh.wgsl");
pub const LINE_WGSL: &str = include_str!("../../shaders/line.wgsl");

const MESH_ATTRS: [wgpu::VertexAttribute; 3] =
    wgpu::vertex_attr_array![0 => Float32x3, 1 => Float32x3, 2 => Float32x4];
const LINE_ATTRS: [wgpu::VertexAttribute; 2] =
    wgpu::vertex_attr_array![0 => Float32x3, 1 => Float32x4];

/// The compiled pipelines and the frame uniform's layout (shared by sibling renderers).
#[derive(Clone)]
struct Pipelines {
    mesh_opaque: wgpu::RenderPipeline,
    mesh_blend: wgpu::RenderPipeline,
    lines: wgpu::RenderPipeline,
    mesh_overlay: wgpu::RenderPipeline,
    lines_overlay: wgpu::RenderPipeline,
    layout: wgpu::BindGroupLayout,
}

/// A frame's uniform buffer and its bind group (one per renderer: each draws its own frames).
fn frame_uniform(
    device: &wgpu::Device,
    layout: &wgpu::BindGroupLayout,
) -> (wgpu::Buffer, wgpu::BindGroup) {
    let uniform = device.create_buffer(&wgpu::BufferDescriptor {
        label: Some("frame uniform"),
        size: std::mem::size_of::<FrameUniform>() as u64,
        usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
        mapped_at_creation: false,
    });
    let bind_group = device.create_bind_group(&wgpu::BindGroupDescriptor {
        label: Some("frame"),
        layout,
        entries: &[wgpu::BindGroupEntry {
            binding: 0,
            resource: uniform.as_entire_binding(),
        }],
    });
    (uniform, bind_group)
}

impl Renderer {
    /// A renderer with the same pipelines (no shader compiled again: in a browser that takes
    /// hundreds of ms) and buffers of its own, for another target of the same format.
    pub fn sibling(&self, ctx: &GpuContext) -> Renderer {
        Self::with_pipelines(ctx, self.format, self.samples, self.pipes.clone())
    }

    /// A renderer drawing with `pipes`, with buffers of its own.
    fn with_pipelines(
        ctx: &GpuContext,
        format: wgpu::TextureFormat,
        samples: u32,
        pipes: Pipelines,
    ) -> Renderer {
        let (uniform, bind_group) = frame_uniform(&ctx.device, &pipes.layout);
        Renderer {
            format,
            samples,
            pipes,
            uniform,
            bind_group,
            last_uniform: None,
            opaque: GrowableBuffer::new("opaque triangles"),
            marks: GrowableBuffer::new("floor marks"),
            translucent: GrowableBuffer::new("translucent triangles"),
            line_buf: GrowableBuffer::new("lines"),
            overlay: GrowableBuffer::new("overlay triangles"),
            overlay_lines: GrowableBuffer::new("overlay lines"),
            targets: None,
            stats: UploadStats::default(),
        }
    }

    /// Pipelines for a colour target of `format` with `samples` MSAA samples.
    pub fn new(ctx: &GpuContext, format: wgpu::TextureFormat, samples: u32) -> Renderer {
        let device = &ctx.device;
        let layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("frame"),
            entries: &[wgpu::BindGroupLayoutEntry {
                binding: 0,
                visibility: wgpu::ShaderStages::VERTEX_FRAGMENT,
                ty: wgpu::BindingType::Buffer {
                    ty: wgpu::BufferBindingType::Uniform,
                    has_dynamic_offset: false,
                    min_binding_size: None,
                },
                count: None,
            }],
        });
        let pipeline_layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("peri"),
            bind_group_layouts: &[Some(&layout)],
            immediate_size: 0,
        });
        let mesh = device.create_shader_module(wgpu::ShaderModuleDescriptor {
            label: Some("mesh.wgsl"),
            source: wgpu::ShaderSource::Wgsl(MESH_WGSL.into()),
        });
        let line = device.create_shader_module(wgpu::ShaderModuleDescriptor {
            label: Some("line.wgsl"),
            source: wgpu::ShaderSource::Wgsl(LINE_WGSL.into()),
        });
        let make = |label: &str,
                    module: &wgpu::ShaderModule,
                    stride: usize,
                    attrs: &[wgpu::VertexAttribute],
                    topology: wgpu::PrimitiveTopology,
                    layer: Layer| {
            let blend = layer != Layer::Opaque;
            let overlay = layer == Layer::Overlay;
            device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
                label: Some(label),
                layout: Some(&pipeline_layout),
                vertex: wgpu::VertexState {
                    module,
                    entry_point: Some("vs_main"),
                    compilation_options: Default::default(),
                    buffers: &[Some(wgpu::VertexBufferLayout {
                        array_stride: stride as u64,
                        step_mode: wgpu::VertexStepMode::Vertex,
                        attributes: attrs,
                    })],
                },
                primitive: wgpu::PrimitiveState {
                    topology,
                    // Overlay solids are convex and drawn without a depth test: only their
                    // front faces, so that their far sides do not show through.
                    cull_mode: overlay.then_some(wgpu::Face::Back),
                    ..Default::default()
                },
                depth_stencil: Some(wgpu::DepthStencilState {
                    format: DEPTH_FORMAT,
                    // Translucent surfaces are tested against the opaque depth but do not hide
                    // each other; the overlay is drawn over everything.
                    depth_write_enabled: Some(!blend),
                    depth_compare: Some(if overlay {
                        wgpu::CompareFunction::Always
                    } else {
                        wgpu::CompareFunction::LessEqual
                    }),
                    stencil: Default::default(),
                    bias: Default::default(),
                }),
                multisample: wgpu::MultisampleState {
                    count: samples,
                    ..Default::default()
                },
                fragment: Some(wgpu::FragmentState {
                    module,
                    entry_point: Some("fs_main"),
                    compilation_options: Default::default(),
                    targets: &[Some(wgpu::ColorTargetState {
                        format,
                        blend: Some(if blend {
                            wgpu::BlendState::ALPHA_BLENDING
                        } else {
                            wgpu::BlendState::REPLACE
                        }),
                        write_mask: wgpu::ColorWrites::ALL,
                    })],
                }),
                multiview_mask: None,
                cache: None,
            })
        };
        let tri = wgpu::PrimitiveTopology::TriangleList;
        let seg = wgpu::PrimitiveTopology::LineList;
        let mesh_stride = std::mem::size_of::<MeshVertex>();
        let line_stride = std::mem::size_of::<LineVertex>();
        let mesh_pipeline = |label, layer| make(label, &mesh, mesh_stride, &MESH_ATTRS, tri, layer);
        let line_pipeline = |label, layer| make(label, &line, line_stride, &LINE_ATTRS, seg, layer);
        let pipes = Pipelines {
            mesh_opaque: mesh_pipeline("mesh opaque", Layer::Opaque),
            mesh_blend: mesh_pipeline("mesh translucent", Layer::Translucent),
            lines: line_pipeline("lines", Layer::Opaque),
            mesh_overlay: mesh_pipeline("mesh overlay", Layer::Overlay),
            lines_overlay: line_pipeline("lines overlay", Layer::Overlay),
            layout,
        };
        Self::with_pipelines(ctx, format, samples, pipes)
    }

    fn ensure_targets(&mut self, ctx: &GpuContext, size: (u32, u32)) {
        if self.targets.as_ref().is_some_and(|t| t.size == size) {
            return;
        }
        let extent = wgpu::Extent3d {
            width: size.0,
            height: size.1,
            depth_or_array_layers: 1,
        };
        let make = |label: &str, format: wgpu::TextureFormat| {
            ctx.device
                .create_texture(&wgpu::TextureDescriptor {
                    label: Some(label),
                    size: extent,
                    mip_level_count: 1,
                    sample_count: self.samples,
                    dimension: wgpu::TextureDimension::D2,
                    format,
                    usage: wgpu::TextureUsages::RENDER_ATTACHMENT,
                    view_formats: &[],
                })
                .create_view(&Default::default())
        };
        let msaa = (self.samples > 1).then(|| make("msaa colour", self.format));
        let depth = make("depth", DEPTH_FORMAT);
        self.targets = Some(Targets { size, msaa, depth });
        self.stats.target_allocations += 1;
    }

    /// Uploads what changed and records the draw of `scene` into `target` (size in pixels).
    pub fn render(
        &mut self,
        ctx: &GpuContext,
        encoder: &mut wgpu::CommandEncoder,
        target: &wgpu::TextureView,
        size: (u32, u32),
        scene: &SceneData,
        camera: &Camera,
    ) {
        self.ensure_targets(ctx, size);
        let u = FrameUniform::new(camera);
        if self.last_uniform != Some(u) {
            ctx.queue
                .write_buffer(&self.uniform, 0, bytemuck::bytes_of(&u));
            self.last_uniform = Some(u);
            self.stats.uniform_writes += 1;
        }
        for (buf, bytes) in [
            (
                &mut self.opaque,
                bytemuck::cast_slice::<MeshVertex, u8>(&scene.opaque),
            ),
            (&mut self.marks, bytemuck::cast_slice(&scene.marks)),
            (
                &mut self.translucent,
                bytemuck::cast_slice(&scene.translucent),
            ),
            (
                &mut self.line_buf,
                bytemuck::cast_slice::<LineVertex, u8>(&scene.lines),
            ),
            (&mut self.overlay, bytemuck::cast_slice(&scene.overlay)),
            (
                &mut self.overlay_lines,
                bytemuck::cast_slice(&scene.overlay_lines),
            ),
        ] {
            if buf.upload(ctx, bytes) {
                self.stats.buffer_allocations += 1;
            }
        }
        let Some(targets) = &self.targets else { return };
        let (view, resolve) = match &targets.msaa {
            Some(m) => (m, Some(target)),
            None => (target, None),
        };
        let mut pass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
            label: Some("scene"),
            color_attachments: &[Some(wgpu::RenderPassColorAttachment {
                view,
                depth_slice: None,
                resolve_target: resolve,
                ops: wgpu::Operations {
                    load: wgpu::LoadOp::Clear(CLEAR),
                    store: wgpu::StoreOp::Store,
                },
            })],
            depth_stencil_attachment: Some(wgpu::RenderPassDepthStencilAttachment {
                view: &targets.depth,
                depth_ops: Some(wgpu::Operations {
                    load: wgpu::LoadOp::Clear(1.0),
                    store: wgpu::StoreOp::Discard,
                }),
                stencil_ops: None,
            }),
            timestamp_writes: None,
            occlusion_query_set: None,
            multiview_mask: None,
        });
        pass.set_bind_group(0, &self.bind_group, &[]);
        let draws: [(&wgpu::RenderPipeline, &GrowableBuffer, usize); 6] = [
            (&self.pipes.mesh_opaque, &self.opaque, scene.opaque.len()),
            (&self.pipes.mesh_opaque, &self.marks, scene.marks.len()),
            (&self.pipes.lines, &self.line_buf, scene.lines.len()),
            (
                &self.pipes.mesh_blend,
                &self.translucent,
                scene.translucent.len(),
            ),
            (&self.pipes.mesh_overlay, &self.overlay, scene.overlay.len()),
            (
                &self.pipes.lines_overlay,
                &self.overlay_lines,
                scene.overlay_lines.len(),
            ),
        ];
        for (pipeline, buf, count) in draws {
            if let (Some(b), true) = (&buf.buffer, count > 0) {
                pass.set_pipeline(pipeline);
                pass.set_vertex_buffer(0, b.slice(..));
                pass.draw(0..count as u32, 0..1);
            }
        }
    }
}
