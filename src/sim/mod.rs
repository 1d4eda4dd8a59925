//! The simulation thread: a long-lived background thread that schedules the pure computations
//! of [`crate::analysis`] and [`crate::figures`]. The UI states what it wants ([`Inputs`] and
//! the figure it shows) and the thread answers with immutable, versioned [`Snapshot`]s and
//! [`FigureSnapshot`]s behind an `Arc`.
//!
//! Requests are coalesced, latest wins: the UI overwrites one desired state and bumps its
//! version, so a burst of slider moves becomes one recompute of the newest values; work that
//! was superseded while it was computed is dropped between stages (a map between designs).
//! The UI never waits on the model: it reads the newest snapshot each frame. A model error
//! leaves the last good snapshot in place and is reported with the parameters it names; a
//! panic is caught, reported, and the thread goes on with the last good inputs.
//!
//! Figures are computed after the snapshot, for the one figure shown: a sweep or a map first
//! on a coarse grid, then on its full grid, each published as soon as it is done. A figure
//! that depends only on what did not change is served from a cache.
//!
//! Where there are no threads (a browser), [`Sim::polled`] makes the same handle without one:
//! the caller runs the work between frames with [`Sim::pump`], a stage at a time (the
//! snapshot, then each figure pass) until its time budget is spent. A figure pass that
//! evaluates many designs (a sweep, a map, the sensitivity bars) stops when the budget is
//! spent and goes on at the next pump from the designs it kept ([`MetricsMemo`]), so no frame
//! waits for a whole map. Both modes run the same [`Worker`] stages, so they publish the same
//! snapshots.
//!
//! The model is a function handed to the handle ([`Sim::spawn_with`], [`Sim::polled_with`]):
//! [`model`] for the app, and for tests one that fails or panics on an input they choose, so
//! that the paths that report and recover run as they do for a real failure.

use crate::analysis::{Answer, AnswerError, compute};
use crate::figures::build::{FigureInputs, build_resumable, coarse, place_current, relevant};
use crate::figures::{Figure, FigureError, FigureId};
use crate::model::design::MetricsMemo;
use crate::model::params::Params;
use crate::model::robust::{DEFAULT_SEED, EvaluationMemo, Robust, RobustError, robust_resumable};
use std::collections::VecDeque;
use std::panic::{AssertUnwindSafe, catch_unwind};
use std::sync::{Arc, Condvar, Mutex, MutexGuard};
use std::thread::JoinHandle;
use std::time::Duration;
// `std::time::Instant` itself natively; the browser's clock on wasm32, where std's panics.
use web_time::Instant;

pub mod drive;

pub use crate::analysis::Inputs;
pub use crate::model::timeline::TIMELINE_DT_S;
use drive::{Actions, DriveRequest, DriveSnapshot, PlanOutcome};

/// What the simulation computes for a request: the answer (`None` if `superseded()` became
/// true on the way), or why there is none.
pub type Model =
    Arc<dyn Fn(&Inputs, &dyn Fn() -> bool) -> Result<Option<Answer>, AnswerError> + Send + Sync>;

/// The model of [`crate::analysis`], as the command line computes it.
pub fn model() -> Model {
    Arc::new(compute)
}

/// One answer, as published: the pure answer with its version and timing.
#[derive(Debug, Clone, PartialEq)]
pub struct Snapshot {
    /// The request this answers (increasing; the UI compares it with what it asked for).
    pub version: u64,
    /// When the request was made (for the request → frame latency), and how long the model
    /// took, s.
    pub requested_at: Instant,
    pub compute_s: f64,
    pub answer: Answer,
}

impl std::ops::Deref for Snapshot {
    type Target = Answer;
    fn deref(&self) -> &Answer {
        &self.answer
    }
}

/// What the UI asks of the figures: which one is shown, with which sweep and map settings
/// (the design and servo angles come from [`Inputs`]).
#[derive(Debug, Clone, PartialEq)]
pub struct FigureRequest {
    pub id: FigureId,
    /// The settings (sweeps, maps, measurements); its design fields are overwritten from the
    /// inputs.
    pub settings: FigureInputs,
}

/// A figure, as published.
#[derive(Debug, Clone, PartialEq)]
pub struct FigureSnapshot {
    /// The request it answers.
    pub version: u64,
    pub id: FigureId,
    pub figure: Result<Arc<Figure>, FigureError>,
    /// A first pass on a coarser grid; the full one follows.
    pub coarse: bool,
    /// When the request was made, and how long this pass took, s.
    pub requested_at: Instant,
    pub compute_s: f64,
}

