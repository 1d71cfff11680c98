//! Nothing the user has may be destroyed: the built `nurse-ctl` against data folders and
//! database files it must not write to (another program's file, one from a newer nurse-ctl, a
//! damaged header, a read-only folder or file, an empty `NURSE_DATA_DIR`), and against a new
//! folder opened by many processes at once. A refused file is left byte for byte as found,
//! with no `-wal`, `-shm` or `-journal` beside it.

mod common;

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use common::{Scratch, refused};
use rusqlite::Connection;

/// The header's `application_id` of a nurse-ctl database ("NRSE").
const NURSE_APPLICATION_ID: i32 = 0x4E52_5345;

/// The files SQLite may leave beside a database.
const SIDECARS: [&str; 3] = ["-wal", "-shm", "-journal"];

fn database_path(dir: &Path) -> PathBuf {
    dir.join("nurse.sqlite3")
}

/// The `(application_id, user_version)` of the database in `dir`, read without writing.
fn header(dir: &Path) -> (i32, i64) {
    let c = Connection::open_with_flags(
        database_path(dir),
        rusqlite::OpenFlags::SQLITE_OPEN_READ_ONLY,
    )
    .unwrap();
    let id = c
        .query_row("PRAGMA application_id", [], |r| r.get(0))
        .unwrap();
    let version = c
        .query_row("PRAGMA user_version", [], |r| r.get(0))
        .unwrap();
    (id, version)
}

/// Writes a database file in `dir` with `sql`, in rollback-journal mode as most programs
/// leave theirs, and returns its bytes.
fn write_database(dir: &Path, sql: &str) -> Vec<u8> {
    std::fs::create_dir_all(dir).unwrap();
    let c = Connection::open(database_path(dir)).unwrap();
    c.execute_batch(sql).unwrap();
    drop(c);
    for suffix in SIDECARS {
        assert!(!sidecar(dir, suffix).exists(), "fixture left {suffix}");
    }
    std::fs::read(database_path(dir)).unwrap()
}

fn sidecar(dir: &Path, suffix: &str) -> PathBuf {
    dir.join(format!("nurse.sqlite3{suffix}"))
}

/// `nurse-ctl args` with `dir` as its data folder.
fn run_in(dir: &Path, args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_nurse-ctl"))
        .args(args)
        .env("NURSE_DATA_DIR", dir)
        .output()
        .expect("nurse-ctl runs")
}

/// Eight `nurse-ctl` processes started together on one new data folder all succeed, and the
/// schema is made once. Before, they raced on the migrations: the losers failed with "table
/// patients already exists" and were told to move a healthy database aside.
#[test]
fn many_processes_opening_a_new_folder_at_once_all_succeed() {
    let data = Scratch::new("store-race");
    for round in 0..6 {
        let dir = data.0.join(format!("round-{round}"));
        let args: &[&str] = if round % 2 == 0 {
            &["patient", "list"]
        } else {
            &["session", "list"]
        };
        let children: Vec<_> = (0..8)
            .map(|_| {
                Command::new(env!("CARGO_BIN_EXE_nurse-ctl"))
                    .args(args)
                    .env("NURSE_DATA_DIR", &dir)
                    .stdout(std::process::Stdio::piped())
                    .stderr(std::process::Stdio::piped())
                    .spawn()
                    .expect("nurse-ctl starts")
            })
            .collect();
        for child in children {
            let out = child.wait_with_output().unwrap();
            assert!(
                out.status.success(),
                "round {round}: exit {:?}: {}",
                out.status.code(),
                String::from_utf8_lossy(&out.stderr)
            );
        }
        assert_eq!(
            header(&dir),
            (NURSE_APPLICATION_ID, common::STORE_VERSION),
            "round {round}"
        );
        let c = Connection::open(database_path(&dir)).unwrap();
        let tables: Vec<String> = c
            .prepare("SELECT name FROM sqlite_schema WHERE type = 'table' ORDER BY name")
            .unwrap()
            .query_map([], |r| r.get(0))
            .unwrap()
            .collect::<Result<_, _>>()
            .unwrap();
        assert_eq!(
            tables,
            [
                "assist_levels",
                "outbox",
                "patients",
                "prescriptions",
                "recordings",
                "session_repetitions",
                "sessions",
                "varone_levels"
            ]
        );
        let integrity: String = c
            .query_row("PRAGMA integrity_check", [], |r| r.get(0))
            .unwrap();
        assert_eq!(integrity, "ok");
    }
}

