//! `nurse-ctl ui` in a real browser: headless Chromium through WebDriver (Debian's `chromium`
//! and `chromium-driver`, which `scripts/test` installs where missing; hence `#[ignore]` here
//! and `--ignored` there).
//!
//! A therapist adds a patient, sees a refused customisation's reason (nothing moves),
//! prescribes a figure eight and starts it on the simulated device while a second browser shows
//! the patient view: it must receive at least 200 frames, draw the hand where the log puts F at
//! the same instant (within 2 mm), and the summary must show the RMS the log gives. Then the
//! emergency-stop button ends a run within 0.5 s in a smooth stop with the motors off, and the
//! session row says so; and closing the pages mid-run stops a run within 2.5 s (the dead man).
//! A screenshot of every view is written under `target/tmp/ui-screenshots/`.
//!
//! The 5-DoF session: the patient form offers `patient add`'s defaults, the views' addresses
//! work with back, forward and a bookmark, a figure eight starts with VARONE mounted (levels
//! and motion chosen on the page), the patient's wrist gauge moves, and VARONE's figures reach
//! the summary and the history.
//!
//! The clinic's page (`ui --clinic`, over a throwaway PostgreSQL cluster filled by two
//! devices): the patients of both devices, one's latest session, and a prescription written
//! for the next session at home, which that patient's device then reads.

mod clinic_fill;
mod cluster;
mod common;
mod ui_common;

use std::net::TcpListener;
use std::os::unix::process::CommandExt as _;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant, SystemTime, UNIX_EPOCH};

use common::messages as log_messages;
use fantoccini::{Client, ClientBuilder, Locator};
use serde_json::json;
use ui_common::UiServer;

/// The sessions of a therapist and a patient (two browsers and a run's physics each) take
/// turns: two at once on a two-core machine drop the patient view's frames that the figure
/// eight's test counts.
static ONE_SESSION_AT_A_TIME: tokio::sync::Mutex<()> = tokio::sync::Mutex::const_new(());

const CHROMIUM: &str = "/usr/bin/chromium";
const CHROMEDRIVER: &str = "/usr/bin/chromedriver";

/// Chromedriver on a free loopback port, killed on drop.
struct Driver {
    child: Child,
    url: String,
}

impl Driver {
    fn start() -> Self {
        assert!(
            Path::new(CHROMEDRIVER).exists() && Path::new(CHROMIUM).exists(),
            "{CHROMIUM} and {CHROMEDRIVER} are needed: scripts/test installs Debian's chromium and chromium-driver"
        );
        let port = TcpListener::bind("127.0.0.1:0")
            .unwrap()
            .local_addr()
            .unwrap()
            .port();
        // A process group of its own, which the browsers it starts share: a test that fails
        // before it closes them leaves none running (see the drop below).
        let child = Command::new(CHROMEDRIVER)
            .process_group(0)
            .arg(format!("--port={port}"))
            .stdout(Stdio::null())
            .stderr(Stdio::null())
            .spawn()
            .expect("chromedriver starts");
        let deadline = Instant::now() + Duration::from_secs(20);
        while std::net::TcpStream::connect(("127.0.0.1", port)).is_err() {
            assert!(Instant::now() < deadline, "chromedriver does not listen");
            std::thread::sleep(Duration::from_millis(50));
        }
        Self {
            child,
            url: format!("http://127.0.0.1:{port}"),
        }
    }

    /// A new headless browser with a profile of its own (the machine has no network: nothing
    /// in the background may try to reach one).
    async fn browser(&self, profile: &Path) -> Client {
        let _ = std::fs::remove_dir_all(profile);
        let args = [
            "--headless",
            "--no-sandbox",
            "--disable-gpu",
            "--disable-quic",
            "--no-first-run",
            "--disable-background-networking",
            "--disable-component-update",
            "--disable-sync",
            "--window-size=1400,950",
            &format!("--user-data-dir={}", profile.display()),
        ];
        let caps = json!({
            "goog:chromeOptions": { "binary": CHROMIUM, "args": args },
        });
        let serde_json::Value::Object(caps) = caps else {
            unreachable!()
        };
        ClientBuilder::new(hyper_util::client::legacy::connect::HttpConnector::new())
            .capabilities(caps)
            .connect(&self.url)
            .await
            .expect("a browser session")
    }
}

impl Drop for Driver {
    fn drop(&mut self) {
        // Chromedriver and every browser it started: they share its process group.
        let group = nix::unistd::Pid::from_raw(i32::try_from(self.child.id()).unwrap());
        let _ = nix::sys::signal::killpg(group, nix::sys::signal::Signal::SIGKILL);
        let _ = self.child.wait();
    }
}

