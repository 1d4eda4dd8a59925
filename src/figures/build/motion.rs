//! The figures of the robot moving: the expansion over a gait, the front-plate paths, the
//! servo torque demand and the back plate's path on the floor.

use super::common::{deg, hand_overs, kinematic_along, lead, sample, servo_axis, snaps};
use super::{FigureError, Parts};
use crate::figures::palette as pal;
use crate::figures::{Axis, Cursor, Mark, MarkKind, Panel, Series, Shape};
use crate::model::robot::{GAIT_STEPS, Gait, Robot, ServoRangeError, TraceSample};
use crate::model::timeline::Cycles;

pub(super) fn gait_expansion(robot: &Robot, gait: Gait) -> Result<Parts, FigureError> {
    let rows = sample(robot, &gait.schedule_rad(), 4000)?;
    let kin = kinematic_along(robot, &rows);
    let table = robot.gait(gait)?;
    let mut panel = Panel::new(
        format!("{} gait", gait.name()),
        servo_axis("servo rotation max(φL, φR)"),
        Axis::new("forward expansion y (mm)", "expansion_mm"),
    );
    panel.series.push(Series::line(
        "dynamic",
        pal::DYNAMIC,
        rows.iter().map(|r| [deg(lead(r)), r.pose.y_mm]).collect(),
    ));
    panel.series.push(Series::dashed(
        "kinematic",
        pal::KINEMATIC,
        rows.iter()
            .zip(&kin)
            .map(|(r, k)| [deg(lead(r)), k.y_mm])
            .collect(),
    ));
    let step_x = |k: usize| {
        let (l, r) = gait.step_deg(k);
        l.max(r)
    };
    panel.series.push(Series::points(
        "dynamic, stop-and-stare steps",
        pal::DYNAMIC,
        Shape::Circle,
        table
            .iter()
            .enumerate()
            .map(|(k, s)| [step_x(k), s.dynamic.y_mm])
            .collect(),
    ));
    panel.series.push(Series::points(
        "kinematic steps",
        pal::KINEMATIC,
        Shape::Square,
        table
            .iter()
            .enumerate()
            .map(|(k, s)| [step_x(k), s.kinematic.y_mm])
            .collect(),
    ));
    panel.marks = hand_overs(robot, step_x(GAIT_STEPS).to_radians());
    for i in snaps(robot, &rows, gait != Gait::Left) {
        let r = &rows[i];
        panel.marks.push(Mark::point(
            MarkKind::Snap,
            "snap",
            deg(lead(r)),
            r.pose.y_mm,
        ));
    }
    panel.cursor = Some(Cursor::ServoDeg);
    let (d, k) = (
        table[GAIT_STEPS].dynamic.y_mm,
        table[GAIT_STEPS].kinematic.y_mm,
    );
    Ok((
        format!("Forward expansion over the {} gait", gait.name()),
        format!(
            "Stop-and-stare steps of Table 1; after step 4 the dynamic model reaches {d:.2} mm, {:.0} % of the kinematic {k:.2} mm.",
            100.0 * d / k
        ),
        vec![panel],
    ))
}

pub(super) fn servo_error(field: &'static str) -> impl Fn(ServoRangeError) -> FigureError {
    move |e| FigureError::Input {
        message: e.to_string(),
        fields: vec![field.to_string()],
    }
}

pub(super) fn paths(robot: &Robot, phi_deg: [f64; 2]) -> Result<Parts, FigureError> {
    let mut panel = Panel::new(
        "front-plate centroid",
        Axis::new("x (mm), robot's right +", "x_mm"),
        Axis::new("y (mm), forward +", "y_mm"),
    );
    panel.equal_aspect = true;
    for (g, colour) in Gait::ALL.into_iter().zip(pal::GAITS) {
        let rows = sample(robot, &g.schedule_rad(), 2000)?;
        let kin = kinematic_along(robot, &rows);
        panel.series.push(Series::line(
            format!("{}, dynamic", g.name()),
            colour,
            rows.iter().map(|r| [r.pose.x_mm, r.pose.y_mm]).collect(),
        ));
        panel.series.push(Series::dashed(
            format!("{}, kinematic", g.name()),
            colour,
            kin.iter().map(|k| [k.x_mm, k.y_mm]).collect(),
        ));
    }
    let (l, r) = (
        robot
            .servo_rad("phi_l", phi_deg[0])
            .map_err(servo_error("phi_l"))?,
        robot
            .servo_rad("phi_r", phi_deg[1])
            .map_err(servo_error("phi_r"))?,
    );
    let rows = sample(robot, &[(l, r)], 2000)?;
    panel.series.push(Series::line(
        "both servos from rest to (φL, φR)",
        pal::CURRENT,
        rows.iter().map(|r| [r.pose.x_mm, r.pose.y_mm]).collect(),
    ));
    Ok((
        "Front-plate paths of the three gaits".into(),
        format!(
            "The centroid of the front plate over steps 1–4 of each gait, back plate fixed; solid: dynamic, dashed: kinematic; black: both servos driven from rest to φL = {:.1}°, φR = {:.1}°.",
            phi_deg[0], phi_deg[1]
        ),
        vec![panel],
    ))
}

