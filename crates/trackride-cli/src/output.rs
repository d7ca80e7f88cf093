//! Everything the tool writes: output folders that appear whole or not at all, single
//! output files, standard output, and the clean-up on SIGINT/SIGTERM.
//!
//! An output folder is built in a staging folder beside it (same parent, so the same
//! file system) and swapped in with one `renameat2(RENAME_EXCHANGE)`: a reader, or a
//! second run into the same folder, sees the old folder or the new one, never a mix,
//! and never a moment without either. The old folder, now at the staging path, is then
//! removed. Folders the tool made carry a marker file; anything else (a symlink, a
//! device, a file, a non-empty folder without the marker) is never replaced.

use std::ffi::OsString;
use std::fs::{self, File, OpenOptions};
use std::io::{self, BufWriter, Write};
use std::os::fd::AsFd;
use std::path::{Path, PathBuf};
use std::sync::{Mutex, MutexGuard, OnceLock};
use std::time::{Duration, Instant};

use anyhow::{anyhow, Context, Result};

use crate::common::input_error;

/// Marker file of an output folder made by trackride; its presence allows the next
/// run to replace the folder whole, and it is the lock file of a sweep.
pub const MARKER: &str = ".trackride-output";

/// What the signal handler cleans up, and what the commits hold while they move
/// folders, so that a signal never interrupts a swap half-way.
#[derive(Default)]
struct Registry {
    /// Staging folders and temporary files to remove on a signal.
    temp: Vec<PathBuf>,
    /// Printed to stderr on a signal (a sweep's resume hint).
    note: Option<Box<dyn Fn() -> String + Send>>,
}

fn registry() -> MutexGuard<'static, Registry> {
    static REGISTRY: OnceLock<Mutex<Registry>> = OnceLock::new();
    REGISTRY
        .get_or_init(Default::default)
        .lock()
        .unwrap_or_else(|e| e.into_inner())
}

/// Staging path → target path, to word error messages with the path the user asked for.
fn shown_paths() -> MutexGuard<'static, Vec<(String, String)>> {
    static SHOWN: OnceLock<Mutex<Vec<(String, String)>>> = OnceLock::new();
    SHOWN
        .get_or_init(Default::default)
        .lock()
        .unwrap_or_else(|e| e.into_inner())
}

fn register(path: &Path) {
    registry().temp.push(path.to_path_buf());
}

fn deregister(path: &Path) {
    registry().temp.retain(|p| p != path);
}

/// Runs `f` where no signal clean-up can run in between (a sweep's row write).
pub fn guarded<R>(f: impl FnOnce() -> R) -> R {
    let _guard = registry();
    f()
}

/// Sets the text printed to stderr if the run is interrupted.
pub fn set_interrupt_note(note: Option<Box<dyn Fn() -> String + Send>>) {
    registry().note = note;
}

/// Installs the SIGINT/SIGTERM handling: remove staging folders and temporary files,
/// print the interrupt note, exit 128 + signal (130, 143).
pub fn install_signal_handlers() {
    use signal_hook::consts::{SIGINT, SIGTERM};
    let Ok(mut signals) = signal_hook::iterator::Signals::new([SIGINT, SIGTERM]) else {
        return;
    };
    std::thread::spawn(move || {
        if let Some(signal) = signals.forever().next() {
            // Waits for a commit under way to finish: its folder is then whole.
            let reg = registry();
            for path in &reg.temp {
                remove_any(path);
            }
            if let Some(note) = &reg.note {
                crate::console::errln(format_args!("{}", note()));
            }
            std::process::exit(128 + signal);
        }
    });
}

/// Removes a file or a folder (not following symlinks), retrying briefly: another thread
/// may still be creating files inside.
fn remove_any(path: &Path) {
    for _ in 0..5 {
        match fs::symlink_metadata(path) {
            Err(_) => return,
            Ok(m) if m.is_dir() => {
                if fs::remove_dir_all(path).is_ok() {
                    return;
                }
            }
            Ok(_) => {
                if fs::remove_file(path).is_ok() {
                    return;
                }
            }
        }
        std::thread::sleep(Duration::from_millis(10));
    }
}

/// `message` with every staging path replaced by the path it stands for.
pub fn with_shown_paths(message: &str) -> String {
    let mut m = message.to_owned();
    for (staging, target) in shown_paths().iter() {
        m = m.replace(staging.as_str(), target.as_str());
    }
    m
}

