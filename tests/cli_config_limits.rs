//! Configurations the device cannot run, and files that are not files: each refused with exit
//! status 2 and one line before anything moves, and none of them able to hang `nurse-ctl`.

mod common;

use std::path::Path;
use std::process::{Command, Output, Stdio};
use std::time::{Duration, Instant};

use common::{Scratch, refused};

/// Longest a refusal may take; a command that blocks on a FIFO would take forever.
const REFUSAL_TIMEOUT: Duration = Duration::from_secs(20);

/// Runs `command`, killing it (and failing) if it has not ended within [`REFUSAL_TIMEOUT`].
fn run_bounded(mut command: Command) -> Output {
    let mut child = command
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("nurse-ctl starts");
    let started = Instant::now();
    while child.try_wait().expect("wait for nurse-ctl").is_none() {
        if started.elapsed() > REFUSAL_TIMEOUT {
            let _ = child.kill();
            let _ = child.wait();
            panic!("nurse-ctl still running after {REFUSAL_TIMEOUT:?}: it hung");
        }
        std::thread::sleep(Duration::from_millis(20));
    }
    child.wait_with_output().expect("nurse-ctl output")
}

/// `nurse-ctl --config path args`, bounded in time, must be refused naming `needle`, and leave
/// no run log behind.
fn assert_config_refused(data: &Scratch, path: &str, args: &[&str], needle: &str) {
    let mut all = vec!["--config", path];
    all.extend_from_slice(args);
    let out = run_bounded(data.command(&all));
    refused(&out, needle);
    assert!(out.stdout.is_empty(), "{all:?}: nothing on stdout");
    assert!(
        !data.0.join("logs").exists(),
        "{all:?}: a run log was started"
    );
}

/// Every setting at once at a value the device cannot run. Before the fix each of these was
/// accepted, the boards were energised and the run ended on a safety trip (exit 1) or did
/// not hold the arm at all; now each is refused naming the key, its value and the range.
#[test]
fn settings_the_device_cannot_run_are_refused_before_anything_moves() {
    let data = Scratch::new("device-limits");
    let cases: &[(&str, &str)] = &[
        // The tester's four.
        (
            "[gains]\nkp = 0\nkd = 0\nki = 0\nil = 0\nol = 0\ncl = 0\nel = 0\n",
            "[gains] kp = 0 is outside",
        ),
        (
            "[gains]\nkp = 32767\nkd = 32767\nki = 32767\nil = 32767\nol = 255\nel = 32767\n",
            "[gains] kp = 32767 is outside",
        ),
        (
            "[device]\ncounts_per_rev = 1\n",
            "counts_per_rev = 1 is outside",
        ),
        (
            "[geometry]\nh_mm = 18000\nl5_mm = 18000\nl6_mm = 36000\nab_mm = 9000\n\
             l7_mm = 27000\nl8_mm = 9000\nl9_mm = 36000\n",
            "[geometry] h_mm = 18000 is outside",
        ),
        // One key at a time, just past its bound.
        ("[gains]\nkd = 32767\n", "[gains] kd = 32767 is outside"),
        ("[gains]\nki = 32767\n", "[gains] ki = 32767 is outside"),
        ("[gains]\nol = 0\n", "[gains] ol = 0 is outside"),
        ("[gains]\ndb = 255\n", "[gains] db = 255 is outside"),
        ("[gains]\nsr = 255\n", "[gains] sr = 255 is outside"),
        ("[gains]\ncl = 2\n", "[gains] cl = 2 is even"),
        ("[gains]\ncl = 1\n", "[gains] cl = 1 (0.03 A) is outside"),
        (
            "[gains]\nel = 0\n",
            "[gains] el = 0 (0.00 deg) is outside 2367 to",
        ),
        ("[gains]\nel = 2366\n", "[gains] el = 2366"),
        (
            "[gains]\nel = 32767\n",
            "[gains] el = 32767 (41.54 deg) is outside",
        ),
        (
            "[limits]\nmax_following_error_deg = 10\n",
            "[gains] el = 4000 (5.07 deg) is outside 7889 to",
        ),
        (
            "[device]\ncounts_per_rev = 1000000\n[limits]\nmax_following_error_deg = 12\n",
            "max_following_error_deg = 12 is 33334 counts",
        ),
        (
            "[device]\ncounts_per_rev = 11999\n",
            "counts_per_rev = 11999",
        ),
        (
            "[device]\ncounts_per_rev = 1250001\n",
            "counts_per_rev = 1250001",
        ),
        (
            "[geometry]\nh_mm = 44\n",
            "[geometry] h_mm = 44 is outside 45 to 270",
        ),
    ];
    for (i, (text, needle)) in cases.iter().enumerate() {
        let path = data.0.join(format!("device-{i}.toml"));
        std::fs::write(&path, text).unwrap();
        assert_config_refused(
            &data,
            path.to_str().unwrap(),
            &["joint", "120", "60"],
            needle,
        );
    }
}

