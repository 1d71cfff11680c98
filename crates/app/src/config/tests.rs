//! The configuration's tests: parsing, refusals, the device bounds, the documented example.

use std::time::Duration;

use nurse_kinematics::Side;

use super::*;

#[test]
fn empty_file_is_the_prototype() {
    let c = Config::parse("").unwrap();
    assert_eq!(c.geometry, Geometry::prototype());
    assert_eq!(c.run, RunSettings::prototype());
}

#[test]
fn path_mode_keys_are_read() {
    let config =
        Config::parse("[device]\nmotion = \"stream\"\npath_rate_hz = 120\npath_horizon_ms = 100\n")
            .unwrap();
    assert_eq!(config.run.motion, crate::run::Motion::Stream);
    assert_eq!(config.run.path_rate, nurse_picservo::codec::PathRate::Hz120);
    assert_eq!(
        config.run.path_horizon,
        std::time::Duration::from_millis(100)
    );
    assert_eq!(Config::default().run.motion, crate::run::Motion::Path);
}

#[test]
fn keys_override_the_prototype() {
    let c = Config::parse(
        "[geometry]\njoint_max_deg = 170.0\npantograph_side = \"left\"\n[gains]\nkp = 300\n[device]\ncycle_ms = 10\n",
    )
    .unwrap();
    let p = c.geometry.params();
    assert!((p.joint_max_rad - 170f64.to_radians()).abs() < 1e-15);
    assert_eq!(p.pantograph_side, Side::Left);
    assert_eq!(p.h_mm, 180.0);
    assert_eq!(c.run.gains.gains.kp, 300);
    assert_eq!(c.run.cycle, Duration::from_millis(10));
    assert_eq!(c.port, None);
    let with_port = Config::parse("[device]\nport = \"/dev/ttyUSB1\"\n").unwrap();
    assert_eq!(with_port.port.as_deref(), Some("/dev/ttyUSB1"));
}

#[test]
fn refusals_name_the_key_and_the_reason() {
    let cases = [
        ("[geometry]\nh_mn = 180.0\n", "h_mn"),
        ("[geometry]\nh_mm = \"long\"\n", "invalid type"),
        ("[geometry]\nl7_mm = 200.0\n", "L7"),
        ("[gains]\nkp = 40000\n", "kp = 40000"),
        ("[gains]\nsr = 0\n", "sr = 0"),
        ("[limits]\nmax_rate_deg_s = -1\n", "max_rate_deg_s = -1"),
        (
            "[limits]\nmax_rate_deg_s = 1e308\n",
            "must be at most 720.0",
        ),
        ("[limits]\nmax_current_a = 7\n", "must be at most 6.5"),
        ("[limits]\nmax_current_a = nan\n", "max_current_a = NaN"),
        ("[device]\ncycle_ms = 1000\n", "cycle_ms = 1000"),
        (
            "[device]\nhome_theta1_deg = 10.0\nhome_theta2_deg = 90.0\n",
            "assembly mode",
        ),
        ("[wheels]\nx = 1\n", "wheels"),
        ("[device]\nport = \" \"\n", "port is empty"),
        ("[device]\nmotion = \"trapezoid\"\n", "unknown variant"),
        (
            "[device]\npath_rate_hz = 30\n",
            "path_rate_hz = 30 must be 60 or 120",
        ),
        (
            "[device]\npath_horizon_ms = 40\n",
            "path_horizon_ms = 40 must be between 52.8",
        ),
        (
            "[device]\ncycle_ms = 100\npath_horizon_ms = 120\n",
            "must be between 132.8",
        ),
        ("[device]\npath_horizon_ms = 300\n", "and 250"),
    ];
    for (text, needle) in cases {
        let err = Config::parse(text).unwrap_err();
        assert!(err.contains(needle), "{text:?}: {err}");
    }
}

/// The defaults pass the device check that every file passes, also when no file is given.
#[test]
fn the_defaults_pass_the_device_check() {
    let c = Config::default();
    assert_eq!(c.check_the_device_can_run(), Ok(()));
    assert_eq!(Config::load(None).unwrap().run, RunSettings::prototype());
}

