//! Patient data on the device: private at rest whatever the umask, backed up while a run
//! writes, restored whole or not at all, exported in open formats, erased without a trace, and
//! a damaged store refused naming the backup to restore (RELIABILITY.md, "Patient data").

mod common;

use std::os::unix::fs::{MetadataExt as _, PermissionsExt as _};
use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};
use std::time::{Duration, Instant};

use common::{KillOnDrop, Scratch, one_real_time_run_at_a_time, refused, serve_on, spawn_exercise};
use rusqlite::{Connection, OpenFlags};
use serde_json::Value;

const BIN: &str = env!("CARGO_BIN_EXE_nurse-ctl");

fn mode(path: &Path) -> u32 {
    std::fs::metadata(path)
        .unwrap_or_else(|e| panic!("{}: {e}", path.display()))
        .permissions()
        .mode()
        & 0o7777
}

fn set_mode(path: &Path, mode: u32) {
    std::fs::set_permissions(path, std::fs::Permissions::from_mode(mode)).unwrap();
}

/// Every test here runs exercises or copies large files: they take turns with each other, so
/// that the one run in real time on the served device has the cores it needs.
fn turn() -> std::sync::MutexGuard<'static, ()> {
    one_real_time_run_at_a_time()
}

/// `nurse-ctl args` with data folder `dir`, under `umask 000`.
fn run_permissive(dir: &Path, args: &[&str]) -> Output {
    let out = Command::new("sh")
        .args(["-c", "umask 000 && exec \"$0\" \"$@\"", BIN])
        .args(args)
        .env("NURSE_DATA_DIR", dir)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{args:?}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    out
}

fn database(dir: &Path) -> PathBuf {
    dir.join("nurse.sqlite3")
}

fn sidecar(path: &Path, suffix: &str) -> PathBuf {
    let mut name = path.as_os_str().to_owned();
    name.push(suffix);
    PathBuf::from(name)
}

fn ids(v: &Value) -> Vec<String> {
    v.as_array()
        .unwrap()
        .iter()
        .map(|p| p["id"].as_str().unwrap().to_owned())
        .collect()
}

/// Under `umask 000` every folder nurse-ctl makes is 0700 and every file 0600: the database,
/// its `-wal` and `-shm` (seen while a second connection keeps them), the logs, the backup and
/// its journal, the export. Before, the folder was 0755 and the database 0644 under the usual
/// umask, and 0777 / 0666 under this one. A folder left wider is tightened with one notice.
#[test]
fn everything_is_private_whatever_the_umask() {
    let _turn = turn();
    let s = Scratch::new("private-umask");
    let dir = s.0.join("data");
    run_permissive(&dir, &["patient", "add", "P1"]);
    // A connection kept open keeps the -wal and -shm after nurse-ctl ends.
    let keep = Connection::open(database(&dir)).unwrap();
    keep.query_row("SELECT count(*) FROM patients", [], |_| Ok(()))
        .unwrap();
    run_permissive(&dir, &["exercise", "run", "circle", "--patient", "P1"]);
    let backup = s.0.join("b.sqlite3");
    run_permissive(&dir, &["backup", backup.to_str().unwrap(), "--with-logs"]);
    let export = s.0.join("export");
    run_permissive(
        &dir,
        &["patient", "export", "P1", "--out", export.to_str().unwrap()],
    );
    assert_eq!(mode(&dir), 0o700);
    assert_eq!(mode(&dir.join("logs")), 0o700);
    for file in [
        database(&dir),
        sidecar(&database(&dir), "-wal"),
        sidecar(&database(&dir), "-shm"),
        dir.join("backups.tsv"),
        backup.clone(),
    ] {
        assert_eq!(mode(&file), 0o600, "{}", file.display());
    }
    let logs: Vec<_> = std::fs::read_dir(dir.join("logs"))
        .unwrap()
        .flatten()
        .collect();
    assert_eq!(logs.len(), 1);
    assert_eq!(mode(&logs[0].path()), 0o600);
    // `--with-logs`: the logs copied, byte for byte, into a private FILE.logs.
    let copied = s.0.join("b.sqlite3.logs").join(logs[0].file_name());
    assert_eq!(mode(&s.0.join("b.sqlite3.logs")), 0o700);
    assert_eq!(mode(&copied), 0o600);
    assert!(std::fs::read(&copied).unwrap() == std::fs::read(logs[0].path()).unwrap());
    assert_eq!(mode(&export), 0o700);
    assert_eq!(mode(&export.join("logs")), 0o700);
    for file in ["patient.json", "sessions.csv", "prescriptions.csv"] {
        assert_eq!(mode(&export.join(file)), 0o600, "{file}");
    }
    drop(keep);

    // Left wider by hand (or an earlier nurse-ctl): tightened, said once in one line.
    set_mode(&dir, 0o755);
    set_mode(&database(&dir), 0o644);
    set_mode(&logs[0].path(), 0o644);
    let out = run_permissive(&dir, &["patient", "list"]);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(stderr.lines().count(), 1, "{stderr}");
    assert!(
        stderr.contains(&format!(
            "{} was open to other accounts (0755): made it 0700",
            dir.display()
        )),
        "{stderr}"
    );
    assert!(stderr.contains("and 2 more"), "{stderr}");
    assert_eq!(
        (mode(&dir), mode(&database(&dir)), mode(&logs[0].path())),
        (0o700, 0o600, 0o600)
    );
    let again = run_permissive(&dir, &["patient", "list"]);
    assert!(
        again.stderr.is_empty(),
        "{}",
        String::from_utf8_lossy(&again.stderr)
    );
}