/// The samples of the design's distributions as built, coarse pass first: natively, and where
/// there are no threads (a browser page, which computes them between frames).
pub const AS_BUILT_SAMPLES: [usize; 2] = [32, crate::model::robust::DEFAULT_SAMPLES];
pub const AS_BUILT_SAMPLES_POLLED: [usize; 2] = [16, 64];

/// The design's distributions as built, as published.
#[derive(Debug, Clone, PartialEq)]
pub struct RobustSnapshot {
    /// The request it answers.
    pub version: u64,
    /// The design it is of (its tolerances included).
    pub params: Params,
    pub samples: usize,
    /// A first pass with fewer samples; the full one follows.
    pub coarse: bool,
    /// The distributions, or why there are none.
    pub robust: Result<Robust, String>,
    /// How long the pass took, s.
    pub compute_s: f64,
}

/// Why a request produced no snapshot.
#[derive(Debug, Clone, PartialEq)]
pub struct SimError {
    /// The request that failed.
    pub version: u64,
    /// The same message the CLI prints.
    pub message: String,
    /// The `section.key` parameters (or `phi_l`, `phi_r`, `cycles`) the error is about.
    pub fields: Vec<String>,
}

impl SimError {
    fn new(version: u64, e: AnswerError) -> SimError {
        SimError {
            version,
            message: e.message,
            fields: e.fields,
        }
    }
}

/// What the UI has asked for most recently.
struct Inbox {
    inputs: Inputs,
    figure: Option<FigureRequest>,
    /// Whether the design's distributions as built are wanted.
    as_built: bool,
    /// What the drive and the planner need, if they are shown.
    drive: Option<DriveRequest>,
    version: u64,
    requested_at: Instant,
    shutdown: bool,
}

/// What the thread has published.
#[derive(Default)]
struct Outbox {
    latest: Option<Arc<Snapshot>>,
    error: Option<SimError>,
    figure: Option<Arc<FigureSnapshot>>,
    /// Panics caught so far, with their messages.
    panics: Vec<String>,
    /// Requests computed to the end (published or failed), and requests abandoned or skipped.
    computed: u64,
    /// The figure pass being computed, with the designs it has evaluated so far.
    progress: Option<Progress>,
    /// The distributions as built, newest pass.
    robust: Option<Arc<RobustSnapshot>>,
    /// The pass of the distributions under way, with the samples it has evaluated so far.
    robust_progress: Option<Arc<EvaluationMemo>>,
    /// The drive's actions and plan, newest.
    drive: Option<Arc<DriveSnapshot>>,
    /// A plan is being computed (for the version given).
    planning: Option<u64>,
}

/// A figure pass under way.
#[derive(Clone)]
struct Progress {
    id: FigureId,
    version: u64,
    memo: Arc<MetricsMemo>,
}

/// How far the figure pass under way has got: for a progress bar under a map or sweep.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct FigureProgress {
    pub id: FigureId,
    /// The request it computes.
    pub version: u64,
    /// Designs evaluated and designs in the pass (0 of 0 for a figure that evaluates no
    /// designs), or for a figure as built the pieces of work `unit` names.
    pub done: usize,
    pub total: usize,
    /// What `done` and `total` count: `designs`, `evaluations` (designs × samples as built)
    /// or `samples` (a turning map as built).
    pub unit: &'static str,
}

struct Shared {
    inbox: Mutex<Inbox>,
    wake: Condvar,
    outbox: Mutex<Outbox>,
    /// Called after each publication (e.g. to ask the UI for a repaint).
    notify: Box<dyn Fn() + Send + Sync>,
    model: Model,
}

/// Locks a mutex, recovering it if a panicking thread poisoned it: the data behind these locks
/// is always consistent (whole values are swapped in).
fn lock<T>(m: &Mutex<T>) -> MutexGuard<'_, T> {
    m.lock().unwrap_or_else(|p| p.into_inner())
}

/// Handle to the simulation thread (or, polled, to the work the caller runs); dropping it
/// stops the thread.
pub struct Sim {
    shared: Arc<Shared>,
    thread: Option<JoinHandle<()>>,
    /// Without a thread: the work, run by [`Sim::pump`] (or a [`Pumper`]).
    polled: Option<Arc<Mutex<Worker>>>,
}

/// Runs a polled [`Sim`]'s work from elsewhere on the same thread, e.g. a browser timer
/// between frames while the page waits for its GPU.
#[derive(Clone)]
pub struct Pumper {
    shared: Arc<Shared>,
    worker: Arc<Mutex<Worker>>,
}

impl Pumper {
    /// As [`Sim::pump`].
    pub fn pump(&self, budget: Duration) -> bool {
        pump(&self.shared, &self.worker, budget)
    }
}

