//! Every side effect the UI asks for, as one enum, carried out in one place
//! ([`Studio::execute`]) after the panels have been laid out: files through the
//! [`super::platform::Platform`], the GPU and the event loop through the window.

use super::platform::{Content, DialogKind, Event, FitJob, FittedDesign};
use super::state::{FitReading, Saving, Status};
use super::studio::Studio;
use crate::figures::{FigureId, csv, file};
use crate::model::params::Params;
use std::path::PathBuf;

/// A figure file format.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FigureFormat {
    Svg,
    Png,
    Csv,
}

impl FigureFormat {
    pub const ALL: [FigureFormat; 3] = [FigureFormat::Svg, FigureFormat::Png, FigureFormat::Csv];

    pub fn extension(self) -> &'static str {
        match self {
            FigureFormat::Svg => "svg",
            FigureFormat::Png => "png",
            FigureFormat::Csv => "csv",
        }
    }
}

/// Something the UI wants done.
#[derive(Debug, Clone, PartialEq)]
pub enum Command {
    /// Read the parameter file at this path over the defaults (as `peri --params`).
    Open(String),
    /// Write the parameters to this path, with a header comment.
    Save(String),
    /// The desktop's file dialog, to open or to save.
    Dialog(DialogKind),
    /// Every parameter back to the built-in defaults (undoable).
    ResetDefaults,
    /// Record the current gait with the form's settings.
    StartRecording,
    CancelRecording,
    /// Save the 3D view as a PNG named after the local time.
    Screenshot,
    /// Load parameters and servo angles (a point of a plot), keeping the design before for
    /// one step of undo.
    LoadDesign {
        params: Params,
        phi_deg: [f64; 2],
        what: String,
    },
    Undo,
    /// Copy the design's link to the clipboard (at the end of the frame).
    CopyLink,
    /// Close the window: asks first when the design is unsaved.
    Close,
    /// Close without asking.
    Quit,
    /// Fit the free parameters (comma-separated `section.key`) of the design to the
    /// measurement CSV at this path, as `peri fit` does; the fitted design loads (undoable).
    Fit {
        measurements: String,
        free: String,
        /// The measurements' noise as typed, mm; empty: estimated from the measurements.
        noise: String,
    },
    CancelFit,
    /// Export the current design and servo pose (`peri export`).
    Export {
        format: crate::export::ExportFormat,
        palette: crate::export::Palette,
        path: String,
    },
    /// Write the figure shown as a file.
    SaveFigure {
        id: FigureId,
        format: FigureFormat,
        path: String,
    },
    /// Something asked for that the form refused (the form shows why): said in the status bar.
    Refuse(String),
    /// Crawl one more cycle of the drive, turning by this much (0 straight, k > 0 the k-th
    /// turn left, k < 0 right), at once.
    Drive(i32),
    /// Take back the last cycle driven.
    UndoDrive,
    /// Write the route shown (plan or drive) as a plan file, as `peri plan --out` does.
    SavePlan(String),
    /// Read a plan file: its goal, obstacles and cycles.
    OpenPlan(String),
    /// Write the route's servo schedule, as `peri plan --schedule-out` does.
    SaveSchedule(String),
}

