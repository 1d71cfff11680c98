//! Schema migrations, keyed by SQLite's `user_version`: migration i takes a file from version i
//! to i + 1. Append new ones; never edit a migration that has shipped (a file is recognised by
//! its schema being exactly what the migrations make, text included).
//!
//! The first migration also stamps the file's header with [`APPLICATION_ID`], the SQLite way of
//! saying which program a file belongs to, so that another program's file is never adopted.

use rusqlite::{Connection, TransactionBehavior};

use super::StoreError;
use super::check::{self, Found};

/// The header's `application_id` of a nurse-ctl database: "NRSE" in ASCII.
pub(super) const APPLICATION_ID: i32 = 0x4E52_5345;

const MIGRATIONS: &[&str] = &[
    // 1: patients, prescriptions, recordings, sessions.
    "CREATE TABLE patients (
        id TEXT PRIMARY KEY,
        name TEXT NOT NULL DEFAULT '',
        arm TEXT NOT NULL CHECK (arm IN ('left', 'right')),
        upper_arm_mm REAL NOT NULL CHECK (upper_arm_mm > 0),
        forearm_mm REAL NOT NULL CHECK (forearm_mm > 0),
        notes TEXT NOT NULL DEFAULT '',
        created_at TEXT NOT NULL DEFAULT (strftime('%Y-%m-%dT%H:%M:%SZ', 'now'))
    );
    CREATE TABLE prescriptions (
        id INTEGER PRIMARY KEY,
        patient_id TEXT NOT NULL REFERENCES patients(id) ON DELETE CASCADE,
        exercise TEXT NOT NULL,
        scale REAL NOT NULL DEFAULT 1.0,
        center_x_mm REAL,
        center_y_mm REAL,
        duration_s REAL,
        repetitions INTEGER NOT NULL DEFAULT 1 CHECK (repetitions >= 1),
        created_at TEXT NOT NULL DEFAULT (strftime('%Y-%m-%dT%H:%M:%SZ', 'now'))
    );
    CREATE TABLE recordings (
        name TEXT PRIMARY KEY,
        patient_id TEXT REFERENCES patients(id) ON DELETE SET NULL,
        duration_s REAL NOT NULL,
        samples_json TEXT NOT NULL,
        created_at TEXT NOT NULL DEFAULT (strftime('%Y-%m-%dT%H:%M:%SZ', 'now'))
    );
    CREATE TABLE sessions (
        id INTEGER PRIMARY KEY,
        patient_id TEXT REFERENCES patients(id) ON DELETE SET NULL,
        exercise TEXT NOT NULL,
        started_at TEXT NOT NULL DEFAULT (strftime('%Y-%m-%dT%H:%M:%SZ', 'now')),
        ended_at TEXT,
        stopped TEXT NOT NULL DEFAULT 'running'
            CHECK (stopped IN ('running', 'completed', 'estop', 'fault')),
        reason TEXT,
        log_path TEXT,
        rms_error_mm REAL,
        max_error_mm REAL,
        summary_json TEXT
    );
    CREATE INDEX sessions_by_patient ON sessions(patient_id, started_at);",
    // 2: VARONE: a patient's resistance levels (0 coils off .. 10 full current, per joint), and
    // a session's wrist figures beside NURSE's (levels as "P,D,F", RMS of the exercised joint
    // against the prescription, deg).
    "CREATE TABLE varone_levels (
        patient_id TEXT PRIMARY KEY REFERENCES patients(id) ON DELETE CASCADE,
        pronosupination INTEGER NOT NULL CHECK (pronosupination BETWEEN 0 AND 10),
        deviation INTEGER NOT NULL CHECK (deviation BETWEEN 0 AND 10),
        flexion INTEGER NOT NULL CHECK (flexion BETWEEN 0 AND 10),
        updated_at TEXT NOT NULL DEFAULT (strftime('%Y-%m-%dT%H:%M:%SZ', 'now'))
    );
    ALTER TABLE sessions ADD COLUMN varone_motion TEXT;
    ALTER TABLE sessions ADD COLUMN varone_levels TEXT;
    ALTER TABLE sessions ADD COLUMN varone_rms_error_deg REAL;",
];

/// The schema version this build writes.
pub(super) const CURRENT_VERSION: i64 = MIGRATIONS.len() as i64;