/// Runs stages of the pending work until none is left or `budget` is spent (see
/// [`Sim::pump`]).
fn pump(shared: &Shared, worker: &Mutex<Worker>, budget: Duration) -> bool {
    let start = Instant::now();
    let mut worker = lock(worker);
    worker.deadline = Some(start + budget);
    loop {
        let t0 = Instant::now();
        worker.take(shared);
        if !worker.step(shared) {
            return false;
        }
        let now = Instant::now();
        if now - start + (now - t0) >= budget {
            return worker.pending(shared);
        }
    }
}

impl Sim {
    /// Starts the thread computing `inputs`; `notify` is called whenever something new is
    /// published.
    pub fn spawn(inputs: Inputs, notify: impl Fn() + Send + Sync + 'static) -> Sim {
        Self::spawn_with(inputs, notify, model())
    }

    /// As [`Sim::spawn`], computing snapshots with `model`.
    pub fn spawn_with(
        inputs: Inputs,
        notify: impl Fn() + Send + Sync + 'static,
        model: Model,
    ) -> Sim {
        let shared = Self::shared(inputs, notify, model);
        let worker = Arc::clone(&shared);
        let thread = std::thread::Builder::new()
            .name("peri-sim".into())
            .spawn(move || run(&worker))
            .expect("the OS can start one thread");
        Sim {
            shared,
            thread: Some(thread),
            polled: None,
        }
    }

    /// The same handle without a thread (for a browser): nothing is computed until the caller
    /// runs [`Sim::pump`]; `notify` is called whenever something new is published.
    pub fn polled(inputs: Inputs, notify: impl Fn() + Send + Sync + 'static) -> Sim {
        Self::polled_with(inputs, notify, model())
    }

    /// As [`Sim::polled`], computing snapshots with `model`.
    pub fn polled_with(
        inputs: Inputs,
        notify: impl Fn() + Send + Sync + 'static,
        model: Model,
    ) -> Sim {
        Sim {
            shared: Self::shared(inputs, notify, model),
            thread: None,
            polled: Some(Arc::new(Mutex::new(Worker {
                polled: true,
                ..Worker::default()
            }))),
        }
    }

    /// Runs stages of the pending work on the caller's thread until none is left or `budget`
    /// is spent; returns whether work remains (then call again next frame). A stage is not cut
    /// short: one that takes longer than the budget overruns it. After the first stage, the
    /// next starts only if a stage as long as the last one still fits. With a thread, does
    /// nothing.
    pub fn pump(&self, budget: Duration) -> bool {
        self.polled
            .as_ref()
            .is_some_and(|worker| pump(&self.shared, worker, budget))
    }

    /// Without a thread: a handle that runs the same work (see [`Pumper`]).
    pub fn pumper(&self) -> Option<Pumper> {
        self.polled.as_ref().map(|worker| Pumper {
            shared: Arc::clone(&self.shared),
            worker: Arc::clone(worker),
        })
    }

    /// Whether this handle has no thread (its work runs in [`Sim::pump`]).
    pub fn is_polled(&self) -> bool {
        self.polled.is_some()
    }

    fn shared(
        inputs: Inputs,
        notify: impl Fn() + Send + Sync + 'static,
        model: Model,
    ) -> Arc<Shared> {
        Arc::new(Shared {
            inbox: Mutex::new(Inbox {
                inputs,
                figure: None,
                as_built: false,
                drive: None,
                version: 1,
                requested_at: Instant::now(),
                shutdown: false,
            }),
            wake: Condvar::new(),
            outbox: Mutex::new(Outbox::default()),
            notify: Box::new(notify),
            model,
        })
    }

    /// Changes what is wanted; the newest request wins. Returns its version.
    pub fn request(&self, change: impl FnOnce(&mut Inputs)) -> u64 {
        self.ask(|inbox| change(&mut inbox.inputs))
    }

    /// Changes which figure is wanted (or none); returns the request's version.
    pub fn request_figure(&self, figure: Option<FigureRequest>) -> u64 {
        self.ask(|inbox| inbox.figure = figure)
    }

    /// Asks for the drive's actions and plan (or no more); returns the request's version.
    pub fn request_drive(&self, drive: Option<DriveRequest>) -> u64 {
        self.ask(|inbox| inbox.drive = drive)
    }

    /// The newest actions and plan published for the drive (possibly of another design).
    pub fn drive(&self) -> Option<Arc<DriveSnapshot>> {
        lock(&self.shared.outbox).drive.clone()
    }