/// The module documentation's example names every key the file has, and no other: the
/// documentation cannot fall behind the format.
#[test]
fn the_documented_example_names_every_key() {
    let source = include_str!("mod.rs");
    let mut section = String::new();
    let mut documented = std::collections::BTreeSet::new();
    for line in source
        .lines()
        .skip_while(|l| *l != "//! ```toml")
        .skip(1)
        .take_while(|l| *l != "//! ```")
    {
        let line = line.trim_start_matches("//!").trim();
        if let Some(name) = line.strip_prefix('[') {
            section = name.split(']').next().unwrap().to_owned();
        } else if let Some((key, _)) = line.split_once('=') {
            documented.insert(format!("{section}.{}", key.trim()));
        }
    }
    let config = Config {
        port: Some("/dev/ttyUSB0".into()),
        clinic: super::ClinicSettings {
            ca_file: Some("/etc/nurse/clinic-ca.pem".into()),
            ..super::ClinicSettings::default()
        },
        ..Config::default()
    };
    let mut keys: std::collections::BTreeSet<_> = ConfigFile::of(&config)
        .keys_and_values()
        .into_keys()
        .collect();
    // The one key never written back: the clinic's URL holds the device's password.
    assert!(!keys.contains("clinic.url"));
    keys.insert("clinic.url".to_owned());
    assert_eq!(documented, keys);
}

/// The example in this module's documentation is a configuration the device can run.
#[test]
fn the_documented_example_is_accepted() {
    let source = include_str!("mod.rs");
    let example: String = source
        .lines()
        .skip_while(|l| *l != "//! ```toml")
        .skip(1)
        .take_while(|l| *l != "//! ```")
        .map(|l| format!("{}\n", l.trim_start_matches("//!").trim_start()))
        .collect();
    assert!(example.contains("[device]"), "{example}");
    let c = Config::parse(&example).unwrap();
    assert_eq!(c.run.gains, RunSettings::prototype().gains);
    assert_eq!(c.geometry, Geometry::prototype());
}

/// Before the device check these were all accepted, and the motors energised before the
/// supervisor tripped (or never held the arm). Each bound accepts its edge and refuses
/// one step past it, naming the key, the value and the range.
#[test]
fn each_device_bound_takes_its_edge_and_refuses_past_it() {
    let edges = [
        (
            "[gains]\nkp = 50\nki = 12\n",
            "[gains]\nkp = 49\n",
            "kp = 49 is outside 50 to 350",
        ),
        (
            "[gains]\nkp = 350\n",
            "[gains]\nkp = 351\n",
            "kp = 351 is outside 50 to 350",
        ),
        (
            "[gains]\nkd = 0\n",
            "[gains]\nkd = 801\n",
            "kd = 801 is outside 0 to 800",
        ),
        ("[gains]\nkd = 800\n", "[gains]\nkd = 32767\n", "kd = 32767"),
        (
            "[gains]\nki = 62\n",
            "[gains]\nki = 63\n",
            "ki = 63 is outside 0 to 62",
        ),
        (
            "[gains]\nol = 50\n",
            "[gains]\nol = 49\n",
            "ol = 49 is outside 50 to 255",
        ),
        (
            "[gains]\ndb = 10\n",
            "[gains]\ndb = 11\n",
            "db = 11 is outside 0 to 10",
        ),
        (
            "[gains]\nsr = 4\n",
            "[gains]\nsr = 5\n",
            "sr = 5 is outside 1 to 4",
        ),
        (
            "[gains]\ncl = 59\n",
            "[gains]\ncl = 57\n",
            "cl = 57 (1.46 A) is outside 59",
        ),
        (
            "[gains]\ncl = 255\n",
            "[gains]\ncl = 254\n",
            "cl = 254 is even",
        ),
        (
            "[gains]\nel = 2367\n",
            "[gains]\nel = 2366\n",
            "el = 2366 (3.00 deg) is outside 2367 to 23667",
        ),
        (
            "[gains]\nel = 23667\n",
            "[gains]\nel = 23668\n",
            "el = 23668",
        ),
        (
            "[device]\ncounts_per_rev = 12000\n[gains]\nel = 100\n",
            "[device]\ncounts_per_rev = 11999\n",
            "counts_per_rev = 11999 is outside 12000 to 1250000",
        ),
        (
            "[device]\ncounts_per_rev = 1250000\n[gains]\nel = 10417\n",
            "[device]\ncounts_per_rev = 1250001\n",
            "counts_per_rev = 1250001",
        ),
        (
            "[limits]\nmax_following_error_deg = 30\n[gains]\nel = 23667\n",
            "[limits]\nmax_following_error_deg = 30\n",
            "el = 4000 (5.07 deg) is outside 23667 to 23667",
        ),
        (
            "[geometry]\nh_mm = 45\n",
            "[geometry]\nh_mm = 44.9\n",
            "h_mm = 44.9 is outside 45 to 270",
        ),
        (
            "[geometry]\nl5_mm = 270\nh_mm = 270\nl6_mm = 540\nab_mm = 135\nl7_mm = 405\nl8_mm = 135\nl9_mm = 540\n",
            "[geometry]\nl5_mm = 271\nh_mm = 270\nl6_mm = 540\nab_mm = 135\nl7_mm = 405\nl8_mm = 135\nl9_mm = 540\n",
            "l5_mm = 271 is outside 45 to 270",
        ),
    ];
    for (edge, past, needle) in edges {
        if let Err(e) = Config::parse(edge) {
            panic!("{edge:?} refused: {e}");
        }
        let err = Config::parse(past).unwrap_err();
        assert!(err.contains(needle), "{past:?}: {err}");
    }
}