/// Files nurse-ctl must refuse: each is refused (exit 2, one line naming the file and why) by
/// every command that opens the store, and left byte for byte as found with nothing beside
/// it. Before, WAL mode was switched on before any check, which rewrote the header of every
/// one of them and left a `-wal` and a `-shm`; `user_version = -1` and the files of other
/// programs were migrated and adopted; only the newer version was refused.
#[test]
fn files_that_are_not_ours_are_refused_and_left_as_found() {
    let data = Scratch::new("store-refused");
    let ours_v1 = {
        // Our schema, as the first migration makes it, taken from a file nurse-ctl made.
        let made = data.0.join("made");
        let out = run_in(&made, &["patient", "list"]);
        assert!(out.status.success());
        let c = Connection::open(database_path(&made)).unwrap();
        let sql: Vec<String> = c
            .prepare("SELECT sql FROM sqlite_schema WHERE sql IS NOT NULL ORDER BY rowid")
            .unwrap()
            .query_map([], |r| r.get(0))
            .unwrap()
            .collect::<Result<_, _>>()
            .unwrap();
        sql.join(";\n") + ";"
    };
    let cases: Vec<(&str, String, &[&str])> = vec![
        (
            "newer",
            format!(
                "PRAGMA application_id = {NURSE_APPLICATION_ID}; {ours_v1}
                 CREATE TABLE goals (id INTEGER); PRAGMA user_version = 999;"
            ),
            &[
                "schema version 999 is newer than this nurse-ctl",
                "update nurse-ctl",
            ],
        ),
        (
            "minus-one",
            format!(
                "PRAGMA application_id = {NURSE_APPLICATION_ID}; {ours_v1} PRAGMA user_version = -1;"
            ),
            &[
                "schema version -1 is not one nurse-ctl writes",
                "move it aside",
            ],
        ),
        (
            "minus-one-unmarked",
            "PRAGMA user_version = -1;".to_owned(),
            &["not a nurse-ctl database", "schema version -1"],
        ),
        (
            "marked-damaged",
            format!(
                "PRAGMA application_id = {NURSE_APPLICATION_ID}; PRAGMA user_version = 1;
                 CREATE TABLE patients (id TEXT PRIMARY KEY);"
            ),
            &["it is damaged", "missing: ", "changed: patients"],
        ),
        (
            "own-patients",
            "CREATE TABLE patients (id INTEGER PRIMARY KEY, surname TEXT, ward TEXT);
             INSERT INTO patients VALUES (1, 'Rossi', '3B'); PRAGMA user_version = 1;"
                .to_owned(),
            &[
                "not a nurse-ctl database",
                "tables (patients)",
                "--data-dir",
            ],
        ),
        (
            "unrelated",
            "CREATE TABLE photos (id INTEGER PRIMARY KEY, jpeg BLOB);
             CREATE TABLE albums (name TEXT); INSERT INTO albums VALUES ('summer');"
                .to_owned(),
            &["not a nurse-ctl database", "albums, photos"],
        ),
        (
            "other-program",
            "PRAGMA application_id = 1234; CREATE TABLE notes (t TEXT);".to_owned(),
            &["another program", "0x000004d2"],
        ),
        (
            "unmarked-newer",
            "CREATE TABLE sessions (id INTEGER); PRAGMA user_version = 99;".to_owned(),
            &["not a nurse-ctl database", "schema version 99"],
        ),
    ];
    let commands: &[&[&str]] = &[
        &["patient", "list"],
        &["patient", "add", "P1"],
        &["session", "list"],
        &["--json", "learn", "replay", "r1"],
    ];
    for (name, sql, needles) in &cases {
        let dir = data.0.join(name);
        let bytes = write_database(&dir, sql);
        for args in commands {
            let out = run_in(&dir, args);
            let label = format!("{name}: nurse-ctl {args:?}");
            refused(&out, "nurse.sqlite3");
            let stderr = String::from_utf8_lossy(&out.stderr);
            for needle in *needles {
                assert!(stderr.contains(needle), "{label}: {needle:?} in {stderr}");
            }
            let now = std::fs::read(database_path(&dir)).unwrap();
            assert!(now == bytes, "{label}: the file was changed");
            for suffix in SIDECARS {
                assert!(!sidecar(&dir, suffix).exists(), "{label}: left {suffix}");
            }
        }
    }
}

