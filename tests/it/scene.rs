//! The scene builder (CPU only): vertex counts, crease lengths, plate orientation, symmetry,
//! camera framing.

use glam::{Vec3, Vec4Swizzles};
use peri::colors;
use peri::model::params::Params;
use peri::model::robot::{FloorPose, Gait, Robot};
use peri::scene::camera::{Camera, CameraPreset};
use peri::scene::compose::gait_scene;
use peri::scene::{
    CellPhase, CellShape, RobotShape, SceneData, SceneOptions, SceneState, build, build_with,
};

fn robot() -> Robot {
    Robot::new(&Params::defaults())
}

fn shape_with(h: f64, theta: f64, beta: f64, psi: f64) -> RobotShape {
    let r = robot();
    let c = *r.tower.cell();
    let cell = CellShape {
        height_mm: h,
        twist_rad: theta,
        phase: CellPhase::Deployed,
    };
    RobotShape {
        sides: c.sides,
        radius_mm: c.radius_mm,
        folded_height_mm: c.h1_mm,
        spacing_mm: r.spacing_mm,
        left: [cell; 6],
        right: [cell; 6],
        beta_rad: beta,
        psi_rad: psi,
        back: FloorPose {
            x_mm: 0.0,
            y_mm: 0.0,
            heading_rad: 0.0,
        },
        expanding: true,
        sliding: [false; 2],
    }
}

fn built(state: &SceneState) -> SceneData {
    let mut d = SceneData::default();
    build(state, &mut d);
    d
}

fn plain(shape: RobotShape) -> SceneState {
    SceneState {
        robot: shape,
        ghost: None,
        trace_mm: Vec::new(),
    }
}

fn segments(d: &SceneData, color: [f32; 4]) -> Vec<f32> {
    d.lines
        .chunks_exact(2)
        .filter(|s| s[0].color == color)
        .map(|s| (Vec3::from(s[0].position) - Vec3::from(s[1].position)).length())
        .collect()
}

#[test]
fn vertex_counts() {
    let rest = built(&gait_scene(&robot(), Gait::Forward, 0, false).unwrap());
    // 12 cells × 2n triangles (n = 6) + 10 boxes (2 plates, 4 markers, 4 feet) × 12 triangles.
    assert_eq!(rest.opaque.len(), 3 * (12 * 12 + 10 * 12));
    // Bellows: 48 rings × 24 quads × 2 triangles; shadows: 10 triangles under each plate
    // and foot.
    assert_eq!(rest.translucent.len(), 3 * (48 * 24 * 2 + 6 * 10));
    // Creases: 4 segments per polygon side per cell.
    assert_eq!(segments(&rest, colors::MOUNTAIN).len(), 72);
    assert_eq!(segments(&rest, colors::VALLEY).len(), 72);
    let ghost = built(&gait_scene(&robot(), Gait::Forward, 4, true).unwrap());
    // The ghost adds 12 cells and one front plate, translucent.
    assert_eq!(
        ghost.translucent.len(),
        rest.translucent.len() + 3 * (12 * 12 + 12)
    );
    let mut p5 = Params::defaults();
    p5.cell.sides = 5;
    p5.cell.folded_twist_deg = 70.0;
    let five = built(&gait_scene(&Robot::new(&p5), Gait::Forward, 0, false).unwrap());
    assert_eq!(five.opaque.len(), 3 * (12 * 10 + 10 * 12));
}

#[test]
fn stable_cells_have_the_stress_free_crease_lengths() {
    let c = *robot().tower.cell();
    for (h, theta) in [(c.h1_mm, c.theta1_rad), (c.h2_mm, c.theta2_rad)] {
        let d = built(&plain(shape_with(h, theta, 0.0, 0.0)));
        for len in segments(&d, colors::MOUNTAIN) {
            assert!(
                (len as f64 - c.a0_mm).abs() < 1e-3,
                "short diagonal {len} vs a0 = {}",
                c.a0_mm
            );
        }
        for len in segments(&d, colors::VALLEY) {
            assert!(
                (len as f64 - c.b0_mm).abs() < 1e-3,
                "long diagonal {len} vs b0 = {}",
                c.b0_mm
            );
        }
        for len in segments(&d, colors::EDGE) {
            assert!((len as f64 - c.edge_mm()).abs() < 1e-3, "edge {len}");
        }
    }
}

#[test]
fn gait_poses_keep_stable_cells_stress_free() {
    // At the rest pose every cell is folded: the drawn creases are a0 and b0.
    let c = *robot().tower.cell();
    let d = built(&gait_scene(&robot(), Gait::Forward, 0, false).unwrap());
    assert!(
        segments(&d, colors::MOUNTAIN)
            .iter()
            .all(|l| (*l as f64 - c.a0_mm).abs() < 1e-3)
    );
}

