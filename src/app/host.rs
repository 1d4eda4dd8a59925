//! The 3D view's host, one for the desktop window and the page: it builds the scene from the
//! newest snapshot, draws it at the size the layout left for it (within what the device and
//! the renderer take), chooses between the moving and the still picture on a software
//! rasteriser, and takes screenshots as `peri render` writes them: the view at its size in
//! pixels, with the scale bar's label. How the picture reaches the screen (the window's
//! compositor, a texture in the page's UI) is the shell's.
//!
//! On a software rasteriser every pixel shaded counts: while the scene moves the view is drawn
//! without multisampling, at [`HostOptions::moving_scale`] of its size, into a target of its
//! own; once it has been still for [`SETTLE`] it is drawn again whole, with multisampling.

use super::Studio;
use super::state::Status;
use crate::render::headless::{MAX_SIDE, PendingRead};
use crate::render::{GpuContext, Headless, RenderError};
use crate::scene::SceneData;
use crate::scene::camera::Camera;
use std::path::PathBuf;
use std::time::Duration;
use web_time::Instant;

/// How long the scene stays still before a software rasteriser draws it again whole.
pub const SETTLE: Duration = Duration::from_millis(150);

/// How a shell shows the view.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HostOptions {
    /// The moving picture's size, as a share of the view's (a shell that stretches it to the
    /// view's rectangle can draw fewer pixels).
    pub moving_scale: f32,
    /// The picture is shown by a UI that samples its textures as gamma-encoded bytes (egui's
    /// own textures): every target keeps a gamma view ([`Headless::gamma_view`]).
    pub gamma_view: bool,
    /// Draw a moving picture while the scene moves where the adapter is a software
    /// rasteriser (else the still picture is drawn every time, as on a GPU).
    pub moving_on_cpu: bool,
}

/// Which target holds the picture to show.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Picture {
    /// Whole, with multisampling.
    Still,
    /// While the scene moves, on a software rasteriser.
    Moving,
}

/// What a frame of the view asks of its shell.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Frame {
    /// Where the picture goes, in points (none before the layout left room for it).
    pub rect: Option<egui::Rect>,
    /// Draw another frame at once: the scale bar's label moved (the UI draws it), the view
    /// changed size, or a screenshot is on its way back from the GPU.
    pub again: bool,
    /// Draw a frame at this time: the still picture, once the scene has stopped.
    pub wake_at: Option<Instant>,
}

/// Why a screenshot was not taken.
#[derive(Debug, thiserror::Error)]
pub enum ScreenshotError {
    #[error("no view to take a screenshot of yet")]
    NoView,
    #[error("a screenshot is being taken")]
    Busy,
    #[error(transparent)]
    Render(#[from] RenderError),
}

/// A screenshot's pixels, RGBA8 rows top to bottom, with the scale bar's label drawn in.
pub struct Screenshot {
    pub path: PathBuf,
    pub size: (u32, u32),
    pub rgba: Vec<u8>,
}

impl Screenshot {
    /// The image as a PNG file's bytes (slow for a large view: where it runs is the caller's).
    pub fn png(&self) -> std::io::Result<Vec<u8>> {
        let mut png = Vec::new();
        crate::record::png::encode(&mut png, self.size.0, self.size.1, &self.rgba)?;
        Ok(png)
    }
}

/// The scene, camera and size a target was last drawn with, and how.
struct Drawn {
    scene: SceneData,
    camera: Camera,
    /// The view's full size in pixels.
    size: (u32, u32),
    /// Drawn into the moving target, at this time.
    moving_at: Option<Instant>,
}

/// A screenshot on its way back from the GPU, and what was drawn (for the scale bar's label).
struct Shot {
    pending: PendingRead,
    path: PathBuf,
    scene: SceneData,
    camera: Camera,
}

/// The 3D view of a studio.
pub struct ViewHost {
    still: Headless,
    /// On a software rasteriser: the moving picture's target (made on first use).
    moving: Option<Headless>,
    options: HostOptions,
    cpu: bool,
    /// This frame's scene, rebuilt in place from the newest snapshot.
    scene: SceneData,
    drawn: Option<Drawn>,
    shot: Option<Box<Shot>>,
}

impl ViewHost {
    /// A host drawing into `still` (any size: it follows the layout) and, on a software
    /// rasteriser, into a sibling of it while the scene moves.
    pub fn new(mut still: Headless, options: HostOptions) -> ViewHost {
        if options.gamma_view {
            // Before the first draw, so that every draw makes the gamma copy where one is
            // needed.
            still.gamma_view();
        }
        let cpu = options.moving_on_cpu && still.ctx.info.device_type == wgpu::DeviceType::Cpu;
        ViewHost {
            still,
            moving: None,
            options,
            cpu,
            scene: SceneData::default(),
            drawn: None,
            shot: None,
        }
    }

    /// The device the view is drawn on.
    pub fn ctx(&self) -> &GpuContext {
        &self.still.ctx
    }

    /// Another target on the same device (a recording's frames).
    pub fn sibling(&self, width: u32, height: u32) -> Result<Headless, RenderError> {
        self.still.sibling(width, height)
    }