    /// Whether a plan is being computed.
    pub fn planning(&self) -> bool {
        lock(&self.shared.outbox).planning.is_some()
    }

    /// Waits until the drive's actions (and the plan asked for, if one was) for `version` or
    /// newer are published, or `timeout` passes.
    pub fn wait_for_drive(&self, version: u64, timeout: Duration) -> bool {
        let wants_plan = lock(&self.shared.inbox)
            .drive
            .as_ref()
            .is_some_and(|r| r.plan.is_some());
        self.wait_until(timeout, |out| {
            out.drive.as_ref().is_some_and(|d| {
                d.version >= version && (d.actions.is_err() || d.plan.is_some() || !wants_plan)
            }) || out.error.as_ref().is_some_and(|e| e.version >= version)
        })
    }

    /// Asks for the design's distributions as built (or no more); returns the request's
    /// version.
    pub fn request_as_built(&self, on: bool) -> u64 {
        self.ask(|inbox| inbox.as_built = on)
    }

    /// The samples of the distributions' passes, coarse first, where this handle computes.
    pub fn as_built_samples(&self) -> [usize; 2] {
        if self.polled.is_some() {
            AS_BUILT_SAMPLES_POLLED
        } else {
            AS_BUILT_SAMPLES
        }
    }

    /// The newest distributions as built published (possibly of another design, or coarse).
    pub fn as_built(&self) -> Option<Arc<RobustSnapshot>> {
        lock(&self.shared.outbox).robust.clone()
    }

    /// The pass of the distributions under way: samples evaluated, samples in the pass.
    pub fn as_built_progress(&self) -> Option<(usize, usize)> {
        lock(&self.shared.outbox)
            .robust_progress
            .as_ref()
            .map(|m| m.progress())
    }

    fn ask(&self, change: impl FnOnce(&mut Inbox)) -> u64 {
        let mut inbox = lock(&self.shared.inbox);
        change(&mut inbox);
        inbox.version += 1;
        inbox.requested_at = Instant::now();
        let v = inbox.version;
        drop(inbox);
        self.shared.wake.notify_one();
        v
    }

    /// What is wanted now (the newest request, computed or not).
    pub fn inputs(&self) -> Inputs {
        lock(&self.shared.inbox).inputs.clone()
    }

    /// The figure wanted now.
    pub fn figure_request(&self) -> Option<FigureRequest> {
        lock(&self.shared.inbox).figure.clone()
    }

    /// The version of the newest request.
    pub fn requested_version(&self) -> u64 {
        lock(&self.shared.inbox).version
    }

    /// The newest good snapshot.
    pub fn latest(&self) -> Option<Arc<Snapshot>> {
        lock(&self.shared.outbox).latest.clone()
    }

    /// The newest figure published (possibly of an older request, or a coarse pass).
    pub fn figure(&self) -> Option<Arc<FigureSnapshot>> {
        lock(&self.shared.outbox).figure.clone()
    }

    /// The figure pass being computed, if one is under way.
    pub fn figure_progress(&self) -> Option<FigureProgress> {
        lock(&self.shared.outbox).progress.as_ref().map(|p| {
            let (done, total) = p.memo.progress();
            FigureProgress {
                id: p.id,
                version: p.version,
                done,
                total,
                unit: p.memo.unit(),
            }
        })
    }

    /// The error of the newest request, if it failed (cleared by the next success).
    pub fn error(&self) -> Option<SimError> {
        lock(&self.shared.outbox).error.clone()
    }

    /// Messages of the panics caught so far.
    pub fn panics(&self) -> Vec<String> {
        lock(&self.shared.outbox).panics.clone()
    }

    /// How many requests were computed to the end (fewer than were made when they came in
    /// bursts).
    pub fn computed(&self) -> u64 {
        lock(&self.shared.outbox).computed
    }

    /// Waits (for tests and headless use) until a snapshot or error for `version` or newer is
    /// published, or `timeout` passes. Returns whether it was. Polled, it runs the work itself.
    pub fn wait_for(&self, version: u64, timeout: Duration) -> bool {
        self.wait_until(timeout, |out| {
            out.latest.as_ref().is_some_and(|s| s.version >= version)
                || out.error.as_ref().is_some_and(|e| e.version >= version)
        })
    }

    /// Waits until the full (not coarse) figure for `version` or newer is published.
    pub fn wait_for_figure(&self, version: u64, timeout: Duration) -> bool {
        self.wait_until(timeout, |out| {
            out.figure
                .as_ref()
                .is_some_and(|f| f.version >= version && !f.coarse)
                || out.error.as_ref().is_some_and(|e| e.version >= version)
        })
    }