#[test]
fn psi_rotates_the_front_plate() {
    let c = *robot().tower.cell();
    for psi in [0.0f64, 0.2, -0.35] {
        let d = built(&plain(shape_with(c.h1_mm, c.theta1_rad, psi / 2.0, psi)));
        let axis = Vec3::new(-(psi.sin() as f32), psi.cos() as f32, 0.0);
        // The front plate is the plate-coloured box furthest forward; its faces include ±u(ψ).
        let front: Vec<_> = d
            .opaque
            .iter()
            .filter(|v| v.color == colors::PLATE && v.position[1] > 30.0)
            .collect();
        assert!(!front.is_empty());
        assert!(
            front
                .iter()
                .any(|v| Vec3::from(v.normal).dot(axis) > 0.9999),
            "ψ = {psi}"
        );
        let back: Vec<_> = d
            .opaque
            .iter()
            .filter(|v| v.color == colors::PLATE && v.position[1] < 30.0)
            .collect();
        assert!(
            back.iter()
                .any(|v| Vec3::from(v.normal).dot(Vec3::Y) > 0.9999)
        );
    }
}

/// Every point of `a`, mirrored in x, has a point of `b` within 1e-3 mm (and the counts match).
fn mirror_match(a: &[peri::scene::MeshVertex], b: &[peri::scene::MeshVertex]) -> bool {
    a.len() == b.len()
        && a.iter().all(|p| {
            let m = Vec3::new(-p.position[0], p.position[1], p.position[2]);
            b.iter()
                .any(|q| (Vec3::from(q.position) - m).length() < 1e-3)
        })
}

#[test]
fn mirrored_inputs_give_mirrored_geometry() {
    let r = robot();
    let left = gait_scene(&r, Gait::Left, 4, false).unwrap();
    let right = gait_scene(&r, Gait::Right, 4, false).unwrap();
    // The right gait is the mirror image of the left one, and the scene follows.
    let (a, b) = (built(&left), built(&right));
    assert!(mirror_match(&a.opaque, &b.opaque));
    assert!(mirror_match(&a.translucent, &b.translucent));
    // The same holds for a shape mirrored directly.
    let m = built(&plain(left.robot.mirrored()));
    let o = built(&plain(left.robot.clone()));
    assert!(mirror_match(&o.opaque, &m.opaque));
    assert_ne!(a.opaque, b.opaque, "and the two turns do differ");
}

#[test]
fn the_back_plate_pose_moves_the_whole_robot() {
    let r = robot();
    let s = gait_scene(&r, Gait::Forward, 2, false).unwrap();
    let moved = SceneState {
        robot: s.robot.clone().placed(
            FloorPose {
                x_mm: 10.0,
                y_mm: 20.0,
                heading_rad: 0.0,
            },
            true,
        ),
        ..s.clone()
    };
    let (a, b) = (built(&s), built(&moved));
    for (p, q) in a.opaque.iter().zip(&b.opaque) {
        assert!(
            (q.position[0] - p.position[0] - 10.0).abs() < 1e-3
                && (q.position[1] - p.position[1] - 20.0).abs() < 1e-3
        );
    }
}

#[test]
fn feet_show_which_material_grips() {
    let s = gait_scene(&robot(), Gait::Forward, 1, false).unwrap();
    let count = |d: &SceneData, c: [f32; 4]| d.opaque.iter().filter(|v| v.color == c).count();
    let exp = built(&s);
    let con = built(&plain(s.robot.clone().placed(s.robot.back, false)));
    // Expanding: the back pair grips (high-friction down), the front pair slides; and back.
    assert_eq!(count(&exp, colors::FOOT_GRIP), 2 * 36);
    assert_eq!(count(&exp, colors::FOOT_SLIDE), 2 * 36);
    let back_grips = |d: &SceneData| {
        d.opaque
            .iter()
            .filter(|v| v.color == colors::FOOT_GRIP)
            .all(|v| v.position[1] < 10.0)
    };
    assert!(back_grips(&exp));
    assert!(!back_grips(&con));
}

#[test]
fn buffers_are_reused_between_frames() {
    let s = gait_scene(&robot(), Gait::Left, 3, true).unwrap();
    let mut d = SceneData::default();
    build(&s, &mut d);
    let caps = (
        d.opaque.capacity(),
        d.translucent.capacity(),
        d.lines.capacity(),
    );
    let first = d.clone();
    build(&s, &mut d);
    assert_eq!(d, first, "deterministic");
    assert_eq!(
        caps,
        (
            d.opaque.capacity(),
            d.translucent.capacity(),
            d.lines.capacity()
        ),
        "no reallocation"
    );
}

