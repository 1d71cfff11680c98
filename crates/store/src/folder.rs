//! The data folder kept private: it holds health data, so it is the owner's alone (0700), and
//! so are the database, its `-wal` and `-shm`, the run logs and the backup journal (0600),
//! whatever the umask of the process that made them.
//!
//! New files are made with those modes ([`create_private`], and SQLite gives its `-wal`
//! and `-shm` the mode of the database file). A folder or files left wider by an earlier
//! nurse-ctl or by hand are tightened, and the caller says so in one line. A folder owned by
//! another account is refused: its owner could read everything written into it.

use std::fs::{File, OpenOptions};
use std::os::unix::fs::{
    DirBuilderExt as _, MetadataExt as _, OpenOptionsExt as _, PermissionsExt as _,
};
use std::path::{Path, PathBuf};

use thiserror::Error;

use super::check::sidecar;

/// Mode of the data folder and the folders in it.
pub const FOLDER_MODE: u32 = 0o700;
/// Mode of every file in the data folder.
pub const FILE_MODE: u32 = 0o600;
/// Permission bits that let other accounts in.
const OTHERS: u32 = 0o077;

/// The folder of run logs inside the data folder.
pub const LOGS_FOLDER: &str = "logs";

/// Why the file a session row names is not read as its log ([`session_log`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Error)]
pub enum NotASessionLog {
    /// Nothing is there (or the data folder itself is not).
    #[error("is no longer there")]
    Missing,
    /// It resolves to a place outside the data folder.
    #[error("is not inside the data folder")]
    Outside,
    /// Its name does not end in `.mcap`.
    #[error("is not an .mcap file")]
    NotMcapName,
    /// A folder, a device, a FIFO...
    #[error("is not a regular file")]
    NotRegular,
    /// It does not start with MCAP's magic.
    #[error("is not an MCAP file")]
    NotMcap,
}

/// The log a session row names, if it may be read as that session's log: a regular MCAP file
/// (its name ends in `.mcap` and it starts with MCAP's magic) inside the data folder `folder`,
/// symbolic links followed. A row (from a restored backup, or edited by hand) could name any
/// file the user can read; the interface serves, and `patient export` copies, only these.
/// Returns the resolved path.
///
/// # Errors
/// Why it is not a session's log.
pub fn session_log(folder: &Path, log: &Path) -> Result<PathBuf, NotASessionLog> {
    use std::io::Read as _;
    let (Ok(folder), Ok(real)) = (folder.canonicalize(), log.canonicalize()) else {
        return Err(NotASessionLog::Missing);
    };
    if !real.starts_with(&folder) {
        return Err(NotASessionLog::Outside);
    }
    if real.extension().is_none_or(|e| e != "mcap") {
        return Err(NotASessionLog::NotMcapName);
    }
    // Not opened before it is known to be a regular file: opening a FIFO would block.
    if !std::fs::metadata(&real).is_ok_and(|m| m.is_file()) {
        return Err(NotASessionLog::NotRegular);
    }
    let mut magic = [0; 8];
    let is_mcap = std::fs::File::open(&real)
        .and_then(|mut f| f.read_exact(&mut magic))
        .is_ok()
        && magic.as_slice() == mcap::MAGIC;
    if !is_mcap {
        return Err(NotASessionLog::NotMcap);
    }
    Ok(real)
}

/// What is wrong with a data folder.
#[derive(Debug, Error)]
pub enum FolderError {
    /// Something other than a folder is where the data folder belongs.
    #[error("{} is not a folder", .0.display())]
    NotAFolder(PathBuf),
    /// The folder cannot be created.
    #[error("cannot create the data folder {}: {source}", path.display())]
    Create {
        /// The folder.
        path: PathBuf,
        /// What the system said.
        source: std::io::Error,
    },
    /// The folder belongs to another account, which could read what is written into it.
    #[error(
        "the data folder {} belongs to another account (uid {owner}, this is uid {us}), which could read the patients' data",
        path.display()
    )]
    OwnedByAnother {
        /// The folder.
        path: PathBuf,
        /// Its owner's uid.
        owner: u32,
        /// This process's effective uid.
        us: u32,
    },
    /// Wider permissions could not be taken back.
    #[error("cannot make {} private: {source}", path.display())]
    Tighten {
        /// The folder or file.
        path: PathBuf,
        /// What the system said.
        source: std::io::Error,
    },
}

