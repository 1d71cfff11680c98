//! The bad-input campaign: everywhere a user can type or a file can be wrong, the built
//! `nurse-ctl` must refuse with exit status 2 and one line on stderr that names the value, and
//! nothing may move. One test per family of inputs; each is a table, and a failing row names
//! the input that failed.
//!
//! "Nothing moved" is shown the way a run leaves its traces: every run on the device writes a
//! log under the data folder's `logs/` and a session row in the database before its first
//! motion, so a refusal must leave neither. Every input here is refused before the device is
//! brought up, so no case runs a simulated motion and the file stays fast.

mod common;

use std::path::{Path, PathBuf};
use std::process::Output;

use common::Scratch;

/// One bad input: the arguments after `nurse-ctl`, and a piece of the one-line error that
/// names what is wrong.
struct Case {
    args: Vec<String>,
    needle: &'static str,
}

fn case(args: &[&str], needle: &'static str) -> Case {
    Case {
        args: args.iter().map(|a| (*a).to_owned()).collect(),
        needle,
    }
}

/// Files of the data folder's `logs/`, and session rows in its database: the traces of a run.
fn traces(data: &Path) -> (usize, i64) {
    let logs = std::fs::read_dir(data.join("logs")).map_or(0, Iterator::count);
    let sessions = rusqlite::Connection::open_with_flags(
        data.join("nurse.sqlite3"),
        rusqlite::OpenFlags::SQLITE_OPEN_READ_ONLY,
    )
    .and_then(|c| c.query_row("SELECT count(*) FROM sessions", [], |r| r.get(0)))
    .unwrap_or(0);
    (logs, sessions)
}

/// What is wrong with the outcome of a command that had to be refused: nothing when it exited
/// 2 with exactly one line on stderr containing `needle`, printed nothing on stdout (no half
/// result), and left no new trace of a run in `data`.
fn refusal_problems(out: &Output, needle: &str, data: &Path, before: (usize, i64)) -> Vec<String> {
    let stderr = String::from_utf8_lossy(&out.stderr);
    let stdout = String::from_utf8_lossy(&out.stdout);
    let mut problems = Vec::new();
    if out.status.code() != Some(2) {
        problems.push(format!("exit status {:?}, not 2", out.status.code()));
    }
    if stderr.trim_end().lines().count() != 1 || !stderr.starts_with("error: ") {
        problems.push("not one 'error: ...' line on stderr".to_owned());
    }
    if !stderr.contains(needle) {
        problems.push(format!("{needle:?} not in the error"));
    }
    if stderr.contains("panicked") || stderr.contains("RUST_BACKTRACE") {
        problems.push("a panic".to_owned());
    }
    if !stdout.trim().is_empty() {
        problems.push(format!("stdout: {}", stdout.trim()));
    }
    if traces(data) != before {
        problems.push("a log file or a session row appeared".to_owned());
    }
    if !problems.is_empty() {
        problems.push(format!("stderr: {}", stderr.trim_end()));
    }
    problems
}

/// Asserts one outcome was a clean refusal.
fn check_refused(label: &str, out: &Output, needle: &str, data: &Path, before: (usize, i64)) {
    let problems = refusal_problems(out, needle, data, before);
    assert!(problems.is_empty(), "{label}: {}", problems.join("; "));
}

/// Runs every case in `data`'s folder and checks each is refused; fails listing every case
/// that was not, each with the input and what went wrong.
fn run_cases(data: &Scratch, cases: &[Case]) {
    let mut failures = Vec::new();
    for c in cases {
        let args: Vec<&str> = c.args.iter().map(String::as_str).collect();
        let before = traces(&data.0);
        let out = data.run(&args);
        let problems = refusal_problems(&out, c.needle, &data.0, before);
        if !problems.is_empty() {
            failures.push(format!("nurse-ctl {args:?}: {}", problems.join("; ")));
        }
    }
    println!("{} inputs refused cleanly", cases.len() - failures.len());
    assert!(
        failures.is_empty(),
        "{} of {} inputs were not refused cleanly:\n{}",
        failures.len(),
        cases.len(),
        failures.join("\n")
    );
}

/// Writes `text` to a file in the scratch folder and returns its path as a string.
fn write_file(data: &Scratch, name: &str, text: &[u8]) -> String {
    let path = data.0.join(name);
    std::fs::write(&path, text).unwrap();
    path.display().to_string()
}

