//! The `peri` command line: one file per subcommand, all on the same model.

pub mod cell;
pub mod export;
pub mod figures;
pub mod fit;
pub mod gait;
pub mod input;
pub mod loop_cmd;
pub mod map;
pub mod output;
pub mod plan;
pub mod pose;
pub mod record;
pub mod render;
pub mod report;
pub mod robust;
pub mod summary;
pub mod sweep;
pub mod trace;
pub mod validate;

use crate::model::params::Params;
use crate::model::robot::Gait;
use crate::model::timeline::Cycles;
use clap::{Parser, Subcommand, ValueEnum};
use std::path::PathBuf;

/// A failed command: bad input (exit 2) or a failure of the model itself (exit 1).
#[derive(Debug, thiserror::Error)]
pub enum CliError {
    #[error("{0}")]
    Input(String),
    #[error("{0}")]
    Failure(String),
}

impl CliError {
    pub fn exit_code(&self) -> i32 {
        match self {
            CliError::Input(_) => 2,
            CliError::Failure(_) => 1,
        }
    }
}

impl From<crate::model::params::ParamError> for CliError {
    fn from(e: crate::model::params::ParamError) -> Self {
        CliError::Input(e.to_string())
    }
}

impl From<crate::model::validate::MeasurementError> for CliError {
    fn from(e: crate::model::validate::MeasurementError) -> Self {
        CliError::Input(e.to_string())
    }
}

impl From<crate::model::tower::TowerError> for CliError {
    /// Every model failure is about the input: the parameters were valid, but the move they
    /// describe ran out of its work budget, or a servo target is out of range. The message
    /// names the parameters to change.
    fn from(e: crate::model::tower::TowerError) -> Self {
        CliError::Input(e.to_string())
    }
}

pub type CliResult = Result<(), CliError>;

/// Output format of tabular and object results.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum Format {
    Json,
    Csv,
    /// Figures only (`peri figures`).
    Svg,
    /// Figures only (`peri figures`).
    Png,
    /// `peri export` only: the flat crease pattern.
    PatternSvg,
    /// `peri export` only: crease pattern and folded form (FOLD 1.2).
    Fold,
    /// `peri export` only: the posed robot as a Wavefront OBJ mesh.
    Obj,
    /// `peri export` only: the posed robot as a binary STL mesh.
    Stl,
}

/// The name of a format as typed.
pub fn format_name(f: Format) -> &'static str {
    match f {
        Format::Json => "json",
        Format::Csv => "csv",
        Format::Svg => "svg",
        Format::Png => "png",
        Format::PatternSvg => "pattern-svg",
        Format::Fold => "fold",
        Format::Obj => "obj",
        Format::Stl => "stl",
    }
}

/// What to move: both servos from rest to fixed angles, or a Table-1 gait.
#[derive(Debug, clap::Args)]
pub struct MotionArgs {
    /// Left servo angle, degrees (with --phi-r): both servos from rest to these angles.
    #[arg(
        long,
        value_name = "DEG",
        allow_hyphen_values = true,
        requires = "phi_r",
        conflicts_with = "preset"
    )]
    pub phi_l: Option<f64>,
    /// Right servo angle, degrees.
    #[arg(
        long,
        value_name = "DEG",
        allow_hyphen_values = true,
        requires = "phi_l"
    )]
    pub phi_r: Option<f64>,
    /// A Table-1 gait (stop-and-stare) instead of servo angles.
    #[arg(long, value_enum)]
    pub preset: Option<Gait>,
}

impl MotionArgs {
    /// The servo targets (rad), checked against the tower's range, if angles were given.
    pub fn angles(&self, params: &Params) -> Result<Option<(f64, f64)>, CliError> {
        match (self.phi_l, self.phi_r) {
            (Some(l), Some(r)) => Ok(Some((
                servo_angle("--phi-l", l, params)?,
                servo_angle("--phi-r", r, params)?,
            ))),
            _ => Ok(None),
        }
    }
}