#[test]
fn camera_presets_frame_the_robot() {
    let s = gait_scene(&robot(), Gait::Left, 4, false).unwrap();
    let d = built(&s);
    let b = d.robot_bounds.unwrap();
    for preset in CameraPreset::ALL {
        for aspect in [1.6f32, 1.0, 0.6] {
            let cam = Camera::framing(preset, &b, aspect);
            let vp = cam.view_proj();
            for v in &d.opaque {
                let clip = vp * Vec3::from(v.position).extend(1.0);
                let ndc = clip.xyz() / clip.w;
                assert!(
                    ndc.x.abs() <= 1.0 && ndc.y.abs() <= 1.0 && (0.0..=1.0).contains(&ndc.z),
                    "{preset:?} {aspect}: {ndc}"
                );
            }
        }
    }
    // Top view: forward (+Y) is up in the image, the robot's right (+X) is right.
    let top = Camera::framing(CameraPreset::Top, &b, 1.6).view_proj();
    let ndc = |p: Vec3| {
        let c = top * p.extend(1.0);
        c.xyz() / c.w
    };
    let c = b.center();
    assert!(ndc(c + Vec3::Y * 10.0).y > ndc(c).y && ndc(c + Vec3::X * 10.0).x > ndc(c).x);
}

#[test]
fn orbit_pan_and_zoom_move_the_camera() {
    let b = built(&gait_scene(&robot(), Gait::Forward, 0, false).unwrap())
        .robot_bounds
        .unwrap();
    let mut cam = Camera::framing(CameraPreset::Iso, &b, 1.5);
    let (eye, target, dist) = (cam.eye(), cam.target, cam.distance);
    cam.orbit(0.3, 0.1);
    assert!((cam.eye() - target).length() - dist < 1e-3 && cam.eye() != eye);
    cam.zoom(0.5);
    assert!((cam.distance - dist * 0.5).abs() < 1e-3);
    cam.pan(0.1, 0.0);
    assert!(cam.target != target);
    cam.orbit(0.0, 10.0);
    assert!(cam.pitch <= std::f32::consts::FRAC_PI_2 + 1e-6);
}

#[test]
fn sliding_halves_are_marked() {
    let s = gait_scene(&robot(), Gait::Forward, 1, false).unwrap();
    let marks = |d: &SceneData| {
        d.lines
            .iter()
            .filter(|v| v.color == colors::SLIDING)
            .count()
    };
    assert_eq!(marks(&built(&s)), 0, "at rest nothing slides");
    let one = built(&plain(s.robot.clone().with_sliding(true, false)));
    let both = built(&plain(s.robot.clone().with_sliding(true, true)));
    assert!(marks(&one) > 0 && marks(&both) == 2 * marks(&one));
    // Marked ahead of the front plate while expanding.
    let ahead = one
        .lines
        .iter()
        .filter(|v| v.color == colors::SLIDING)
        .all(|v| v.position[1] > 80.0);
    assert!(ahead);
}

/// Normalised device coordinates of `p` seen by `cam`.
fn ndc_of(cam: &Camera, p: Vec3) -> Vec3 {
    let c = cam.view_proj() * p.extend(1.0);
    c.xyz() / c.w
}

/// Where the fixed world points go on screen when the camera pans by (dx, dy).
fn screen_shift(cam: &Camera, dx: f32, dy: f32) -> Vec<Vec3> {
    let points = [
        cam.target,
        cam.target + Vec3::new(7.0, -4.0, 3.0),
        cam.target + Vec3::new(-5.0, 6.0, -2.0),
    ];
    let mut moved = *cam;
    moved.pan(dx, dy);
    points
        .iter()
        .map(|&p| ndc_of(&moved, p) - ndc_of(cam, p))
        .collect()
}