/// Every number typed at the command line, for every command that takes one.
#[test]
fn command_line_numbers() {
    let data = Scratch::new("bad-numbers");
    // Values no number option accepts, with the piece of the error that names them.
    let never = [
        ("NaN", "NaN"),
        ("nan", "nan"),
        ("inf", "inf"),
        ("-inf", "-inf"),
        ("infinity", "infinity"),
        ("10mm", "10mm"),
        ("90deg", "90deg"),
        ("1,5", "1,5"),
        ("0x10", "0x10"),
        ("", "''"),
        (" ", "' '"),
        ("1e999", "1e999"),
    ];
    // (command before the value, command after it): one row per number a user can type.
    let positions: &[(&[&str], &[&str])] = &[
        (&["kin", "ik"], &["400"]),
        (&["kin", "ik", "0"], &[]),
        (&["kin", "fk"], &["45"]),
        (&["kin", "fk", "135"], &[]),
        (&["goto"], &["400"]),
        (&["goto", "0"], &[]),
        (&["goto", "0", "424", "--speed"], &[]),
        (&["joint"], &["45"]),
        (&["joint", "135"], &[]),
        (&["joint", "135", "45", "--speed"], &[]),
        (&["workspace", "--step"], &[]),
        (&["exercise", "run", "circle", "--scale"], &[]),
        (&["exercise", "run", "circle", "--duration"], &[]),
        (&["exercise", "run", "circle", "--repeat"], &[]),
        (&["learn", "record", "r1", "--duration"], &[]),
        (&["learn", "replay", "r1", "--repeat"], &[]),
        (&["repeatability", "--cycles"], &[]),
        (&["repeatability", "--speed"], &[]),
        (&["repeatability", "--load-kg"], &[]),
        (&["repeatability", "--backlash-deg"], &[]),
        (&["patient", "add", "P1", "--upper-arm-mm"], &[]),
        (&["patient", "add", "P1", "--forearm-mm"], &[]),
        (&["patient", "prescribe", "P1", "circle", "--scale"], &[]),
        (&["patient", "prescribe", "P1", "circle", "--duration"], &[]),
        (&["patient", "prescribe", "P1", "circle", "--repeat"], &[]),
        (&["session", "show"], &[]),
        (&["status", "--baud"], &[]),
    ];
    let mut cases = Vec::new();
    for (before, after) in positions {
        for (value, needle) in never {
            let mut args = before.to_vec();
            args.push(value);
            args.extend_from_slice(after);
            cases.push(case(&args, needle));
        }
    }
    // Values refused by one option for its own reason: out of range, zero, negative, huge.
    cases.extend([
        case(&["kin", "ik", "1e308", "400"], "out of reach"),
        case(&["kin", "ik", "0", "-1e308"], "out of reach"),
        case(&["kin", "fk", "1e308", "45"], "joint limit"),
        case(&["kin", "fk", "-90", "45"], "-90"),
        case(&["kin", "fk", "135", "1e6"], "1000000"),
        case(&["goto", "1e308", "424"], "out of reach"),
        case(&["goto", "0", "424", "--speed", "0"], "0"),
        case(&["goto", "0", "424", "--speed", "-60"], "-60"),
        case(&["goto", "0", "424", "--speed", "1e308"], "--speed"),
        case(&["goto", "0", "424", "--speed", "1e-300"], "--speed"),
        case(&["joint", "1e308", "45"], "joint limit"),
        case(&["joint", "135", "-1e308"], "joint limit"),
        case(&["joint", "135", "45", "--speed", "0"], "0"),
        case(&["joint", "135", "45", "--speed", "-30"], "-30"),
        case(&["joint", "135", "45", "--speed", "1e308"], "rate limit"),
        case(&["joint", "130", "50", "--speed", "1e-300"], "--speed"),
        case(&["workspace", "--step", "0"], "0"),
        case(&["workspace", "--step", "-5"], "-5"),
        case(&["workspace", "--step", "1e-9"], "--step"),
        case(&["exercise", "run", "circle", "--scale", "0"], "0"),
        case(&["exercise", "run", "circle", "--scale", "-1"], "-1"),
        case(&["exercise", "run", "circle", "--scale", "1e308"], "circle"),
        case(
            &["exercise", "run", "circle", "--scale", "1e-300"],
            "--scale",
        ),
        case(&["exercise", "run", "circle", "--duration", "0"], "0"),
        case(&["exercise", "run", "circle", "--duration", "-8"], "-8"),
        case(
            &["exercise", "run", "circle", "--duration", "1e308"],
            "longer than",
        ),
        case(
            &["exercise", "run", "circle", "--duration", "1e-300"],
            "shortest",
        ),
        case(&["exercise", "run", "circle", "--repeat", "0"], "0"),
        case(&["exercise", "run", "circle", "--repeat", "-1"], "-1"),
        case(&["exercise", "run", "circle", "--repeat", "1.5"], "1.5"),
        case(&["exercise", "run", "circle", "--repeat", "1001"], "1001"),
        case(&["exercise", "run", "circle", "--repeat", "1e308"], "1e308"),
        case(
            &[
                "exercise",
                "run",
                "circle",
                "--repeat",
                "99999999999999999999",
            ],
            "99999999999999999999",
        ),
        case(
            &[
                "exercise",
                "run",
                "circle",
                "--repeat",
                "1000",
                "--duration",
                "600",
            ],
            "longer than",
        ),
        case(&["exercise", "run", "circle", "--center", "0"], "X_MM,Y_MM"),
        case(&["exercise", "run", "circle", "--center", "nan,424"], "nan"),
        case(&["exercise", "run", "circle", "--center", "0,inf"], "inf"),
        case(
            &["exercise", "run", "circle", "--center", "0mm,424mm"],
            "0mm",
        ),
        case(
            &["exercise", "run", "circle", "--center", "0,424,5"],
            "424,5",
        ),
        case(&["exercise", "run", "circle", "--center", ","], "''"),
        case(
            &["exercise", "run", "circle", "--center", "1e308,424"],
            "workspace",
        ),
        case(&["learn", "record", "r1", "--duration", "0"], "0"),
        case(&["learn", "record", "r1", "--duration", "-10"], "-10"),
        case(
            &["learn", "record", "r1", "--duration", "1e308"],
            "a recording lasts",
        ),
        case(
            &["learn", "record", "r1", "--duration", "1e-300"],
            "a recording lasts",
        ),
        case(&["learn", "replay", "r1", "--repeat", "0"], "0"),
        case(&["repeatability", "--cycles", "0"], "0"),
        case(&["repeatability", "--cycles", "1"], "1"),
        case(&["repeatability", "--cycles", "-3"], "-3"),
        case(&["repeatability", "--cycles", "4294967296"], "4294967296"),
        case(&["repeatability", "--speed", "0"], "0"),
        case(&["repeatability", "--speed", "-30"], "-30"),
        case(&["repeatability", "--speed", "1e308"], "rate limit"),
        case(&["repeatability", "--speed", "1e-300"], "--speed"),
        case(&["repeatability", "--load-kg", "-1"], "-1"),
        case(&["repeatability", "--load-kg", "1e308"], "--load-kg"),
        case(&["repeatability", "--backlash-deg", "-0.5"], "-0.5"),
        case(
            &["repeatability", "--backlash-deg", "1e308"],
            "--backlash-deg",
        ),
        case(&["patient", "add", "P1", "--upper-arm-mm", "0"], "0"),
        case(&["patient", "add", "P1", "--upper-arm-mm", "-300"], "-300"),
        case(
            &["patient", "add", "P1", "--upper-arm-mm", "1e308"],
            "plausible",
        ),
        case(&["patient", "add", "P1", "--forearm-mm", "35"], "plausible"),
        case(
            &["patient", "add", "P1", "--forearm-mm", "3500"],
            "plausible",
        ),
        case(
            &["patient", "prescribe", "P1", "circle", "--scale", "0"],
            "0",
        ),
        case(
            &["patient", "prescribe", "P1", "circle", "--repeat", "0"],
            "0",
        ),
        case(
            &["patient", "prescribe", "P1", "circle", "--repeat", "1001"],
            "1001",
        ),
        case(
            &["patient", "prescribe", "P1", "circle", "--center", "nan,1"],
            "nan",
        ),
        case(&["session", "show", "-1"], "-1"),
        case(&["session", "show", "1.5"], "1.5"),
        case(&["status", "--baud", "0"], "0"),
        case(&["status", "--baud", "-9600"], "-9600"),
        case(&["status", "--baud", "115201"], "115201"),
        case(&["status", "--baud", "9600baud"], "9600baud"),
        case(&["status", "--baud", "99999999999"], "99999999999"),
    ]);
    run_cases(&data, &cases);
    assert!(
        cases.len() > 390,
        "{} cases: the table lost rows",
        cases.len()
    );
}

