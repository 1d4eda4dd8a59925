//! Orbit camera with presets and automatic framing (CPU only).

use super::mesh::Bounds;
use glam::{Mat4, Vec3};

/// Named viewpoints (on the command line: `top`, `iso`, `side`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum CameraPreset {
    /// Straight down, robot forward pointing up the image (the paper's top-view camera).
    Top,
    /// From behind, right and above.
    Iso,
    /// From the robot's right, level with the towers.
    Side,
}

impl CameraPreset {
    /// The camera a view starts with.
    pub const DEFAULT: CameraPreset = CameraPreset::Iso;

    pub const ALL: [CameraPreset; 3] = [CameraPreset::Top, CameraPreset::Iso, CameraPreset::Side];

    pub fn name(self) -> &'static str {
        match self {
            CameraPreset::Top => "top",
            CameraPreset::Iso => "iso",
            CameraPreset::Side => "side",
        }
    }

    /// (yaw, pitch) in radians: yaw 0 looks along +Y from behind, pitch is elevation.
    fn angles(self) -> (f32, f32) {
        match self {
            CameraPreset::Top => (0.0, 90f32.to_radians()),
            CameraPreset::Iso => (60f32.to_radians(), 30f32.to_radians()),
            CameraPreset::Side => (90f32.to_radians(), 8f32.to_radians()),
        }
    }
}

/// A perspective orbit camera around `target` (floor frame, mm, Z up).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Camera {
    pub target: Vec3,
    /// Azimuth: 0 looks along +Y from behind; positive swings the eye to the robot's right.
    pub yaw: f32,
    /// Elevation above the floor plane, clamped to [−89.9°, 90°].
    pub pitch: f32,
    pub distance: f32,
    /// Vertical field of view, rad.
    pub fov_y: f32,
    /// Width / height of the image.
    pub aspect: f32,
}

const MAX_PITCH: f32 = std::f32::consts::FRAC_PI_2;

impl Camera {
    /// A preset looking at `bounds`, far enough back that they fill the image with a margin.
    pub fn framing(preset: CameraPreset, bounds: &Bounds, aspect: f32) -> Camera {
        let (yaw, pitch) = preset.angles();
        let mut cam = Camera {
            target: Vec3::ZERO,
            yaw,
            pitch,
            distance: 1.0,
            fov_y: 30f32.to_radians(),
            aspect,
        };
        cam.frame(bounds);
        cam
    }

    /// Re-centres on `bounds` and sets the distance so their bounding sphere fits the view.
    pub fn frame(&mut self, bounds: &Bounds) {
        if bounds.is_empty() {
            return;
        }
        self.target = bounds.center();
        let half_fov = 0.5
            * self
                .fov_y
                .min(2.0 * ((0.5 * self.fov_y).tan() * self.aspect).atan());
        self.distance = (bounds.radius().max(1.0) / half_fov.sin()) * 1.08;
    }

    /// Horizontal screen-right direction. It depends on the yaw alone, so it stays the same
    /// from level views up to straight down (where `back × Z` degenerates and, at a pitch of
    /// exactly 90° in f32, even flips sign because cos(π/2) rounds below zero).
    fn right(&self) -> Vec3 {
        let (sy, cy) = self.yaw.sin_cos();
        Vec3::new(cy, -sy, 0.0)
    }

    /// Direction from the target to the eye.
    fn back(&self) -> Vec3 {
        let (sy, cy) = self.yaw.sin_cos();
        let (sp, cp) = self.pitch.sin_cos();
        Vec3::new(-cp * sy, -cp * cy, sp)
    }

    pub fn eye(&self) -> Vec3 {
        self.target + self.back() * self.distance
    }

    /// World → clip (wgpu's 0..1 depth range).
    pub fn view_proj(&self) -> Mat4 {
        // Looking straight down, "up" on screen is the horizontal direction the eye faces;
        // looking straight up from below, it is the opposite one (as Z up gives nearby).
        let up = if self.pitch.abs() > 89f32.to_radians() {
            let (sy, cy) = self.yaw.sin_cos();
            Vec3::new(sy, cy, 0.0) * self.pitch.signum()
        } else {
            Vec3::Z
        };
        let view = glam::camera::rh::view::look_at_mat4(self.eye(), self.target, up);
        let near = (self.distance * 0.02).max(0.5);
        let far = self.distance * 20.0;
        // wgpu's clip space: y up, depth 0..1 (the "directx" convention in glam's terms).
        glam::camera::rh::proj::directx::perspective(self.fov_y, self.aspect, near, far) * view
    }