    fn wait_until(&self, timeout: Duration, done: impl Fn(&Outbox) -> bool) -> bool {
        let end = Instant::now() + timeout;
        while Instant::now() < end {
            if done(&lock(&self.shared.outbox)) {
                return true;
            }
            if self.polled.is_some() {
                if !self.pump(Duration::from_millis(1)) && !done(&lock(&self.shared.outbox)) {
                    // Nothing left to run and still not done: it never will be.
                    return false;
                }
            } else {
                std::thread::sleep(Duration::from_millis(1));
            }
        }
        false
    }
}

impl Drop for Sim {
    fn drop(&mut self) {
        lock(&self.shared.inbox).shutdown = true;
        self.shared.wake.notify_one();
        if let Some(t) = self.thread.take() {
            let _ = t.join();
        }
    }
}

fn panic_message(payload: &(dyn std::any::Any + Send)) -> String {
    payload
        .downcast_ref::<&str>()
        .map(|s| s.to_string())
        .or_else(|| payload.downcast_ref::<String>().cloned())
        .unwrap_or_else(|| "unknown panic".into())
}

/// The figures computed so far, one per figure, with the inputs they depend on.
#[derive(Default)]
struct FigureCache {
    entries: Vec<(FigureId, FigureInputs, Arc<Figure>)>,
}

impl FigureCache {
    fn get(&self, id: FigureId, key: &FigureInputs) -> Option<Arc<Figure>> {
        self.entries
            .iter()
            .find(|(i, k, _)| *i == id && k == key)
            .map(|(_, _, f)| Arc::clone(f))
    }

    fn put(&mut self, id: FigureId, key: FigureInputs, fig: Arc<Figure>) {
        self.entries.retain(|(i, _, _)| *i != id);
        self.entries.push((id, key, fig));
    }
}

/// The thread's loop: wait for a request newer than the last one taken, run its stages.
fn run(shared: &Shared) {
    let mut worker = Worker::default();
    loop {
        {
            let mut inbox = lock(&shared.inbox);
            while inbox.version == worker.handled && !inbox.shutdown {
                inbox = shared.wake.wait(inbox).unwrap_or_else(|p| p.into_inner());
            }
            if inbox.shutdown {
                return;
            }
        }
        worker.take(shared);
        while worker.step(shared) {}
    }
}

/// The work on the requests, in stages: the snapshot, then the shown figure's passes. The
/// thread runs them back to back; [`Sim::pump`] runs a few per frame.
#[derive(Default)]
struct Worker {
    /// The newest request taken.
    handled: u64,
    last_good: Option<Inputs>,
    cache: FigureCache,
    job: Option<Job>,
    /// Polled: when the caller's time budget ends (a figure pass stops there and goes on at
    /// the next pump). With a thread: none, a pass runs to its end.
    deadline: Option<Instant>,
    /// Without a thread: the distributions as built take fewer samples.
    polled: bool,
    /// The samples of the distributions evaluated so far, for a design and a sample count: a
    /// pass cut short (by a newer request or the budget) goes on from them.
    robust_memo: Option<(Params, usize, Arc<EvaluationMemo>)>,
    /// The newest actions computed, and the newest plan of them.
    actions: Option<Arc<Actions>>,
    plan: Option<Arc<PlanOutcome>>,
    /// The actions the kept plan was made with.
    plan_actions: Option<Arc<Actions>>,
}

/// The least a sliced figure pass runs per pump, so that it gets on even when the budget was
/// spent before it started.
const MIN_SLICE: Duration = Duration::from_millis(5);

/// One request, taken from the inbox, and how far its work has got.
struct Job {
    inputs: Inputs,
    figure: Option<FigureRequest>,
    as_built: bool,
    drive: Option<DriveRequest>,
    version: u64,
    requested_at: Instant,
    stage: Stage,
}

enum Stage {
    Snapshot,
    /// The drive's actions and plan.
    Drive,
    /// The distributions as built: the sample counts of the passes still to run.
    Robust(VecDeque<usize>),
    Figure(Box<FigurePasses>),
}

/// The figure's passes still to build (coarse first), with its request and cache key, and
/// what the pass under way has computed so far.
struct FigurePasses {
    req: FigureRequest,
    key: FigureInputs,
    passes: VecDeque<(FigureInputs, bool)>,
    memo: Arc<MetricsMemo>,
    /// Time spent on the pass under way, over all its slices.
    spent: Duration,
}