/// A folder or file whose permissions were taken back to the owner's alone.
#[derive(Debug, Clone, PartialEq, Eq, serde::Serialize)]
pub struct Tightened {
    /// The folder or file.
    pub path: PathBuf,
    /// Its permission bits before.
    pub was_mode: u32,
    /// Its permission bits now.
    pub mode: u32,
}

/// The one line telling the user what was tightened, if anything was.
#[must_use]
pub fn notice(tightened: &[Tightened]) -> Option<String> {
    let first = tightened.first()?;
    let more = match tightened.len() - 1 {
        0 => String::new(),
        1 => " and 1 more file or folder in it".to_owned(),
        n => format!(" and {n} more files or folders in it"),
    };
    Some(format!(
        "{} was open to other accounts ({:04o}): made it {:04o}{more}, as patient data must be",
        first.path.display(),
        first.was_mode,
        first.mode,
    ))
}

/// This process's effective uid: who owns what it creates.
fn our_uid() -> u32 {
    nix::unistd::geteuid().as_raw()
}

/// Creates the data folder `dir` (0700) if it is missing, refuses one owned by another
/// account, and takes back wider permissions of the folder, its `logs/` and the run logs and
/// backup journal in it (the database is tightened only once it is known to be nurse-ctl's:
/// see [`tighten_database`]).
///
/// A read-only file system is no reason to refuse here: nothing can be written there, which
/// opening the store reports with what to do.
///
/// # Errors
/// A [`FolderError`].
pub fn prepare(dir: &Path) -> Result<Vec<Tightened>, FolderError> {
    let meta = match std::fs::metadata(dir) {
        Ok(meta) => meta,
        Err(_) => {
            create_private_folder(dir).map_err(|source| FolderError::Create {
                path: dir.to_owned(),
                source,
            })?;
            std::fs::metadata(dir).map_err(|source| FolderError::Create {
                path: dir.to_owned(),
                source,
            })?
        }
    };
    if !meta.is_dir() {
        return Err(FolderError::NotAFolder(dir.to_owned()));
    }
    let us = our_uid();
    if meta.uid() != us {
        return Err(FolderError::OwnedByAnother {
            path: dir.to_owned(),
            owner: meta.uid(),
            us,
        });
    }
    let mut tightened = Vec::new();
    tighten(dir, FOLDER_MODE, &mut tightened)?;
    let logs = dir.join(LOGS_FOLDER);
    if std::fs::symlink_metadata(&logs).is_ok_and(|m| m.is_dir()) {
        tighten(&logs, FOLDER_MODE, &mut tightened)?;
        if let Ok(entries) = std::fs::read_dir(&logs) {
            for entry in entries.flatten() {
                if entry.file_type().is_ok_and(|t| t.is_file()) {
                    tighten(&entry.path(), FILE_MODE, &mut tightened)?;
                }
            }
        }
    }
    let journal = dir.join(super::backup::JOURNAL_FILE);
    if std::fs::symlink_metadata(&journal).is_ok_and(|m| m.is_file()) {
        tighten(&journal, FILE_MODE, &mut tightened)?;
    }
    Ok(tightened)
}

/// Takes back wider permissions of the database at `path`, its `-wal` and its `-shm`: for a
/// file an earlier nurse-ctl made under a permissive umask. SQLite makes the `-wal` and `-shm`
/// with the database's own mode.
///
/// # Errors
/// A [`FolderError::Tighten`].
pub fn tighten_database(path: &Path) -> Result<Vec<Tightened>, FolderError> {
    let mut tightened = Vec::new();
    for file in [
        path.to_owned(),
        sidecar(path, "-wal"),
        sidecar(path, "-shm"),
    ] {
        if std::fs::symlink_metadata(&file).is_ok_and(|m| m.is_file()) {
            tighten(&file, FILE_MODE, &mut tightened)?;
        }
    }
    Ok(tightened)
}

/// Creates `dir` with mode 0700 (whatever the umask), and the folders above it as the umask
/// has them. A folder that is there already is left as it is.
///
/// # Errors
/// The folder cannot be created.
pub fn create_private_folder(dir: &Path) -> std::io::Result<()> {
    if let Some(parent) = dir.parent().filter(|p| !p.as_os_str().is_empty()) {
        std::fs::create_dir_all(parent)?;
    }
    match std::fs::DirBuilder::new().mode(FOLDER_MODE).create(dir) {
        // The umask may have taken the owner's own bits.
        Ok(()) => set_mode(dir, FOLDER_MODE),
        Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists && dir.is_dir() => Ok(()),
        Err(e) => Err(e),
    }
}

