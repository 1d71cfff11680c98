//! `nurse-ctl sync` against a throwaway PostgreSQL cluster (`tests/cluster`): a device's store
//! pushed to the clinic and the clinic's prescriptions pulled, through every fault of issue 16
//! (the server killed mid-sync, the connection cut, the device killed, the same push twice, a
//! revoked credential, another device's patient) and the bad input (a malformed URL, a wrong
//! password, a clinic schema too old or too new, a store of an older nurse-ctl). After each:
//! nothing lost, nothing duplicated (the clinic's rows counted against the store's), one clear
//! line, and the next sync completes.

mod cluster;
mod common;

use std::path::PathBuf;
use std::process::Output;
use std::sync::{Arc, RwLock};
use std::time::{Duration, Instant};

use cluster::Cluster;
use common::{Scratch, refused};
use nurse_store::{Arm, Patient, RepetitionFigures, SessionEnd, SessionStart, Store};
use postgres::Client;
use serde_json::Value;

/// Tests share the cluster; the one that kills the server takes it for itself.
static CLUSTER_USE: RwLock<()> = RwLock::new(());

fn shared_use() -> std::sync::RwLockReadGuard<'static, ()> {
    CLUSTER_USE
        .read()
        .unwrap_or_else(std::sync::PoisonError::into_inner)
}

/// A clinic database with one registered device, and that device's data folder.
struct Device {
    cluster: Arc<Cluster>,
    db: String,
    scratch: Scratch,
    role: String,
    password: String,
}

impl Device {
    fn new(name: &str) -> Self {
        let cluster = cluster::shared();
        let db = cluster.new_database(&format!("sync_{name}"));
        let scratch = Scratch::new(&format!("sync-{name}"));
        let admin_url = cluster.admin_url(&db);
        let clinic = |args: &[&str]| {
            let out = scratch
                .command(&[&["--json", "clinic"][..], args].concat())
                .env("NURSE_CLINIC_DB", &admin_url)
                .output()
                .unwrap();
            common::json_of(args, &out)
        };
        clinic(&["init"]);
        // Roles are the cluster's: each test's device has a name of its own.
        let credential = clinic(&["add-device", name]);
        Self {
            role: credential["role"].as_str().unwrap().to_owned(),
            password: credential["password"].as_str().unwrap().to_owned(),
            cluster,
            db,
            scratch,
        }
    }

    /// Another device of the same clinic: its role and password.
    fn another(&self, name: &str) -> (String, String) {
        let out = self
            .scratch
            .command(&["--json", "clinic", "add-device", name])
            .env("NURSE_CLINIC_DB", self.cluster.admin_url(&self.db))
            .output()
            .unwrap();
        let c = common::json_of(&["add-device"], &out);
        (
            c["role"].as_str().unwrap().to_owned(),
            c["password"].as_str().unwrap().to_owned(),
        )
    }

    fn url(&self) -> String {
        self.cluster.url(&self.role, &self.password, &self.db)
    }

    /// `nurse-ctl --json sync` with this device's URL in the environment, not yet run.
    fn sync_command(&self) -> std::process::Command {
        let mut c = self.scratch.command(&["--json", "sync"]);
        c.env("NURSE_CLINIC_URL", self.url());
        c
    }

    fn sync(&self) -> Output {
        self.sync_command().output().unwrap()
    }

    /// A sync that must succeed, and its summary.
    fn synced(&self) -> Value {
        common::json_of(&["sync"], &self.sync())
    }

    fn database(&self) -> PathBuf {
        self.scratch.0.join("nurse.sqlite3")
    }

    fn store(&self) -> Store {
        Store::open(&self.database()).unwrap()
    }

    fn admin(&self) -> Client {
        self.cluster.admin(&self.db)
    }

    /// Session `id` made one the clinic's rules reject (its RMS error infinite: SQLite keeps
    /// 9e999 as +Infinity): the store's connection and the session's UUID.
    fn rejected_session(&self, id: i64) -> (rusqlite::Connection, String) {
        let store = rusqlite::Connection::open(self.database()).unwrap();
        store
            .execute(
                "UPDATE sessions SET rms_error_mm = 9e999 WHERE id = ?1",
                [id],
            )
            .unwrap();
        let uuid: String = store
            .query_row("SELECT uuid FROM sessions WHERE id = ?1", [id], |r| {
                r.get(0)
            })
            .unwrap();
        (store, uuid)
    }

    /// Patients and `n` ended sessions of two repetitions each, with a log of `log_bytes`.
    fn fill(&self, patients: &[&str], n: usize, log_bytes: usize) {
        let store = self.store();
        for id in patients {
            store.add_patient(&patient(id)).unwrap();
        }
        use std::os::unix::fs::PermissionsExt as _;
        let logs = self.scratch.0.join("logs");
        std::fs::create_dir_all(&logs).unwrap();
        // Private, as nurse-ctl keeps patient data (a wider one is tightened with a notice).
        std::fs::set_permissions(&logs, std::fs::Permissions::from_mode(0o700)).unwrap();
        for i in 0..n {
            let log = logs.join(format!("{i}.mcap"));
            std::fs::write(&log, vec![(i % 251) as u8; log_bytes]).unwrap();
            std::fs::set_permissions(&log, std::fs::Permissions::from_mode(0o600)).unwrap();
            let id = store
                .begin_session(&SessionStart {
                    patient_id: Some(patients[i % patients.len()].to_owned()),
                    exercise: "circle".into(),
                    log_path: Some(log.display().to_string()),
                })
                .unwrap();
            store.end_session(id, &ended()).unwrap();
        }
    }
}

fn patient(id: &str) -> Patient {
    Patient {
        id: id.into(),
        name: "Not for the clinic".into(),
        arm: Arm::Right,
        upper_arm_mm: 300.0,
        forearm_mm: 367.5,
        notes: "private notes".into(),
        created_at: String::new(),
    }
}