/// A data folder owned by another account is refused (exit 2, nothing written): its owner
/// could read what nurse-ctl put there. Needs root to give the folder away.
#[test]
fn a_folder_of_another_account_is_refused() {
    let _turn = turn();
    if nix_uid() != 0 {
        eprintln!("skipped: giving a folder to another account needs root");
        return;
    }
    let s = Scratch::new("private-owner");
    let dir = s.0.join("theirs");
    std::fs::create_dir(&dir).unwrap();
    set_mode(&dir, 0o700);
    std::os::unix::fs::chown(&dir, Some(65534), Some(65534)).unwrap();
    let out = s
        .command(&["patient", "list"])
        .env("NURSE_DATA_DIR", &dir)
        .output()
        .unwrap();
    refused(&out, "belongs to another account (uid 65534");
    assert_eq!(
        std::fs::read_dir(&dir).unwrap().count(),
        0,
        "something was written"
    );
    assert_eq!(std::fs::metadata(&dir).unwrap().uid(), 65534);
}

fn nix_uid() -> u32 {
    std::fs::metadata("/proc/self").map_or(u32::MAX, |m| m.uid())
}

/// Sessions that had ended, read straight from a database file.
fn finished_sessions(db: &Path) -> Vec<i64> {
    let c = Connection::open_with_flags(db, OpenFlags::SQLITE_OPEN_READ_ONLY).unwrap();
    let ok: String = c.query_row("PRAGMA quick_check", [], |r| r.get(0)).unwrap();
    assert_eq!(ok, "ok", "{}", db.display());
    c.prepare("SELECT id FROM sessions WHERE stopped != 'running' ORDER BY id")
        .unwrap()
        .query_map([], |r| r.get(0))
        .unwrap()
        .collect::<Result<_, _>>()
        .unwrap()
}

