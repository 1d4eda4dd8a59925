//! Writing frames to files: PNG images, animated GIFs, PNG sequences and MP4 video. Every
//! output is written atomically (to a temporary name beside the target, then renamed), so a
//! failed or interrupted run leaves no partial file at the target path.

pub mod atomic;
pub mod encode;
pub mod png;
