//! The simulation thread: a long-lived background thread owns the model. The UI states what it
//! wants ([`Inputs`]: parameters, servo angles, gait and cycle count) and the thread answers
//! with immutable, versioned [`Snapshot`]s behind an `Arc`.
//!
//! Requests are coalesced, latest wins: the UI overwrites one desired state and bumps its
//! version, so a burst of slider moves becomes one recompute of the newest values; a result
//! that was superseded while it was computed is dropped between stages. The UI never waits on
//! the model: it reads the newest snapshot each frame. A model error leaves the last good
//! snapshot in place and is reported with the parameters it names; a panic is caught, reported,
//! and the thread goes on with the last good inputs.

use crate::model::params::{ParamError, Params};
use crate::model::robot::{
    DesignMetrics, FloorPose, GAIT_STEPS, Gait, PosePair, Robot, TraceSample,
};
use crate::model::tower::TowerError;
use std::panic::{AssertUnwindSafe, catch_unwind};
use std::sync::{Arc, Condvar, Mutex, MutexGuard};
use std::thread::JoinHandle;
use std::time::Instant;

/// Sampling interval of the gait timeline used for playback, s of simulation time.
pub const TIMELINE_DT_S: f64 = 2e-3;

/// Sampling interval of the path to the current pose, s.
const POSE_PATH_DT_S: f64 = 2e-3;

/// Most crawl cycles one request may ask for.
pub const MAX_CYCLES: usize = 100;

/// What the UI wants computed.
#[derive(Debug, Clone, PartialEq)]
pub struct Inputs {
    pub params: Params,
    /// Servo angles φL, φR, degrees (both servos driven from rest to them).
    pub phi_l_deg: f64,
    pub phi_r_deg: f64,
    /// The gait to play and crawl with, and how many crawl cycles.
    pub gait: Gait,
    pub cycles: usize,
}

impl Default for Inputs {
    fn default() -> Self {
        Inputs {
            params: Params::defaults(),
            phi_l_deg: 0.0,
            phi_r_deg: 0.0,
            gait: Gait::Left,
            cycles: 3,
        }
    }
}

/// Everything the UI and the scene need from one set of inputs.
#[derive(Debug, Clone, PartialEq)]
pub struct Snapshot {
    /// The request this answers (increasing; the UI compares it with what it asked for).
    pub version: u64,
    pub inputs: Inputs,
    /// When the request was made (for the request → frame latency), and how long the model
    /// took, s.
    pub requested_at: Instant,
    pub compute_s: f64,
    pub robot: Robot,
    /// Both servos from rest to (φL, φR): dynamic and kinematic poses.
    pub pose: PosePair,
    /// Servo torque demand of each tower at the end of that move, N·mm.
    pub torque_nmm: [f64; 2],
    /// Path of the front-plate centroid on the way to the pose, mm (back plate frame).
    pub pose_path_mm: Vec<[f64; 2]>,
    /// The gait's steps 0..=4 (stop-and-stare), dynamic and kinematic.
    pub gait_table: Vec<PosePair>,
    /// The gait's expansion sampled every [`TIMELINE_DT_S`] (and at its end).
    pub timeline: Vec<TraceSample>,
    /// Back-plate poses on the floor after each of the crawl cycles.
    pub floor_path: Vec<FloorPose>,
    /// D, ψ, ρ, κ of the design.
    pub metrics: DesignMetrics,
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
    fn params(version: u64, e: &ParamError) -> SimError {
        SimError {
            version,
            message: e.to_string(),
            fields: e.fields(),
        }
    }

    /// A model failure, shown under the controls it names.
    fn model(version: u64, e: &TowerError) -> SimError {
        SimError {
            version,
            message: e.to_string(),
            fields: e.fields().iter().map(|s| s.to_string()).collect(),
        }
    }
}