/// Configuration files (`--config`): not TOML, unknown keys, wrong types, numbers out of
/// range, a linkage that does not close, limits out of order, a port that does not exist.
/// Each is given to `goto`, a command that would move, so the refusal must come first.
#[test]
fn config_files() {
    let data = Scratch::new("bad-config");
    let texts: &[(&str, &str)] = &[
        // Not TOML at all, or not text.
        ("this is not toml", "line 1"),
        ("[geometry\nh_mm = 180.0\n", "line 1"),
        ("[geometry]\nh_mm = 180.0\nh_mm = 181.0\n", "line 3"),
        ("[geometry]\nh_mm = \n", "line 2"),
        ("{\"geometry\": {}}", "line 1"),
        // Unknown sections and keys, so that a typo cannot fall back to a default.
        ("[wheels]\nx = 1\n", "wheels"),
        ("kp = 250\n", "kp"),
        ("[geometry]\nh_mn = 180.0\n", "h_mn"),
        ("[gains]\nKP = 250\n", "KP"),
        ("[limits]\nmax_rate = 100.0\n", "max_rate"),
        ("[device]\nbaud = 9600\n", "baud"),
        // Wrong types.
        ("geometry = 5\n", "geometry"),
        ("[geometry]\nh_mm = \"long\"\n", "h_mm"),
        ("[geometry]\nh_mm = \"180mm\"\n", "h_mm"),
        ("[geometry]\npantograph_side = \"up\"\n", "up"),
        ("[geometry]\npantograph_side = 1\n", "pantograph_side = 1"),
        ("[gains]\nkp = -1\n", "kp"),
        ("[gains]\nkp = 1.5\n", "kp"),
        ("[gains]\nkp = 70000\n", "kp"),
        ("[gains]\nkp = 40000\n", "kp = 40000"),
        ("[gains]\nol = 256\n", "ol"),
        ("[gains]\nsr = 0\n", "sr = 0"),
        ("[gains]\nkp = true\n", "kp"),
        ("[device]\nport = 5\n", "port"),
        ("[device]\ncycle_ms = \"20ms\"\n", "cycle_ms"),
        ("[device]\ncounts_per_rev = -1\n", "counts_per_rev"),
        ("[device]\ncounts_per_rev = 0\n", "counts_per_rev = 0"),
        ("[device]\ncounts_per_rev = 4294967296\n", "counts_per_rev"),
        // NaN, infinities, zero, negative and huge numbers.
        ("[geometry]\nh_mm = nan\n", "link H"),
        ("[geometry]\nh_mm = inf\n", "link H"),
        ("[geometry]\nh_mm = 0.0\n", "link H"),
        ("[geometry]\nh_mm = -180.0\n", "link H"),
        ("[geometry]\nh_mm = 1e308\n", "home pose"),
        ("[geometry]\nl9_mm = 0.0\n", "L9"),
        ("[geometry]\njoint_min_deg = nan\n", "joint limits [NaN"),
        ("[limits]\nmax_current_a = nan\n", "max_current_a = NaN"),
        ("[limits]\nmax_rate_deg_s = inf\n", "max_rate_deg_s"),
        ("[limits]\nmax_rate_deg_s = -1\n", "max_rate_deg_s = -1"),
        ("[limits]\nmax_rate_deg_s = 0\n", "max_rate_deg_s"),
        ("[limits]\nmax_accel_deg_s2 = 0\n", "max_accel_deg_s2"),
        (
            "[limits]\nmax_following_error_deg = -3\n",
            "max_following_error_deg",
        ),
        ("[limits]\nstatus_timeout_ms = 0\n", "status_timeout_ms"),
        ("[limits]\nstatus_timeout_ms = 1e308\n", "status_timeout_ms"),
        ("[limits]\njoint_margin_deg = nan\n", "joint_margin_deg"),
        ("[limits]\njoint_margin_deg = -1\n", "joint_margin_deg"),
        ("[limits]\njoint_margin_deg = 45\n", "joint_margin_deg"),
        ("[device]\ncycle_ms = nan\n", "cycle_ms"),
        ("[device]\ncycle_ms = 0\n", "cycle_ms"),
        ("[device]\ncycle_ms = -20\n", "cycle_ms"),
        ("[device]\ncycle_ms = 1e308\n", "cycle_ms"),
        ("[device]\ncycle_ms = 2.0\n", "cycle"),
        (
            "[device]\namps_per_adc_count = -inf\n",
            "amps_per_adc_count",
        ),
        ("[device]\ntorque_nmm_per_a = 0\n", "torque_nmm_per_a"),
        ("[device]\napproach_speed_mm_s = 0\n", "approach_speed_mm_s"),
        (
            "[device]\napproach_speed_mm_s = 1e-300\n",
            "approach_speed_mm_s",
        ),
        ("[device]\nhome_theta1_deg = nan\n", "home"),
        ("[device]\nhome_theta1_deg = 1e308\n", "home"),
        ("[device]\nhome_theta1_deg = 495.0\n", "home"),
        (
            "[device]\nhome_theta1_deg = 10.0\nhome_theta2_deg = 90.0\n",
            "assembly mode",
        ),
        // A linkage that does not close, and joint limits out of order.
        ("[geometry]\nl7_mm = 200.0\n", "L7"),
        ("[geometry]\nab_mm = 500.0\n", "geometry"),
        ("[geometry]\nl5_mm = 1000.0\n", "geometry"),
        (
            "[geometry]\njoint_min_deg = 180.0\njoint_max_deg = 0.0\n",
            "geometry",
        ),
        (
            "[geometry]\njoint_min_deg = 90.0\njoint_max_deg = 90.0\n",
            "geometry",
        ),
        ("[geometry]\njoint_min_deg = -400.0\n", "geometry"),
        // Ports.
        ("[device]\nport = \"\"\n", "port is empty"),
        ("[device]\nport = \" \"\n", "port is empty"),
        (
            "[device]\nport = \"/nonexistent/ttyUSB9\"\n",
            "/nonexistent/ttyUSB9",
        ),
    ];
    let mut cases = Vec::new();
    for (i, (text, needle)) in texts.iter().enumerate() {
        let path = write_file(&data, &format!("bad-{i}.toml"), text.as_bytes());
        cases.push(case(&["--config", &path, "goto", "0", "424"], needle));
    }
    // Files that are not there, not text, or not files.
    let binary = write_file(&data, "binary.toml", &[0xFF, 0xFE, 0x00, 0x9F, 0x92, 0x96]);
    let folder = data.0.join("a-folder.toml");
    std::fs::create_dir_all(&folder).unwrap();
    let missing = data.0.join("missing.toml").display().to_string();
    let folder = folder.display().to_string();
    for (path, needle) in [
        (missing.as_str(), "missing.toml"),
        (binary.as_str(), "binary.toml"),
        (folder.as_str(), "a-folder.toml"),
        ("", "--config"),
    ] {
        cases.push(case(&["--config", path, "goto", "0", "424"], needle));
    }
    run_cases(&data, &cases);
}

