//! Patients, their prescribed exercises, recorded paths and the session history, in one
//! embedded SQLite file (rusqlite with the bundled library, so no system package is needed).
//!
//! - `check`: a file is looked at on a read-only connection before anything may write to it:
//!   one that is not nurse-ctl's, has a schema this build does not know, or fails SQLite's
//!   `quick_check` is refused and left as found. Then it is migrated under a write lock
//!   (`migrations`), and switched to WAL mode: a process killed mid-write loses at most the
//!   transaction in flight, never the database. A session row is written when a run starts
//!   (`running`) and updated when it ends, so a killed run leaves a row that says it never
//!   finished.
//! - [`folder`]: the data folder and every file in it are the owner's alone (0700 / 0600)
//!   whatever the umask; wider ones are tightened, another account's folder refused.
//! - [`backup`]: consistent copies taken while a run writes, the journal of them, and
//!   restoring one whole or not at all.
//! - [`export`] and `erase`: a patient's data in open formats, and erased without a byte left
//!   in the database file or its `-wal`.
//!
//! The data folder's commands call these through `nurse-ctl`'s `data` module, which turns their
//! errors into refusals with what to do. The crate depends on nothing of the run loop: a stored
//! prescription holds the exercises' own dose type (`nurse_controller::exercise::dose::Dose`),
//! and a row is read through its one check.

mod assist;
pub mod backup;
mod check;
mod erase;
pub mod export;
pub mod folder;
mod migrations;
mod outbox;
mod patients;
mod recordings;
mod sessions;
mod varone;
mod writable;

#[cfg(test)]
mod fixtures;

use std::path::{Path, PathBuf};

use rusqlite::{Connection, OpenFlags};
use thiserror::Error;

pub use backup::{BackupCopy, KnownBackup, Restored};
pub use erase::Erased;
pub use export::Exported;
pub use outbox::{
    OutboxEntry, OutboxItem, PatientToSync, Pulled, PulledPrescription, RepetitionFigures,
    SessionToSync,
};
pub use patients::{Arm, Patient, Prescription};
pub use recordings::{Recording, RecordingSample};
pub use sessions::{HandFigures, Session, SessionEnd, SessionStart, VaroneFigures};
pub use varone::PulledVaroneLevels;

/// What can go wrong with the store.
#[derive(Debug, Error)]
pub enum StoreError {
    /// The SQLite library reported an error.
    #[error("database: {0}")]
    Sql(#[from] rusqlite::Error),
    /// A stored value could not be read back (a damaged or hand-edited row).
    #[error("database: {table} row {id}: {reason}")]
    Corrupt {
        /// The table.
        table: &'static str,
        /// The row's key.
        id: String,
        /// What is wrong with it.
        reason: String,
    },
    /// The file was written by a newer nurse-ctl.
    #[error(
        "database schema version {found} is newer than this nurse-ctl understands ({known}); update nurse-ctl"
    )]
    TooNew {
        /// `user_version` of the file.
        found: i64,
        /// The newest version this build knows.
        known: i64,
    },
    /// The file is another program's: its header names another program, or it has no
    /// nurse-ctl mark and not the schema an earlier nurse-ctl wrote.
    #[error("it is not a nurse-ctl database: {0}")]
    Foreign(String),
    /// The file carries the nurse-ctl mark but a schema no nurse-ctl writes.
    #[error("it is damaged: {0}")]
    BadSchema(String),
    /// SQLite cannot read the file as a database, or its check of the file found damage.
    #[error("it is damaged: {0}")]
    Damaged(String),
    /// A file offered as a backup is not one.
    #[error("{} is not a backup of a nurse-ctl store: {reason}", file.display())]
    NotABackup {
        /// The file.
        file: PathBuf,
        /// Why not.
        reason: String,
    },
    /// Another process holds the database, so it cannot be replaced now.
    #[error("the database is in use by another nurse-ctl ({0}); try again when it has ended")]
    InUse(String),
    /// A folder, or something else that is not a regular file, where the database belongs.
    #[error("it is not a regular file")]
    NotAFile,
    /// The data folder may not be written (permissions, a read-only mount).
    #[error("the data folder {} is not writable ({reason})", folder.display())]
    FolderNotWritable {
        /// The folder.
        folder: PathBuf,
        /// What the system said.
        reason: String,
    },
    /// The database file may not be written or read.
    #[error("the file is not writable ({reason})")]
    FileNotUsable {
        /// What the system said.
        reason: String,
    },
    /// The file system refused something else.
    #[error("{0}")]
    Io(#[from] std::io::Error),
    /// Something asked for does not exist.
    #[error("{what} '{key}' does not exist")]
    NotFound {
        /// Kind of thing ("patient", "recording", ...).
        what: &'static str,
        /// Its key.
        key: String,
    },
    /// Something to be created exists already.
    #[error("{what} '{key}' exists already")]
    Exists {
        /// Kind of thing.
        what: &'static str,
        /// Its key.
        key: String,
    },
}

