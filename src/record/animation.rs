//! Recording crawl cycles to a GIF, an MP4 or a PNG sequence: the work behind `peri record`,
//! callable from any thread (a window records in the background with its own device).
//!
//! ```text
//! let spec = RecordSpec { params, gait: Gait::Left, cycles: 2, fps: 25, width: 1280,
//!     height: 720, camera: CameraChoice::Follow, slowdown: 1.0, overlay: true,
//!     out: "crawl.mp4".into() };
//! let plan = spec.check()?;                       // every input check, before any work
//! let cancel = Arc::new(AtomicBool::new(false));  // set it to stop: no file is left
//! std::thread::spawn(move || record(&spec, None, &|done, total| { … }, &cancel));
//! ```
//!
//! Frames are rendered a batch at a time and streamed to the output's sink, which writes an
//! exclusive temporary beside the target and renames it into place only when the whole
//! recording succeeded; an error or a cancel removes the temporary, and a SIGINT, SIGTERM or
//! SIGHUP removes it too (see `io::atomic`).

use super::encode::{
    FrameSink, GIF_FPS, GifSink, Mp4Sink, OutputKind, PngDirSink, ffmpeg_available, mp4_size,
};
use super::limits;
use crate::io::atomic::{Target, check_target};
use crate::model::params::Params;
use crate::model::plan::{Primitive, Schedule};
use crate::model::robot::{Gait, Robot};
use crate::model::timeline::Cycles;
use crate::model::tower::TowerError;
use crate::render::{GpuContext, Headless, RenderError};
use crate::scene::Bounds;
use crate::scene::anim::{Crawl, Scratch, expansion_s, frame_count};
use crate::scene::camera::{Camera, CameraChoice, Follow};
use crate::scene::{SceneData, SceneState, build};
use rayon::prelude::*;
use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, Ordering};

/// Most frames one recording may have.
pub const MAX_FRAMES: usize = 20_000;
/// Most frames rendered before each encoding batch (encoded in parallel).
const BATCH: usize = 16;
/// Most bytes of RGBA frames held at once (one frame at least, whatever its size).
const MAX_BATCH_BYTES: usize = 256 << 20;

/// Frames per batch for frames of `frame_bytes` bytes: at most 16 and 256 MiB.
pub fn batch_frames(frame_bytes: usize) -> usize {
    (MAX_BATCH_BYTES / frame_bytes.max(1)).clamp(1, BATCH)
}

/// What to record. Owned values only, so it can be sent to another thread.
#[derive(Debug, Clone, PartialEq)]
pub struct RecordSpec {
    pub params: Params,
    /// The Table-1 gait to crawl with.
    pub gait: Gait,
    /// Crawl cycles (expansion + contraction), as [`Cycles`] allows.
    pub cycles: usize,
    /// Frames per second of the output, `limits::FPS`; for a GIF one of `GIF_FPS`.
    pub fps: u32,
    /// Image size, pixels (each side `limits::SIDE_PX`).
    pub width: u32,
    pub height: u32,
    pub camera: CameraChoice,
    /// Play this many times slower than real time, above 0 and up to `limits::MAX_SLOWDOWN`.
    pub slowdown: f64,
    /// Burn a caption (time, servo angles, cycle and step) into each frame.
    pub overlay: bool,
    /// FILE.gif, FILE.mp4 or DIR/ (with the trailing `/`) for numbered PNG files.
    pub out: PathBuf,
    /// Crawl this route of cycles (a plan, a drive) instead of `cycles` cycles of `gait`.
    pub route: Option<Route>,
}

/// A route: cycles of primitives (docs/model.md §14), each to its final servo angles.
#[derive(Debug, Clone, PartialEq)]
pub struct Route {
    pub schedule: Schedule,
    /// Each cycle's final servo angles φL, φR, degrees.
    pub cycles: Vec<[f64; 2]>,
    /// Drawn on the floor: the obstacles, and the goal (position mm, heading degrees,
    /// position tolerance mm).
    pub obstacles: Vec<crate::model::plan::Obstacle>,
    pub goal: Option<([f64; 2], f64, f64)>,
}

