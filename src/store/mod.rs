//! Patients, their prescribed exercises, recorded paths and the session history, in one
//! embedded SQLite file (rusqlite with the bundled library, so no system package is needed).
//!
//! The file opens in WAL mode: a process killed mid-write loses at most the transaction in
//! flight, never the database. A session row is written when a run starts (`running`) and
//! updated when it ends, so a killed run leaves a row that says it never finished.

mod migrations;
mod patients;
mod recordings;
mod sessions;

use std::path::Path;

use rusqlite::Connection;
use thiserror::Error;

pub use patients::{Arm, Patient, Prescription};
pub use recordings::{Recording, RecordingSample};
pub use sessions::{Session, SessionEnd, SessionStart};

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

/// The open database.
pub struct Store {
    conn: Connection,
}

impl Store {
    /// Opens (creating if needed) the database at `path` and brings its schema up to date.
    ///
    /// # Errors
    /// The file cannot be opened, is not a database, or has a newer schema.
    pub fn open(path: &Path) -> Result<Self, StoreError> {
        Self::init(Connection::open(path)?)
    }

    /// A database in memory, for tests.
    ///
    /// # Errors
    /// Only if SQLite itself fails.
    pub fn in_memory() -> Result<Self, StoreError> {
        Self::init(Connection::open_in_memory()?)
    }

    fn init(mut conn: Connection) -> Result<Self, StoreError> {
        // WAL keeps the file consistent if the process dies; a busy timeout lets a second
        // nurse-ctl (a `session list` during a run) wait instead of failing.
        conn.pragma_update(None, "journal_mode", "WAL")?;
        conn.pragma_update(None, "foreign_keys", "ON")?;
        conn.busy_timeout(std::time::Duration::from_secs(5))?;
        migrations::migrate(&mut conn)?;
        Ok(Self { conn })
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
