//! Backups of the store and restoring one.
//!
//! A backup is a copy made with SQLite's online backup API in one step, which reads the
//! database in one read transaction: a run writing its session meanwhile (WAL mode lets it)
//! is in the copy either whole or not at all. The copy is written aside, switched to a plain
//! rollback journal (one self-contained file), checked, synced, and only then given its name,
//! which must be new. Each backup is noted in the data folder's journal ([`JOURNAL_FILE`]), so
//! that a damaged store can name the newest backup it could be restored from.
//!
//! Restoring checks the file first (a nurse-ctl database of this schema or an older one,
//! intact), copies it aside into the data folder, and puts it in place with one `rename`: a
//! process killed at any moment leaves either the old store or the restored one, each whole.
//! The store it replaces is kept beside it, under a name that says when.

use std::io::Write as _;
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use rusqlite::backup::{Backup, StepResult};
use rusqlite::{Connection, OpenFlags};
use serde::Serialize;

use super::check::{self, BUSY_TIMEOUT, Found, sidecar};
use super::{Store, StoreError};

/// The data folder's list of backups taken: one line per backup, its time (UTC) and its file.
pub const JOURNAL_FILE: &str = "backups.tsv";

/// What the name of a store replaced by a `restore` has after the database's: then the time
/// (seconds since 1970).
pub const REPLACED_SUFFIX: &str = ".before-restore-";

/// A backup that was written.
#[derive(Debug, Clone, Serialize)]
pub struct BackupCopy {
    /// The new file.
    pub file: PathBuf,
    /// When it was taken (UTC, RFC 3339).
    pub taken_at: String,
    /// Its schema version.
    pub schema_version: i64,
    /// Patients in it.
    pub patients: usize,
    /// Sessions in it (finished or not when the copy was taken).
    pub sessions: usize,
    /// Its size, bytes.
    pub bytes: u64,
    /// Whether the file is the owner's alone (0600). False where its file system keeps no
    /// permissions (a FAT or exFAT stick): anyone who can read the medium can read the copy.
    pub owner_only: bool,
}

/// A backup the journal names.
#[derive(Debug, Clone, PartialEq, Eq, Serialize)]
pub struct KnownBackup {
    /// When it was taken (UTC, RFC 3339).
    pub taken_at: String,
    /// Its file.
    pub file: PathBuf,
}

/// What a restore did.
#[derive(Debug, Clone, Serialize)]
pub struct Restored {
    /// The backup restored.
    pub from: PathBuf,
    /// Its schema version (an older one is brought up to date when the store is next opened).
    pub schema_version: i64,
    /// Where the store it replaced was kept, if there was one.
    pub previous_kept_as: Option<PathBuf>,
}

/// Copies the main database of `from` into the new file `temp` in one step of the online
/// backup API, waiting while a writer holds the source, then makes `temp` a self-contained
/// rollback-journal database, checks it and syncs it. `temp` is removed on failure.
fn copy_into(from: &Connection, temp: &Path) -> Result<(), StoreError> {
    let result = (|| {
        crate::folder::create_private(temp)?;
        let mut to = Connection::open(temp)?;
        {
            let backup = Backup::new(from, &mut to)?;
            let started = Instant::now();
            loop {
                match backup.step(-1)? {
                    StepResult::Done => break,
                    StepResult::More => {}
                    StepResult::Busy | StepResult::Locked if started.elapsed() < BUSY_TIMEOUT => {
                        std::thread::sleep(Duration::from_millis(5));
                    }
                    _ => {
                        return Err(StoreError::InUse(
                            "it stayed locked while the copy waited".to_owned(),
                        ));
                    }
                }
            }
        }
        // The copy has the source's header, WAL mode included; one file is what a backup is.
        let mode: String = to.query_row("PRAGMA journal_mode = DELETE", [], |r| r.get(0))?;
        if mode != "delete" {
            return Err(StoreError::Damaged(format!(
                "the copy stays in journal mode {mode}"
            )));
        }
        check::intact(&to)?;
        drop(to);
        std::fs::File::open(temp)?.sync_all()?;
        Ok(())
    })();
    if result.is_err() {
        let _ = std::fs::remove_file(temp);
    }
    result
}

/// A file beside `path`, named after it, `what` and this process: for writing aside.
fn aside(path: &Path, what: &str) -> PathBuf {
    sidecar(path, &format!(".{what}-{}", std::process::id()))
}

