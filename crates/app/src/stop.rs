//! The emergency stop of the process: who may press it, and since when it counts.
//!
//! Three things press it, and each counts from the moment the command starts, not from the
//! moment its first motion does (checks, bring-up and log creation come first):
//! - Ctrl-C (SIGINT), SIGTERM (a service manager stopping `nurse-ctl`) and SIGHUP (a closed
//!   terminal): [`install`] catches them before anything else runs;
//! - the data folder's emergency-stop file, which `nurse-ctl estop` rewrites from any terminal:
//!   [`EstopFile::snapshot`] notes what the file was at the start, and [`EstopFile::watch`]
//!   presses the stop as soon as anything about it changes (rewritten, removed, replaced by a
//!   folder or a link): a change that cannot be a press is still a reason to stop.
//!
//! [`press_file`] presses it from any process (`nurse-ctl estop`, the interface's stop button),
//! and [`signal_run_holder`] is the fallback when the file cannot be written.
//!
//! The run loop polls [`EmergencyStop::pressed`] every cycle; once pressed, a run's stop stays
//! pressed, and a stop signal stays caught for the rest of the process.
//!
//! A process limit on file size (`ulimit -f`) would kill the process with SIGXFSZ at the write
//! that crosses it, leaving the motors holding; [`install`] catches that signal too, so the
//! write fails with an error instead and the run stops as for any other failed write.

use std::io::Read as _;
use std::os::unix::fs::{MetadataExt as _, OpenOptionsExt as _};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex};
use std::time::Duration;

use crate::failure::Refusal;

/// Set by the stop signals; never cleared: a signal means the process is to wind down.
static SIGNALLED: AtomicBool = AtomicBool::new(false);

/// The emergency stop of one run: pressed by its own watcher of the emergency-stop file, and
/// by any stop signal the process has caught since it started.
#[derive(Debug, Clone, Default)]
pub struct EmergencyStop(Arc<AtomicBool>);

impl EmergencyStop {
    /// A stop not yet pressed (unless the process has caught a stop signal).
    #[must_use]
    pub fn new() -> Self {
        Self::default()
    }

    /// Presses it.
    pub fn press(&self) {
        self.0.store(true, Ordering::SeqCst);
    }

    /// Whether it has been pressed, or the process caught a stop signal.
    #[must_use]
    pub fn pressed(&self) -> bool {
        self.0.load(Ordering::SeqCst) || signalled()
    }
}

/// Whether the process has caught one of [`STOP_SIGNALS`].
#[must_use]
pub fn signalled() -> bool {
    SIGNALLED.load(Ordering::SeqCst)
}

/// The flag the stop signals set, for loops that poll an [`AtomicBool`] (`sim serve`).
#[must_use]
pub fn signal_flag() -> &'static AtomicBool {
    &SIGNALLED
}

/// The signals that press the emergency stop.
pub const STOP_SIGNALS: [std::ffi::c_int; 3] = [
    signal_hook::consts::SIGINT,
    signal_hook::consts::SIGTERM,
    signal_hook::consts::SIGHUP,
];

/// Catches [`STOP_SIGNALS`] (they press every run's [`EmergencyStop`]) and SIGXFSZ (so that
/// a write beyond the file-size limit fails instead of killing the process). Call it first
/// thing in `main`.
///
/// # Errors
/// A handler that cannot be installed: the process must not run without them.
pub fn install() -> std::io::Result<()> {
    for signal in STOP_SIGNALS {
        signal_hook::flag::register(signal, &SIGNALLED)?;
    }
    // The flag is never read: with a handler installed the write that crosses the limit
    // returns EFBIG, which the code that writes handles.
    static FILE_TOO_LARGE: AtomicBool = AtomicBool::new(false);
    signal_hook::flag::register(signal_hook::consts::SIGXFSZ, &FILE_TOO_LARGE)?;
    Ok(())
}

/// The emergency-stop file's name in the data folder.
pub const ESTOP_FILE: &str = "ESTOP";

/// How often the file is looked at: a few times per control cycle.
const POLL: Duration = Duration::from_millis(10);

/// The longest emergency-stop file read: `nurse-ctl estop` writes one line.
const MAX_CONTENT_BYTES: u64 = 256;