/// Why the bytes of a file to write could not be made.
#[derive(Debug, thiserror::Error)]
pub enum ContentError {
    #[error("cannot export this pose: {0}")]
    Pose(#[from] crate::model::tower::TowerError),
    /// A sheet after the first of a print pattern (numbered from 1) could not be written.
    #[error("cannot write sheet {sheet} of the pattern: {source}")]
    Sheet {
        sheet: usize,
        source: std::io::Error,
    },
    #[error("cannot encode the screenshot: {0}")]
    Screenshot(std::io::Error),
    #[error("cannot write the schedule: {0}")]
    Schedule(String),
    #[error("cannot draw {figure}: {source}")]
    Draw {
        figure: &'static str,
        source: crate::figures::file::DrawError,
    },
}

/// What only the window can do (it owns the GPU and the event loop).
#[derive(Debug, Clone, PartialEq)]
pub enum WindowRequest {
    /// Save the 3D view at its current size as a PNG.
    Screenshot(PathBuf),
    /// Close the window.
    Quit,
}

impl Studio {
    /// Carries out one command.
    pub fn execute(&mut self, cmd: Command) {
        match cmd {
            Command::Open(path) => {
                let path = PathBuf::from(path.trim());
                self.jobs.file_busy = Some(format!("opening {}…", path.display()));
                self.platform.read(path);
            }
            Command::Save(path) => {
                let path = PathBuf::from(path.trim());
                let stamp = self.platform.local_time().shown();
                let text = crate::io::design_header(&stamp) + &self.design.params.to_toml_string();
                self.jobs.file_busy = Some(format!("saving {}…", path.display()));
                self.jobs.saving = Some(Saving {
                    path: path.clone(),
                    params: self.design.params.clone(),
                });
                self.platform
                    .write(path, Box::new(move || Ok(text.into_bytes())));
            }
            Command::Dialog(kind) => {
                let current = self.design.file_path.clone();
                if !self.platform.dialog(kind, &current) {
                    self.say(Status::error("a file dialog is open already"));
                }
            }
            Command::ResetDefaults => {
                let phi = self.design.phi_deg;
                self.design
                    .load(Params::defaults(), phi, "reset to the defaults");
                self.say(Status::info(
                    "parameters reset to the defaults (Ctrl+Z: undo)",
                ));
            }
            Command::StartRecording => self.start_recording(),
            Command::CancelRecording => self.platform.cancel_recording(),
            Command::Screenshot => {
                let stamp = self.platform.local_time().stamp();
                let path = self.screenshot_path(&stamp);
                self.window.push(WindowRequest::Screenshot(path));
            }
            Command::LoadDesign {
                params,
                phi_deg,
                what,
            } => {
                self.design.load(params, phi_deg, what.clone());
                self.say(Status::info(format!("loaded {what} (Ctrl+Z: undo)")));
            }
            Command::Undo => match self.design.undo() {
                Some(what) => self.say(Status::info(format!("undone: {what}"))),
                None => self.say(Status::info("nothing to undo")),
            },
            Command::Close => {
                if self.design.unsaved() {
                    self.view.confirm_close = true;
                    self.view.close_error = None;
                } else {
                    self.window.push(WindowRequest::Quit);
                }
            }
            Command::Quit => self.window.push(WindowRequest::Quit),
            Command::CopyLink => {
                let link = self.link();
                self.say(Status::info(format!("link copied: {link}")));
                self.clipboard = Some(link);
            }
            Command::SaveFigure { id, format, path } => self.save_figure(id, format, path),
            Command::Refuse(why) => self.say(Status::error(why)),
            Command::Drive(turn) => self.drive_cycle(turn),
            Command::UndoDrive => self.undo_drive(),
            Command::SavePlan(path) => self.save_plan(path),
            Command::OpenPlan(path) => {
                let path = PathBuf::from(path.trim());
                self.jobs.file_busy = Some(format!("opening {}…", path.display()));
                self.jobs.plan_reading = Some(path.clone());
                self.platform.read(path);
            }
            Command::SaveSchedule(path) => self.save_schedule(path),
            Command::Fit {
                measurements,
                free,
                noise,
            } => self.start_fit(&measurements, &free, &noise),
            Command::CancelFit => self.platform.cancel_fit(),
            Command::Export {
                format,
                palette,
                path,
            } => {
                let path = PathBuf::from(path.trim());
                let (params, phi) = (self.design.params.clone(), self.design.phi_deg);
                self.jobs.file_busy = Some(format!("exporting {}…", path.display()));
                // Posed and written off the UI thread (a pose takes a tower run or two).
                let target = path.clone();
                self.platform.write(
                    path,
                    Box::new(move || {
                        let files = crate::export::servo_files(
                            format,
                            palette,
                            Default::default(),
                            &params,
                            phi,
                        )?;
                        // Sheet 1 goes where the platform writes; the sheets after it (a
                        // print pattern on paper) beside it, as `peri export` names them.
                        let mut sheets = files.files.into_iter();
                        let first = sheets.next().unwrap_or_default();
                        for (k, bytes) in sheets.enumerate() {
                            let extra = crate::export::sheet_path(&target, k + 1);
                            crate::io::write_atomic(&extra, &bytes).map_err(|source| {
                                ContentError::Sheet {
                                    sheet: k + 2,
                                    source,
                                }
                            })?;
                        }
                        Ok(first)
                    }),
                );
            }
        }
    }

