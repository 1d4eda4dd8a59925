//! `peri record`: an animation of crawl cycles, as GIF, PNG sequence or MP4.

use super::output::err_line;
use super::render::parse_size;
use super::{CliError, CliResult};
use crate::model::params::Params;
use crate::model::robot::Gait;
use crate::model::timeline::Cycles;
use crate::record::animation::{RecordError, RecordSpec, Route, record};
use crate::render::GpuContext;
use crate::scene::camera::CameraChoice;
use std::path::PathBuf;
use std::sync::atomic::AtomicBool;

#[derive(Debug, clap::Args)]
pub struct Args {
    /// Which gait of Table 1 to crawl with.
    #[arg(long, value_enum, required_unless_present = "plan")]
    pub preset: Option<Gait>,
    /// Crawl a plan instead, as `peri plan --out` writes it (its cycles, each caption naming
    /// the cycle's primitive).
    #[arg(long, value_name = "FILE.json", conflicts_with_all = ["preset", "cycles"])]
    pub plan: Option<PathBuf>,
    /// Number of crawl cycles (expansion + contraction).
    #[arg(long, default_value = "1", value_name = "N", value_parser = super::cycles_arg)]
    pub cycles: Cycles,
    /// Frames per second of the output: 1..=120; for a .gif one of 1, 2, 4, 5, 10, 20, 25, 50
    /// (GIF frame delays are whole hundredths of a second).
    #[arg(long, default_value_t = 25)]
    pub fps: u32,
    /// Image size in pixels, WIDTHxHEIGHT.
    #[arg(long, value_name = "WxH", default_value = "640x400")]
    pub size: String,
    /// Viewpoint: top, iso or side are fixed for the whole recording, framing the whole path;
    /// follow tracks the robot from the iso angles, keeping it large in the frame.
    #[arg(long, value_enum, default_value = "iso")]
    pub camera: CameraChoice,
    /// Play X times slower than real time (the servo turns at its real speed in simulation).
    #[arg(
        long,
        default_value_t = 1.0,
        value_name = "X",
        allow_negative_numbers = true
    )]
    pub slowdown: f64,
    /// Burn a caption into each frame: simulation time, servo angles, cycle and gait step.
    #[arg(long)]
    pub overlay: bool,
    /// Output: FILE.gif, FILE.mp4 (needs ffmpeg on PATH) or DIR/ for numbered PNG files.
    #[arg(long, value_name = "FILE.gif|FILE.mp4|DIR/")]
    pub out: PathBuf,
}

pub use crate::record::animation::{MAX_FRAMES, batch_frames};

/// The flag of `peri record` that sets a field of `RecordSpec`: each is named after its field
/// (`fps` is `--fps`; `size` is `--size`, for `width` and `height`).
fn flag(field: &'static str) -> String {
    match field {
        "route" => "--plan".into(),
        _ => format!("--{field}"),
    }
}

impl From<RecordError> for CliError {
    /// Input errors are worded with the flags (`--fps = 0: allowed 1..=120`).
    fn from(e: RecordError) -> Self {
        match e {
            RecordError::Input(m) => CliError::Input(m.as_arguments(flag)),
            RecordError::Failure(m) => CliError::Failure(m),
            RecordError::Cancelled => CliError::Failure(e.to_string()),
        }
    }
}

/// The recording the arguments describe (`--size` parsed; everything else checked by
/// `RecordSpec::check`).
pub fn spec(a: &Args, p: &Params) -> Result<RecordSpec, CliError> {
    let (width, height) = parse_size(&a.size)?;
    let route = match &a.plan {
        Some(path) => {
            let robot = crate::model::robot::Robot::new(p);
            let plan = super::plan::read_plan("--plan", path, &robot)?;
            if plan.cycles.is_empty() {
                return Err(CliError::Input(format!(
                    "--plan = {}: the plan has no cycles to record",
                    crate::escape::path(path)
                )));
            }
            Some(Route {
                schedule: plan.schedule,
                cycles: plan.cycles.iter().map(|c| c.phi_deg).collect(),
                obstacles: plan.obstacles.clone(),
                goal: Some((
                    [plan.goal.x_mm, plan.goal.y_mm],
                    plan.goal.heading_deg,
                    plan.goal.tol_mm,
                )),
            })
        }
        None => None,
    };
    Ok(RecordSpec {
        params: p.clone(),
        gait: a.preset.unwrap_or(Gait::Forward),
        route,
        cycles: a.cycles.get(),
        fps: a.fps,
        width,
        height,
        camera: a.camera,
        slowdown: a.slowdown,
        overlay: a.overlay,
        out: a.out.clone(),
    })
}

pub fn run(a: &Args, p: &Params) -> CliResult {
    let spec = spec(a, p)?;
    // Every input check before the device is opened and anything is rendered.
    spec.check()?;
    let ctx = GpuContext::headless()?;
    err_line(format_args!("adapter: {}", ctx.describe()));
    let bar = indicatif::ProgressBar::new(0);
    bar.set_style(
        indicatif::ProgressStyle::with_template(
            "recording [{bar:40}] {pos}/{len} frames, {eta} left",
        )
        .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
    );
    let progress = |done: usize, total: usize| {
        bar.set_length(total as u64);
        bar.set_position(done as u64);
    };
    // Never set: an interrupt is handled by the signal handler, which removes the temporary.
    let cancel = AtomicBool::new(false);
    let result = record(&spec, Some(ctx), &progress, &cancel);
    bar.finish_and_clear();
    let done = result?;
    let (w, h) = done.written_size;
    let size = if (w, h) == (done.width, done.height) {
        format!("{w}x{h}")
    } else {
        format!(
            "{w}x{h}: {}x{} padded to even sides for yuv420p",
            done.width, done.height
        )
    };
    err_line(format_args!(
        "wrote {} ({} frames, {size}, {:.2} s at {} fps)",
        crate::escape::path(&done.out),
        done.frames,
        done.seconds,
        done.fps
    ));
    Ok(())
}