    /// Where `p` appears in an image of `size` pixels drawn with this camera: x right, y down
    /// from the top-left corner, in pixels (fractional). `None` when `p` is not in front of
    /// the camera. The point may lie outside the image.
    pub fn to_pixels(&self, p: Vec3, size: (u32, u32)) -> Option<glam::Vec2> {
        let clip = self.view_proj() * p.extend(1.0);
        if clip.w.is_nan() || clip.w <= 0.0 {
            return None;
        }
        let (x, y) = (clip.x / clip.w, clip.y / clip.w);
        let px = glam::Vec2::new(
            (x + 1.0) * 0.5 * size.0 as f32,
            (1.0 - y) * 0.5 * size.1 as f32,
        );
        px.is_finite().then_some(px)
    }

    /// Orbits by the given angle increments (rad).
    pub fn orbit(&mut self, d_yaw: f32, d_pitch: f32) {
        self.yaw += d_yaw;
        self.pitch = (self.pitch + d_pitch).clamp(-89.9f32.to_radians(), MAX_PITCH);
    }

    /// Moves the target in the view plane by fractions of the view height.
    pub fn pan(&mut self, dx: f32, dy: f32) {
        let right = self.right();
        let up = right.cross(-self.back()).normalize_or(Vec3::Z);
        let scale = 2.0 * self.distance * (0.5 * self.fov_y).tan();
        self.target += (right * dx + up * dy) * scale;
    }

    /// Multiplies the distance (factor < 1 zooms in).
    pub fn zoom(&mut self, factor: f32) {
        self.distance = (self.distance * factor).clamp(1.0, 1e6);
    }
}

/// The viewpoints of a recording (on the command line: `top`, `iso`, `side`, `follow`): a
/// preset fixed for the whole crawl, framing its whole path, or `follow`, a camera at the iso
/// angles that keeps the robot filling most of the frame as it crawls.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum CameraChoice {
    /// Straight down, fixed, framing the whole path.
    Top,
    /// From behind, right and above, fixed, framing the whole path.
    Iso,
    /// From the robot's right, fixed, framing the whole path.
    Side,
    /// At the iso angles, following the robot (close up).
    Follow,
}

impl CameraChoice {
    pub const ALL: [CameraChoice; 4] = [
        CameraChoice::Top,
        CameraChoice::Iso,
        CameraChoice::Side,
        CameraChoice::Follow,
    ];

    pub fn name(self) -> &'static str {
        match self.preset() {
            Some(p) => p.name(),
            None => "follow",
        }
    }

    /// The fixed preset, or `None` for `follow`.
    pub fn preset(self) -> Option<CameraPreset> {
        match self {
            CameraChoice::Top => Some(CameraPreset::Top),
            CameraChoice::Iso => Some(CameraPreset::Iso),
            CameraChoice::Side => Some(CameraPreset::Side),
            CameraChoice::Follow => None,
        }
    }
}

impl From<CameraPreset> for CameraChoice {
    fn from(p: CameraPreset) -> Self {
        match p {
            CameraPreset::Top => CameraChoice::Top,
            CameraPreset::Iso => CameraChoice::Iso,
            CameraPreset::Side => CameraChoice::Side,
        }
    }
}

/// Vertical field of view of every camera made here.
const FOV_Y: f32 = 30f32 * std::f32::consts::PI / 180.0;

/// A camera that follows the robot through a sequence of frames, like a chase camera: it
/// keeps its angles to the robot (the iso preset's by default: behind, right and above,
/// turning as the robot turns), aims at the robot's bounds centre, and stays at one distance
/// for the whole sequence, the least at which the robot fits every frame with a margin. The
/// target and the heading are smoothed in time without lag, so the view does not jitter.
/// Made by a [`FollowBuilder`] from each frame's robot geometry (see
/// `scene::anim::Crawl::follow`).
#[derive(Debug, Clone, PartialEq)]
pub struct Follow {
    targets: Vec<Vec3>,
    yaws: Vec<f32>,
    distance: f32,
    pitch: f32,
    aspect: f32,
}

/// Directions a [`FollowBuilder`] keeps the robot's extreme points in: the camera's six axis
/// directions, and 26 directions of the robot's own frame (axes, edge and corner diagonals).
const SUPPORT_DIRECTIONS: usize = 32;

/// One frame as a [`FollowBuilder`] keeps it: the robot's outermost points in
/// `SUPPORT_DIRECTIONS` directions (real points of the robot, so the extent they span is
/// never too large, and exact along the camera's axes).
#[derive(Debug, Clone, Copy)]
struct FollowFrame {
    t_s: f64,
    heading_rad: f64,
    support: [Vec3; SUPPORT_DIRECTIONS],
}

/// Collects the robot's extent frame by frame for a [`Follow`].
#[derive(Debug, Clone)]
pub struct FollowBuilder {
    /// The camera's yaw relative to the robot's heading, and its pitch.
    yaw: f32,
    pitch: f32,
    aspect: f32,
    /// Smoothing time constants of the target and of the heading, s.
    tau_s: f64,
    heading_tau_s: f64,
    frames: Vec<FollowFrame>,
}

