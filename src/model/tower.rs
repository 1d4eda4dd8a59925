//! One tower pushing half the front plate: the compliant drive, the bellows and Coulomb
//! friction, integrated adaptively with event location (PHYSICS.md §5), and the kinematic
//! tower of PHYSICS.md §4.

use super::drive::{Drive, DriveState};
use super::kresling::Kresling;
use super::ode::{DenseStep, Dopri5, StepUnderflow, Tolerances, find_root};
use super::params::{CELLS_PER_TOWER, GRAVITY_M_PER_S2, Params};
use std::f64::consts::PI;

/// Failure of a tower simulation.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum TowerError {
    #[error(transparent)]
    Step(#[from] StepUnderflow),
    #[error("the plate did not come to rest within {0} s of the servo stopping")]
    NoRest(f64),
    #[error(
        "servo angle {target_deg:.3}° is outside 0..={max_deg:.3}° or behind the current {current_deg:.3}° (an expansion only advances)"
    )]
    BadTarget {
        target_deg: f64,
        current_deg: f64,
        max_deg: f64,
    },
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
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TowerModel {
    pub drive: Drive,
    /// Deployment order as 0-based cell indices.
    pub order: [usize; CELLS_PER_TOWER],
    /// Half-plate mass M, kg.
    pub mass_kg: f64,
    /// Friction force while sliding, μN with N = m g / 2, N.
    pub friction_n: f64,
    /// Half bellows stiffness K, N/mm.
    pub bellows_n_per_mm: f64,
    /// Bellows compression at y = 0, mm.
    pub preload_mm: f64,
    /// Servo speed ω, rad/s.
    pub omega_rad_s: f64,
    pub tol: Tolerances,
}

/// Default integrator tolerances (also used by the SciPy baseline).
pub const TOLERANCES: Tolerances = Tolerances {
    rtol: 1e-6,
    atol: 1e-6,
    h_max: 1e-2,
    controlled: 4,
};

