//! The arm's position known across runs, crashes and power cycles (issue 24), end to end
//! against one served robot (`sim serve`): what the host believes (`status`) is compared with
//! the linkage's true pose from the physics (`--pose-file`) after everything a working day
//! does to it.

mod common;
mod ui_common;

use std::path::PathBuf;
use std::process::{Output, Stdio};
use std::time::{Duration, Instant};

use common::{KillOnDrop, Scratch, json_of, one_real_time_run_at_a_time, refused, signal};
use serde_json::{Value, json};

/// What the host believes and the true pose may differ by, mm at F.
const BELIEF_TOLERANCE_MM: f64 = 0.5;

/// One served robot with its true pose written to a file.
struct Robot {
    server: KillOnDrop,
    link: PathBuf,
    pose_file: PathBuf,
}

impl Robot {
    fn serve(s: &Scratch) -> Self {
        let link = s.0.join("nurse.pty");
        let pose_file = s.0.join("pose.json");
        let server = common::serve_with(
            s,
            &link,
            &["--pose-file", pose_file.to_str().unwrap()],
            Some(&pose_file),
        );
        Self {
            server,
            link,
            pose_file,
        }
    }

    fn port(&self) -> &str {
        self.link.to_str().unwrap()
    }

    /// The true pose, written after `since` (the file is rewritten at least every 0.5 s).
    fn true_pose(&self, since: std::time::SystemTime) -> Value {
        let deadline = Instant::now() + Duration::from_secs(3);
        loop {
            let fresh = std::fs::metadata(&self.pose_file)
                .and_then(|m| m.modified())
                .is_ok_and(|t| t > since);
            if fresh
                && let Ok(v) = serde_json::from_slice::<Value>(
                    &std::fs::read(&self.pose_file).unwrap_or_default(),
                )
            {
                return v;
            }
            assert!(Instant::now() < deadline, "the pose file is not rewritten");
            std::thread::sleep(Duration::from_millis(50));
        }
    }

    /// The true F once the arm has come to rest.
    fn true_f(&self) -> [f64; 2] {
        std::thread::sleep(Duration::from_millis(300));
        let v = self.true_pose(std::time::SystemTime::now());
        [v["x_mm"].as_f64().unwrap(), v["y_mm"].as_f64().unwrap()]
    }

    /// SIGUSR2: the operator moves the arm by hand to the home mark; returns once F rests.
    fn hand_to_mark(&self) {
        signal(self.server.id(), "USR2");
        let deadline = Instant::now() + Duration::from_secs(25);
        let f = |v: &Value| [v["x_mm"].as_f64().unwrap(), v["y_mm"].as_f64().unwrap()];
        std::thread::sleep(Duration::from_millis(600));
        let mut last = f(&self.true_pose(std::time::SystemTime::now()));
        loop {
            std::thread::sleep(Duration::from_millis(600));
            let now = f(&self.true_pose(std::time::SystemTime::now()));
            if distance(now, last) < 0.01 {
                return;
            }
            assert!(Instant::now() < deadline, "the hand did not let go");
            last = now;
        }
    }

    fn signal(&self, name: &str) {
        signal(self.server.id(), name);
        // The server takes signals between two of its ticks.
        std::thread::sleep(Duration::from_millis(300));
    }
}

/// `nurse-ctl --json --port PORT args`, which must succeed.
fn on(s: &Scratch, robot: &Robot, args: &[&str]) -> Value {
    let mut all = vec!["--json", "--port", robot.port()];
    all.extend_from_slice(args);
    json_of(args, &s.run(&all))
}

fn run_on(s: &Scratch, robot: &Robot, args: &[&str]) -> Output {
    let mut all = vec!["--port", robot.port()];
    all.extend_from_slice(args);
    s.run(&all)
}

fn distance(a: [f64; 2], b: [f64; 2]) -> f64 {
    (a[0] - b[0]).hypot(a[1] - b[1])
}

/// `status` says homed, and where it believes F is lies within the tolerance of the true F.
fn believed_is_true(s: &Scratch, robot: &Robot, after: &str) -> [f64; 2] {
    let truth = robot.true_f();
    let v = on(s, robot, &["status"]);
    assert_eq!(v["homed"], true, "after {after}: {v}");
    let believed = [
        v["believed"]["x_mm"].as_f64().unwrap(),
        v["believed"]["y_mm"].as_f64().unwrap(),
    ];
    let off = distance(believed, truth);
    assert!(
        off < BELIEF_TOLERANCE_MM,
        "after {after}: the host believes F at {believed:?}, it is at {truth:?} ({off:.3} mm)"
    );
    truth
}