/// Largest fraction of the half-frame the robot may reach from the centre (the margin).
pub const FOLLOW_FILL: f32 = 0.9;
/// Time constant of the target's smoothing, s of simulation time.
pub const FOLLOW_TAU_S: f64 = 0.15;
/// Time constant of the heading's smoothing, s of simulation time.
pub const FOLLOW_HEADING_TAU_S: f64 = 0.3;

/// The camera's right, up and back (towards the eye) unit vectors for a yaw and pitch.
fn axes(yaw: f32, pitch: f32) -> [Vec3; 3] {
    let cam = Camera {
        target: Vec3::ZERO,
        yaw,
        pitch,
        distance: 1.0,
        fov_y: FOV_Y,
        aspect: 1.0,
    };
    let (right, back) = (cam.right(), cam.back());
    let up = right.cross(-back).normalize_or(Vec3::Z);
    [right, up, back]
}

/// The robot's right, forward and up unit vectors on the floor for a heading (rad, counter-
/// clockwise; forward is +Y at heading 0).
fn body_axes(heading: f64) -> [Vec3; 3] {
    let (s, c) = (heading as f32).sin_cos();
    [Vec3::new(c, s, 0.0), Vec3::new(-s, c, 0.0), Vec3::Z]
}

/// An exponential filter run forwards then backwards over samples at times `t` (no lag).
fn smooth<T: Copy>(t: &[f64], v: &mut [T], tau_s: f64, lerp: impl Fn(T, T, f32) -> T) {
    let k = |a: f64, b: f64| -> f32 {
        if tau_s <= 0.0 {
            1.0
        } else {
            (1.0 - (-(b - a).abs() / tau_s).exp()) as f32
        }
    };
    for i in 1..v.len() {
        v[i] = lerp(v[i - 1], v[i], k(t[i - 1], t[i]));
    }
    for i in (0..v.len().saturating_sub(1)).rev() {
        v[i] = lerp(v[i + 1], v[i], k(t[i + 1], t[i]));
    }
}

impl Follow {
    /// A builder at the iso preset's angles (relative to the robot) for images of `aspect` =
    /// width / height.
    pub fn builder(aspect: f32) -> FollowBuilder {
        Self::builder_at(CameraPreset::Iso, aspect)
    }

    /// A builder at a preset's angles, relative to the robot's heading.
    pub fn builder_at(preset: CameraPreset, aspect: f32) -> FollowBuilder {
        let (yaw, pitch) = preset.angles();
        FollowBuilder {
            yaw,
            pitch,
            aspect: if aspect.is_finite() && aspect > 0.0 {
                aspect
            } else {
                1.0
            },
            tau_s: FOLLOW_TAU_S,
            heading_tau_s: FOLLOW_HEADING_TAU_S,
            frames: Vec::new(),
        }
    }

    /// Frames it has a camera for.
    pub fn len(&self) -> usize {
        self.targets.len()
    }

    pub fn is_empty(&self) -> bool {
        self.targets.is_empty()
    }

    /// The distance from the target to the eye, the same in every frame, mm.
    pub fn distance(&self) -> f32 {
        self.distance
    }

    /// The frame index a camera is taken from: `i`, or the last one past the end.
    fn index(&self, i: usize) -> Option<usize> {
        self.targets.len().checked_sub(1).map(|last| i.min(last))
    }

    /// The (smoothed) target of frame `i`; past the end, the last one.
    pub fn target(&self, i: usize) -> Vec3 {
        self.index(i).map_or(Vec3::ZERO, |i| self.targets[i])
    }

    /// The camera of frame `i` (past the end, the last frame's).
    pub fn camera(&self, i: usize) -> Camera {
        let yaw = self
            .index(i)
            .map_or(CameraPreset::Iso.angles().0, |i| self.yaws[i]);
        Camera {
            target: self.target(i),
            yaw,
            pitch: self.pitch,
            distance: self.distance,
            fov_y: FOV_Y,
            aspect: self.aspect,
        }
    }
}

impl FollowBuilder {
    /// Other smoothing time constants, s, of the target and of the heading (0 tracks the
    /// robot exactly).
    pub fn smoothing(mut self, tau_s: f64, heading_tau_s: f64) -> Self {
        let ok = |t: f64| if t.is_finite() { t.max(0.0) } else { 0.0 };
        (self.tau_s, self.heading_tau_s) = (ok(tau_s), ok(heading_tau_s));
        self
    }