/// A refused database in WAL mode (as a newer nurse-ctl leaves its file) gets no `-wal` or
/// `-shm` beside it either. This guards the read-only look itself: a plain read-only
/// connection makes both and leaves them (the old code's writable connection removed them
/// when it closed).
#[test]
fn a_refused_file_in_wal_mode_gets_nothing_beside_it() {
    let data = Scratch::new("store-refused-wal");
    let dir = data.0.join("newer-wal");
    std::fs::create_dir_all(&dir).unwrap();
    {
        let c = Connection::open(database_path(&dir)).unwrap();
        c.pragma_update(None, "journal_mode", "WAL").unwrap();
        c.execute_batch(&format!(
            "PRAGMA application_id = {NURSE_APPLICATION_ID}; CREATE TABLE t (x);
             PRAGMA user_version = 7;"
        ))
        .unwrap();
    }
    for suffix in SIDECARS {
        assert!(!sidecar(&dir, suffix).exists(), "fixture left {suffix}");
    }
    let bytes = std::fs::read(database_path(&dir)).unwrap();
    let out = run_in(&dir, &["patient", "list"]);
    refused(&out, "schema version 7 is newer");
    assert!(
        std::fs::read(database_path(&dir)).unwrap() == bytes,
        "the file was changed"
    );
    for suffix in SIDECARS {
        assert!(!sidecar(&dir, suffix).exists(), "left {suffix}");
    }
}

/// A database an earlier nurse-ctl wrote (no application id, version 1, the first migration's
/// schema exactly) is still used: its patient is listed and the file is stamped as ours.
/// This guards the refusals above against refusing the users' own old files.
#[test]
fn a_database_of_an_earlier_nurse_ctl_is_adopted() {
    let data = Scratch::new("store-old");
    {
        // What an earlier nurse-ctl left: the first schema, no mark (it had none), WAL mode.
        let c = Connection::open(database_path(&data.0)).unwrap();
        c.execute_batch(common::STORE_V1_SCHEMA).unwrap();
        c.execute_batch(
            "PRAGMA user_version = 1; PRAGMA journal_mode = WAL;
             INSERT INTO patients (id, name, arm, upper_arm_mm, forearm_mm)
             VALUES ('P-old', 'Ada', 'right', 300, 367.5);",
        )
        .unwrap();
    }
    assert_eq!(header(&data.0), (0, 1));
    let list = data.json(&["patient", "list"]);
    let ids: Vec<&str> = list
        .as_array()
        .expect("a list")
        .iter()
        .map(|p| p["id"].as_str().unwrap())
        .collect();
    assert_eq!(ids, ["P-old"]);
    assert_eq!(
        header(&data.0),
        (NURSE_APPLICATION_ID, common::STORE_VERSION)
    );
}

/// `nurse-ctl args` with `dir` as its data folder, run inside a private user and mount
/// namespace after `setup` (shell commands that mount something read-only). Running as root
/// ignores permission bits; a read-only mount stops root too.
fn run_in_namespace(setup: &str, dir: &Path, args: &[&str]) -> Output {
    let script = format!("{setup} || exit 97; exec \"$0\" \"$@\"");
    let out = Command::new("unshare")
        .args(["--user", "--map-root-user", "--mount", "sh", "-c", &script])
        .arg(env!("CARGO_BIN_EXE_nurse-ctl"))
        .args(args)
        .env("NURSE_DATA_DIR", dir)
        .output()
        .expect("unshare runs");
    assert_ne!(
        out.status.code(),
        Some(97),
        "could not make the read-only mount ({setup}): {}",
        String::from_utf8_lossy(&out.stderr)
    );
    out
}