/// Everything about the file that a press, or anything else done to it, changes.
#[derive(Debug, Clone, PartialEq, Eq)]
enum Seen {
    /// Nothing at the path.
    Absent,
    /// Something there: its kind, identity, times and the start of its content.
    Present {
        kind: &'static str,
        inode: u64,
        len: u64,
        modified_ns: i128,
        changed_ns: i128,
        content: Vec<u8>,
    },
    /// It could not be looked at (the folder vanished or lost its permissions).
    Unreadable(String),
}

fn kind_of(file_type: std::fs::FileType) -> &'static str {
    if file_type.is_file() {
        "file"
    } else if file_type.is_dir() {
        "folder"
    } else if file_type.is_symlink() {
        "symbolic link"
    } else {
        "special file"
    }
}

fn look(path: &Path) -> Seen {
    let meta = match std::fs::symlink_metadata(path) {
        Ok(m) => m,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Seen::Absent,
        Err(e) => return Seen::Unreadable(e.to_string()),
    };
    let kind = kind_of(meta.file_type());
    let mut content = Vec::new();
    // Never through a link, never blocking: a link to a FIFO swapped in after the look must
    // not hang the watcher.
    let flags = (nix::fcntl::OFlag::O_NOFOLLOW | nix::fcntl::OFlag::O_NONBLOCK).bits();
    if meta.file_type().is_file()
        && let Ok(file) = std::fs::OpenOptions::new()
            .read(true)
            .custom_flags(flags)
            .open(path)
        && file
            .metadata()
            .is_ok_and(|m| m.is_file() && m.ino() == meta.ino())
    {
        let _ = file.take(MAX_CONTENT_BYTES).read_to_end(&mut content);
    }
    Seen::Present {
        kind,
        inode: meta.ino(),
        len: meta.len(),
        modified_ns: i128::from(meta.mtime()) * 1_000_000_000 + i128::from(meta.mtime_nsec()),
        changed_ns: i128::from(meta.ctime()) * 1_000_000_000 + i128::from(meta.ctime_nsec()),
        content,
    }
}

/// The data folder's emergency-stop file as it was when the command started.
#[derive(Debug, Clone)]
pub struct EstopFile {
    path: PathBuf,
    at_start: Seen,
}

/// The snapshot [`EstopFile::note_command_start`] took for the command under way.
static AT_COMMAND_START: Mutex<Option<EstopFile>> = Mutex::new(None);

impl EstopFile {
    /// Notes the file at `path` as it is now.
    #[must_use]
    pub fn snapshot(path: PathBuf) -> Self {
        let at_start = look(&path);
        Self { path, at_start }
    }

    /// Notes the file at `path` as the command starts, for [`EstopFile::since_command_start`].
    pub fn note_command_start(path: PathBuf) {
        let snapshot = Self::snapshot(path);
        *AT_COMMAND_START
            .lock()
            .unwrap_or_else(std::sync::PoisonError::into_inner) = Some(snapshot);
    }

    /// The file at `path` as it was when the command started (a snapshot now if the command
    /// noted none for that path, as when the library is called without the command line).
    #[must_use]
    pub fn since_command_start(path: PathBuf) -> Self {
        match &*AT_COMMAND_START
            .lock()
            .unwrap_or_else(std::sync::PoisonError::into_inner)
        {
            Some(noted) if noted.path == path => noted.clone(),
            _ => Self::snapshot(path),
        }
    }

