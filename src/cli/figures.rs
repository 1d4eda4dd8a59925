//! `peri figures`: every figure of the design (or those named by --only) as SVG, PNG or CSV
//! files in a directory, one per figure, each written atomically.

use super::input::read_text;
use super::render::parse_size;
use super::{CliError, CliResult, Format};
use crate::figures::{FigureError, FigureId, FigureInputs, build, csv, file};
use crate::io::atomic::TempDir;
use crate::model::params::Params;
use crate::model::robot::Gait;
use crate::model::timeline::Cycles;
use crate::model::validate::parse_measurements;
use rayon::prelude::*;
use std::path::{Path, PathBuf};

#[derive(Debug, clap::Args)]
pub struct Args {
    /// Directory for the files (created if missing; files of the same names are replaced).
    #[arg(long, value_name = "DIR")]
    pub out: PathBuf,
    /// Only these figures, comma-separated (default: all).
    #[arg(long, value_name = "NAME,…", value_delimiter = ',')]
    pub only: Vec<String>,
    /// Measured front-plate positions for the validation and fit figures (the CSV `peri
    /// validate` reads).
    #[arg(long, value_name = "FILE.csv")]
    pub measurements: Option<PathBuf>,
    /// Gait of the expansion and torque figures.
    #[arg(long, value_enum, default_value = "forward")]
    pub gait: Gait,
    /// Servo angles marked on the turning map, degrees.
    #[arg(
        long,
        value_name = "DEG",
        default_value_t = 0.0,
        allow_hyphen_values = true
    )]
    pub phi_l: f64,
    #[arg(
        long,
        value_name = "DEG",
        default_value_t = 0.0,
        allow_hyphen_values = true
    )]
    pub phi_r: f64,
    #[arg(
        long,
        value_name = "N",
        default_value_t = crate::figures::build::FLOOR_PATH_CYCLES,
        value_parser = super::cycles_arg,
        help = format!("Crawl cycles of the floor path ({})", Cycles::allowed())
    )]
    pub cycles: Cycles,
    /// Parameter swept by the event audit figure `events` (`section.key`, a real parameter).
    #[arg(
        long,
        value_name = "KEY",
        default_value = "drive.stiffness_nmm_per_rad"
    )]
    pub events_key: String,
    /// Range of the event audit's sweep, A:B [default: the parameter's exploration range].
    #[arg(long, value_name = "A:B", allow_hyphen_values = true)]
    pub events_range: Option<String>,
    /// Designs of the event audit's sweep.
    #[arg(long, value_name = "N", default_value_t = crate::figures::build::SweepSpec::EVENT_STEPS)]
    pub events_steps: usize,
    /// Image size in pixels, WIDTHxHEIGHT (default: 620 px per panel by 500 px).
    #[arg(long, value_name = "WxH")]
    pub size: Option<String>,
    /// The Pareto figures, the design map and the turning map as built: each swept design's
    /// (each map cell's) statistic over its tolerances, for the fronts with P10–P90 bands and
    /// the front non-dominated in the statistic.
    #[command(flatten)]
    pub stat: super::robust::StatArgs,
}

/// The figures named by `--only`, checked.
pub fn selection(only: &[String]) -> Result<Vec<FigureId>, CliError> {
    if only.is_empty() {
        return Ok(FigureId::ALL.to_vec());
    }
    let names = || {
        FigureId::ALL
            .iter()
            .map(|f| f.name())
            .collect::<Vec<_>>()
            .join(", ")
    };
    let mut out: Vec<FigureId> = Vec::new();
    for name in only {
        let id = FigureId::from_name(name.trim()).ok_or_else(|| {
            CliError::Input(format!(
                "--only: {}: no such figure; the figures are {}",
                super::output::shown(name),
                names()
            ))
        })?;
        if !out.contains(&id) {
            out.push(id);
        }
    }
    Ok(out)
}

/// Where the figures go: an existing directory (or a link to one), whose files of the same
/// names are replaced, or a new directory in an existing one.
enum OutDir {
    Existing,
    New,
}

/// Checks the output directory, creating nothing.
fn check_dir(dir: &Path) -> Result<OutDir, CliError> {
    let shown = crate::escape::path(dir);
    let bad = |why: String| CliError::Input(format!("--out = {shown}: {why}"));
    match std::fs::symlink_metadata(dir) {
        Ok(m) if m.is_dir() => Ok(OutDir::Existing),
        Ok(m) if m.file_type().is_symlink() && dir.is_dir() => Ok(OutDir::Existing),
        Ok(_) => Err(bad("exists and is not a directory".into())),
        Err(_) => {
            super::render::existing_parent(dir).map_err(|e| bad(e.to_string()))?;
            Ok(OutDir::New)
        }
    }
}

