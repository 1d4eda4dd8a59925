//! One tower pushing half the front plate: the compliant drive, the bellows and Coulomb
//! friction, integrated adaptively with event location (docs/model.md §5), and the kinematic
//! tower of docs/model.md §4.

use super::drive::{Drive, DriveState};
use super::kresling::Kresling;
use super::ode::{DenseStep, Dopri5, Tolerances};
use super::params::{CELLS_PER_TOWER, GRAVITY_M_PER_S2, Params};
use super::solve1d::find_root;
use std::f64::consts::PI;

/// Failure of a tower simulation.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum TowerError {
    /// The work budget ran out (steps or simulated time); `hint` names the likely parameters.
    #[error("the simulation gave up after {steps} integration steps at t = {t_s:.3} s: {hint}")]
    Budget {
        steps: usize,
        t_s: f64,
        hint: String,
    },
    #[error("the plate was still moving {settle_s:.1} s after the servo stopped: {hint}")]
    NoRest { settle_s: f64, hint: String },
    #[error(
        "servo angle {target_deg:.3}° is outside 0..={max_deg:.3}° or behind the current {current_deg:.3}° (an expansion only advances)"
    )]
    BadTarget {
        target_deg: f64,
        current_deg: f64,
        max_deg: f64,
    },
}

/// The parameters a budget error names: what to change when a move takes too many steps.
pub const BUDGET_FIELDS: [&str; 3] = [
    "plate.mass_kg",
    "cell.bar_stiffness_n_per_mm",
    "drive.speed_rpm",
];

/// The parameters a no-rest error names: what keeps the drive just above friction.
pub const SETTLE_FIELDS: [&str; 3] = ["feet.mu", "bellows.stiffness_n_per_m", "bellows.preload_mm"];

impl TowerError {
    /// The parameters (`section.key`) or servo angles (`phi_l`, `phi_r`) the error is about,
    /// the controls a user changes to mend it.
    pub fn fields(&self) -> &'static [&'static str] {
        match self {
            TowerError::Budget { .. } => &BUDGET_FIELDS,
            TowerError::NoRest { .. } => &SETTLE_FIELDS,
            TowerError::BadTarget { .. } => &["phi_l", "phi_r"],
        }
    }
}

/// The work one servo move may take: accepted and rejected steps of every kind, and how long
/// the plate may keep moving after the servo stops. Derived from the parameters so that any
/// valid design finishes in bounded time.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Budget {
    /// Most steps (integration steps and quasi-static servo increments) per move.
    pub max_steps: usize,
    /// Longest the plate may move after the servo stops, s.
    pub settle_s: f64,
    /// Shortest natural period of the half plate on its cells, s (for messages).
    pub period_s: f64,
}

/// Extension and twist of each of a tower's cells (by cell index).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CellSet {
    /// H − H1 of each cell, mm.
    pub ext_mm: [f64; CELLS_PER_TOWER],
    /// Twist θ of each cell, rad.
    pub twist_rad: [f64; CELLS_PER_TOWER],
}

/// State vector of the integrator: y (mm), ẏ (mm/s), servo work (mJ), friction work (mJ).
pub type Vec4 = [f64; 4];

/// Constants of one tower's half-plate model, derived from `Params`.
#[derive(Debug, Clone, PartialEq)]
pub struct TowerModel {
    pub drive: Drive,
    /// Deployment order as 0-based cell indices.
    pub order: [usize; CELLS_PER_TOWER],
    /// Half-plate mass M, kg.
    pub mass_kg: f64,
    /// What the feet hold and the bellows pushes.
    pub forces: TowerForces,
    /// Servo speed ω, rad/s.
    pub omega_rad_s: f64,
    pub tol: Tolerances,
    pub budget: Budget,
    /// Where every run starts: the assembled robot at rest before any servo turns
    /// ([`TowerModel::rest_state`]), or why it never comes to rest.
    settled: Result<TowerState, TowerError>,
}

/// The forces on one half plate besides the cells': Coulomb friction at the feet and the
/// preloaded bellows (docs/model.md §5), the one place they are derived from the parameters.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TowerForces {
    /// Friction while sliding (and the most the feet hold), μN with N = m g / 2, N.
    pub friction_n: f64,
    /// Half bellows stiffness K, N/mm.
    pub bellows_n_per_mm: f64,
    /// Bellows compression y0 at y = 0, mm.
    pub preload_mm: f64,
}