/// Syncs the folder holding `path`, so that a rename in it survives a power cut.
fn sync_folder_of(path: &Path) -> std::io::Result<()> {
    match path.parent().filter(|p| !p.as_os_str().is_empty()) {
        Some(folder) => std::fs::File::open(folder)?.sync_all(),
        None => std::fs::File::open(".")?.sync_all(),
    }
}

impl Store {
    /// Writes a consistent copy of the store to the new file `dest` (0600) while other
    /// processes may go on writing, and notes it in the data folder's journal.
    ///
    /// # Errors
    /// [`StoreError::Exists`] if `dest` exists (nothing is written over), an I/O error, or a
    /// copy that fails its check.
    pub fn backup_to(&self, dest: &Path) -> Result<BackupCopy, StoreError> {
        if std::fs::symlink_metadata(dest).is_ok() {
            return Err(StoreError::Exists {
                what: "file",
                key: dest.display().to_string(),
            });
        }
        let temp = aside(dest, "partial");
        copy_into(&self.conn, &temp)?;
        let summary = (|| {
            let copy = Connection::open_with_flags(&temp, OpenFlags::SQLITE_OPEN_READ_ONLY)?;
            let count = |table: &str| -> Result<usize, StoreError> {
                let n: i64 =
                    copy.query_row(&format!("SELECT count(*) FROM {table}"), [], |r| r.get(0))?;
                Ok(usize::try_from(n).unwrap_or(0))
            };
            let taken_at: String =
                copy.query_row("SELECT strftime('%Y-%m-%dT%H:%M:%SZ', 'now')", [], |r| {
                    r.get(0)
                })?;
            let schema_version = copy.query_row("PRAGMA user_version", [], |r| r.get(0))?;
            Ok::<_, StoreError>((
                taken_at,
                schema_version,
                count("patients")?,
                count("sessions")?,
            ))
        })();
        let (taken_at, schema_version, patients, sessions) = match summary {
            Ok(s) => s,
            Err(e) => {
                let _ = std::fs::remove_file(&temp);
                return Err(e);
            }
        };
        give_new_name(&temp, dest)?;
        sync_folder_of(dest)?;
        let metadata = std::fs::metadata(dest)?;
        let bytes = metadata.len();
        let owner_only = is_owner_only(&metadata);
        if let Some(folder) = self.file().as_deref().and_then(Path::parent) {
            let file = std::path::absolute(dest)?;
            note_backup(folder, &taken_at, &file)?;
        }
        Ok(BackupCopy {
            file: dest.to_owned(),
            taken_at,
            schema_version,
            patients,
            sessions,
            bytes,
            owner_only,
        })
    }
}

/// Gives the finished copy `temp` the name `dest`, only if no file has that name, and removes
/// `temp`'s own name. A hard link does it where the file system has them; FAT, exFAT and some
/// network file systems have none, and there a rename that refuses to replace does it.
fn give_new_name(temp: &Path, dest: &Path) -> Result<(), StoreError> {
    let linked = std::fs::hard_link(temp, dest);
    if linked.is_ok() {
        let _ = std::fs::remove_file(temp);
        return Ok(());
    }
    if linked.is_err_and(|e| e.kind() == std::io::ErrorKind::AlreadyExists) {
        let _ = std::fs::remove_file(temp);
        return Err(StoreError::Exists {
            what: "file",
            key: dest.display().to_string(),
        });
    }
    rename_if_free(temp, dest)
}

/// Renames `temp` to `dest` unless `dest` exists (`RENAME_NOREPLACE`); `temp` is removed on
/// failure.
fn rename_if_free(temp: &Path, dest: &Path) -> Result<(), StoreError> {
    use nix::fcntl::{RenameFlags, renameat2};
    let renamed = renameat2(None, temp, None, dest, RenameFlags::RENAME_NOREPLACE);
    if renamed.is_err() {
        let _ = std::fs::remove_file(temp);
    }
    match renamed {
        Ok(()) => Ok(()),
        Err(nix::errno::Errno::EEXIST) => Err(StoreError::Exists {
            what: "file",
            key: dest.display().to_string(),
        }),
        Err(errno) => Err(std::io::Error::from(errno).into()),
    }
}