fn ended() -> SessionEnd {
    let rep = |repetition| RepetitionFigures {
        repetition,
        duration_s: 10.0,
        rms_error_mm: 0.25 * f64::from(repetition),
        max_error_mm: 1.0,
    };
    SessionEnd {
        stopped: "completed",
        reason: None,
        rms_error_mm: Some(0.4),
        max_error_mm: Some(1.0),
        summary_json: Some(
            r#"{"duration_s": 20.0, "planned_s": 20.0, "samples": 1000, "stopped": "completed"}"#
                .into(),
        ),
        repetitions: vec![rep(1), rep(2)],
    }
}

fn scalar(client: &mut Client, sql: &str) -> i64 {
    client.query_one(sql, &[]).unwrap().get(0)
}

/// The clinic holds exactly the store's sessions (by UUID, each once), their repetitions and
/// patients, in the store's order, and the outbox is empty.
fn in_step(device: &Device) {
    let store = device.store();
    let local = store.sessions(None).unwrap();
    let mut admin = device.admin();
    let rows = admin
        .query(
            "SELECT s.id::text, s.device_seq FROM clinic.sessions s
             JOIN clinic.devices d ON d.id = s.device_id WHERE d.role_name = $1
             ORDER BY s.device_seq",
            &[&device.role],
        )
        .unwrap();
    let clinic: Vec<(String, i64)> = rows.iter().map(|r| (r.get(0), r.get(1))).collect();
    let mine: Vec<(String, i64)> = local
        .iter()
        .map(|s| {
            let s = store.session_to_sync(s.id).unwrap();
            (s.uuid, s.device_seq.expect("acknowledged with its number"))
        })
        .collect();
    assert_eq!(clinic.len(), local.len(), "each session once at the clinic");
    assert_eq!(
        clinic, mine,
        "the same sessions, numbered in the device's order"
    );
    let mut mine_only = |table: &str| -> i64 {
        admin
            .query_one(
                &format!(
                    "SELECT count(*) FROM clinic.{table} t
                     JOIN clinic.devices d ON d.id = t.device_id WHERE d.role_name = $1"
                ),
                &[&device.role],
            )
            .unwrap()
            .get(0)
    };
    let repetitions: usize = local
        .iter()
        .map(|s| store.session_to_sync(s.id).unwrap().repetitions.len())
        .sum();
    assert_eq!(mine_only("session_repetitions"), repetitions as i64);
    assert_eq!(
        mine_only("patients"),
        store.patients().unwrap().len() as i64
    );
    assert!(store.outbox().unwrap().is_empty(), "the outbox is empty");
}

/// Waits until the clinic has at least `n` sessions (the sync is under way).
fn wait_for_sessions(device: &Device, n: i64) {
    let mut admin = device.admin();
    let start = Instant::now();
    while scalar(&mut admin, "SELECT count(*) FROM clinic.sessions") < n {
        assert!(
            start.elapsed() < Duration::from_secs(60),
            "the sync did not get going"
        );
        std::thread::sleep(Duration::from_millis(10));
    }
}

fn one_line(out: &Output) -> String {
    let stderr = String::from_utf8_lossy(&out.stderr).into_owned();
    assert_eq!(stderr.trim_end().lines().count(), 1, "one line: {stderr}");
    stderr
}

#[test]
fn a_sync_pushes_each_record_once_and_pulls_the_prescriptions() {
    let _use = shared_use();
    let device = Device::new("once");
    device.fill(&["P1", "P2"], 6, 2048);
    // One log over the limit of the configuration: the session goes, its log does not.
    std::fs::write(
        device.scratch.0.join("logs/5.mcap"),
        vec![0u8; 2 * 1024 * 1024],
    )
    .unwrap();
    let config = device.scratch.0.join("device.toml");
    std::fs::write(&config, "[clinic]\nlog_limit_mib = 1\n").unwrap();
    let run = |cmd: &mut std::process::Command| {
        common::json_of(
            &["sync"],
            &cmd.arg("--config").arg(&config).output().unwrap(),
        )
    };
    let first = run(&mut device.sync_command());
    assert_eq!(first["pushed_patients"], 2);
    assert_eq!(first["pushed_sessions"], 6);
    assert_eq!(first["logs_sent"], 5);
    assert_eq!(first["logs_over_limit"], 1);
    assert_eq!(first["outbox_left"], 0);
    in_step(&device);
    let mut admin = device.admin();
    // Nothing but the pseudonym and the arm's figures leaves the device.
    let leaked = scalar(
        &mut admin,
        "SELECT count(*) FROM clinic.patients p WHERE row_to_json(p)::text LIKE '%private%'
            OR row_to_json(p)::text LIKE '%Not for%'",
    );
    assert_eq!(leaked, 0);
    let samples = scalar(&mut admin, "SELECT min(samples) FROM clinic.sessions");
    assert_eq!(samples, 1000);

    // The same push twice: everything is at the clinic already, nothing is written.
    {
        let store = device.store();
        let conn = rusqlite::Connection::open(device.database()).unwrap();
        conn.execute_batch(
            "INSERT INTO outbox (session_id) SELECT id FROM sessions;
             INSERT INTO outbox (patient_id) SELECT id FROM patients;",
        )
        .unwrap();
        assert_eq!(store.outbox().unwrap().len(), 8);
    }
    let again = run(&mut device.sync_command());
    assert_eq!(
        (again["pushed_sessions"].as_i64(), again["skipped"].as_i64()),
        (Some(0), Some(8))
    );
    in_step(&device);

    // The therapist prescribes; the device pulls it into its store, and never pushes it back.
    admin
        .batch_execute(
            "CREATE ROLE dr_once LOGIN PASSWORD 'therapist-test' IN ROLE nurse_therapist",
        )
        .unwrap();
    let mut therapist = device
        .cluster
        .connect("dr_once", "therapist-test", &device.db);
    therapist
        .execute(
            "INSERT INTO clinic.prescriptions (patient_id, exercise, scale, repetitions)
             SELECT id, 'figure-eight', 0.8, 4 FROM clinic.patients WHERE pseudonym = 'P2'",
            &[],
        )
        .unwrap();
    let pulled = run(&mut device.sync_command());
    assert_eq!(pulled["pulled"]["written"], 1);
    let rx = device
        .store()
        .latest_prescription("P2", "figure-eight")
        .unwrap()
        .expect("the clinic's prescription on the device");
    assert_eq!((rx.dose.scale(), rx.dose.repetitions()), (0.8, 4));
    assert!(device.store().outbox().unwrap().is_empty());
    let quiet = run(&mut device.sync_command());
    assert_eq!(quiet["pulled"]["written"], 0);
}