impl TowerForces {
    pub fn new(p: &Params) -> TowerForces {
        TowerForces {
            friction_n: p.feet.mu * p.plate.mass_kg * GRAVITY_M_PER_S2 / 2.0,
            bellows_n_per_mm: p.bellows.stiffness_n_per_m / 2.0 / 1000.0,
            preload_mm: p.bellows.preload_mm,
        }
    }

    /// The bellows' push K (y0 − y) at half-plate position y, N.
    pub fn bellows_n(&self, y_mm: f64) -> f64 {
        self.bellows_n_per_mm * (self.preload_mm - y_mm)
    }

    /// The bellows' energy ½ K (y0 − y)², mJ.
    pub fn bellows_energy_mj(&self, y_mm: f64) -> f64 {
        0.5 * self.bellows_n_per_mm * (self.preload_mm - y_mm).powi(2)
    }

    /// What a plate sliding at y meets besides its cell: μN − K (y0 − y), N (negative: the
    /// bellows pushes harder than the feet hold).
    pub fn resistance_n(&self, y_mm: f64) -> f64 {
        self.friction_n - self.bellows_n(y_mm)
    }
}

/// Default integrator tolerances (also used by the SciPy baseline).
pub const TOLERANCES: Tolerances = Tolerances {
    rtol: 1e-6,
    atol: 1e-6,
    h_max: 1e-2,
    controlled: 4,
};

/// Everything that evolves along one tower's expansion.
#[derive(Debug, Clone, PartialEq)]
pub struct TowerState {
    pub t_s: f64,
    /// Servo angle φ, rad.
    pub phi_rad: f64,
    pub x: Vec4,
    /// Position of the active cell in the deployment order (6 = all handed over).
    pub pos: usize,
    /// Extensions of the handed-over cells, by cell index, mm (0 for the others).
    pub frozen_ext_mm: [f64; CELLS_PER_TOWER],
    /// Twists of the handed-over cells at hand-over, rad (θ1 for the others).
    pub frozen_twist_rad: [f64; CELLS_PER_TOWER],
    /// Σ frozen extensions, mm.
    pub frozen_mm: f64,
    /// Last θ* of the active cell (continuation reference), rad.
    pub theta_ref: f64,
    /// The plate is at rest, held by the feet.
    pub stuck: bool,
    /// Truss + drive-spring energy locked into handed-over cells, mJ.
    pub frozen_energy_mj: f64,
    /// Energy removed by non-smooth events (a jump of θ* at a fold; a moving plate meeting a
    /// fully handed-over, rigid tower), mJ.
    pub lost_mj: f64,
}

/// What a tower does next during a move (see [`TowerModel::advance`]).
#[derive(Debug, Clone, Copy, PartialEq)]
enum Phase {
    /// φ reached the end of the active cell's range: freeze the cell at φ, start the next.
    HandOver { phi: f64 },
    /// The servo has stopped and the feet hold the plate: the move is over.
    Done,
    /// The feet held the plate but the drive now overcomes friction: it starts to slide.
    Release,
    /// The servo turns and the feet hold the plate: march quasi-statically up to `t_end`.
    Gripped { t_end: f64 },
    /// The plate slides: integrate up to `t_end` (a hand-over, the servo stop or the settle
    /// limit).
    Sliding { t_end: f64 },
}

/// One accepted integration step with what is needed to evaluate the model inside it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TraceStep {
    pub step: DenseStep<4>,
    pub servo: Servo,
    pub pos: usize,
    pub frozen_mm: f64,
    pub frozen_ext_mm: [f64; CELLS_PER_TOWER],
    pub frozen_twist_rad: [f64; CELLS_PER_TOWER],
    pub theta_ref: f64,
    pub stuck: bool,
}

