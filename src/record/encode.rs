//! Frame sinks: animated GIF, numbered PNG sequence, MP4 through ffmpeg. Each writes to an
//! exclusive temporary beside the target and moves it into place only when the whole recording
//! succeeded; dropped before `finish`, a sink removes its temporary.

use crate::io::atomic::{ProcessGuard, TempDir, TempFile};
use rayon::prelude::*;
use std::fs::File;
use std::io::{self, BufWriter, Write};
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};

/// What `--out` asks for.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum OutputKind {
    Gif,
    Mp4,
    PngDir,
}

impl OutputKind {
    /// From the path: a trailing `/` is a directory of PNG files, else `.gif` or `.mp4`.
    /// (An existing directory without the `/` is not taken as one: it is an error later.)
    pub fn from_path(path: &Path) -> Option<OutputKind> {
        if path.as_os_str().as_encoded_bytes().ends_with(b"/") {
            return Some(OutputKind::PngDir);
        }
        match path.extension()?.to_str()?.to_ascii_lowercase().as_str() {
            "gif" => Some(OutputKind::Gif),
            "mp4" => Some(OutputKind::Mp4),
            _ => None,
        }
    }
}

/// Frame rates a GIF shows exactly: its frame delays are whole hundredths of a second, so
/// 100 / fps must be a whole number; 100 fps (1/100 s) is left out because browsers play
/// delays under 2/100 s at 10 fps.
pub const GIF_FPS: [u32; 8] = [1, 2, 4, 5, 10, 20, 25, 50];

/// Is `ffmpeg` runnable?
pub fn ffmpeg_available() -> bool {
    Command::new("ffmpeg")
        .arg("-version")
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .status()
        .is_ok_and(|s| s.success())
}

/// Receives RGBA frames in order, in batches (so that encoding can use every core).
pub trait FrameSink {
    fn write_batch(&mut self, frames: &mut [Vec<u8>]) -> io::Result<()>;
    /// Completes the output and moves it into place.
    fn finish(self: Box<Self>) -> io::Result<()>;
}

/// Animated GIF, looping forever. Colour quantisation (NeuQuant) runs in parallel per frame.
pub struct GifSink {
    encoder: gif::Encoder<BufWriter<TempFile>>,
    target: PathBuf,
    width: u16,
    height: u16,
    /// Frame delay, 1/100 s (the GIF unit).
    delay_cs: u16,
}

/// NeuQuant sampling factor: 1 is best and slowest, 30 fastest.
const GIF_SPEED: i32 = 10;

impl GifSink {
    pub fn create(target: &Path, width: u32, height: u32, fps: u32) -> io::Result<GifSink> {
        let (w, h) = (u16::try_from(width), u16::try_from(height));
        let (Ok(width), Ok(height)) = (w, h) else {
            return Err(io::Error::new(
                io::ErrorKind::InvalidInput,
                "GIF frames are at most 65535 pixels a side",
            ));
        };
        if !GIF_FPS.contains(&fps) {
            return Err(io::Error::new(
                io::ErrorKind::InvalidInput,
                format!("a GIF cannot show {fps} frames per second exactly"),
            ));
        }
        let file = BufWriter::new(TempFile::beside(target)?);
        let mut encoder = gif::Encoder::new(file, width, height, &[]).map_err(io::Error::other)?;
        encoder
            .set_repeat(gif::Repeat::Infinite)
            .map_err(io::Error::other)?;
        let delay_cs = (100 / fps) as u16;
        Ok(GifSink {
            encoder,
            target: target.to_path_buf(),
            width,
            height,
            delay_cs,
        })
    }
}

impl FrameSink for GifSink {
    fn write_batch(&mut self, frames: &mut [Vec<u8>]) -> io::Result<()> {
        let (w, h, delay) = (self.width, self.height, self.delay_cs);
        let encoded: Vec<gif::Frame<'static>> = frames
            .par_iter_mut()
            .map(|rgba| {
                let mut f = gif::Frame::from_rgba_speed(w, h, rgba, GIF_SPEED);
                f.delay = delay;
                f
            })
            .collect();
        for f in &encoded {
            self.encoder.write_frame(f).map_err(io::Error::other)?;
        }
        Ok(())
    }

    fn finish(self: Box<Self>) -> io::Result<()> {
        let GifSink {
            encoder, target, ..
        } = *self;
        let file = encoder.into_inner().map_err(io::Error::other)?;
        let tmp = file.into_inner().map_err(|e| e.into_error())?;
        tmp.persist(&target)
    }
}

/// Numbered PNG files `frame_00000.png`, … in a directory.
pub struct PngDirSink {
    tmp: TempDir,
    target: PathBuf,
    width: u32,
    height: u32,
    next: usize,
}

