//! The winit event loop, the window surface and the egui pass. The 3D view is the headless
//! renderer's target (same code path as `peri render`), drawn by the view host
//! ([`crate::app::host`]) from the newest snapshot after the UI's layout and composited under
//! the UI, pixel for pixel, in the area the layout left for it. The UI is drawn into a texture
//! of its own, and only where it changed (`compositor`).
//!
//! Frames are drawn only when something changed: an input event egui wants repainted, a new
//! snapshot from the simulation thread, playback, or egui's own `repaint_delay`. The redraw
//! event itself is not fed to egui-winit, which would report it as a reason to repaint and
//! spin the loop at full CPU.

use super::compositor::Compositor;
use crate::app::Studio;
use crate::app::command::{Command, WindowRequest};
use crate::app::host::{HostOptions, ViewHost};
use crate::render::{GpuContext, Headless};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};
use winit::application::ApplicationHandler;
use winit::event::{StartCause, WindowEvent};
use winit::event_loop::{ActiveEventLoop, ControlFlow, EventLoop, EventLoopProxy};
use winit::window::{Window, WindowId};

/// Events the app sends itself.
#[derive(Debug, Clone, Copy)]
pub enum UserEvent {
    /// The simulation thread published something.
    Wake,
}

/// Why the window could not run.
#[derive(Debug, thiserror::Error)]
pub enum WindowError {
    #[error("{0}")]
    NoDisplay(String),
    #[error("{0}")]
    Gpu(String),
}

struct Gfx {
    window: Arc<Window>,
    instance: wgpu::Instance,
    surface: wgpu::Surface<'static>,
    config: wgpu::SurfaceConfiguration,
    /// The 3D view, drawn on the window's device.
    host: ViewHost,
    egui_renderer: egui_wgpu::Renderer,
    compositor: Compositor,
}

struct App {
    studio: Option<Studio>,
    make_studio: Option<Box<dyn FnOnce(EventLoopProxy<UserEvent>) -> Studio>>,
    proxy: EventLoopProxy<UserEvent>,
    gfx: Option<Gfx>,
    egui_ctx: egui::Context,
    egui_state: Option<egui_winit::State>,
    next_repaint: Option<Instant>,
    error: Option<WindowError>,
}

/// Opens the window and runs until it is closed. `make` builds the studio once the event loop
/// exists (its simulation thread wakes the loop through the proxy).
pub fn run(
    make: impl FnOnce(EventLoopProxy<UserEvent>) -> Studio + 'static,
) -> Result<(), WindowError> {
    if std::env::var_os("DISPLAY").is_none() && std::env::var_os("WAYLAND_DISPLAY").is_none() {
        return Err(WindowError::NoDisplay(
            "no display: neither DISPLAY nor WAYLAND_DISPLAY is set".into(),
        ));
    }
    let event_loop = EventLoop::<UserEvent>::with_user_event()
        .build()
        .map_err(|e| {
            WindowError::NoDisplay(format!(
                "cannot open the display {}{}",
                display_names(),
                os_reason(&e)
            ))
        })?;
    let mut app = App {
        studio: None,
        make_studio: Some(Box::new(make)),
        proxy: event_loop.create_proxy(),
        gfx: None,
        egui_ctx: egui::Context::default(),
        egui_state: None,
        next_repaint: None,
        error: None,
    };
    event_loop
        .run_app(&mut app)
        .map_err(|e| WindowError::NoDisplay(format!("the event loop failed{}", os_reason(&e))))?;
    match app.error {
        Some(e) => Err(e),
        None => Ok(()),
    }
}

/// The displays the environment names, as a message shows them: `DISPLAY = ":0"` and/or
/// `WAYLAND_DISPLAY = "wayland-0"` (quoted and escaped: they are the user's text).
fn display_names() -> String {
    let names: Vec<String> = ["WAYLAND_DISPLAY", "DISPLAY"]
        .into_iter()
        .filter_map(|v| std::env::var_os(v).map(|d| format!("{v} = {d:?}")))
        .collect();
    names.join(" or ")
}

/// winit's reason for an OS error, as ": reason", without the source location it starts with
/// ("os error at …/winit-…/src/…/mod.rs:788: Failed to open connection to X server"): a
/// location in winit's code means nothing to the user. Empty where there is no reason.
fn os_reason(e: &dyn std::fmt::Display) -> String {
    let text = e.to_string();
    let reason = match text.strip_prefix("os error at ") {
        Some(rest) => rest
            .find(".rs:")
            .and_then(|i| rest[i..].split_once(": "))
            .map_or(rest, |(_, reason)| reason),
        None => &text,
    };
    let reason = reason.trim();
    if reason.is_empty() {
        String::new()
    } else {
        format!(": {reason}")
    }
}