/// The server killed with `pg_ctl stop -m immediate` while a sync of many sessions runs: the
/// sync ends in one line (exit 1), and once the server is back the next sync completes with
/// each session once.
#[test]
fn postgresql_killed_mid_sync_loses_and_duplicates_nothing() {
    let _alone = CLUSTER_USE
        .write()
        .unwrap_or_else(std::sync::PoisonError::into_inner);
    let device = Device::new("killed");
    device.fill(&["P1"], 300, 256 * 1024);
    let child = device
        .sync_command()
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    wait_for_sessions(&device, 10);
    device.cluster.kill_server();
    let out = child.wait_with_output().unwrap();
    device.cluster.restart();
    assert_eq!(out.status.code(), Some(1), "the sync was cut");
    let line = one_line(&out);
    assert!(line.contains("run nurse-ctl sync again"), "{line}");
    let left = device.store().outbox().unwrap().len();
    assert!(left > 0 && left < 301, "{left} left in the outbox");
    let resumed = device.synced();
    assert_eq!(resumed["outbox_left"], 0);
    in_step(&device);
}

/// The connection cut by the server (the backend terminated) mid-sync.
#[test]
fn a_connection_cut_mid_sync_loses_and_duplicates_nothing() {
    let _use = shared_use();
    let device = Device::new("cut");
    device.fill(&["P1", "P2"], 200, 256 * 1024);
    let child = device
        .sync_command()
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    wait_for_sessions(&device, 10);
    let cut = scalar(
        &mut device.admin(),
        &format!(
            "SELECT count(pg_terminate_backend(pid)) FROM pg_stat_activity WHERE usename = '{}'",
            device.role
        ),
    );
    let out = child.wait_with_output().unwrap();
    assert_eq!(cut, 1, "one connection of the device's");
    assert_eq!(out.status.code(), Some(1));
    let line = one_line(&out);
    assert!(line.contains("run nurse-ctl sync again"), "{line}");
    device.synced();
    in_step(&device);
}

/// The device's process SIGKILLed mid-sync.
#[test]
fn the_device_killed_mid_sync_loses_and_duplicates_nothing() {
    let _use = shared_use();
    let device = Device::new("sigkill");
    device.fill(&["P1"], 200, 256 * 1024);
    let mut child = device
        .sync_command()
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::null())
        .spawn()
        .unwrap();
    wait_for_sessions(&device, 10);
    child.kill().unwrap();
    let status = child.wait().unwrap();
    assert!(!status.success());
    assert!(!device.store().outbox().unwrap().is_empty());
    device.synced();
    in_step(&device);
}

/// A revoked credential: one line, exit 2, nothing written; the records wait in the outbox.
#[test]
fn a_revoked_credential_is_refused_and_the_outbox_kept() {
    let _use = shared_use();
    let device = Device::new("revoked");
    device.fill(&["P1"], 2, 100);
    device.synced();
    device.fill(&["P2"], 1, 100);
    let out = device
        .scratch
        .command(&["clinic", "revoke-device", "revoked"])
        .env("NURSE_CLINIC_DB", device.cluster.admin_url(&device.db))
        .output()
        .unwrap();
    assert!(out.status.success());
    let out = device.sync();
    refused(&out, "revoked");
    assert!(!String::from_utf8_lossy(&out.stderr).contains(&device.password));
    let mut admin = device.admin();
    assert_eq!(
        scalar(&mut admin, "SELECT count(*) FROM clinic.sessions"),
        2
    );
    assert_eq!(device.store().outbox().unwrap().len(), 2);
}

/// A store whose patient has another device's record id: that patient and its sessions are
/// refused (one line, exit 2, the other device's row untouched), the rest is synced, and once
/// the id is the device's own the next sync completes.
#[test]
fn a_device_reaching_for_another_devices_patient_is_refused() {
    let _use = shared_use();
    let device = Device::new("reach");
    let (other_role, other_password) = device.another("reach-neighbour");
    let mut other = device
        .cluster
        .connect(&other_role, &other_password, &device.db);
    let theirs = uuid::Uuid::new_v4();
    nurse_clinic::push::push_patient(
        &mut other,
        &nurse_clinic::push::PatientRecord {
            id: theirs,
            pseudonym: "N1".into(),
            arm: "left".into(),
            upper_arm_mm: 280.0,
            forearm_mm: 330.0,
        },
    )
    .unwrap();
    device.fill(&["P1", "P2"], 4, 100);
    device
        .store()
        .adopt_patient_uuid("P1", &theirs.to_string())
        .unwrap();
    let out = device.sync();
    refused(&out, "another device's record");
    refused(
        &out,
        "1 record(s) refused and 4 session(s) waiting behind them",
    );
    let mut admin = device.admin();
    let row = admin
        .query_one(
            "SELECT p.arm, p.pseudonym, d.role_name::text FROM clinic.patients p
             JOIN clinic.devices d ON d.id = p.device_id WHERE p.id = $1",
            &[&theirs],
        )
        .unwrap();
    let (arm, pseudonym, owner): (String, String, String) = (row.get(0), row.get(1), row.get(2));
    assert_eq!((arm.as_str(), pseudonym.as_str()), ("left", "N1"));
    assert_eq!(owner, other_role);
    // P2 went; the sessions wait from P1's first on (the clinic numbers them in the device's
    // order), none of them lost.
    assert_eq!(
        scalar(&mut admin, "SELECT count(*) FROM clinic.patients"),
        2
    );
    assert_eq!(
        scalar(&mut admin, "SELECT count(*) FROM clinic.sessions"),
        0
    );
    assert_eq!(device.store().outbox().unwrap().len(), 5);
    device
        .store()
        .adopt_patient_uuid("P1", &uuid::Uuid::new_v4().to_string())
        .unwrap();
    device.synced();
    in_step(&device);
}