    /// Checks the free parameters, then reads the measurements (the fit starts when they are
    /// read).
    fn start_fit(&mut self, measurements: &str, free: &str, noise: &str) {
        let names: Vec<&str> = free.split(',').collect();
        if let Err(e) = crate::model::fit::free_parameters(&names) {
            self.fit_failed(format!("cannot fit: free parameters {free:?}: {e}"));
            return;
        }
        let noise_mm = match fit_noise(noise) {
            Ok(n) => n,
            Err(why) => return self.fit_failed(format!("cannot fit: {why}")),
        };
        if self.platform.fitting().is_some() || self.jobs.fit_reading.is_some() {
            self.say(Status::error("a fit is in progress"));
            return;
        }
        let path = PathBuf::from(measurements.trim());
        let names = names.iter().map(|n| n.trim().to_string()).collect();
        self.jobs.fit_reading = Some(FitReading {
            path: path.clone(),
            free: names,
            noise_mm,
        });
        self.jobs.file_busy = Some(format!("reading {}…", path.display()));
        self.platform.read(path);
    }

    fn fit_failed(&mut self, message: String) {
        self.forms.fit.last = Some(Status::error(message.clone()));
        self.say(Status::error(message));
    }

    /// Takes what the platform finished.
    pub fn handle(&mut self, event: Event) {
        match event {
            Event::Read { path, result } if self.jobs.plan_reading.as_ref() == Some(&path) => {
                self.jobs.file_busy = None;
                self.jobs.plan_reading = None;
                match result {
                    Ok(text) => self.plan_opened(&path, &text),
                    Err(e) => self.say(Status::error(format!(
                        "cannot open {}: {e}",
                        path.display()
                    ))),
                }
            }
            Event::Read { path, result }
                if self
                    .jobs
                    .fit_reading
                    .as_ref()
                    .is_some_and(|r| r.path == path) =>
            {
                self.jobs.file_busy = None;
                let (free, noise_mm) = self
                    .jobs
                    .fit_reading
                    .take()
                    .map(|r| (r.free, r.noise_mm))
                    .unwrap_or_default();
                let source = path.display().to_string();
                let text = match result {
                    Ok(text) => text,
                    Err(e) => return self.fit_failed(format!("cannot fit to {source}: {e}")),
                };
                let measured = match crate::model::validate::parse_measurements(&source, &text) {
                    Ok(m) => m,
                    Err(e) => return self.fit_failed(format!("cannot fit to {source}: {e}")),
                };
                let job = FitJob {
                    params: self.design.params.clone(),
                    free,
                    measured,
                    source: source.clone(),
                    noise_mm,
                };
                match self.platform.fit(job) {
                    Ok(()) => self.say(Status::info(format!("fitting to {source}…"))),
                    Err(e) => self.fit_failed(format!("cannot fit to {source}: {e}")),
                }
            }
            Event::Fitted {
                source,
                measured,
                result,
            } => match result {
                Ok(FittedDesign {
                    params,
                    summary,
                    explained: _,
                    landscape,
                }) => {
                    let phi = self.design.phi_deg;
                    self.design
                        .load(params, phi, format!("the fit to {source}"));
                    // The fit figure shows the fitted design against the measurements, and the
                    // objective's landscape with the search.
                    self.view.plots.measurements = Some(measured);
                    self.view.plots.landscape = landscape.map(|l| *l);
                    self.view.plots.tab = crate::figures::FigureId::Fit;
                    self.forms.fit.last = Some(Status::info(summary.clone()));
                    self.say(Status::info(format!(
                        "fitted to {source}: {summary} (Ctrl+Z: undo)"
                    )));
                }
                Err(e) => self.fit_failed(format!("fit to {source}: {e}")),
            },
            Event::Read { path, result } => {
                self.jobs.file_busy = None;
                let why = match result {
                    Ok(text) => {
                        match Params::load(Some((&path.display().to_string(), &text)), &[]) {
                            Ok(p) => return self.opened(&path, p),
                            Err(e) => e.to_string(),
                        }
                    }
                    Err(e) => e.to_string(),
                };
                self.say(Status::error(format!(
                    "cannot open {}: {why}",
                    path.display()
                )));
            }
            Event::Wrote { path, result }
                if let Some(i) = self.shots_writing.iter().position(|(p, _)| *p == path) =>
            {
                let (_, (w, h)) = self.shots_writing.remove(i);
                match result {
                    Ok(()) => self.say(Status::info(format!(
                        "screenshot: {} ({w}x{h})",
                        path.display()
                    ))),
                    Err(e) => self.say(Status::error(format!("screenshot failed: {e}"))),
                }
            }
            Event::Wrote { path, result } => {
                self.jobs.file_busy = None;
                let saved = match &self.jobs.saving {
                    Some(s) if s.path == path => self.jobs.saving.take().map(|s| s.params),
                    _ => None,
                };
                match result {
                    Ok(()) => {
                        if let Some(p) = saved {
                            self.design.saved = p;
                            self.design.file_path = path.display().to_string();
                            self.design.good_path = self.design.file_path.clone();
                        }
                        self.say(Status::info(format!("saved {}", path.display())));
                        if std::mem::take(&mut self.jobs.quit_after_save) {
                            self.window.push(WindowRequest::Quit);
                        }
                    }
                    Err(e) if saved.is_some() => {
                        let why = format!("cannot save {}: {e}", path.display());
                        if std::mem::take(&mut self.jobs.quit_after_save) {
                            // The prompt stays open and says why; its field goes back to the
                            // file the design last came from or went to, so that a second try
                            // (or Ctrl+S later) does not aim at the path that failed.
                            self.design.file_path = self.design.good_path.clone();
                            self.view.close_error = Some(why.clone());
                        }
                        self.say(Status::error(why));
                    }
                    Err(e) => {
                        self.say(Status::error(format!(
                            "cannot save {}: {e}",
                            path.display()
                        )));
                    }
                }
            }
            Event::Chosen { kind, chosen } => match chosen {
                Ok(Some(p)) => {
                    let p = p.display().to_string();
                    self.design.file_path = p.clone();
                    self.execute(match kind {
                        DialogKind::Open => Command::Open(p),
                        DialogKind::Save => Command::Save(p),
                    });
                }
                Ok(None) => self.say(Status::info(
                    "no file chosen (where no file dialog can be shown, type the path and use \
                     Open / Save)",
                )),
                Err(e) => self.say(Status::error(format!("cannot show a file dialog: {e}"))),
            },
            Event::Recorded(Ok(m)) => self.say(Status::info(m)),
            Event::Recorded(Err(e)) => self.say(Status::error(e.to_string())),
        }
    }