pub(super) fn torque(robot: &Robot, gait: Gait) -> Result<Parts, FigureError> {
    let rows = sample(robot, &gait.schedule_rad(), 4000)?;
    let mut panel = Panel::new(
        format!("{} gait", gait.name()),
        Axis::new("simulation time t (s)", "time_s"),
        Axis::new("servo torque demand (N·mm)", "torque_nmm"),
    );
    panel.series.push(Series::line(
        "left tower",
        pal::LEFT,
        rows.iter().map(|r| [r.t_s, r.left.torque_nmm]).collect(),
    ));
    panel.series.push(Series::line(
        "right tower",
        pal::RIGHT,
        rows.iter().map(|r| [r.t_s, r.right.torque_nmm]).collect(),
    ));
    for left in [true, false] {
        let side = if left { "left" } else { "right" };
        let tower = |r: &TraceSample| if left { r.left } else { r.right };
        for w in rows.windows(2) {
            if tower(&w[1]).active_cell != tower(&w[0]).active_cell {
                panel.marks.push(Mark::vline(
                    MarkKind::HandOver,
                    format!("{side} hand-over"),
                    w[1].t_s,
                ));
            }
        }
        for i in snaps(robot, &rows, left) {
            let r = &rows[i];
            panel.marks.push(Mark::point(
                MarkKind::Snap,
                format!("{side} snap"),
                r.t_s,
                tower(r).torque_nmm,
            ));
        }
    }
    panel.cursor = Some(Cursor::TimeS);
    let mut plates = Panel::new(
        "half plates",
        Axis::new("simulation time t (s)", "time_s"),
        Axis::new("half-plate expansion y (mm)", "expansion_mm"),
    );
    plates.series.push(Series::line(
        "left tower",
        pal::LEFT,
        rows.iter().map(|r| [r.t_s, r.left.y_mm]).collect(),
    ));
    plates.series.push(Series::line(
        "right tower",
        pal::RIGHT,
        rows.iter().map(|r| [r.t_s, r.right.y_mm]).collect(),
    ));
    plates.marks = panel.marks.iter().filter(|m| m.vertical).cloned().collect();
    plates.cursor = Some(Cursor::TimeS);
    let peak = rows
        .iter()
        .map(|r| r.left.torque_nmm.abs().max(r.right.torque_nmm.abs()))
        .fold(0.0, f64::max);
    Ok((
        format!("Servo torque demand over the {} gait", gait.name()),
        format!(
            "Torque each servo must give its tower through the drive stiffness; peak {peak:.2} N·mm (servo sizing)."
        ),
        vec![panel],
    ))
}

pub(super) fn floor_path(robot: &Robot, cycles: usize) -> Result<Parts, FigureError> {
    let cycles = Cycles::new(cycles)
        .map_err(|e| FigureError::Input {
            message: e.to_string(),
            fields: vec!["cycles".into()],
        })?
        .get();
    let mut panel = Panel::new(
        format!("{cycles} crawl cycles"),
        Axis::new("floor x (mm)", "x_mm"),
        Axis::new("floor y (mm)", "y_mm"),
    );
    panel.equal_aspect = true;
    for (g, colour) in Gait::ALL.into_iter().zip(pal::GAITS) {
        let mut pts = vec![[0.0, 0.0]];
        pts.extend(robot.crawl(g, cycles)?.iter().map(|f| [f.x_mm, f.y_mm]));
        panel
            .series
            .push(Series::line(g.name(), colour, pts.clone()));
        panel.series.push(Series::points(
            format!("{}, after each cycle", g.name()),
            colour,
            Shape::Circle,
            pts,
        ));
    }
    Ok((
        "The back plate's path on the floor".into(),
        "Each cycle expands through the gait (back feet grip) and contracts as its reversal (front feet grip): the body moves by the same rigid motion every cycle.".into(),
        vec![panel],
    ))
}