/// The data folder and the database: a folder that is a file, a database that is not SQLite,
/// one from a newer nurse-ctl, one of another program, and where the run's log or the workspace CSV cannot go.
#[test]
fn data_folder_and_database() {
    let data = Scratch::new("bad-data");
    let run_in = |dir: &Path, args: &[&str]| -> Output {
        data.command(args)
            .env("NURSE_DATA_DIR", dir)
            .output()
            .expect("nurse-ctl runs")
    };
    let commands: &[&[&str]] = &[
        &["patient", "list"],
        &["patient", "add", "P1"],
        &["session", "list"],
        &["exercise", "run", "circle"],
        &["learn", "record", "r1", "--duration", "2"],
        &["learn", "replay", "r1"],
    ];
    // A data folder that is a regular file, and one below a regular file.
    let file = PathBuf::from(write_file(&data, "not-a-folder", b"x"));
    let below = file.join("nurse");
    // A database file that is not SQLite, an empty-looking one with garbage after a header,
    // and one written by a future nurse-ctl (user_version above ours).
    let garbage = data.0.join("garbage");
    std::fs::create_dir_all(&garbage).unwrap();
    std::fs::write(
        garbage.join("nurse.sqlite3"),
        b"this is not a database at all\n".repeat(200),
    )
    .unwrap();
    let truncated = data.0.join("truncated");
    std::fs::create_dir_all(&truncated).unwrap();
    let mut header = b"SQLite format 3\0".to_vec();
    header.extend(std::iter::repeat_n(0xA5u8, 4000));
    std::fs::write(truncated.join("nurse.sqlite3"), header).unwrap();
    // A newer nurse-ctl's file carries nurse-ctl's application_id ("NRSE"); without it, the
    // same file is another program's.
    let future = data.0.join("future");
    std::fs::create_dir_all(&future).unwrap();
    {
        let c = rusqlite::Connection::open(future.join("nurse.sqlite3")).unwrap();
        c.execute_batch(
            "PRAGMA application_id = 1314018117;
             CREATE TABLE sessions (id INTEGER); PRAGMA user_version = 99;",
        )
        .unwrap();
    }
    let unmarked = data.0.join("unmarked");
    std::fs::create_dir_all(&unmarked).unwrap();
    {
        let c = rusqlite::Connection::open(unmarked.join("nurse.sqlite3")).unwrap();
        c.execute_batch("CREATE TABLE sessions (id INTEGER); PRAGMA user_version = 99;")
            .unwrap();
    }
    let folder_as_db = data.0.join("folder-as-db");
    std::fs::create_dir_all(folder_as_db.join("nurse.sqlite3")).unwrap();
    let dirs: [(&Path, &str); 7] = [
        (&file, "not-a-folder"),
        (&below, "not-a-folder"),
        (&garbage, "not a database"),
        (&truncated, "nurse.sqlite3"),
        (&future, "newer than this nurse-ctl"),
        (&unmarked, "not a nurse-ctl database"),
        (&folder_as_db, "nurse.sqlite3"),
    ];
    let mut count = 0;
    for (dir, needle) in dirs {
        for args in commands {
            let label = format!("NURSE_DATA_DIR={} nurse-ctl {args:?}", dir.display());
            let before = traces(dir);
            let out = run_in(dir, args);
            check_refused(&label, &out, needle, dir, before);
            count += 1;
        }
    }
    // The future database is left as found: not migrated down, not rewritten.
    let c = rusqlite::Connection::open(future.join("nurse.sqlite3")).unwrap();
    let version: i64 = c
        .query_row("PRAGMA user_version", [], |r| r.get(0))
        .unwrap();
    assert_eq!(version, 99);
    // The garbage file is left as found.
    assert!(
        std::fs::read(garbage.join("nurse.sqlite3"))
            .unwrap()
            .starts_with(b"this is not")
    );

    // Where a run's log or the workspace CSV cannot go.
    let nowhere = format!("{}/x.mcap", file.display());
    let log_folder = data.0.display().to_string();
    let csv_nowhere = format!("{}/map.csv", file.display());
    let cases = [
        case(&["--log", &nowhere, "goto", "0", "424"], "x.mcap"),
        case(&["--log", &log_folder, "goto", "0", "424"], "is a folder"),
        case(&["--log", &nowhere, "exercise", "run", "circle"], "x.mcap"),
        case(&["--log", &nowhere, "joint", "130", "50"], "x.mcap"),
        case(
            &["--log", &nowhere, "repeatability", "--cycles", "2"],
            "x.mcap",
        ),
        case(
            &["workspace", "--step", "50", "--csv", &csv_nowhere],
            "map.csv",
        ),
        case(
            &["workspace", "--step", "50", "--csv", &log_folder],
            "--csv",
        ),
        case(
            &["--port", "/nonexistent/ttyUSB9", "status"],
            "/nonexistent/ttyUSB9",
        ),
        case(
            &["--port", "/nonexistent/ttyUSB9", "goto", "0", "424"],
            "/nonexistent/ttyUSB9",
        ),
        case(&["--port", &log_folder, "status"], "serial port"),
        case(&["--port", "", "status"], "port"),
        case(&["sim", "serve", "--link", &nowhere], "--link"),
        case(
            &["sim", "serve", "--link", &file.display().to_string()],
            "File exists",
        ),
    ];
    run_cases(&data, &cases);
    assert!(count + cases.len() >= 40);
}