impl Route {
    /// The route's distinct primitives for `robot`, and which one each cycle crawls.
    pub fn primitives(&self, robot: &Robot) -> Result<(Vec<Primitive>, Vec<usize>), TowerError> {
        let mut prims: Vec<Primitive> = Vec::new();
        let mut order = Vec::with_capacity(self.cycles.len());
        for phi in &self.cycles {
            let k = match prims.iter().position(|p| p.phi_deg == *phi) {
                Some(k) => k,
                None => {
                    prims.push(robot.primitive(*phi, self.schedule)?);
                    prims.len() - 1
                }
            };
            order.push(k);
        }
        Ok((prims, order))
    }

    /// Checks the route for `robot`: 1..=`plan::MAX_CYCLES` cycles, each angle within the
    /// servo range.
    fn check(&self, robot: &Robot) -> Result<(), String> {
        if !(1..=crate::model::plan::MAX_CYCLES).contains(&self.cycles.len()) {
            return Err(format!(
                " = {} cycles: allowed 1..={}",
                self.cycles.len(),
                crate::model::plan::MAX_CYCLES
            ));
        }
        let max = robot.tower.max_phi().to_degrees();
        for (i, c) in self.cycles.iter().enumerate() {
            for (k, v) in c.iter().enumerate() {
                if !(v.is_finite() && (0.0..=max).contains(v)) {
                    return Err(format!(
                        ": cycle {}: phi_deg[{k}] = {v}: allowed 0..={} for this design",
                        i + 1,
                        crate::model::params::fmt_num(max)
                    ));
                }
            }
        }
        Ok(())
    }
}

/// The crawl a spec records, sampled every `dt_s`: its route, or `cycles` cycles of its gait.
/// With the frames recorded, in order: every frame of a gait's crawl; on a route, the frames
/// of a uniform clock every `dt_s` over expansions sampled four times as often, so that the
/// recording plays in real time (times its slowdown) whatever its cycles' durations.
fn crawl_of<'a>(
    robot: &'a Robot,
    spec: &RecordSpec,
    dt_s: f64,
) -> Result<(Crawl<'a>, Vec<usize>), TowerError> {
    match &spec.route {
        Some(route) => {
            let (prims, order) = route.primitives(robot)?;
            let legs = crate::scene::anim::primitive_legs(robot, &prims, dt_s / 4.0)?;
            let crawl = Crawl::route(robot, legs, &order);
            let frames = crawl.clock(dt_s);
            Ok((crawl, frames))
        }
        None => {
            let crawl = Crawl::new(robot, spec.gait, spec.cycles, dt_s)?;
            let frames = (0..crawl.len()).collect();
            Ok((crawl, frames))
        }
    }
}

/// What a checked spec will make.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RecordPlan {
    pub kind: OutputKind,
    /// Frames of the recording (known before anything is rendered).
    pub frames: usize,
    /// Simulation time between frames, s.
    pub dt_s: f64,
}

/// What a finished recording wrote.
#[derive(Debug, Clone, PartialEq)]
pub struct RecordSummary {
    pub out: PathBuf,
    pub kind: OutputKind,
    pub frames: usize,
    pub width: u32,
    pub height: u32,
    /// The size of the images written: `width` × `height`, except an MP4 of an odd size,
    /// which is padded to even sides (see `encode::mp4_size`).
    pub written_size: (u32, u32),
    pub fps: u32,
    /// Playing time of the output, s.
    pub seconds: f64,
    /// The graphics adapter, "name (backend, device type)".
    pub adapter: String,
}

/// Why a recording was refused, failed or stopped. No output file is left in any case.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum RecordError {
    /// Bad input (`peri record` exits with 2): names the field, the value and what is allowed.
    #[error("{0}")]
    Input(InputError),
    /// The recording failed (exit 1).
    #[error("{0}")]
    Failure(String),
    /// `cancel` was set.
    #[error("the recording was cancelled: no output written")]
    Cancelled,
}

