//! Playback of a gait's crawl cycles in simulation time: the servo at its real speed, scaled by a
//! speed factor, with play / pause / step / scrub.

/// Slowest and fastest playback speed factors.
pub const SPEEDS: std::ops::RangeInclusive<f64> = 0.1..=10.0;

/// What is shown: the pose the servo sliders ask for, or a point of the crawl.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Showing {
    /// Both servos from rest to the sliders' angles.
    Pose,
    /// The gait's crawl cycles at the playback time.
    Crawl,
    /// The drive tab's route (a plan, or cycles driven by hand) at the playback time.
    Route,
}

/// The playback clock.
#[derive(Debug, Clone, PartialEq)]
pub struct Playback {
    pub showing: Showing,
    pub playing: bool,
    /// Simulation time into the crawl, s.
    pub t_s: f64,
    /// Simulation seconds per wall-clock second.
    pub speed: f64,
    /// Step used by ←/→, s of simulation time.
    pub step_s: f64,
}

impl Default for Playback {
    fn default() -> Self {
        Playback {
            showing: Showing::Pose,
            playing: false,
            t_s: 0.0,
            speed: 1.0,
            step_s: 1.0 / 60.0,
        }
    }
}

impl Playback {
    /// Advances the clock by `wall_s` of real time over a crawl lasting `duration_s`; playback
    /// stops at the end. Returns whether the time changed.
    pub fn tick(&mut self, wall_s: f64, duration_s: f64) -> bool {
        if !self.playing || self.showing == Showing::Pose {
            return false;
        }
        let before = self.t_s;
        self.t_s = (self.t_s + wall_s.max(0.0) * self.speed).min(duration_s.max(0.0));
        if self.t_s >= duration_s {
            self.playing = false;
        }
        self.t_s != before
    }

    /// Starts or pauses; playing from the end starts again from the beginning.
    pub fn toggle(&mut self, duration_s: f64) {
        self.crawl();
        if !self.playing && self.t_s >= duration_s {
            self.t_s = 0.0;
        }
        self.playing = !self.playing;
    }

    /// One step forward or back (paused).
    pub fn step(&mut self, forward: bool, duration_s: f64) {
        self.crawl();
        self.playing = false;
        let dt = if forward { self.step_s } else { -self.step_s };
        self.t_s = (self.t_s + dt).clamp(0.0, duration_s.max(0.0));
    }

    /// Back to the start.
    pub fn rewind(&mut self) {
        self.crawl();
        self.t_s = 0.0;
    }

    /// From the pose to the crawl (a route being shown stays shown).
    fn crawl(&mut self) {
        if self.showing == Showing::Pose {
            self.showing = Showing::Crawl;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_clock_runs_at_the_speed_factor_and_stops_at_the_end() {
        let mut p = Playback::default();
        assert!(!p.tick(1.0, 2.0), "paused: nothing moves");
        p.toggle(2.0);
        p.speed = 0.5;
        assert!(p.tick(1.0, 2.0));
        assert_eq!(p.t_s, 0.5);
        p.tick(10.0, 2.0);
        assert_eq!((p.t_s, p.playing), (2.0, false));
        p.toggle(2.0);
        assert_eq!(
            (p.t_s, p.playing),
            (0.0, true),
            "play from the end restarts"
        );
        p.step(false, 2.0);
        assert_eq!((p.t_s, p.playing), (0.0, false));
        p.step(true, 2.0);
        assert!((p.t_s - 1.0 / 60.0).abs() < 1e-12);
    }
}