/// Peri Studio: the model of the Peri origami crawling robot.
#[derive(Debug, Parser)]
#[command(name = "peri", version, about, propagate_version = true)]
pub struct Cli {
    /// Parameter file (TOML) read over the built-in defaults.
    #[arg(long, global = true, value_name = "FILE")]
    pub params: Option<PathBuf>,
    /// A design link (a URL or its `#…` fragment, as the window's "Copy link" and the browser
    /// make): its parameters instead of --params, and in the window its servo angles, gait and
    /// camera.
    #[arg(long, global = true, value_name = "URL", conflicts_with = "params")]
    pub link: Option<String>,
    /// Override one parameter, e.g. --set feet.mu=0.4 (repeatable; applied after --params).
    #[arg(long = "set", global = true, value_name = "SECTION.KEY=VALUE")]
    pub sets: Vec<String>,
    /// Output format: json (the default) or csv; `peri figures` writes svg (its default), png
    /// or csv; `peri export` writes pattern-svg, fold, obj or stl.
    #[arg(long, global = true, value_enum)]
    pub format: Option<Format>,
    /// Without a subcommand, opens the Peri Studio window (without a display: the overview of
    /// `peri summary`).
    #[command(subcommand)]
    pub command: Option<Command>,
}

#[derive(Debug, Subcommand)]
pub enum Command {
    /// An overview of the current design: cell, gaits, design metrics.
    Summary,
    /// Kresling cell: stable states, derived sizes and the free-twist force curve.
    Cell(cell::Args),
    /// Drive both servos from rest to fixed angles: dynamic and kinematic poses.
    Pose(pose::Args),
    /// A Table-1 gait step by step (stop-and-stare), or its crawl over N cycles.
    Gait(gait::Args),
    /// Dense time history of one move or of a whole gait.
    Trace(trace::Args),
    /// Solve the vector loop for given link lengths.
    Loop(loop_cmd::Args),
    /// Forward locomotion and turning over a grid of two parameters, Pareto-optimal designs
    /// marked.
    ///
    /// A design whose left gait does not turn has a null (JSON) or empty (CSV) `radius_mm`.
    Map(map::Args),
    /// Export the design: its crease pattern to print or cut (SVG), crease pattern and folded
    /// form (FOLD), or the posed robot as a mesh (OBJ, STL).
    Export(export::Args),
    /// Write the figures of the design (the paper's and more) as SVG, PNG or CSV files.
    Figures(figures::Args),
    /// Sweep one parameter: forward locomotion, turning curvature, Pareto front.
    ///
    /// A design whose left gait does not turn has no finite turning radius: its `radius_mm` is
    /// null (JSON) or empty (CSV), and its curvature 0.
    Sweep(sweep::Args),
    /// One design as built: D, ψ and κ over its fabrication tolerances (mean, σ, P10/P50/P90
    /// with standard errors), and how likely each cell is to snap within its step, a tower to
    /// stall and the loop to stay open.
    ///
    /// The samples are scrambled Sobol points of the design's tolerances (its [tolerance]
    /// table, or --set tolerance.SECTION.KEY=10%), the same on every machine for one --seed.
    Robust(robust::Args),
    /// Compare both models with measured front-plate positions.
    Validate(validate::Args),
    /// Fit free parameters (default k_t and y0) to measured front-plate positions.
    ///
    /// Levenberg–Marquardt from the best of a grid of starts; prints each fitted value with
    /// its standard error, their correlations, the errors at every measurement before and
    /// after, and with --out writes the fitted design as a parameter file.
    Fit(fit::Args),
    /// Write the reproduction report: each claim of the paper, this model's figure and
    /// numbers, and whether the model reproduces it (Markdown, with its figures as SVG).
    Report(report::Args),
    /// The crawl cycle that turns with a given radius (or heading per cycle) with the most
    /// forward travel, from a table of cycles over the servo range (docs/model.md §14).
    Inverse(plan::InverseArgs),
    /// Plan a crawl to a goal pose around obstacles: the fewest cycles, each a primitive of
    /// the design; writes the plan (--out) and the servo schedule a controller plays
    /// (--schedule-out).
    Plan(plan::PlanArgs),
    /// Simulate a servo schedule (as `peri plan --schedule-out` writes it) with the dynamic
    /// model: the body's pose after each cycle.
    Crawl(plan::CrawlArgs),
    /// Render one frame of the robot in 3D to a PNG (no window needed).
    Render(render::Args),
    /// Record crawl cycles as an animated GIF, a PNG sequence or an MP4 video.
    Record(record::Args),
    /// Times the dynamic+kinematic gait computation (for benchmarks).
    #[command(hide = true)]
    TimeGait(gait::TimeArgs),
}