/// Backups taken again and again while an exercise runs in real time on the served device
/// (its session row written at the start, its end at the finish): each copy is a whole
/// database, holds every session that had finished when it was taken, and restores into a
/// new data folder that nurse-ctl opens. Meanwhile `restore` and `patient delete` are refused.
#[test]
fn a_backup_taken_during_a_run_holds_every_finished_session() {
    let _turn = turn();
    let s = Scratch::new("backup-during-run");
    s.json(&["patient", "add", "P1"]);
    for _ in 0..2 {
        s.json(&["exercise", "run", "shoulder", "--patient", "P1"]);
    }
    let link = s.0.join("nurse.pty");
    let server = serve_on(&s, &link);
    let run = spawn_exercise(&s, &link, "circle");
    let mut taken = Vec::new();
    // Backups go outside the data folder, which refuses them.
    let kept = Scratch::new("backup-during-run-copies");
    let deadline = Instant::now() + Duration::from_secs(60);
    let mut during_run = 0;
    for i in 0.. {
        let finished_before = finished_sessions(&database(&s.0)).len();
        let file = kept.0.join(format!("backup-{i}.sqlite3"));
        let v = s.json(&["backup", file.to_str().unwrap()]);
        assert_eq!(v["file"], file.to_str().unwrap());
        let sessions = v["sessions"].as_u64().unwrap();
        if sessions == 3 && finished_sessions(&file).len() == 2 {
            during_run += 1; // the running session's row is in, unfinished
            if during_run == 1 {
                // The run, seconds from its end, holds the run lock: neither a restore nor an
                // erasure may pull the store from under it.
                refused(&s.run(&["restore", file.to_str().unwrap()]), "is under way");
                refused(
                    &s.run(&["patient", "delete", "P1", "--confirm", "P1"]),
                    "is under way",
                );
            }
        }
        taken.push((file, finished_before));
        if during_run >= 3 || Instant::now() > deadline {
            break;
        }
        std::thread::sleep(Duration::from_millis(500));
    }
    let out = run.wait_with_output().unwrap();
    // Completed, or stopped on a fault after a safe stop: a real-time run on a loaded machine
    // can trip over-current (RELIABILITY.md, late cycles); its session ends either way, which
    // is what the backups are about.
    assert!(
        matches!(out.status.code(), Some(0 | 1)),
        "the run failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert_eq!(
        finished_sessions(&database(&s.0)).len(),
        3,
        "the run's session did not end"
    );
    drop(server);
    assert!(
        during_run >= 1,
        "no backup was taken while the run was under way"
    );
    for (file, finished_before) in &taken {
        let finished = finished_sessions(file);
        assert!(
            finished.len() >= *finished_before,
            "{}: {finished:?}",
            file.display()
        );
    }
    // The last copy restores into a new data folder, which opens and lists its history.
    let (last, _) = taken.last().unwrap();
    let fresh = Scratch::new("backup-during-run-restored");
    fresh.json(&["restore", last.to_str().unwrap()]);
    let history = fresh.json(&["session", "list"]);
    assert!(history.as_array().unwrap().len() >= 2, "{history}");
}

/// A store made with patient P1 and one backup of it, in `s`; returns the backup's path, in
/// a folder of its own outside the data folder (which refuses backups), removed with it.
fn store_with_backup(s: &Scratch) -> (Scratch, PathBuf) {
    s.json(&["patient", "add", "P1", "--name", "Ada Lovelace"]);
    let kept = Scratch::new(&format!(
        "{}-backups",
        s.0.file_name().unwrap().to_string_lossy()
    ));
    let backup = kept.0.join("backup.sqlite3");
    s.json(&["backup", backup.to_str().unwrap()]);
    (kept, backup)
}

/// A truncated database is refused by every command (exit 2, one line), left byte for byte as
/// found, and the refusal names the newest backup that restores, which then brings the
/// patient back; the damaged file is kept beside it. Before, the refusal said only "database
/// disk image is malformed ... move it aside", and there was no backup to name.
#[test]
fn a_truncated_database_is_refused_naming_the_backup() {
    let _turn = turn();
    let s = Scratch::new("truncated");
    let (_kept, backup) = store_with_backup(&s);
    for i in 0..40 {
        s.json(&[
            "patient",
            "add",
            &format!("Q{i}"),
            "--notes",
            &"x".repeat(2000),
        ]);
    }
    let db = database(&s.0);
    let whole = std::fs::read(&db).unwrap();
    assert!(!sidecar(&db, "-wal").exists());
    for keep in [whole.len() / 2, 50] {
        std::fs::write(&db, &whole[..keep]).unwrap();
        for args in [
            &["patient", "list"][..],
            &["session", "list"],
            &["patient", "add", "P9"],
        ] {
            let out = s.run(args);
            refused(&out, "it is damaged");
            let stderr = String::from_utf8_lossy(&out.stderr);
            let absolute = std::path::absolute(&backup).unwrap();
            assert!(
                stderr.contains(&format!("nurse-ctl restore '{}'", absolute.display())),
                "{keep} bytes, {args:?}: {stderr}"
            );
            assert!(
                std::fs::read(&db).unwrap() == whole[..keep],
                "the file was changed"
            );
        }
    }
    let restored = s.json(&["restore", backup.to_str().unwrap()]);
    let kept = PathBuf::from(restored["previous_kept_as"].as_str().unwrap());
    assert_eq!(
        std::fs::read(&kept).unwrap(),
        whole[..50],
        "the damaged file is kept"
    );
    assert_eq!(ids(&s.json(&["patient", "list"])), ["P1"]);
}