    /// Loads the design read from the file at `path`: it becomes the saved design, and the
    /// file the one the design goes back to.
    fn opened(&mut self, path: &std::path::Path, p: Params) {
        let phi = self.design.phi_deg;
        self.design
            .load(p.clone(), phi, format!("{}", path.display()));
        self.design.saved = p;
        self.design.file_path = path.display().to_string();
        self.design.good_path = self.design.file_path.clone();
        self.say(Status::info(format!("opened {}", path.display())));
    }

    /// Starts a recording of the current gait and cycles with the form's settings.
    fn start_recording(&mut self) {
        if self.view.playback.showing == super::playback::Showing::Route {
            if let Err(why) = self.current_drive() {
                return self.say(Status::error(format!("cannot record the route: {why}")));
            }
            if self.recorded_route().is_none() {
                return self.say(Status::error(
                    "cannot record: the route has no cycles yet (plan one, or drive some cycles)",
                ));
            }
        }
        let f = &self.forms.record;
        let spec = crate::record::animation::RecordSpec {
            params: self.design.params.clone(),
            gait: self.design.gait,
            cycles: self.design.cycles,
            fps: f.fps,
            width: f.width,
            height: f.height,
            camera: f.camera,
            slowdown: f.slowdown,
            overlay: f.overlay,
            out: PathBuf::from(f.out.trim()),
            route: self.recorded_route(),
        };
        let out = spec.out.clone();
        match self.platform.record(spec) {
            Ok(()) => self.say(Status::info(format!("recording {}…", out.display()))),
            Err(e) => self.say(Status::error(format!("cannot record: {e}"))),
        }
    }

