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