    /// Where the file is.
    #[must_use]
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// Makes sure the emergency stop can be pressed and watched for a run, before anything
    /// moves: the path must hold a plain file (it is created if there is nothing), which
    /// `nurse-ctl estop` can rewrite. If the file changed since the command started, it was
    /// pressed: `stop` is pressed, and the run stops at its first motion.
    ///
    /// # Errors
    /// A [`Refusal`]: something other than a plain file is in the way, or the file cannot be
    /// created or read.
    pub fn prepare(&mut self, stop: &EmergencyStop) -> Result<(), Refusal> {
        let refuse = |what: String| {
            Refusal::new(format!(
                "the emergency-stop file {} {what}, so `nurse-ctl estop` could not stop this run; nothing moved",
                self.path.display()
            ))
        };
        let now = look(&self.path);
        match &now {
            Seen::Present { kind: "file", .. } => {}
            Seen::Present { kind, .. } => {
                return Err(refuse(format!(
                    "is a {kind}: remove it (the run creates the file itself)"
                )));
            }
            Seen::Unreadable(e) => return Err(refuse(format!("cannot be looked at ({e})"))),
            Seen::Absent => {
                // A file there at the start and gone now was changed: that is a press too.
                let removed = self.at_start != Seen::Absent;
                match nurse_store::folder::create_private(&self.path) {
                    Ok(created) => {
                        // Created by this run: from now on any change is a press. If an
                        // `estop` replaced it before it could be looked at, that is one.
                        let ours = created.metadata().map(|m| m.ino()).ok();
                        let seen = look(&self.path);
                        let still_ours = matches!(
                            &seen,
                            Seen::Present { kind: "file", inode, len: 0, .. } if Some(*inode) == ours
                        );
                        if removed || !still_ours {
                            stop.press();
                        }
                        self.at_start = seen;
                        return Ok(());
                    }
                    // Someone (an `estop`) made it between the look and the creation.
                    Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists => {}
                    Err(e) => return Err(refuse(format!("cannot be created ({e})"))),
                }
            }
        }
        if look(&self.path) != self.at_start {
            stop.press();
        }
        Ok(())
    }

    /// Watches the file from a thread of its own and presses `stop` when anything about it
    /// changes from what it was at the start. The watch ends when the returned guard drops.
    #[must_use]
    pub fn watch(&self, stop: EmergencyStop) -> Watch {
        let done = Arc::new(AtomicBool::new(false));
        let stop_watching = Arc::clone(&done);
        let path = self.path.clone();
        let baseline = self.at_start.clone();
        std::thread::spawn(move || {
            while !stop_watching.load(Ordering::Relaxed) {
                if look(&path) != baseline {
                    stop.press();
                    return;
                }
                std::thread::sleep(POLL);
            }
        });
        Watch { done }
    }
}

/// Ends the watch of [`EstopFile::watch`] when dropped.
#[derive(Debug)]
pub struct Watch {
    done: Arc<AtomicBool>,
}

impl Drop for Watch {
    fn drop(&mut self) {
        self.done.store(true, Ordering::Relaxed);
    }
}

/// Writes the press into `dir/ESTOP`, replacing whatever is there (a folder is moved aside);
/// returns where a folder in the way went. `estop` and the interface's stop button press this.
///
/// # Errors
/// The file cannot be written.
pub fn press_file(dir: &Path) -> std::io::Result<Option<String>> {
    use std::io::Write as _;
    nurse_store::folder::create_private_folder(dir)?;
    let path = dir.join(ESTOP_FILE);
    let stamp = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0, |d| d.as_nanos());
    let fresh = dir.join(format!(".{ESTOP_FILE}.{}.{stamp}", std::process::id()));
    let mut file = nurse_store::folder::create_private(&fresh)?;
    let written = writeln!(file, "{stamp}").and_then(|()| file.sync_all());
    if let Err(e) = written {
        let _ = std::fs::remove_file(&fresh);
        return Err(e);
    }
    let mut moved_aside = None;
    if std::fs::symlink_metadata(&path).is_ok_and(|m| m.is_dir()) {
        let aside = dir.join(format!("{ESTOP_FILE}.moved-aside-{stamp}"));
        std::fs::rename(&path, &aside)?;
        moved_aside = Some(aside.display().to_string());
    }
    let renamed = std::fs::rename(&fresh, &path);
    if let Err(e) = renamed {
        let _ = std::fs::remove_file(&fresh);
        return Err(e);
    }
    Ok(moved_aside)
}

/// What [`signal_run_holder`] did.
#[derive(Debug)]
pub enum HolderSignal {
    /// The run holding the lock (this pid) was sent SIGTERM, which it takes as an emergency
    /// stop.
    Sent(u32),
    /// It could not be signalled.
    Failed(u32, nix::Error),
    /// This process holds the lock itself (the interface's own run): it was not signalled.
    Ours,
    /// No run holds the data folder's run lock.
    NoRun,
}

impl std::fmt::Display for HolderSignal {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Self::Sent(pid) => write!(
                f,
                "the run under way (pid {pid}) was sent SIGTERM and stops"
            ),
            Self::Failed(pid, e) => write!(
                f,
                "the run under way (pid {pid}) could not be signalled either ({e}): stop it with Ctrl-C or the hardware emergency stop"
            ),
            Self::Ours | Self::NoRun => {
                f.write_str("no other run is under way on this data folder")
            }
        }
    }
}

