//! How motion is sampled and how much of it is asked for: the sampling interval of every
//! timeline, and the number of crawl cycles, checked once here for the window, the command
//! line, the recorder and the analysis alike.

use std::ops::RangeInclusive;

/// Sampling interval of every timeline that is played back or plotted (the gait's expansion,
/// the path to a pose), s of simulation time.
pub const TIMELINE_DT_S: f64 = 2e-3;

/// The crawl cycles one watches or records, where the window's slider runs (more are typed).
pub const EXPLORE_CYCLES: RangeInclusive<usize> = Cycles::MIN..=20;

/// A number of crawl cycles (expansion + contraction), [`Cycles::MIN`]..=[`Cycles::MAX`]: the
/// most bounds the work of any request that computes, plays or records a crawl.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub struct Cycles(usize);

/// A number of crawl cycles outside [`Cycles::MIN`]..=[`Cycles::MAX`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, thiserror::Error)]
#[error("cycles = {value}: {}", Cycles::allowed())]
pub struct CyclesError {
    /// The number refused (a typed one may not fit a `usize`).
    pub value: u64,
}

impl Cycles {
    pub const MIN: usize = 1;
    pub const MAX: usize = 1000;

    /// `n` cycles, or why not.
    pub const fn new(n: usize) -> Result<Cycles, CyclesError> {
        if n >= Self::MIN && n <= Self::MAX {
            Ok(Cycles(n))
        } else {
            Err(CyclesError { value: n as u64 })
        }
    }

    pub const fn get(self) -> usize {
        self.0
    }

    /// What is allowed, as every message words it: "allowed 1..=1000".
    pub fn allowed() -> String {
        format!("allowed {}..={}", Self::MIN, Self::MAX)
    }
}

impl std::fmt::Display for Cycles {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        self.0.fmt(f)
    }
}

impl TryFrom<u64> for Cycles {
    type Error = CyclesError;

    /// A whole number as typed, of any size.
    fn try_from(n: u64) -> Result<Cycles, CyclesError> {
        usize::try_from(n)
            .ok()
            .and_then(|n| Cycles::new(n).ok())
            .ok_or(CyclesError { value: n })
    }
}

impl CyclesError {
    /// The message with the count named `name` (`--cycles = 0: allowed 1..=1000`).
    pub fn named(&self, name: &str) -> String {
        format!("{name} = {}: {}", self.value, Cycles::allowed())
    }
}