/// Whether only the owner may read and write a file: false on a file system that keeps no
/// permissions (FAT and exFAT show every file open to all).
fn is_owner_only(metadata: &std::fs::Metadata) -> bool {
    use std::os::unix::fs::PermissionsExt as _;
    metadata.permissions().mode() & 0o077 == 0
}

/// Appends a backup to the journal in `folder` (made 0600 if new).
fn note_backup(folder: &Path, taken_at: &str, file: &Path) -> Result<(), StoreError> {
    use std::os::unix::fs::OpenOptionsExt as _;
    let mut journal = std::fs::OpenOptions::new()
        .append(true)
        .create(true)
        .mode(super::folder::FILE_MODE)
        .open(folder.join(JOURNAL_FILE))?;
    // A tab or a line break in a file name would break the line; such a backup is not noted.
    let name = file.display().to_string();
    if !name.contains(['\t', '\n', '\r']) {
        writeln!(journal, "{taken_at}\t{name}")?;
        journal.sync_all()?;
    }
    Ok(())
}

/// The backups the journal in `folder` names, oldest first (whether their files are still
/// there or not).
#[must_use]
pub fn known_backups(folder: &Path) -> Vec<KnownBackup> {
    let Ok(text) = std::fs::read_to_string(folder.join(JOURNAL_FILE)) else {
        return Vec::new();
    };
    text.lines()
        .filter_map(|line| line.split_once('\t'))
        .map(|(taken_at, file)| KnownBackup {
            taken_at: taken_at.to_owned(),
            file: PathBuf::from(file),
        })
        .collect()
}

/// The newest backup the journal in `folder` names whose file is still there and passes the
/// checks a restore makes: what a damaged store could be restored from.
#[must_use]
pub fn newest_usable_backup(folder: &Path) -> Option<KnownBackup> {
    known_backups(folder)
        .into_iter()
        .rev()
        .find(|b| check_backup(&b.file).is_ok())
}

/// Whether `file` can be restored: a regular, non-empty nurse-ctl database of this schema or
/// an older one, intact. Only reads it.
///
/// # Errors
/// [`StoreError::NotABackup`] naming the file and why, or [`StoreError::TooNew`].
pub fn check_backup(file: &Path) -> Result<i64, StoreError> {
    let not = |reason: String| StoreError::NotABackup {
        file: file.to_owned(),
        reason,
    };
    match std::fs::metadata(file) {
        Err(e) => return Err(not(format!("cannot read it ({e})"))),
        Ok(m) if !m.is_file() => return Err(not("it is not a regular file".to_owned())),
        Ok(m) if m.len() == 0 => return Err(not("it is empty".to_owned())),
        Ok(_) => {}
    }
    match check::look(file) {
        Ok(Found::Ours { version: 0 } | Found::Fresh) => Err(not(
            "it is an empty database, without nurse-ctl's tables".to_owned(),
        )),
        Ok(Found::Ours { version }) => Ok(version as i64),
        Ok(Found::Unmarked) => Ok(1),
        Err(e @ StoreError::TooNew { .. }) => Err(e),
        Err(e) => Err(not(e.to_string())),
    }
}

/// Replaces the database at `db` with the backup `from`. The caller holds the run lock of the
/// data folder, so that no run writes meanwhile.
///
/// The backup is checked and copied aside first; then the old store, if it passes the checks
/// of an open, has its `-wal` folded in and is switched to a rollback journal (which needs
/// every other connection gone: one in use is refused), so that no `-wal` of the old store is
/// left to be read into the new one; a damaged store is not written to, and its `-wal` and
/// `-shm` are kept beside it under its new name. The old
/// file is kept under a second name (a hard link), and the copy renamed over it.
///
/// # Errors
/// [`StoreError::NotABackup`], [`StoreError::TooNew`], [`StoreError::InUse`], or an I/O error;
/// in every case the old store is left as it was.
pub fn restore(db: &Path, from: &Path) -> Result<Restored, StoreError> {
    let schema_version = check_backup(from)?;
    if let (Ok(a), Ok(b)) = (std::fs::canonicalize(db), std::fs::canonicalize(from))
        && a == b
    {
        return Err(StoreError::NotABackup {
            file: from.to_owned(),
            reason: "it is the store itself".to_owned(),
        });
    }
    remove_stale_copies(db);
    let temp = aside(db, "restoring");
    let source = Connection::open_with_flags(from, OpenFlags::SQLITE_OPEN_READ_ONLY)?;
    source.busy_timeout(BUSY_TIMEOUT)?;
    copy_into(&source, &temp)?;
    drop(source);
    let result = put_in_place(db, &temp);
    if result.is_err() {
        let _ = std::fs::remove_file(&temp);
    }
    Ok(Restored {
        from: from.to_owned(),
        schema_version,
        previous_kept_as: result?,
    })
}