/// The folder that `target` lives in (`.` for a bare name).
fn parent_of(target: &Path) -> PathBuf {
    match target.parent() {
        Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
        _ => PathBuf::from("."),
    }
}

fn file_name_of(target: &Path, default: &str) -> String {
    target
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_else(|| default.to_owned())
}

/// Creates `dir` and any missing parents, marking each folder it creates as made by
/// trackride (so that `trackride-out/`, made as the parent of `trackride-out/frf/`, can
/// later be replaced by `simulate`). Refuses to go through a symlink at the last level.
fn create_dirs_marked(dir: &Path) -> Result<()> {
    let mut missing = Vec::new();
    let mut d = dir.to_path_buf();
    loop {
        match fs::symlink_metadata(&d) {
            Ok(m) if m.is_dir() => break,
            Ok(m) if m.file_type().is_symlink() && d.is_dir() => break,
            Ok(_) => {
                return Err(input_error(format!(
                    "{}: exists and is not a folder: cannot put output inside it",
                    d.display()
                )))
            }
            Err(_) => {
                missing.push(d.clone());
                match d.parent() {
                    Some(p) if !p.as_os_str().is_empty() => d = p.to_path_buf(),
                    _ => break,
                }
            }
        }
    }
    for d in missing.iter().rev() {
        match fs::create_dir(d) {
            Ok(()) => write_marker(d, "(parent of an output folder)")?,
            Err(e) if e.kind() == io::ErrorKind::AlreadyExists && d.is_dir() => {}
            Err(e) => return Err(anyhow!("cannot create {}: {e}", d.display())),
        }
    }
    Ok(())
}

fn write_marker(dir: &Path, command: &str) -> Result<()> {
    let path = dir.join(MARKER);
    fs::write(
        &path,
        format!("made by trackride {command}; the next run into this folder replaces it whole\n"),
    )
    .map_err(|e| anyhow!("cannot write {}: {e}", path.display()))
}

/// What is at an output folder's path.
#[derive(Debug, PartialEq)]
enum FolderState {
    Absent,
    /// An empty folder, or one made by trackride: may be replaced.
    Replaceable,
}

/// Checks that `target` may become (or be replaced by) an output folder.
fn check_folder(target: &Path) -> Result<FolderState> {
    let shown = target.display();
    let meta = match fs::symlink_metadata(target) {
        Err(e) if e.kind() == io::ErrorKind::NotFound => return Ok(FolderState::Absent),
        Err(e) => return Err(input_error(format!("--out {shown}: cannot inspect: {e}"))),
        Ok(m) => m,
    };
    let kind = meta.file_type();
    if kind.is_symlink() {
        return Err(input_error(format!(
            "--out {shown}: is a symbolic link: trackride never writes through one (give the folder's real path)"
        )));
    }
    if !kind.is_dir() {
        let what = if kind.is_file() {
            "a file"
        } else {
            "a device, pipe or socket"
        };
        return Err(input_error(format!(
            "--out {shown}: is {what}, not a folder: give a new or trackride-made folder"
        )));
    }
    // Only the marker proves that trackride made a folder: file names do not (a user's
    // `icons/logo.svg` is named as a plot is).
    let marked = fs::symlink_metadata(target.join(MARKER)).is_ok_and(|m| m.is_file());
    let empty = fs::read_dir(target)
        .map_err(|e| input_error(format!("--out {shown}: cannot read the folder: {e}")))?
        .next()
        .is_none();
    if marked || empty {
        Ok(FolderState::Replaceable)
    } else {
        Err(input_error(format!(
            "--out {shown}: a non-empty folder that trackride did not make (no {MARKER} in it): give a missing path, an empty folder, or a folder that trackride made"
        )))
    }
}

/// Name of this process's staging folder or temporary file for `name`; the process id
/// in it lets a later run tell a dead run's left-overs from a running one's.
fn staging_name(name: &str, pid: u32) -> String {
    format!(".{name}.tmp-{pid}")
}

/// Removes the staging folders and temporary files of `name` left in `parent` by
/// processes that no longer run (killed with SIGKILL, or a power cut).
fn remove_stale(parent: &Path, name: &str) {
    let prefix = format!(".{name}.tmp-");
    let Ok(entries) = fs::read_dir(parent) else {
        return;
    };
    for entry in entries.flatten() {
        let file = entry.file_name();
        let Some(pid) = file
            .to_str()
            .and_then(|f| f.strip_prefix(&prefix))
            .and_then(|p| p.parse::<u32>().ok())
        else {
            continue;
        };
        if pid != std::process::id() && !process_alive(pid) {
            remove_any(&entry.path());
        }
    }
}