#[test]
fn bad_input_is_refused_in_one_line_with_nothing_written() {
    let _use = shared_use();
    let device = Device::new("bad");
    // A malformed URL, no URL: refused before the store is even made.
    let out = device
        .scratch
        .command(&[
            "sync",
            "--clinic",
            "postgresql://dev:s3cret@host:notaport/clinic",
        ])
        .output()
        .unwrap();
    refused(&out, "--clinic: not a PostgreSQL connection URL");
    assert!(!String::from_utf8_lossy(&out.stderr).contains("s3cret"));
    refused(&device.scratch.run(&["sync"]), "no clinic to sync with");
    assert!(!device.database().exists(), "nothing written on the device");
    // A wrong password.
    device.fill(&["P1"], 1, 100);
    let wrong = device
        .cluster
        .url(&device.role, "not-the-password", &device.db);
    let out = device
        .scratch
        .command(&["sync"])
        .env("NURSE_CLINIC_URL", &wrong)
        .output()
        .unwrap();
    refused(&out, "password authentication failed");
    assert!(!String::from_utf8_lossy(&out.stderr).contains("not-the-password"));
    let mut admin = device.admin();
    assert_eq!(
        scalar(&mut admin, "SELECT count(*) FROM clinic.patients"),
        0
    );
    // A clinic schema newer than this nurse-ctl, then one older.
    let ours = nurse_clinic::schema::version();
    admin
        .execute(
            "INSERT INTO clinic.schema_history (version, name, applied_on, checksum)
             VALUES ($1, 'from_the_future', '2030-01-01T00:00:00Z', '1')",
            &[&(ours + 1)],
        )
        .unwrap();
    refused(&device.sync(), "newer than this nurse-ctl");
    admin
        .execute(
            "DELETE FROM clinic.schema_history WHERE version >= $1",
            &[&ours],
        )
        .unwrap();
    refused(&device.sync(), "run nurse-ctl clinic init first");
    assert_eq!(
        scalar(&mut admin, "SELECT count(*) FROM clinic.patients"),
        0
    );
    assert_eq!(device.store().outbox().unwrap().len(), 2);
}

/// A store of the first schema version (before the sync) is migrated on opening: its history
/// gets UUIDs and is queued, and the sync pushes it.
#[test]
fn a_store_of_an_older_nurse_ctl_is_migrated_and_synced() {
    let _use = shared_use();
    let device = Device::new("older");
    let conn = rusqlite::Connection::open(device.database()).unwrap();
    conn.execute_batch(common::STORE_V1_SCHEMA).unwrap();
    conn.execute_batch(
        "PRAGMA application_id = 1314018117;
         PRAGMA user_version = 1;
         INSERT INTO patients (id, arm, upper_arm_mm, forearm_mm) VALUES ('P1', 'left', 300, 360);
         INSERT INTO sessions (patient_id, exercise, ended_at, stopped, rms_error_mm, max_error_mm)
             VALUES ('P1', 'circle', '2026-01-05T10:00:00Z', 'completed', 0.5, 1.5),
                    ('P1', 'line', NULL, 'running', NULL, NULL);",
    )
    .unwrap();
    drop(conn);
    let report = device.synced();
    assert_eq!(report["pushed_patients"], 1);
    assert_eq!(report["pushed_sessions"], 2);
    let mut admin = device.admin();
    assert_eq!(
        scalar(&mut admin, "SELECT count(*) FROM clinic.sessions"),
        2
    );
    let version: i64 = rusqlite::Connection::open(device.database())
        .unwrap()
        .query_row("PRAGMA user_version", [], |r| r.get(0))
        .unwrap();
    assert!(version >= 2, "migrated to {version}");
}