    /// The next frame, at time `t_s`, with the robot's heading (rad) and the points of the
    /// robot it shows. A frame without points keeps the previous frame's.
    pub fn add(&mut self, t_s: f64, heading_rad: f64, points: impl IntoIterator<Item = Vec3>) {
        let heading_rad = if heading_rad.is_finite() {
            heading_rad
        } else {
            self.frames.last().map_or(0.0, |f| f.heading_rad)
        };
        let cam = axes(self.yaw - heading_rad as f32, self.pitch);
        let body = body_axes(heading_rad);
        let mut dirs = [Vec3::ZERO; SUPPORT_DIRECTIONS];
        for (i, a) in cam.iter().enumerate() {
            dirs[2 * i] = *a;
            dirs[2 * i + 1] = -*a;
        }
        let mut n = 6;
        for i in -1i32..=1 {
            for j in -1i32..=1 {
                for k in -1i32..=1 {
                    if (i, j, k) != (0, 0, 0) {
                        dirs[n] = body[0] * i as f32 + body[1] * j as f32 + body[2] * k as f32;
                        n += 1;
                    }
                }
            }
        }
        let mut best = [f32::NEG_INFINITY; SUPPORT_DIRECTIONS];
        let mut support = [Vec3::ZERO; SUPPORT_DIRECTIONS];
        for p in points {
            if !p.is_finite() {
                continue;
            }
            for ((d, b), s) in dirs.iter().zip(&mut best).zip(&mut support) {
                let v = p.dot(*d);
                if v > *b {
                    (*b, *s) = (v, p);
                }
            }
        }
        if best[0] == f32::NEG_INFINITY {
            support = self.frames.last().map_or(support, |f| f.support);
        }
        self.frames.push(FollowFrame {
            t_s,
            heading_rad,
            support,
        });
    }

    /// The camera path: the heading unwrapped and smoothed, each frame's robot extent along
    /// its camera's axes, the extents' centres smoothed, then the least distance at which
    /// every frame's extent, seen from its smoothed target, fits `FOLLOW_FILL` of the image.
    pub fn finish(self) -> Follow {
        let t: Vec<f64> = self.frames.iter().map(|f| f.t_s).collect();
        // Unwrapped heading (no jump of 2π between frames), smoothed.
        let mut heading: Vec<f64> = Vec::with_capacity(self.frames.len());
        for f in &self.frames {
            let h = match heading.last() {
                Some(&prev) => {
                    let tau = std::f64::consts::TAU;
                    prev + (f.heading_rad - prev + std::f64::consts::PI).rem_euclid(tau)
                        - std::f64::consts::PI
                }
                None => f.heading_rad,
            };
            heading.push(h);
        }
        smooth(&t, &mut heading, self.heading_tau_s, |a, b, k| {
            a + (b - a) * k as f64
        });
        // A camera at yaw y looks from behind a robot heading −y: its yaw is the preset's
        // minus the heading.
        let yaws: Vec<f32> = heading.iter().map(|&h| self.yaw - h as f32).collect();
        // Each frame's extent along its camera's axes.
        let extent = |f: &FollowFrame, yaw: f32| -> (Vec3, Vec3) {
            let ax = axes(yaw, self.pitch);
            let (mut lo, mut hi) = (Vec3::splat(f32::INFINITY), Vec3::splat(f32::NEG_INFINITY));
            for p in f.support {
                let c = Vec3::new(p.dot(ax[0]), p.dot(ax[1]), p.dot(ax[2]));
                lo = lo.min(c);
                hi = hi.max(c);
            }
            (lo, hi)
        };
        let mut targets: Vec<Vec3> = self
            .frames
            .iter()
            .zip(&yaws)
            .map(|(f, &yaw)| {
                let ax = axes(yaw, self.pitch);
                let (lo, hi) = extent(f, yaw);
                let c = 0.5 * (lo + hi);
                ax[0] * c.x + ax[1] * c.y + ax[2] * c.z
            })
            .collect();
        smooth(&t, &mut targets, self.tau_s, |a, b, k| a.lerp(b, k));
        let tan_y = (0.5 * FOV_Y).tan() * FOLLOW_FILL;
        let tan_x = tan_y * self.aspect;
        let mut distance: f32 = 1.0;
        for ((f, &yaw), target) in self.frames.iter().zip(&yaws).zip(&targets) {
            let ax = axes(yaw, self.pitch);
            let c = Vec3::new(target.dot(ax[0]), target.dot(ax[1]), target.dot(ax[2]));
            let (lo, hi) = extent(f, yaw);
            let (lo, hi) = (lo - c, hi - c);
            let half_x = lo.x.abs().max(hi.x.abs());
            let half_y = lo.y.abs().max(hi.y.abs());
            // The nearest corner's depth in front of the target, plus what the widest needs.
            let d = hi.z + (half_x / tan_x).max(half_y / tan_y);
            if d.is_finite() {
                distance = distance.max(d);
            }
        }
        Follow {
            targets,
            yaws,
            distance,
            pitch: self.pitch,
            aspect: self.aspect,
        }
    }
}
