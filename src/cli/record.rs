//! `peri record`: an animation of crawl cycles, as GIF, PNG sequence or MP4.

use super::output::err_line;
use super::render::{check_out_target, parse_size};
use super::{CliError, CliResult, finite};
use crate::model::params::Params;
use crate::model::robot::Gait;
use crate::model::robot::Robot;
use crate::record::atomic::Target;
use crate::record::encode::{
    FrameSink, GIF_FPS, GifSink, Mp4Sink, OutputKind, PngDirSink, ffmpeg_available,
};
use crate::render::Headless;
use crate::scene::anim::{Crawl, expansion_s, frame_count};
use crate::scene::camera::{Camera, CameraPreset};
use crate::scene::{SceneData, SceneState, build};
use std::path::PathBuf;

#[derive(Debug, clap::Args)]
pub struct Args {
    /// Which gait of Table 1 to crawl with.
    #[arg(long, value_enum)]
    pub preset: Gait,
    /// Number of crawl cycles (expansion + contraction).
    #[arg(long, default_value_t = 1, value_name = "N")]
    pub cycles: usize,
    /// Frames per second of the output: 1..=120; for a .gif one of 1, 2, 4, 5, 10, 20, 25, 50
    /// (GIF frame delays are whole hundredths of a second).
    #[arg(long, default_value_t = 25)]
    pub fps: u32,
    /// Image size in pixels, WIDTHxHEIGHT.
    #[arg(long, value_name = "WxH", default_value = "640x400")]
    pub size: String,
    /// Viewpoint (fixed for the whole recording, framing the whole path).
    #[arg(long, value_enum, default_value = "iso")]
    pub camera: CameraPreset,
    /// Play X times slower than real time (the servo turns at its real speed in simulation).
    #[arg(
        long,
        default_value_t = 1.0,
        value_name = "X",
        allow_negative_numbers = true
    )]
    pub slowdown: f64,
    /// Output: FILE.gif, FILE.mp4 (needs ffmpeg on PATH) or DIR/ for numbered PNG files.
    #[arg(long, value_name = "FILE.gif|FILE.mp4|DIR/")]
    pub out: PathBuf,
}

/// Most frames one recording may have.
const MAX_FRAMES: usize = 20_000;
/// Most frames rendered before each encoding batch (encoded in parallel).
const BATCH: usize = 16;
/// Most bytes of RGBA frames held at once (one frame at least, whatever its size).
const MAX_BATCH_BYTES: usize = 256 << 20;

/// Frames per batch for frames of `frame_bytes` bytes: at most `BATCH` and `MAX_BATCH_BYTES`.
pub fn batch_frames(frame_bytes: usize) -> usize {
    (MAX_BATCH_BYTES / frame_bytes.max(1)).clamp(1, BATCH)
}

/// Checks the arguments and the target, before any work: the output kind and where it goes.
fn check(a: &Args) -> Result<(u32, u32, f64, OutputKind), CliError> {
    let (w, h) = parse_size(&a.size)?;
    if !(1..=120).contains(&a.fps) {
        return Err(CliError::Input(format!(
            "--fps = {}: allowed 1..=120",
            a.fps
        )));
    }
    if !(1..=1000).contains(&a.cycles) {
        return Err(CliError::Input(format!(
            "--cycles = {}: allowed 1..=1000",
            a.cycles
        )));
    }
    let slowdown = finite("--slowdown", a.slowdown)?;
    if !(slowdown > 0.0 && slowdown <= 1000.0) {
        return Err(CliError::Input(format!(
            "--slowdown = {slowdown}: allowed (0, 1000]"
        )));
    }
    let kind = OutputKind::from_path(&a.out).ok_or_else(|| {
        let hint = if a.out.is_dir() {
            format!(" (for a PNG sequence in this directory write {}/)", a.out.display())
        } else {
            String::new()
        };
        CliError::Input(format!(
            "--out = {}: expected FILE.gif, FILE.mp4 or a directory DIR/ (with the trailing /){hint}",
            a.out.display()
        ))
    })?;
    if kind == OutputKind::Gif && !GIF_FPS.contains(&a.fps) {
        let allowed: Vec<String> = GIF_FPS.iter().map(u32::to_string).collect();
        return Err(CliError::Input(format!(
            "--fps = {}: a GIF stores frame delays in whole hundredths of a second, so for .gif \
             --fps must be one of {} (MP4 and PNG sequences allow 1..=120)",
            a.fps,
            allowed.join(", ")
        )));
    }
    if kind == OutputKind::Mp4 && !ffmpeg_available() {
        return Err(CliError::Input(
            "--out ….mp4 needs ffmpeg on PATH (Debian/Ubuntu: apt-get install ffmpeg); or record a .gif or a PNG directory".into(),
        ));
    }
    let target = match kind {
        OutputKind::PngDir => Target::Dir,
        OutputKind::Gif | OutputKind::Mp4 => Target::File,
    };
    if target == Target::File && a.out.is_dir() {
        return Err(CliError::Input(format!(
            "--out = {0}: cannot write there: is a directory (a PNG sequence in it is asked for \
             with the trailing /: --out {0}/)",
            a.out.display()
        )));
    }
    check_out_target(&a.out, target)?;
    crate::render::context::backends_from_env()?;
    Ok((w, h, slowdown, kind))
}