impl Cli {
    /// The design link given, read.
    pub fn link(&self) -> Result<Option<crate::link::Link>, CliError> {
        self.link
            .as_deref()
            .map(|url| crate::link::parse(url).map_err(|e| CliError::Input(format!("--link: {e}"))))
            .transpose()
    }

    /// Loads the parameters named by --params (or --link) and --set.
    pub fn load_params(&self) -> Result<Params, CliError> {
        if let Some(link) = self.link()? {
            let mut sets = crate::link::changed_parameters(&link.params);
            sets.extend(self.sets.iter().cloned());
            return Ok(Params::load(None, &sets)?);
        }
        let text = match &self.params {
            Some(path) => Some(input::read_text("--params", path)?),
            None => None,
        };
        let name = self
            .params
            .as_ref()
            .map(|p| crate::escape::path(p))
            .unwrap_or_default();
        Ok(Params::load(
            text.as_deref().map(|t| (name.as_str(), t)),
            &self.sets,
        )?)
    }
}

/// Checks a finite number from the command line.
pub fn finite(flag: &str, v: f64) -> Result<f64, CliError> {
    if v.is_finite() {
        Ok(v)
    } else {
        Err(CliError::Input(format!(
            "{flag} = {v}: expected a finite number"
        )))
    }
}

/// Why `--cycles` was refused (clap puts the flag and the value before it).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum CyclesArgError {
    #[error("expected a whole number, {}", Cycles::allowed())]
    NotWhole,
    #[error("{}", Cycles::allowed())]
    Range,
}

/// `--cycles N` as the command line reads it: a whole number in the one number syntax
/// ([`crate::model::number`]) that [`Cycles`] allows. A refusal is clap's, naming the flag and
/// the value, with exit code 2 like any other bad argument.
pub fn cycles_arg(s: &str) -> Result<Cycles, CyclesArgError> {
    let n = crate::model::number::parse_whole(s).map_err(|_| CyclesArgError::NotWhole)?;
    if !(0.0..=u64::MAX as f64).contains(&n) {
        return Err(CyclesArgError::Range);
    }
    Cycles::try_from(n as u64).map_err(|_| CyclesArgError::Range)
}

/// Checks a servo angle in degrees against the tower's range and converts it to radians.
pub fn servo_angle(flag: &str, deg: f64, params: &Params) -> Result<f64, CliError> {
    crate::model::robot::Robot::new(params)
        .servo_rad(flag, deg)
        .map_err(|e| CliError::Input(e.to_string()))
}

/// Runs the parsed command.
pub fn run(cli: &Cli) -> CliResult {
    let params = cli.load_params()?;
    let out = &mut output::Stdout(std::io::stdout().lock());
    run_command(cli, &params, out)?;
    std::io::Write::flush(out).map_err(|e| CliError::Failure(format!("cannot write output: {e}")))
}

fn run_command(cli: &Cli, params: &Params, out: &mut impl std::io::Write) -> CliResult {
    let Some(command) = &cli.command else {
        return window(params, cli.link()?, out);
    };
    if let Command::Export(a) = command {
        return export::run(a, params, cli.format);
    }
    let format = match (cli.format, command) {
        (Some(_), Command::Report(_)) => {
            return Err(CliError::Input(
                "--format: `peri report` writes Markdown with SVG figures; it takes no --format"
                    .into(),
            ));
        }
        (Some(f @ (Format::PatternSvg | Format::Fold | Format::Obj | Format::Stl)), _) => {
            return Err(CliError::Input(format!(
                "--format = {}: only `peri export` writes it; this command writes {}",
                format_name(f),
                if matches!(command, Command::Figures(_)) {
                    "svg, png or csv"
                } else {
                    "json or csv"
                }
            )));
        }
        (Some(f), Command::Figures(_)) => f,
        (None, Command::Figures(_)) => Format::Svg,
        (Some(f @ (Format::Svg | Format::Png)), _) => {
            return Err(CliError::Input(format!(
                "--format = {}: only `peri figures` writes images; this command writes json or csv",
                format_name(f)
            )));
        }
        (f, _) => f.unwrap_or(Format::Json),
    };
    match command {
        Command::Summary => summary::run(params, out),
        Command::Cell(a) => cell::run(a, params, format, out),
        Command::Pose(a) => pose::run(a, params, format, out),
        Command::Gait(a) => gait::run(a, params, format, out),
        Command::Trace(a) => trace::run(a, params, format, out),
        Command::Loop(a) => loop_cmd::run(a, params, format, out),
        Command::Sweep(a) => sweep::run(a, params, format, out),
        Command::Robust(a) => robust::run(a, params, format, out),
        Command::Validate(a) => validate::run(a, params, format, out),
        Command::Fit(a) => fit::run(a, params, format, out),
        Command::Map(a) => map::run(a, params, format, out),
        Command::Inverse(a) => plan::run_inverse(a, params, format, out),
        Command::Plan(a) => plan::run_plan(a, params, format, out),
        Command::Crawl(a) => plan::run_crawl(a, params, format, out),
        Command::Figures(a) => figures::run(a, params, format),
        Command::Export(_) => Ok(()),
        Command::Report(a) => report::run(a, params),
        Command::Render(a) => render::run(a, params),
        Command::Record(a) => record::run(a, params),
        Command::TimeGait(a) => gait::time(a, params, out),
    }
}

