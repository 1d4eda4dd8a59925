//! Peri Studio: the model of the Peri origami crawling robot and the tools built on it.

pub mod model;
pub mod cli;