/// A column that does not hold the type its field needs (text where a number belongs, an
/// integer out of range: a hand-edited or damaged row) is that row's fault, not the
/// database's: it becomes [`StoreError::Corrupt`] naming the row, so the command refuses it
/// with the reason instead of failing as if SQLite had.
pub(crate) fn damaged(
    table: &'static str,
    id: impl ToString,
) -> impl FnOnce(rusqlite::Error) -> StoreError {
    move |e| match e {
        rusqlite::Error::InvalidColumnType(..)
        | rusqlite::Error::FromSqlConversionFailure(..)
        | rusqlite::Error::IntegralValueOutOfRange(..) => StoreError::Corrupt {
            table,
            id: id.to_string(),
            reason: e.to_string(),
        },
        other => StoreError::Sql(other),
    }
}

/// An insert that lost a race to another nurse-ctl inserting the same key (the check before
/// it saw none) is [`StoreError::Exists`], as if the check had seen it, not a database error.
pub(crate) fn taken(what: &'static str, key: &str) -> impl FnOnce(rusqlite::Error) -> StoreError {
    move |e| match &e {
        rusqlite::Error::SqliteFailure(f, _)
            if f.extended_code.get() == rusqlite::ffi::SQLITE_CONSTRAINT_PRIMARYKEY =>
        {
            StoreError::Exists {
                what,
                key: key.to_owned(),
            }
        }
        _ => StoreError::Sql(e),
    }
}