/// How long after the servo stops the plate may keep moving before it counts as a failure.
const MAX_SETTLE_S: f64 = 30.0;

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
    pub fn rate(&self, t: f64) -> f64 {
        if t < self.t_stop() { self.omega } else { 0.0 }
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
        TowerModel {
            drive: Drive {
                cell,
                kt_nmm_per_rad: p.drive.stiffness_nmm_per_rad,
            },
            order,
            mass_kg: p.plate.mass_kg / 2.0,
            friction_n: p.feet.mu * p.plate.mass_kg * GRAVITY_M_PER_S2 / 2.0,
            bellows_n_per_mm: p.bellows.stiffness_n_per_m / 2.0 / 1000.0,
            preload_mm: p.bellows.preload_mm,
            omega_rad_s: p.drive.speed_rpm * 2.0 * PI / 60.0,
            tol: TOLERANCES,
        }
    }

    pub fn cell(&self) -> &Kresling {
        &self.drive.cell
    }

    /// Largest servo angle: every cell deployed, rad.
    pub fn max_phi(&self) -> f64 {
        CELLS_PER_TOWER as f64 * self.cell().twist_rad()
    }

    /// The tower at rest, all cells folded.
    pub fn rest_state(&self) -> TowerState {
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
        ds.force_n + self.bellows_n_per_mm * (self.preload_mm - y)
    }

    /// Right-hand side for the current mode. `warm` carries θ* from one stage to the next within
    /// a step (all stages lie close together, so this only saves Newton iterations).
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
        let power = ds.torque_nmm * servo.rate(t);
        if s.stuck {
            return [0.0, 0.0, power, 0.0];
        }
        let fd = self.drive_force(&ds, x[0]);
        let acc = (fd - self.friction_n) / self.mass_kg * 1000.0;
        [x[1], acc, power, self.friction_n * x[1]]
    }

    /// Total mechanical energy stored in the tower's half of the robot, mJ: kinetic, truss and
    /// drive spring (active and frozen cells) and bellows.
    pub fn stored_energy_mj(&self, s: &TowerState) -> f64 {
        let kinetic = 0.5 * self.mass_kg * s.x[1] * s.x[1] * 1e-3;
        let bellows = 0.5 * self.bellows_n_per_mm * (self.preload_mm - s.x[0]).powi(2);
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

    /// Drives the servo from the current angle to `target` at ω, then holds it until the plate
    /// is at rest (stop-and-stare). Appends every accepted step to `trace` when given.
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
        let dtheta = self.cell().twist_rad();
        let mut stepper = Dopri5::<4>::new(self.tol);
        loop {
            let moving = s.t_s < t_stop;
            // A hand-over is due when φ reaches the end of the active cell's range; a target
            // within 1e-9 rad of that end counts as reaching it.
            let boundary = (s.pos + 1) as f64 * dtheta;
            let handover_due = s.pos < CELLS_PER_TOWER && boundary <= servo.target + 1e-9;
            let t_handover = if !handover_due {
                f64::INFINITY
            } else if (boundary - servo.target).abs() <= 1e-9 {
                t_stop
            } else {
                servo.t0 + (boundary - servo.phi0) / servo.omega
            };
            if s.pos < CELLS_PER_TOWER && handover_due && s.t_s >= t_handover.min(t_stop) {
                s.phi_rad = if (boundary - servo.target).abs() <= 1e-9 {
                    servo.target
                } else {
                    boundary
                };
                self.hand_over(s);
                stepper.reset();
                continue;
            }
            if !moving {
                s.phi_rad = servo.target;
                if s.stuck || s.pos >= CELLS_PER_TOWER {
                    let fd = if s.pos < CELLS_PER_TOWER {
                        let ds = self.active(s.pos, s.frozen_mm, s.theta_ref, s.x[0], s.phi_rad);
                        self.drive_force(&ds, s.x[0])
                    } else {
                        f64::NEG_INFINITY
                    };
                    if fd <= self.friction_n {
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
                    s.stuck = false;
                    stepper.reset();
                }
                if s.t_s > t_stop + MAX_SETTLE_S {
                    return Err(TowerError::NoRest(MAX_SETTLE_S));
                }
            }
            let t_end = if moving {
                t_handover.min(t_stop)
            } else {
                t_stop + MAX_SETTLE_S + 1.0
            };
            if s.stuck && moving && s.pos < CELLS_PER_TOWER {
                // Check whether the drive already overcomes friction.
                let ds = self.active(s.pos, s.frozen_mm, s.theta_ref, s.x[0], servo.phi(s.t_s));
                if self.drive_force(&ds, s.x[0]) > self.friction_n {
                    s.stuck = false;
                    stepper.reset();
                }
            }
            if s.stuck && moving && s.pos < CELLS_PER_TOWER {
                self.march_stuck(&servo, s, t_end, trace.as_deref_mut());
                if !s.stuck {
                    stepper.reset();
                }
                continue;
            }
            let snapshot = s.clone();
            let warm = std::cell::Cell::new(None);
            let step = {
                let mut f = |t: f64, x: &Vec4| self.rhs(&servo, &snapshot, &warm, t, x);
                stepper.step(&mut f, s.t_s, &s.x, t_end)?
            };
            let mut end_t = step.t1();
            let mut end_x = step.y1;
            let mut switched = false;
            if !s.stuck && end_x[1] < 0.0 {
                // ẏ = 0: the plate stops; the high-friction feet forbid going back.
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
            if let Some(tr) = trace.as_deref_mut() {
                tr.push(TraceStep::of(s, recorded, servo));
            }
            s.t_s = end_t;
            s.x = end_x;
            s.phi_rad = servo.phi(end_t);
            // Without an event the last stage was evaluated at the step's end (FSAL), so its θ*
            // is the end state's.
            self.advance_reference(s, warm.get().filter(|_| !switched).map(|d| d.theta));
            if switched {
                s.stuck = true;
                stepper.reset();
            }
        }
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
        mut trace: Option<&mut Vec<TraceStep>>,
    ) {
        const MAX_STEP_RAD: f64 = std::f64::consts::PI / 180.0;
        let dt = MAX_STEP_RAD / self.omega_rad_s;
        let (pos, frozen, y) = (s.pos, s.frozen_mm, s.x[0]);
        let excess = |ds: &DriveState| self.drive_force(ds, y) - self.friction_n;
        let mut start = self.active(pos, frozen, s.theta_ref, y, servo.phi(s.t_s));
        while s.t_s < t_end {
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
