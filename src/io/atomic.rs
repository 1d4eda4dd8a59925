//! Temporary outputs beside their targets, moved into place by one rename.
//!
//! Temporaries are created exclusively (never through an existing file or link) with an
//! unpredictable name in the target's directory, so the rename is atomic and two runs writing
//! the same target never share one: the last rename wins, with a complete file. Every live
//! temporary is kept in a registry; a SIGINT, SIGTERM or SIGHUP removes them (stopping the
//! child processes writing them first) and exits with 128 + the signal number.

use std::fs::File;
use std::io::{self, Write};
use std::path::{Path, PathBuf};
use std::process::Child;
use std::sync::{Mutex, MutexGuard, PoisonError};

/// Something to clean up when a signal ends the process.
#[derive(Debug, Clone, PartialEq, Eq)]
enum Live {
    /// A temporary file or directory (removed with its contents).
    Path(PathBuf),
    /// A child process writing a temporary (killed before the paths are removed).
    Process(u32),
    /// An output already moved into place whole (what an interruption then says was written).
    Done(PathBuf),
}

static LIVE: Mutex<Vec<Live>> = Mutex::new(Vec::new());

fn live() -> MutexGuard<'static, Vec<Live>> {
    LIVE.lock().unwrap_or_else(PoisonError::into_inner)
}

fn unregister(registry: &mut Vec<Live>, item: &Live) {
    if let Some(i) = registry.iter().rposition(|l| l == item) {
        registry.remove(i);
    }
}

/// Notes an output moved into place whole, for what an interruption says; the last 32 are
/// kept (a long session of the window saves many files).
fn done(registry: &mut Vec<Live>, target: &Path) {
    let kept = registry
        .iter()
        .filter(|l| matches!(l, Live::Done(_)))
        .count();
    if kept >= 32
        && let Some(i) = registry.iter().position(|l| matches!(l, Live::Done(_)))
    {
        registry.remove(i);
    }
    registry.push(Live::Done(target.to_path_buf()));
}

/// The temporaries alive now (for tests and diagnostics).
pub fn live_paths() -> Vec<PathBuf> {
    live()
        .iter()
        .filter_map(|l| match l {
            Live::Path(p) => Some(p.clone()),
            Live::Process(_) | Live::Done(_) => None,
        })
        .collect()
}

/// Stops the registered processes, then removes the registered paths.
#[cfg(not(target_arch = "wasm32"))]
fn remove_all(registry: &mut Vec<Live>) {
    for item in registry.iter() {
        if let Live::Process(pid) = item
            && let Ok(pid) = libc::pid_t::try_from(*pid)
        {
            // SAFETY: plain system calls on a process id: a child of ours, unregistered as soon
            // as it has been reaped.
            unsafe {
                libc::kill(pid, libc::SIGKILL);
                libc::waitpid(pid, std::ptr::null_mut(), 0);
            }
        }
    }
    for item in registry.drain(..) {
        if let Live::Path(p) = item {
            // Another thread may still be adding files to a directory: retry a few times.
            for _ in 0..10 {
                let gone = match std::fs::symlink_metadata(&p) {
                    Err(_) => true,
                    Ok(m) if m.is_dir() => std::fs::remove_dir_all(&p).is_ok(),
                    Ok(_) => std::fs::remove_file(&p).is_ok(),
                };
                if gone {
                    break;
                }
            }
        }
    }
}