/// Issue 29: a TOML syntax error on the `[clinic] url` line quoted the line, password and
/// all, in the error (which reaches the terminal and any log of stderr).
#[test]
fn a_toml_error_on_the_clinic_url_line_hides_the_password() {
    for line in [
        "url = \"postgresql://nurse_device_home1:s3cr3tpw@clinic.example:5432/clinic",
        "url = postgresql://nurse_device_home1:s3cr3tpw@clinic.example/clinic",
        "url = \"postgresql://nurse_device_home1:s3cr3tpw@clinic.example/clinic\" x",
        "url = \"host=clinic.example password=s3cr3tpw\" 3",
    ] {
        let err = Config::parse(&format!("[clinic]\n{line}\n")).unwrap_err();
        assert!(err.starts_with("line 2, column "), "{err}");
        assert!(!err.contains("s3cr3t"), "{line:?}: {err}");
        assert!(!err.contains("cr3tpw"), "{line:?}: {err}");
    }
}

#[test]
fn a_toml_error_names_its_line() {
    let err = Config::parse("[geometry]\n\nh_mm = \n").unwrap_err();
    assert!(err.starts_with("line 3, column "), "{err}");
    assert!(!err.contains('\n'), "{err}");
}

/// Every key the file may hold, with values of every kind a hand edit could give it.
fn config_text() -> impl proptest::strategy::Strategy<Value = String> {
    use proptest::prelude::*;
    // Every key the file has (serde lists them), a port, and a section it has not.
    let mut every_key: Vec<(String, String)> = ConfigFile::of(&Config::default())
        .keys_and_values()
        .into_keys()
        .map(|k| {
            let (section, key) = k.split_once('.').expect("section.key");
            (section.to_owned(), key.to_owned())
        })
        .collect();
    every_key.push(("device".into(), "port".into()));
    every_key.push(("wheels".into(), "x".into()));
    let keys = prop::sample::select(every_key);
    let values = prop_oneof![
        any::<f64>().prop_map(|v| format!("{v:?}")),
        any::<i64>().prop_map(|v| v.to_string()),
        prop::sample::select(vec![
            "nan",
            "inf",
            "-inf",
            "0",
            "-0.0",
            "1e308",
            "\"left\"",
            "\"\"",
            "true",
            "[1]",
            "{}",
            "\"/dev/null\"",
            "180.0",
            "45",
            "135.0",
        ])
        .prop_map(str::to_owned),
        "[ -~]{0,12}",
    ];
    prop::collection::vec((keys, values), 0..8).prop_map(|entries| {
        entries
            .into_iter()
            .map(|((section, key), value)| format!("[{section}]\n{key} = {value}\n"))
            .collect()
    })
}