impl Worker {
    /// Takes the newest request if it is newer than the last one taken (dropping the work on
    /// an older one, which is superseded).
    fn take(&mut self, shared: &Shared) {
        let inbox = lock(&shared.inbox);
        if inbox.version == self.handled || inbox.shutdown {
            return;
        }
        self.handled = inbox.version;
        self.job = Some(Job {
            inputs: inbox.inputs.clone(),
            figure: inbox.figure.clone(),
            as_built: inbox.as_built,
            drive: inbox.drive.clone(),
            version: inbox.version,
            requested_at: inbox.requested_at,
            stage: Stage::Snapshot,
        });
    }

    /// Whether a stage is left to run, or a request to take.
    fn pending(&self, shared: &Shared) -> bool {
        self.job.is_some() || lock(&shared.inbox).version != self.handled
    }

    /// Runs the next stage of the current request; false when there is none.
    fn step(&mut self, shared: &Shared) -> bool {
        let Some(job) = self.job.take() else {
            return false;
        };
        let version = job.version;
        let superseded = || lock(&shared.inbox).version != version;
        let publish = |f: &dyn Fn(&mut Outbox)| {
            f(&mut lock(&shared.outbox));
            (shared.notify)();
        };
        match job.stage {
            Stage::Snapshot => {
                let inputs = &job.inputs;
                let result = catch_unwind(AssertUnwindSafe(|| {
                    // A request that only changed the figure keeps the snapshot it has.
                    let current = lock(&shared.outbox).latest.clone();
                    if let Some(s) = current.filter(|s| s.inputs == *inputs) {
                        return Ok(Some(s));
                    }
                    let t0 = Instant::now();
                    (shared.model)(inputs, &superseded).map(|a| {
                        a.map(|answer| {
                            Arc::new(Snapshot {
                                version,
                                requested_at: job.requested_at,
                                compute_s: t0.elapsed().as_secs_f64(),
                                answer,
                            })
                        })
                    })
                }));
                match result {
                    Ok(Ok(Some(snapshot))) => {
                        self.last_good = Some(inputs.clone());
                        publish(&|out| {
                            out.computed += 1;
                            if !out
                                .latest
                                .as_ref()
                                .is_some_and(|l| Arc::ptr_eq(l, &snapshot))
                            {
                                out.latest = Some(Arc::clone(&snapshot));
                            }
                            out.error = None;
                        });
                    }
                    Ok(Ok(None)) => return true,
                    Ok(Err(e)) => {
                        publish(&|out| {
                            out.computed += 1;
                            out.error = Some(SimError::new(version, e.clone()));
                        });
                        return true;
                    }
                    Err(payload) => {
                        let message = panic_message(payload.as_ref());
                        publish(&|out| {
                            out.computed += 1;
                            out.panics.push(message.clone());
                            out.error = Some(SimError {
                                version,
                                message: format!(
                                    "the simulation failed ({message}); it goes on with the last good inputs"
                                ),
                                fields: Vec::new(),
                            });
                        });
                        // Go on from the last good inputs, as a new request so it is computed.
                        // (Without a last good state there is nothing to go back to: wait for
                        // the UI.)
                        let mut inbox = lock(&shared.inbox);
                        if inbox.version == version
                            && let Some(good) = &self.last_good
                        {
                            inbox.inputs = good.clone();
                            inbox.version += 1;
                        }
                        return true;
                    }
                }
                if job.drive.is_some() {
                    self.job = Some(Job {
                        stage: Stage::Drive,
                        ..job
                    });
                    return true;
                }
                self.after_drive(shared, job);
            }
            Stage::Drive => {
                self.drive_stage(shared, &job);
                if !superseded() {
                    self.after_drive(shared, job);
                }
            }
            Stage::Robust(passes) => {
                self.robust_pass(
                    shared,
                    Job {
                        stage: Stage::Snapshot,
                        ..job
                    },
                    passes,
                );
            }
            Stage::Figure(mut work) => {
                let deadline = self.deadline.map(|d| d.max(Instant::now() + MIN_SLICE));
                let FigurePasses {
                    req,
                    key,
                    passes,
                    memo,
                    spent,
                } = &mut *work;
                let Some((pass, is_coarse)) = passes.pop_front() else {
                    return true;
                };
                if superseded() {
                    return true;
                }
                let progress = Progress {
                    id: req.id,
                    version,
                    memo: Arc::clone(memo),
                };
                lock(&shared.outbox).progress = Some(progress);
                let t0 = Instant::now();
                let out_of_time = || deadline.is_some_and(|d| Instant::now() >= d);
                let built = catch_unwind(AssertUnwindSafe(|| {
                    build_resumable(req.id, &pass, &|| superseded() || out_of_time(), memo)
                }))
                .unwrap_or_else(|p| {
                    Err(FigureError::Input {
                        message: format!("the figure failed ({})", panic_message(p.as_ref())),
                        fields: Vec::new(),
                    })
                });
                *spent += t0.elapsed();
                if built == Err(FigureError::Cancelled) {
                    if !superseded() {
                        // Out of time: the next pump goes on from the designs kept.
                        passes.push_front((pass, is_coarse));
                        self.job = Some(Job {
                            stage: Stage::Figure(work),
                            ..job
                        });
                    }
                    return true;
                }
                let compute_s = std::mem::take(spent).as_secs_f64();
                *memo = Arc::default();
                let figure = built.map(Arc::new);
                if let (Ok(f), false) = (&figure, is_coarse) {
                    self.cache.put(req.id, key.clone(), Arc::clone(f));
                }
                let snap = Arc::new(FigureSnapshot {
                    version,
                    id: req.id,
                    figure,
                    coarse: is_coarse,
                    requested_at: job.requested_at,
                    compute_s,
                });
                publish(&|out| {
                    out.figure = Some(Arc::clone(&snap));
                    out.progress = None;
                });
                if !passes.is_empty() {
                    self.job = Some(Job {
                        stage: Stage::Figure(work),
                        ..job
                    });
                }
            }
        }
        true
    }

