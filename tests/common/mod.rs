//! What the end-to-end tests share: the built `nurse-ctl` run in a scratch data folder, its
//! JSON, and the refusal contract (exit status 2, one line on stderr).

#![allow(dead_code)] // each test file uses its own part of this

use std::path::{Path, PathBuf};
use std::process::{Child, Command, Output, Stdio};
use std::time::{Duration, Instant};

use serde_json::Value;

/// A data folder of its own, removed afterwards.
pub(crate) struct Scratch(pub(crate) PathBuf);

impl Scratch {
    /// A fresh folder named after the test, private as nurse-ctl makes its data folder (a
    /// wider one is tightened with a notice on stderr).
    pub(crate) fn new(name: &str) -> Self {
        use std::os::unix::fs::PermissionsExt as _;
        let dir = std::env::temp_dir().join(format!("nurse-test-{name}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap();
        std::fs::set_permissions(&dir, std::fs::Permissions::from_mode(0o700)).unwrap();
        Self(dir)
    }

    /// `nurse-ctl args`, not yet run, with this data folder.
    pub(crate) fn command(&self, args: &[&str]) -> Command {
        let mut c = Command::new(env!("CARGO_BIN_EXE_nurse-ctl"));
        c.args(args).env("NURSE_DATA_DIR", &self.0);
        c
    }

    /// Runs `nurse-ctl args`.
    pub(crate) fn run(&self, args: &[&str]) -> Output {
        self.command(args).output().expect("nurse-ctl runs")
    }

    /// Runs `nurse-ctl --json args`, which must succeed, and parses its stdout.
    pub(crate) fn json(&self, args: &[&str]) -> Value {
        let mut all = vec!["--json"];
        all.extend_from_slice(args);
        json_of(args, &self.run(&all))
    }
}

/// The JSON document of a run of `args` that must have succeeded.
pub(crate) fn json_of(args: &[&str], out: &std::process::Output) -> Value {
    assert!(
        out.status.success(),
        "{args:?}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_slice(&out.stdout).expect("one JSON document")
}

impl Drop for Scratch {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
    }
}

/// A refused command exits 2 and says why in exactly one line on stderr, containing `needle`.
pub(crate) fn refused(out: &Output, needle: &str) {
    assert_eq!(
        out.status.code(),
        Some(2),
        "stdout: {}",
        String::from_utf8_lossy(&out.stdout)
    );
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(stderr.trim_end().lines().count(), 1, "one line: {stderr}");
    assert!(stderr.contains(needle), "{needle:?} in {stderr}");
}

/// The messages of `topic` in the MCAP log at `log`, read up to its last readable record.
pub(crate) fn messages(log: &Path, topic: &str) -> Vec<Value> {
    let bytes = std::fs::read(log).unwrap();
    mcap::MessageStream::new(&bytes)
        .unwrap()
        .take_while(Result::is_ok)
        .filter_map(Result::ok)
        .filter(|m| m.channel.topic == topic)
        .map(|m| serde_json::from_slice(&m.data).unwrap())
        .collect()
}

/// Sends `signal` (`INT`, `TERM`, `HUP`) to `pid`, as `kill -SIGNAL` does.
pub(crate) fn signal(pid: u32, signal: &str) {
    let status = Command::new("kill")
        .args([&format!("-{signal}"), &pid.to_string()])
        .status()
        .unwrap();
    assert!(status.success());
}

/// The tests of one file that run the simulated device in real time behind a pseudo-terminal
/// (or load both cores beside one) take turns: two at once overload two cores, the served
/// physics falls behind the wall clock, and the late cycles end the run on a current trip (see
/// RELIABILITY.md on late cycles).
pub(crate) fn one_real_time_run_at_a_time() -> std::sync::MutexGuard<'static, ()> {
    static REAL_TIME: std::sync::Mutex<()> = std::sync::Mutex::new(());
    REAL_TIME
        .lock()
        .unwrap_or_else(std::sync::PoisonError::into_inner)
}

/// A child process that is killed if the test ends without reaping it (a failed assertion
/// would otherwise leave a real-time server running, loading the machine for every later
/// test).
pub(crate) struct KillOnDrop(pub(crate) Child);

impl std::ops::Deref for KillOnDrop {
    type Target = Child;
    fn deref(&self) -> &Self::Target {
        &self.0
    }
}

impl std::ops::DerefMut for KillOnDrop {
    fn deref_mut(&mut self) -> &mut Self::Target {
        &mut self.0
    }
}

impl Drop for KillOnDrop {
    fn drop(&mut self) {
        if matches!(self.0.try_wait(), Ok(None)) {
            let _ = self.0.kill();
            let _ = self.0.wait();
        }
    }
}

/// `sim handgrip --link LINK EXTRA...` with the scratch folder, once its link is there: the
/// emulated handgrip behind a pseudo-terminal.
pub(crate) fn handgrip_on(s: &Scratch, link: &Path, extra: &[&str]) -> KillOnDrop {
    let mut args = vec!["sim", "handgrip", "--link", link.to_str().unwrap()];
    args.extend_from_slice(extra);
    spawn_until_there(s, &args, &[link], Duration::from_secs(30))
}

/// `sim serve --link LINK` with the scratch folder, once its link is there and the served robot
/// is commissioned and homed (`home --commission --yes`: it starts at the home mark): the
/// simulated device paced to the wall clock, so a run on it lasts as long as on the robot.
pub(crate) fn serve_on(s: &Scratch, link: &Path) -> KillOnDrop {
    let server = serve_unhomed(s, link);
    let homed = s.run(&[
        "--port",
        link.to_str().unwrap(),
        "home",
        "--commission",
        "--yes",
    ]);
    assert!(
        homed.status.success(),
        "home: {}",
        String::from_utf8_lossy(&homed.stderr)
    );
    server
}

/// `sim serve --link LINK` once its link is there, the robot not yet homed.
pub(crate) fn serve_unhomed(s: &Scratch, link: &Path) -> KillOnDrop {
    serve_with(s, link, &[], None)
}

/// `sim serve --link LINK MORE...`, once the link (and `also`, a file it writes, if given) is
/// there.
pub(crate) fn serve_with(
    s: &Scratch,
    link: &Path,
    more: &[&str],
    also: Option<&Path>,
) -> KillOnDrop {
    let mut args = vec!["sim", "serve", "--link", link.to_str().unwrap()];
    args.extend_from_slice(more);
    let files: Vec<&Path> = std::iter::once(link).chain(also).collect();
    spawn_until_there(s, &args, &files, Duration::from_secs(10))
}

/// `nurse-ctl ARGS` with the scratch folder, its output thrown away, once every one of `files`
/// is there (a server's link, the files it writes): within `patience`, or the test fails.
fn spawn_until_there(
    s: &Scratch,
    args: &[&str],
    files: &[&Path],
    patience: Duration,
) -> KillOnDrop {
    let child = KillOnDrop(
        s.command(args)
            .stdout(Stdio::null())
            .stderr(Stdio::null())
            .spawn()
            .unwrap(),
    );
    let deadline = Instant::now() + patience;
    while !files.iter().all(|f| f.exists()) {
        assert!(Instant::now() < deadline, "{args:?}: no {files:?} appeared");
        std::thread::sleep(Duration::from_millis(20));
    }
    child
}

/// Ends a `sim serve` with `signal_name` (`INT` or `TERM`), which it must take as a clean end.
pub(crate) fn stop_server(mut server: KillOnDrop, signal_name: &str) {
    signal(server.0.id(), signal_name);
    let status = server.0.wait().unwrap();
    assert!(
        status.success(),
        "sim serve on SIG{signal_name}: {status:?}"
    );
}

/// `nurse-ctl --json --port LINK exercise run NAME`, started, its output piped.
pub(crate) fn spawn_exercise(s: &Scratch, link: &Path, name: &str) -> Child {
    s.command(&[
        "--json",
        "--port",
        link.to_str().unwrap(),
        "exercise",
        "run",
        name,
    ])
    .stdout(Stdio::piped())
    .stderr(Stdio::piped())
    .spawn()
    .unwrap()
}

/// The store's schema version this build writes (`crates/store/src/migrations.rs`).
pub(crate) const STORE_VERSION: i64 = 5;

/// The store's schema as the first nurse-ctl made it (migration 1, text exactly): what a store
/// of an older nurse-ctl holds.
pub(crate) const STORE_V1_SCHEMA: &str = "CREATE TABLE patients (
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
    CREATE INDEX sessions_by_patient ON sessions(patient_id, started_at);";