pub fn run(a: &Args, p: &Params) -> CliResult {
    let (w, h, slowdown, kind) = check(a)?;
    let robot = Robot::new(p);
    let gait = a.preset;
    let dt = 1.0 / (a.fps as f64 * slowdown);
    // The frame count from the expansion's duration alone, before anything is sampled.
    let count = frame_count(expansion_s(&robot, gait)?, a.cycles, dt);
    if count > MAX_FRAMES {
        return Err(CliError::Input(format!(
            "--cycles {} --fps {} --slowdown {slowdown} make {count} frames, more than the \
             {MAX_FRAMES} one recording may have: lower --cycles, --fps or --slowdown",
            a.cycles, a.fps
        )));
    }
    let crawl = Crawl::new(&robot, gait, a.cycles, dt)?;
    let frames = crawl.len();
    if frames == 0 || frames > MAX_FRAMES {
        return Err(CliError::Failure(format!(
            "the crawl has {frames} frames (expected 1..={MAX_FRAMES})"
        )));
    }
    // One camera for the whole recording, framing every frame and the path.
    let camera = Camera::framing(a.camera, &crawl.view_bounds(), w as f32 / h as f32);

    // The device first: without one, no output is started.
    let mut gpu = Headless::new(w, h)?;
    err_line(format_args!("adapter: {}", gpu.ctx.describe()));
    let io_err = |e: std::io::Error| CliError::Input(format!("--out = {}: {e}", a.out.display()));
    let mut sink: Box<dyn FrameSink> = match kind {
        OutputKind::Gif => Box::new(GifSink::create(&a.out, w, h, a.fps).map_err(io_err)?),
        OutputKind::Mp4 => Box::new(Mp4Sink::create(&a.out, w, h, a.fps).map_err(io_err)?),
        OutputKind::PngDir => Box::new(PngDirSink::create(&a.out, w, h).map_err(io_err)?),
    };
    let bar = indicatif::ProgressBar::new(frames as u64);
    bar.set_style(
        indicatif::ProgressStyle::with_template(
            "recording [{bar:40}] {pos}/{len} frames, {eta} left",
        )
        .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
    );
    let frame_bytes = w as usize * h as usize * 4;
    let per_batch = batch_frames(frame_bytes);
    let result = (|| -> CliResult {
        let mut state: Option<SceneState> = None;
        let mut data = SceneData::default();
        // Frame buffers, reused from batch to batch.
        let mut batch: Vec<Vec<u8>> = Vec::with_capacity(per_batch);
        let mut filled = 0;
        for (i, f) in crawl.frames().enumerate() {
            let s = state.get_or_insert_with(|| SceneState {
                robot: f.robot.clone(),
                ghost: None,
                trace_mm: Vec::with_capacity(frames),
            });
            s.robot = f.robot;
            s.trace_mm.push(f.front_mm);
            build(s, &mut data);
            if batch.len() == filled {
                batch.push(vec![0; frame_bytes]);
            }
            gpu.render_into(&data, &camera, &mut batch[filled])?;
            filled += 1;
            if filled == per_batch || i + 1 == frames {
                sink.write_batch(&mut batch[..filled])
                    .map_err(|e| CliError::Failure(format!("encoding failed: {e}")))?;
                bar.inc(filled as u64);
                filled = 0;
            }
        }
        sink.finish()
            .map_err(|e| CliError::Failure(format!("cannot finish {}: {e}", a.out.display())))
    })();
    bar.finish_and_clear();
    result?;
    let seconds = frames as f64 / a.fps as f64;
    err_line(format_args!(
        "wrote {} ({frames} frames, {w}x{h}, {seconds:.2} s at {} fps)",
        a.out.display(),
        a.fps
    ));
    Ok(())
}
