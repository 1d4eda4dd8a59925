//! Colours of the figures (sRGB bytes), shared by every backend: series colours, the 3D view's
//! cell-phase colours, mark colours and the two heat-map scales.

use super::Scale;
use crate::colors;

/// An sRGB colour.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct Rgb(pub u8, pub u8, pub u8);

impl Rgb {
    /// `#rrggbb`.
    pub fn hex(self) -> String {
        format!("#{:02x}{:02x}{:02x}", self.0, self.1, self.2)
    }

    /// From a linear RGBA colour of the 3D view (so a phase looks the same in the view and in
    /// a plot).
    pub fn from_linear(c: [f32; 4]) -> Rgb {
        let enc = |v: f32| {
            let v = v.clamp(0.0, 1.0);
            let s = if v <= 0.003_130_8 {
                12.92 * v
            } else {
                1.055 * v.powf(1.0 / 2.4) - 0.055
            };
            (s * 255.0).round() as u8
        };
        Rgb(enc(c[0]), enc(c[1]), enc(c[2]))
    }

    fn lerp(a: Rgb, b: Rgb, t: f64) -> Rgb {
        let m = |x: u8, y: u8| (x as f64 + (y as f64 - x as f64) * t).round() as u8;
        Rgb(m(a.0, b.0), m(a.1, b.1), m(a.2, b.2))
    }
}

/// The dynamic model (solid lines).
pub const DYNAMIC: Rgb = Rgb(0x1f, 0x77, 0xb4);
/// The kinematic model (dashed lines).
pub const KINEMATIC: Rgb = Rgb(0xff, 0x7f, 0x0e);
/// Measurements.
pub const MEASURED: Rgb = Rgb(0x20, 0x20, 0x20);
/// The left and right towers.
pub const LEFT: Rgb = Rgb(0x2c, 0xa0, 0x2c);
pub const RIGHT: Rgb = Rgb(0xd6, 0x27, 0x28);
/// Energy and other second quantities.
pub const SECOND: Rgb = Rgb(0x94, 0x67, 0xbd);
/// Designs of a sweep that are dominated, and the Pareto front.
pub const DOMINATED: Rgb = Rgb(0x9a, 0x9a, 0x9a);
pub const PARETO: Rgb = Rgb(0xd6, 0x27, 0x28);
/// Marks.
pub const STABLE: Rgb = Rgb(0x2c, 0xa0, 0x2c);
pub const UNSTABLE: Rgb = Rgb(0xd6, 0x27, 0x28);
pub const EXTREMUM: Rgb = Rgb(0x55, 0x55, 0x55);
pub const HAND_OVER: Rgb = Rgb(0x99, 0x99, 0x99);
pub const SNAP: Rgb = Rgb(0xe3, 0x77, 0xc2);
pub const CURRENT: Rgb = Rgb(0x00, 0x00, 0x00);
/// A discontinuity of a metric along a sweep.
pub const JUMP: Rgb = Rgb(0xb0, 0x50, 0x50);

/// The three gaits (forward, left, right).
pub const GAITS: [Rgb; 3] = [
    Rgb(0x1f, 0x77, 0xb4),
    Rgb(0x2c, 0xa0, 0x2c),
    Rgb(0xd6, 0x27, 0x28),
];

/// The four variants of the single-cell figure.
pub const VARIANTS: [Rgb; 4] = [
    Rgb(0x7f, 0x7f, 0x7f),
    Rgb(0x17, 0xbe, 0xcf),
    Rgb(0xbc, 0xbd, 0x22),
    Rgb(0x1f, 0x77, 0xb4),
];

/// The 3D view's cell colours: folded, active, deployed.
pub fn phase_folded() -> Rgb {
    Rgb::from_linear(colors::FOLDED)
}
pub fn phase_active() -> Rgb {
    Rgb::from_linear(colors::ACTIVE)
}
pub fn phase_deployed() -> Rgb {
    Rgb::from_linear(colors::DEPLOYED)
}

/// Six distinct colours for the cells of a tower, in snap order: from the folded colour of the
/// 3D view (first to deploy) to its deployed colour (last).
pub fn cell_colour(k: usize) -> Rgb {
    const CELLS: [Rgb; 6] = [
        Rgb(0x44, 0x01, 0x54),
        Rgb(0x41, 0x44, 0x87),
        Rgb(0x2a, 0x78, 0x8e),
        Rgb(0x22, 0xa8, 0x84),
        Rgb(0x7a, 0xd1, 0x51),
        Rgb(0xd2, 0xc0, 0x1e),
    ];
    CELLS[k % CELLS.len()]
}

/// Viridis, sampled at nine points.
const VIRIDIS: [Rgb; 9] = [
    Rgb(0x44, 0x01, 0x54),
    Rgb(0x47, 0x2c, 0x7a),
    Rgb(0x3b, 0x51, 0x8b),
    Rgb(0x2c, 0x71, 0x8e),
    Rgb(0x21, 0x90, 0x8d),
    Rgb(0x27, 0xad, 0x81),
    Rgb(0x5c, 0xc8, 0x63),
    Rgb(0xaa, 0xdc, 0x32),
    Rgb(0xfd, 0xe7, 0x25),
];

/// Blue → white → red.
const DIVERGING: [Rgb; 5] = [
    Rgb(0x21, 0x66, 0xac),
    Rgb(0x92, 0xc5, 0xde),
    Rgb(0xf7, 0xf7, 0xf7),
    Rgb(0xf4, 0xa5, 0x82),
    Rgb(0xb2, 0x18, 0x2b),
];

/// Colour of a cell that has no value.
pub const NO_VALUE: Rgb = Rgb(0xcc, 0xcc, 0xcc);

fn ramp(stops: &[Rgb], t: f64) -> Rgb {
    let t = t.clamp(0.0, 1.0) * (stops.len() - 1) as f64;
    let i = (t.floor() as usize).min(stops.len() - 2);
    Rgb::lerp(stops[i], stops[i + 1], t - i as f64)
}

/// The colour of `v` on a scale over `range` (values beyond the range take the end colours).
pub fn scale_colour(scale: Scale, range: (f64, f64), v: f64) -> Rgb {
    if !v.is_finite() {
        return NO_VALUE;
    }
    let (lo, hi) = range;
    let t = if hi > lo { (v - lo) / (hi - lo) } else { 0.5 };
    match scale {
        Scale::Sequential => ramp(&VIRIDIS, t),
        Scale::Diverging => ramp(&DIVERGING, t),
    }
}