impl TraceStep {
    /// A step of a tower in state `s` (its active cell, frozen cells and mode).
    fn of(s: &TowerState, step: DenseStep<4>, servo: Servo) -> TraceStep {
        TraceStep {
            step,
            servo,
            pos: s.pos,
            frozen_mm: s.frozen_mm,
            frozen_ext_mm: s.frozen_ext_mm,
            frozen_twist_rad: s.frozen_twist_rad,
            theta_ref: s.theta_ref,
            stuck: s.stuck,
        }
    }
}

/// The servo law of one move: φ(t) = φ0 + ω (t − t0) up to the target, then held.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Servo {
    pub t0: f64,
    pub phi0: f64,
    pub target: f64,
    pub omega: f64,
}

impl Servo {
    pub fn t_stop(&self) -> f64 {
        self.t0 + (self.target - self.phi0) / self.omega
    }
    pub fn phi(&self, t: f64) -> f64 {
        if t >= self.t_stop() {
            self.target
        } else {
            self.phi0 + self.omega * (t - self.t0).max(0.0)
        }
    }
}

/// Quantities of one tower at one instant.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TowerSample {
    pub t_s: f64,
    pub phi_rad: f64,
    pub y_mm: f64,
    pub v_mm_s: f64,
    /// Active cell number 1..6, or 0 when every cell is handed over.
    pub active_cell: usize,
    pub stuck: bool,
    pub torque_nmm: f64,
    /// Extension and twist of each cell (frozen, active or folded).
    pub cells: CellSet,
}

impl TowerModel {
    pub fn new(p: &Params) -> Self {
        let cell = Kresling::new(
            p.cell.sides as usize,
            p.cell.radius_mm,
            p.cell.folded_height_mm,
            p.theta1_rad(),
            p.cell.bar_stiffness_n_per_mm,
        );
        let mut order = [0; CELLS_PER_TOWER];
        for (o, c) in order.iter_mut().zip(p.drive.snap_order) {
            *o = c as usize - 1;
        }
        let mass_kg = p.plate.mass_kg / 2.0;
        let omega_rad_s = p.drive.speed_rpm * 2.0 * PI / 60.0;
        // The stiffest the cells can hold the plate is ∂²E/∂H² ≤ n (k_a + k_b) (each bar's
        // length changes at most as fast as H): the shortest natural period of the half plate.
        let k_n_per_m = 2.0 * cell.sides as f64 * p.cell.bar_stiffness_n_per_mm * 1000.0;
        let period_s = 2.0 * PI * (mass_kg / k_n_per_m).sqrt();
        let servo_s = CELLS_PER_TOWER as f64 * cell.twist_rad() / omega_rad_s;
        let settle_s = 30.0_f64.max(1000.0 * period_s);
        // Each natural period takes some tens of steps at the tolerances while the plate slides;
        // the servo's quasi-static increments are 1° each. Both with a wide margin.
        let slide_steps = 100.0 * (servo_s + settle_s) / period_s.min(TOLERANCES.h_max);
        let budget = Budget {
            max_steps: (20_000.0 + slide_steps.min(5e6)) as usize,
            settle_s,
            period_s,
        };
        let mut model = TowerModel {
            drive: Drive {
                cell,
                kt_nmm_per_rad: p.drive.stiffness_nmm_per_rad,
            },
            order,
            mass_kg,
            forces: TowerForces::new(p),
            omega_rad_s,
            tol: TOLERANCES,
            budget,
            settled: Err(TowerError::NoRest {
                settle_s: 0.0,
                hint: String::new(),
            }),
        };
        model.settled = model.settle();
        model
    }

    /// The assembled robot before any servo turns (docs/model.md §5, "Settled rest"): where the
    /// preloaded bellows pushes harder than the feet hold (K y0 > μN) the plate slides forward,
    /// stretching the first cell of the order with the servo at 0, until the cell's force and
    /// friction balance the bellows. That state, with the clock and the work integrals at zero,
    /// is where every run starts; elsewhere it is the folded tower itself.
    fn settle(&self) -> Result<TowerState, TowerError> {
        let mut s = self.folded_state();
        self.advance(&mut s, 0.0, None)?;
        Ok(TowerState {
            t_s: 0.0,
            x: [s.x[0], 0.0, 0.0, 0.0],
            stuck: true,
            lost_mj: 0.0,
            ..s
        })
    }