/// `restore` refuses, with the reason and the store untouched, a file that is not a backup of
/// this store: text, an empty file, an empty database, another program's, a newer schema, a
/// damaged copy, a folder, a missing file.
#[test]
fn restore_refuses_what_is_not_a_backup() {
    let _turn = turn();
    let s = Scratch::new("restore-refused");
    let (_kept, backup) = store_with_backup(&s);
    s.json(&["patient", "add", "P2"]);
    let db = database(&s.0);
    let before = std::fs::read(&db).unwrap();
    let file = |name: &str| s.0.join(name);
    std::fs::write(file("notes.txt"), "a patient database").unwrap();
    std::fs::write(file("empty"), "").unwrap();
    Connection::open(file("blank.sqlite3"))
        .unwrap()
        .execute_batch("PRAGMA user_version = 0; VACUUM;")
        .unwrap();
    Connection::open(file("photos.sqlite3"))
        .unwrap()
        .execute_batch("CREATE TABLE photos (jpeg BLOB);")
        .unwrap();
    std::fs::copy(&backup, file("newer.sqlite3")).unwrap();
    Connection::open(file("newer.sqlite3"))
        .unwrap()
        .execute_batch("PRAGMA user_version = 99;")
        .unwrap();
    let bytes = std::fs::read(&backup).unwrap();
    let mut damaged = bytes.clone();
    // Page 2 (pages are 4096 bytes): the root of the first table.
    for b in &mut damaged[4096..4196] {
        *b = 0x5a;
    }
    std::fs::write(file("damaged.sqlite3"), &damaged).unwrap();
    std::fs::create_dir(file("folder")).unwrap();
    let cases = [
        ("notes.txt", "not a backup of a nurse-ctl store"),
        ("empty", "it is empty"),
        ("blank.sqlite3", "without nurse-ctl's tables"),
        ("photos.sqlite3", "not a nurse-ctl database"),
        ("newer.sqlite3", "schema version 99 is newer"),
        ("damaged.sqlite3", "it is damaged"),
        ("folder", "not a regular file"),
        ("missing", "cannot read it"),
    ];
    for (name, needle) in cases {
        let out = s.run(&["restore", file(name).to_str().unwrap()]);
        refused(&out, needle);
        assert!(
            std::fs::read(&db).unwrap() == before,
            "{name}: the store was changed"
        );
    }
    assert_eq!(ids(&s.json(&["patient", "list"])), ["P1", "P2"]);
}