proptest::proptest! {
    /// The parser refuses or accepts, never panics, whatever the text; a refusal is one
    /// line, and an accepted file gives a geometry and settings the run loop can use.
    #[test]
    fn parsing_never_panics(text in proptest::prelude::any::<String>()) {
        if let Err(e) = Config::parse(&text) {
            proptest::prop_assert!(!e.contains('\n'), "{}", e);
        }
    }

    #[test]
    fn every_key_with_any_value_is_checked(text in config_text()) {
        match Config::parse(&text) {
            Ok(c) => {
                let r = &c.run;
                proptest::prop_assert!(r.cycle >= Duration::from_millis(2));
                proptest::prop_assert!(r.limits.max_rate_rad_s.is_finite());
                proptest::prop_assert!(r.limits.status_timeout_s.is_finite());
                proptest::prop_assert!(r.approach_speed_mm_s > 0.0);
                proptest::prop_assert!(c.geometry.forward(r.home).is_ok());
            }
            Err(e) => proptest::prop_assert!(!e.contains('\n'), "{}", e),
        }
    }
}

/// The `[clinic]` section: its URL checked without being repeated, its log limit bounded by
/// the clinic's, and the URL kept out of everything written back.
#[test]
fn the_clinic_section_is_checked_and_its_url_never_shown() {
    let config = Config::parse(
        "[clinic]\nurl = \"postgresql://dev:s3cret@clinic.example/clinic\"\nlog_limit_mib = 2\n\
         auto_sync = false\n",
    )
    .unwrap();
    assert_eq!(config.clinic.log_limit_mib, 2);
    assert!(!config.clinic.auto_sync);
    assert!(config.clinic.url.is_some());
    assert!(!format!("{config:?}").contains("s3cret"));
    assert!(!format!("{:?}", config.metadata()).contains("s3cret"));
    let err =
        Config::parse("[clinic]\nurl = \"postgresql://dev:s3cret@host:notaport/c\"\n").unwrap_err();
    assert!(
        err.starts_with("[clinic] url: not a PostgreSQL connection URL"),
        "{err}"
    );
    assert!(!err.contains("s3cret"), "{err}");
    let err = Config::parse("[clinic]\nlog_limit_mib = 65\n").unwrap_err();
    assert!(err.contains("0 to 64"), "{err}");
    assert!(Config::default().clinic.auto_sync);
}

/// `[limits] assist_force_n`: by default what the drives give at F continuously in every
/// direction (1657 N mm through k H = 720 mm: 2.30 N); at most what they give at 80 % of the
/// supervisor's 3 A (0.8 x 3 x 1104.7 / 720 = 3.68 N), the refusal naming that value and the
/// key; a lowered current limit lowers both the ceiling and, below it, the default.
#[test]
fn the_assist_force_defaults_to_the_drives_continuous_force_and_is_capped() {
    let c = Config::parse("").unwrap();
    assert!(
        (c.run.assist_force_n - 1657.0 / 720.0).abs() < 1e-9,
        "{}",
        c.run.assist_force_n
    );
    let largest = c.run.largest_assist_force_n(&c.geometry);
    assert!(
        (largest - 0.8 * 3.0 * 1657.0 / 1.5 / 720.0).abs() < 1e-9,
        "{largest}"
    );
    assert!((largest - 3.68).abs() < 0.005, "{largest}");
    let given = Config::parse("[limits]\nassist_force_n = 1.5\n").unwrap();
    assert_eq!(given.run.assist_force_n, 1.5);
    assert_eq!(given.metadata()["limits.assist_force_n"], "1.5");
    let refused = Config::parse("[limits]\nassist_force_n = 4\n").unwrap_err();
    assert!(
        refused.contains("[limits] assist_force_n = 4") && refused.contains("at most 3.68 N"),
        "{refused}"
    );
    assert!(Config::parse("[limits]\nassist_force_n = 3.68\n").is_ok());
    let negative = Config::parse("[limits]\nassist_force_n = -1\n").unwrap_err();
    assert!(negative.contains("assist_force_n = -1"), "{negative}");
    let weak = Config::parse("[limits]\nmax_current_a = 1.5\n").unwrap();
    let weak_largest = 0.8 * 1.5 * 1657.0 / 1.5 / 720.0;
    assert!(
        (weak.run.assist_force_n - weak_largest).abs() < 1e-9,
        "{}",
        weak.run.assist_force_n
    );
}