#[test]
fn pan_moves_the_picture_the_same_way_in_every_preset() {
    let b = built(&gait_scene(&robot(), Gait::Forward, 0, false).unwrap())
        .robot_bounds
        .unwrap();
    let aspect = 1.5;
    for preset in CameraPreset::ALL {
        let cam = Camera::framing(preset, &b, aspect);
        // Panning right slides the world left on screen, by the fraction of the view height
        // asked for (NDC spans 2 over the height and 2·aspect over the width).
        for d in screen_shift(&cam, 0.1, 0.0) {
            assert!(d.x < 0.0, "{preset:?}: pan(+x) moved the world by {d}");
            assert!(d.y.abs() < 0.02 * d.x.abs(), "{preset:?}: pan(+x) {d}");
        }
        let d = screen_shift(&cam, 0.1, 0.0)[0];
        assert!((d.x + 0.2 / aspect).abs() < 1e-3, "{preset:?}: {d}");
        // Panning up slides the world down.
        for d in screen_shift(&cam, 0.0, 0.1) {
            assert!(d.y < 0.0, "{preset:?}: pan(+y) moved the world by {d}");
            assert!(d.x.abs() < 0.02 * d.y.abs(), "{preset:?}: pan(+y) {d}");
        }
        let d = screen_shift(&cam, 0.0, 0.1)[0];
        assert!((d.y + 0.2).abs() < 1e-3, "{preset:?}: {d}");
        // And the other way round.
        assert!(screen_shift(&cam, -0.1, 0.0)[0].x > 0.0, "{preset:?}");
        assert!(screen_shift(&cam, 0.0, -0.1)[0].y > 0.0, "{preset:?}");
    }
}

#[test]
fn pan_and_view_stay_continuous_near_straight_up_and_down() {
    let b = built(&gait_scene(&robot(), Gait::Forward, 0, false).unwrap())
        .robot_bounds
        .unwrap();
    for yaw_deg in [0.0f32, 35.0, 90.0, -120.0] {
        for pitch_deg in [
            -89.9f32, -89.5, -88.9, -60.0, 0.0, 30.0, 88.9, 89.5, 89.99, 90.0,
        ] {
            let mut cam = Camera::framing(CameraPreset::Iso, &b, 1.2);
            cam.yaw = yaw_deg.to_radians();
            cam.pitch = pitch_deg.to_radians();
            let what = format!("yaw {yaw_deg}°, pitch {pitch_deg}°");
            // The camera's horizontal right (yaw 0: +X) is to the right on screen.
            let (sy, cy) = cam.yaw.sin_cos();
            let right = Vec3::new(cy, -sy, 0.0);
            let r = ndc_of(&cam, cam.target + right * 5.0) - ndc_of(&cam, cam.target);
            assert!(r.x > 0.0 && r.y.abs() < 0.02 * r.x, "{what}: right is {r}");
            let dx = screen_shift(&cam, 0.1, 0.0)[0];
            assert!(dx.x < 0.0 && dx.y.abs() < 0.02 * dx.x.abs(), "{what}: {dx}");
            let dy = screen_shift(&cam, 0.0, 0.1)[0];
            assert!(dy.y < 0.0 && dy.x.abs() < 0.02 * dy.y.abs(), "{what}: {dy}");
        }
    }
}

fn sliding_marks(d: &SceneData) -> usize {
    d.lines
        .iter()
        .filter(|v| v.color == colors::SLIDING)
        .count()
}

#[test]
fn crawl_frames_mark_the_sliding_halves_of_the_trace() {
    use peri::scene::anim::Crawl;
    let r = robot();
    let dt = 0.02;
    let crawl = Crawl::new(&r, Gait::Left, 2, dt).unwrap();
    let rows = r.trace(&Gait::Left.schedule_rad(), dt).unwrap();
    let per = 2 * rows.len() - 1;
    assert_eq!(crawl.len(), 2 * per);
    let (mut sliding, mut stuck) = (0, 0);
    for (i, f) in crawl.frames().enumerate() {
        let j = i % per;
        let s = &rows[if j < rows.len() {
            j
        } else {
            2 * rows.len() - 2 - j
        }];
        assert_eq!(
            f.robot.sliding,
            [!s.left.stuck, !s.right.stuck],
            "frame {i} carries its sample's stuck flags"
        );
        let marks = sliding_marks(&built(&plain(f.robot.clone())));
        if f.robot.sliding.contains(&true) {
            assert!(marks > 0, "frame {i}: a sliding plate has chevrons");
            sliding += 1;
        } else {
            assert_eq!(marks, 0, "frame {i}: a plate held by friction has none");
            stuck += 1;
        }
    }
    assert!(
        sliding > 0 && stuck > 0,
        "{sliding} sliding, {stuck} stuck frames"
    );
    // The first frame is the robot at rest.
    assert_eq!(crawl.frame(0).unwrap().robot.sliding, [false, false]);
    assert!(crawl.frame(crawl.len()).is_none());
}