    /// Queues what follows the snapshot and the drive: the distributions as built, or the
    /// figure.
    fn after_drive(&mut self, shared: &Shared, job: Job) {
        if job.as_built {
            let samples = if self.polled {
                AS_BUILT_SAMPLES_POLLED
            } else {
                AS_BUILT_SAMPLES
            };
            self.job = Some(Job {
                stage: Stage::Robust(samples.into_iter().collect()),
                ..job
            });
            return;
        }
        self.start_figure(shared, job);
    }

    /// The drive's actions for the design (computed unless they are the ones published), then
    /// the plan asked for (unless it is the one published). Each is published when done; a
    /// newer request stops them (nothing is published then).
    fn drive_stage(&mut self, shared: &Shared, job: &Job) {
        let Some(req) = &job.drive else {
            return;
        };
        let version = job.version;
        let superseded = || lock(&shared.inbox).version != version;
        let publish = |snap: DriveSnapshot| {
            lock(&shared.outbox).drive = Some(Arc::new(snap));
            (shared.notify)();
        };
        let params = &job.inputs.params;
        let actions = match &self.actions {
            Some(a) if a.answers(params, req) => Ok(Arc::clone(a)),
            _ => {
                let computed = catch_unwind(AssertUnwindSafe(|| {
                    drive::compute_actions(params, req, &superseded)
                }))
                .unwrap_or_else(|p| {
                    Err(format!(
                        "the primitives failed ({})",
                        panic_message(p.as_ref())
                    ))
                });
                match computed {
                    Ok(None) => return,
                    Ok(Some(a)) => {
                        let a = Arc::new(a);
                        self.actions = Some(Arc::clone(&a));
                        Ok(a)
                    }
                    Err(e) => Err(e),
                }
            }
        };
        let Ok(acts) = &actions else {
            publish(DriveSnapshot {
                version,
                actions,
                plan: None,
            });
            return;
        };
        let plan = match (&req.plan, &self.plan) {
            (None, _) => None,
            (Some(q), Some(p)) if p.query == *q && self.actions_of_plan(acts) => {
                Some(Arc::clone(p))
            }
            (Some(_), _) => None,
        };
        let wanted = req.plan.clone();
        let stale = wanted.is_some() && plan.is_none();
        publish(DriveSnapshot {
            version,
            actions: actions.clone(),
            plan: plan.clone(),
        });
        let (Some(q), true) = (wanted, stale) else {
            return;
        };
        lock(&shared.outbox).planning = Some(version);
        let outcome = catch_unwind(AssertUnwindSafe(|| {
            drive::compute_plan(acts, &q, &superseded)
        }));
        lock(&shared.outbox).planning = None;
        let outcome = match outcome {
            Ok(o) if o.plan == Err(crate::model::plan::PlanError::Cancelled) => {
                (shared.notify)();
                return;
            }
            Ok(o) => o,
            Err(p) => drive::PlanOutcome {
                query: q,
                plan: Err(crate::model::plan::PlanError::Failed(format!(
                    "the planner failed ({})",
                    panic_message(p.as_ref())
                ))),
                compute_s: 0.0,
            },
        };
        let outcome = Arc::new(outcome);
        self.plan = Some(Arc::clone(&outcome));
        self.plan_actions = Some(Arc::clone(acts));
        publish(DriveSnapshot {
            version,
            actions,
            plan: Some(outcome),
        });
    }

