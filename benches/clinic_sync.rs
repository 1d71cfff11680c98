//! 200 simulated devices with 100 sessions each syncing at once into one PostgreSQL on this
//! machine (a throwaway cluster, as the tests use: `tests/cluster`): sessions per second, the
//! p50 and p99 of one device's sync (its login included), and the database's size per session.
//!
//! Each device is a store of its own (5 patients, 100 ended sessions of two repetitions, each
//! with its run summary and a 32 KiB log of incompressible bytes), on /dev/shm where there is one so that making them
//! measures nothing of the disk; each syncs on its own thread with its own login, as
//! `nurse-ctl sync` does (`nurse_clinic::sync::sync`), over the cluster's unix socket.
//!
//! Run with `cargo bench -p nurse --bench clinic_sync` (the full size; `DEVICES` and `SESSIONS`
//! in the environment change it). Without `--bench` (as `cargo test --benches` runs it) it
//! makes 3 devices of 4 sessions, checks the result and prints the figures.

#[path = "../tests/cluster/mod.rs"]
mod cluster;

use std::path::{Path, PathBuf};
use std::sync::{Arc, Barrier};
use std::time::{Duration, Instant};

use nurse_clinic::sync::{SyncOptions, sync};
use nurse_clinic::{devices, schema};
use nurse_store::{Arm, Patient, RepetitionFigures, SessionEnd, SessionStart, Store};

const PATIENTS: usize = 5;
const LOG_BYTES: usize = 32 * 1024;

fn main() {
    let full = std::env::args().any(|a| a == "--bench");
    let size = |name: &str, full_size: usize, quick: usize| {
        std::env::var(name)
            .ok()
            .and_then(|v| v.parse().ok())
            .unwrap_or(if full { full_size } else { quick })
    };
    let (n_devices, n_sessions) = (size("DEVICES", 200, 3), size("SESSIONS", 100, 4));
    // Each device holds one connection; the administrator and the checks a few more.
    cluster::set_max_connections(n_devices as u32 + 20);
    let cluster = cluster::shared();
    let db = cluster.new_database("bench_sync");
    let mut admin = cluster.admin(&db);
    schema::init(&mut admin).expect("the clinic schema");

    let root = scratch_root();
    let made = Instant::now();
    let devices: Vec<(PathBuf, String)> = (0..n_devices)
        .map(|d| {
            let credential =
                devices::add(&mut admin, &format!("bench-{d:03}")).expect("a device registered");
            let dir = root.join(format!("device-{d:03}"));
            make_store(&dir, n_sessions);
            let url = cluster.url(&credential.role, &credential.password, &db);
            (dir, url)
        })
        .collect();
    eprintln!(
        "{n_devices} devices of {n_sessions} sessions made in {:.1} s",
        made.elapsed().as_secs_f64()
    );
    let size_before = database_size(&mut admin, &db);

    let barrier = Arc::new(Barrier::new(n_devices + 1));
    let threads: Vec<_> = devices
        .into_iter()
        .map(|(dir, url)| {
            let barrier = Arc::clone(&barrier);
            std::thread::spawn(move || {
                let store = Store::open(&dir.join("nurse.sqlite3")).expect("the device's store");
                barrier.wait();
                let start = Instant::now();
                let mut client = nurse_clinic::connect("--clinic", &url, None).expect("a login");
                let checked = nurse_clinic::sync::check(&mut client).expect("a fit clinic");
                let report =
                    sync(&store, &mut client, checked, &SyncOptions::default()).expect("a sync");
                let took = start.elapsed();
                assert_eq!(report.pushed_sessions, n_sessions);
                assert_eq!(report.outbox_left, 0);
                took
            })
        })
        .collect();
    barrier.wait();
    let start = Instant::now();
    let mut times: Vec<Duration> = threads
        .into_iter()
        .map(|t| t.join().expect("a device's sync"))
        .collect();
    let wall = start.elapsed();
    times.sort();

    let total = (n_devices * n_sessions) as i64;
    let (sessions, distinct): (i64, i64) = {
        let row = admin
            .query_one(
                "SELECT count(*), count(DISTINCT (device_id, device_seq)) FROM clinic.sessions",
                &[],
            )
            .unwrap();
        (row.get(0), row.get(1))
    };
    assert_eq!((sessions, distinct), (total, total), "each session once");
    let size_after = database_size(&mut admin, &db);
    let per_session = (size_after - size_before) as f64 / total as f64;
    println!(
        "clinic_sync: {n_devices} devices x {n_sessions} sessions ({LOG_BYTES} B log each): \
         {:.0} sessions/s ({total} in {:.2} s); one device's sync p50 {:.0} ms, p99 {:.0} ms, \
         max {:.0} ms; database {:.1} KiB per session",
        total as f64 / wall.as_secs_f64(),
        wall.as_secs_f64(),
        percentile(&times, 0.50).as_secs_f64() * 1e3,
        percentile(&times, 0.99).as_secs_f64() * 1e3,
        times.last().copied().unwrap_or_default().as_secs_f64() * 1e3,
        per_session / 1024.0
    );
    drop(admin);
    let _ = std::fs::remove_dir_all(&root);
}