#[test]
fn the_frame_count_is_known_before_sampling() {
    use peri::scene::anim::{Crawl, expansion_s, frame_count};
    let r = robot();
    for gait in [Gait::Forward, Gait::Left] {
        let t = expansion_s(&r, gait).unwrap();
        assert!(t > 0.1 && t < 10.0, "{t}");
        for (cycles, dt) in [(1, 0.1), (3, 1.0 / 30.0), (2, 0.01), (1, 1.0)] {
            let crawl = Crawl::new(&r, gait, cycles, dt).unwrap();
            assert_eq!(
                frame_count(t, cycles, dt),
                crawl.len(),
                "{gait:?} {cycles} {dt}"
            );
        }
    }
    // Huge counts saturate instead of overflowing.
    assert_eq!(frame_count(1.0, 1000, 1e-300), usize::MAX);
}

#[test]
fn crawl_frames_advance_the_body_cycle_by_cycle() {
    use peri::scene::anim::{Crawl, crawl_frames};
    let r = robot();
    let crawl = Crawl::new(&r, Gait::Forward, 3, 0.05).unwrap();
    let frames = crawl_frames(&r, Gait::Forward, 3, 0.05).unwrap();
    assert_eq!(frames.len(), crawl.len());
    let per = crawl.frames_per_cycle();
    // Each cycle starts where the last one's contraction ended, further forward.
    let backs: Vec<f64> = (0..3).map(|c| frames[c * per].robot.back.y_mm).collect();
    assert!(backs[0] == 0.0 && backs[1] > 1.0 && (backs[2] - 2.0 * backs[1]).abs() < 1e-6);
    let last = &frames[per - 1];
    assert!(!last.robot.expanding && (last.robot.back.y_mm - backs[1]).abs() < 1e-9);
    // The view frames the robot everywhere along the path.
    let b = crawl.view_bounds();
    for f in &frames {
        assert!(f.front_mm[1] as f32 <= b.max.y && f.front_mm[1] as f32 >= b.min.y);
    }
}

fn built_with(state: &SceneState, options: SceneOptions) -> SceneData {
    let mut d = SceneData::default();
    build_with(state, &options, &mut d);
    d
}

const LINKS: SceneOptions = SceneOptions {
    creases: true,
    bellows: true,
    links: true,
};

#[test]
fn options_leave_out_what_they_turn_off() {
    let s = gait_scene(&robot(), Gait::Left, 3, true).unwrap();
    let all = built(&s);
    assert_eq!(
        built_with(&s, SceneOptions::default()),
        all,
        "build = defaults"
    );
    assert!(
        all.overlay.is_empty() && all.overlay_lines.is_empty(),
        "no links by default"
    );
    let crease_colors = [colors::MOUNTAIN, colors::VALLEY, colors::EDGE];
    let no_creases = built_with(
        &s,
        SceneOptions {
            creases: false,
            ..SceneOptions::default()
        },
    );
    assert!(all.lines.iter().any(|v| crease_colors.contains(&v.color)));
    assert!(
        !no_creases
            .lines
            .iter()
            .any(|v| crease_colors.contains(&v.color))
    );
    assert_eq!(no_creases.opaque, all.opaque);
    assert_eq!(no_creases.translucent, all.translucent);
    let no_bellows = built_with(
        &s,
        SceneOptions {
            bellows: false,
            ..SceneOptions::default()
        },
    );
    let bellows = |d: &SceneData| {
        d.translucent
            .iter()
            .filter(|v| v.color == colors::BELLOWS)
            .count()
    };
    assert_eq!(bellows(&all), 3 * 48 * 24 * 2);
    assert_eq!(bellows(&no_bellows), 0);
    assert_eq!(no_bellows.opaque, all.opaque);
    assert_eq!(no_bellows.lines, all.lines);
    // Links are drawn on top and change nothing else.
    let links = built_with(&s, LINKS);
    assert!(!links.overlay.is_empty() && !links.overlay_lines.is_empty());
    assert_eq!(
        (&links.opaque, &links.translucent, &links.lines),
        (&all.opaque, &all.translucent, &all.lines)
    );
    assert_eq!(links.robot_bounds, all.robot_bounds, "the framing stays");
}

/// Heading γ of a floor-plane direction d = |d| u(γ), u(γ) = (−sin γ, cos γ).
fn heading(d: glam::Vec2) -> f64 {
    (-d.x as f64).atan2(d.y as f64)
}