/// After a session, the configuration's clinic gets it; a clinic that refuses the sync does
/// not fail the session: one notice, the session's result and exit status unchanged, the
/// session kept in the outbox.
#[test]
fn a_session_is_synced_after_it_ends_and_a_failed_sync_never_fails_it() {
    let _use = shared_use();
    let device = Device::new("auto");
    device.fill(&["P1"], 0, 0);
    let config = device.scratch.0.join("device.toml");
    let write_config = |url: &str| {
        std::fs::write(&config, format!("[clinic]\nurl = \"{url}\"\n")).unwrap();
    };
    let play = || {
        device
            .scratch
            .command(&["--json", "exercise", "run", "circle", "--patient", "P1"])
            .args(["--duration", "2", "--repeat", "2", "--config"])
            .arg(&config)
            .output()
            .unwrap()
    };
    write_config(&device.url());
    let out = play();
    let result = common::json_of(&["exercise", "run"], &out);
    assert_eq!(result["stopped"], "completed");
    let mut admin = device.admin();
    assert_eq!(
        scalar(&mut admin, "SELECT count(*) FROM clinic.sessions"),
        1
    );
    assert_eq!(
        scalar(
            &mut admin,
            "SELECT count(*) FROM clinic.session_repetitions"
        ),
        2
    );
    assert_eq!(
        scalar(&mut admin, "SELECT count(*) FROM clinic.session_logs"),
        1
    );
    in_step(&device);

    write_config(&device.cluster.url(&device.role, "wrong", &device.db));
    let out = play();
    assert!(out.status.success());
    let result: Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(result["stopped"], "completed");
    let stderr = String::from_utf8_lossy(&out.stderr);
    let notices: Vec<&str> = stderr
        .lines()
        .filter(|l| l.starts_with("notice: the session is kept for the clinic"))
        .collect();
    assert_eq!(notices.len(), 1, "{stderr}");
    assert!(!stderr.contains("wrong@"), "{stderr}");
    assert_eq!(device.store().outbox().unwrap().len(), 1);
    assert_eq!(
        scalar(&mut admin, "SELECT count(*) FROM clinic.sessions"),
        1
    );
    write_config(&device.url());
    device
        .sync_command()
        .arg("--config")
        .arg(&config)
        .output()
        .unwrap();
    in_step(&device);
}

/// Issue 29: one session the clinic refused (a check) stopped every sync with "run nurse-ctl
/// sync again", for ever. Now it is named (which session, which rule) and kept in the outbox,
/// sent again at each sync; the rest goes on, and nothing is duplicated.
#[test]
fn a_session_the_clinic_rejects_is_named_and_the_rest_synced() {
    let _use = shared_use();
    let device = Device::new("rejected");
    device.fill(&["P-001"], 4, 64);
    let (store, uuid) = device.rejected_session(2);
    for _ in 0..2 {
        let out = device.sync();
        common::refused(
            &out,
            &format!("session {uuid} refused by the clinic: rule sessions_rms_error_mm_finite"),
        );
        let line = one_line(&out);
        assert!(!line.contains("run nurse-ctl sync again"), "{line}");
        assert!(
            line.contains("1 record(s) refused and 0 session(s) waiting"),
            "{line}"
        );
        let mut admin = device.admin();
        assert_eq!(
            scalar(&mut admin, "SELECT count(*) FROM clinic.sessions"),
            3
        );
        assert_eq!(
            scalar(
                &mut admin,
                "SELECT count(*) FROM clinic.session_repetitions"
            ),
            6
        );
        assert_eq!(device.store().outbox().unwrap().len(), 1, "it stays queued");
    }
    // Made finite on the device, it goes with the next sync (numbered after the others).
    store
        .execute("UPDATE sessions SET rms_error_mm = 0.5 WHERE id = 2", [])
        .unwrap();
    let report = device.synced();
    assert_eq!(report["pushed_sessions"], 1, "{report}");
    assert_eq!(report["outbox_left"], 0, "{report}");
    let mut admin = device.admin();
    assert_eq!(
        scalar(&mut admin, "SELECT count(*) FROM clinic.sessions"),
        4
    );
    let seq: i64 = admin
        .query_one(
            "SELECT device_seq FROM clinic.sessions WHERE id = $1::text::uuid",
            &[&uuid],
        )
        .unwrap()
        .get(0);
    assert_eq!(seq, 4);
}

/// Issue 29: a clinic whose row-level security was switched off, or a policy changed, was
/// synced with as if nothing had happened (devices would read each other's rows). The sync
/// checks first and refuses, naming what differs, with nothing written.
#[test]
fn a_clinic_whose_row_level_security_was_changed_is_refused_before_a_sync() {
    let _use = shared_use();
    let device = Device::new("rls_changed");
    device.fill(&["P-001"], 2, 64);
    let mut admin = device.admin();
    for (break_it, mend_it, needle) in [
        (
            "ALTER TABLE clinic.sessions DISABLE ROW LEVEL SECURITY",
            "ALTER TABLE clinic.sessions ENABLE ROW LEVEL SECURITY",
            "row-level security is off on clinic.sessions",
        ),
        (
            "ALTER POLICY device_own ON clinic.patients USING (true)",
            "ALTER POLICY device_own ON clinic.patients
                 USING (device_id = (SELECT clinic.current_device()))",
            "the policy device_own on clinic.patients was changed",
        ),
        (
            "CREATE POLICY device_all ON clinic.sessions FOR SELECT TO nurse_device USING (true)",
            "DROP POLICY device_all ON clinic.sessions",
            "the policy device_all on clinic.sessions is not the schema's",
        ),
        (
            "GRANT UPDATE ON clinic.sessions TO nurse_device",
            "REVOKE UPDATE ON clinic.sessions FROM nurse_device",
            "nurse_device may write clinic.sessions directly",
        ),
        (
            "CREATE OR REPLACE FUNCTION clinic.current_device() RETURNS uuid LANGUAGE sql STABLE
                 AS $$ SELECT id FROM clinic.devices LIMIT 1 $$",
            "CREATE OR REPLACE FUNCTION clinic.current_device() RETURNS uuid LANGUAGE sql STABLE
                 AS $$ SELECT id FROM clinic.devices WHERE role_name = current_user
                       AND revoked_at IS NULL $$",
            "the function clinic.current_device was changed",
        ),
        (
            "CREATE FUNCTION clinic.every_session() RETURNS SETOF clinic.sessions
                 LANGUAGE sql SECURITY DEFINER AS $$ SELECT * FROM clinic.sessions $$",
            "DROP FUNCTION clinic.every_session()",
            "the function clinic.every_session is not the schema's",
        ),
    ] {
        admin.batch_execute(break_it).unwrap();
        let out = device.sync();
        common::refused(&out, needle);
        assert!(
            String::from_utf8_lossy(&out.stderr).contains("nothing was read or written"),
            "{needle}"
        );
        assert_eq!(
            scalar(&mut admin, "SELECT count(*) FROM clinic.sessions"),
            0
        );
        admin.batch_execute(mend_it).unwrap();
    }
    device.synced();
    in_step(&device);
}

