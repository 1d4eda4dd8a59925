//! The window's compositor: the 3D view and the UI meet on the window's image, and the UI is
//! drawn again only where it changed since the last frame.
//!
//! On a CPU adapter (Mesa's lavapipe / llvmpipe) egui's fragment shader costs about 40 ns a
//! pixel on two cores: drawing the whole 1280×800 UI takes ~40 ms, and showing the 3D view
//! through it as an image another ~20 ms. So the 3D view is not an egui image: the UI leaves
//! its place transparent, and a one-line shader (`shaders/compose.wgsl`) copies the 3D target
//! and then the UI texture over it onto the window. The UI lives in a texture of the window's
//! size; each frame the rectangles whose shapes differ from the last frame's are cleared and
//! drawn again into it. egui-wgpu draws whole frames and egui reports no damage regions, so
//! which rectangles changed is found here, by the damage tracker the page's painter uses too
//! (`peri_damage`, `crates/damage`).
//!
//! Correctness: a pixel outside every damaged rectangle is covered by the same shapes, in the
//! same order, as in the last frame, so it keeps its colour. Shapes are compared as values;
//! those drawn from a texture whose contents changed count as changed, and any change of a
//! texture egui manages (the font atlas) redraws everything.

use crate::render::headless::DisplayView;
use egui::epaint::ClippedShape;
use egui::{Rect, TextureId};
use peri_damage::{Damage, DamageTracker, pixel_rect, redraw_shapes};

/// The UI texture's format (egui draws into it with its gamma-space shader).
pub const UI_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Rgba8Unorm;

pub use crate::render::COMPOSE_WGSL;
use crate::render::compose::ComposeShader;

/// A pixel rectangle: x, y, width, height.
pub type PixelRect = [u32; 4];

/// The UI's texture, the last frame's shapes, and the compositing pipelines.
pub struct Compositor {
    target: Option<Target>,
    /// What changed since the last frame (the one tracker of both painters: `peri_damage`).
    damage: DamageTracker,
    /// The copy shader, and the layout of the texture each copy reads.
    shader: ComposeShader,
    /// Copies into the window's image: opaque (the 3D view) and premultiplied over (the UI).
    copy: wgpu::RenderPipeline,
    /// The opaque copy of a 3D view sampled through an sRGB view, which decodes it: encodes
    /// it again, so that the window gets the target's own bytes (GL, where the target cannot
    /// be viewed as plain RGBA8).
    copy_encoded: wgpu::RenderPipeline,
    over: wgpu::RenderPipeline,
    /// Clears rectangles of the UI texture to transparent.
    clear: wgpu::RenderPipeline,
}

struct Target {
    size: [u32; 2],
    view: wgpu::TextureView,
    bind: wgpu::BindGroup,
}

/// What to draw into the UI texture this frame.
pub struct Frame {
    /// Shapes to tessellate and draw into [`Compositor::view`].
    pub shapes: Vec<ClippedShape>,
    /// The texture is drawn from scratch (clear it first) rather than patched.
    pub full: bool,
    /// Rectangles to clear before the shapes are drawn (when not `full`).
    pub clear: Vec<PixelRect>,
    /// Share of the window drawn again, 0..=1.
    pub share: f64,
}