/// A waker for the simulation thread: posts a `Wake` to the event loop.
pub fn waker(proxy: EventLoopProxy<UserEvent>) -> impl Fn() + Send + Sync + 'static {
    let proxy = Mutex::new(proxy);
    move || {
        if let Ok(p) = proxy.lock() {
            let _ = p.send_event(UserEvent::Wake);
        }
    }
}

impl App {
    fn init(&mut self, event_loop: &ActiveEventLoop) -> Result<(), WindowError> {
        let attrs = Window::default_attributes()
            .with_title("Peri Studio")
            .with_inner_size(winit::dpi::LogicalSize::new(1280.0, 800.0))
            .with_min_inner_size(winit::dpi::LogicalSize::new(480.0, 320.0));
        let window = Arc::new(event_loop.create_window(attrs).map_err(|e| {
            WindowError::NoDisplay(format!(
                "cannot create a window on the display {}{}",
                display_names(),
                os_reason(&e)
            ))
        })?);
        let backends = crate::render::context::backends_from_env()
            .map_err(|e| WindowError::Gpu(e.to_string()))?;
        let instance = wgpu::Instance::new(wgpu::InstanceDescriptor {
            backends,
            ..wgpu::InstanceDescriptor::new_with_display_handle(Box::new(
                event_loop.owned_display_handle(),
            ))
        });
        let surface = instance
            .create_surface(window.clone())
            .map_err(|e| WindowError::Gpu(format!("cannot draw into the window: {e}")))?;
        let adapter = pollster::block_on(instance.request_adapter(&wgpu::RequestAdapterOptions {
            power_preference: wgpu::PowerPreference::HighPerformance,
            compatible_surface: Some(&surface),
            ..Default::default()
        }))
        .map_err(|e| {
            WindowError::Gpu(format!("{} ({e})", crate::render::context::NO_ADAPTER_HELP))
        })?;
        let ctx = GpuContext::from_adapter(adapter).map_err(|e| WindowError::Gpu(e.to_string()))?;
        let size = window.inner_size();
        let caps = surface.get_capabilities(&ctx.adapter);
        let format = egui_wgpu::preferred_framebuffer_format(&caps.formats)
            .map_err(|e| WindowError::Gpu(format!("no usable surface format: {e}")))?;
        // The window's image is written through a view without sRGB encoding: the compositor
        // copies bytes that are already gamma-encoded.
        let config = wgpu::SurfaceConfiguration {
            format,
            view_formats: vec![format.remove_srgb_suffix()],
            present_mode: wgpu::PresentMode::AutoVsync,
            ..surface
                .get_default_config(&ctx.adapter, size.width.max(1), size.height.max(1))
                .ok_or_else(|| WindowError::Gpu("the adapter cannot draw this window".into()))?
        };
        surface.configure(&ctx.device, &config);
        // No dithering: the UI has flat colours, and on a software rasteriser every fragment
        // counts.
        let options = egui_wgpu::RendererOptions {
            dithering: false,
            ..Default::default()
        };
        let egui_renderer =
            egui_wgpu::Renderer::new(&ctx.device, super::compositor::UI_FORMAT, options);
        let compositor = Compositor::new(&ctx.device, format.remove_srgb_suffix());
        let max_side = ctx.max_texture_side() as usize;
        let adapter_name = ctx.describe();
        let view3d =
            Headless::with_context(ctx, 64, 64).map_err(|e| WindowError::Gpu(e.to_string()))?;
        // The compositor shows the picture pixel for pixel: the moving one is drawn whole.
        let host = ViewHost::new(
            view3d,
            HostOptions {
                moving_scale: 1.0,
                gamma_view: false,
                moving_on_cpu: true,
            },
        );
        self.egui_state = Some(egui_winit::State::new(
            self.egui_ctx.clone(),
            egui::ViewportId::ROOT,
            &window,
            Some(window.scale_factor() as f32),
            window.theme(),
            Some(max_side),
        ));
        if let Some(make) = self.make_studio.take() {
            let mut studio = make(self.proxy.clone());
            studio.adapter = adapter_name;
            self.studio = Some(studio);
        }
        window.request_redraw();
        self.gfx = Some(Gfx {
            window,
            instance,
            surface,
            config,
            host,
            egui_renderer,
            compositor,
        });
        Ok(())
    }