/// Reads one row with `read`, naming the row by its `key_column` if a field cannot be read.
/// The outer error is SQLite's own (the key column itself is missing); the inner one the row's.
pub(crate) fn read_row<T>(
    table: &'static str,
    row: &rusqlite::Row<'_>,
    key_column: &str,
    read: impl FnOnce(&rusqlite::Row<'_>) -> rusqlite::Result<T>,
) -> rusqlite::Result<Result<T, StoreError>> {
    use rusqlite::types::Value;
    let key = match row.get::<_, Value>(key_column)? {
        Value::Text(s) => s,
        Value::Integer(i) => i.to_string(),
        other => format!("{other:?}"),
    };
    Ok(read(row).map_err(damaged(table, key)))
}

/// Switches `conn`'s file to WAL mode. The switch needs the file to itself, and SQLite answers
/// "database is locked" at once, without the busy handler, while another process holds it
/// (several nurse-ctl opening a new data folder together): it is tried again, for as long as
/// the busy timeout, until it takes or another process has made the switch.
fn switch_to_wal(conn: &Connection) -> Result<(), StoreError> {
    let started = std::time::Instant::now();
    loop {
        match conn.pragma_update(None, "journal_mode", "WAL") {
            Ok(()) => return Ok(()),
            Err(rusqlite::Error::SqliteFailure(e, _))
                if matches!(
                    e.code,
                    rusqlite::ErrorCode::DatabaseBusy | rusqlite::ErrorCode::DatabaseLocked
                ) && started.elapsed() < check::BUSY_TIMEOUT =>
            {
                std::thread::sleep(std::time::Duration::from_millis(5));
            }
            Err(e) => return Err(e.into()),
        }
    }
}

/// The open database.
pub struct Store {
    conn: Connection,
    /// Files of the database that were open to other accounts and were made private.
    tightened: Vec<folder::Tightened>,
}

impl Store {
    /// Opens (creating if needed) the database at `path` and brings its schema up to date.
    ///
    /// Check first, write after: the file is looked at read-only, and a file that is not
    /// nurse-ctl's (or not one this build understands) is refused unchanged. Only then does a
    /// connection that may write open it; if the file or its folder may not be written, that
    /// is the error, before anything was changed.
    ///
    /// # Errors
    /// The file cannot be opened, is not a database, is another program's, has a newer or a
    /// damaged schema, or it or its folder may not be written.
    pub fn open(path: &Path) -> Result<Self, StoreError> {
        check::look(path).map_err(|e| writable::explain(path, e))?;
        // Known to be nurse-ctl's: made private before SQLite makes a `-wal` and a `-shm`
        // with the same mode.
        let tightened = folder::tighten_database(path).map_err(|e| match e {
            folder::FolderError::Tighten { source, .. } => StoreError::FileNotUsable {
                reason: format!("cannot make it private: {source}"),
            },
            other => StoreError::FileNotUsable {
                reason: other.to_string(),
            },
        })?;
        // A new database is made by nurse-ctl, owner-only, whatever the umask: SQLite would
        // make it (and its `-wal` and `-shm`, which take its mode) as the umask has it.
        if let Err(e) = crate::folder::create_private(path)
            && e.kind() != std::io::ErrorKind::AlreadyExists
        {
            return Err(writable::explain(path, e.into()));
        }
        let flags = OpenFlags::SQLITE_OPEN_READ_WRITE
            | OpenFlags::SQLITE_OPEN_CREATE
            | OpenFlags::SQLITE_OPEN_NO_MUTEX;
        let conn = Connection::open_with_flags(path, flags)
            .map_err(|e| writable::explain(path, e.into()))?;
        // SQLite quietly falls back to read-only when the file may not be written.
        if conn.is_readonly(rusqlite::MAIN_DB)? {
            return Err(
                writable::diagnose(path).unwrap_or_else(|| StoreError::FileNotUsable {
                    reason: "SQLite can open it only for reading".to_owned(),
                }),
            );
        }
        let mut store = Self::init(conn).map_err(|e| writable::explain(path, e))?;
        store.tightened = tightened;
        Ok(store)
    }

    /// A database in memory, for tests.
    ///
    /// # Errors
    /// Only if SQLite itself fails.
    pub fn in_memory() -> Result<Self, StoreError> {
        Self::init(Connection::open_in_memory()?)
    }

    fn init(mut conn: Connection) -> Result<Self, StoreError> {
        // The busy timeout comes first: a second nurse-ctl (a `session list` during a run, or
        // one opening a new data folder at the same moment) waits instead of failing.
        conn.busy_timeout(check::BUSY_TIMEOUT)?;
        conn.pragma_update(None, "foreign_keys", "ON")?;
        migrations::migrate(&mut conn)?;
        // WAL keeps the file consistent if the process dies. Switched on only now that the
        // file is known to be ours: it rewrites the header.
        switch_to_wal(&conn)?;
        Ok(Self {
            conn,
            tightened: Vec::new(),
        })
    }

    /// The files of the database that were open to other accounts when it was opened, and
    /// were made private (for the caller to say so).
    #[must_use]
    pub fn tightened(&self) -> &[folder::Tightened] {
        &self.tightened
    }

    /// The file of the database (`None` in memory).
    fn file(&self) -> Option<PathBuf> {
        self.conn
            .path()
            .filter(|p| !p.is_empty())
            .map(PathBuf::from)
    }

    /// Runs `PRAGMA integrity_check` and returns its verdict (`ok` when intact).
    ///
    /// # Errors
    /// Only if SQLite itself fails.
    pub fn integrity_check(&self) -> Result<String, StoreError> {
        Ok(self
            .conn
            .query_row("PRAGMA integrity_check", [], |r| r.get(0))?)
    }
}