#[test]
fn the_link_chain_is_the_models_vector_loop() {
    use glam::Vec2;
    use peri::model::linkage::{pose_from_angles, u};
    let r = robot();
    let mut cases = Vec::new();
    for (gait, step) in [
        (Gait::Left, 4),
        (Gait::Right, 2),
        (Gait::Forward, 4),
        (Gait::Left, 1),
    ] {
        let pose = r.gait_prefix(gait, step).unwrap()[step].dynamic;
        cases.push((
            format!("{gait:?} {step}"),
            gait_scene(&r, gait, step, false).unwrap(),
            pose,
        ));
    }
    let (pl, pr) = (0.8, 1.4);
    let pose = r.pose_pair(pl, pr).unwrap().dynamic;
    cases.push((
        "pose".into(),
        peri::scene::compose::pose_scene(&r, pl, pr, false).unwrap(),
        pose,
    ));
    for (name, s, pose) in cases {
        let shape = &s.robot;
        let links = |cells: &[CellShape; 6]| {
            [0, 1, 2].map(|k| cells[2 * k].height_mm + cells[2 * k + 1].height_mm)
        };
        let (beta, psi) = (shape.beta_rad, shape.psi_rad);
        assert_eq!((beta, psi), (pose.beta_rad, pose.heading_rad), "{name}");
        let lp = pose_from_angles(
            shape.spacing_mm,
            links(&shape.left),
            links(&shape.right),
            beta,
            psi,
        );
        // The scene's link lengths are the model's: it gives the same front ends.
        for (a, b) in [
            (lp.left_mm, pose.solved.left_mm),
            (lp.right_mm, pose.solved.right_mm),
        ] {
            assert!(
                (a[0] - b[0]).hypot(a[1] - b[1]) < 1e-9,
                "{name}: {a:?} vs {b:?}"
            );
        }
        let d = built_with(&s, LINKS);
        let segs: Vec<[Vec3; 2]> = d
            .overlay_lines
            .chunks_exact(2)
            .filter(|v| v[0].color == colors::LINK)
            .map(|v| [Vec3::from(v[0].position), Vec3::from(v[1].position)])
            .collect();
        assert_eq!(segs.len(), 6, "{name}: three links per tower");
        let l = shape.spacing_mm as f32;
        let ends = [lp.left_mm, lp.right_mm];
        let lengths = [links(&shape.left), links(&shape.right)];
        let z = peri::scene::build::axis_height(shape);
        for (t, tower) in segs.chunks_exact(3).enumerate() {
            let base = Vec2::new(if t == 0 { -l / 2.0 } else { l / 2.0 }, 0.0);
            assert!(
                (tower[0][0].truncate() - base).length() < 1e-3,
                "{name}: base"
            );
            for (k, (seg, gamma)) in tower.iter().zip([0.0, beta, psi]).enumerate() {
                if k > 0 {
                    assert_eq!(seg[0], tower[k - 1][1], "{name}: a chain");
                }
                assert!(
                    seg.iter().all(|p| (p.z - z).abs() < 1e-4),
                    "{name}: on the axes"
                );
                let dir = (seg[1] - seg[0]).truncate();
                let want = u(gamma);
                let along = dir.x as f64 * want[0] + dir.y as f64 * want[1];
                let off = dir.x as f64 * want[1] - dir.y as f64 * want[0];
                assert!(
                    along > 0.0 && off.abs() < 1e-4,
                    "{name}: link {k} of tower {t} along u({gamma}): {dir}, {off} off"
                );
                assert!(
                    (dir.length() as f64 - lengths[t][k]).abs() < 1e-3,
                    "{name}: link {k} length"
                );
            }
            let front = tower[2][1].truncate();
            let want = Vec2::new(ends[t][0] as f32, ends[t][1] as f32);
            assert!(
                (front - want).length() < 1e-3,
                "{name}: tower {t} ends at {front}, the model at {want}"
            );
        }
        // A joint marker at every link end.
        let joint_vertices: Vec<_> = d
            .overlay
            .iter()
            .filter(|v| v.color == colors::JOINT)
            .collect();
        let joints: Vec<Vec3> = joint_vertices
            .chunks_exact(36)
            .map(|c| c.iter().map(|v| Vec3::from(v.position)).sum::<Vec3>() / 36.0)
            .collect();
        assert_eq!(joints.len(), 8, "{name}");
        for seg in &segs {
            for p in seg {
                assert!(
                    joints.iter().any(|j| (*j - *p).length() < 1e-3),
                    "{name}: joint"
                );
            }
        }
        // The arcs of β (at the first relief cuts) and ψ (at the second) span 0..β and 0..ψ.
        for (color, joint, angle) in [(colors::ANGLE_BETA, 0, beta), (colors::ANGLE_PSI, 1, psi)] {
            for tower in segs.chunks_exact(3) {
                let at = tower[joint][1].truncate();
                let near: Vec<f64> = d
                    .overlay_lines
                    .iter()
                    .filter(|v| v.color == color)
                    .map(|v| Vec3::from(v.position).truncate() - at)
                    .filter(|p| p.length() < 40.0 && p.length() > 10.0)
                    .map(heading)
                    .collect();
                assert!(!near.is_empty(), "{name}");
                let lo = near.iter().cloned().fold(f64::INFINITY, f64::min);
                let hi = near.iter().cloned().fold(f64::NEG_INFINITY, f64::max);
                assert!(
                    (lo - angle.min(0.0)).abs() < 1e-4 && (hi - angle.max(0.0)).abs() < 1e-4,
                    "{name}: arc from {lo} to {hi}, angle {angle}"
                );
            }
        }
    }
    // It follows the back plate on the floor.
    let s = gait_scene(&r, Gait::Left, 4, false).unwrap();
    let back = FloorPose {
        x_mm: 30.0,
        y_mm: -12.0,
        heading_rad: 0.4,
    };
    let moved = plain(s.robot.clone().placed(back, true));
    let (a, b) = (
        built_with(&plain(s.robot.clone()), LINKS),
        built_with(&moved, LINKS),
    );
    let (c, sn) = (0.4f32.cos(), 0.4f32.sin());
    for (p, q) in a.overlay_lines.iter().zip(&b.overlay_lines) {
        let [x, y, z] = p.position;
        let want = Vec3::new(c * x - sn * y + 30.0, sn * x + c * y - 12.0, z);
        assert!((Vec3::from(q.position) - want).length() < 1e-3);
    }
}

