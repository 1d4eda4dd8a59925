//! Diagnostics for the F3 overlay: frame time, model time per request and snapshot latency (the
//! request → the first frame that shows its result), as p50 / p99 over the last seconds.

use crate::sim::Snapshot;
use std::collections::VecDeque;
use std::time::Duration;
use web_time::Instant;

/// How far back the statistics look.
pub const WINDOW: Duration = Duration::from_secs(5);

/// Timed samples within the last [`WINDOW`].
#[derive(Debug, Default, Clone)]
pub struct Series {
    samples: VecDeque<(Instant, f64)>,
}

impl Series {
    pub fn push(&mut self, at: Instant, value_s: f64) {
        self.samples.push_back((at, value_s));
        while let Some(&(t, _)) = self.samples.front() {
            if at.duration_since(t) > WINDOW || self.samples.len() > 10_000 {
                self.samples.pop_front();
            } else {
                break;
            }
        }
    }

    /// The `q` quantile (0..=1) of the samples, s; `None` without samples.
    pub fn quantile(&self, q: f64) -> Option<f64> {
        if self.samples.is_empty() {
            return None;
        }
        let mut v: Vec<f64> = self.samples.iter().map(|s| s.1).collect();
        v.sort_by(f64::total_cmp);
        let i = ((v.len() - 1) as f64 * q.clamp(0.0, 1.0)).round() as usize;
        Some(v[i])
    }

    pub fn len(&self) -> usize {
        self.samples.len()
    }

    pub fn is_empty(&self) -> bool {
        self.samples.is_empty()
    }
}

/// The window's performance counters.
#[derive(Debug, Default, Clone)]
pub struct Diagnostics {
    /// Wall time between frames.
    pub frame: Series,
    /// Wall time the window spends drawing one frame (UI, 3D view, egui pass, present).
    pub draw: Series,
    /// Of which: laying out the UI.
    pub layout: Series,
    /// Of which: recording and submitting the 3D view.
    pub view3d: Series,
    /// Of which: tessellating and recording the UI pass, and waiting for the window's next
    /// image (on a CPU adapter the previous frame's rasterising can show here).
    pub acquire: Series,
    /// Of which: submit and present (on a CPU adapter, rasterising shows here).
    pub present: Series,
    /// Share of the window's UI drawn again (the rest is kept from the last frame), 0..=1.
    pub redrawn: Series,
    /// Model time per computed request.
    pub compute: Series,
    /// Request → first frame showing its snapshot.
    pub latency: Series,
    last_frame: Option<Instant>,
    /// A snapshot seen this frame, waiting for the frame to finish.
    pending: Option<(Instant, f64)>,
}

impl Diagnostics {
    /// A new snapshot is shown by the frame being built.
    pub fn snapshot_shown(&mut self, s: &Snapshot) {
        self.pending = Some((s.requested_at, s.compute_s));
    }

    /// The frame that started at `start` is done.
    pub fn frame_done(&mut self, start: Instant) {
        let now = Instant::now();
        if let Some(last) = self.last_frame {
            self.frame
                .push(now, start.duration_since(last).as_secs_f64());
        }
        self.last_frame = Some(start);
        if let Some((requested, compute)) = self.pending.take() {
            self.latency
                .push(now, now.duration_since(requested).as_secs_f64());
            self.compute.push(now, compute);
        }
    }

    /// One line per series: p50 / p99 in ms.
    pub fn lines(&self) -> Vec<String> {
        let ms = |s: &Series, q| {
            s.quantile(q)
                .map_or("–".into(), |v| format!("{:.2}", v * 1e3))
        };
        [
            ("frame interval", &self.frame),
            ("draw time per frame", &self.draw),
            ("  UI layout", &self.layout),
            ("  3D view", &self.view3d),
            ("  UI drawing, wait for image", &self.acquire),
            ("  submit, present", &self.present),
            ("model time per request", &self.compute),
            ("request → frame latency", &self.latency),
        ]
        .into_iter()
        .map(|(name, s)| {
            format!(
                "{name}: p50 {} ms, p99 {} ms ({} samples)",
                ms(s, 0.5),
                ms(s, 0.99),
                s.len()
            )
        })
        .chain(self.redrawn.quantile(0.5).map(|v| {
            format!(
                "UI drawn again: p50 {:.0} % of the window, p99 {:.0} %",
                v * 100.0,
                self.redrawn.quantile(0.99).unwrap_or(v) * 100.0
            )
        }))
        .collect()
    }

    pub fn ui(&self, ctx: &egui::Context) {
        egui::Window::new("Diagnostics (F3)")
            .anchor(egui::Align2::RIGHT_TOP, egui::vec2(-8.0, 8.0))
            .resizable(false)
            .collapsible(false)
            .show(ctx, |ui| {
                ui.small(format!("over the last {} s", WINDOW.as_secs()));
                for l in self.lines() {
                    ui.monospace(l);
                }
            });
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn quantiles_of_a_window() {
        let mut s = Series::default();
        let t0 = Instant::now();
        for i in 1..=100 {
            s.push(t0, i as f64);
        }
        assert_eq!(s.quantile(0.5), Some(51.0));
        assert_eq!(s.quantile(0.99), Some(99.0));
        assert_eq!(Series::default().quantile(0.5), None);
        // Old samples leave the window.
        s.push(t0 + WINDOW + Duration::from_secs(1), 7.0);
        assert_eq!(s.len(), 1);
    }
}