/// The fallback when the emergency-stop file cannot be written (a full disk, no inodes left):
/// the process holding the data folder's run lock is sent SIGTERM. `estop` and the
/// interface's stop both fall back to it.
#[must_use]
pub fn signal_run_holder(dir: &Path) -> HolderSignal {
    let Some(pid) = crate::lock::run_under_way(dir) else {
        return HolderSignal::NoRun;
    };
    if pid == std::process::id() {
        return HolderSignal::Ours;
    }
    let sent = nix::sys::signal::kill(
        nix::unistd::Pid::from_raw(i32::try_from(pid).unwrap_or(0)),
        nix::sys::signal::Signal::SIGTERM,
    );
    match sent {
        Ok(()) => HolderSignal::Sent(pid),
        Err(e) => HolderSignal::Failed(pid, e),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn scratch(name: &str) -> PathBuf {
        let dir = std::env::temp_dir().join(format!("nurse-stop-{name}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap();
        dir
    }

    #[test]
    fn a_press_replaces_the_file_and_moves_a_folder_in_its_way_aside() {
        let dir = scratch("press");
        let path = dir.join(ESTOP_FILE);
        assert_eq!(press_file(&dir).unwrap(), None);
        let first = std::fs::read_to_string(&path).unwrap();
        assert!(first.trim().parse::<u128>().is_ok(), "{first:?}");
        std::fs::remove_file(&path).unwrap();
        std::fs::create_dir(&path).unwrap();
        let aside = press_file(&dir)
            .unwrap()
            .expect("the folder was moved aside");
        assert!(Path::new(&aside).is_dir(), "{aside}");
        assert!(path.is_file());
        let left: Vec<_> = std::fs::read_dir(&dir)
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .filter(|name| name.starts_with('.'))
            .collect();
        assert!(
            left.is_empty(),
            "no temporary file is left behind: {left:?}"
        );
        std::fs::remove_dir_all(dir).unwrap();
    }

    #[test]
    fn a_press_before_the_run_prepares_counts_and_an_old_one_does_not() {
        let dir = scratch("early");
        let path = dir.join(ESTOP_FILE);
        std::fs::write(&path, "old press\n").unwrap();
        let stop = EmergencyStop::new();
        let mut untouched = EstopFile::snapshot(path.clone());
        untouched.prepare(&stop).unwrap();
        assert!(!stop.pressed(), "a press from before the command started");

        let mut file = EstopFile::snapshot(path.clone());
        std::fs::write(&path, "pressed during the checks\n").unwrap();
        file.prepare(&stop).unwrap();
        assert!(stop.pressed());
        std::fs::remove_dir_all(dir).unwrap();
    }

    #[test]
    fn a_missing_file_is_created_and_then_watched() {
        let dir = scratch("created");
        let path = dir.join(ESTOP_FILE);
        let stop = EmergencyStop::new();
        let mut file = EstopFile::snapshot(path.clone());
        file.prepare(&stop).unwrap();
        assert!(path.is_file() && !stop.pressed());
        let _watch = file.watch(stop.clone());
        std::thread::sleep(3 * POLL);
        assert!(!stop.pressed(), "its own creation is no press");
        std::fs::remove_file(&path).unwrap();
        std::fs::create_dir(&path).unwrap();
        std::thread::sleep(5 * POLL);
        assert!(stop.pressed(), "a folder put in its place stops the run");
        std::fs::remove_dir_all(dir).unwrap();
    }

    #[test]
    fn a_folder_or_a_link_in_the_way_is_refused() {
        let dir = scratch("in-the-way");
        let path = dir.join(ESTOP_FILE);
        let stop = EmergencyStop::new();
        std::fs::create_dir(&path).unwrap();
        let err = EstopFile::snapshot(path.clone())
            .prepare(&stop)
            .unwrap_err();
        assert!(err.message.contains("is a folder"), "{}", err.message);
        std::fs::remove_dir(&path).unwrap();
        std::os::unix::fs::symlink("/dev/null", &path).unwrap();
        let err = EstopFile::snapshot(path.clone())
            .prepare(&stop)
            .unwrap_err();
        assert!(err.message.contains("symbolic link"), "{}", err.message);
        std::fs::remove_dir_all(dir).unwrap();
    }
}