/// The dark, translucent shadow vertices on the floor.
fn shadows(d: &SceneData) -> Vec<&peri::scene::MeshVertex> {
    d.translucent
        .iter()
        .filter(|v| v.color[..3] == [0.0; 3])
        .collect()
}

#[test]
fn plates_and_feet_cast_soft_shadows() {
    let r = robot();
    let s = gait_scene(&r, Gait::Left, 4, true).unwrap();
    let d = built(&s);
    let sh = shadows(&d);
    // Ten triangles under each plate and each foot, none for the ghost.
    assert_eq!(sh.len(), 3 * 10 * 6);
    for v in &sh {
        assert!(
            v.position[2] > 0.0 && v.position[2] < 0.2,
            "just above the floor"
        );
        assert!((0.0..0.5).contains(&v.color[3]), "translucent");
        assert!(v.normal[2] > 0.9999, "facing up");
    }
    // Fading out: some corners clear, the darkest ones at each foot's footprint.
    assert!(sh.iter().any(|v| v.color[3] == 0.0));
    let feet: Vec<Vec3> = d
        .opaque
        .chunks_exact(36)
        .filter(|c| [colors::FOOT_GRIP, colors::FOOT_SLIDE].contains(&c[0].color))
        .map(|c| c.iter().map(|v| Vec3::from(v.position)).sum::<Vec3>() / 36.0)
        .collect();
    assert_eq!(feet.len(), 4);
    let darkest = sh.iter().map(|v| v.color[3]).fold(0.0, f32::max);
    for f in feet {
        let under = sh.iter().filter(|v| {
            v.color[3] == darkest
                && (Vec3::from(v.position).truncate() - f.truncate()).length() < 6.5
        });
        // The footprint's two triangles and the dark edges of its four fading borders.
        assert_eq!(under.count(), 2 * 3 + 4 * 3, "a dark footprint under {f}");
    }
    // They follow the robot across the floor, and are not part of what the camera frames.
    let moved = SceneState {
        robot: s.robot.clone().placed(
            FloorPose {
                x_mm: -40.0,
                y_mm: 25.0,
                heading_rad: 0.0,
            },
            true,
        ),
        ..s.clone()
    };
    let m = built(&moved);
    for (p, q) in sh.iter().zip(shadows(&m)) {
        assert!((q.position[0] - p.position[0] + 40.0).abs() < 1e-3);
        assert!((q.position[1] - p.position[1] - 25.0).abs() < 1e-3);
    }
    let b = d.robot_bounds.unwrap();
    let reach = sh
        .iter()
        .map(|v| v.position[0])
        .fold(f32::INFINITY, f32::min);
    assert!(reach < b.min.x - 5.0, "shadows {reach}, bounds {}", b.min.x);
}

/// Clip-space positions of the scale bar's vertices (its triangles, and the anchor of its
/// label).
fn scale_bar_ndc(d: &SceneData, cam: &Camera) -> Vec<Vec3> {
    let vp = cam.view_proj();
    d.marks
        .iter()
        .filter(|v| v.color == colors::SCALE)
        .map(|v| Vec3::from(v.position))
        .chain(d.scale_label.iter().map(|(at, _)| *at))
        .map(|p| {
            let c = vp * p.extend(1.0);
            c.xyz() / c.w
        })
        .collect()
}

