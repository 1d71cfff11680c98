//! What the store's care for patient data costs: opening (the read-only look with its
//! `quick_check`, then the writable connection), `quick_check` alone, and a backup, on a store
//! of 50 patients and 5000 ended sessions (about 4 MB: years of daily use).
//!
//! Run with `cargo bench -p nurse --bench store`.

use std::path::{Path, PathBuf};

use divan::Bencher;
use nurse_store::{Arm, Patient, SessionEnd, SessionStart, Store};

fn main() {
    divan::main();
    if let Some(folder) = STORE.get().and_then(|p| p.parent()) {
        let _ = std::fs::remove_dir_all(folder);
    }
}

const PATIENTS: usize = 50;
const SESSIONS: usize = 5000;

/// The store of the benches, in a folder of its own removed at the end.
static STORE: std::sync::OnceLock<PathBuf> = std::sync::OnceLock::new();

/// The store of the benches, made on first use.
fn store_file() -> &'static Path {
    STORE.get_or_init(|| {
        let dir = std::env::temp_dir().join(format!("nurse-bench-store-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("nurse.sqlite3");
        let store = Store::open(&path).unwrap();
        for p in 0..PATIENTS {
            store
                .add_patient(&Patient {
                    id: format!("P{p}"),
                    name: format!("Patient {p}"),
                    arm: Arm::Right,
                    upper_arm_mm: 320.0,
                    forearm_mm: 347.5,
                    notes: String::new(),
                    created_at: String::new(),
                })
                .unwrap();
        }
        // A result the size of `exercise run --json`'s (about 600 bytes).
        let summary = format!(
            "{{\"exercise\":\"circle\",\"pad\":\"{}\"}}",
            "x".repeat(560)
        );
        for s in 0..SESSIONS {
            let id = store
                .begin_session(&SessionStart {
                    patient_id: Some(format!("P{}", s % PATIENTS)),
                    exercise: "circle".into(),
                    log_path: Some(format!("logs/{s}.mcap")),
                })
                .unwrap();
            store
                .end_session(
                    id,
                    &SessionEnd {
                        stopped: "completed",
                        reason: None,
                        rms_error_mm: Some(0.6),
                        max_error_mm: Some(1.2),
                        summary_json: Some(summary.clone()),
                        repetitions: Vec::new(),
                    },
                )
                .unwrap();
        }
        path
    })
}

/// `Store::open` as every command does it: look (header, schema, `quick_check`) read-only,
/// then open for writing.
#[divan::bench(sample_count = 30)]
fn open(bencher: Bencher) {
    let path = store_file();
    bencher.bench(|| Store::open(path).unwrap());
}

/// `PRAGMA quick_check` alone, on a read-only connection.
#[divan::bench(sample_count = 30)]
fn quick_check(bencher: Bencher) {
    let path = store_file();
    let conn =
        rusqlite::Connection::open_with_flags(path, rusqlite::OpenFlags::SQLITE_OPEN_READ_ONLY)
            .unwrap();
    bencher.bench_local(|| {
        let verdict: String = conn
            .query_row("PRAGMA quick_check", [], |r| r.get(0))
            .unwrap();
        assert_eq!(verdict, "ok");
    });
}

/// `backup FILE`: the copy in one step, switched to a rollback journal, checked, synced,
/// linked into place and noted in the journal.
#[divan::bench(sample_count = 10)]
fn backup(bencher: Bencher) {
    let path = store_file();
    let store = Store::open(path).unwrap();
    let folder = path.parent().unwrap();
    let mut n = 0;
    bencher.bench_local(|| {
        n += 1;
        let dest = folder.join(format!("backup-{n}.sqlite3"));
        store.backup_to(&dest).unwrap();
        std::fs::remove_file(dest).unwrap();
    });
}