    /// What to change when a move runs out of budget.
    fn budget_hint(&self) -> String {
        format!(
            "the half plate ({:.4} kg) on its cells (bars of {} N/mm) rings with a period of \
             {:.3} ms; raise {} or lower {}, or change {}",
            self.mass_kg,
            self.cell().ka_n_per_mm,
            self.budget.period_s * 1e3,
            BUDGET_FIELDS[0],
            BUDGET_FIELDS[1],
            BUDGET_FIELDS[2],
        )
    }

    fn settle_hint(&self) -> String {
        format!(
            "the drive stays just above friction; change {}, {} or {}",
            SETTLE_FIELDS[0], SETTLE_FIELDS[1], SETTLE_FIELDS[2]
        )
    }

    pub fn cell(&self) -> &Kresling {
        &self.drive.cell
    }

    /// Largest servo angle: every cell deployed, rad.
    pub fn max_phi(&self) -> f64 {
        CELLS_PER_TOWER as f64 * self.cell().twist_rad()
    }

    /// The tower at rest where every run starts: settled under the bellows before the servo
    /// turns (see `settle`), or the error that keeps it from settling.
    pub fn rest_state(&self) -> Result<TowerState, TowerError> {
        self.settled.clone()
    }

    /// How far the settled rest stands forward of the folded tower, y_s, mm (0 where the feet
    /// hold the plate against the bellows, K y0 ≤ μN, or where it never settles).
    pub fn settled_mm(&self) -> f64 {
        self.settled.as_ref().map_or(0.0, |s| s.x[0])
    }

    /// Every cell folded, at t = 0, before settling.
    pub fn folded_state(&self) -> TowerState {
        TowerState {
            t_s: 0.0,
            phi_rad: 0.0,
            x: [0.0; 4],
            pos: 0,
            frozen_ext_mm: [0.0; CELLS_PER_TOWER],
            frozen_twist_rad: [self.cell().theta1_rad; CELLS_PER_TOWER],
            frozen_mm: 0.0,
            theta_ref: self.cell().theta1_rad,
            stuck: true,
            frozen_energy_mj: 0.0,
            lost_mj: 0.0,
        }
    }

    /// The active cell's quasi-static state at plate position y and servo angle φ.
    fn active(&self, pos: usize, frozen: f64, theta_ref: f64, y: f64, phi: f64) -> DriveState {
        let c = self.cell();
        let phic = phi - pos as f64 * c.twist_rad();
        self.drive.state(c.h1_mm + y - frozen, phic, theta_ref)
    }

    /// As `active`, continuing from a nearby state of the same cell.
    fn active_from(
        &self,
        pos: usize,
        frozen: f64,
        prev: &DriveState,
        y: f64,
        phi: f64,
    ) -> DriveState {
        let c = self.cell();
        let phic = phi - pos as f64 * c.twist_rad();
        self.drive.follow(c.h1_mm + y - frozen, phic, prev)
    }

    /// Net drive on the half plate F_d = F_c + K (y0 − y), N.
    fn drive_force(&self, ds: &DriveState, y: f64) -> f64 {
        ds.force_n + self.forces.bellows_n(y)
    }

    /// Right-hand side for the current mode. `warm` carries θ* from one stage to the next, and
    /// from a step's last stage to the next step's first (all lie close together, so this only
    /// saves Newton iterations).
    fn rhs(
        &self,
        servo: &Servo,
        s: &TowerState,
        warm: &std::cell::Cell<Option<DriveState>>,
        t: f64,
        x: &Vec4,
    ) -> Vec4 {
        if s.pos >= CELLS_PER_TOWER {
            return [0.0; 4];
        }
        let ds = match warm.get() {
            Some(prev) => self.active_from(s.pos, s.frozen_mm, &prev, x[0], servo.phi(t)),
            None => self.active(s.pos, s.frozen_mm, s.theta_ref, x[0], servo.phi(t)),
        };
        warm.set(Some(ds));
        // The servo turns through the whole of a segment that starts before it stops (segments
        // end exactly at the stop): the rate's left limit, also at the segment's last instant.
        let rate = if s.t_s < servo.t_stop() {
            servo.omega
        } else {
            0.0
        };
        let power = ds.torque_nmm * rate;
        if s.stuck {
            return [0.0, 0.0, power, 0.0];
        }
        let fd = self.drive_force(&ds, x[0]);
        let acc = (fd - self.forces.friction_n) / self.mass_kg * 1000.0;
        [x[1], acc, power, self.forces.friction_n * x[1]]
    }