/// Installs (once) the handler of SIGINT, SIGTERM and SIGHUP: it removes the live temporaries
/// and ends the process with status 128 + the signal (130, 143, 129).
pub fn install_signal_handler() {
    // A browser (wasm32) has no signals.
    #[cfg(not(target_arch = "wasm32"))]
    {
        static ONCE: std::sync::Once = std::sync::Once::new();
        ONCE.call_once(|| {
            use signal_hook::consts::{SIGHUP, SIGINT, SIGTERM};
            // A signal ignored when the process started (`nohup`, a shell's background job) stays
            // ignored.
            let handled: Vec<i32> = [SIGINT, SIGTERM, SIGHUP]
                .into_iter()
                .filter(|&s| !ignored(s))
                .collect();
            let Ok(mut signals) = signal_hook::iterator::Signals::new(handled) else {
                return;
            };
            let spawned = std::thread::Builder::new()
                .name("peri-signals".into())
                .spawn(move || {
                    if let Some(sig) = signals.forever().next() {
                        // Held until the end: no temporary is registered or renamed meanwhile.
                        let mut registry = live();
                        let done: Vec<String> = registry
                            .iter()
                            .filter_map(|l| match l {
                                Live::Done(p) => Some(crate::escape::path(p)),
                                _ => None,
                            })
                            .collect();
                        remove_all(&mut registry);
                        let said = if done.is_empty() {
                            "no output written".to_string()
                        } else {
                            format!("written whole: {}; nothing else", done.join(", "))
                        };
                        let _ = writeln!(io::stderr(), "\ninterrupted: {said}");
                        // SAFETY: `_exit` ends the process at once, without running atexit
                        // handlers that might race with the graphics driver on other threads.
                        unsafe { libc::_exit(128 + sig) };
                    }
                });
            drop(spawned);
        });
    }
}

/// Whether `signal` is ignored now (SIG_IGN).
#[cfg(not(target_arch = "wasm32"))]
fn ignored(signal: i32) -> bool {
    // SAFETY: sigaction with a null new action only reads the current one into `old`, a
    // zeroed (valid) struct.
    unsafe {
        let mut old: libc::sigaction = std::mem::zeroed();
        libc::sigaction(signal, std::ptr::null(), &mut old) == 0
            && old.sa_sigaction == libc::SIG_IGN
    }
}

/// The target's name as its temporary's name starts (`.NAME.partial-XXXXXXXX`): at most 200
/// bytes of it, so that the temporary of a target with a name of up to 255 bytes (the longest a
/// file system takes) still fits.
fn file_name(target: &Path) -> String {
    let name = target
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_else(|| "output".into());
    let mut end = name.len().min(200);
    while !name.is_char_boundary(end) {
        end -= 1;
    }
    name[..end].to_string()
}

/// Refuses an existing target that is neither a regular file nor a symbolic link (which is
/// replaced, not followed): writing "onto" a FIFO, a socket or a device would replace the node
/// (`/dev/null` itself, as root) with a regular file.
fn check_replaceable(target: &Path) -> io::Result<()> {
    match std::fs::symlink_metadata(target) {
        Ok(m) if !m.is_file() && !m.file_type().is_symlink() && !m.is_dir() => Err(io::Error::new(
            io::ErrorKind::InvalidInput,
            "exists and is not a regular file (a FIFO, socket or device); refused",
        )),
        _ => Ok(()),
    }
}

/// The directory a target lives in ("." for a bare name).
fn parent_dir(target: &Path) -> &Path {
    match target.parent() {
        Some(p) if !p.as_os_str().is_empty() => p,
        _ => Path::new("."),
    }
}

/// Asks for `mode` (before the umask) where files have Unix modes.
fn with_mode<'a, 'b, 'c>(
    b: &'c mut tempfile::Builder<'a, 'b>,
    mode: u32,
) -> &'c mut tempfile::Builder<'a, 'b> {
    #[cfg(unix)]
    {
        use std::os::unix::fs::PermissionsExt;
        b.permissions(std::fs::Permissions::from_mode(mode))
    }
    #[cfg(not(unix))]
    {
        let _ = mode;
        b
    }
}

/// `.NAME.partial-XXXXXX` beside `target`, XXXXXX random.
fn builder(prefix: &str) -> tempfile::Builder<'_, '_> {
    let mut b = tempfile::Builder::new();
    b.prefix(prefix).rand_bytes(8);
    b
}

