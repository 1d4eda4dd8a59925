//! `peri export`: the crease pattern (SVG, FOLD) or the posed robot's mesh (OBJ, STL).

use super::render::{check_out, check_out_target, motion_scene};
use super::{CliError, CliResult, Format, MotionArgs};
use crate::escape;
use crate::export::{
    ExportFormat, Palette, Paper, description, export_files, servo_pose, sheet_path,
};
use crate::io::atomic::Target;
use crate::model::params::{Params, fmt_num};
use crate::model::robot::{GAIT_STEPS, Robot};
use std::path::PathBuf;

#[derive(Debug, clap::Args)]
pub struct Args {
    /// Servo angles (a move from rest), or a gait with --step; neither means the robot at rest
    /// (every cell folded).
    #[command(flatten)]
    pub motion: MotionArgs,
    /// Step of the gait, 0..=4.
    #[arg(long, value_name = "K", default_value_t = GAIT_STEPS, requires = "preset")]
    pub step: usize,
    /// Line colours of the crease pattern (pattern-svg only; default origami-simulator).
    #[arg(long, value_enum)]
    pub palette: Option<Palette>,
    /// Paper the print palette lays the pattern out on, 10 mm margins (--palette print only;
    /// default a4). A pattern that needs more than one sheet is written one file a sheet:
    /// FILE, then FILE-2.svg, FILE-3.svg, … beside it.
    #[arg(long, value_enum)]
    pub paper: Option<Paper>,
    /// Output file: .svg (pattern-svg), .fold, .obj or .stl. Without --format, its extension
    /// says what to write.
    #[arg(long, value_name = "FILE")]
    pub out: PathBuf,
}

/// The export format of a global --format, if it is one.
pub fn export_format(f: Format) -> Option<ExportFormat> {
    match f {
        Format::PatternSvg => Some(ExportFormat::PatternSvg),
        Format::Fold => Some(ExportFormat::Fold),
        Format::Obj => Some(ExportFormat::Obj),
        Format::Stl => Some(ExportFormat::Stl),
        _ => None,
    }
}

pub fn run(a: &Args, p: &Params, format: Option<Format>) -> CliResult {
    let ext = a
        .out
        .extension()
        .and_then(|e| e.to_str())
        .map(str::to_ascii_lowercase);
    let format = match format {
        Some(f) => export_format(f).ok_or_else(|| {
            CliError::Input(format!(
                "--format = {}: `peri export` writes pattern-svg, fold, obj or stl",
                super::format_name(f)
            ))
        })?,
        None => ExportFormat::ALL
            .into_iter()
            .find(|f| ext.as_deref() == Some(f.extension()))
            .ok_or_else(|| {
                CliError::Input(format!(
                    "--out = {}: give --format pattern-svg|fold|obj|stl, or a file ending in \
                     .svg, .fold, .obj or .stl",
                    escape::path(&a.out)
                ))
            })?,
    };
    if a.palette.is_some() && format != ExportFormat::PatternSvg {
        return Err(CliError::Input(format!(
            "--palette: only --format pattern-svg has line colours, not {}",
            format.name()
        )));
    }
    let palette = a.palette.unwrap_or(Palette::OrigamiSimulator);
    if let Some(paper) = a.paper {
        if format != ExportFormat::PatternSvg {
            return Err(CliError::Input(format!(
                "--paper = {}: only --format pattern-svg with --palette print is laid out on \
                 paper, not {}",
                paper.name(),
                format.name()
            )));
        }
        if palette != Palette::Print {
            return Err(CliError::Input(format!(
                "--paper = {}: only --palette print is laid out on paper; Origami Simulator's \
                 palette is one sheet at true size, to import",
                paper.name()
            )));
        }
    }
    check_out(&a.out, &[format.extension()])?;
    let robot = Robot::new(p);
    let state = motion_scene(&a.motion, a.step, p, &robot, false)?;
    let pose = match (a.motion.preset, a.motion.phi_l, a.motion.phi_r) {
        (Some(g), _, _) => {
            let (l, r) = g.step_deg(a.step);
            format!(
                "{} gait step {} (φL = {}°, φR = {}°)",
                g.name(),
                a.step,
                fmt_num(l),
                fmt_num(r)
            )
        }
        (None, Some(l), Some(r)) => servo_pose([l, r]),
        _ => servo_pose([0.0; 2]),
    };
    let out = export_files(
        format,
        palette,
        a.paper.unwrap_or_default(),
        &robot,
        &state.robot,
        &description(p, &pose),
    );
    let n = out.files.len();
    let paths: Vec<PathBuf> = (0..n).map(|k| sheet_path(&a.out, k)).collect();
    // Every sheet's place is checked before the first is written.
    for path in &paths[1..] {
        check_out_target(path, Target::File)?;
    }
    for (k, (path, bytes)) in paths.iter().zip(&out.files).enumerate() {
        crate::io::write_atomic(path, bytes)
            .map_err(|e| super::output::write_error("--out", path, e))?;
        let sheet = if n > 1 {
            format!(", sheet {} of {n}", k + 1)
        } else {
            String::new()
        };
        super::output::err_line(format_args!(
            "wrote {} ({}{sheet}, {} bytes)",
            escape::path(path),
            format.describe(),
            bytes.len()
        ));
    }
    for w in &out.warnings {
        super::output::err_line(format_args!("warning: {}: {w}", escape::path(&a.out)));
    }
    Ok(())
}