/// Opens the scratch database (after a `patient add` has created it) to damage rows by hand,
/// as a hand edit, a bad disk or another program could.
fn database(data: &Scratch) -> rusqlite::Connection {
    let c = rusqlite::Connection::open(data.0.join("nurse.sqlite3")).unwrap();
    // Some damage (an arm that is neither side) is what the schema's CHECKs forbid; a hand
    // edit with the checks off gets it in all the same.
    c.pragma_update(None, "ignore_check_constraints", true)
        .unwrap();
    c
}

/// A stored prescription, recording, patient or session row whose JSON or numbers are damaged:
/// refused with the table and the row named, never played.
#[test]
fn stored_rows() {
    let data = Scratch::new("bad-rows");
    data.json(&["patient", "add", "OK"]);
    let db = database(&data);
    let samples = |ts: &[f64], theta: f64| -> String {
        let v: Vec<_> = ts
            .iter()
            .map(|t| serde_json::json!({"t_s": t, "theta1_rad": 2.356, "theta2_rad": theta}))
            .collect();
        serde_json::to_string(&v).unwrap()
    };
    let smooth: Vec<f64> = (0..100).map(|i| f64::from(i) * 0.02).collect();
    // (patient, SQL that damages its one circle prescription, needle)
    let prescriptions = [
        ("RX-text", "scale = 'big'", "prescriptions row"),
        ("RX-zero", "scale = 0", "scale 0"),
        ("RX-neg", "scale = -1", "scale -1"),
        ("RX-inf", "scale = 9e999", "scale inf"),
        ("RX-reps", "repetitions = 1000000", "1000000 repetitions"),
        (
            "RX-reps64",
            "repetitions = 99999999999",
            "prescriptions row",
        ),
        ("RX-reps-neg", "repetitions = -5", "prescriptions row"),
        ("RX-dur0", "duration_s = 0", "duration_s 0"),
        (
            "RX-centre",
            "center_x_mm = 9e999, center_y_mm = 424",
            "centre",
        ),
        ("RX-blob", "scale = x'00ff'", "prescriptions row"),
    ];
    let mut cases = Vec::new();
    for (id, damage, needle) in prescriptions {
        data.json(&["patient", "add", id]);
        data.json(&["patient", "prescribe", id, "circle"]);
        db.execute_batch(&format!(
            "UPDATE prescriptions SET {damage} WHERE patient_id = '{id}'"
        ))
        .unwrap();
        cases.push(case(
            &["exercise", "run", "circle", "--patient", id],
            needle,
        ));
        cases.push(case(&["patient", "show", id], needle));
    }
    // A prescription that is a valid row but would play for a lifetime: shown, never played.
    data.json(&["patient", "add", "RX-dur"]);
    data.json(&["patient", "prescribe", "RX-dur", "circle"]);
    db.execute_batch("UPDATE prescriptions SET duration_s = 1e300 WHERE patient_id = 'RX-dur'")
        .unwrap();
    cases.push(case(
        &["exercise", "run", "circle", "--patient", "RX-dur"],
        "longer than",
    ));
    // Damaged patients: every command that reads the profile refuses it.
    let patients = [
        ("PT-arm", "arm = 'middle'", "neither left nor right"),
        ("PT-upper", "upper_arm_mm = 'long'", "patients row"),
        ("PT-fore", "forearm_mm = x'ff'", "patients row"),
        ("PT-zero", "upper_arm_mm = 0", "upper_arm_mm"),
        ("PT-inf", "forearm_mm = 9e999", "forearm_mm"),
    ];
    for (id, damage, needle) in patients {
        data.json(&["patient", "add", id]);
        db.execute_batch(&format!("UPDATE patients SET {damage} WHERE id = '{id}'"))
            .unwrap();
        cases.push(case(&["patient", "show", id], needle));
        cases.push(case(
            &["exercise", "run", "circle", "--patient", id],
            needle,
        ));
        cases.push(case(&["session", "progress", id], needle));
    }
    // Damaged recordings: replay refuses them, and record will not write over them.
    let recordings: Vec<(&str, String, &str)> = vec![
        ("rec-text", "'nope'".into(), "recordings row"),
        ("rec-object", "'{\"t_s\": 1}'".into(), "recordings row"),
        ("rec-empty", "'[]'".into(), "rec-empty"),
        (
            "rec-one",
            format!("'{}'", samples(&[0.0], 0.785)),
            "rec-one",
        ),
        (
            "rec-back",
            format!("'{}'", samples(&[0.0, 0.5, 0.2], 0.785)),
            "not later",
        ),
        (
            "rec-same",
            format!("'{}'", samples(&[0.0, 0.5, 0.5], 0.785)),
            "not later",
        ),
        (
            "rec-huge",
            "'[{\"t_s\":0,\"theta1_rad\":1e400,\"theta2_rad\":0}]'".into(),
            "recordings row",
        ),
        (
            "rec-long",
            format!("'{}'", samples(&[0.0, 1e300], 0.785)),
            "rec-long",
        ),
        ("rec-far", format!("'{}'", samples(&smooth, 1e6)), "rec-far"),
        ("rec-missing", "'[{\"t_s\":0}]'".into(), "recordings row"),
        ("rec-blob", "x'00ff00ff'".into(), "recordings row"),
        ("rec-int", "42".into(), "recordings row"),
    ];
    for (name, json, needle) in &recordings {
        db.execute_batch(&format!(
            "INSERT INTO recordings (name, duration_s, samples_json) VALUES ('{name}', 1.0, {json})"
        ))
        .unwrap();
        cases.push(case(&["learn", "replay", name], needle));
        cases.push(case(
            &["learn", "record", name, "--duration", "2"],
            "exists already",
        ));
    }
    // Damaged session rows: the history commands name the row.
    db.execute_batch(
        "INSERT INTO sessions (id, patient_id, exercise, stopped, rms_error_mm)
             VALUES (7001, 'OK', 'circle', 'completed', 'abc');
         INSERT INTO sessions (id, patient_id, exercise, stopped, started_at)
             VALUES (7002, NULL, 'circle', 'completed', x'00');",
    )
    .unwrap();
    cases.extend([
        case(&["session", "show", "7001"], "sessions row 7001"),
        case(&["session", "show", "7002"], "sessions row 7002"),
        case(&["session", "list"], "sessions row"),
        case(&["session", "list", "--patient", "OK"], "sessions row 7001"),
        case(&["session", "progress", "OK"], "sessions row 7001"),
        case(&["patient", "show", "OK"], "sessions row 7001"),
    ]);
    drop(db);
    run_cases(&data, &cases);
}