fn process_alive(pid: u32) -> bool {
    let Some(pid) = i32::try_from(pid).ok().and_then(rustix::process::Pid::from_raw) else {
        return false;
    };
    // EPERM: it exists but belongs to someone else.
    !matches!(
        rustix::process::test_kill_process(pid),
        Err(rustix::io::Errno::SRCH)
    )
}

/// Holds the lock of a trackride folder (a `flock` on its marker): exclusive while a
/// sweep writes into it, shared while a run replaces it (two replacements may overlap,
/// each exchange being atomic, but never a replacement and a sweep).
pub struct FolderLock {
    _file: File,
}

impl FolderLock {
    /// Locks `dir`'s marker; `None` if another process holds it.
    fn try_lock(dir: &Path, exclusive: bool) -> Result<Option<FolderLock>> {
        let path = dir.join(MARKER);
        let file = match crate::input::open_regular(&path, "marker") {
            Ok(f) => f,
            Err(_) if fs::symlink_metadata(&path).is_err() => {
                // An empty folder: nothing to lock against yet.
                return Ok(Some(FolderLock {
                    _file: File::open(dir).with_context(|| format!("cannot open {}", dir.display()))?,
                }));
            }
            Err(e) => return Err(input_error(e)),
        };
        let operation = if exclusive {
            rustix::fs::FlockOperation::NonBlockingLockExclusive
        } else {
            rustix::fs::FlockOperation::NonBlockingLockShared
        };
        match rustix::fs::flock(file.as_fd(), operation) {
            Ok(()) => Ok(Some(FolderLock { _file: file })),
            Err(rustix::io::Errno::WOULDBLOCK) => Ok(None),
            Err(e) => Err(anyhow!("cannot lock {}: {e}", path.display())),
        }
    }

    /// Locks `dir` for a sweep, refusing (exit 2) if another run holds it; waits a moment
    /// for a replacement under way to finish.
    pub fn for_sweep(dir: &Path) -> Result<FolderLock> {
        let deadline = Instant::now() + Duration::from_secs(2);
        loop {
            match FolderLock::try_lock(dir, true)? {
                Some(lock) => return Ok(lock),
                None if Instant::now() < deadline => std::thread::sleep(Duration::from_millis(20)),
                None => return Err(busy(dir)),
            }
        }
    }
}

fn busy(dir: &Path) -> anyhow::Error {
    input_error(format!(
        "--out {}: another trackride run is writing into this folder: wait for it to finish, or give another --out",
        dir.display()
    ))
}

/// Prepares `target` as a sweep's folder, which is written in place (its results.csv is
/// the progress record): refuses what may not be written into, creates it if absent, and
/// replaces a folder that another command made (its files would otherwise stay beside
/// the sweep's) by an empty one.
pub fn sweep_folder(target: &Path) -> Result<()> {
    let state = check_folder(target)?;
    // A marker is one line; never read more of whatever stands in its place.
    let marker = crate::input::read_file(&target.join(MARKER), "marker", 256, "")
        .ok()
        .and_then(|b| String::from_utf8(b).ok())
        .unwrap_or_default();
    let foreign = !marker.is_empty() && !marker.starts_with("made by trackride sweep");
    if state == FolderState::Replaceable && foreign && !target.join("results.csv").exists() {
        Staging::new(target, "sweep")?.commit()?;
        return Ok(());
    }
    if state == FolderState::Absent {
        create_dirs_marked(&parent_of(target))?;
        match fs::create_dir(target) {
            Ok(()) => {}
            Err(e) if e.kind() == io::ErrorKind::AlreadyExists => {
                check_folder(target)?;
            }
            Err(e) => return Err(anyhow!("cannot create {}: {e}", target.display())),
        }
    }
    if !target.join(MARKER).exists() {
        write_marker(target, "sweep")?;
    }
    Ok(())
}

/// A staging folder that becomes `target` on [`Staging::commit`], and is removed if
/// dropped uncommitted (a failed run leaves nothing behind).
pub struct Staging {
    dir: PathBuf,
    target: PathBuf,
    committed: bool,
}