impl RecordError {
    /// The field of `RecordSpec` bad input is about (see [`InputError::field`]).
    pub fn field(&self) -> Option<&'static str> {
        match self {
            RecordError::Input(e) => e.field(),
            _ => None,
        }
    }
}

/// Bad input to a recording: which field of [`RecordSpec`] it is about, and a message naming
/// that field, its value and what is allowed. The fields are named as the struct names them
/// (`out = x.avi: …`); [`InputError::as_arguments`] names them the caller's way, which is how
/// `peri record` words the same messages with its flags (`--out = x.avi: …`).
#[derive(Debug, Clone, PartialEq)]
pub struct InputError {
    field: Option<&'static str>,
    parts: Vec<Part>,
}

/// A piece of an input error's message.
#[derive(Debug, Clone, PartialEq)]
enum Part {
    Text(String),
    /// A field's name.
    Field(&'static str),
    /// Fields and their values, together the cause (`cycles = 1000, fps = 120 and slowdown =
    /// 1000`; as arguments `--cycles 1000 --fps 120 --slowdown 1000`).
    Settings(Vec<(&'static str, String)>),
}

impl InputError {
    fn new(field: Option<&'static str>, parts: Vec<Part>) -> Self {
        InputError { field, parts }
    }

    /// A message that is not worded with field names (the model's, the graphics device's).
    fn plain(field: Option<&'static str>, message: String) -> Self {
        InputError::new(field, vec![Part::Text(message)])
    }

    /// The field of `RecordSpec` the error is about: `out`, `fps`, `size` (`width` and
    /// `height`), `cycles`, `slowdown` or `params`; `None` for the environment (`WGPU_BACKEND`,
    /// no graphics adapter).
    pub fn field(&self) -> Option<&'static str> {
        self.field
    }

    /// The message with each field named by `name`, and fields that are the cause together
    /// written as arguments are (`--cycles 1000 --fps 120`): `name` turning `fps` into `--fps`
    /// gives `peri record`'s messages.
    pub fn as_arguments(&self, name: impl Fn(&'static str) -> String) -> String {
        let mut out = String::new();
        for part in &self.parts {
            match part {
                Part::Text(t) => out.push_str(t),
                Part::Field(f) => out.push_str(&name(f)),
                Part::Settings(settings) => {
                    let args: Vec<String> = settings
                        .iter()
                        .map(|(f, v)| format!("{} {v}", name(f)))
                        .collect();
                    out.push_str(&args.join(" "));
                }
            }
        }
        out
    }
}

impl std::fmt::Display for InputError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        for part in &self.parts {
            match part {
                Part::Text(t) => f.write_str(t)?,
                Part::Field(name) => f.write_str(name)?,
                Part::Settings(settings) => {
                    for (i, (name, value)) in settings.iter().enumerate() {
                        let sep = match i {
                            0 => "",
                            i if i + 1 == settings.len() => " and ",
                            _ => ", ",
                        };
                        write!(f, "{sep}{name} = {value}")?;
                    }
                }
            }
        }
        Ok(())
    }
}

/// Bad input about `field`, its message from `parts`.
fn input(field: &'static str, parts: Vec<Part>) -> RecordError {
    RecordError::Input(InputError::new(Some(field), parts))
}

impl From<RenderError> for RecordError {
    fn from(e: RenderError) -> Self {
        match e {
            // The device's own limit on the image size.
            RenderError::Size(_) => {
                RecordError::Input(InputError::plain(Some("size"), e.to_string()))
            }
            RenderError::NoAdapter(_) | RenderError::Backend(_) => {
                RecordError::Input(InputError::plain(None, e.to_string()))
            }
            other => RecordError::Failure(other.to_string()),
        }
    }
}

impl From<crate::model::tower::TowerError> for RecordError {
    /// The parameters were valid, but the move they describe failed: about the input.
    fn from(e: crate::model::tower::TowerError) -> Self {
        RecordError::Input(InputError::plain(Some("params"), e.to_string()))
    }
}

impl RecordSpec {
    /// Checks everything before any work, in this order, with `peri record`'s messages: the
    /// parameters, size, fps, cycles, slowdown, the output kind, the GIF frame rates, ffmpeg
    /// for MP4, the target, `WGPU_BACKEND`, then the frame count (from the gait's duration,
    /// before the crawl is sampled).
    pub fn check(&self) -> Result<RecordPlan, RecordError> {
        self.check_with(true)
    }