    /// Total mechanical energy stored in the tower's half of the robot, mJ: kinetic, truss and
    /// drive spring (active and frozen cells) and bellows.
    pub fn stored_energy_mj(&self, s: &TowerState) -> f64 {
        let kinetic = 0.5 * self.mass_kg * s.x[1] * s.x[1] * 1e-3;
        let bellows = self.forces.bellows_energy_mj(s.x[0]);
        let active = if s.pos < CELLS_PER_TOWER {
            let ds = self.active(s.pos, s.frozen_mm, s.theta_ref, s.x[0], s.phi_rad);
            ds.truss_mj + ds.spring_mj
        } else {
            0.0
        };
        kinetic + bellows + active + s.frozen_energy_mj
    }

    fn hand_over(&self, s: &mut TowerState) {
        let c = *self.cell();
        if s.pos < CELLS_PER_TOWER {
            let ds = self.active(s.pos, s.frozen_mm, s.theta_ref, s.x[0], s.phi_rad);
            s.frozen_energy_mj += ds.truss_mj + ds.spring_mj;
            s.frozen_ext_mm[self.order[s.pos]] = s.x[0] - s.frozen_mm;
            s.frozen_twist_rad[self.order[s.pos]] = ds.theta;
            s.frozen_mm = s.x[0];
            s.pos += 1;
            s.theta_ref = c.theta1_rad;
        }
        if s.pos >= CELLS_PER_TOWER && !s.stuck {
            // A fully deployed tower is rigid: the plate stops dead.
            s.lost_mj += 0.5 * self.mass_kg * s.x[1] * s.x[1] * 1e-3;
            s.x[1] = 0.0;
            s.stuck = true;
        }
    }

    /// Updates θ_ref after an accepted step; `theta` is θ* at the step's end if known.
    fn advance_reference(&self, s: &mut TowerState, theta: Option<f64>) {
        if s.pos >= CELLS_PER_TOWER {
            return;
        }
        let c = self.cell();
        let phic = s.phi_rad - s.pos as f64 * c.twist_rad();
        let h = c.h1_mm + s.x[0] - s.frozen_mm;
        let theta = theta.unwrap_or_else(|| self.drive.theta_star(h, phic, s.theta_ref));
        if (theta - s.theta_ref).abs() > 0.2 {
            let after = self.drive.state_at(h, phic, theta);
            self.book_fold(s, s.theta_ref, &after);
        }
        s.theta_ref = theta;
    }

    /// What the tower does next in a move from state `s` under `servo`.
    fn phase(&self, s: &TowerState, servo: &Servo) -> Phase {
        let t_stop = servo.t_stop();
        let moving = s.t_s < t_stop;
        if s.pos < CELLS_PER_TOWER {
            // A hand-over is due when φ reaches the end of the active cell's range; a target
            // within 1e-9 rad of that end counts as reaching it.
            let boundary = (s.pos + 1) as f64 * self.cell().twist_rad();
            if boundary <= servo.target + 1e-9 {
                let at_target = (boundary - servo.target).abs() <= 1e-9;
                let t_handover = if at_target {
                    t_stop
                } else {
                    servo.t0 + (boundary - servo.phi0) / servo.omega
                };
                if s.t_s >= t_handover.min(t_stop) {
                    let phi = if at_target { servo.target } else { boundary };
                    return Phase::HandOver { phi };
                }
                if moving {
                    return self.held_or_sliding(s, servo, t_handover.min(t_stop));
                }
            } else if moving {
                return self.held_or_sliding(s, servo, t_stop);
            }
        }
        if moving {
            // Every cell handed over (the tower is rigid) while the servo still turns.
            return Phase::Sliding { t_end: t_stop };
        }
        if s.stuck || s.pos >= CELLS_PER_TOWER {
            let fd = if s.pos < CELLS_PER_TOWER {
                let ds = self.active(s.pos, s.frozen_mm, s.theta_ref, s.x[0], servo.target);
                self.drive_force(&ds, s.x[0])
            } else {
                f64::NEG_INFINITY
            };
            return if fd <= self.forces.friction_n {
                Phase::Done
            } else {
                Phase::Release
            };
        }
        Phase::Sliding {
            t_end: t_stop + self.budget.settle_s + 1.0,
        }
    }