/// Names: unknown patients, exercises, recordings and sessions; names with path separators,
/// control characters, nothing in them, or too much.
#[test]
fn names() {
    let data = Scratch::new("bad-names");
    data.json(&["patient", "add", "P1"]);
    let long_id = "P".repeat(33);
    let long_rec = "r".repeat(65);
    let cases = [
        // Unknown.
        case(&["patient", "show", "P9"], "'P9' does not exist"),
        case(
            &["patient", "prescribe", "P9", "circle"],
            "'P9' does not exist",
        ),
        case(
            &["patient", "prescribe", "P1", "nothing"],
            "unknown exercise 'nothing'",
        ),
        case(
            &["patient", "prescribe", "P1", "CIRCLE"],
            "unknown exercise 'CIRCLE'",
        ),
        case(
            &["exercise", "run", "nothing"],
            "unknown exercise 'nothing'",
        ),
        case(
            &["exercise", "run", "circle", "--patient", "P9"],
            "'P9' does not exist",
        ),
        case(&["learn", "replay", "nothing"], "'nothing' does not exist"),
        case(
            &["learn", "replay", "nothing", "--patient", "P9"],
            "does not exist",
        ),
        case(
            &["learn", "record", "r1", "--patient", "P9"],
            "'P9' does not exist",
        ),
        case(&["session", "show", "999"], "session '999' does not exist"),
        case(&["session", "progress", "P9"], "'P9' does not exist"),
        case(
            &["session", "list", "--patient", "P9"],
            "'P9' does not exist",
        ),
        case(&["exercise", "frobnicate"], "frobnicate"),
        case(&["frobnicate"], "frobnicate"),
        case(&["goto", "0", "424", "--speeed", "60"], "--speeed"),
        // Path separators and parent folders.
        case(&["patient", "add", "../P1"], "../P1"),
        case(&["patient", "add", "a/b"], "a/b"),
        case(&["patient", "add", "a\\b"], "a\\b"),
        case(&["learn", "record", "../../etc/passwd"], "../../etc/passwd"),
        case(&["learn", "record", "a/b", "--duration", "2"], "a/b"),
        case(&["learn", "record", "/tmp/x", "--duration", "2"], "/tmp/x"),
        case(&["learn", "replay", "../r1"], "'../r1' does not exist"),
        case(&["exercise", "run", "../circle"], "'../circle'"),
        case(
            &["exercise", "run", "circle", "--patient", "../P1"],
            "'../P1' does not exist",
        ),
        // Control characters: named, escaped, on one line.
        case(&["patient", "add", "P\u{1b}[31m"], "P\\u{1b}[31m"),
        case(&["patient", "add", "P\n1"], "patient id"),
        case(&["patient", "add", "P\r1"], "patient id"),
        case(&["learn", "record", "r\t1"], "recording name"),
        case(&["learn", "record", "r\u{7}1"], "r\\u{7}1"),
        case(&["exercise", "run", "circ\u{1b}le"], "circ\\u{1b}le"),
        case(
            &["exercise", "run", "circle", "--patient", "P\u{8}1"],
            "P\\u{8}1",
        ),
        case(&["patient", "show", "P1\n"], "does not exist"),
        // Empty, too long, not ASCII.
        case(&["patient", "add", ""], "patient id ''"),
        case(&["patient", "add", " "], "patient id ' '"),
        case(&["patient", "add", &long_id], "1 to 32"),
        case(&["patient", "add", "Pé"], "Pé"),
        case(&["learn", "record", ""], "recording name ''"),
        case(&["learn", "record", &long_rec], "1 to 64"),
        case(&["exercise", "run", ""], "unknown exercise ''"),
        case(&["patient", "show", ""], "'' does not exist"),
        case(&["patient", "add", "P2", "--arm", "middle"], "middle"),
        case(&["patient", "add", "P2", "--arm", ""], "--arm"),
        // Taken already.
        case(&["patient", "add", "P1"], "exists already"),
    ];
    run_cases(&data, &cases);
    // An argument that is not UTF-8 at all.
    use std::os::unix::ffi::OsStrExt as _;
    let before = traces(&data.0);
    let out = data
        .command(&["patient", "add"])
        .arg(std::ffi::OsStr::from_bytes(b"P\xFF1"))
        .output()
        .unwrap();
    check_refused("patient add P\\xFF1", &out, "UTF-8", &data.0, before);
    // The refusals left the database as it was: one patient, nothing prescribed.
    let shown = data.json(&["patient", "list"]);
    assert_eq!(shown.as_array().map(Vec::len), Some(1), "{shown}");
    assert_eq!(
        data.json(&["patient", "show", "P1"])["prescriptions"],
        serde_json::json!([])
    );
}