    /// As `check`, for a GIF made in memory (a browser's download): the same checks of the
    /// design, size, frame rate and length, without the file system's (the target, ffmpeg,
    /// `WGPU_BACKEND`); any other kind of output is refused.
    pub fn check_download(&self) -> Result<RecordPlan, RecordError> {
        self.check_with(false)
    }

    fn check_with(&self, files: bool) -> Result<RecordPlan, RecordError> {
        use Part::{Field, Settings, Text};
        self.params
            .validate()
            .map_err(|e| RecordError::Input(InputError::plain(Some("params"), e.to_string())))?;
        let (w, h) = (self.width, self.height);
        limits::size(w, h).map_err(|e| input("size", vec![Field("size"), Text(e.to_string())]))?;
        let fps = limits::fps(self.fps)
            .map_err(|e| input("fps", vec![Field("fps"), Text(e.to_string())]))?;
        let cycles = self.cycles;
        let robot = Robot::new(&self.params);
        match &self.route {
            Some(route) => route
                .check(&robot)
                .map_err(|why| input("route", vec![Field("route"), Text(why)]))?,
            None => {
                Cycles::new(cycles).map_err(|e| {
                    let why = format!(" = {}: {}", e.value, Cycles::allowed());
                    input("cycles", vec![Field("cycles"), Text(why)])
                })?;
            }
        }
        let slowdown = limits::slowdown(self.slowdown)
            .map_err(|e| input("slowdown", vec![Field("slowdown"), Text(e.to_string())]))?;
        let out = &self.out;
        let shown = crate::escape::path(out);
        let kind = OutputKind::from_path(out).ok_or_else(|| {
            let hint = if out.is_dir() {
                format!(" (for a PNG sequence in this directory write {shown}/)")
            } else {
                String::new()
            };
            let why = format!(
                " = {shown}: expected FILE.gif, FILE.mp4 or a directory DIR/ (with the trailing \
                 /){hint}"
            );
            input("out", vec![Field("out"), Text(why)])
        })?;
        if !files && kind != OutputKind::Gif {
            let why = format!(
                " = {shown}: here a recording is a GIF download (FILE.gif); MP4 (ffmpeg) and \
                 PNG sequences are recorded by the desktop app or `peri record`"
            );
            return Err(input("out", vec![Field("out"), Text(why)]));
        }
        if kind == OutputKind::Gif && !GIF_FPS.contains(&fps) {
            let allowed: Vec<String> = GIF_FPS.iter().map(u32::to_string).collect();
            return Err(input(
                "fps",
                vec![
                    Field("fps"),
                    Text(format!(
                        " = {fps}: a GIF stores frame delays in whole hundredths of a second, so \
                         for .gif "
                    )),
                    Field("fps"),
                    Text(format!(
                        " must be one of {} (MP4 and PNG sequences allow {}..={})",
                        allowed.join(", "),
                        limits::FPS.start(),
                        limits::FPS.end()
                    )),
                ],
            ));
        }
        if files && kind == OutputKind::Mp4 && !ffmpeg_available() {
            let why = " ….mp4 needs ffmpeg on PATH (Debian/Ubuntu: apt-get install ffmpeg); or \
                       record a .gif or a PNG directory";
            return Err(input("out", vec![Field("out"), Text(why.into())]));
        }
        let target = match kind {
            OutputKind::PngDir => Target::Dir,
            OutputKind::Gif | OutputKind::Mp4 => Target::File,
        };
        if files && target == Target::File && out.is_dir() {
            return Err(input(
                "out",
                vec![
                    Field("out"),
                    Text(format!(
                        " = {shown}: cannot write there: is a directory (a PNG sequence in it is \
                         asked for with the trailing /: "
                    )),
                    Field("out"),
                    Text(format!(" {shown}/)")),
                ],
            ));
        }
        if files {
            check_target(out, target).map_err(|why| {
                let why = format!(" = {shown}: cannot write there: {why}");
                input("out", vec![Field("out"), Text(why)])
            })?;
            crate::render::context::backends_from_env()?;
        }
        let dt_s = 1.0 / (fps as f64 * slowdown);
        let frames = match &self.route {
            Some(route) => {
                // A uniform clock over the route (see `crawl_of`).
                let (prims, order) = route.primitives(&robot)?;
                let total: f64 = order.iter().map(|&k| 2.0 * prims[k].expansion_s()).sum();
                crate::model::robot::sample_count(total, dt_s)
            }
            None => frame_count(expansion_s(&robot, self.gait)?, cycles, dt_s),
        };
        let length = if self.route.is_some() {
            "route"
        } else {
            "cycles"
        };
        let count = match &self.route {
            Some(r) => r.cycles.len(),
            None => cycles,
        };
        if frames > MAX_FRAMES {
            return Err(input(
                length,
                vec![
                    Settings(vec![
                        (length, count.to_string()),
                        ("fps", fps.to_string()),
                        ("slowdown", slowdown.to_string()),
                    ]),
                    Text(format!(
                        " make {frames} frames, more than the {MAX_FRAMES} one recording may \
                         have: lower "
                    )),
                    Field(length),
                    Text(", ".into()),
                    Field("fps"),
                    Text(" or ".into()),
                    Field("slowdown"),
                ],
            ));
        }
        Ok(RecordPlan { kind, frames, dt_s })
    }
}

/// The camera of each frame: one for the whole crawl, or one following the robot.
pub(crate) enum Cameras {
    Fixed(Camera),
    Follow(Follow),
}

impl Cameras {
    pub(crate) fn at(&self, i: usize) -> Camera {
        match self {
            Cameras::Fixed(c) => *c,
            Cameras::Follow(f) => f.camera(i),
        }
    }
}

/// Records `spec`: checks it (`RecordSpec::check`), samples the crawl, renders each frame on
/// `gpu` (a device of the caller's, or `None` to open a headless one), burns in the caption if
/// asked, and streams the frames to the output. `progress(done, total)` is called with
/// (0, total) once the device is ready and after each batch of frames; `cancel` is looked at
/// before every frame: once set, the temporary output is removed and `Cancelled` returned.
/// On any error or cancel no file is left at the target path, nor a temporary.
pub fn record(
    spec: &RecordSpec,
    gpu: Option<GpuContext>,
    progress: &dyn Fn(usize, usize),
    cancel: &AtomicBool,
) -> Result<RecordSummary, RecordError> {
    let plan = spec.check()?;
    let (w, h) = (spec.width, spec.height);
    let cancelled = || cancel.load(Ordering::Relaxed);
    let robot = Robot::new(&spec.params);
    let (crawl, picked) = crawl_of(&robot, spec, plan.dt_s)?;
    let frames = picked.len();
    if frames == 0 || frames > MAX_FRAMES {
        return Err(RecordError::Failure(format!(
            "the crawl has {frames} frames (expected 1..={MAX_FRAMES})"
        )));
    }
    if cancelled() {
        return Err(RecordError::Cancelled);
    }
    let aspect = w as f32 / h as f32;
    let floor = |data: &mut SceneData, bounds: Option<&mut crate::scene::Bounds>| {
        if let Some(r) = &spec.route {
            crate::scene::floor_items(&r.obstacles, r.goal, data, bounds);
        }
    };
    let cameras = match spec.camera.preset() {
        // One camera for the whole recording, framing every frame, the path and the floor's
        // obstacles and goal.
        Some(p) => {
            let mut bounds = Bounds::EMPTY;
            let mut scratch = Scratch::default();
            for (j, &i) in picked.iter().enumerate() {
                // Every fourth frame's robot and the last (as `Crawl::view_bounds`).
                crawl.add_to_bounds(i, &mut bounds, &mut scratch, j % 4 == 0 || j + 1 == frames);
            }
            floor(&mut SceneData::default(), Some(&mut bounds));
            Cameras::Fixed(Camera::framing(p, &bounds, aspect))
        }
        None => {
            let mut builder = Follow::builder(aspect);
            let mut scratch = Scratch::default();
            for &i in &picked {
                crawl.add_to_follow(i, &mut builder, &mut scratch);
            }
            Cameras::Follow(builder.finish())
        }
    };
    if cancelled() {
        return Err(RecordError::Cancelled);
    }

    // The device first: without one, no output is started.
    let ctx = match gpu {
        Some(ctx) => ctx,
        None => GpuContext::headless()?,
    };
    let mut gpu = Headless::with_context(ctx, w, h)?;
    let adapter = gpu.ctx.describe();
    let out = &spec.out;
    let shown = crate::escape::path(out);
    let io_err = |e: std::io::Error| {
        input(
            "out",
            vec![Part::Field("out"), Part::Text(format!(" = {shown}: {e}"))],
        )
    };
    let mut sink: Box<dyn FrameSink> = match plan.kind {
        OutputKind::Gif => Box::new(GifSink::create(out, w, h, spec.fps).map_err(io_err)?),
        OutputKind::Mp4 => Box::new(Mp4Sink::create(out, w, h, spec.fps).map_err(io_err)?),
        OutputKind::PngDir => Box::new(PngDirSink::create(out, w, h).map_err(io_err)?),
    };
    progress(0, frames);
    let frame_bytes = w as usize * h as usize * 4;
    let per_batch = batch_frames(frame_bytes);
    let mut state: Option<SceneState> = None;
    let mut data = SceneData::default();
    // Frame buffers and their captions, reused from batch to batch.
    let mut batch: Vec<Vec<u8>> = Vec::with_capacity(per_batch);
    let mut captions: Vec<String> = vec![String::new(); per_batch];
    let mut filled = 0;
    for (i, f) in picked.iter().filter_map(|&k| crawl.frame(k)).enumerate() {
        if cancelled() {
            // Dropping the sink removes its temporary (and stops ffmpeg).
            drop(sink);
            return Err(RecordError::Cancelled);
        }
        if spec.overlay {
            captions[filled] = f.caption();
        }
        let s = state.get_or_insert_with(|| SceneState {
            robot: f.robot.clone(),
            ghost: None,
            trace_mm: Vec::with_capacity(frames),
        });
        s.robot = f.robot;
        s.trace_mm.push(f.front_mm);
        build(s, &mut data);
        floor(&mut data, None);
        if batch.len() == filled {
            batch.push(vec![0; frame_bytes]);
        }
        let camera = cameras.at(i);
        gpu.render_into(&data, &camera, &mut batch[filled])?;
        // Written before the caption, which goes over it where they meet.
        super::overlay::scale_label(&mut batch[filled], w, h, &data, &camera);
        filled += 1;
        if filled == per_batch || i + 1 == frames {
            if spec.overlay {
                batch[..filled]
                    .par_iter_mut()
                    .zip(&captions[..filled])
                    .for_each(|(rgba, text)| {
                        super::overlay::caption(rgba, w, h, text);
                    });
            }
            sink.write_batch(&mut batch[..filled])
                .map_err(|e| RecordError::Failure(format!("encoding failed: {e}")))?;
            progress(i + 1, frames);
            filled = 0;
        }
    }
    if cancelled() {
        drop(sink);
        return Err(RecordError::Cancelled);
    }
    sink.finish()
        .map_err(|e| RecordError::Failure(format!("cannot finish {shown}: {e}")))?;
    Ok(RecordSummary {
        out: out.clone(),
        kind: plan.kind,
        frames,
        width: w,
        height: h,
        written_size: match plan.kind {
            OutputKind::Mp4 => mp4_size(w, h),
            OutputKind::Gif | OutputKind::PngDir => (w, h),
        },
        fps: spec.fps,
        seconds: frames as f64 / spec.fps as f64,
        adapter,
    })
}