/// The value at `q` (0 to 1) of sorted `times`, nearest rank.
fn percentile(times: &[Duration], q: f64) -> Duration {
    let rank = ((q * times.len() as f64).ceil() as usize).clamp(1, times.len());
    times[rank - 1]
}

fn database_size(admin: &mut postgres::Client, db: &str) -> i64 {
    admin.batch_execute("CHECKPOINT").ok();
    admin
        .query_one("SELECT pg_database_size($1)", &[&db])
        .unwrap()
        .get(0)
}

/// A folder for the stores: /dev/shm where there is one, the temporary folder otherwise.
fn scratch_root() -> PathBuf {
    let base = Path::new("/dev/shm");
    let base = if base.is_dir() {
        base.to_path_buf()
    } else {
        std::env::temp_dir()
    };
    let root = base.join(format!("nurse-bench-sync-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&root);
    std::fs::create_dir_all(&root).unwrap();
    root
}

/// A device's store: its patients and `sessions` ended sessions with their logs.
fn make_store(dir: &Path, sessions: usize) {
    use std::os::unix::fs::PermissionsExt as _;
    std::fs::create_dir_all(dir).unwrap();
    std::fs::set_permissions(dir, std::fs::Permissions::from_mode(0o700)).unwrap();
    let store = Store::open(&dir.join("nurse.sqlite3")).unwrap();
    for p in 0..PATIENTS {
        store
            .add_patient(&Patient {
                id: format!("P{p}"),
                name: String::new(),
                arm: Arm::Right,
                upper_arm_mm: 300.0 + p as f64,
                forearm_mm: 367.5,
                notes: String::new(),
                created_at: String::new(),
            })
            .unwrap();
    }
    let summary = serde_json::json!({
        "exercise": "figure-eight", "duration_s": 60.0, "planned_s": 60.0, "samples": 3000,
        "rms_error_mm": 0.61, "max_error_mm": 1.9, "stopped": "completed",
        "joints": [{"min_deg": 60.1, "max_deg": 121.4, "max_abs_vel_deg_s": 41.0,
                    "max_abs_acc_deg_s2": 160.0, "peak_torque_nmm": 950.0,
                    "rms_acc_error_deg_s2": 3.1},
                   {"min_deg": 30.2, "max_deg": 88.9, "max_abs_vel_deg_s": 39.5,
                    "max_abs_acc_deg_s2": 151.0, "peak_torque_nmm": 910.0,
                    "rms_acc_error_deg_s2": 2.9}],
        "bus": {"bytes_per_s": 5400.0, "wire_share": 0.47, "exchanges_per_s": 150.0}
    })
    .to_string();
    for s in 0..sessions {
        let log = dir.join(format!("{s}.mcap"));
        std::fs::write(&log, log_bytes(s as u64)).unwrap();
        let id = store
            .begin_session(&SessionStart {
                patient_id: Some(format!("P{}", s % PATIENTS)),
                exercise: "figure-eight".into(),
                log_path: Some(log.display().to_string()),
            })
            .unwrap();
        let rep = |repetition| RepetitionFigures {
            repetition,
            duration_s: 30.0,
            rms_error_mm: 0.6,
            max_error_mm: 1.9,
        };
        store
            .end_session(
                id,
                &SessionEnd {
                    stopped: "completed",
                    reason: None,
                    rms_error_mm: Some(0.61),
                    max_error_mm: Some(1.9),
                    summary_json: Some(summary.clone()),
                    repetitions: vec![rep(1), rep(2)],
                },
            )
            .unwrap();
    }
}

/// A log's bytes: pseudo-random, as an MCAP log compressed with zstd is to the database (which
/// would otherwise compress a repeated byte to nothing and flatter the size per session).
fn log_bytes(seed: u64) -> Vec<u8> {
    let mut x = seed.wrapping_mul(0x9E37_79B9_7F4A_7C15) | 1;
    (0..LOG_BYTES)
        .map(|_| {
            x ^= x << 13;
            x ^= x >> 7;
            x ^= x << 17;
            (x >> 24) as u8
        })
        .collect()
}
