//! One device, one run: the locks a run holds while it is under way.
//!
//! Two runs at once on one data folder would interleave their sessions and logs; two runs on
//! one serial port would each reinitialise the boards under the other's motion. A run therefore
//! takes an exclusive lock on the data folder's [`RUN_LOCK_FILE`], and the serial port is
//! opened exclusively (see [`refuse_port_in_use`]). A second run is refused before anything
//! moves, naming which lock is held and by which process. The locks go with the process: a
//! killed run leaves none behind.

use std::fs::{File, OpenOptions, TryLockError};
use std::io::{Read as _, Seek as _, Write as _};
use std::os::unix::fs::OpenOptionsExt as _;
use std::path::{Path, PathBuf};

use crate::failure::Refusal;

/// The lock file's name in the data folder. It holds the process id of the run under way.
pub const RUN_LOCK_FILE: &str = "run.lock";

/// The file that keeps room on the data folder's disk for the end of a run.
pub const RESERVE_FILE: &str = "run.reserve";

/// Room kept for the end of a run, bytes: a log that fills the disk must not leave the
/// session row unwritten (`running` for ever), so a run holds this much in [`RESERVE_FILE`]
/// and gives it back when it ends, before the session's end is stored. A session row's update
/// takes a few pages of the database's write-ahead log.
pub const RESERVE_BYTES: usize = 256 * 1024;

/// The locks of one run, and the room it keeps; released when dropped (or when the process
/// ends: a killed run leaves its reserve file behind, which the next run takes over).
#[derive(Debug)]
pub struct RunLock {
    _data_folder: File,
    reserve: Option<PathBuf>,
}

impl Drop for RunLock {
    fn drop(&mut self) {
        if let Some(path) = self.reserve.take() {
            let _ = std::fs::remove_file(path);
        }
    }
}

/// The process id written in a held lock file, if it can be read.
fn holder(file: &mut File) -> Option<u32> {
    let mut text = String::new();
    file.seek(std::io::SeekFrom::Start(0)).ok()?;
    file.take(64).read_to_string(&mut text).ok()?;
    text.split_whitespace().next()?.parse().ok()
}

impl RunLock {
    /// Takes the data folder's lock and keeps [`RESERVE_BYTES`] of room on its disk.
    ///
    /// # Errors
    /// A [`Refusal`] naming what is held and by whom, or why the lock cannot be taken.
    pub fn acquire(data_folder: &Path) -> Result<Self, Refusal> {
        std::fs::create_dir_all(data_folder).map_err(|e| {
            Refusal::new(format!(
                "cannot create the data folder {}: {e}; choose another with --data-dir",
                data_folder.display()
            ))
        })?;
        let folder_lock = Self::folder(data_folder)?;
        let reserve = data_folder.join(RESERVE_FILE);
        // A reserve left by a killed run is taken over; nothing is written through a link.
        if std::fs::symlink_metadata(&reserve).is_ok_and(|m| !m.is_dir()) {
            let _ = std::fs::remove_file(&reserve);
        }
        nurse_store::folder::create_private(&reserve)
            .and_then(|mut f| {
                f.write_all(&vec![0u8; RESERVE_BYTES])?;
                f.sync_all()
            })
            .map_err(|e| {
                let _ = std::fs::remove_file(&reserve);
                Refusal::new(format!(
                    "cannot keep {} KiB free for the end of the run in {}: {e}; free some space or choose another data folder with --data-dir",
                    RESERVE_BYTES / 1024,
                    data_folder.display()
                ))
            })?;
        Ok(Self {
            _data_folder: folder_lock,
            reserve: Some(reserve),
        })
    }

    fn folder(dir: &Path) -> Result<File, Refusal> {
        let path: PathBuf = dir.join(RUN_LOCK_FILE);
        // Never through a link: the pid written below would truncate what it points to.
        let mut file = OpenOptions::new()
            .read(true)
            .write(true)
            .create(true)
            .truncate(false)
            .mode(0o600)
            .custom_flags(nix::fcntl::OFlag::O_NOFOLLOW.bits())
            .open(&path)
            .map_err(|e| {
                Refusal::new(format!(
                    "cannot take the run lock {}: {e}; choose another data folder with --data-dir",
                    path.display()
                ))
            })?;
        if !file.metadata().is_ok_and(|m| m.is_file()) {
            return Err(Refusal::new(format!(
                "the run lock {} is not a plain file: remove it (a run creates its own)",
                path.display()
            )));
        }
        match file.try_lock() {
            Ok(()) => {}
            Err(TryLockError::WouldBlock) => {
                let who = holder(&mut file).map_or_else(String::new, |pid| format!(" (pid {pid})"));
                return Err(Refusal::new(format!(
                    "another run{who} is under way on the data folder {}: one device, one run; wait for it to end or stop it with `nurse-ctl estop`",
                    dir.display()
                )));
            }
            Err(TryLockError::Error(e)) => {
                return Err(Refusal::new(format!(
                    "cannot take the run lock {}: {e}",
                    path.display()
                )));
            }
        }
        // Ours now: say who holds it, for the refusal of the next run and for `estop`.
        let _ = file.set_len(0);
        let _ = file.seek(std::io::SeekFrom::Start(0));
        let _ = writeln!(file, "{}", std::process::id());
        Ok(file)
    }
}

/// Refuses a serial port that another program holds (the serial port library takes an
/// exclusive `flock` on the port it opens, which holds against root too, unlike the terminal's
/// exclusive mode): the port is tried and let go at once, so that the refusal can say what is
/// wrong before the port is opened for good.
///
/// # Errors
/// The [`Refusal`]; a port that cannot be opened at all is left to the opening to report.
pub fn refuse_port_in_use(port: &str) -> Result<(), Refusal> {
    // O_NOCTTY: opening a terminal must not make it this process's controlling terminal.
    let no_ctty = nix::fcntl::OFlag::O_NOCTTY.bits();
    let Ok(file) = OpenOptions::new()
        .read(true)
        .custom_flags(no_ctty)
        .open(port)
    else {
        return Ok(());
    };
    match file.try_lock() {
        Err(TryLockError::WouldBlock) => Err(Refusal::new(format!(
            "the serial port {port} is in use by another program (another nurse-ctl?): one device, one run; wait for it to end or stop it with `nurse-ctl estop`"
        ))),
        _ => Ok(()),
    }
}

/// The process id of the run holding the data folder's lock, if one does.
#[must_use]
pub fn run_under_way(data_folder: &Path) -> Option<u32> {
    let mut file = File::open(data_folder.join(RUN_LOCK_FILE)).ok()?;
    match file.try_lock_shared() {
        Ok(()) => None,
        Err(TryLockError::WouldBlock) => holder(&mut file),
        Err(TryLockError::Error(_)) => None,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_second_run_on_the_same_folder_is_refused_and_names_the_first() {
        let dir = std::env::temp_dir().join(format!("nurse-lock-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap();
        let first = RunLock::acquire(&dir).unwrap();
        assert_eq!(run_under_way(&dir), Some(std::process::id()));
        let second = RunLock::acquire(&dir).unwrap_err();
        assert!(
            second
                .message
                .contains(&format!("(pid {})", std::process::id())),
            "{}",
            second.message
        );
        drop(first);
        assert_eq!(run_under_way(&dir), None);
        RunLock::acquire(&dir).expect("free again");
        std::fs::remove_dir_all(dir).unwrap();
    }
}
