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

/// A random version-4 UUID in lower-case text, as an SQLite expression (SQLite has no UUID
/// function): the one spelling migration 2 fills the `uuid` columns with, for the rows a store
/// already holds and, in its triggers, for each new one.
macro_rules! uuid_v4 {
    () => {
        "lower(hex(randomblob(4)) || '-' || hex(randomblob(2)) || '-4' \
         || substr(hex(randomblob(2)), 2) || '-' || substr('89ab', 1 + abs(random() % 4), 1) \
         || substr(hex(randomblob(2)), 2) || '-' || hex(randomblob(6)))"
    };
}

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
    // 2: the clinic's sync (docs/clinic.md). Every patient, session and prescription gets a
    // stable UUID (made by the triggers for a new row, here for the existing ones); sessions
    // get their figures per repetition and `device_seq`, the number the clinic acknowledged for
    // them; prescriptions say whether they came from the clinic; the outbox holds what is to be
    // pushed, each entry kept until the clinic has acknowledged its `version`.
    concat!(
        "ALTER TABLE patients ADD COLUMN uuid TEXT;
    ALTER TABLE sessions ADD COLUMN uuid TEXT;
    ALTER TABLE sessions ADD COLUMN device_seq INTEGER CHECK (device_seq > 0);
    ALTER TABLE prescriptions ADD COLUMN uuid TEXT;
    ALTER TABLE prescriptions ADD COLUMN from_clinic INTEGER NOT NULL DEFAULT 0
        CHECK (from_clinic IN (0, 1));
    UPDATE patients SET uuid = ",
        uuid_v4!(),
        ";
    UPDATE sessions SET uuid = ",
        uuid_v4!(),
        ";
    UPDATE prescriptions SET uuid = ",
        uuid_v4!(),
        ";
    CREATE UNIQUE INDEX patients_by_uuid ON patients(uuid);
    CREATE UNIQUE INDEX sessions_by_uuid ON sessions(uuid);
    CREATE UNIQUE INDEX prescriptions_by_uuid ON prescriptions(uuid);
    CREATE TABLE session_repetitions (
        session_id INTEGER NOT NULL REFERENCES sessions(id) ON DELETE CASCADE,
        repetition INTEGER NOT NULL CHECK (repetition >= 1),
        uuid TEXT NOT NULL UNIQUE,
        duration_s REAL,
        rms_error_mm REAL,
        max_error_mm REAL,
        PRIMARY KEY (session_id, repetition)
    );
    CREATE TABLE outbox (
        id INTEGER PRIMARY KEY,
        patient_id TEXT UNIQUE REFERENCES patients(id) ON DELETE CASCADE,
        session_id INTEGER UNIQUE REFERENCES sessions(id) ON DELETE CASCADE,
        version INTEGER NOT NULL DEFAULT 1,
        queued_at TEXT NOT NULL DEFAULT (strftime('%Y-%m-%dT%H:%M:%SZ', 'now')),
        CHECK ((patient_id IS NULL) <> (session_id IS NULL))
    );
    INSERT INTO outbox (patient_id) SELECT id FROM patients ORDER BY id;
    INSERT INTO outbox (session_id) SELECT id FROM sessions ORDER BY id;
    CREATE TRIGGER patients_uuid AFTER INSERT ON patients WHEN NEW.uuid IS NULL
    BEGIN
        UPDATE patients SET uuid = ",
        uuid_v4!(),
        "
        WHERE id = NEW.id;
    END;
    CREATE TRIGGER sessions_uuid AFTER INSERT ON sessions WHEN NEW.uuid IS NULL
    BEGIN
        UPDATE sessions SET uuid = ",
        uuid_v4!(),
        "
        WHERE id = NEW.id;
    END;
    CREATE TRIGGER prescriptions_uuid AFTER INSERT ON prescriptions WHEN NEW.uuid IS NULL
    BEGIN
        UPDATE prescriptions SET uuid = ",
        uuid_v4!(),
        "
        WHERE id = NEW.id;
    END;
    CREATE TRIGGER patients_queued AFTER INSERT ON patients
    BEGIN
        INSERT INTO outbox (patient_id) VALUES (NEW.id)
            ON CONFLICT (patient_id) DO UPDATE SET version = version + 1;
    END;
    CREATE TRIGGER patients_changed AFTER UPDATE OF arm, upper_arm_mm, forearm_mm ON patients
    WHEN OLD.arm IS NOT NEW.arm OR OLD.upper_arm_mm IS NOT NEW.upper_arm_mm
        OR OLD.forearm_mm IS NOT NEW.forearm_mm
    BEGIN
        INSERT INTO outbox (patient_id) VALUES (NEW.id)
            ON CONFLICT (patient_id) DO UPDATE SET version = version + 1;
    END;
    CREATE TRIGGER sessions_queued AFTER INSERT ON sessions
    BEGIN
        INSERT INTO outbox (session_id) VALUES (NEW.id)
            ON CONFLICT (session_id) DO UPDATE SET version = version + 1;
    END;
    CREATE TRIGGER sessions_changed AFTER UPDATE OF patient_id, ended_at, stopped, reason,
        rms_error_mm, max_error_mm, summary_json ON sessions
    BEGIN
        INSERT INTO outbox (session_id) VALUES (NEW.id)
            ON CONFLICT (session_id) DO UPDATE SET version = version + 1;
    END;
    CREATE TRIGGER repetitions_changed AFTER INSERT ON session_repetitions
    BEGIN
        INSERT INTO outbox (session_id) VALUES (NEW.session_id)
            ON CONFLICT (session_id) DO UPDATE SET version = version + 1;
    END;"
    ),
    // 3: VARONE: a patient's resistance levels (0 coils off .. 10 full current, per joint), and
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
    // 4: assist as needed: a patient's assist level (-100 .. 100 percent, 100 passive), where
    // the progression rule left it after their last assisted session.
    "CREATE TABLE assist_levels (
        patient_id TEXT PRIMARY KEY REFERENCES patients(id) ON DELETE CASCADE,
        level INTEGER NOT NULL CHECK (level BETWEEN -100 AND 100),
        updated_at TEXT NOT NULL DEFAULT (strftime('%Y-%m-%dT%H:%M:%SZ', 'now'))
    );",
    // 5: VARONE where the people are (docs/clinic.md): a session's wrist range of motion per
    // joint and the exercised joint's SPARC, the arm's hand speed (mean and peak, mm/s, of F
    // over the exercise) and its SPARC; a patient's VARONE levels say whether the clinic set
    // them and which of its prescriptions was the last applied.
    "ALTER TABLE sessions ADD COLUMN varone_rom_pronosupination_deg REAL;
    ALTER TABLE sessions ADD COLUMN varone_rom_deviation_deg REAL;
    ALTER TABLE sessions ADD COLUMN varone_rom_flexion_deg REAL;
    ALTER TABLE sessions ADD COLUMN varone_sparc REAL;
    ALTER TABLE sessions ADD COLUMN hand_mean_speed_mm_s REAL;
    ALTER TABLE sessions ADD COLUMN hand_peak_speed_mm_s REAL;
    ALTER TABLE sessions ADD COLUMN hand_sparc REAL;
    ALTER TABLE varone_levels ADD COLUMN from_clinic INTEGER NOT NULL DEFAULT 0
        CHECK (from_clinic IN (0, 1));
    ALTER TABLE varone_levels ADD COLUMN clinic_uuid TEXT;",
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

    /// A store of version 1 with history is migrated: every row gets its own UUID and every
    /// patient and session is queued for the clinic, patients first.
    #[test]
    fn migration_2_gives_existing_rows_uuids_and_queues_them() {
        let mut conn = Connection::open_in_memory().unwrap();
        conn.execute_batch(MIGRATIONS[0]).unwrap();
        conn.execute_batch(
            "PRAGMA user_version = 1;
             INSERT INTO patients (id, arm, upper_arm_mm, forearm_mm)
                 VALUES ('P1', 'left', 300, 360), ('P2', 'right', 310, 350);
             INSERT INTO sessions (patient_id, exercise) VALUES ('P1', 'circle'), (NULL, 'x');
             INSERT INTO prescriptions (patient_id, exercise) VALUES ('P2', 'circle');",
        )
        .unwrap();
        migrate(&mut conn).unwrap();
        let uuids: Vec<String> = conn
            .prepare(
                "SELECT uuid FROM patients UNION ALL SELECT uuid FROM sessions
                 UNION ALL SELECT uuid FROM prescriptions",
            )
            .unwrap()
            .query_map([], |r| r.get(0))
            .unwrap()
            .collect::<Result<_, _>>()
            .unwrap();
        assert_eq!(uuids.len(), 5);
        let distinct: std::collections::BTreeSet<_> = uuids.iter().collect();
        assert_eq!(distinct.len(), 5);
        assert!(uuids.iter().all(|u| uuid::Uuid::parse_str(u).is_ok()));
        let queued: i64 = conn
            .query_row("SELECT count(*) FROM outbox", [], |r| r.get(0))
            .unwrap();
        assert_eq!(queued, 4);
    }
}
