//! Writing frames to files: PNG images, animated GIFs, PNG sequences and MP4 video. Every
//! output is written atomically (to an exclusive temporary beside the target, then renamed),
//! so a failed or interrupted run leaves no partial file at the target path, nor a temporary.
//! `animation` records crawl cycles (for `peri record` and the window); `overlay` burns a
//! caption into frames.

pub mod animation;
pub mod encode;
pub mod limits;
pub mod overlay;
pub mod png;
pub mod stepped;