/// One mebibyte, for writing bounds (the files a user names, the logs a sync sends).
pub const MIB: u64 = 1024 * 1024;

/// The most a session's log may be at the clinic (its `session_logs` check), MiB: the
/// configuration's `[clinic] log_limit_mib` is held to it, and a sync sends no larger log. Here,
/// below both the configuration and the clinic, so that neither depends on the other for it.
pub const MAX_LOG_LIMIT_MIB: u32 = 64;
/// The log size limit when the configuration sets none, MiB.
pub const DEFAULT_LOG_LIMIT_MIB: u32 = 16;

/// Creates `path`, which must not exist (not even as a link), readable and writable by its
/// owner only: every file nurse-ctl writes of a run is health data or sits beside it.
///
/// # Errors
/// The file exists, or cannot be created.
pub fn create_private(path: &Path) -> std::io::Result<File> {
    OpenOptions::new()
        .write(true)
        .create_new(true)
        .mode(0o600)
        .open(path)
}

/// Replaces (or creates) the file `name` in the folder `dir` with `bytes`, so that a crash or
/// a power cut at any moment leaves either the old file or the new one whole, never a torn
/// one: a new private file (0600) beside it written and synced, renamed over the old one, and
/// the folder synced so that the rename itself reaches the disk. `dir` is created (0700) if it
/// is missing.
///
/// # Errors
/// The file cannot be written or renamed into place (the temporary file is then removed).
pub fn replace_file_durably(dir: &Path, name: &str, bytes: &[u8]) -> std::io::Result<()> {
    use std::io::Write as _;
    create_private_folder(dir)?;
    let stamp = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0, |d| d.as_nanos());
    let temp = dir.join(format!(".{name}.{}.{stamp}", std::process::id()));
    let written = create_private(&temp).and_then(|mut file| {
        file.write_all(bytes)?;
        file.sync_all()
    });
    let renamed = written.and_then(|()| std::fs::rename(&temp, dir.join(name)));
    if let Err(e) = renamed {
        let _ = std::fs::remove_file(&temp);
        return Err(e);
    }
    std::fs::File::open(dir)?.sync_all()
}

fn set_mode(path: &Path, mode: u32) -> std::io::Result<()> {
    std::fs::set_permissions(path, std::fs::Permissions::from_mode(mode))
}

/// Sets `path` to `mode` if it lets other accounts in, noting it in `tightened`.
fn tighten(path: &Path, mode: u32, tightened: &mut Vec<Tightened>) -> Result<(), FolderError> {
    let Ok(meta) = std::fs::metadata(path) else {
        return Ok(());
    };
    let was_mode = meta.permissions().mode() & 0o7777;
    if was_mode & OTHERS == 0 {
        return Ok(());
    }
    match set_mode(path, mode) {
        Ok(()) => {
            tightened.push(Tightened {
                path: path.to_owned(),
                was_mode,
                mode,
            });
            Ok(())
        }
        // Nothing can be written there: opening the store says so, with what to do.
        Err(e) if e.kind() == std::io::ErrorKind::ReadOnlyFilesystem => Ok(()),
        Err(source) => Err(FolderError::Tighten {
            path: path.to_owned(),
            source,
        }),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn mode(path: &Path) -> u32 {
        std::fs::metadata(path).unwrap().permissions().mode() & 0o7777
    }

    #[test]
    fn a_wide_folder_and_its_logs_are_tightened_and_named_once() {
        let dir = std::env::temp_dir().join(format!("nurse-folder-unit-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(dir.join("logs")).unwrap();
        set_mode(&dir, 0o755).unwrap();
        std::fs::write(dir.join("logs/a.mcap"), b"x").unwrap();
        set_mode(&dir.join("logs/a.mcap"), 0o644).unwrap();
        std::fs::write(dir.join("logs/b.mcap"), b"x").unwrap();
        set_mode(&dir.join("logs/b.mcap"), 0o600).unwrap();
        let tightened = prepare(&dir).unwrap();
        assert_eq!(mode(&dir), 0o700);
        assert_eq!(mode(&dir.join("logs/a.mcap")), 0o600);
        let line = notice(&tightened).unwrap();
        assert!(line.contains("(0755): made it 0700"), "{line}");
        assert_eq!(tightened.len(), 3, "{tightened:?}"); // folder, logs/, a.mcap
        assert!(prepare(&dir).unwrap().is_empty());
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