impl Staging {
    /// Checks `target`, removes stale staging folders of dead runs, and creates this
    /// run's staging folder beside `target`, marked as made by `command`.
    pub fn new(target: &Path, command: &str) -> Result<Staging> {
        let state = check_folder(target)?;
        if state == FolderState::Replaceable && FolderLock::try_lock(target, false)?.is_none() {
            return Err(busy(target));
        }
        let name = file_name_of(target, "trackride-out");
        let parent = parent_of(target);
        create_dirs_marked(&parent)?;
        remove_stale(&parent, &name);
        let dir = parent.join(staging_name(&name, std::process::id()));
        remove_any(&dir);
        register(&dir);
        fs::create_dir(&dir).map_err(|e| anyhow!("cannot create {}: {e}", dir.display()))?;
        shown_paths().push((dir.display().to_string(), target.display().to_string()));
        let staging = Staging {
            dir,
            target: target.to_path_buf(),
            committed: false,
        };
        write_marker(&staging.dir, command)?;
        Ok(staging)
    }

    /// Path of a file inside the staging folder.
    pub fn path(&self, file: &str) -> PathBuf {
        self.dir.join(file)
    }

    /// Creates a file in the staging folder; its write errors name the target's path.
    pub fn create(&self, file: &str) -> Result<OutFile> {
        OutFile::create(&self.dir.join(file), &self.target.join(file))
    }

    /// Writes a whole file into the staging folder.
    pub fn write(&self, file: &str, contents: &[u8]) -> Result<()> {
        let mut f = self.create(file)?;
        f.write_all(contents)?;
        f.finish()
    }

    /// Swaps the staging folder in for `target` with one rename. Subfolders of the old
    /// folder that this run did not write (other commands' default folders inside
    /// `trackride-out/`) are carried over into the new one first.
    pub fn commit(mut self) -> Result<PathBuf> {
        let deadline = Instant::now() + Duration::from_secs(30);
        let old = loop {
            let reg = registry();
            let state = check_folder(&self.target)?;
            let lock = match state {
                FolderState::Absent => None,
                FolderState::Replaceable => match FolderLock::try_lock(&self.target, false)? {
                    Some(lock) => Some(lock),
                    None if Instant::now() < deadline => {
                        drop(reg);
                        std::thread::sleep(Duration::from_millis(50));
                        continue;
                    }
                    None => return Err(anyhow!("{}: results not written", busy(&self.target))),
                },
            };
            let carried = if state == FolderState::Replaceable {
                self.carry_over()?
            } else {
                Vec::new()
            };
            let swapped = swap(&self.dir, &self.target);
            if swapped.is_err() {
                // Give the old folder its subfolders back before this run's folder goes.
                for name in &carried {
                    fs::rename(self.dir.join(name), self.target.join(name)).ok();
                }
            }
            match swapped {
                Ok(Swapped::Placed) => break None,
                Ok(Swapped::Exchanged) => {
                    // The old folder is now at the staging path: still ours to remove.
                    drop(lock);
                    break Some(self.dir.clone());
                }
                Err(e) if e.kind() == io::ErrorKind::AlreadyExists && Instant::now() < deadline => {
                    // Another run placed its folder between the check and the rename.
                    continue;
                }
                Err(e) => {
                    return Err(anyhow!(
                        "cannot move the results into {}: {e}",
                        self.target.display()
                    ))
                }
            }
        };
        self.committed = true;
        match old {
            Some(old) => {
                remove_any(&old);
                deregister(&old);
            }
            None => deregister(&self.dir),
        }
        Ok(self.target.clone())
    }

    /// Moves the old folder's subfolders that this run did not write into the staging
    /// folder; returns their names.
    fn carry_over(&self) -> Result<Vec<OsString>> {
        let mut carried = Vec::new();
        let Ok(entries) = fs::read_dir(&self.target) else {
            return Ok(carried);
        };
        for entry in entries.flatten() {
            let name = entry.file_name();
            let is_dir = entry.file_type().is_ok_and(|t| t.is_dir());
            let into = self.dir.join(&name);
            if is_dir && fs::symlink_metadata(&into).is_err() {
                if let Err(e) = fs::rename(entry.path(), &into) {
                    for name in &carried {
                        fs::rename(self.dir.join(name), self.target.join(name)).ok();
                    }
                    return Err(anyhow!(
                        "cannot keep {} in the new {}: {e}",
                        entry.path().display(),
                        self.target.display()
                    ));
                }
                carried.push(name);
            }
        }
        Ok(carried)
    }
}

impl Drop for Staging {
    fn drop(&mut self) {
        if !self.committed {
            remove_any(&self.dir);
            deregister(&self.dir);
        }
    }
}

enum Swapped {
    /// The target did not exist: the staging folder is now the target.
    Placed,
    /// The target and the staging folder changed places.
    Exchanged,
}

