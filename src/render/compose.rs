//! The full-viewport copy passes of `shaders/compose.wgsl`, made in one place: the window's
//! compositor copies the 3D view and the UI onto the window with them, and a target on a device
//! that cannot view it without sRGB decoding is copied into a plain RGBA8 texture for egui
//! ([`super::Headless::gamma_view`]).

/// The shader and the layout of its one source texture (a 2D texture read with `textureLoad`).
pub struct ComposeShader {
    module: wgpu::ShaderModule,
    /// The bind group layout of the source texture.
    pub source: wgpu::BindGroupLayout,
    /// The pipeline layout of the passes that read the source.
    pub with_source: wgpu::PipelineLayout,
}

impl ComposeShader {
    pub fn new(device: &wgpu::Device) -> ComposeShader {
        let module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
            label: Some("compose"),
            source: wgpu::ShaderSource::Wgsl(super::COMPOSE_WGSL.into()),
        });
        let source = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("compose"),
            entries: &[wgpu::BindGroupLayoutEntry {
                binding: 0,
                visibility: wgpu::ShaderStages::FRAGMENT,
                ty: wgpu::BindingType::Texture {
                    sample_type: wgpu::TextureSampleType::Float { filterable: false },
                    view_dimension: wgpu::TextureViewDimension::D2,
                    multisampled: false,
                },
                count: None,
            }],
        });
        let with_source = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("compose"),
            bind_group_layouts: &[Some(&source)],
            immediate_size: 0,
        });
        ComposeShader {
            module,
            source,
            with_source,
        }
    }

    /// The pass of fragment entry point `entry` over the whole viewport, on `layout`, writing
    /// `format` with `blend`.
    pub fn pipeline(
        &self,
        device: &wgpu::Device,
        layout: &wgpu::PipelineLayout,
        entry: &str,
        format: wgpu::TextureFormat,
        blend: Option<wgpu::BlendState>,
    ) -> wgpu::RenderPipeline {
        device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
            label: Some(entry),
            layout: Some(layout),
            vertex: wgpu::VertexState {
                module: &self.module,
                entry_point: Some("vs_main"),
                compilation_options: Default::default(),
                buffers: &[],
            },
            fragment: Some(wgpu::FragmentState {
                module: &self.module,
                entry_point: Some(entry),
                compilation_options: Default::default(),
                targets: &[Some(wgpu::ColorTargetState {
                    format,
                    blend,
                    write_mask: wgpu::ColorWrites::ALL,
                })],
            }),
            primitive: wgpu::PrimitiveState::default(),
            depth_stencil: None,
            multisample: wgpu::MultisampleState::default(),
            multiview_mask: None,
            cache: None,
        })
    }

    /// A bind group of `view` as the source.
    pub fn bind_source(&self, device: &wgpu::Device, view: &wgpu::TextureView) -> wgpu::BindGroup {
        device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("compose source"),
            layout: &self.source,
            entries: &[wgpu::BindGroupEntry {
                binding: 0,
                resource: wgpu::BindingResource::TextureView(view),
            }],
        })
    }
}