    /// While the servo turns: a held plate stays held until the drive overcomes friction.
    fn held_or_sliding(&self, s: &TowerState, servo: &Servo, t_end: f64) -> Phase {
        if !s.stuck {
            return Phase::Sliding { t_end };
        }
        let ds = self.active(s.pos, s.frozen_mm, s.theta_ref, s.x[0], servo.phi(s.t_s));
        if self.drive_force(&ds, s.x[0]) > self.forces.friction_n {
            Phase::Release
        } else {
            Phase::Gripped { t_end }
        }
    }

    /// Drives the servo from the current angle to `target` at ω, then holds it until the plate
    /// is at rest (stop-and-stare). Appends every accepted step to `trace` when given.
    ///
    /// A state machine over [`Phase`]: hand-overs at the ends of the cells' ranges, quasi-static
    /// marching while the feet hold the plate, adaptive integration while it slides, and the end
    /// of the move once the servo has stopped and the plate is held. Runs within the model's
    /// [`Budget`].
    pub fn advance(
        &self,
        s: &mut TowerState,
        target: f64,
        mut trace: Option<&mut Vec<TraceStep>>,
    ) -> Result<(), TowerError> {
        let max = self.max_phi();
        if !(target.is_finite() && target >= s.phi_rad - 1e-12 && target <= max + 1e-9) {
            return Err(TowerError::BadTarget {
                target_deg: target.to_degrees(),
                current_deg: s.phi_rad.to_degrees(),
                max_deg: max.to_degrees(),
            });
        }
        let servo = Servo {
            t0: s.t_s,
            phi0: s.phi_rad,
            target: target.min(max),
            omega: self.omega_rad_s,
        };
        let t_stop = servo.t_stop();
        let mut stepper = Dopri5::<4>::new(self.tol);
        // The active cell's last quasi-static state while the plate slides: each step's first
        // stage continues from the previous step's last (see `rhs`).
        let warm = std::cell::Cell::new(None);
        let mut steps = 0usize;
        // Whether the last integration step was taken with the servo turning.
        let mut servo_turned = false;
        loop {
            if steps > self.budget.max_steps {
                return Err(TowerError::Budget {
                    steps,
                    t_s: s.t_s,
                    hint: self.budget_hint(),
                });
            }
            match self.phase(s, &servo) {
                Phase::HandOver { phi } => {
                    s.phi_rad = phi;
                    self.hand_over(s);
                    stepper.reset();
                    warm.set(None);
                }
                Phase::Done => {
                    s.phi_rad = servo.target;
                    if let Some(tr) = trace.as_deref_mut() {
                        // Mark the final rest so that samples after it read as held.
                        let rest = DenseStep::linear(s.t_s, s.t_s, s.x, s.x);
                        tr.push(TraceStep {
                            stuck: true,
                            ..TraceStep::of(s, rest, servo)
                        });
                    }
                    return Ok(());
                }
                Phase::Release => {
                    if s.t_s >= t_stop {
                        s.phi_rad = servo.target;
                    }
                    s.stuck = false;
                    stepper.reset();
                    warm.set(None);
                }
                Phase::Gripped { t_end } => {
                    self.march_stuck(&servo, s, t_end, &mut steps, trace.as_deref_mut());
                    if !s.stuck {
                        stepper.reset();
                    }
                    warm.set(None);
                }
                Phase::Sliding { t_end } => {
                    // The right-hand side changes where the servo stops (its rate drops to
                    // zero): the derivative carried over from the step that ended there is the
                    // turning servo's, and reusing it would fail every step after it until the
                    // step size had shrunk to nothing.
                    let turning = s.t_s < t_stop;
                    if servo_turned && !turning {
                        stepper.forget_derivative();
                    }
                    servo_turned = turning;
                    if s.t_s >= t_stop {
                        s.phi_rad = servo.target;
                        if s.t_s > t_stop + self.budget.settle_s {
                            return Err(TowerError::NoRest {
                                settle_s: self.budget.settle_s,
                                hint: self.settle_hint(),
                            });
                        }
                    }
                    steps += 1;
                    self.slide(s, &servo, t_end, &mut stepper, &warm, trace.as_deref_mut())
                        .map_err(|_| TowerError::Budget {
                            steps,
                            t_s: s.t_s,
                            hint: self.budget_hint(),
                        })?;
                }
            }
        }
    }