/// Issue 29: while a session held a lock on clinic.sessions, every device's sync hung (an
/// after-session sync took 44 s). A sync now waits at most its lock timeout and stops as a
/// fault (exit 1, the rest queued); the next one completes.
#[test]
fn a_sync_behind_a_held_lock_stops_within_its_lock_timeout() {
    let _use = shared_use();
    let device = Device::new("held_lock");
    device.fill(&["P-001"], 2, 64);
    let mut admin = device.admin();
    let mut tx = admin.transaction().unwrap();
    tx.batch_execute("LOCK TABLE clinic.sessions IN ACCESS EXCLUSIVE MODE")
        .unwrap();
    let since = Instant::now();
    let out = device.sync();
    let took = since.elapsed();
    assert_eq!(out.status.code(), Some(1), "{out:?}");
    let line = one_line(&out);
    assert!(
        line.contains("run nurse-ctl sync again") && line.contains("lock timeout"),
        "{line}"
    );
    let bound = Duration::from_millis(u64::from(nurse_clinic::sync::LOCK_TIMEOUT_MS))
        + Duration::from_secs(3);
    assert!(took < bound, "the sync took {took:?} behind the lock");
    tx.rollback().unwrap();
    device.synced();
    in_step(&device);
}

/// Issue 29 review: from PostgreSQL 16 on, the administrator that ran `CREATE ROLE
/// nurse_device` is a member of it (WITH ADMIN OPTION, neither inherit nor set), and it owns
/// every table: the security check took it for a device that may write and refused every
/// sync. This cluster is 15, so the membership is made as 16 makes it, but for the 16-only
/// INHERIT FALSE, SET FALSE (a plain membership: it exercises the owner being left out, not
/// the 16 inherit/set options). A role of the group that is not the owner is still refused.
#[test]
fn the_administrators_membership_of_the_devices_group_does_not_refuse_a_sync() {
    let _use = shared_use();
    let device = Device::new("admin_member");
    device.fill(&["P-001"], 1, 64);
    let mut admin = device.admin();
    admin
        .batch_execute(&format!(
            "GRANT nurse_device TO {} WITH ADMIN OPTION",
            cluster::ADMIN
        ))
        .unwrap();
    let out = device.sync();
    admin
        .batch_execute(&format!("REVOKE nurse_device FROM {}", cluster::ADMIN))
        .unwrap();
    common::json_of(&["sync"], &out);
    in_step(&device);
    // A device's own role given a write privilege is still refused.
    let role = device.role.clone();
    admin
        .batch_execute(&format!("GRANT UPDATE ON clinic.sessions TO {role}"))
        .unwrap();
    let out = device.sync();
    admin
        .batch_execute(&format!("REVOKE UPDATE ON clinic.sessions FROM {role}"))
        .unwrap();
    common::refused(
        &out,
        &format!("the device role {role} may write clinic.sessions directly"),
    );
}

/// Issue 29 review: the security check compared the functions' text and SECURITY DEFINER only,
/// and saw no view and no device with a therapist's rights. Now a function's pinned search
/// path, its owner and who may run it are the migrations', no view is in the schema, and no
/// device role has nurse_therapist's rights. (MAINTAIN, a table privilege from PostgreSQL 17
/// on, cannot be granted on this 15 cluster.) Roles are the cluster's: it takes the cluster
/// for itself while a device has a therapist's rights.
#[test]
fn a_clinic_whose_functions_views_or_device_roles_were_changed_is_refused_before_a_sync() {
    let _use = CLUSTER_USE
        .write()
        .unwrap_or_else(std::sync::PoisonError::into_inner);
    let device = Device::new("functions_changed");
    device.fill(&["P-001"], 1, 64);
    let mut admin = device.admin();
    let role = device.role.clone();
    for (break_it, mend_it, needle) in [
        (
            "ALTER FUNCTION clinic.push_log(uuid, uuid, bytea) RESET search_path".to_owned(),
            "ALTER FUNCTION clinic.push_log(uuid, uuid, bytea)
                 SET search_path = pg_catalog, pg_temp"
                .to_owned(),
            "the function clinic.push_log was changed".to_owned(),
        ),
        (
            "GRANT EXECUTE ON FUNCTION clinic.calling_device() TO PUBLIC".to_owned(),
            "REVOKE EXECUTE ON FUNCTION clinic.calling_device() FROM PUBLIC".to_owned(),
            "who may run the function clinic.calling_device was changed".to_owned(),
        ),
        (
            "REVOKE EXECUTE ON FUNCTION clinic.push_log(uuid, uuid, bytea) FROM nurse_device"
                .to_owned(),
            "GRANT EXECUTE ON FUNCTION clinic.push_log(uuid, uuid, bytea) TO nurse_device"
                .to_owned(),
            "who may run the function clinic.push_log was changed".to_owned(),
        ),
        (
            "CREATE VIEW clinic.every_session AS SELECT * FROM clinic.sessions".to_owned(),
            "DROP VIEW clinic.every_session".to_owned(),
            "the view clinic.every_session is not the schema's".to_owned(),
        ),
        (
            format!("GRANT nurse_therapist TO {role}"),
            format!("REVOKE nurse_therapist FROM {role}"),
            format!("the device role {role} has the rights of nurse_therapist"),
        ),
    ] {
        admin.batch_execute(&break_it).unwrap();
        let out = device.sync();
        admin.batch_execute(&mend_it).unwrap();
        common::refused(&out, &needle);
        assert_eq!(
            scalar(&mut admin, "SELECT count(*) FROM clinic.sessions"),
            0,
            "{needle}"
        );
    }
    device.synced();
    in_step(&device);
}