/// Copies aside of a restore that was killed: they are not a store, and they hold patients'
/// data.
fn remove_stale_copies(db: &Path) {
    let (Some(folder), Some(name)) = (db.parent(), db.file_name()) else {
        return;
    };
    let prefix = format!("{}.restoring-", name.to_string_lossy());
    let Ok(entries) = std::fs::read_dir(if folder.as_os_str().is_empty() {
        Path::new(".")
    } else {
        folder
    }) else {
        return;
    };
    for entry in entries.flatten() {
        if entry.file_name().to_string_lossy().starts_with(&prefix) {
            let _ = std::fs::remove_file(entry.path());
        }
    }
}

/// Steps of [`restore`] once the copy is aside in `temp`; returns where the old store is kept.
/// The name the store a restore replaces is kept under, beside it: the time, with a count after
/// it where that name (or one of its journal files) is taken, as a restore killed earlier in the
/// same second leaves it.
fn free_replaced_name(db: &Path) -> PathBuf {
    let stamp = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0, |d| d.as_secs());
    (1u32..)
        .map(|n| match n {
            1 => sidecar(db, &format!("{REPLACED_SUFFIX}{stamp}")),
            n => sidecar(db, &format!("{REPLACED_SUFFIX}{stamp}-{n}")),
        })
        .find(|kept| {
            ["", "-wal", "-shm", "-journal"]
                .iter()
                .all(|suffix| std::fs::symlink_metadata(sidecar(kept, suffix)).is_err())
        })
        .expect("a count that no file has")
}

fn put_in_place(db: &Path, temp: &Path) -> Result<Option<PathBuf>, StoreError> {
    let kept = free_replaced_name(db);
    let exists = std::fs::symlink_metadata(db).is_ok();
    if exists && check::look(db).is_ok() {
        fold_in_wal(db)?;
    } else {
        // No store, or one SQLite must not write to (damaged, another program's): journal
        // files beside it go with it, kept, and are not read into the restored one.
        for suffix in ["-wal", "-shm", "-journal"] {
            let file = sidecar(db, suffix);
            if std::fs::symlink_metadata(&file).is_ok() {
                std::fs::rename(&file, sidecar(&kept, suffix))?;
            }
        }
    }
    if !exists {
        std::fs::rename(temp, db)?;
        sync_folder_of(db)?;
        return Ok(None);
    }
    std::fs::hard_link(db, &kept)?;
    std::fs::rename(temp, db)?;
    sync_folder_of(db)?;
    Ok(Some(kept))
}