fn not_homed(out: &Output, why: &str) {
    refused(out, "the arm must be homed before it moves");
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(stderr.contains(why), "{why:?} in {stderr}");
    assert!(stderr.contains("nurse-ctl home"), "{stderr}");
}

/// Commissions the served robot (it starts exactly at the mark).
fn commission(s: &Scratch, robot: &Robot) -> Value {
    let v = on(s, robot, &["home", "--commission", "--yes"]);
    assert_eq!(v["commissioned"], true, "{v}");
    v
}

/// The reproduction: `status` re-zeroed the counters wherever the arm stood, so the
/// next `goto` counted from a wrong zero, and the third drove the arm into its limit.
#[test]
fn goto_status_goto_three_times_all_land_where_asked() {
    let _turn = one_real_time_run_at_a_time();
    let s = Scratch::new("homing-repro");
    let robot = Robot::serve(&s);
    commission(&s, &robot);
    on(&s, &robot, &["goto", "100", "500"]);
    let reached = robot.true_f();
    assert!(
        distance(reached, [100.0, 500.0]) < BELIEF_TOLERANCE_MM,
        "{reached:?}"
    );
    on(&s, &robot, &["status"]);
    for n in 1..=3 {
        let v = on(&s, &robot, &["goto", "200", "550"]);
        assert_eq!(v["stopped"], "completed", "goto {n}: {v}");
        let reached = robot.true_f();
        assert!(
            distance(reached, [200.0, 550.0]) < BELIEF_TOLERANCE_MM,
            "goto {n} ended at {reached:?}"
        );
    }
    common::stop_server(robot.server, "INT");
}

#[test]
fn a_working_day_keeps_the_arm_where_the_host_believes_it() {
    let _turn = one_real_time_run_at_a_time();
    let s = Scratch::new("homing-day");
    let robot = Robot::serve(&s);

    // Morning: a robot never homed with this data folder moves nothing.
    let v = on(&s, &robot, &["status"]);
    assert_eq!(v["homed"], false, "{v}");
    not_homed(
        &run_on(&s, &robot, &["goto", "0", "424"]),
        "has not been homed",
    );
    refused(&run_on(&s, &robot, &["home", "--yes"]), "--commission");
    // No terminal and no --yes: refused before anything moves.
    let out = s
        .command(&["--port", robot.port(), "home", "--commission"])
        .stdin(Stdio::null())
        .output()
        .unwrap();
    refused(&out, "--yes");
    let v = commission(&s, &robot);
    assert_eq!(v["axes"][0]["correction_counts"], 0, "{v}");
    believed_is_true(&s, &robot, "commissioning");

    // Joint and Cartesian moves, several exercises in a row.
    on(&s, &robot, &["joint", "120", "60"]);
    believed_is_true(&s, &robot, "joint");
    on(&s, &robot, &["goto", "-100", "450"]);
    believed_is_true(&s, &robot, "goto");
    for exercise in ["circle", "shoulder"] {
        let v = on(
            &s,
            &robot,
            &[
                "exercise",
                "run",
                exercise,
                "--duration",
                "4",
                "--scale",
                "0.5",
            ],
        );
        assert_eq!(v["stopped"], "completed", "{exercise}: {v}");
        believed_is_true(&s, &robot, exercise);
    }

    // ISO 9283 at the five critical positions: joint moves and holds, measured by the
    // encoders (the served robot has no outside instrument).
    let v = on(&s, &robot, &["repeatability", "--cycles", "2"]);
    assert_eq!(v["stopped"], "completed", "{v}");
    assert_eq!(v["measured_by"], "encoders", "{v}");
    for p in v["positions"].as_array().unwrap() {
        assert!(p["accuracy_mm"].as_f64().unwrap() < 0.5, "{p}");
        assert!(p["repeatability_mm"].as_f64().unwrap() < 0.5, "{p}");
    }
    believed_is_true(&s, &robot, "ISO 9283");

    // Learning mode: the servos are off while the arm is recorded; the boards keep counting.
    on(
        &s,
        &robot,
        &["learn", "record", "reach", "--duration", "1.5"],
    );
    believed_is_true(&s, &robot, "learn record");
    on(&s, &robot, &["learn", "replay", "reach"]);
    believed_is_true(&s, &robot, "learn replay");

    // The emergency stop mid-exercise: exit 1, the arm stopped smoothly, still homed.
    let exercise = spawn_on(&s, &robot, &["exercise", "run", "circle"]);
    std::thread::sleep(Duration::from_secs(3));
    s.json(&["estop"]);
    assert_eq!(exercise.wait_with_output().unwrap().status.code(), Some(1));
    believed_is_true(&s, &robot, "the emergency stop");

    // SIGKILL mid-run: the boards stop on their own and keep counting: still homed.
    let mut killed = spawn_on(&s, &robot, &["exercise", "run", "figure-eight"]);
    std::thread::sleep(Duration::from_secs(4));
    killed.kill().unwrap();
    killed.wait().unwrap();
    std::thread::sleep(Duration::from_millis(500));
    believed_is_true(&s, &robot, "a SIGKILL mid-run");
    on(&s, &robot, &["goto", "0", "424"]);
    believed_is_true(&s, &robot, "the move after the SIGKILL");

    // The boards' supply cut and restored: refused until homed, nothing energised.
    robot.signal("USR1");
    let v = on(&s, &robot, &["status"]);
    assert_eq!(v["homed"], false, "{v}");
    assert_eq!(v["fresh"], true, "{v}");
    let before = robot.true_f();
    not_homed(
        &run_on(&s, &robot, &["goto", "0", "500"]),
        "has not been homed",
    );
    assert!(distance(robot.true_f(), before) < 0.05, "nothing moved");

    // The interface: the panel says not homed (from the record), a run is refused with the
    // command line's line, the therapist homes the arm there, and a run starts.
    from_the_interface(&s, &robot);
    believed_is_true(&s, &robot, "a run from the interface");

    // The arm pushed by hand with the motors off: the counters disagree with the record.
    robot.hand_to_mark();
    not_homed(
        &run_on(&s, &robot, &["goto", "0", "500"]),
        "recorded at rest",
    );

    // Re-homing from the command line.
    let v = on(&s, &robot, &["home", "--yes"]);
    assert_eq!(v["commissioned"], false, "{v}");
    believed_is_true(&s, &robot, "re-homing");
    let at_home = robot.true_f();
    assert!(
        distance(at_home, [0.0, 478.2]) < BELIEF_TOLERANCE_MM,
        "{at_home:?}"
    );
    on(&s, &robot, &["goto", "150", "520"]);
    let reached = believed_is_true(&s, &robot, "the move after re-homing");
    assert!(
        distance(reached, [150.0, 520.0]) < BELIEF_TOLERANCE_MM,
        "{reached:?}"
    );

    common::stop_server(robot.server, "INT");
}