/// What an output target must be.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Target {
    /// A file (created or replaced).
    File,
    /// A directory (created, or an existing empty one replaced).
    Dir,
}

/// Why an output target cannot be written there; the message says what is wrong without the
/// target's own path (the caller names it, as its flag or field).
#[derive(Debug, thiserror::Error)]
pub enum TargetError {
    #[error("ends in `/`, expected a file name")]
    TrailingSlash,
    #[error("is a directory")]
    IsDirectory,
    #[error("exists and is not a directory")]
    NotDirectory,
    #[error("the directory is not empty")]
    NotEmpty,
    /// Something exists there that cannot be replaced or listed.
    #[error("{0}")]
    Existing(io::Error),
    #[error("the directory {} does not exist", crate::escape::path(.0))]
    NoParent(PathBuf),
    #[error("{} is not a directory", crate::escape::path(.0))]
    ParentNotDirectory(PathBuf),
    /// The directory refused a new entry; `why` is the system's reason without the
    /// temporary's name.
    #[error("cannot write in {}: {why}", crate::escape::path(.dir))]
    NotWritable { dir: PathBuf, why: String },
}

/// Checks, before any expensive work, that `target` can be written as a file or a directory:
/// the right kind of thing or nothing at that path, an existing directory to hold it, and that
/// directory accepts a new entry (tried with an exclusive, unpredictable temporary name).
pub fn check_target(target: &Path, kind: Target) -> Result<(), TargetError> {
    let slash = target.as_os_str().as_encoded_bytes().ends_with(b"/");
    let path = if slash {
        PathBuf::from(target.to_string_lossy().trim_end_matches('/'))
    } else {
        target.to_path_buf()
    };
    let meta = std::fs::metadata(&path).ok();
    match kind {
        Target::File => {
            if slash {
                return Err(TargetError::TrailingSlash);
            }
            if meta.as_ref().is_some_and(|m| m.is_dir()) {
                return Err(TargetError::IsDirectory);
            }
            check_replaceable(&path).map_err(TargetError::Existing)?;
        }
        Target::Dir => {
            if let Some(m) = &meta {
                if !m.is_dir() {
                    return Err(TargetError::NotDirectory);
                }
                let mut entries = std::fs::read_dir(&path).map_err(TargetError::Existing)?;
                if entries.next().is_some() {
                    return Err(TargetError::NotEmpty);
                }
            }
        }
    }
    let dir = parent_dir(&path);
    match std::fs::metadata(dir) {
        Err(_) => return Err(TargetError::NoParent(dir.to_path_buf())),
        Ok(m) if !m.is_dir() => return Err(TargetError::ParentNotDirectory(dir.to_path_buf())),
        Ok(_) => {}
    }
    let prefix = format!(".{}.partial-", file_name(&path));
    let tried = match kind {
        Target::File => builder(&prefix).tempfile_in(dir).map(drop),
        Target::Dir => builder(&prefix).tempdir_in(dir).map(drop),
    };
    tried.map_err(|e| TargetError::NotWritable {
        dir: dir.to_path_buf(),
        why: reason(&e),
    })
}

/// Why creating or renaming a temporary failed, without its name: tempfile appends "at path
/// …" with the random name of a file the user never asked for (and that may never have
/// existed).
fn reason(e: &io::Error) -> String {
    let text = e.to_string();
    match text.rfind(" at path ") {
        Some(i) => text[..i].to_string(),
        None => text,
    }
}

/// `e` reworded to name the target it was for: "cannot write TARGET: why".
fn for_target(e: io::Error, target: &Path) -> io::Error {
    let target = crate::escape::path(target);
    io::Error::new(e.kind(), format!("cannot write {target}: {}", reason(&e)))
}

/// A temporary file beside its target, removed if dropped before `persist`.
pub struct TempFile {
    file: Option<tempfile::NamedTempFile>,
    path: PathBuf,
}