/// Folds the `-wal` of the database at `db` into it and switches it to a rollback journal,
/// which removes the `-wal` and `-shm`. The switch needs the file to itself.
fn fold_in_wal(db: &Path) -> Result<(), StoreError> {
    let conn = Connection::open_with_flags(db, OpenFlags::SQLITE_OPEN_READ_WRITE)?;
    // Another connection is waited for only briefly: the restore is refused, not queued.
    conn.busy_timeout(Duration::from_secs(1))?;
    let (busy, _, _): (i64, i64, i64) =
        conn.query_row("PRAGMA wal_checkpoint(TRUNCATE)", [], |r| {
            Ok((r.get(0)?, r.get(1)?, r.get(2)?))
        })?;
    if busy != 0 {
        return Err(StoreError::InUse("a reader holds its log".to_owned()));
    }
    match conn.query_row("PRAGMA journal_mode = DELETE", [], |r| {
        r.get::<_, String>(0)
    }) {
        Ok(mode) if mode == "delete" => Ok(()),
        Ok(mode) => Err(StoreError::InUse(format!(
            "it stays in journal mode {mode}"
        ))),
        Err(e)
            if matches!(
                e.sqlite_error_code(),
                Some(rusqlite::ErrorCode::DatabaseBusy | rusqlite::ErrorCode::DatabaseLocked)
            ) =>
        {
            Err(StoreError::InUse(e.to_string()))
        }
        Err(e) => Err(e.into()),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::migrations::CURRENT_VERSION;

    fn scratch(name: &str) -> PathBuf {
        let dir =
            std::env::temp_dir().join(format!("nurse-backup-unit-{name}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap();
        dir
    }

    #[test]
    fn a_backup_is_new_checked_journaled_and_restores() {
        let dir = scratch("round-trip");
        let db = dir.join("nurse.sqlite3");
        let store = Store::open(&db).unwrap();
        store.add_patient(&crate::fixtures::patient("P1")).unwrap();
        let copy = store.backup_to(&dir.join("b1.sqlite3")).unwrap();
        assert_eq!((copy.patients, copy.schema_version), (1, CURRENT_VERSION));
        assert!(matches!(
            store.backup_to(&dir.join("b1.sqlite3")),
            Err(StoreError::Exists { .. })
        ));
        assert_eq!(
            newest_usable_backup(&dir).unwrap().file,
            std::path::absolute(dir.join("b1.sqlite3")).unwrap()
        );
        store.add_patient(&crate::fixtures::patient("P2")).unwrap();
        drop(store);
        let restored = restore(&db, &dir.join("b1.sqlite3")).unwrap();
        let kept = restored.previous_kept_as.unwrap();
        let store = Store::open(&db).unwrap();
        assert_eq!(store.patients().unwrap().len(), 1);
        assert_eq!(Store::open(&kept).unwrap().patients().unwrap().len(), 2);
        // Erasing P1 now names what still holds them: the backup and the replaced store.
        let erased = store.erase_patient("P1").unwrap();
        assert_eq!(erased.backups_holding_them.len(), 1);
        assert_eq!(erased.replaced_stores, [kept]);
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn without_hard_links_a_copy_is_named_by_a_rename_that_never_replaces() {
        // FAT and exFAT have no hard links: this is the path a backup to such a stick takes.
        let dir = scratch("rename");
        let (temp, dest) = (dir.join("copy.partial"), dir.join("copy.sqlite3"));
        std::fs::write(&temp, b"new").unwrap();
        rename_if_free(&temp, &dest).unwrap();
        assert_eq!(std::fs::read(&dest).unwrap(), b"new");
        assert!(!temp.exists());

        std::fs::write(&temp, b"second").unwrap();
        let err = rename_if_free(&temp, &dest).unwrap_err();
        assert!(matches!(err, StoreError::Exists { .. }), "{err}");
        assert_eq!(
            std::fs::read(&dest).unwrap(),
            b"new",
            "the first copy is kept"
        );
        assert!(!temp.exists(), "the refused copy is removed");
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn the_replaced_store_never_takes_a_name_a_killed_restore_left() {
        // A restore killed after it kept the old store leaves that name behind; the next
        // restore in the same second must not fail on it (it did: "File exists").
        let dir = scratch("kept");
        let db = dir.join("nurse.sqlite3");
        std::fs::write(&db, b"db").unwrap();
        let first = free_replaced_name(&db);
        std::fs::write(&first, b"left by a killed restore").unwrap();
        std::fs::write(sidecar(&first, "-wal"), b"").unwrap();
        let second = free_replaced_name(&db);
        assert_ne!(second, first);
        assert!(!second.exists());
        assert!(
            second
                .to_string_lossy()
                .starts_with(&format!("{}{REPLACED_SUFFIX}", db.display()))
        );
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn a_copy_open_to_others_is_reported_as_not_owner_only() {
        use std::os::unix::fs::PermissionsExt as _;
        let dir = scratch("mode");
        let file = dir.join("f");
        std::fs::write(&file, b"x").unwrap();
        std::fs::set_permissions(&file, std::fs::Permissions::from_mode(0o600)).unwrap();
        assert!(is_owner_only(&std::fs::metadata(&file).unwrap()));
        // How a FAT stick mounted with the default masks shows every file.
        std::fs::set_permissions(&file, std::fs::Permissions::from_mode(0o755)).unwrap();
        assert!(!is_owner_only(&std::fs::metadata(&file).unwrap()));
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn a_store_in_use_is_not_replaced() {
        let dir = scratch("in-use");
        let db = dir.join("nurse.sqlite3");
        let store = Store::open(&db).unwrap();
        store.backup_to(&dir.join("b.sqlite3")).unwrap();
        let err = restore(&db, &dir.join("b.sqlite3")).unwrap_err();
        assert!(matches!(err, StoreError::InUse(_)), "{err}");
        drop(store);
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