    /// Builds the scene from the studio's newest snapshot and draws it at the size the last
    /// layout left for it, if anything changed; hands a screenshot whose pixels are back to
    /// the studio to write.
    pub fn frame(&mut self, studio: &mut Studio, now: Instant) -> Frame {
        let mut again = studio.build_scene(&mut self.scene);
        let rect = studio.view_area().map(|area| {
            again |= self.draw(area.px, studio.view.camera, now);
            area.rect
        });
        if self.shot.is_some() {
            match self.finish_screenshot() {
                Some(Ok(shot)) => studio.write_screenshot(shot),
                Some(Err(e)) => studio.say(Status::error(format!("screenshot failed: {e}"))),
                None => again = true,
            }
        }
        Frame {
            rect,
            again,
            wake_at: self
                .drawn
                .as_ref()
                .and_then(|d| d.moving_at)
                .map(|t| t + SETTLE),
        }
    }

    /// Draws the view at `px` (clamped to what the device and the renderer take) if the
    /// scene, the camera or the size changed, or the moving picture has settled; returns
    /// whether the still target changed size.
    fn draw(&mut self, px: (u32, u32), camera: Camera, now: Instant) -> bool {
        let max = self.still.ctx.max_texture_side().min(MAX_SIDE);
        let size = (px.0.clamp(1, max), px.1.clamp(1, max));
        let changed = self
            .drawn
            .as_ref()
            .is_none_or(|d| d.size != size || d.camera != camera || d.scene != self.scene);
        let settled = self
            .drawn
            .as_ref()
            .and_then(|d| d.moving_at)
            .is_some_and(|t| now >= t + SETTLE);
        if self.cpu && self.moving.is_none() {
            self.moving = self.still.sibling(1, 1).ok().map(|mut m| {
                if self.options.gamma_view {
                    m.gamma_view();
                }
                m
            });
        }
        let fast = changed && self.moving.is_some();
        let mut resized = false;
        if let (true, Some(moving)) = (fast, &mut self.moving) {
            let scale = self.options.moving_scale;
            let small = |v: u32| ((v as f32 * scale).round() as u32).clamp(1, max);
            // A size the device refuses keeps the old one (the picture is stretched to fit).
            let _ = moving.resize(small(size.0), small(size.1));
            moving.draw_fast(&self.scene, &camera);
        } else if changed || settled {
            let before = self.still.size();
            let _ = self.still.resize(size.0, size.1);
            resized = self.still.size() != before;
            self.still.draw(&self.scene, &camera);
        }
        if changed || settled {
            match &mut self.drawn {
                Some(d) => {
                    d.scene.clone_from(&self.scene);
                    d.camera = camera;
                    d.size = size;
                    d.moving_at = fast.then_some(now);
                }
                None => {
                    self.drawn = Some(Drawn {
                        scene: self.scene.clone(),
                        camera,
                        size,
                        moving_at: fast.then_some(now),
                    })
                }
            }
        }
        resized
    }

    /// Which target holds the picture to show.
    pub fn picture(&self) -> Picture {
        match (&self.drawn, &self.moving) {
            (
                Some(Drawn {
                    moving_at: Some(_), ..
                }),
                Some(_),
            ) => Picture::Moving,
            _ => Picture::Still,
        }
    }

    /// The target holding the picture to show.
    pub fn shown(&self) -> &Headless {
        match (self.picture(), &self.moving) {
            (Picture::Moving, Some(m)) => m,
            _ => &self.still,
        }
    }

    /// As [`ViewHost::shown`], to take a view of it that needs the target itself
    /// ([`Headless::gamma_view`]).
    pub fn shown_mut(&mut self) -> &mut Headless {
        match (self.picture(), &mut self.moving) {
            (Picture::Moving, Some(m)) => m,
            _ => &mut self.still,
        }
    }

    /// Starts a screenshot of the view as it is now, to be written to `path`: drawn whole at
    /// the view's size, its pixels picked up by a later [`ViewHost::frame`] (neither a page nor
    /// a window waits for the GPU), which hands them to the studio to write. A screenshot that
    /// cannot start says why in the studio's status bar.
    pub fn screenshot(&mut self, studio: &mut Studio, path: PathBuf) {
        match self.start_screenshot(path, studio.view().camera()) {
            Ok(()) => {}
            // The one under way is taken; this one is not.
            Err(e @ ScreenshotError::Busy) => studio.say(Status::info(e.to_string())),
            Err(e) => studio.say(Status::error(format!("screenshot failed: {e}"))),
        }
    }

    fn start_screenshot(&mut self, path: PathBuf, camera: Camera) -> Result<(), ScreenshotError> {
        let size = self.drawn.as_ref().ok_or(ScreenshotError::NoView)?.size;
        if self.shot.is_some() {
            return Err(ScreenshotError::Busy);
        }
        self.still.resize(size.0, size.1)?;
        let pending = self.still.start_read(&self.scene, &camera);
        self.shot = Some(Box::new(Shot {
            pending,
            path,
            scene: self.scene.clone(),
            camera,
        }));
        Ok(())
    }

    /// The screenshot under way, once its pixels are back (`None` while they are not).
    fn finish_screenshot(&mut self) -> Option<Result<Screenshot, ScreenshotError>> {
        let shot = self.shot.as_ref()?;
        // At the size it was taken at: the view may have been resized since.
        let (w, h) = shot.pending.size();
        let mut rgba = vec![0u8; (w * h * 4) as usize];
        let read = self.still.finish_read(&shot.pending, &mut rgba)?;
        let shot = self.shot.take()?;
        Some(read.map_err(ScreenshotError::from).map(|()| {
            // The scale bar's length, as `peri render` writes it.
            crate::record::overlay::scale_label(&mut rgba, w, h, &shot.scene, &shot.camera);
            Screenshot {
                path: shot.path,
                size: (w, h),
                rgba,
            }
        }))
    }
}