fn spawn_on(s: &Scratch, robot: &Robot, args: &[&str]) -> std::process::Child {
    let mut all = vec!["--json", "--port", robot.port()];
    all.extend_from_slice(args);
    s.command(&all)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap()
}

/// The interface on this data folder and port, with the device not homed: the panel says so,
/// a run is refused, the therapist homes the arm (moved to the mark by hand first), and a
/// short exercise runs to its end with a page answering the dead man.
fn from_the_interface(s: &Scratch, robot: &Robot) {
    let data = s.0.to_str().unwrap().to_owned();
    let ui = ui_common::UiServer::start_args(
        "homing-day",
        "127.0.0.1:0",
        &[("NURSE_DATA_DIR", data.as_str())],
        &[std::ffi::OsStr::new("--port"), robot.link.as_os_str()],
    );
    let runtime = tokio::runtime::Builder::new_multi_thread()
        .worker_threads(1)
        .enable_all()
        .build()
        .unwrap();
    let exercise = json!({ "exercise": "circle", "scale": 0.5, "duration_s": 4.0 });
    runtime.block_on(async {
        let (_, device) = ui.call("GET", "/api/device", None).await;
        assert_eq!(device["homing"]["homed"], false, "{device}");
        let (status, doc) = ui.call("POST", "/api/runs", Some(&exercise)).await;
        assert_eq!(status, 400, "{doc}");
        let line = doc["error"].as_str().unwrap();
        assert!(
            line.starts_with("the arm must be homed before it moves"),
            "{line}"
        );
        let (status, doc) = ui
            .call("POST", "/api/home", Some(&json!({ "at_mark": false })))
            .await;
        assert_eq!(status, 400, "the therapist's word is needed: {doc}");
        robot.hand_to_mark();
        let (status, doc) = ui
            .call("POST", "/api/home", Some(&json!({ "at_mark": true })))
            .await;
        assert_eq!(status, 200, "{doc}");
        assert_eq!(doc["homed"]["axes"].as_array().unwrap().len(), 2, "{doc}");
        let (_, device) = ui.call("GET", "/api/device", None).await;
        assert_eq!(device["homing"]["homed"], true, "{device}");
        let mut page = ui.live().await;
        page.next(Duration::from_secs(5)).await.unwrap();
        let (status, started) = ui.call("POST", "/api/runs", Some(&exercise)).await;
        assert_eq!(status, 202, "{started}");
        let (_, ended) = page.until("ended", Duration::from_secs(40)).await;
        let ended = ended.expect("the run ends")["result"].clone();
        assert_eq!(ended["stopped"], "completed", "{ended}");
        page.close().await;
    });
}
