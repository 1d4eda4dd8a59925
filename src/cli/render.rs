//! `peri render`: one frame to a PNG, without a window or display server.

use super::output::err_line;
use super::{CliError, CliResult, MotionArgs};
use crate::escape;
use crate::io::atomic::{Target, check_target};
use crate::model::params::Params;
use crate::model::robot::{GAIT_STEPS, Gait, Robot};
use crate::record;
use crate::render::headless::MAX_SIDE;
use crate::render::{Headless, RenderError};
use crate::scene::camera::{Camera, CameraPreset};
use crate::scene::compose::{gait_scene, pose_scene};
use crate::scene::{SceneData, SceneOptions, SceneState, build_with};
use std::path::{Path, PathBuf};

#[derive(Debug, clap::Args)]
pub struct Args {
    /// Servo angles (a move from rest), or a gait with --step; neither means the robot at rest.
    #[command(flatten)]
    pub motion: MotionArgs,
    /// Step of the gait, 0..=4.
    #[arg(long, value_name = "K", default_value_t = GAIT_STEPS, requires = "preset")]
    pub step: usize,
    /// Viewpoint.
    #[arg(long, value_enum, default_value = "iso")]
    pub camera: CameraPreset,
    /// Image size in pixels, WIDTHxHEIGHT.
    #[arg(long, value_name = "WxH", default_value = "1280x720")]
    pub size: String,
    /// Also draw the kinematic model's pose as a translucent ghost.
    #[arg(long)]
    pub ghost: bool,
    /// Draw the vector loop over the towers: the three links of each tower, their joints and
    /// the angles β (middle links) and ψ (front plate) against the back-plate normal.
    #[arg(long)]
    pub links: bool,
    /// Output PNG file.
    #[arg(long, value_name = "FILE.png")]
    pub out: PathBuf,
}

/// Parses "WIDTHxHEIGHT".
pub fn parse_size(s: &str) -> Result<(u32, u32), CliError> {
    let bad = |why: &str| {
        CliError::Input(format!(
            "--size = {s:?}: {why}; expected WIDTHxHEIGHT, e.g. 1280x720, each side 1..={MAX_SIDE}"
        ))
    };
    let (w, h) = s.split_once(['x', 'X']).ok_or_else(|| bad("no `x`"))?;
    let side = |text: &str, name: &str| -> Result<u32, CliError> {
        text.trim().parse().map_err(|e: std::num::ParseIntError| {
            bad(&match e.kind() {
                std::num::IntErrorKind::Empty => format!("the {name} is missing"),
                // A whole number, but more than any image side can be (and than u32 holds).
                std::num::IntErrorKind::PosOverflow => {
                    format!("the {name} is too large (at most {MAX_SIDE} pixels)")
                }
                _ => format!("the {name} is not a whole number"),
            })
        })
    };
    let (w, h) = (side(w, "width")?, side(h, "height")?);
    crate::record::limits::size(w, h).map_err(|e| CliError::Input(format!("--size{e}")))
}

/// Checks an output file path: the right extension and a writable place.
pub fn check_out(path: &Path, extensions: &[&str]) -> Result<(), CliError> {
    let ext = path
        .extension()
        .and_then(|e| e.to_str())
        .map(|e| e.to_ascii_lowercase());
    if !ext.as_deref().is_some_and(|e| extensions.contains(&e)) {
        return Err(CliError::Input(format!(
            "--out = {}: expected a file ending in .{}",
            escape::path(path),
            extensions.join(" or .")
        )));
    }
    check_out_target(path, Target::File)
}

/// The folder an output path goes into does not exist.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("the directory {} does not exist", escape::path(.0))]
pub struct NoFolder(pub PathBuf);

/// The folder an output path goes into (`.` for a bare name), if it exists; else why not.
pub fn existing_parent(path: &Path) -> Result<&Path, NoFolder> {
    let parent = match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p,
        _ => Path::new("."),
    };
    if parent.is_dir() {
        Ok(parent)
    } else {
        Err(NoFolder(parent.to_path_buf()))
    }
}

/// Checks that an output file or directory can be written there.
pub fn check_out_target(path: &Path, kind: Target) -> Result<(), CliError> {
    check_target(path, kind).map_err(|why| {
        CliError::Input(format!(
            "--out = {}: cannot write there: {why}",
            escape::path(path)
        ))
    })
}

impl From<RenderError> for CliError {
    fn from(e: RenderError) -> Self {
        match e {
            RenderError::NoAdapter(_) | RenderError::Size(_) | RenderError::Backend(_) => {
                CliError::Input(e.to_string())
            }
            other => CliError::Failure(other.to_string()),
        }
    }
}

/// The camera `peri render` draws a built scene with: `preset`, framing the robot and its path
/// in an image of `size` pixels.
pub fn camera(
    preset: CameraPreset,
    data: &SceneData,
    state: &SceneState,
    size: (u32, u32),
) -> Camera {
    Camera::framing(
        preset,
        &data.view_bounds(state),
        size.0 as f32 / size.1 as f32,
    )
}

/// The scene servo angles or a gait step describe (neither: the robot at rest).
pub fn motion_scene(
    motion: &MotionArgs,
    step: usize,
    p: &Params,
    robot: &Robot,
    ghost: bool,
) -> Result<SceneState, CliError> {
    Ok(match (motion.preset, motion.angles(p)?) {
        (Some(g), _) => {
            if step > GAIT_STEPS {
                return Err(CliError::Input(format!(
                    "--step = {step}: allowed 0..={GAIT_STEPS}"
                )));
            }
            gait_scene(robot, g, step, ghost)?
        }
        (None, Some((l, r))) => pose_scene(robot, l, r, ghost)?,
        _ => gait_scene(robot, Gait::Forward, 0, ghost)?,
    })
}

pub fn run(a: &Args, p: &Params) -> CliResult {
    let (w, h) = parse_size(&a.size)?;
    crate::render::context::backends_from_env()?;
    check_out(&a.out, &["png"])?;
    let robot = Robot::new(p);
    let state = motion_scene(&a.motion, a.step, p, &robot, a.ghost)?;
    let mut data = SceneData::default();
    let options = SceneOptions {
        links: a.links,
        ..SceneOptions::default()
    };
    build_with(&state, &options, &mut data);
    let camera = camera(a.camera, &data, &state, (w, h));
    let mut gpu = Headless::new(w, h)?;
    err_line(format_args!("adapter: {}", gpu.ctx.describe()));
    let mut rgba = gpu.render(&data, &camera)?;
    record::overlay::scale_label(&mut rgba, w, h, &data, &camera);
    // The error names the target and why it could not be written.
    record::png::save(&a.out, w, h, &rgba)
        .map_err(|e| CliError::Input(format!("--out = {}: {e}", escape::path(&a.out))))?;
    err_line(format_args!(
        "wrote {} ({w}x{h}, {} camera)",
        escape::path(&a.out),
        a.camera.name()
    ));
    Ok(())
}