/// Puts `new` at `target` in one step: a rename where nothing is at `target`, else an
/// exchange of the two (the old folder then sits at `new`).
#[cfg(any(target_os = "linux", target_os = "android"))]
fn swap(new: &Path, target: &Path) -> io::Result<Swapped> {
    use rustix::fs::{renameat_with, RenameFlags, CWD};
    use rustix::io::Errno;
    match renameat_with(CWD, new, CWD, target, RenameFlags::NOREPLACE) {
        Ok(()) => return Ok(Swapped::Placed),
        Err(Errno::EXIST) => {}
        // A file system without renameat2 (some network and FUSE file systems).
        Err(Errno::INVAL) | Err(Errno::NOSYS) => return swap_by_renames(new, target),
        Err(e) => return Err(e.into()),
    }
    match renameat_with(CWD, new, CWD, target, RenameFlags::EXCHANGE) {
        Ok(()) => Ok(Swapped::Exchanged),
        Err(Errno::NOENT) => Err(io::Error::from(io::ErrorKind::AlreadyExists)),
        Err(Errno::INVAL) | Err(Errno::NOSYS) => swap_by_renames(new, target),
        Err(e) => Err(e.into()),
    }
}

#[cfg(not(any(target_os = "linux", target_os = "android")))]
fn swap(new: &Path, target: &Path) -> io::Result<Swapped> {
    swap_by_renames(new, target)
}

/// Two renames where the exchange is not available: the old folder aside, the new one
/// in. A reader can find no folder in between, but never a mix of two.
fn swap_by_renames(new: &Path, target: &Path) -> io::Result<Swapped> {
    if fs::symlink_metadata(target).is_err() {
        fs::rename(new, target)?;
        return Ok(Swapped::Placed);
    }
    // The caller holds the registry, so no signal's clean-up runs until both renames are
    // done; nothing needs registering here.
    let mut aside: OsString = new.as_os_str().to_owned();
    aside.push(".old");
    let aside = PathBuf::from(aside);
    fs::rename(target, &aside)?;
    if let Err(e) = fs::rename(new, target) {
        fs::rename(&aside, target).ok();
        return Err(e);
    }
    fs::rename(&aside, new)?;
    Ok(Swapped::Exchanged)
}

/// A buffered output file whose write errors name the path the user knows it by.
pub struct OutFile {
    w: BufWriter<File>,
    shown: PathBuf,
}

impl OutFile {
    /// Creates `path` (which must not exist: never through a symlink), shown as `shown`.
    pub fn create(path: &Path, shown: &Path) -> Result<OutFile> {
        let file = OpenOptions::new()
            .write(true)
            .create_new(true)
            .open(path)
            .map_err(|e| anyhow!("cannot create {}: {e}", shown.display()))?;
        Ok(OutFile {
            w: BufWriter::with_capacity(1 << 16, file),
            shown: shown.to_path_buf(),
        })
    }

    /// Flushes the file, naming it on failure (a full disk shows here).
    pub fn finish(mut self) -> Result<()> {
        self.flush()?;
        Ok(())
    }

    fn annotate(&self, e: io::Error) -> io::Error {
        io::Error::new(e.kind(), format!("cannot write {}: {e}", self.shown.display()))
    }
}

impl Write for OutFile {
    fn write(&mut self, buf: &[u8]) -> io::Result<usize> {
        self.w.write(buf).map_err(|e| self.annotate(e))
    }
    fn write_all(&mut self, buf: &[u8]) -> io::Result<()> {
        self.w.write_all(buf).map_err(|e| self.annotate(e))
    }
    fn flush(&mut self) -> io::Result<()> {
        self.w.flush().map_err(|e| self.annotate(e))
    }
}

/// Checks that a single output file (`road --out`) may be written: nothing there yet, or
/// a regular file. Never a symlink, a device or a folder.
pub fn check_output_file(path: &Path, flag: &str) -> Result<()> {
    match fs::symlink_metadata(path) {
        Err(e) if e.kind() == io::ErrorKind::NotFound => Ok(()),
        Err(e) => Err(input_error(format!(
            "{flag} {}: cannot inspect: {e}",
            path.display()
        ))),
        Ok(m) if m.file_type().is_symlink() => Err(input_error(format!(
            "{flag} {}: is a symbolic link: trackride never writes through one (give the file's real path)",
            path.display()
        ))),
        Ok(m) if m.is_file() => Ok(()),
        Ok(m) => {
            let what = if m.is_dir() {
                "a folder"
            } else {
                "a device, pipe or socket"
            };
            Err(input_error(format!(
                "{flag} {}: is {what}: only a new or a regular file is replaced",
                path.display()
            )))
        }
    }
}