impl PngDirSink {
    /// The target directory must not exist yet, or be empty.
    pub fn create(target: &Path, width: u32, height: u32) -> io::Result<PngDirSink> {
        let target = PathBuf::from(target.to_string_lossy().trim_end_matches('/'));
        if target.is_dir() && std::fs::read_dir(&target)?.next().is_some() {
            return Err(io::Error::new(
                io::ErrorKind::AlreadyExists,
                "the directory is not empty",
            ));
        }
        let tmp = TempDir::beside(&target)?;
        Ok(PngDirSink {
            tmp,
            target,
            width,
            height,
            next: 0,
        })
    }
}

impl FrameSink for PngDirSink {
    fn write_batch(&mut self, frames: &mut [Vec<u8>]) -> io::Result<()> {
        let (dir, w, h, first) = (self.tmp.path(), self.width, self.height, self.next);
        frames.par_iter().enumerate().try_for_each(|(i, rgba)| {
            let path = dir.join(format!("frame_{:05}.png", first + i));
            let mut out = BufWriter::new(File::create_new(path)?);
            super::png::encode(&mut out, w, h, rgba)?;
            out.flush()
        })?;
        self.next += frames.len();
        Ok(())
    }

    fn finish(self: Box<Self>) -> io::Result<()> {
        // rename(2) replaces an empty directory.
        let PngDirSink { tmp, target, .. } = *self;
        tmp.persist(&target)
    }
}

/// The size of an MP4 of `width` × `height` frames: each side rounded up to even, since its
/// yuv420p pixels come in 2 × 2 blocks (the frames are padded at the right and bottom).
pub fn mp4_size(width: u32, height: u32) -> (u32, u32) {
    (width.next_multiple_of(2), height.next_multiple_of(2))
}

/// H.264 MP4 by piping raw RGBA frames to `ffmpeg`.
pub struct Mp4Sink {
    child: Child,
    guard: Option<ProcessGuard>,
    tmp: Option<TempFile>,
    target: PathBuf,
}

impl Mp4Sink {
    pub fn create(target: &Path, width: u32, height: u32, fps: u32) -> io::Result<Mp4Sink> {
        // Created here, exclusively; ffmpeg (-y) writes into it.
        let tmp = TempFile::beside(target)?;
        let (even_w, even_h) = mp4_size(width, height);
        let mut command = Command::new("ffmpeg");
        command
            .args([
                "-y",
                "-loglevel",
                "error",
                "-f",
                "rawvideo",
                "-pix_fmt",
                "rgba",
            ])
            .args([
                "-s",
                &format!("{width}x{height}"),
                "-r",
                &fps.to_string(),
                "-i",
                "-",
            ])
            // yuv420p needs even sides.
            .args([
                "-vf",
                &format!("pad={even_w}:{even_h}"),
                "-c:v",
                "libx264",
                "-pix_fmt",
                "yuv420p",
            ])
            .args(["-movflags", "+faststart", "-f", "mp4"])
            .arg(tmp.path())
            .stdin(Stdio::piped())
            .stdout(Stdio::null());
        let (child, guard) = ProcessGuard::spawn(&mut command)?;
        Ok(Mp4Sink {
            child,
            guard: Some(guard),
            tmp: Some(tmp),
            target: target.to_path_buf(),
        })
    }
}

impl FrameSink for Mp4Sink {
    fn write_batch(&mut self, frames: &mut [Vec<u8>]) -> io::Result<()> {
        let stdin = self
            .child
            .stdin
            .as_mut()
            .ok_or_else(|| io::Error::other("ffmpeg closed its input"))?;
        for f in frames.iter() {
            stdin.write_all(f)?;
        }
        Ok(())
    }

    fn finish(mut self: Box<Self>) -> io::Result<()> {
        // Closing ffmpeg's input (dropping it) ends its stream.
        self.child.stdin = None;
        let status = self.child.wait();
        drop(self.guard.take());
        let status = status?;
        if !status.success() {
            return Err(io::Error::other(format!("ffmpeg failed ({status})")));
        }
        let tmp = self
            .tmp
            .take()
            .ok_or_else(|| io::Error::other("no output"))?;
        tmp.persist(&self.target)
    }
}

impl Drop for Mp4Sink {
    fn drop(&mut self) {
        // On an early return the child is stopped, then its partial output removed.
        if self.child.try_wait().ok().flatten().is_none() {
            let _ = self.child.kill();
            let _ = self.child.wait();
        }
        drop(self.guard.take());
        drop(self.tmp.take());
    }
}