/// Issue 29 review: a session's fault reason longer than the clinic's 1000 characters was
/// rejected at every sync. The device now sends it cut to the clinic's limit, on a character
/// boundary (here two-byte characters).
#[test]
fn a_reason_longer_than_the_clinics_limit_is_cut_and_synced() {
    let _use = shared_use();
    let device = Device::new("long_reason");
    device.fill(&["P-001"], 1, 64);
    let long = "é".repeat(nurse_clinic::push::MAX_REASON_CHARS + 500);
    rusqlite::Connection::open(device.database())
        .unwrap()
        .execute(
            "UPDATE sessions SET stopped = 'fault', reason = ?1 WHERE id = 1",
            [&long],
        )
        .unwrap();
    let report = device.synced();
    assert_eq!(report["pushed_sessions"], 1, "{report}");
    let reason: String = device
        .admin()
        .query_one("SELECT reason FROM clinic.sessions", &[])
        .unwrap()
        .get(0);
    assert_eq!(reason.chars().count(), nurse_clinic::push::MAX_REASON_CHARS);
    assert!(long.starts_with(&reason));
    in_step(&device);
}

/// Issue 29 review: behind one older record the clinic rejects, every after-session sync said
/// "the session is kept for the clinic, its sync did not complete ... run nurse-ctl sync
/// later" though the new session had synced. It now says the session synced and names the
/// older record refused.
#[test]
fn after_a_session_an_older_refused_record_does_not_say_the_session_was_kept() {
    let _use = shared_use();
    let device = Device::new("older_refused");
    device.fill(&["P1"], 1, 64);
    let (_store, uuid) = device.rejected_session(1);
    let config = device.scratch.0.join("device.toml");
    std::fs::write(&config, format!("[clinic]\nurl = \"{}\"\n", device.url())).unwrap();
    let out = device
        .scratch
        .command(&["--json", "exercise", "run", "circle", "--patient", "P1"])
        .args(["--duration", "3", "--config"])
        .arg(&config)
        .output()
        .unwrap();
    let result = common::json_of(&["exercise", "run"], &out);
    assert_eq!(result["stopped"], "completed");
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(!stderr.contains("its sync did not complete"), "{stderr}");
    assert!(
        stderr.contains("notice: the session was synced with the clinic; 1 older record(s) are refused by the clinic and kept on the device (")
            && stderr.contains(&format!("session {uuid} refused by the clinic")),
        "{stderr}"
    );
    assert_eq!(
        scalar(&mut device.admin(), "SELECT count(*) FROM clinic.sessions"),
        1
    );
    assert_eq!(device.store().outbox().unwrap().len(), 1);
}

/// Issue 29 review: `nurse-ctl sync` ran the security check twice (before opening the store,
/// and again in the sync). Counted in the server's log of the device's statements: once.
#[test]
fn a_sync_runs_the_security_check_once() {
    let _use = shared_use();
    let device = Device::new("checked_once");
    device.fill(&["P-001"], 1, 64);
    device
        .cluster
        .superuser(&device.db)
        .batch_execute(&format!(
            "ALTER ROLE {} SET log_statement = 'all'",
            device.role
        ))
        .unwrap();
    // The security check's read of the policies (one statement per check).
    let checks = || {
        device
            .cluster
            .server_log()
            .matches("FROM pg_policies WHERE schemaname")
            .count()
    };
    let before = checks();
    device.synced();
    assert_eq!(checks() - before, 1);
    in_step(&device);
}

/// A device's session with VARONE on F, as the clinic reads it back: the wrist's motion,
/// levels and figures, the hand's speed and SPARC (migration V5), or `None` for no session.
type VaroneAtClinic = (
    Option<String>,
    Option<Vec<i32>>,
    Option<f64>,
    [Option<f64>; 3],
    Option<f64>,
    [Option<f64>; 3],
);

fn varone_at_clinic(admin: &mut Client, session_uuid: &str) -> VaroneAtClinic {
    let r = admin
        .query_one(
            "SELECT varone_motion, varone_levels, varone_rms_error_deg,
                    varone_rom_pronosupination_deg, varone_rom_deviation_deg,
                    varone_rom_flexion_deg, varone_sparc, hand_mean_speed_mm_s,
                    hand_peak_speed_mm_s, hand_sparc
             FROM clinic.sessions WHERE id = $1::text::uuid",
            &[&session_uuid],
        )
        .unwrap();
    (
        r.get(0),
        r.get(1),
        r.get(2),
        [r.get(3), r.get(4), r.get(5)],
        r.get(6),
        [r.get(7), r.get(8), r.get(9)],
    )
}