/// Shell-quotes a path for the setup commands.
fn quoted(path: &Path) -> String {
    format!("'{}'", path.display().to_string().replace('\'', "'\\''"))
}

/// Remounts `dir` (a folder or a file) read-only, seen only inside the namespace.
fn read_only_bind(path: &Path) -> String {
    let p = quoted(path);
    format!("mount --bind {p} {p} && mount -o remount,bind,ro {p}")
}

/// A data folder (or database file) nurse-ctl may not write is refused saying so, naming it,
/// and with what to do. Before, SQLite's "unable to open database file" came with the advice
/// to move a database aside that was fine, or that did not exist.
#[test]
fn a_read_only_folder_or_file_is_named_as_not_writable() {
    let data = Scratch::new("store-readonly");
    // An empty folder on a read-only file system.
    let empty = data.0.join("empty");
    std::fs::create_dir_all(&empty).unwrap();
    let tmpfs = format!("mount -t tmpfs -o ro tmpfs {}", quoted(&empty));
    for args in [&["patient", "list"][..], &["patient", "add", "P1"]] {
        let out = run_in_namespace(&tmpfs, &empty, args);
        refused(
            &out,
            &format!("the data folder {} is not writable", empty.display()),
        );
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert!(stderr.contains("fix its permissions or choose another folder with --data-dir"));
        assert!(!stderr.contains("move it aside"), "{stderr}");
    }
    // A data folder still to be made, below a read-only one.
    let below = empty.join("nurse");
    let out = run_in_namespace(&tmpfs, &below, &["session", "list"]);
    refused(
        &out,
        &format!("cannot create the data folder {}", below.display()),
    );
    assert!(String::from_utf8_lossy(&out.stderr).contains("fix the permissions"));

    // A folder with a database in it, made read-only; then the database file alone.
    let full = data.0.join("full");
    let add = run_in(&full, &["patient", "add", "P1"]);
    assert!(
        add.status.success(),
        "{}",
        String::from_utf8_lossy(&add.stderr)
    );
    let bytes = std::fs::read(database_path(&full)).unwrap();
    let out = run_in_namespace(&read_only_bind(&full), &full, &["patient", "list"]);
    refused(
        &out,
        &format!("the data folder {} is not writable", full.display()),
    );
    let file = database_path(&full);
    for args in [&["patient", "list"][..], &["patient", "add", "P2"]] {
        let out = run_in_namespace(&read_only_bind(&file), &full, args);
        refused(
            &out,
            &format!("cannot open the database {}", file.display()),
        );
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert!(stderr.contains("the file is not writable"), "{stderr}");
        assert!(stderr.contains("fix its permissions"), "{stderr}");
    }
    assert!(
        std::fs::read(&file).unwrap() == bytes,
        "the file was changed"
    );
    // Writable again, the patient is still there.
    let list = run_in(&full, &["--json", "patient", "list"]);
    assert!(String::from_utf8_lossy(&list.stdout).contains("\"P1\""));
}

/// `NURSE_DATA_DIR=''` is refused saying that the variable is empty and what to do. Before,
/// clap called it a missing `--data-dir` value, which the user had not typed.
#[test]
fn an_empty_nurse_data_dir_is_named() {
    let data = Scratch::new("store-empty-env");
    let out = data
        .command(&["patient", "list"])
        .env("NURSE_DATA_DIR", "")
        .output()
        .unwrap();
    refused(&out, "NURSE_DATA_DIR is set but empty");
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(stderr.contains("unset it"), "{stderr}");
    assert!(!stderr.contains("a value is required"), "{stderr}");

    let out = data
        .command(&["--json", "session", "list"])
        .env("NURSE_DATA_DIR", "")
        .output()
        .unwrap();
    refused(&out, "NURSE_DATA_DIR is set but empty");
    let doc: serde_json::Value = serde_json::from_slice(&out.stdout).expect("JSON on stdout");
    assert!(doc["error"].as_str().unwrap().contains("NURSE_DATA_DIR"));

    // An explicit --data-dir wins over the empty variable.
    let dir = data.0.join("given");
    let out = data
        .command(&["--data-dir", &dir.display().to_string(), "patient", "list"])
        .env("NURSE_DATA_DIR", "")
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(database_path(&dir).exists());
}