// ----- one regression test per bug this campaign found ----------------------------------------
//
// Each of these inputs misbehaved before the campaign (the row of the family tables above that
// first caught it); the test keeps its name after what broke.

/// One input in a fresh data folder, which must be refused cleanly.
fn regression(name: &str, setup: impl FnOnce(&Scratch), args: &[&str], needle: &'static str) {
    let data = Scratch::new(name);
    setup(&data);
    run_cases(&data, &[case(args, needle)]);
}

#[test]
fn exercise_duration_1e308_hung_the_workspace_check() {
    regression(
        "reg-duration",
        |_| {},
        &["exercise", "run", "circle", "--duration", "1e308"],
        "longer than",
    );
}

#[test]
fn a_thousand_ten_minute_repetitions_hung_the_checks() {
    regression(
        "reg-repeat",
        |_| {},
        &[
            "exercise",
            "run",
            "circle",
            "--repeat",
            "1000",
            "--duration",
            "600",
        ],
        "longer than",
    );
}

#[test]
fn goto_and_joint_at_1e_300_planned_a_move_that_never_ends() {
    regression(
        "reg-goto-slow",
        |_| {},
        &["goto", "0", "424", "--speed", "1e-300"],
        "--speed",
    );
    regression(
        "reg-joint-slow",
        |_| {},
        &["joint", "130", "50", "--speed", "1e-300"],
        "--speed",
    );
}