impl TempFile {
    /// Creates `.NAME.partial-XXXXXXXX` exclusively in the directory of `target`. The error
    /// names `target`.
    pub fn beside(target: &Path) -> io::Result<TempFile> {
        install_signal_handler();
        let prefix = format!(".{}.partial-", file_name(target));
        let mut registry = live();
        let file = with_mode(&mut builder(&prefix), 0o666)
            .tempfile_in(parent_dir(target))
            .map_err(|e| for_target(e, target))?;
        let path = file.path().to_path_buf();
        registry.push(Live::Path(path.clone()));
        Ok(TempFile {
            file: Some(file),
            path,
        })
    }

    pub fn path(&self) -> &Path {
        &self.path
    }

    fn file(&mut self) -> io::Result<&mut File> {
        self.file
            .as_mut()
            .map(|f| f.as_file_mut())
            .ok_or_else(|| io::Error::other("temporary file already closed"))
    }

    /// Flushes to disk and renames onto `target` (replacing it, not following a link there).
    /// The error names `target`.
    pub fn persist(mut self, target: &Path) -> io::Result<()> {
        self.file()
            .and_then(|f| f.sync_all())
            .and_then(|()| check_replaceable(target))
            .map_err(|e| for_target(e, target))?;
        let mut registry = live();
        let Some(file) = self.file.take() else {
            return Err(for_target(io::Error::other("already closed"), target));
        };
        let result = file.persist(target).map(drop).map_err(|e| e.error);
        unregister(&mut registry, &Live::Path(self.path.clone()));
        if result.is_ok() {
            done(&mut registry, target);
        }
        result.map_err(|e| for_target(e, target))
    }
}

impl Write for TempFile {
    fn write(&mut self, buf: &[u8]) -> io::Result<usize> {
        self.file()?.write(buf)
    }
    fn flush(&mut self) -> io::Result<()> {
        self.file()?.flush()
    }
}

impl Drop for TempFile {
    fn drop(&mut self) {
        let mut registry = live();
        drop(self.file.take());
        unregister(&mut registry, &Live::Path(self.path.clone()));
    }
}

/// A temporary directory beside its target, removed with its contents if dropped before
/// `persist`.
pub struct TempDir {
    dir: Option<tempfile::TempDir>,
    path: PathBuf,
}

impl TempDir {
    /// Creates `.NAME.partial-XXXXXXXX/` exclusively in the directory of `target`. The error
    /// names `target`.
    pub fn beside(target: &Path) -> io::Result<TempDir> {
        Self::create(parent_dir(target), &file_name(target), target)
    }

    /// `.NAME.partial-XXXXXXXX/` created exclusively in `dir` and registered; the error names
    /// `target`.
    fn create(dir: &Path, name: &str, target: &Path) -> io::Result<TempDir> {
        install_signal_handler();
        let prefix = format!(".{name}.partial-");
        let mut registry = live();
        let tmp = with_mode(&mut builder(&prefix), 0o777)
            .tempdir_in(dir)
            .map_err(|e| for_target(e, target))?;
        let path = tmp.path().to_path_buf();
        registry.push(Live::Path(path.clone()));
        Ok(TempDir {
            dir: Some(tmp),
            path,
        })
    }

    pub fn path(&self) -> &Path {
        &self.path
    }

    /// Renames the directory onto `target`, which must not exist or be an empty directory.
    /// The error names `target`.
    pub fn persist(self, target: &Path) -> io::Result<()> {
        self.persist_locked(target, &mut live())
    }

    fn persist_locked(mut self, target: &Path, registry: &mut Vec<Live>) -> io::Result<()> {
        let result = std::fs::rename(&self.path, target).map_err(|e| for_target(e, target));
        match (self.dir.take(), &result) {
            (Some(d), Ok(())) => drop(d.keep()),
            (d, _) => drop(d),
        }
        unregister(registry, &Live::Path(self.path.clone()));
        if result.is_ok() {
            done(registry, target);
        }
        // Its Drop would take the registry lock that the caller holds; nothing is left to do.
        std::mem::forget(self);
        result
    }