/// A restore killed with SIGKILL at any moment leaves a store that opens: the old one whole
/// (when killed while the copy is written aside) or the restored one whole, never a mix.
#[test]
fn a_restore_killed_midway_leaves_a_store_that_opens() {
    let _turn = turn();
    let s = Scratch::new("restore-killed");
    // A backup big enough that copying it takes a while: one large recording.
    s.json(&["patient", "add", "NEW"]);
    {
        let c = Connection::open(database(&s.0)).unwrap();
        let samples: Vec<Value> = (0..400_000)
            .map(|i| serde_json::json!({"t_s": f64::from(i) * 0.01, "theta1_rad": 2.0, "theta2_rad": 1.0}))
            .collect();
        c.execute(
            "INSERT INTO recordings (name, patient_id, duration_s, samples_json) VALUES ('big', 'NEW', 4000, ?1)",
            [serde_json::to_string(&samples).unwrap()],
        )
        .unwrap();
    }
    let kept = Scratch::new("restore-killed-copies");
    let backup = kept.0.join("big.sqlite3");
    s.json(&["backup", backup.to_str().unwrap()]);
    let mut saw_old_after_kill = false;
    for delay_ms in [None, Some(0), Some(5), Some(20), Some(60)] {
        // The store to be replaced: OLD only.
        let _ = std::fs::remove_file(database(&s.0));
        s.json(&["patient", "add", "OLD"]);
        let mut child = KillOnDrop(
            s.command(&["restore", backup.to_str().unwrap()])
                .stdout(Stdio::null())
                .stderr(Stdio::null())
                .spawn()
                .unwrap(),
        );
        match delay_ms {
            // Killed once its copy aside has appeared: mid-copy.
            None => {
                let deadline = Instant::now() + Duration::from_secs(20);
                while !std::fs::read_dir(&s.0)
                    .unwrap()
                    .flatten()
                    .any(|e| e.file_name().to_string_lossy().contains(".restoring-"))
                {
                    assert!(Instant::now() < deadline, "no copy aside appeared");
                    assert!(child.0.try_wait().unwrap().is_none(), "restore ended first");
                    std::thread::yield_now();
                }
            }
            Some(ms) => std::thread::sleep(Duration::from_millis(ms)),
        }
        let _ = child.0.kill();
        let _ = child.0.wait();
        let list = s.json(&["patient", "list"]);
        match ids(&list).as_slice() {
            [only] if only == "OLD" => saw_old_after_kill = true,
            [only] if only == "NEW" => {}
            other => panic!("killed after {delay_ms:?} ms: {other:?}"),
        }
        // Whichever it is, it is whole.
        let c = Connection::open(database(&s.0)).unwrap();
        let ok: String = c
            .query_row("PRAGMA integrity_check", [], |r| r.get(0))
            .unwrap();
        assert_eq!(ok, "ok");
    }
    assert!(saw_old_after_kill, "no kill landed before the rename");
    // A later restore clears what a killed one left aside.
    s.json(&["restore", backup.to_str().unwrap()]);
    assert!(
        !std::fs::read_dir(&s.0)
            .unwrap()
            .flatten()
            .any(|e| e.file_name().to_string_lossy().contains(".restoring-")),
        "a copy aside was left"
    );
}

/// Everything of a patient, in open formats: JSON with the profile, prescriptions and every
/// session with its result, CSV files that a spreadsheet reads, and the MCAP logs as recorded.
#[test]
fn a_patient_export_holds_their_sessions_prescriptions_and_logs() {
    let _turn = turn();
    let s = Scratch::new("export");
    s.json(&["patient", "add", "P1", "--name", "Ada Lovelace"]);
    s.json(&["patient", "add", "P2"]);
    s.json(&["patient", "prescribe", "P1", "circle", "--scale", "0.8"]);
    s.json(&["exercise", "run", "circle", "--patient", "P1"]);
    s.json(&["exercise", "run", "shoulder", "--patient", "P2"]);
    let elsewhere = Scratch::new("export-out");
    let out = elsewhere.0.join("export-P1");
    let v = s.json(&["patient", "export", "P1", "--out", out.to_str().unwrap()]);
    assert_eq!(
        (v["sessions"].as_u64(), v["logs"].as_u64()),
        (Some(1), Some(1))
    );
    let doc: Value =
        serde_json::from_slice(&std::fs::read(out.join("patient.json")).unwrap()).unwrap();
    assert_eq!(doc["patient"]["name"], "Ada Lovelace");
    assert_eq!(doc["prescriptions"][0]["scale"], 0.8);
    let sessions = doc["sessions"].as_array().unwrap();
    assert_eq!(sessions.len(), 1, "only P1's: {doc}");
    assert_eq!(sessions[0]["exercise"], "circle");
    assert_eq!(sessions[0]["result"]["stopped"], "completed");
    let log = out.join(sessions[0]["log_file"].as_str().unwrap());
    let bytes = std::fs::read(&log).unwrap();
    assert!(
        mcap::MessageStream::new(&bytes).unwrap().count() > 100,
        "{}",
        log.display()
    );
    let csv = std::fs::read_to_string(out.join("sessions.csv")).unwrap();
    let mut lines = csv.lines();
    assert!(
        lines
            .next()
            .unwrap()
            .starts_with("id,exercise,started_at,ended_at,stopped")
    );
    assert!(lines.next().unwrap().contains(",circle,"));
    assert_eq!(lines.next(), None);
    let csv = std::fs::read_to_string(out.join("prescriptions.csv")).unwrap();
    assert!(csv.lines().nth(1).unwrap().contains("circle,0.8"), "{csv}");

    refused(
        &s.run(&["patient", "export", "P1", "--out", out.to_str().unwrap()]),
        "exists already",
    );
    refused(
        &s.run(&[
            "patient",
            "export",
            "P9",
            "--out",
            elsewhere.0.join("x").to_str().unwrap(),
        ]),
        "patient 'P9' does not exist",
    );
    assert!(!elsewhere.0.join("x").exists());
}