/// Output files that replace their targets together at the end (each by a rename), or
/// are removed if dropped before [`FileSet::commit`].
pub struct FileSet {
    files: Vec<(PathBuf, PathBuf)>,
    committed: bool,
}

impl FileSet {
    /// An empty set.
    pub fn new() -> FileSet {
        FileSet {
            files: Vec::new(),
            committed: false,
        }
    }

    /// Creates the temporary file that becomes `target` (checked with
    /// [`check_output_file`] first; missing parent folders are created).
    pub fn create(&mut self, target: &Path, flag: &str) -> Result<OutFile> {
        check_output_file(target, flag)?;
        let parent = parent_of(target);
        create_dirs_marked(&parent)?;
        let name = file_name_of(target, "out");
        remove_stale(&parent, &name);
        let tmp = parent.join(staging_name(&name, std::process::id()));
        remove_any(&tmp);
        register(&tmp);
        self.files.push((tmp.clone(), target.to_path_buf()));
        shown_paths().push((tmp.display().to_string(), target.display().to_string()));
        OutFile::create(&tmp, target)
    }

    /// Path of the temporary file standing for `target`.
    pub fn temp_path(&self, target: &Path) -> Option<&Path> {
        self.files
            .iter()
            .find(|(_, t)| t == target)
            .map(|(tmp, _)| tmp.as_path())
    }

    /// Renames every temporary file over its target. The renames of two runs into the
    /// same files do not interleave (an exclusive `flock` on the folder), so the files
    /// end as one run's set (`road.csv` and `road.svg` of the same road).
    pub fn commit(mut self) -> Result<()> {
        let folder = self.files.first().map(|(_, t)| parent_of(t));
        let _folder_lock = match &folder {
            Some(dir) => {
                let f = File::open(dir).map_err(|e| anyhow!("cannot open {}: {e}", dir.display()))?;
                rustix::fs::flock(f.as_fd(), rustix::fs::FlockOperation::LockExclusive)
                    .map_err(|e| anyhow!("cannot lock {}: {e}", dir.display()))?;
                Some(f)
            }
            None => None,
        };
        let _guard = registry();
        for (tmp, target) in &self.files {
            check_output_file(target, "--out")?;
            fs::rename(tmp, target).map_err(|e| anyhow!("cannot write {}: {e}", target.display()))?;
        }
        self.committed = true;
        drop(_guard);
        for (tmp, _) in &self.files {
            deregister(tmp);
        }
        Ok(())
    }
}

impl Drop for FileSet {
    fn drop(&mut self) {
        if !self.committed {
            for (tmp, _) in &self.files {
                remove_any(tmp);
                deregister(tmp);
            }
        }
    }
}

/// Replaces one file inside a folder this run holds (a sweep's summary and plots) with
/// a temporary file and a rename, so that a reader never sees half of it.
pub fn replace_file(dir: &Path, file: &str, contents: &[u8]) -> Result<()> {
    let target = dir.join(file);
    check_output_file(&target, "--out")?;
    remove_stale(dir, file);
    let tmp = dir.join(staging_name(file, std::process::id()));
    remove_any(&tmp);
    register(&tmp);
    let result = (|| {
        let mut f = OutFile::create(&tmp, &target)?;
        f.write_all(contents)?;
        f.finish()?;
        fs::rename(&tmp, &target).map_err(|e| anyhow!("cannot write {}: {e}", target.display()))
    })();
    if result.is_err() {
        remove_any(&tmp);
    }
    deregister(&tmp);
    result
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_two_rename_fallback_swaps_whole_folders() {
        let dir = std::env::temp_dir().join(format!("trackride-swap-{}", std::process::id()));
        let (new, target) = (dir.join("new"), dir.join("target"));
        fs::create_dir_all(&new).unwrap();
        fs::write(new.join("a"), "new").unwrap();
        assert!(matches!(swap_by_renames(&new, &target), Ok(Swapped::Placed)));
        fs::create_dir_all(&new).unwrap();
        fs::write(new.join("b"), "newer").unwrap();
        assert!(matches!(swap_by_renames(&new, &target), Ok(Swapped::Exchanged)));
        assert!(target.join("b").exists() && !target.join("a").exists());
        assert!(new.join("a").exists(), "the old folder waits at the staging path");
        fs::remove_dir_all(&dir).unwrap();
    }
}