pub fn run(a: &Args, p: &Params, format: Format) -> CliResult {
    let ext = match format {
        Format::Svg => "svg",
        Format::Png => "png",
        Format::Csv => "csv",
        f => {
            return Err(CliError::Input(format!(
                "--format = {}: figures are written as svg, png or csv",
                super::format_name(f)
            )));
        }
    };
    let ids = selection(&a.only)?;
    let size = a.size.as_deref().map(parse_size).transpose()?;
    if let Some((w, h)) = size
        && (w.min(h) < file::MIN_SIZE || w.max(h) > file::MAX_SIZE)
    {
        return Err(CliError::Input(format!(
            "--size = {w}x{h}: each side {}..={} pixels for a figure",
            file::MIN_SIZE,
            file::MAX_SIZE
        )));
    }
    let mut inputs = FigureInputs::new(p.clone());
    p.validate()?;
    inputs.phi_l_deg = a.phi_l;
    inputs.phi_r_deg = a.phi_r;
    super::servo_angle("--phi-l", a.phi_l, p)?;
    super::servo_angle("--phi-r", a.phi_r, p)?;
    inputs.gait = a.gait;
    let choice = a.stat.choice()?;
    if choice.stat.sampled() {
        // The work of the figures chosen, each bounded before any is drawn.
        let largest = ids
            .iter()
            .map(|id| match id {
                FigureId::DesignMap => inputs.map.steps.0 * inputs.map.steps.1,
                FigureId::ParetoBellows => inputs.bellows_sweep.steps + 1,
                FigureId::ParetoFriction => inputs.friction_sweep.steps + 1,
                _ => 1,
            })
            .max()
            .unwrap_or(1);
        let too_much = |e| CliError::Input(format!("--samples: {e}"));
        crate::model::robust::check_batch(largest, choice.samples).map_err(too_much)?;
        if ids.contains(&FigureId::TurningMap) {
            crate::model::robust::check_turning(
                inputs.turning_steps * inputs.turning_steps,
                choice.samples,
            )
            .map_err(too_much)?;
        }
    }
    inputs.stat = crate::model::robust::StatSpec {
        stat: choice.stat,
        samples: choice.samples,
        seed: choice.seed,
    };
    inputs.cycles = a.cycles.get();
    inputs.events_sweep = crate::figures::build::SweepSpec {
        key: a.events_key.clone(),
        range: match &a.events_range {
            Some(r) => super::map::range("--events-range", r)?,
            None => crate::figures::axes::explored(&a.events_key),
        },
        steps: a.events_steps,
    };
    if let Some(path) = &a.measurements {
        let text = read_text("--measurements", path)?;
        inputs.measurements = Some(parse_measurements(&crate::escape::path(path), &text)?);
    }
    // Every figure is drawn into a temporary directory first, then moved into place as one
    // step: an interruption or a failure leaves none of them (and says so), never some.
    let out_dir = check_dir(&a.out)?;
    let write_err = |e: std::io::Error| super::output::write_error("--out", &a.out, e);
    let tmp = match out_dir {
        OutDir::Existing => TempDir::inside(&a.out, "figures"),
        OutDir::New => TempDir::beside(&a.out),
    }
    .map_err(write_err)?;
    let bar = indicatif::ProgressBar::new(ids.len() as u64);
    bar.set_style(
        indicatif::ProgressStyle::with_template("{prefix} [{bar:40}] {pos}/{len} {msg}")
            .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
    );
    bar.set_prefix("figures");
    let never = || false;
    let results: Vec<Result<PathBuf, CliError>> = ids
        .par_iter()
        .map(|&id| {
            let fig = build(id, &inputs, &never).map_err(|e| figure_error(id, e))?;
            let body: Vec<u8> = match format {
                Format::Svg => file::svg(&fig, size.unwrap_or_else(|| file::default_size(&fig)))
                    .map_err(|e| CliError::Failure(format!("{}: cannot draw: {e}", id.name())))?
                    .into_bytes(),
                Format::Png => file::png(&fig, size.unwrap_or_else(|| file::default_size(&fig)))
                    .map_err(|e| CliError::Failure(format!("{}: cannot draw: {e}", id.name())))?,
                _ => csv::to_string(&fig).into_bytes(),
            };
            let name = format!("{}.{ext}", id.name());
            std::fs::write(tmp.path().join(&name), &body)
                .map_err(|e| super::output::write_error("--out", &a.out.join(&name), e))?;
            bar.inc(1);
            bar.set_message(id.name());
            Ok(a.out.join(name))
        })
        .collect();
    bar.finish_and_clear();
    for r in results {
        r?;
    }
    let written = match out_dir {
        OutDir::Existing => tmp.move_files_into(&a.out).map_err(write_err)?.len(),
        OutDir::New => {
            tmp.persist(&a.out).map_err(write_err)?;
            ids.len()
        }
    };
    super::output::err_line(format_args!(
        "wrote {written} figure{} ({ext}) to {}",
        if written == 1 { "" } else { "s" },
        crate::escape::path(&a.out)
    ));
    Ok(())
}

/// A figure's error as the CLI says it: spec fields become flags.
fn figure_error(id: FigureId, e: FigureError) -> CliError {
    // The event audit's sweep fields are its flags here.
    if let FigureError::Input { message, fields } = &e
        && id == FigureId::Events
        && let Some((field, flag)) = fields.first().and_then(|f| {
            let flag = match f.as_str() {
                "key" => "--events-key",
                "range" => "--events-range",
                "steps" => "--events-steps",
                _ => return None,
            };
            Some((f, flag))
        })
    {
        let rest = message.strip_prefix(field.as_str()).unwrap_or(message);
        return CliError::Input(format!("{}: {flag}{rest}", id.name()));
    }
    CliError::Input(format!("{}: {e}", id.name()))
}