impl Compositor {
    /// `window` is the format the window's image is viewed as (without sRGB encoding: bytes
    /// are copied as they are).
    pub fn new(device: &wgpu::Device, window: wgpu::TextureFormat) -> Self {
        let shader = ComposeShader::new(device);
        let empty = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("compose clear"),
            bind_group_layouts: &[],
            immediate_size: 0,
        });
        let make = |layout: &wgpu::PipelineLayout,
                    entry: &str,
                    format: wgpu::TextureFormat,
                    blend: Option<wgpu::BlendState>| {
            shader.pipeline(device, layout, entry, format, blend)
        };
        let pipeline_layout = &shader.with_source;
        Compositor {
            target: None,
            damage: DamageTracker::default(),
            copy: make(pipeline_layout, "fs_copy", window, None),
            copy_encoded: make(pipeline_layout, "fs_copy_srgb", window, None),
            over: make(
                pipeline_layout,
                "fs_copy",
                window,
                Some(wgpu::BlendState::PREMULTIPLIED_ALPHA_BLENDING),
            ),
            clear: make(&empty, "fs_clear", UI_FORMAT, None),
            shader,
        }
    }

    /// Decides what to draw this frame from egui's `shapes`. `force` redraws everything (a
    /// texture egui manages changed); `changed` are textures whose contents changed.
    pub fn frame(
        &mut self,
        device: &wgpu::Device,
        shapes: Vec<ClippedShape>,
        ppp: f32,
        size: [u32; 2],
        force: bool,
        changed: &[TextureId],
    ) -> Frame {
        let mut full = force;
        if self.target.as_ref().is_none_or(|t| t.size != size) {
            self.resize(device, size);
            full = true;
        }
        let screen = Rect::from_min_size(
            egui::Pos2::ZERO,
            egui::vec2(size[0] as f32 / ppp, size[1] as f32 / ppp),
        );
        self.damage.frame(&shapes, ppp, screen, changed, full);
        match self.damage.take() {
            Damage::Full => Frame {
                shapes,
                full: true,
                clear: Vec::new(),
                share: 1.0,
            },
            Damage::Rects(rects) => {
                let area: f32 = rects.iter().map(|r| r.area()).sum();
                Frame {
                    shapes: redraw_shapes(&shapes, &rects),
                    full: false,
                    clear: rects.iter().map(|r| pixel_rect(*r, ppp)).collect(),
                    share: (area / screen.area()).min(1.0) as f64,
                }
            }
        }
    }

    fn resize(&mut self, device: &wgpu::Device, size: [u32; 2]) {
        let texture = device.create_texture(&wgpu::TextureDescriptor {
            label: Some("ui"),
            size: wgpu::Extent3d {
                width: size[0].max(1),
                height: size[1].max(1),
                depth_or_array_layers: 1,
            },
            mip_level_count: 1,
            sample_count: 1,
            dimension: wgpu::TextureDimension::D2,
            format: UI_FORMAT,
            usage: wgpu::TextureUsages::RENDER_ATTACHMENT | wgpu::TextureUsages::TEXTURE_BINDING,
            view_formats: &[],
        });
        let view = texture.create_view(&Default::default());
        let bind = self.bind(device, &view);
        self.target = Some(Target { size, view, bind });
    }

    fn bind(&self, device: &wgpu::Device, view: &wgpu::TextureView) -> wgpu::BindGroup {
        self.shader.bind_source(device, view)
    }

    /// The UI texture, to draw [`Frame::shapes`] into.
    pub fn view(&self) -> Option<&wgpu::TextureView> {
        self.target.as_ref().map(|t| &t.view)
    }

    /// Clears the frame's damaged rectangles in a pass on the UI texture (before egui draws).
    pub fn clear_damage(&self, pass: &mut wgpu::RenderPass<'_>, frame: &Frame) {
        let Some(t) = &self.target else { return };
        pass.set_pipeline(&self.clear);
        for &[x, y, w, h] in &frame.clear {
            let (x, y) = (x.min(t.size[0]), y.min(t.size[1]));
            let (w, h) = (w.min(t.size[0] - x), h.min(t.size[1] - y));
            if w > 0 && h > 0 {
                pass.set_scissor_rect(x, y, w, h);
                pass.draw(0..3, 0..1);
            }
        }
        pass.set_scissor_rect(0, 0, t.size[0], t.size[1]);
    }

    /// Records the pass that puts the 3D view (`scene`: its target and where it goes) and the
    /// UI over it onto the window's image.
    pub fn compose(
        &self,
        device: &wgpu::Device,
        encoder: &mut wgpu::CommandEncoder,
        window: &wgpu::TextureView,
        scene: Option<(&DisplayView, PixelRect)>,
    ) {
        let Some(t) = &self.target else { return };
        let mut pass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
            label: Some("compose"),
            color_attachments: &[Some(wgpu::RenderPassColorAttachment {
                view: window,
                resolve_target: None,
                depth_slice: None,
                ops: wgpu::Operations {
                    load: wgpu::LoadOp::Clear(wgpu::Color::BLACK),
                    store: wgpu::StoreOp::Store,
                },
            })],
            ..Default::default()
        });
        let [sw, sh] = t.size;
        if let Some((view, [x, y, w, h])) = scene
            && x < sw
            && y < sh
            && w > 0
            && h > 0
        {
            let bind = self.bind(device, &view.view);
            // The window's image is viewed without sRGB encoding: bytes in, bytes out.
            pass.set_pipeline(if view.decodes_srgb {
                &self.copy_encoded
            } else {
                &self.copy
            });
            pass.set_bind_group(0, &bind, &[]);
            // The viewport is the 3D target's own size, so texels map 1:1; the scissor keeps
            // it inside the window.
            pass.set_viewport(x as f32, y as f32, w as f32, h as f32, 0.0, 1.0);
            pass.set_scissor_rect(x, y, w.min(sw - x), h.min(sh - y));
            pass.draw(0..3, 0..1);
            pass.set_viewport(0.0, 0.0, sw as f32, sh as f32, 0.0, 1.0);
            pass.set_scissor_rect(0, 0, sw, sh);
        }
        pass.set_pipeline(&self.over);
        pass.set_bind_group(0, &t.bind, &[]);
        pass.draw(0..3, 0..1);
    }
}
