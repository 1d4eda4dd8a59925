//! `peri record`: an animation of crawl cycles, as GIF, PNG sequence or MP4.

use super::output::err_line;
use super::render::{CameraArg, parse_size};
use super::{CliError, CliResult, Preset, finite};
use crate::model::params::Params;
use crate::model::robot::Robot;
use crate::record::anim::crawl_frames;
use crate::record::encode::{
    FrameSink, GifSink, Mp4Sink, OutputKind, PngDirSink, discard, ffmpeg_available,
};
use crate::render::Headless;
use crate::scene::camera::Camera;
use crate::scene::{Bounds, SceneData, SceneState, build};
use glam::Vec3;
use std::path::PathBuf;

#[derive(Debug, clap::Args)]
pub struct Args {
    /// Which gait of Table 1 to crawl with.
    #[arg(long, value_enum)]
    pub preset: Preset,
    /// Number of crawl cycles (expansion + contraction).
    #[arg(long, default_value_t = 1, value_name = "N")]
    pub cycles: usize,
    /// Frames per second of the output.
    #[arg(long, default_value_t = 30)]
    pub fps: u32,
    /// Image size in pixels, WIDTHxHEIGHT.
    #[arg(long, value_name = "WxH", default_value = "640x400")]
    pub size: String,
    /// Viewpoint (fixed for the whole recording, framing the whole path).
    #[arg(long, value_enum, default_value = "iso")]
    pub camera: CameraArg,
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
/// Frames rendered before each encoding batch (encoded in parallel).
const BATCH: usize = 16;

pub fn run(a: &Args, p: &Params) -> CliResult {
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
        CliError::Input(format!(
            "--out = {}: expected FILE.gif, FILE.mp4 or a directory DIR/",
            a.out.display()
        ))
    })?;
    if kind == OutputKind::Mp4 && !ffmpeg_available() {
        return Err(CliError::Input(
            "--out ….mp4 needs ffmpeg on PATH (Debian/Ubuntu: apt-get install ffmpeg); or record a .gif or a PNG directory".into(),
        ));
    }
    if kind != OutputKind::PngDir {
        super::render::check_out(&a.out, &["gif", "mp4"])?;
    }
    crate::render::context::backends_from_env()?;

    let robot = Robot::new(p);
    let dt = 1.0 / (a.fps as f64 * slowdown);
    let frames = crawl_frames(&robot, a.preset.gait(), a.cycles, dt)?;
    if frames.len() > MAX_FRAMES {
        return Err(CliError::Input(format!(
            "{} frames is more than {MAX_FRAMES}: lower --cycles, --fps or --slowdown",
            frames.len()
        )));
    }

    // One camera for the whole recording, framing every frame and the path.
    let mut state = SceneState {
        robot: frames[0].robot.clone(),
        ghost: None,
        trace_mm: Vec::with_capacity(frames.len()),
    };
    let mut data = SceneData::default();
    let mut bounds = Bounds::EMPTY;
    for (i, f) in frames.iter().enumerate() {
        if i % 4 == 0 || i + 1 == frames.len() {
            state.robot = f.robot.clone();
            build(&state, &mut data);
            bounds = bounds.union(&data.robot_bounds.unwrap_or(Bounds::EMPTY));
        }
        bounds.add(Vec3::new(f.front_mm[0] as f32, f.front_mm[1] as f32, 0.0));
    }
    let camera = Camera::framing(a.camera.preset(), &bounds, w as f32 / h as f32);

    let io_err = |e: std::io::Error| CliError::Input(format!("--out = {}: {e}", a.out.display()));
    let mut sink: Box<dyn FrameSink> = match kind {
        OutputKind::Gif => Box::new(GifSink::create(&a.out, w, h, a.fps).map_err(io_err)?),
        OutputKind::Mp4 => Box::new(Mp4Sink::create(&a.out, w, h, a.fps).map_err(io_err)?),
        OutputKind::PngDir => Box::new(PngDirSink::create(&a.out, w, h).map_err(io_err)?),
    };
    let mut gpu = Headless::new(w, h)?;
    err_line(format_args!("adapter: {}", gpu.ctx.describe()));
    let bar = indicatif::ProgressBar::new(frames.len() as u64);
    bar.set_style(
        indicatif::ProgressStyle::with_template(
            "recording [{bar:40}] {pos}/{len} frames, {eta} left",
        )
        .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
    );
    let result = (|| -> CliResult {
        state.trace_mm.clear();
        let mut batch: Vec<Vec<u8>> = Vec::with_capacity(BATCH);
        for (i, f) in frames.iter().enumerate() {
            state.robot = f.robot.clone();
            state.trace_mm.push(f.front_mm);
            build(&state, &mut data);
            batch.push(gpu.render(&data, &camera)?);
            if batch.len() == BATCH || i + 1 == frames.len() {
                sink.write_batch(&mut batch)
                    .map_err(|e| CliError::Failure(format!("encoding failed: {e}")))?;
                bar.inc(batch.len() as u64);
                batch.clear();
            }
        }
        sink.finish()
            .map_err(|e| CliError::Failure(format!("cannot finish {}: {e}", a.out.display())))
    })();
    bar.finish_and_clear();
    if result.is_err() {
        discard(&kind, &a.out);
    }
    result?;
    let seconds = frames.len() as f64 / a.fps as f64;
    err_line(format_args!(
        "wrote {} ({} frames, {w}x{h}, {seconds:.2} s at {} fps)",
        a.out.display(),
        frames.len(),
        a.fps
    ));
    Ok(())
}