    /// One accepted integration step of a sliding plate towards `t_end`, stopping early where
    /// the plate comes to rest (ẏ = 0: the high-friction feet forbid going back).
    fn slide(
        &self,
        s: &mut TowerState,
        servo: &Servo,
        t_end: f64,
        stepper: &mut Dopri5<4>,
        warm: &std::cell::Cell<Option<DriveState>>,
        trace: Option<&mut Vec<TraceStep>>,
    ) -> Result<(), super::ode::StepUnderflow> {
        let snapshot = s.clone();
        let step = {
            let mut f = |t: f64, x: &Vec4| self.rhs(servo, &snapshot, warm, t, x);
            stepper.step(&mut f, s.t_s, &s.x, t_end)?
        };
        let mut end_t = step.t1();
        let mut end_x = step.y1;
        let mut switched = false;
        if !s.stuck && end_x[1] < 0.0 {
            let tr = find_root(
                |t| step.at(t)[1],
                step.t0,
                step.t1(),
                step.y0[1],
                end_x[1],
                1e-13,
            );
            end_t = tr;
            end_x = step.at(tr);
            end_x[1] = 0.0;
            switched = true;
        }
        let mut recorded = step;
        if switched {
            recorded.truncate(end_t, end_x);
        }
        if let Some(tr) = trace {
            tr.push(TraceStep::of(s, recorded, *servo));
        }
        s.t_s = end_t;
        s.x = end_x;
        s.phi_rad = servo.phi(end_t);
        // Without an event the last stage was evaluated at the step's end (FSAL), so its θ* is
        // the end state's.
        self.advance_reference(s, warm.get().filter(|_| !switched).map(|d| d.theta));
        if switched {
            s.stuck = true;
            stepper.reset();
            warm.set(None);
        }
        Ok(())
    }

    /// Advances a plate held by the feet while the servo turns, until the drive overcomes
    /// friction (then `s.stuck` is cleared) or `t_end`. The cell's twist follows
    /// quasi-statically, so there is nothing to integrate but the servo's work, which equals
    /// the rise of truss + drive-spring energy exactly (V_θ = 0 along the way). The servo is
    /// stepped in increments of at most 1° so that a short excursion of the drive above μN is
    /// not stepped over; a crossing is located by root finding.
    fn march_stuck(
        &self,
        servo: &Servo,
        s: &mut TowerState,
        t_end: f64,
        steps: &mut usize,
        mut trace: Option<&mut Vec<TraceStep>>,
    ) {
        const MAX_STEP_RAD: f64 = std::f64::consts::PI / 180.0;
        let dt = MAX_STEP_RAD / self.omega_rad_s;
        let (pos, frozen, y) = (s.pos, s.frozen_mm, s.x[0]);
        let excess = |ds: &DriveState| self.drive_force(ds, y) - self.forces.friction_n;
        let mut start = self.active(pos, frozen, s.theta_ref, y, servo.phi(s.t_s));
        while s.t_s < t_end && *steps <= self.budget.max_steps {
            *steps += 1;
            let t0 = s.t_s;
            let t1 = (t0 + dt).min(t_end);
            let at = |t: f64| self.active_from(pos, frozen, &start, y, servo.phi(t));
            let mut end = at(t1);
            let mut t_stop = t1;
            let slips = excess(&end) > 0.0;
            if slips {
                t_stop = find_root(
                    |t| excess(&at(t)),
                    t0,
                    t1,
                    excess(&start),
                    excess(&end),
                    1e-13,
                );
                end = at(t_stop);
            }
            let mut x1 = s.x;
            x1[2] += (end.truss_mj + end.spring_mj) - (start.truss_mj + start.spring_mj);
            if let Some(tr) = trace.as_deref_mut() {
                let step = DenseStep::linear(t0, t_stop, s.x, x1);
                tr.push(TraceStep {
                    theta_ref: start.theta,
                    stuck: true,
                    ..TraceStep::of(s, step, *servo)
                });
            }
            s.t_s = t_stop;
            s.x = x1;
            s.phi_rad = servo.phi(t_stop);
            self.book_fold(s, start.theta, &end);
            s.theta_ref = end.theta;
            start = end;
            if slips {
                s.stuck = false;
                return;
            }
        }
    }

