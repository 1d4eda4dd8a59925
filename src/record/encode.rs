//! Frame sinks: animated GIF, numbered PNG sequence, MP4 through ffmpeg. Each writes to a
//! temporary path and moves it into place only when the whole recording succeeded.

use super::atomic::temp_path;
use rayon::prelude::*;
use std::fs::File;
use std::io::{self, BufWriter, Write};
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};

/// What `--out` asks for.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum OutputKind {
    Gif,
    Mp4,
    PngDir,
}

impl OutputKind {
    /// From the path: `.gif`, `.mp4`, or a directory (trailing `/` or an existing directory).
    pub fn from_path(path: &Path) -> Option<OutputKind> {
        let s = path.to_string_lossy();
        if s.ends_with('/') || path.is_dir() {
            return Some(OutputKind::PngDir);
        }
        match path.extension()?.to_str()?.to_ascii_lowercase().as_str() {
            "gif" => Some(OutputKind::Gif),
            "mp4" => Some(OutputKind::Mp4),
            _ => None,
        }
    }
}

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
    encoder: gif::Encoder<BufWriter<File>>,
    tmp: PathBuf,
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
        let tmp = temp_path(target);
        let file = BufWriter::new(File::create(&tmp)?);
        let mut encoder = gif::Encoder::new(file, width, height, &[]).map_err(io::Error::other)?;
        encoder
            .set_repeat(gif::Repeat::Infinite)
            .map_err(io::Error::other)?;
        let delay_cs = ((100.0 / fps as f64).round() as u16).max(1);
        Ok(GifSink {
            encoder,
            tmp,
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
            encoder,
            tmp,
            target,
            ..
        } = *self;
        let mut file = encoder.into_inner().map_err(io::Error::other)?;
        file.flush()?;
        file.get_ref().sync_all()?;
        drop(file);
        std::fs::rename(&tmp, &target)
    }
}

/// Numbered PNG files `frame_00000.png`, … in a directory.
pub struct PngDirSink {
    tmp: PathBuf,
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
        let tmp = temp_path(&target);
        std::fs::create_dir_all(&tmp)?;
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
        let (dir, w, h, first) = (&self.tmp, self.width, self.height, self.next);
        frames.par_iter().enumerate().try_for_each(|(i, rgba)| {
            let path = dir.join(format!("frame_{:05}.png", first + i));
            let mut out = BufWriter::new(File::create(path)?);
            super::png::encode(&mut out, w, h, rgba)?;
            out.flush()
        })?;
        self.next += frames.len();
        Ok(())
    }

    fn finish(self: Box<Self>) -> io::Result<()> {
        if self.target.is_dir() {
            std::fs::remove_dir(&self.target)?;
        }
        std::fs::rename(&self.tmp, &self.target)
    }
}

/// H.264 MP4 by piping raw RGBA frames to `ffmpeg`.
pub struct Mp4Sink {
    child: Child,
    tmp: PathBuf,
    target: PathBuf,
}

impl Mp4Sink {
    pub fn create(target: &Path, width: u32, height: u32, fps: u32) -> io::Result<Mp4Sink> {
        let tmp = temp_path(target).with_extension("mp4");
        let child = Command::new("ffmpeg")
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
                "pad=ceil(iw/2)*2:ceil(ih/2)*2",
                "-c:v",
                "libx264",
                "-pix_fmt",
                "yuv420p",
            ])
            .args(["-movflags", "+faststart", "-f", "mp4"])
            .arg(&tmp)
            .stdin(Stdio::piped())
            .stdout(Stdio::null())
            .spawn()?;
        Ok(Mp4Sink {
            child,
            tmp,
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
        drop(self.child.stdin.take());
        let status = self.child.wait()?;
        if !status.success() {
            let _ = std::fs::remove_file(&self.tmp);
            return Err(io::Error::other(format!("ffmpeg failed ({status})")));
        }
        std::fs::rename(&self.tmp, &self.target)
    }
}

impl Drop for Mp4Sink {
    fn drop(&mut self) {
        // On an early return the child is stopped and its partial output removed.
        if self.child.try_wait().ok().flatten().is_none() {
            let _ = self.child.kill();
            let _ = self.child.wait();
        }
        let _ = std::fs::remove_file(&self.tmp);
    }
}

/// Removes a sink's temporary output after a failure.
pub fn discard(kind: &OutputKind, target: &Path) {
    let target = PathBuf::from(target.to_string_lossy().trim_end_matches('/'));
    let tmp = temp_path(&target);
    match kind {
        OutputKind::PngDir => {
            let _ = std::fs::remove_dir_all(&tmp);
        }
        OutputKind::Mp4 => {
            let _ = std::fs::remove_file(tmp.with_extension("mp4"));
        }
        OutputKind::Gif => {
            let _ = std::fs::remove_file(&tmp);
        }
    }
}