    /// A screenshot file in the working directory, named after the local time; a second one
    /// in the same second gets a number.
    fn screenshot_path(&mut self, stamp: &str) -> PathBuf {
        if self.last_shot.0 == stamp {
            self.last_shot.1 += 1;
        } else {
            self.last_shot = (stamp.to_string(), 1);
        }
        let name = match self.last_shot.1 {
            1 => format!("peri-screenshot-{stamp}.png"),
            n => format!("peri-screenshot-{stamp}-{n}.png"),
        };
        std::path::absolute(&name).unwrap_or_else(|_| PathBuf::from(name))
    }

    /// Writes a screenshot the view host took, as a PNG (encoded off the UI thread where the
    /// platform has threads); the status bar says where it went once it is written.
    pub fn write_screenshot(&mut self, shot: super::host::Screenshot) {
        self.shots_writing.push((shot.path.clone(), shot.size));
        let path = shot.path.clone();
        self.platform.write(
            path,
            Box::new(move || shot.png().map_err(ContentError::Screenshot)),
        );
    }

    fn save_figure(&mut self, id: FigureId, format: FigureFormat, path: String) {
        let Some(fig) = self
            .sim
            .figure()
            .filter(|f| f.id == id)
            .and_then(|f| f.figure.as_ref().ok().cloned())
        else {
            self.say(Status::error(format!(
                "{}: the figure is not computed yet",
                id.name()
            )));
            return;
        };
        let path = PathBuf::from(path.trim());
        self.jobs.file_busy = Some(format!("saving {}…", path.display()));
        let path = if format == FigureFormat::Png {
            // A browser draws the SVG itself (plotters cannot draw text there).
            let svg_fig = fig.clone();
            let svg: Content = Box::new(move || {
                file::svg(&svg_fig, file::default_size(&svg_fig))
                    .map(String::into_bytes)
                    .map_err(|source| ContentError::Draw {
                        figure: id.name(),
                        source,
                    })
            });
            match self
                .platform
                .write_svg_as_png(path, svg, file::default_size(&fig))
            {
                Some((path, _)) => path,
                None => return,
            }
        } else {
            path
        };
        // Drawn on the writing thread: a PNG of a map takes longer than a frame.
        self.platform.write(
            path,
            Box::new(move || {
                let size = file::default_size(&fig);
                match format {
                    FigureFormat::Svg => file::svg(&fig, size).map(String::into_bytes),
                    FigureFormat::Png => file::png(&fig, size),
                    FigureFormat::Csv => Ok(csv::to_string(&fig).into_bytes()),
                }
                .map_err(|source| ContentError::Draw {
                    figure: id.name(),
                    source,
                })
            }),
        );
    }
}

/// The fit form's noise as typed: empty for the noise estimated from the measurements, else a
/// number of millimetres that `peri fit --noise-mm` takes; refused as typed with a message
/// naming the field, the text and what is allowed.
pub fn fit_noise(text: &str) -> Result<Option<f64>, String> {
    let allowed = format!(
        "allowed: a number of mm above 0 and at most {} mm, or empty for {} % of the largest \
         measured travel",
        crate::model::fit::MAX_NOISE_MM,
        100.0 * crate::model::fit::NOISE_FRACTION
    );
    if text.trim().is_empty() {
        return Ok(None);
    }
    let v = crate::model::number::parse(text).map_err(|e| format!("noise: {e}; {allowed}"))?;
    crate::model::fit::check_noise(Some(v)).map_err(|_| {
        format!(
            "noise: {} mm is out of range; {allowed}",
            crate::escape::shown(text.trim())
        )
    })
}