    fn redraw(&mut self, event_loop: &ActiveEventLoop) {
        let start = Instant::now();
        let (Some(gfx), Some(state), Some(studio)) = (
            self.gfx.as_mut(),
            self.egui_state.as_mut(),
            self.studio.as_mut(),
        ) else {
            return;
        };
        let raw_input = state.take_egui_input(&gfx.window);
        let mut lap = Lap(start);
        let mut out = self.egui_ctx.run_ui(raw_input, |ui| studio.ui(ui));
        state.handle_platform_output(&gfx.window, std::mem::take(&mut out.platform_output));
        let root = out.viewport_output.get(&egui::ViewportId::ROOT);
        let close = root.is_some_and(|v| {
            v.commands
                .iter()
                .any(|c| matches!(c, egui::ViewportCommand::Close))
        });
        let delay = root.map_or(Duration::MAX, |v| v.repaint_delay);
        self.next_repaint = if delay.is_zero() {
            gfx.window.request_redraw();
            None
        } else {
            Instant::now().checked_add(delay)
        };

        studio.diag.layout.push(start, lap.next());

        // The 3D view at the size the UI laid out, drawn before egui samples it.
        let view = gfx.host.frame(studio, Instant::now());
        if view.again {
            gfx.window.request_redraw();
        }
        if let Some(at) = view.wake_at {
            self.next_repaint = Some(self.next_repaint.map_or(at, |n| n.min(at)));
        }
        let ppp = out.pixels_per_point;
        let scene = view.rect.map(|rect| {
            let (w, h) = gfx.host.shown().size();
            let at = |v: f32| (v * ppp).round().max(0.0) as u32;
            [at(rect.min.x), at(rect.min.y), w, h]
        });
        studio.diag.view3d.push(start, lap.next());

        let ctx = gfx.host.ctx();
        let size = [gfx.config.width, gfx.config.height];
        let mut ui = gfx.compositor.frame(
            &ctx.device,
            std::mem::take(&mut out.shapes),
            ppp,
            size,
            !out.textures_delta.set.is_empty(),
            &[],
        );
        let jobs = self
            .egui_ctx
            .tessellate(std::mem::take(&mut ui.shapes), ppp);
        let screen = egui_wgpu::ScreenDescriptor {
            size_in_pixels: size,
            pixels_per_point: ppp,
        };
        for (id, deltas) in out.textures_delta.set.drain() {
            for delta in deltas {
                gfx.egui_renderer
                    .update_texture(&ctx.device, &ctx.queue, id, &delta);
            }
        }
        let mut encoder = ctx
            .device
            .create_command_encoder(&wgpu::CommandEncoderDescriptor {
                label: Some("egui"),
            });
        let user =
            gfx.egui_renderer
                .update_buffers(&ctx.device, &ctx.queue, &mut encoder, &jobs, &screen);
        if let Some(view) = gfx.compositor.view() {
            let mut pass = encoder
                .begin_render_pass(&wgpu::RenderPassDescriptor {
                    label: Some("egui"),
                    color_attachments: &[Some(wgpu::RenderPassColorAttachment {
                        view,
                        resolve_target: None,
                        depth_slice: None,
                        ops: wgpu::Operations {
                            load: if ui.full {
                                wgpu::LoadOp::Clear(wgpu::Color::TRANSPARENT)
                            } else {
                                wgpu::LoadOp::Load
                            },
                            store: wgpu::StoreOp::Store,
                        },
                    })],
                    ..Default::default()
                })
                .forget_lifetime();
            if !ui.full {
                gfx.compositor.clear_damage(&mut pass, &ui);
            }
            gfx.egui_renderer.render(&mut pass, &jobs, &screen);
        }
        studio.diag.redrawn.push(start, ui.share);
        let frame = match gfx.surface.get_current_texture() {
            wgpu::CurrentSurfaceTexture::Success(f)
            | wgpu::CurrentSurfaceTexture::Suboptimal(f) => Some(f),
            wgpu::CurrentSurfaceTexture::Outdated => {
                gfx.surface.configure(&ctx.device, &gfx.config);
                gfx.window.request_redraw();
                None
            }
            wgpu::CurrentSurfaceTexture::Lost => {
                // Recreate the surface on the same window and try again next frame.
                if let Ok(s) = gfx.instance.create_surface(gfx.window.clone()) {
                    gfx.surface = s;
                    gfx.surface.configure(&ctx.device, &gfx.config);
                }
                gfx.window.request_redraw();
                None
            }
            _ => None,
        };
        studio.diag.acquire.push(start, lap.next());
        if let Some(frame) = &frame {
            let view = frame.texture.create_view(&wgpu::TextureViewDescriptor {
                format: Some(gfx.config.format.remove_srgb_suffix()),
                ..Default::default()
            });
            gfx.compositor.compose(
                &ctx.device,
                &mut encoder,
                &view,
                scene.map(|r| (gfx.host.shown().display_view(), r)),
            );
        }
        ctx.queue.submit(user.into_iter().chain([encoder.finish()]));
        for id in out.textures_delta.free.drain() {
            gfx.egui_renderer.free_texture(&id);
        }
        if let Some(frame) = frame {
            gfx.window.pre_present_notify();
            ctx.queue.present(frame);
        }
        studio.diag.present.push(start, lap.next());
        studio
            .diag
            .draw
            .push(Instant::now(), start.elapsed().as_secs_f64());

        for request in studio.take_window_requests() {
            match request {
                WindowRequest::Quit => {
                    if std::env::var_os("PERI_DIAG").is_some() {
                        // For scripted measurements: the F3 numbers at the moment of closing.
                        for line in studio.diag.lines() {
                            eprintln!("{line}");
                        }
                    }
                    event_loop.exit()
                }
                WindowRequest::Screenshot(path) => {
                    gfx.host.screenshot(studio, path);
                    gfx.window.request_redraw();
                }
            }
        }
        if close {
            // A close asked for from inside the UI goes through the same prompt as every other
            // way out (egui's own quit shortcut is switched off in `Studio::ui`).
            studio.execute(Command::Close);
            gfx.window.request_redraw();
        }
    }
}