/// Issue 28: a 5-DoF session (`exercise run ... --varone-levels 3,2,5 --varone-motion
/// flexion`) synced after it ends reaches the clinic with VARONE's figures and the hand's, the
/// same numbers the device's store recorded.
#[test]
fn a_fivedof_session_reaches_the_clinic_with_varone_and_hand_figures() {
    let _use = shared_use();
    let device = Device::new("fivedof");
    device.fill(&["P1"], 0, 0);
    let config = device.scratch.0.join("device.toml");
    std::fs::write(&config, format!("[clinic]\nurl = \"{}\"\n", device.url())).unwrap();
    let out = device
        .scratch
        .command(&["--json", "exercise", "run", "circle", "--patient", "P1"])
        .args(["--varone-levels", "3,2,5", "--varone-motion", "flexion"])
        .args(["--duration", "3", "--config"])
        .arg(&config)
        .output()
        .unwrap();
    let result = common::json_of(&["exercise", "run"], &out);
    assert_eq!(result["stopped"], "completed", "{result}");
    let stored = device
        .store()
        .session(result["session"].as_i64().unwrap())
        .unwrap();
    let uuid = device.store().session_to_sync(stored.id).unwrap().uuid;
    assert!(
        device.store().outbox().unwrap().is_empty(),
        "synced after the session"
    );
    let (motion, levels, rms, range, sparc, hand) = varone_at_clinic(&mut device.admin(), &uuid);
    let wrist = stored.varone.expect("the store's VARONE figures");
    assert_eq!(motion.as_deref(), Some("flexion"));
    assert_eq!(levels, Some(vec![3, 2, 5]));
    let rms = rms.expect("VARONE's RMS at the clinic");
    assert!(
        (rms - result["varone"]["rms_error_deg"].as_f64().unwrap()).abs() < 1e-9,
        "{rms} {result}"
    );
    // Whatever the run gives of the wrist's range and SPARC, the clinic holds the same.
    assert_eq!(
        range.map(|r| r.is_some()),
        [wrist.range_of_motion_deg.is_some(); 3]
    );
    if let Some(stored_range) = wrist.range_of_motion_deg {
        for (clinic, device) in range.iter().zip(stored_range) {
            assert!(
                (clinic.unwrap() - device).abs() < 1e-9,
                "{range:?} {stored_range:?}"
            );
        }
    }
    assert_eq!(sparc, wrist.sparc);
    // The hand's figures: measured over the exercise on the device, the same at the clinic.
    let stored_hand = stored.hand.expect("the store's hand figures");
    let [mean, peak, hand_sparc] = hand.map(|v| v.expect("a hand figure at the clinic"));
    assert!(
        (mean - stored_hand.mean_speed_mm_s).abs() < 1e-9,
        "{mean} {stored_hand:?}"
    );
    assert!((peak - stored_hand.peak_speed_mm_s).abs() < 1e-9);
    assert!((hand_sparc - stored_hand.sparc.unwrap()).abs() < 1e-9);
    // A circle played in 3 s moves the hand tens of mm/s, smoothly.
    assert!(
        (5.0..500.0).contains(&mean) && peak >= mean,
        "{mean} {peak}"
    );
    assert!((-10.0..0.0).contains(&hand_sparc), "{hand_sparc}");
    in_step(&device);
}

/// Issue 28: VARONE's levels prescribed at the clinic are pulled by the device and played by
/// its next wrist session without levels on the command line; levels set on the device later
/// stay until the clinic prescribes anew.
#[test]
fn a_varone_prescription_set_at_the_clinic_is_pulled_and_played() {
    let _use = shared_use();
    let device = Device::new("varone_rx");
    device.fill(&["P1"], 0, 0);
    assert_eq!(device.synced()["pushed_patients"], 1);
    let therapist = "sync_varone_therapist";
    device
        .admin()
        .batch_execute(&format!(
            "CREATE ROLE {therapist} LOGIN PASSWORD 'therapist-test' IN ROLE nurse_therapist"
        ))
        .unwrap();
    let mut at_clinic = device
        .cluster
        .connect(therapist, "therapist-test", &device.db);
    let patient =
        uuid::Uuid::parse_str(&device.store().patient_to_sync("P1").unwrap().uuid).unwrap();
    let rx = nurse_clinic::view::prescribe_varone(&mut at_clinic, patient, [1, 4, 7]).unwrap();
    assert_eq!(
        (rx.levels, rx.prescribed_by.as_str()),
        ([1, 4, 7], therapist)
    );
    // Off the scale: refused before anything is written.
    assert!(nurse_clinic::view::prescribe_varone(&mut at_clinic, patient, [1, 11, 7]).is_err());

    let report = device.synced();
    assert_eq!(report["pulled_varone"]["written"], 1, "{report}");
    let shown = common::json_of(
        &["patient", "show"],
        &device.scratch.run(&["--json", "patient", "show", "P1"]),
    );
    assert_eq!(
        shown["varone_levels"],
        serde_json::json!([1, 4, 7]),
        "{shown}"
    );
    let config = device.scratch.0.join("device.toml");
    std::fs::write(&config, format!("[clinic]\nurl = \"{}\"\n", device.url())).unwrap();
    let out = device
        .scratch
        .command(&["--json", "exercise", "run", "circle", "--patient", "P1"])
        .args(["--varone-motion", "flexion", "--duration", "3", "--config"])
        .arg(&config)
        .output()
        .unwrap();
    let result = common::json_of(&["exercise", "run"], &out);
    assert_eq!(
        result["varone"]["levels"],
        serde_json::json!([1, 4, 7]),
        "{result}"
    );
    let uuid = device
        .store()
        .session_to_sync(result["session"].as_i64().unwrap())
        .unwrap()
        .uuid;
    let (_, levels, ..) = varone_at_clinic(&mut device.admin(), &uuid);
    assert_eq!(levels, Some(vec![1, 4, 7]));

    // Set on the device afterwards: kept at the next sync (the clinic's is the same one).
    let own = device.scratch.run(&[
        "patient",
        "prescribe",
        "P1",
        "circle",
        "--varone-levels",
        "2,2,2",
    ]);
    assert!(own.status.success(), "{own:?}");
    assert_eq!(device.synced()["pulled_varone"]["written"], 0);
    assert_eq!(
        device.store().varone_levels("P1").unwrap().unwrap().levels,
        [2, 2, 2]
    );
    // Withdrawn at the clinic: the device's own levels are not the clinic's to remove.
    at_clinic
        .execute(
            "DELETE FROM clinic.varone_prescriptions WHERE id = $1",
            &[&rx.id],
        )
        .unwrap();
    assert_eq!(device.synced()["pulled_varone"]["removed"], 0);
    assert_eq!(
        device.store().varone_levels("P1").unwrap().unwrap().levels,
        [2, 2, 2]
    );
}