fn shots() -> PathBuf {
    let dir = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("ui-screenshots");
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

async fn screenshot(c: &Client, name: &str) {
    let png = c.screenshot().await.unwrap();
    std::fs::write(shots().join(format!("{name}.png")), png).unwrap();
}

async fn click(c: &Client, css: &str) {
    c.find(Locator::Css(css))
        .await
        .unwrap()
        .click()
        .await
        .unwrap();
}

async fn type_into(c: &Client, css: &str, text: &str) {
    let field = c.find(Locator::Css(css)).await.unwrap();
    field.clear().await.unwrap();
    field.send_keys(text).await.unwrap();
}

async fn text(c: &Client, css: &str) -> String {
    match c.find(Locator::Css(css)).await {
        Ok(e) => e.text().await.unwrap_or_default(),
        Err(_) => String::new(),
    }
}

/// Waits until the text of `css` satisfies `ok`, and returns it.
async fn wait_text(c: &Client, css: &str, timeout: Duration, ok: impl Fn(&str) -> bool) -> String {
    let deadline = Instant::now() + timeout;
    loop {
        let t = text(c, css).await;
        if ok(&t) {
            return t;
        }
        assert!(Instant::now() < deadline, "{css}: '{t}' after {timeout:?}");
        tokio::time::sleep(Duration::from_millis(20)).await;
    }
}

fn now_ms() -> f64 {
    SystemTime::now()
        .duration_since(UNIX_EPOCH)
        .unwrap()
        .as_secs_f64()
        * 1e3
}

/// The RMS of the log's tracking error over the exercise (from its `/mode` change to
/// `exercise` until the next change), as `exercise run` reports it.
fn exercise_rms_from_log(log: &Path) -> f64 {
    let modes = log_messages(log, "/mode");
    let start = modes.iter().position(|m| m["mode"] == "exercise").unwrap();
    let (t0, t1) = (
        modes[start]["t_s"].as_f64().unwrap(),
        modes[start + 1]["t_s"].as_f64().unwrap(),
    );
    let errors: Vec<f64> = log_messages(log, "/end_effector")
        .iter()
        .filter(|m| (t0..=t1).contains(&m["t_s"].as_f64().unwrap()))
        .map(|m| m["error_mm"].as_f64().unwrap())
        .collect();
    (errors.iter().map(|e| e * e).sum::<f64>() / errors.len() as f64).sqrt()
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
#[ignore = "needs Debian's chromium and chromium-driver: scripts/test installs them and runs it"]
async fn a_therapist_runs_a_figure_eight_while_the_patient_watches() {
    let _turn = ONE_SESSION_AT_A_TIME.lock().await;
    let server = UiServer::start("browser", "127.0.0.1:0");
    let driver = Driver::start();
    let profiles = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("ui-browser-profiles");
    let therapist = driver.browser(&profiles.join("therapist")).await;
    let patient = driver.browser(&profiles.join("patient")).await;

    // The device view, idle: both boards, the motor supply on. The printed address's one-time
    // code signs the browser in (a session cookie) and leaves it at the page.
    therapist.goto(&server.printed).await.unwrap();
    assert_eq!(therapist.current_url().await.unwrap().path(), "/");
    click(&therapist, "button[data-view=device]").await;
    click(&therapist, "#device-refresh").await;
    wait_text(&therapist, "#boards tbody", Duration::from_secs(10), |t| {
        t.contains("M2")
    })
    .await;
    assert!(text(&therapist, "#boards tbody").await.contains("on"));
    screenshot(&therapist, "device").await;

    // Add a patient.
    click(&therapist, "button[data-view=patients]").await;
    type_into(&therapist, "#add-patient input[name=id]", "P-001").await;
    type_into(&therapist, "#add-patient input[name=name]", "Test Patient").await;
    click(&therapist, "#add-patient button[type=submit]").await;
    wait_text(&therapist, "#patient-title", Duration::from_secs(5), |t| {
        t == "Patient P-001"
    })
    .await;
    screenshot(&therapist, "patients").await;

    // A refused customisation: the command line's reason on screen, nothing moved or stored.
    click(&therapist, "button[data-view=exercises]").await;
    type_into(&therapist, "#customise input[name=scale]", "5").await;
    click(&therapist, "#prescribe-button").await;
    let refusal = wait_text(&therapist, "#refusal", Duration::from_secs(5), |t| {
        t.contains("leaves the workspace")
    })
    .await;
    let (_, api) = server
        .call(
            "POST",
            "/api/preview",
            Some(&json!({ "exercise": "figure-eight", "patient": "P-001", "scale": 5.0 })),
        )
        .await;
    assert_eq!(
        refusal,
        format!("Refused: {}", api["error"].as_str().unwrap())
    );
    screenshot(&therapist, "exercise-refused").await;
    let (_, details) = server.call("GET", "/api/patients/P-001", None).await;
    assert_eq!(details["prescriptions"], json!([]), "nothing prescribed");
    assert!(!server.data.join("logs").exists(), "nothing moved");

    // Prescribe a figure eight that fits: one repetition of 6 s at scale 0.7.
    type_into(&therapist, "#customise input[name=scale]", "0.7").await;
    type_into(&therapist, "#customise input[name=duration_s]", "6").await;
    click(&therapist, "#prescribe-button").await;
    wait_text(&therapist, "#notice", Duration::from_secs(5), |t| {
        t.contains("Prescribed")
    })
    .await;
    tokio::time::sleep(Duration::from_millis(300)).await;
    screenshot(&therapist, "exercises").await;

    // The patient view on the second screen, then start the run.
    patient
        .goto(server.printed_patient.as_deref().unwrap())
        .await
        .unwrap();
    wait_text(&patient, "#message", Duration::from_secs(5), |t| {
        t.contains("Waiting")
    })
    .await;
    click(&therapist, "button[data-view=run]").await;
    click(&therapist, "#start-button").await;
    wait_text(&therapist, "#run-state", Duration::from_secs(20), |t| {
        t == "exercise"
    })
    .await;
    tokio::time::sleep(Duration::from_secs(2)).await;
    screenshot(&therapist, "run").await;
    screenshot(&patient, "patient").await;
    let stopped = wait_text(
        &therapist,
        "#summary-stopped",
        Duration::from_secs(40),
        |t| !t.is_empty(),
    )
    .await;
    assert_eq!(stopped, "completed");
    screenshot(&therapist, "run-summary").await;
    screenshot(&patient, "patient-done").await;

    // What the patient view received and drew, against the log.
    let (_, state) = server.call("GET", "/api/run", None).await;
    let log = PathBuf::from(state["last"]["log"].as_str().unwrap());
    let record = patient
        .execute("return window.nurseRecord;", vec![])
        .await
        .unwrap();
    let received = record["samples"].as_u64().unwrap();
    assert!(received >= 200, "{received} frames received");
    let logged = log_messages(&log, "/end_effector");
    let at = |t_s: f64| {
        logged
            .iter()
            .find(|m| m["t_s"].as_f64().unwrap().to_bits() == t_s.to_bits())
            .unwrap_or_else(|| panic!("no log message at t = {t_s}"))
    };
    let view = &record["view"];
    let (sx, sy) = (view["sx"].as_f64().unwrap(), view["sy"].as_f64().unwrap());
    let (cx, cy) = (view["cx"].as_f64().unwrap(), view["cy"].as_f64().unwrap());
    let (w, h) = (
        view["width"].as_f64().unwrap(),
        view["height"].as_f64().unwrap(),
    );
    assert_eq!(sx.abs(), sy.abs(), "one scale in both directions");
    let frames = record["frames"].as_array().unwrap();
    assert!(frames.len() >= 200, "{} frames drawn", frames.len());
    let mut worst_mm: f64 = 0.0;
    for frame in frames {
        let m = at(frame["t_s"].as_f64().unwrap());
        let expected = [
            w / 2.0 + sx * (m["measured_x_mm"].as_f64().unwrap() - cx),
            h / 2.0 + sy * (m["measured_y_mm"].as_f64().unwrap() - cy),
        ];
        let drawn = [
            frame["hand_px"][0].as_f64().unwrap(),
            frame["hand_px"][1].as_f64().unwrap(),
        ];
        let off_mm = (drawn[0] - expected[0]).hypot(drawn[1] - expected[1]) / sx.abs();
        worst_mm = worst_mm.max(off_mm);
    }
    assert!(
        worst_mm <= 2.0,
        "the hand drawn {worst_mm:.3} mm from the log's F"
    );
    // The last frame is on the canvas: the hand's colour where the log's last F maps.
    let last = at(frames.last().unwrap()["t_s"].as_f64().unwrap());
    let px = [
        w / 2.0 + sx * (last["measured_x_mm"].as_f64().unwrap() - cx),
        h / 2.0 + sy * (last["measured_y_mm"].as_f64().unwrap() - cy),
    ];
    let pixel = patient
        .execute(
            "const c = document.getElementById('view').getContext('2d');\
             return Array.from(c.getImageData(arguments[0], arguments[1], 1, 1).data);",
            vec![json!(px[0].round()), json!(px[1].round())],
        )
        .await
        .unwrap();
    assert_eq!(
        pixel,
        json!([0x56, 0xB4, 0xE9, 255]),
        "the hand's sky blue at F"
    );
    // Frames per second from the run loop to the page during the exercise (and drawn, which
    // depends on how busy the machine's two cores are), and the delay from the loop to the page.
    let rate =
        |stamps: &[f64]| (stamps.len() - 1) as f64 / ((stamps[stamps.len() - 1] - stamps[0]) / 1e3);
    let received_ms: Vec<f64> = record["exercise_received_ms"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_f64().unwrap())
        .collect();
    let fps = rate(&received_ms);
    let drawn_ms: Vec<f64> = frames
        .iter()
        .filter(|f| f["phase"] == "exercise")
        .map(|f| f["drawn_ms"].as_f64().unwrap())
        .collect();
    let drawn_fps = rate(&drawn_ms);
    let mut delays: Vec<f64> = record["latencies_ms"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_f64().unwrap())
        .collect();
    delays.sort_by(f64::total_cmp);
    let p95 = delays[delays.len() * 95 / 100];
    let median = delays[delays.len() / 2];
    eprintln!(
        "patient view: {received} frames received at {fps:.1} frames/s, {} drawn at {drawn_fps:.1} frames/s, delay from the loop median {median:.1} ms, p95 {p95:.1} ms, max {:.1} ms, hand within {worst_mm:.4} mm",
        frames.len(),
        delays.last().unwrap()
    );
    assert!(fps >= 30.0, "{fps:.1} frames/s from the run loop");
    // The median: a loaded machine (the browser test shares two cores with the physics and two
    // browsers) delays some frames; BENCHMARKS.md has the figures of a quiet one.
    assert!(
        median <= 100.0,
        "half of the samples reached the page within {median:.1} ms"
    );

    // The summary shows the RMS the log gives.
    let rms = exercise_rms_from_log(&log);
    assert_eq!(
        text(&therapist, "#summary-rms").await,
        format!("{rms:.3} mm")
    );

    // The emergency stop mid-run: ended within 0.5 s, smoothly, motors off, and the row says so.
    click(&therapist, "#start-button").await;
    wait_text(&therapist, "#run-state", Duration::from_secs(20), |t| {
        t == "exercise"
    })
    .await;
    tokio::time::sleep(Duration::from_secs(1)).await;
    therapist
        .execute("window.nurseEnded = null;", vec![])
        .await
        .unwrap();
    let pressed_ms = now_ms();
    click(&therapist, "#estop").await;
    wait_text(
        &therapist,
        "#summary-stopped",
        Duration::from_secs(5),
        |t| t == "estop",
    )
    .await;
    let times = therapist
        .execute(
            "return [window.nurseStopPressed, window.nurseStopAnswered, window.nurseEnded];",
            vec![],
        )
        .await
        .unwrap();
    let [in_page_ms, answered_ms, ended_ms] =
        [0, 1, 2].map(|i| times[i].as_f64().expect("stamped"));
    let stop_ms = ended_ms - in_page_ms;
    eprintln!(
        "emergency stop: the click reached the page after {:.0} ms, the server answered {:.0} ms later, the run ended {stop_ms:.0} ms after the press",
        in_page_ms - pressed_ms,
        answered_ms - in_page_ms
    );
    assert!(stop_ms < 500.0, "{stop_ms:.0} ms");
    let (_, state) = server.call("GET", "/api/run", None).await;
    let stopped_log = PathBuf::from(state["last"]["log"].as_str().unwrap());
    let safety = log_messages(&stopped_log, "/safety");
    assert_eq!(safety.len(), 1, "{safety:?}");
    assert_eq!(safety[0]["action"], "smooth_stop_then_motor_off");
    click(&therapist, "button[data-view=history]").await;
    let row = wait_text(
        &therapist,
        "#sessions tbody tr:first-child",
        Duration::from_secs(5),
        |t| t.contains("estop"),
    )
    .await;
    assert!(row.contains("emergency stop"), "{row}");
    tokio::time::sleep(Duration::from_millis(500)).await;
    screenshot(&therapist, "history").await;

    // Closing the pages mid-run: the dead man stops the run within 2.5 s.
    click(&therapist, "button[data-view=run]").await;
    click(&therapist, "#start-button").await;
    wait_text(&therapist, "#run-state", Duration::from_secs(20), |t| {
        !t.is_empty() && t != "no run under way"
    })
    .await;
    let (_, state) = server.call("GET", "/api/run", None).await;
    let session = state["run"]["session"].as_i64().expect("a run under way");
    // The therapist's page first; the run goes on while the patient's is open.
    therapist.goto("about:blank").await.unwrap();
    // The page is gone once the navigation away has ended (on a loaded machine the browser
    // takes a good part of a second to get there, the page answering all the while).
    let closing = Instant::now();
    patient.goto("about:blank").await.unwrap();
    let closed = Instant::now();
    let row = server.session_ended(session, Duration::from_secs(10)).await;
    let after = closed.elapsed();
    eprintln!(
        "dead man: the run ended {after:?} after the last page closed ({:?} after the browser was told to close it)",
        closing.elapsed()
    );
    assert!(after < Duration::from_millis(2500), "{after:?}");
    // Not before the 2 s (less the page's last answer, at most 250 ms before it went).
    assert!(
        closing.elapsed() >= Duration::from_millis(1750),
        "{:?}",
        closing.elapsed()
    );
    assert_eq!(row["stopped"], "estop");

    therapist.close().await.unwrap();
    patient.close().await.unwrap();
}

/// The id of the therapist's view on screen and the page's address hash.
async fn view_and_hash(c: &Client) -> (String, String) {
    let shown = c
        .execute(
            "return [document.querySelector('.view.active').id, location.hash];",
            vec![],
        )
        .await
        .unwrap();
    (
        shown[0].as_str().unwrap().to_owned(),
        shown[1].as_str().unwrap().to_owned(),
    )
}

/// Waits until the therapist's page shows `view` at `#view`.
async fn wait_view(c: &Client, view: &str) {
    let deadline = Instant::now() + Duration::from_secs(5);
    let want = (format!("view-{view}"), format!("#{view}"));
    loop {
        let shown = view_and_hash(c).await;
        if shown == want {
            return;
        }
        assert!(Instant::now() < deadline, "{shown:?}, not {want:?}");
        tokio::time::sleep(Duration::from_millis(20)).await;
    }
}

/// The form's input `css`, as a number, once it holds one (the page fills its forms from
/// `GET /api/defaults` after it loads).
async fn number_in(c: &Client, css: &str) -> f64 {
    let deadline = Instant::now() + Duration::from_secs(5);
    loop {
        let field = c.find(Locator::Css(css)).await.unwrap();
        let value = field.prop("value").await.unwrap().unwrap_or_default();
        if let Ok(v) = value.parse() {
            return v;
        }
        assert!(Instant::now() < deadline, "{css}: '{value}'");
        tokio::time::sleep(Duration::from_millis(20)).await;
    }
}

/// The 5-DoF session from the browser: the patient form offers the command line's defaults,
/// each tab has its address (back, forward and a bookmark), the therapist starts a figure eight
/// with VARONE mounted (levels and motion chosen on the page; the wrist read from the real
/// handgrip's stream, `ui --imu-port` on `sim handgrip`), the wrist's angles show beside
/// the plane on both pages, the patient's gauge moving, and VARONE's figures come in the
/// summary and the history.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
#[ignore = "needs Debian's chromium and chromium-driver: scripts/test installs them and runs it"]
async fn a_therapist_runs_a_five_dof_session_and_the_patient_sees_the_wrist() {
    let _turn = ONE_SESSION_AT_A_TIME.lock().await;
    // The real handgrip's stream, from its emulator: the patient works deviation.
    let grip_scratch = common::Scratch::new("browser-fivedof-handgrip");
    let grip_link = grip_scratch.0.join("handgrip.pty");
    let _grip = common::handgrip_on(
        &grip_scratch,
        &grip_link,
        &["--duration", "60", "--motion", "deviation"],
    );
    let server = UiServer::start_ui(
        "browser-fivedof",
        "127.0.0.1:0",
        &["--imu-port", grip_link.to_str().unwrap()],
    );
    let driver = Driver::start();
    let profiles = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("ui-browser-fivedof");
    let therapist = driver.browser(&profiles.join("therapist")).await;
    let patient = driver.browser(&profiles.join("patient")).await;
    therapist.goto(&server.printed).await.unwrap();

    // The new patient's form: what `patient add` stores when only an id is given.
    let scratch = profiles.join("cli-data");
    let _ = std::fs::remove_dir_all(&scratch);
    let cli = |args: &[&str]| {
        let out = Command::new(env!("CARGO_BIN_EXE_nurse-ctl"))
            .arg("--json")
            .args(args)
            .env("NURSE_DATA_DIR", &scratch)
            .output()
            .unwrap();
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
        serde_json::from_slice::<serde_json::Value>(&out.stdout).unwrap()
    };
    cli(&["patient", "add", "P-CLI"]);
    let added = cli(&["patient", "show", "P-CLI"]);
    wait_text(
        &therapist,
        "#patient-list tbody",
        Duration::from_secs(5),
        |t| t.contains("No patients yet"),
    )
    .await;
    for key in ["upper_arm_mm", "forearm_mm"] {
        let offered = number_in(&therapist, &format!("#add-patient input[name={key}]")).await;
        assert_eq!(offered, added[key].as_f64().unwrap(), "{key}");
    }
    let arm = therapist
        .find(Locator::Css("#add-patient select[name=arm]"))
        .await
        .unwrap()
        .prop("value")
        .await
        .unwrap();
    assert_eq!(arm.as_deref(), added["arm"].as_str());
    type_into(&therapist, "#add-patient input[name=id]", "P-005").await;
    click(&therapist, "#add-patient button[type=submit]").await;
    wait_text(&therapist, "#patient-title", Duration::from_secs(5), |t| {
        t == "Patient P-005"
    })
    .await;
    // After an add, the form is back at the defaults.
    assert_eq!(
        number_in(&therapist, "#add-patient input[name=forearm_mm]").await,
        added["forearm_mm"].as_f64().unwrap()
    );

    // Each tab its address: back and forward walk the views, a bookmark opens one.
    wait_view(&therapist, "patients").await;
    for view in ["exercises", "run", "history"] {
        click(&therapist, &format!("button[data-view={view}]")).await;
        wait_view(&therapist, view).await;
    }
    therapist.back().await.unwrap();
    wait_view(&therapist, "run").await;
    therapist.back().await.unwrap();
    wait_view(&therapist, "exercises").await;
    therapist.forward().await.unwrap();
    wait_view(&therapist, "run").await;
    therapist.goto("about:blank").await.unwrap();
    therapist
        .goto(&format!("{}/#device", server.base))
        .await
        .unwrap();
    wait_view(&therapist, "device").await;

    // A figure eight of 10 s prescribed; the patient view on the second screen.
    let (status, rx) = server
        .call(
            "POST",
            "/api/patients/P-005/prescriptions",
            Some(&json!({ "exercise": "figure-eight", "scale": 0.7, "duration_s": 10.0 })),
        )
        .await;
    assert_eq!(status, 201, "{rx}");
    click(&therapist, "button[data-view=patients]").await;
    click(&therapist, "#patient-list tr[data-id=P-005]").await;
    wait_text(
        &therapist,
        "#prescriptions tbody",
        Duration::from_secs(5),
        |t| t.contains("figure-eight"),
    )
    .await;
    patient
        .goto(server.printed_patient.as_deref().unwrap())
        .await
        .unwrap();
    wait_text(&patient, "#message", Duration::from_secs(5), |t| {
        t.contains("Waiting")
    })
    .await;

    // VARONE mounted, levels 2, 4, 6, the wrist's deviation exercised.
    click(&therapist, "button[data-view=run]").await;
    click(&therapist, "#varone-mounted").await;
    for (name, level) in [("level_p", "2"), ("level_d", "4"), ("level_f", "6")] {
        type_into(&therapist, &format!("#start input[name={name}]"), level).await;
    }
    therapist
        .find(Locator::Css("#start select[name=motion]"))
        .await
        .unwrap()
        .select_by_value("deviation")
        .await
        .unwrap();
    click(&therapist, "#start-button").await;
    wait_text(&therapist, "#run-state", Duration::from_secs(20), |t| {
        t == "exercise"
    })
    .await;
    wait_text(
        &therapist,
        "#wrist-deviation",
        Duration::from_secs(5),
        |t| t.ends_with("deg (exercised)"),
    )
    .await;
    // The patient's gauge: the exercised joint, its angle moving between two reads.
    wait_text(&patient, "#wrist-joint", Duration::from_secs(5), |t| {
        t == "Deviation"
    })
    .await;
    assert!(
        patient
            .find(Locator::Css("#wrist-gauge"))
            .await
            .unwrap()
            .is_displayed()
            .await
            .unwrap()
    );
    let first = wait_text(&patient, "#wrist-angle", Duration::from_secs(5), |t| {
        t.ends_with('°')
    })
    .await;
    // A read 0.4 s later could fall as far past a turn of the cosine as the first before it:
    // the next reads until one differs, within a second.
    tokio::time::sleep(Duration::from_millis(400)).await;
    let second = wait_text(&patient, "#wrist-angle", Duration::from_secs(1), |t| {
        t.ends_with('°') && t != first
    })
    .await;
    let degrees = |t: &str| -> i32 { t.trim_end_matches('°').parse().unwrap() };
    assert_ne!(degrees(&first), degrees(&second), "{first} then {second}");
    assert!(text(&patient, "#wrist-target").await.ends_with('°'));
    screenshot(&therapist, "run-fivedof").await;
    screenshot(&patient, "patient-fivedof").await;

    // The summary: VARONE's block with its figures, as the run stored them.
    let stopped = wait_text(
        &therapist,
        "#summary-stopped",
        Duration::from_secs(40),
        |t| !t.is_empty(),
    )
    .await;
    assert_eq!(stopped, "completed");
    let (_, state) = server.call("GET", "/api/run", None).await;
    let result = &state["last"];
    assert_eq!(result["varone"]["source"], "handgrip", "{result}");
    let session = result["session"].as_i64().unwrap();
    // The summary: each line read when it says what it must.
    let summary = Duration::from_secs(5);
    wait_text(&therapist, "#summary-varone", summary, |t| {
        t == "deviation at levels 2, 4, 6"
    })
    .await;
    let rms = format!(
        "{:.2} deg",
        result["varone"]["rms_error_deg"].as_f64().unwrap()
    );
    wait_text(&therapist, "#summary-wrist-rms", summary, |t| t == rms).await;
    let (_, wrist) = server
        .call("GET", &format!("/api/sessions/{session}/varone"), None)
        .await;
    let sparc = format!("{:.2}", wrist["sparc"].as_f64().unwrap());
    wait_text(&therapist, "#summary-wrist-sparc", summary, |t| t == sparc).await;
    let rom = format!(
        "deviation {:.1}",
        wrist["range_of_motion_deg"][1].as_f64().unwrap()
    );
    wait_text(&therapist, "#summary-wrist-rom", summary, |t| {
        t.contains(&rom)
    })
    .await;
    screenshot(&therapist, "run-fivedof-summary").await;

    // The history's charts hold the session's VARONE figures.
    click(&therapist, "button[data-view=history]").await;
    wait_text(
        &therapist,
        "#sessions tbody tr:first-child",
        Duration::from_secs(5),
        |t| t.contains("deviation 2,4,6"),
    )
    .await;
    let charted = therapist
        .execute("return window.nurseWristProgress;", vec![])
        .await
        .unwrap();
    assert_eq!(charted.as_array().unwrap().last().unwrap(), &wrist);
    tokio::time::sleep(Duration::from_millis(500)).await;
    screenshot(&therapist, "history-fivedof").await;

    therapist.close().await.unwrap();
    patient.close().await.unwrap();
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
#[ignore = "needs Debian's chromium and chromium-driver: scripts/test installs them and runs it"]
async fn the_clinic_page_shows_two_devices_patients_and_prescribes() {
    // The sync client blocks: off the test's runtime.
    let (cluster, name, mut a, a1, rms, therapist) = tokio::task::block_in_place(|| {
        let cluster = cluster::shared();
        let name = cluster.new_database("browser_clinic");
        clinic_fill::init(&cluster, &name);
        let mut a = clinic_fill::device(&cluster, &name, "home-a");
        let mut b = clinic_fill::device(&cluster, &name, "home-b");
        let a1 = clinic_fill::patient(&mut a, "P-001", "right");
        let b1 = clinic_fill::patient(&mut b, "P-007", "left");
        let figures = |seq: i64, days_ago: f64, rms_mm: f64, range: f64| clinic_fill::Figures {
            seq,
            days_ago,
            stopped: "completed",
            rms_mm,
            range_deg: [range, 0.7 * range],
            repetitions: 3,
            assist: None,
            varone: None,
            hand: None,
        };
        for (seq, days, rms, range) in [
            (1, 20.0, 2.1, 22.0),
            (2, 13.0, 1.7, 27.0),
            (3, 6.0, 1.4, 31.0),
            (4, 1.0, 1.234, 35.0),
        ] {
            clinic_fill::session(&mut a, a1, &figures(seq, days, rms, range));
        }
        for (seq, days, rms, range) in [(1, 9.0, 2.5, 18.0), (2, 2.0, 2.2, 21.0)] {
            clinic_fill::session(&mut b, b1, &figures(seq, days, rms, range));
        }
        drop(b);
        let therapist = clinic_fill::therapist(&cluster, &name, "browser_therapist");
        (
            cluster,
            name,
            clinic_fill::OffRuntime(Some(a)),
            a1,
            1.234,
            therapist,
        )
    });
    let server = UiServer::start_with(
        "browser-clinic",
        "127.0.0.1:0",
        &[("NURSE_UI_CLINIC", &therapist)],
    );
    let driver = Driver::start();
    let c = driver.browser(&shots().join("profile-clinic")).await;
    c.goto(&server.printed).await.unwrap();
    // Both devices' patients, with their sessions per week.
    let list = wait_text(&c, "#clinic-patients tbody", Duration::from_secs(10), |t| {
        t.contains("home-a") && t.contains("home-b")
    })
    .await;
    assert!(list.contains("P-001") && list.contains("P-007"), "{list}");
    wait_text(&c, "#clinic-status", Duration::from_secs(10), |t| {
        t.contains("browser_therapist")
    })
    .await;
    // The latest session of one of them.
    click(&c, &format!("#clinic-patients tr[data-id='{a1}']")).await;
    let shown = wait_text(&c, "#latest-rms", Duration::from_secs(10), |t| {
        !t.is_empty()
    })
    .await;
    assert_eq!(shown, format!("{rms:.3}"));
    assert_eq!(
        c.find_all(Locator::Css("#repetitions tbody tr"))
            .await
            .unwrap()
            .len(),
        3
    );
    // A prescription the device could not play is refused with its reason; then one is written.
    click(&c, "#prescribe select[name=exercise] option[value=circle]").await;
    type_into(&c, "#prescribe input[name=scale]", "5").await;
    click(&c, "#prescribe-button").await;
    let refusal = wait_text(&c, "#refusal", Duration::from_secs(10), |t| !t.is_empty()).await;
    assert!(refusal.contains("leaves the workspace"), "{refusal}");
    type_into(&c, "#prescribe input[name=scale]", "0.8").await;
    type_into(&c, "#prescribe input[name=repeat]", "4").await;
    click(&c, "#prescribe-button").await;
    let rx = wait_text(&c, "#prescriptions tbody", Duration::from_secs(10), |t| {
        t.contains("circle")
    })
    .await;
    assert!(rx.contains("browser_therapist"), "{rx}");
    c.execute("window.scrollTo(0, 0)", vec![]).await.unwrap();
    screenshot(&c, "clinic").await;
    // The patient's device reads it, as its next sync will.
    let seen: Vec<(String, f64, i32)> = tokio::task::block_in_place(|| {
        a.get()
            .query(
                "SELECT exercise, scale, repetitions FROM clinic.prescriptions WHERE patient_id = $1",
                &[&a1],
            )
            .unwrap()
            .iter()
            .map(|r| (r.get(0), r.get(1), r.get(2)))
            .collect()
    });
    assert_eq!(seen, [("circle".to_owned(), 0.8, 4)]);
    c.close().await.unwrap();
    drop((cluster, name));
}

/// Issue 28: the clinic's page shows VARONE's trend (RMS and range of motion per joint) and the
/// hand's speed and SPARC beside the arm's, the latest session's figures, and its log as a
/// download that gives the bytes the device sent; VARONE levels prescribed on the page reach
/// the clinic's database under the therapist's name.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
#[ignore = "needs Debian's chromium and chromium-driver: scripts/test installs them and runs it"]
async fn the_clinic_page_shows_varone_and_the_hand_and_downloads_the_log() {
    use nurse_store::{HandFigures, VaroneFigures};
    let log: Vec<u8> = b"\x89MCAP0\r\n"
        .iter()
        .copied()
        .chain((0..4000u32).map(|i| (i % 251) as u8))
        .collect();
    let (cluster, name, mut a, a1, latest, therapist) = tokio::task::block_in_place(|| {
        let cluster = cluster::shared();
        let name = cluster.new_database("browser_clinic_varone");
        clinic_fill::init(&cluster, &name);
        let mut a = clinic_fill::device(&cluster, &name, "home-wrist");
        let a1 = clinic_fill::patient(&mut a, "P-028", "right");
        let mut latest = None;
        for (seq, rms_deg, flexion_deg, mean) in [
            (1, 3.1, 24.0, 35.0),
            (2, 2.6, 31.5, 41.0),
            (3, 2.2, 38.25, 48.5),
        ] {
            let figures = clinic_fill::Figures {
                seq,
                days_ago: 10.0 - 3.0 * seq as f64,
                stopped: "completed",
                rms_mm: 1.5,
                range_deg: [30.0, 20.0],
                repetitions: 2,
                assist: None,
                varone: Some(VaroneFigures {
                    motion: "flexion".into(),
                    levels: [3, 2, 5],
                    rms_error_deg: Some(rms_deg),
                    range_of_motion_deg: Some([4.5, 6.0, flexion_deg]),
                    sparc: Some(-1.7),
                }),
                hand: Some(HandFigures {
                    mean_speed_mm_s: mean,
                    peak_speed_mm_s: 2.5 * mean,
                    sparc: Some(-1.85),
                }),
            };
            let mut record = clinic_fill::session_record(a1, &figures);
            if seq == 3 {
                record.log = Some((record.id, log.clone()));
            }
            nurse_clinic::push::push_session(&mut a, &record, 1 << 20).expect("push a session");
            latest = Some(record.id);
        }
        let therapist = clinic_fill::therapist(&cluster, &name, "browser_varone_therapist");
        (
            cluster,
            name,
            clinic_fill::OffRuntime(Some(a)),
            a1,
            latest.unwrap(),
            therapist,
        )
    });
    let server = UiServer::start_with(
        "browser-clinic-varone",
        "127.0.0.1:0",
        &[("NURSE_UI_CLINIC", &therapist)],
    );
    let driver = Driver::start();
    let c = driver.browser(&shots().join("profile-clinic-varone")).await;
    c.goto(&server.printed).await.unwrap();
    wait_text(&c, "#clinic-patients tbody", Duration::from_secs(10), |t| {
        t.contains("P-028")
    })
    .await;
    click(&c, &format!("#clinic-patients tr[data-id='{a1}']")).await;
    let wrist = wait_text(&c, "#latest-varone", Duration::from_secs(10), |t| {
        !t.is_empty()
    })
    .await;
    assert_eq!(wrist, "flexion at levels 3,2,5, RMS 2.20 deg");
    assert_eq!(text(&c, "#latest-varone-rom").await, "4.5 / 6.0 / 38.3");
    assert_eq!(text(&c, "#latest-hand-speed").await, "48.5 / 121.3");
    assert_eq!(text(&c, "#latest-hand-sparc").await, "-1.85");
    // VARONE's trend as numbers, newest first.
    let trend = text(&c, "#varone-trend tbody").await;
    let rows: Vec<&str> = trend.lines().collect();
    assert_eq!(rows.len(), 3, "{trend}");
    assert!(
        rows[0].starts_with("#3") && rows[0].contains("2.20"),
        "{trend}"
    );
    assert!(
        rows[2].starts_with("#1") && rows[2].contains("4.5 / 6.0 / 24.0"),
        "{trend}"
    );
    // The log: downloaded with the page's own session, the bytes the device sent.
    let href = c
        .find(Locator::Css("#latest-log-download"))
        .await
        .unwrap()
        .attr("href")
        .await
        .unwrap()
        .unwrap();
    assert!(href.ends_with(&format!("/sessions/{latest}/log")), "{href}");
    let got = c
        .execute_async(
            "const done = arguments[arguments.length - 1];
             fetch(arguments[0]).then(async (r) => done({
                 status: r.status,
                 disposition: r.headers.get('content-disposition'),
                 bytes: Array.from(new Uint8Array(await r.arrayBuffer())),
             }));",
            vec![json!(href)],
        )
        .await
        .unwrap();
    assert_eq!(got["status"], 200, "{}", got["disposition"]);
    assert!(
        got["disposition"]
            .as_str()
            .unwrap()
            .contains(&format!("nurse-session-{latest}.mcap")),
        "{}",
        got["disposition"]
    );
    let bytes: Vec<u8> = got["bytes"]
        .as_array()
        .unwrap()
        .iter()
        .map(|b| b.as_u64().unwrap() as u8)
        .collect();
    assert!(bytes == log, "{} bytes, {} sent", bytes.len(), log.len());
    // VARONE levels prescribed for the next sessions at home.
    type_into(&c, "#prescribe-varone input[name=p]", "1").await;
    type_into(&c, "#prescribe-varone input[name=d]", "4").await;
    type_into(&c, "#prescribe-varone input[name=f]", "7").await;
    click(&c, "#prescribe-varone-button").await;
    let rx = wait_text(
        &c,
        "#varone-prescriptions tbody",
        Duration::from_secs(10),
        |t| t.contains("browser_varone_therapist"),
    )
    .await;
    assert!(rx.starts_with("1 4 7") || rx.starts_with("1\t4\t7"), "{rx}");
    c.execute(
        "document.getElementById('chart-hand-speed').scrollIntoView()",
        vec![],
    )
    .await
    .unwrap();
    screenshot(&c, "clinic-varone").await;
    let seen: Vec<(i32, i32, i32, String)> = tokio::task::block_in_place(|| {
        a.get()
            .query(
                "SELECT pronosupination, deviation, flexion, prescribed_by::text
                 FROM clinic.varone_prescriptions WHERE patient_id = $1",
                &[&a1],
            )
            .unwrap()
            .iter()
            .map(|r| (r.get(0), r.get(1), r.get(2), r.get(3)))
            .collect()
    });
    assert_eq!(seen, [(1, 4, 7, "browser_varone_therapist".to_owned())]);
    c.close().await.unwrap();
    drop((cluster, name));
}

/// Before this fix the therapist's EMERGENCY STOP left the screen (gone at 800 px wide, cut at
/// 1024 px, pushed off at 1400 px by a 60-character name without spaces) and the patient
/// view's STOP was cut at 800 px and gone at 600 px. At every width here, scrolled to the top
/// and to the bottom, the button must lie whole inside the window and be what a press at its
/// centre reaches; a press at the narrowest must be answered. Then, with the server frozen, the
/// page must say loudly that its stop was not confirmed.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
#[ignore = "needs Debian's chromium and chromium-driver: scripts/test installs them and runs it"]
async fn the_emergency_stop_stays_on_screen_at_every_width_and_with_any_name() {
    const WIDTHS: [u32; 7] = [320, 375, 600, 800, 1024, 1400, 1920];
    let server = UiServer::start("browser-widths", "127.0.0.1:0");
    let name = "W".repeat(60);
    let (status, _) = server
        .call(
            "POST",
            "/api/patients",
            Some(&json!({ "id": "P-001", "name": name })),
        )
        .await;
    assert_eq!(status, 201);
    let driver = Driver::start();
    let profiles = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("ui-browser-profiles");
    let c = driver.browser(&profiles.join("widths")).await;
    c.goto(&server.printed).await.unwrap();
    // The list is drawn once the page has its defaults and the patients: wait for the row.
    wait_text(&c, "#patient-list tbody", Duration::from_secs(5), |t| {
        t.contains("P-001")
    })
    .await;
    click(&c, "#patient-list tr[data-id='P-001']").await;
    wait_text(&c, "#who", Duration::from_secs(5), |t| t.contains(&name)).await;
    let check = r#"
        const [css, bottom] = arguments;
        window.scrollTo(0, bottom ? document.documentElement.scrollHeight : 0);
        const b = document.querySelector(css);
        const r = b.getBoundingClientRect();
        const w = document.documentElement.clientWidth, h = document.documentElement.clientHeight;
        const hit = document.elementFromPoint(r.left + r.width / 2, r.top + r.height / 2);
        return { inside: r.width > 0 && r.left >= 0 && r.top >= 0 && r.right <= w && r.bottom <= h,
                 reached: hit !== null && b.contains(hit), left: r.left, right: r.right,
                 top: r.top, bottom: r.bottom, width: w, height: h };
    "#;
    for (page, css) in [("therapist", "#estop"), ("patient", "#stop")] {
        if page == "patient" {
            c.goto(&format!("{}/patient.html", server.base))
                .await
                .unwrap();
            wait_text(&c, "#message", Duration::from_secs(5), |t| {
                t.contains("Waiting")
            })
            .await;
        }
        for width in WIDTHS {
            c.set_window_size(width, 700).await.unwrap();
            tokio::time::sleep(Duration::from_millis(150)).await;
            for bottom in [false, true] {
                let seen = c
                    .execute(check, vec![json!(css), json!(bottom)])
                    .await
                    .unwrap();
                assert!(
                    seen["inside"] == true && seen["reached"] == true,
                    "{page} at {width} px (scrolled to the {}): {seen}",
                    if bottom { "bottom" } else { "top" }
                );
            }
            screenshot(&c, &format!("stop-{page}-{width}px")).await;
        }
        // Pressable: at the narrowest, a press is answered.
        c.set_window_size(WIDTHS[0], 700).await.unwrap();
        tokio::time::sleep(Duration::from_millis(150)).await;
        c.execute("window.nurseStopAnswered = null;", vec![])
            .await
            .unwrap();
        click(&c, css).await;
        let deadline = Instant::now() + Duration::from_secs(5);
        while c
            .execute("return window.nurseStopAnswered;", vec![])
            .await
            .unwrap()
            .is_null()
        {
            assert!(
                Instant::now() < deadline,
                "{page}: the press at {} px is not answered",
                WIDTHS[0]
            );
            tokio::time::sleep(Duration::from_millis(20)).await;
        }
    }
    // A server that answers nothing (frozen): the page says so over everything within 1.5 s.
    common::signal(server.pid(), "STOP");
    click(&c, "#stop").await;
    let alarm = wait_text(&c, "#stop-alarm", Duration::from_secs(5), |t| {
        t.contains("NOT CONFIRMED")
    })
    .await;
    let times = c
        .execute(
            "return [window.nurseStopPressed, window.nurseStopAlarm];",
            vec![],
        )
        .await
        .unwrap();
    let after = Duration::from_secs_f64(
        (times[1].as_f64().expect("raised") - times[0].as_f64().expect("pressed")) / 1e3,
    );
    let seen = c
        .execute(check, vec![json!("#stop-alarm"), json!(false)])
        .await
        .unwrap();
    screenshot(&c, "stop-not-confirmed").await;
    common::signal(server.pid(), "CONT");
    assert!(alarm.contains("HARDWARE EMERGENCY STOP"), "{alarm}");
    // The page's bound is 1 s from the press; a loaded machine's timers may run a little late.
    assert!(
        after >= Duration::from_millis(1000) && after < Duration::from_millis(1500),
        "{after:?}"
    );
    assert_eq!(seen["inside"], true, "{seen}");
    c.close().await.unwrap();
}