#[test]
fn the_scale_bar_is_whole_in_every_render_frame() {
    let r = robot();
    let mut scenes = Vec::new();
    for gait in [Gait::Forward, Gait::Left, Gait::Right] {
        for step in 0..=4 {
            scenes.push((
                format!("{gait:?} {step}"),
                gait_scene(&r, gait, step, step == 3).unwrap(),
            ));
        }
    }
    for (l, rr) in [(0.8, 1.4), (2.0, 0.3), (3.5, 3.5)] {
        scenes.push((
            format!("pose {l} {rr}"),
            peri::scene::compose::pose_scene(&r, l, rr, true).unwrap(),
        ));
    }
    // A small robot: the bar does not fit beside it and the framing takes it in.
    let mut small = Params::defaults();
    small.cell.radius_mm = 4.0;
    small.cell.folded_height_mm = 3.0;
    small.plate.spacing_mm = 12.0;
    let tiny = Robot::new(&small);
    scenes.push((
        "small robot".into(),
        gait_scene(&tiny, Gait::Left, 2, false).unwrap(),
    ));
    for (name, s) in &scenes {
        for options in [SceneOptions::default(), LINKS] {
            let d = built_with(s, options);
            // One filled shape: the bar and a tick across each end, two triangles each, flat
            // on the floor; no strokes.
            assert!(segments(&d, colors::SCALE).is_empty(), "{name}: no lines");
            let tris: Vec<_> = d.marks.chunks_exact(3).collect();
            assert_eq!(tris.len(), 6, "{name}: three rectangles");
            assert!(d.marks.iter().all(|v| v.color == colors::SCALE));
            assert!(d.marks.iter().all(|v| v.normal[2].abs() == 1.0));
            let [a, b, c, e] = d.scale_bar.unwrap();
            assert!(((b - a).length() - 50.0).abs() < 1e-3, "{name}: 50 mm long");
            assert!(((e - a).length() - 1.2).abs() < 1e-3, "{name}: 1.2 mm wide");
            assert!(((c - b) - (e - a)).length() < 1e-3, "{name}: a rectangle");
            // The two triangles of the bar cover its rectangle.
            let area: f32 = tris[..2]
                .iter()
                .map(|t| {
                    let [p, q, r] = [0, 1, 2].map(|i| Vec3::from(t[i].position));
                    0.5 * (q - p).cross(r - p).length()
                })
                .sum();
            assert!((area - 60.0).abs() < 1e-2, "{name}: bar area {area} mm²");
            let (at, text) = d.scale_label.as_ref().unwrap();
            assert_eq!(text, "50 mm");
            // The label's anchor lies beside the bar's middle, outside it and its ticks.
            let mid = 0.5 * (a + b);
            let out = (a - e).normalize();
            assert!(
                (*at - mid).dot(out) > 2.0,
                "{name}: label at {at}, bar at {mid}"
            );
            assert!(((*at - mid) - out * (*at - mid).dot(out)).length() < 1e-3);
            for preset in CameraPreset::ALL {
                for size in [(640, 400), (1280, 720), (1920, 1080)] {
                    let cam = peri::cli::render::camera(preset, &d, s, size);
                    for p in scale_bar_ndc(&d, &cam) {
                        assert!(
                            p.x.abs() <= 0.95 && p.y.abs() <= 0.95 && (0.0..=1.0).contains(&p.z),
                            "{name}, {preset:?} at {size:?}: a scale bar vertex at {p}"
                        );
                    }
                }
            }
        }
    }
}

#[test]
fn to_pixels_maps_the_view_onto_the_image() {
    let s = gait_scene(&robot(), Gait::Left, 4, false).unwrap();
    let d = built(&s);
    let size = (1280, 720);
    for preset in CameraPreset::ALL {
        let cam = peri::cli::render::camera(preset, &d, &s, size);
        // The target is in the middle of the image; x grows to the right, y downwards.
        let mid = cam.to_pixels(cam.target, size).unwrap();
        assert!(
            (mid - glam::Vec2::new(640.0, 360.0)).length() < 1e-2,
            "{preset:?}: {mid}"
        );
        let vp = cam.view_proj();
        for v in d.opaque.iter().step_by(97) {
            let p = Vec3::from(v.position);
            let c = vp * p.extend(1.0);
            let px = cam.to_pixels(p, size).unwrap();
            assert!((px.x / 640.0 - 1.0 - c.x / c.w).abs() < 1e-4, "{preset:?}");
            assert!((1.0 - px.y / 360.0 - c.y / c.w).abs() < 1e-4, "{preset:?}");
        }
        // Nothing behind the eye has a place in the image.
        let behind = cam.eye() + (cam.eye() - cam.target);
        assert_eq!(cam.to_pixels(behind, size), None, "{preset:?}");
    }
}