    /// Whether the plan kept was made with these actions.
    fn actions_of_plan(&self, acts: &Arc<Actions>) -> bool {
        self.plan_actions
            .as_ref()
            .is_some_and(|a| Arc::ptr_eq(a, acts))
    }

    /// Starts the figure stage of `job` (its snapshot published): served from the cache, or
    /// its passes queued.
    fn start_figure(&mut self, shared: &Shared, job: Job) {
        let version = job.version;
        let publish = |f: &dyn Fn(&mut Outbox)| {
            f(&mut lock(&shared.outbox));
            (shared.notify)();
        };
        let Some(req) = job.figure.clone() else {
            return;
        };
        let mut settings = req.settings.clone();
        settings.params = job.inputs.params.clone();
        settings.phi_l_deg = job.inputs.phi_l_deg;
        settings.phi_r_deg = job.inputs.phi_r_deg;
        settings.gait = job.inputs.gait;
        settings.cycles = job.inputs.cycles;
        let key = relevant(req.id, &settings);
        if let Some(fig) = self.cache.get(req.id, &key) {
            let mut fig = (*fig).clone();
            place_current(&mut fig, &settings);
            let snap = FigureSnapshot {
                version,
                id: req.id,
                figure: Ok(Arc::new(fig)),
                coarse: false,
                requested_at: job.requested_at,
                compute_s: 0.0,
            };
            publish(&|out| out.figure = Some(Arc::new(snap.clone())));
            return;
        }
        let passes = coarse(req.id, &settings)
            .map(|c| (c, true))
            .into_iter()
            .chain([(settings, false)])
            .collect();
        self.job = Some(Job {
            stage: Stage::Figure(Box::new(FigurePasses {
                req,
                key,
                passes,
                memo: Arc::default(),
                spent: Duration::ZERO,
            })),
            ..job
        });
    }

    /// Runs the next pass of the distributions as built of `job`'s design (`passes`: their
    /// sample counts), or starts its figure stage when none is left. A pass cut short by a
    /// newer request or the budget keeps the samples it evaluated for the next attempt.
    fn robust_pass(&mut self, shared: &Shared, job: Job, mut passes: VecDeque<usize>) {
        let params = job.inputs.params.clone();
        let Some(&n) = passes.front() else {
            return self.start_figure(shared, job);
        };
        let published = lock(&shared.outbox)
            .robust
            .as_ref()
            .is_some_and(|r| r.params == params && (r.samples >= n || r.robust.is_err()));
        if published {
            passes.pop_front();
            self.job = Some(Job {
                stage: Stage::Robust(passes),
                ..job
            });
            return;
        }
        let version = job.version;
        let superseded = || lock(&shared.inbox).version != version;
        if superseded() {
            return;
        }
        let memo = match &self.robust_memo {
            Some((p, k, m)) if *p == params && *k == n => Arc::clone(m),
            _ => {
                let m = Arc::new(EvaluationMemo::default());
                self.robust_memo = Some((params.clone(), n, Arc::clone(&m)));
                m
            }
        };
        lock(&shared.outbox).robust_progress = Some(Arc::clone(&memo));
        let deadline = self.deadline.map(|d| d.max(Instant::now() + MIN_SLICE));
        let out_of_time = || deadline.is_some_and(|d| Instant::now() >= d);
        let t0 = Instant::now();
        let result = catch_unwind(AssertUnwindSafe(|| {
            robust_resumable(&params, n, DEFAULT_SEED, &memo, &|| {
                superseded() || out_of_time()
            })
        }));
        let result = match result {
            Ok(Ok(r)) => Ok(r),
            Ok(Err(RobustError::Cancelled)) => {
                if !superseded() {
                    // Out of time: the next pump goes on from the samples kept.
                    self.job = Some(Job {
                        stage: Stage::Robust(passes),
                        ..job
                    });
                }
                return;
            }
            Ok(Err(e)) => Err(e.to_string()),
            Err(p) => Err(format!(
                "the distributions as built failed ({})",
                panic_message(p.as_ref())
            )),
        };
        let snap = Arc::new(RobustSnapshot {
            version,
            params,
            samples: n,
            coarse: passes.len() > 1,
            robust: result,
            compute_s: t0.elapsed().as_secs_f64(),
        });
        self.robust_memo = None;
        {
            let mut out = lock(&shared.outbox);
            out.robust = Some(snap);
            out.robust_progress = None;
        }
        (shared.notify)();
        passes.pop_front();
        self.job = Some(Job {
            stage: Stage::Robust(passes),
            ..job
        });
    }
}