/// The schema objects (type, name, table, SQL) a file at `version` has, made by running the
/// migrations on a database in memory: what a file must hold exactly to be recognised.
///
/// # Errors
/// Only if SQLite itself fails.
pub(super) fn schema_at(version: usize) -> Result<Vec<check::SchemaObject>, StoreError> {
    let conn = Connection::open_in_memory()?;
    for sql in &MIGRATIONS[..version.min(MIGRATIONS.len())] {
        conn.execute_batch(sql)?;
    }
    check::schema_of(&conn)
}

/// Brings the file up to date in one `BEGIN IMMEDIATE` transaction: the write lock is taken
/// first, then the file is looked at again (another nurse-ctl may have migrated it meanwhile,
/// or it may have been replaced since it was checked), so two processes opening a new data
/// folder at once cannot both migrate it. A file refused on that second look is left as it
/// was: the transaction is rolled back without having written anything.
pub(super) fn migrate(conn: &mut Connection) -> Result<(), StoreError> {
    let tx = conn.transaction_with_behavior(TransactionBehavior::Immediate)?;
    let from = match check::inspect(&tx)? {
        Found::Fresh => 0,
        Found::Ours { version } => version,
        Found::Unmarked => {
            // Written by a nurse-ctl from before the mark, with exactly version 1's schema.
            tx.pragma_update(None, "application_id", APPLICATION_ID)?;
            1
        }
    };
    for (version, sql) in MIGRATIONS.iter().enumerate().skip(from) {
        tx.execute_batch(sql)?;
        if version == 0 {
            tx.pragma_update(None, "application_id", APPLICATION_ID)?;
        }
        tx.pragma_update(None, "user_version", version as i64 + 1)?;
    }
    tx.commit()?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn header(conn: &Connection) -> (i32, i64) {
        let id = conn
            .query_row("PRAGMA application_id", [], |r| r.get(0))
            .unwrap();
        let v = conn
            .query_row("PRAGMA user_version", [], |r| r.get(0))
            .unwrap();
        (id, v)
    }

    #[test]
    fn migrates_a_new_file_once_and_refuses_a_newer_one() {
        let mut conn = Connection::open_in_memory().unwrap();
        migrate(&mut conn).unwrap();
        migrate(&mut conn).unwrap(); // idempotent
        assert_eq!(header(&conn), (APPLICATION_ID, CURRENT_VERSION));
        conn.pragma_update(None, "user_version", CURRENT_VERSION + 1)
            .unwrap();
        assert!(matches!(migrate(&mut conn), Err(StoreError::TooNew { .. })));
    }

    /// The schema a migrated file has is the one `schema_at` predicts, so that a file of
    /// nurse-ctl is recognised (before, nothing compared a file's schema with anything).
    #[test]
    fn a_migrated_file_has_exactly_the_predicted_schema() {
        let mut conn = Connection::open_in_memory().unwrap();
        migrate(&mut conn).unwrap();
        let schema = check::schema_of(&conn).unwrap();
        assert_eq!(schema, schema_at(MIGRATIONS.len()).unwrap());
        assert!(schema.iter().any(|o| o.name == "patients"));
        assert!(schema_at(0).unwrap().is_empty());
    }

    /// A file of an earlier nurse-ctl (application_id 0, version 1, our schema) is stamped and
    /// kept; one whose tables differ, or that belongs to another program, is refused with
    /// nothing written (before, both were adopted and written to).
    #[test]
    fn adopts_an_unmarked_file_only_with_our_schema() {
        let mut old = Connection::open_in_memory().unwrap();
        old.execute_batch(MIGRATIONS[0]).unwrap();
        old.execute_batch("PRAGMA user_version = 1;").unwrap();
        migrate(&mut old).unwrap();
        assert_eq!(header(&old), (APPLICATION_ID, CURRENT_VERSION));

        let mut foreign = Connection::open_in_memory().unwrap();
        foreign
            .execute_batch("CREATE TABLE patients (id TEXT); PRAGMA user_version = 1;")
            .unwrap();
        let err = migrate(&mut foreign).unwrap_err();
        assert!(matches!(err, StoreError::Foreign(_)), "{err}");
        assert_eq!(header(&foreign), (0, 1));

        let mut other = Connection::open_in_memory().unwrap();
        other.execute_batch("PRAGMA application_id = 42;").unwrap();
        let err = migrate(&mut other).unwrap_err().to_string();
        assert!(err.contains("another program"), "{err}");
        assert!(check::schema_of(&other).unwrap().is_empty());
    }
}