/// Whether `needle` occurs anywhere in `bytes`.
fn holds(bytes: &[u8], needle: &str) -> bool {
    bytes.windows(needle.len()).any(|w| w == needle.as_bytes())
}

/// `patient delete` removes every row and log of the patient, keeps the others' history, and
/// leaves no byte of their id, name or notes in the database file or its `-wal` (kept by a
/// second connection, as during a `session list`). The run log of a session is pseudonymous:
/// the patient's id and the session number in its metadata, no name or notes anywhere.
#[test]
fn a_deleted_patient_leaves_no_trace_in_the_files() {
    let _turn = turn();
    let s = Scratch::new("delete");
    let (id, name, notes) = ("ERASEME7", "Zebulon Quixote", "allergic to latex");
    s.json(&["patient", "add", id, "--name", name, "--notes", notes]);
    s.json(&["patient", "add", "KEEP1", "--name", "Bea"]);
    s.json(&["patient", "prescribe", id, "circle"]);
    let erased_run = s.json(&["exercise", "run", "circle", "--patient", id]);
    let kept_run = s.json(&["exercise", "run", "shoulder", "--patient", "KEEP1"]);
    let erased_log = PathBuf::from(erased_run["log"].as_str().unwrap());
    // The log: the session and the patient's id in its `session` metadata, and no name or
    // notes in any metadata or message.
    let log_bytes = std::fs::read(&erased_log).unwrap();
    let mut session = None;
    for record in mcap::read::LinearReader::new(&log_bytes).unwrap() {
        if let mcap::records::Record::Metadata(m) = record.unwrap() {
            for value in m.metadata.values() {
                assert!(
                    !value.contains("Zebulon") && !value.contains("latex"),
                    "{value}"
                );
            }
            if m.name == "session" {
                session = Some(m.metadata);
            }
        }
    }
    let session = session.expect("a session metadata record");
    assert_eq!(session["patient"], id);
    assert_eq!(session["session"], erased_run["session"].to_string());
    assert_eq!(session.len(), 2, "{session:?}");
    for message in mcap::MessageStream::new(&log_bytes).unwrap() {
        let data = message.unwrap().data;
        assert!(!holds(&data, "Zebulon") && !holds(&data, "latex"));
    }

    let db = database(&s.0);
    let reader = Connection::open(&db).unwrap(); // keeps the -wal after each command
    reader
        .query_row("SELECT count(*) FROM patients", [], |_| Ok(()))
        .unwrap();
    let before = std::fs::read(&db).unwrap();
    assert!(holds(&before, name) || holds(&std::fs::read(sidecar(&db, "-wal")).unwrap(), name));

    refused(
        &s.run(&["patient", "delete", id, "--confirm", "KEEP1"]),
        "is not the patient's id",
    );
    let v = s.json(&["patient", "delete", id, "--confirm", id]);
    assert_eq!(
        (v["sessions"].as_u64(), v["prescriptions"].as_u64()),
        (Some(1), Some(1))
    );
    assert_eq!(v["wal_emptied"], true);
    assert!(!erased_log.exists(), "their log is left");
    assert!(PathBuf::from(kept_run["log"].as_str().unwrap()).exists());
    assert!(sidecar(&db, "-wal").exists(), "the reader keeps the -wal");
    for file in [db.clone(), sidecar(&db, "-wal")] {
        let bytes = std::fs::read(&file).unwrap();
        for needle in [id, name, notes] {
            assert!(
                !holds(&bytes, needle),
                "{needle:?} is left in {}",
                file.display()
            );
        }
    }
    drop(reader);
    assert_eq!(ids(&s.json(&["patient", "list"])), ["KEEP1"]);
    let history = s.json(&["session", "list"]);
    assert_eq!(history.as_array().unwrap().len(), 1);
    assert_eq!(history[0]["patient_id"], "KEEP1");
    refused(
        &s.run(&["patient", "delete", id, "--confirm", id]),
        "does not exist",
    );
}