    /// Books the energy a jump of θ* releases between two consecutive quasi-static states (a
    /// fold: the followed minimum vanished). Within a step θ* moves smoothly by far less than
    /// 0.2 rad; a larger move is a jump.
    fn book_fold(&self, s: &mut TowerState, theta_before: f64, after: &DriveState) {
        if (after.theta - theta_before).abs() > 0.2 {
            let c = self.cell();
            let phic = s.phi_rad - s.pos as f64 * c.twist_rad();
            let h = c.h1_mm + s.x[0] - s.frozen_mm;
            let old = self.drive.state_at(h, phic, theta_before);
            s.lost_mj += (old.truss_mj + old.spring_mj) - (after.truss_mj + after.spring_mj);
        }
    }

    /// Evaluates the tower inside a recorded step at time `t`.
    /// Past the end of the step the tower is taken to be at rest, as it was at the end.
    pub fn sample(&self, ts: &TraceStep, t: f64) -> TowerSample {
        let at_rest = t > ts.step.t1();
        let x = ts.step.at(t.min(ts.step.t1()));
        let phi = ts.servo.phi(t);
        let mut cells = CellSet {
            ext_mm: ts.frozen_ext_mm,
            twist_rad: ts.frozen_twist_rad,
        };
        let (active_cell, torque) = if ts.pos < CELLS_PER_TOWER {
            let ds = self.active(ts.pos, ts.frozen_mm, ts.theta_ref, x[0], phi);
            cells.ext_mm[self.order[ts.pos]] = x[0] - ts.frozen_mm;
            cells.twist_rad[self.order[ts.pos]] = ds.theta;
            (self.order[ts.pos] + 1, ds.torque_nmm)
        } else {
            (0, 0.0)
        };
        TowerSample {
            t_s: t,
            phi_rad: phi,
            y_mm: x[0],
            v_mm_s: if ts.stuck || at_rest { 0.0 } else { x[1] },
            active_cell,
            stuck: ts.stuck || at_rest,
            torque_nmm: torque,
            cells,
        }
    }

    /// Extensions and twists of a state's cells (frozen ones, the active one at its last θ*,
    /// folded ones at θ1).
    pub fn cells(&self, s: &TowerState) -> CellSet {
        let mut cells = CellSet {
            ext_mm: s.frozen_ext_mm,
            twist_rad: s.frozen_twist_rad,
        };
        if s.pos < CELLS_PER_TOWER {
            cells.ext_mm[self.order[s.pos]] = s.x[0] - s.frozen_mm;
            cells.twist_rad[self.order[s.pos]] = s.theta_ref;
        }
        cells
    }

    /// Kinematic model at servo angle φ (no mass, no loads, k_t → ∞): extensions and twists
    /// (θ = θ1 − φc, the servo twist imposed).
    pub fn kinematic_cells(&self, phi: f64) -> CellSet {
        let c = self.cell();
        let dtheta = c.twist_rad();
        let mut cells = CellSet {
            ext_mm: [0.0; CELLS_PER_TOWER],
            twist_rad: [c.theta1_rad; CELLS_PER_TOWER],
        };
        for (k, &cell) in self.order.iter().enumerate() {
            let start = k as f64 * dtheta;
            if phi >= start + dtheta - 1e-9 {
                cells.ext_mm[cell] = c.stroke_mm();
                cells.twist_rad[cell] = c.theta2_rad;
            } else if phi > start {
                let theta = c.theta1_rad - (phi - start);
                cells.ext_mm[cell] = c.kinematic_height(theta) - c.h1_mm;
                cells.twist_rad[cell] = theta;
            }
        }
        cells
    }
}