/// The bounds are where the device still works: the gains at the stiff and at the soft end of
/// their ranges, and the longest links, each run on the simulated device without a trip. A
/// bound set too loose (or the simulated device changed so that it no longer holds) fails
/// here.
#[test]
fn settings_at_the_bounds_run_on_the_simulated_device() {
    let data = Scratch::new("device-bounds");
    let stiff = "[gains]\nkp = 350\nkd = 800\nki = 87\nol = 50\ndb = 10\nsr = 4\n";
    let soft = "[gains]\nkp = 50\nkd = 0\nki = 12\nol = 50\ncl = 59\nel = 2367\n";
    let long = "[geometry]\nh_mm = 270\nl5_mm = 270\nl6_mm = 540\nab_mm = 135\n\
                l7_mm = 405\nl8_mm = 135\nl9_mm = 540\n";
    let runs: &[(&str, &[&str])] = &[
        (stiff, &["joint", "120", "60"]),
        (stiff, &["exercise", "run", "figure-eight"]),
        (soft, &["joint", "120", "60"]),
        (soft, &["exercise", "run", "figure-eight"]),
        (long, &["joint", "120", "60"]),
        (
            long,
            &["exercise", "run", "figure-eight", "--center", "0,636"],
        ),
    ];
    for (i, (text, args)) in runs.iter().enumerate() {
        let path = data.0.join(format!("bound-{i}.toml"));
        std::fs::write(&path, text).unwrap();
        let mut all = vec!["--config", path.to_str().unwrap()];
        all.extend_from_slice(args);
        let v = data.json(&all);
        assert_eq!(v["stopped"], "completed", "{text:?} {args:?}: {v}");
        if let Some(rms) = v["rms_error_mm"].as_f64() {
            assert!(rms < 1.5, "{text:?} {args:?}: RMS {rms} mm at F");
        }
    }
}

/// Before the fix `--config /dev/zero` was read until memory ran out, and a FIFO with no
/// writer blocked `nurse-ctl` for ever in `open`; a huge (sparse) file was read whole. Each is
/// now refused at once from its metadata, without being opened.
#[cfg(unix)]
#[test]
fn a_configuration_that_is_not_a_small_regular_file_is_refused_at_once() {
    let data = Scratch::new("config-files");
    let fifo = make_fifo(&data.0, "config.fifo");
    let huge = data.0.join("huge.toml");
    std::fs::File::create(&huge)
        .unwrap()
        .set_len(4 << 30)
        .unwrap();
    let goto = ["goto", "0", "424"];
    assert_config_refused(
        &data,
        "/dev/zero",
        &goto,
        "configuration /dev/zero is a character device, not a regular file",
    );
    let started = Instant::now();
    assert_config_refused(
        &data,
        fifo.to_str().unwrap(),
        &goto,
        "config.fifo is a FIFO, not a regular file",
    );
    assert!(
        started.elapsed() < Duration::from_secs(5),
        "the FIFO took {:?} to refuse",
        started.elapsed()
    );
    assert_config_refused(
        &data,
        huge.to_str().unwrap(),
        &goto,
        "huge.toml is 4294967296 bytes, above the 1048576 bytes",
    );
}

/// A symbolic link to a good configuration is read through: only what it points to counts.
#[cfg(unix)]
#[test]
fn a_link_to_a_configuration_is_followed() {
    let data = Scratch::new("config-link");
    let file = data.0.join("real.toml");
    std::fs::write(&file, "[gains]\nkp = 300\n").unwrap();
    let link = data.0.join("link.toml");
    std::os::unix::fs::symlink(&file, &link).unwrap();
    let out = run_bounded(data.command(&[
        "--json",
        "--config",
        link.to_str().unwrap(),
        "kin",
        "ik",
        "0",
        "424",
    ]));
    assert_eq!(
        out.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
}

/// `varone assess FILE` read its file with `std::fs::read`: a FIFO hung it and `/dev/zero`
/// exhausted memory. Both are now refused from the metadata.
#[cfg(unix)]
#[test]
fn varone_assess_reads_only_regular_files() {
    let data = Scratch::new("assess-files");
    let fifo = make_fifo(&data.0, "imu.fifo");
    for (path, needle) in [
        (
            "/dev/zero",
            "IMU stream /dev/zero is a character device, not a regular file",
        ),
        (
            fifo.to_str().unwrap(),
            "imu.fifo is a FIFO, not a regular file",
        ),
    ] {
        let started = Instant::now();
        let out = run_bounded(data.command(&["varone", "assess", path]));
        refused(&out, needle);
        assert!(
            started.elapsed() < Duration::from_secs(5),
            "{path} was slow"
        );
    }
}

/// A FIFO named `name` in `dir`, made with `mkfifo`.
#[cfg(unix)]
fn make_fifo(dir: &Path, name: &str) -> std::path::PathBuf {
    let fifo = dir.join(name);
    let status = Command::new("mkfifo")
        .arg(&fifo)
        .status()
        .expect("mkfifo runs");
    assert!(status.success(), "mkfifo {}", fifo.display());
    fifo
}