impl ApplicationHandler<UserEvent> for App {
    fn resumed(&mut self, event_loop: &ActiveEventLoop) {
        if self.gfx.is_none()
            && let Err(e) = self.init(event_loop)
        {
            self.error = Some(e);
            event_loop.exit();
        }
    }

    fn new_events(&mut self, _event_loop: &ActiveEventLoop, cause: StartCause) {
        if let StartCause::ResumeTimeReached { .. } = cause
            && let Some(gfx) = &self.gfx
        {
            gfx.window.request_redraw();
        }
    }

    fn user_event(&mut self, _event_loop: &ActiveEventLoop, event: UserEvent) {
        match event {
            UserEvent::Wake => {
                if let Some(gfx) = &self.gfx {
                    gfx.window.request_redraw();
                }
            }
        }
    }

    fn window_event(&mut self, event_loop: &ActiveEventLoop, _id: WindowId, event: WindowEvent) {
        if let WindowEvent::RedrawRequested = event {
            self.redraw(event_loop);
            return;
        }
        let (Some(gfx), Some(state)) = (self.gfx.as_mut(), self.egui_state.as_mut()) else {
            return;
        };
        let response = state.on_window_event(&gfx.window, &event);
        match event {
            // Closing asks first when the design is unsaved (the prompt is in the UI).
            WindowEvent::CloseRequested => {
                if let Some(studio) = self.studio.as_mut() {
                    studio.execute(Command::Close);
                }
                gfx.window.request_redraw();
            }
            WindowEvent::Resized(size) if size.width > 0 && size.height > 0 => {
                let ctx = gfx.host.ctx();
                let max = ctx.max_texture_side();
                gfx.config.width = size.width.min(max);
                gfx.config.height = size.height.min(max);
                gfx.surface.configure(&ctx.device, &gfx.config);
                gfx.window.request_redraw();
            }
            _ => {}
        }
        if response.repaint {
            gfx.window.request_redraw();
        }
    }

    fn about_to_wait(&mut self, event_loop: &ActiveEventLoop) {
        event_loop.set_control_flow(match self.next_repaint {
            Some(t) => ControlFlow::WaitUntil(t),
            None => ControlFlow::Wait,
        });
    }
}

/// Successive laps of one frame, s.
struct Lap(Instant);

impl Lap {
    fn next(&mut self) -> f64 {
        let now = Instant::now();
        let s = now.duration_since(self.0).as_secs_f64();
        self.0 = now;
        s
    }
}