/// The model's answer to `inputs`, or why there is none. `superseded` is asked between stages;
/// when it returns true the work is abandoned (`Ok(None)`).
pub fn compute(
    version: u64,
    inputs: &Inputs,
    requested_at: Instant,
    superseded: &dyn Fn() -> bool,
) -> Result<Option<Snapshot>, SimError> {
    let t0 = Instant::now();
    inputs
        .params
        .validate()
        .map_err(|e| SimError::params(version, &e))?;
    let robot = Robot::new(&inputs.params);
    let servo = |name: &str, v: f64| {
        robot.servo_rad(name, v).map_err(|message| SimError {
            version,
            message,
            fields: vec![name.into()],
        })
    };
    let (l, r) = (
        servo("phi_l", inputs.phi_l_deg)?,
        servo("phi_r", inputs.phi_r_deg)?,
    );
    if !(1..=MAX_CYCLES).contains(&inputs.cycles) {
        return Err(SimError {
            version,
            message: format!("cycles = {}: allowed 1..={MAX_CYCLES}", inputs.cycles),
            fields: vec!["cycles".into()],
        });
    }
    // The pose first: it is what a dragged slider shows.
    let timeline_pose = robot
        .simulate(&[(l, r)])
        .map_err(|e| SimError::model(version, &e))?;
    let (sl, sr) = &timeline_pose.states[0];
    let pose = PosePair {
        dynamic: robot.pose(&robot.tower.cells(sl), &robot.tower.cells(sr), None),
        kinematic: robot.kinematic_pose(l, r, None),
    };
    let mut pose_path_mm = Vec::with_capacity(timeline_pose.sample_count(POSE_PATH_DT_S));
    robot.sample_timeline(
        &timeline_pose,
        timeline_pose.sample_times(POSE_PATH_DT_S),
        |s| pose_path_mm.push(s.pose.solved.centroid_mm),
    );
    let end = timeline_pose.duration_s;
    let torque_nmm = [&timeline_pose.left, &timeline_pose.right].map(|steps| {
        steps
            .last()
            .map_or(0.0, |st| robot.tower.sample(st, end).torque_nmm)
    });
    if superseded() {
        return Ok(None);
    }
    let gait_table = robot
        .gait(inputs.gait)
        .map_err(|e| SimError::model(version, &e))?;
    let gait_timeline = robot
        .simulate(&inputs.gait.schedule_rad())
        .map_err(|e| SimError::model(version, &e))?;
    let mut timeline = Vec::with_capacity(gait_timeline.sample_count(TIMELINE_DT_S));
    robot.sample_timeline(
        &gait_timeline,
        gait_timeline.sample_times(TIMELINE_DT_S),
        |s| timeline.push(s),
    );
    if superseded() {
        return Ok(None);
    }
    let per_cycle = robot.cycle_transform(&gait_table[GAIT_STEPS].dynamic);
    let mut back = FloorPose::IDENTITY;
    let floor_path = (0..inputs.cycles)
        .map(|_| {
            back = back.compose(&per_cycle);
            back
        })
        .collect();
    let metrics = robot.metrics().map_err(|e| SimError::model(version, &e))?;
    Ok(Some(Snapshot {
        version,
        inputs: inputs.clone(),
        requested_at,
        compute_s: t0.elapsed().as_secs_f64(),
        robot,
        pose,
        torque_nmm,
        pose_path_mm,
        gait_table,
        timeline,
        floor_path,
        metrics,
    }))
}

/// What the UI has asked for most recently.
struct Inbox {
    inputs: Inputs,
    version: u64,
    requested_at: Instant,
    shutdown: bool,
    /// Test hook: the next computation panics.
    panic_next: bool,
}

/// What the thread has published.
#[derive(Default)]
struct Outbox {
    latest: Option<Arc<Snapshot>>,
    error: Option<SimError>,
    /// Panics caught so far, with their messages.
    panics: Vec<String>,
    /// Requests computed to the end (published or failed), and requests abandoned or skipped.
    computed: u64,
}

struct Shared {
    inbox: Mutex<Inbox>,
    wake: Condvar,
    outbox: Mutex<Outbox>,
    /// Called after each publication (e.g. to ask the UI for a repaint).
    notify: Box<dyn Fn() + Send + Sync>,
}

/// Locks a mutex, recovering it if a panicking thread poisoned it: the data behind these locks
/// is always consistent (whole values are swapped in).
fn lock<T>(m: &Mutex<T>) -> MutexGuard<'_, T> {
    m.lock().unwrap_or_else(|p| p.into_inner())
}

/// Handle to the simulation thread; dropping it stops the thread.
pub struct Sim {
    shared: Arc<Shared>,
    thread: Option<JoinHandle<()>>,
}