#[test]
fn goto_speed_1e308_moved() {
    regression(
        "reg-goto-fast",
        |_| {},
        &["goto", "0", "424", "--speed", "1e308"],
        "--speed",
    );
}

#[test]
fn an_exercise_of_scale_or_duration_1e_300_played_nothing_and_succeeded() {
    regression(
        "reg-scale",
        |_| {},
        &["exercise", "run", "circle", "--scale", "1e-300"],
        "--scale",
    );
    regression(
        "reg-period",
        |_| {},
        &["exercise", "run", "circle", "--duration", "1e-300"],
        "shortest",
    );
}

#[test]
fn a_recording_of_1e_300_s_was_made_and_saved() {
    regression(
        "reg-short-rec",
        |_| {},
        &["learn", "record", "r1", "--duration", "1e-300"],
        "a recording lasts",
    );
}

#[test]
fn workspace_step_0_01_hung() {
    regression(
        "reg-step",
        |_| {},
        &["workspace", "--step", "0.01"],
        "--step",
    );
}

#[test]
fn a_database_that_is_not_sqlite_exited_1() {
    regression(
        "reg-not-db",
        |d| std::fs::write(d.0.join("nurse.sqlite3"), b"garbage".repeat(100)).unwrap(),
        &["patient", "list"],
        "not a database",
    );
}

#[test]
fn a_damaged_prescription_row_exited_1() {
    regression(
        "reg-rx",
        |d| {
            d.json(&["patient", "add", "P1"]);
            d.json(&["patient", "prescribe", "P1", "circle"]);
            database(d)
                .execute_batch("UPDATE prescriptions SET scale = 'big'")
                .unwrap();
        },
        &["patient", "show", "P1"],
        "prescriptions row",
    );
}

#[test]
fn a_million_stored_repetitions_were_played() {
    regression(
        "reg-rx-reps",
        |d| {
            d.json(&["patient", "add", "P1"]);
            d.json(&["patient", "prescribe", "P1", "circle"]);
            database(d)
                .execute_batch("UPDATE prescriptions SET repetitions = 1000000")
                .unwrap();
        },
        &["exercise", "run", "circle", "--patient", "P1"],
        "1000000 repetitions",
    );
}

#[test]
fn recording_over_a_damaged_recording_ran_then_exited_1() {
    regression(
        "reg-rec-over",
        |d| {
            d.json(&["patient", "add", "P1"]);
            database(d)
                .execute_batch(
                    "INSERT INTO recordings (name, duration_s, samples_json) VALUES ('r1', 1, 'nope')",
                )
                .unwrap();
        },
        &["learn", "record", "r1", "--duration", "2"],
        "exists already",
    );
}

#[test]
fn prescribing_an_unknown_exercise_was_stored() {
    regression(
        "reg-rx-name",
        |d| {
            d.json(&["patient", "add", "P1"]);
        },
        &["patient", "prescribe", "P1", "nothing"],
        "unknown exercise",
    );
}

#[test]
fn a_port_that_does_not_exist_exited_1() {
    regression(
        "reg-port",
        |_| {},
        &["--port", "/nonexistent/ttyUSB9", "status"],
        "/nonexistent/ttyUSB9",
    );
}

#[test]
fn a_log_or_csv_that_cannot_be_created_exited_1() {
    regression(
        "reg-log",
        |_| {},
        &["--log", "/proc/nurse/x.mcap", "goto", "0", "424"],
        "x.mcap",
    );
    regression(
        "reg-csv",
        |_| {},
        &["workspace", "--step", "50", "--csv", "/proc/nurse/m.csv"],
        "m.csv",
    );
}

#[test]
fn negative_values_were_named_by_their_first_digit() {
    regression(
        "reg-neg",
        |_| {},
        &["learn", "record", "r1", "--duration", "-10"],
        "-10 must be greater than zero",
    );
    regression("reg-inf", |_| {}, &["kin", "ik", "-inf", "400"], "'-inf'");
}

#[test]
fn a_config_type_error_did_not_name_the_key() {
    let data = Scratch::new("reg-toml-key");
    let path = write_file(&data, "c.toml", b"[geometry]\nh_mm = \"long\"\n");
    run_cases(
        &data,
        &[case(
            &["--config", &path, "goto", "0", "424"],
            "line 2, column 8 (h_mm = \"long\")",
        )],
    );
}