    /// Moves every file of this directory into `target`, an existing directory, as one step
    /// (a signal waits until all are moved, then says they were written), replacing files of
    /// the same names; then removes this directory. The directory must lie in `target` or
    /// beside it (one file system). Returns the paths written.
    pub fn move_files_into(mut self, target: &Path) -> io::Result<Vec<PathBuf>> {
        let mut registry = live();
        let mut names: Vec<std::ffi::OsString> = std::fs::read_dir(&self.path)?
            .map(|e| e.map(|e| e.file_name()))
            .collect::<io::Result<_>>()?;
        names.sort();
        let mut written = Vec::with_capacity(names.len());
        for name in names {
            let to = target.join(&name);
            check_replaceable(&to).map_err(|e| for_target(e, &to))?;
            std::fs::rename(self.path.join(&name), &to).map_err(|e| for_target(e, &to))?;
            done(&mut registry, &to);
            written.push(to);
        }
        drop(self.dir.take());
        unregister(&mut registry, &Live::Path(self.path.clone()));
        Ok(written)
    }

    /// Creates `.NAME.partial-XXXXXXXX/` exclusively inside `dir` (an existing directory the
    /// files will be moved into by [`TempDir::move_files_into`]).
    pub fn inside(dir: &Path, name: &str) -> io::Result<TempDir> {
        Self::create(dir, name, dir)
    }
}

/// Moves a finished directory and then a finished file onto their targets as one step: a
/// signal waits until both are in place (the report's figures folder, then the report that
/// links them).
pub fn persist_dir_then_file(dir: (TempDir, &Path), file: (TempFile, &Path)) -> io::Result<()> {
    let (mut tmp, target) = file;
    tmp.file()
        .and_then(|f| f.sync_all())
        .and_then(|()| check_replaceable(target))
        .map_err(|e| for_target(e, target))?;
    let mut registry = live();
    dir.0.persist_locked(dir.1, &mut registry)?;
    let Some(f) = tmp.file.take() else {
        return Err(for_target(io::Error::other("already closed"), target));
    };
    let result = f.persist(target).map(drop).map_err(|e| e.error);
    unregister(&mut registry, &Live::Path(tmp.path.clone()));
    if result.is_ok() {
        done(&mut registry, target);
    }
    result.map_err(|e| for_target(e, target))
}

impl Drop for TempDir {
    fn drop(&mut self) {
        let mut registry = live();
        drop(self.dir.take());
        unregister(&mut registry, &Live::Path(self.path.clone()));
    }
}

/// A registered child process: killed by the signal handler before the temporaries are
/// removed. Drop the guard as soon as the child has been waited for.
pub struct ProcessGuard(u32);

impl ProcessGuard {
    /// Spawns `command` and registers the child (with no gap a signal could fall into).
    pub fn spawn(command: &mut std::process::Command) -> io::Result<(Child, ProcessGuard)> {
        install_signal_handler();
        let mut registry = live();
        let child = command.spawn()?;
        let pid = child.id();
        registry.push(Live::Process(pid));
        Ok((child, ProcessGuard(pid)))
    }
}

impl Drop for ProcessGuard {
    fn drop(&mut self) {
        unregister(&mut live(), &Live::Process(self.0));
    }
}

/// Writes `target` through `write`, atomically: on error the temporary file is removed and the
/// target is left as it was. The error names `target` ("cannot write TARGET: why"), never the
/// temporary.
pub fn write_file(
    target: &Path,
    write: impl FnOnce(&mut io::BufWriter<TempFile>) -> io::Result<()>,
) -> io::Result<()> {
    let mut w = io::BufWriter::new(TempFile::beside(target)?);
    let tmp = write(&mut w)
        .and_then(|()| w.into_inner().map_err(|e| e.into_error()))
        .map_err(|e| for_target(e, target))?;
    tmp.persist(target)
}