impl Sim {
    /// Starts the thread computing `inputs`; `notify` is called whenever something new is
    /// published.
    pub fn spawn(inputs: Inputs, notify: impl Fn() + Send + Sync + 'static) -> Sim {
        let shared = Arc::new(Shared {
            inbox: Mutex::new(Inbox {
                inputs,
                version: 1,
                requested_at: Instant::now(),
                shutdown: false,
                panic_next: false,
            }),
            wake: Condvar::new(),
            outbox: Mutex::new(Outbox::default()),
            notify: Box::new(notify),
        });
        let worker = Arc::clone(&shared);
        let thread = std::thread::Builder::new()
            .name("peri-sim".into())
            .spawn(move || run(&worker))
            .expect("the OS can start one thread");
        Sim {
            shared,
            thread: Some(thread),
        }
    }

    /// Changes what is wanted; the newest request wins. Returns its version.
    pub fn request(&self, change: impl FnOnce(&mut Inputs)) -> u64 {
        let mut inbox = lock(&self.shared.inbox);
        change(&mut inbox.inputs);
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

    /// The version of the newest request.
    pub fn requested_version(&self) -> u64 {
        lock(&self.shared.inbox).version
    }

    /// The newest good snapshot.
    pub fn latest(&self) -> Option<Arc<Snapshot>> {
        lock(&self.shared.outbox).latest.clone()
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

    /// Makes the next computation panic (to test recovery), and requests one.
    pub fn inject_panic(&self) {
        lock(&self.shared.inbox).panic_next = true;
        self.request(|_| {});
    }

    /// Waits (for tests and headless use) until a snapshot or error for `version` or newer is
    /// published, or `timeout` passes. Returns whether it was.
    pub fn wait_for(&self, version: u64, timeout: std::time::Duration) -> bool {
        let end = Instant::now() + timeout;
        while Instant::now() < end {
            let out = lock(&self.shared.outbox);
            let done = out.latest.as_ref().is_some_and(|s| s.version >= version)
                || out.error.as_ref().is_some_and(|e| e.version >= version);
            drop(out);
            if done {
                return true;
            }
            std::thread::sleep(std::time::Duration::from_millis(1));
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

/// The thread's loop: wait for a request newer than the last one handled, compute it, publish.
fn run(shared: &Shared) {
    let mut handled = 0u64;
    let mut last_good: Option<Inputs> = None;
    loop {
        let (inputs, version, requested_at, panic_now) = {
            let mut inbox = lock(&shared.inbox);
            while inbox.version == handled && !inbox.shutdown {
                inbox = shared.wake.wait(inbox).unwrap_or_else(|p| p.into_inner());
            }
            if inbox.shutdown {
                return;
            }
            let panic_now = std::mem::take(&mut inbox.panic_next);
            (
                inbox.inputs.clone(),
                inbox.version,
                inbox.requested_at,
                panic_now,
            )
        };
        handled = version;
        let superseded = || lock(&shared.inbox).version != version;
        let result = catch_unwind(AssertUnwindSafe(|| {
            if panic_now {
                panic!("injected test panic");
            }
            compute(version, &inputs, requested_at, &superseded)
        }));
        let mut out = lock(&shared.outbox);
        out.computed += 1;
        match result {
            Ok(Ok(Some(snapshot))) => {
                last_good = Some(inputs);
                out.latest = Some(Arc::new(snapshot));
                out.error = None;
            }
            Ok(Ok(None)) => continue,

            Ok(Err(e)) => out.error = Some(e),
            Err(payload) => {
                let message = panic_message(payload.as_ref());
                out.panics.push(message.clone());
                out.error = Some(SimError {
                    version,
                    message: format!(
                        "the simulation failed ({message}); it goes on with the last good inputs"
                    ),
                    fields: Vec::new(),
                });
                drop(out);
                // Go on from the last good inputs, as a new request so it is computed.
                // (Without a last good state there is nothing to go back to: wait for the UI.)
                let mut inbox = lock(&shared.inbox);
                if inbox.version == version
                    && let Some(good) = &last_good
                {
                    inbox.inputs = good.clone();
                    inbox.version += 1;
                }
                drop(inbox);
                (shared.notify)();
                continue;
            }
        }
        drop(out);
        (shared.notify)();
    }
}