/// `peri` alone: the window; without a display, one line saying so and the overview.
fn window(
    params: &Params,
    link: Option<crate::link::Link>,
    out: &mut impl std::io::Write,
) -> CliResult {
    match crate::desktop::run(params.clone(), link) {
        Ok(()) => Ok(()),
        Err(crate::desktop::WindowError::NoDisplay(why)) => {
            output::err_line(format_args!(
                "peri: {why}, so no window; `peri render` and `peri record` draw without one. \
                 The design (as `peri summary` prints it):"
            ));
            summary::run(params, out)
        }
        Err(e) => Err(CliError::Input(format!("cannot open the window: {e}"))),
    }
}

/// The exit codes of every subcommand, as README.md's table gives them:
///
/// | code | meaning |
/// |---|---|
/// | 0 | done: every output written whole |
/// | 1 | the run failed after its input was accepted: an output could not be written (disk full, a device error, stdout full), a drawing or a computation failed or was cancelled; no partial output is left |
/// | 2 | the input was refused before any work: an argument, a parameter file, a value, a CSV, or an output target that cannot be written there (a missing folder, no permission, a FIFO or device, an existing report folder) |
/// | 128 + N | stopped by signal N: 130 (Ctrl+C, SIGINT), 143 (SIGTERM), 129 (SIGHUP); temporaries removed, and stderr says what, if anything, was written whole |
/// | 141 | stdout's reader went away (`peri … \| head -1`), as a process killed by SIGPIPE ends |
pub const EXIT_CODES: &str = "0 done, 1 failed, 2 input refused, 128+N signal N, 141 stdout closed";

/// Exit status when stdout's reader went away (`peri … | head -1`): quietly, as a program
/// killed by SIGPIPE would end (128 + 13), so that a pipeline with `pipefail` still sees that
/// the output was cut short. (Rust ignores SIGPIPE, so the write fails instead.)
pub const EXIT_BROKEN_PIPE: i32 = 141;

/// Entry point of the binary: parses, runs and maps errors to exit codes.
pub fn main() -> i32 {
    let cli = match Cli::try_parse() {
        Ok(c) => c,
        Err(e) => {
            if !e.use_stderr() {
                // --help and --version, on stdout, whose failure is a failure like any other
                // output's (clap's own print ignores it).
                let mut out = output::Stdout(std::io::stdout().lock());
                let written =
                    std::io::Write::write_all(&mut out, e.render().to_string().as_bytes())
                        .and_then(|()| std::io::Write::flush(&mut out));
                return match written {
                    Ok(()) => 0,
                    Err(_) if output::stdout_closed() => EXIT_BROKEN_PIPE,
                    Err(err) => {
                        output::err_line(format_args!("error: cannot write output: {err}"));
                        1
                    }
                };
            }
            // Plain text, not clap's styled print: it echoes the bad argument as it was typed.
            let text = e.render().to_string();
            output::err_line(text.trim_end());
            return 2;
        }
    };
    match run(&cli) {
        Ok(()) => 0,
        Err(_) if output::stdout_closed() => EXIT_BROKEN_PIPE,
        Err(e) => {
            output::err_line(format_args!("error: {e}"));
            e.exit_code()
        }
    }
}
