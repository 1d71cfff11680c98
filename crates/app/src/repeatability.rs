//! `repeatability`: the ISO 9283 pose test of the design paper (section 6.3). F visits the
//! five critical positions in turn, `--cycles` times, always in the same order so that each
//! is approached from the same direction; after each arrival it settles and where F really is
//! gets measured. Per position: accuracy |mean - commanded| and repeatability L + 3 S.

use nurse_controller::analysis::PoseStats;
use nurse_kinematics::Point;
use serde::Serialize;

use crate::Context;
use crate::config::Config;
use crate::failure::Refusal;
use crate::preflight::refuse_unreachable;
use crate::run::DeviceRun;
use crate::run::Stopped;

/// The five critical positions of the design paper: corners and centre of a rectangle.
pub const CRITICAL_POSITIONS: [(&str, Point); 5] = [
    ("A", Point::new(-496.0, 700.0)),
    ("B", Point::new(496.0, 700.0)),
    ("C", Point::new(-496.0, 148.0)),
    ("D", Point::new(496.0, 148.0)),
    ("E", Point::new(0.0, 424.0)),
];

/// Joint margin for this test, degrees. C and D lie 0.30 degrees from the collision limits
/// (theta1 = 179.70, theta2 = 0.30), inside the supervisor's default 2-degree margin, and the
/// prototype reached them; the test's moves are slow joint moves that end at rest on their
/// target, so a tenth of a degree more than the boards' settling error is kept instead.
pub const ISO_MARGIN_DEG: f64 = 0.2;

/// Settling time at each position before the measurement, s.
const SETTLE_S: f64 = 0.3;

/// The heaviest load on F the simulated device models, kg: an arm resting on the handle
/// weighs a few kilograms; far beyond, the contact model leaves its range (1e308 kg gives an
/// infinite force).
const MAX_LOAD_KG: f64 = 20.0;

/// The visits of each position one test may make: a spread needs two.
pub const CYCLES: std::ops::RangeInclusive<u32> = 2..=1000;

/// The largest gearhead backlash the simulated device models, degrees.
const MAX_BACKLASH_DEG: f64 = 10.0;

/// Standard gravity, m/s^2.
const G: f64 = 9.81;

/// What a `repeatability` test is asked for (`nurse-ctl repeatability`'s options).
#[derive(Debug, Clone, Copy)]
pub struct RepeatabilityRequest {
    /// Visits of each position (ISO 9283 asks for 30), in [`CYCLES`].
    pub cycles: u32,
    /// Peak motor rate of the moves between positions, deg/s.
    pub speed: f64,
    /// Load carried on F, kg (the prototype's test: 0.529); simulated device only.
    pub load_kg: f64,
    /// Gearhead backlash of both motors, degrees at the output; simulated device only.
    pub backlash_deg: f64,
}

/// The figures of one critical position.
#[derive(Debug, Serialize)]
pub struct PositionResult {
    /// The position's name in the paper (A to E).
    pub name: &'static str,
    /// Commanded point, mm.
    pub x_mm: f64,
    /// Commanded point, mm.
    pub y_mm: f64,
    /// ISO 9283 positioning accuracy AP: distance from the commanded point to the mean, mm.
    pub accuracy_mm: f64,
    /// ISO 9283 repeatability RP = L + 3 S, mm.
    pub repeatability_mm: f64,
    /// Mean attained point, mm.
    pub mean_x_mm: f64,
    /// Mean attained point, mm.
    pub mean_y_mm: f64,
}

/// The result of `repeatability`, as `--json` prints it.
#[derive(Debug, Serialize)]
pub struct RepeatabilityResult {
    /// Visits of each position.
    pub cycles: u32,
    /// Peak motor rate of the moves, deg/s.
    pub speed_deg_s: f64,
    /// Load on F, kg.
    pub load_kg: f64,
    /// Gearhead backlash, degrees.
    pub backlash_deg: f64,
    /// `simulated_plant` (the physics' own F, as an external instrument would measure it) or
    /// `encoders`.
    pub measured_by: &'static str,
    /// The figures per position that was visited at least once.
    pub positions: Vec<PositionResult>,
    /// `completed`, `estop` or `fault`.
    pub stopped: &'static str,
    /// The run's MCAP log.
    pub log: String,
}

/// What a `repeatability` test measured: its result, and every point F attained (for the
/// scatter about each critical position).
#[derive(Debug)]
pub struct RepeatabilityRun {
    /// The figures `nurse-ctl repeatability` prints.
    pub result: RepeatabilityResult,
    /// Per critical position (in [`CRITICAL_POSITIONS`] order), where F was after each visit,
    /// mm; fewer than `cycles` if the run stopped early.
    pub attained: Vec<Vec<Point>>,
    /// How the run ended.
    pub stopped: Stopped,
}

/// Carries out the test of `args`, printing nothing, and returns what it measured.
///
/// # Errors
/// A refusal (nothing moved), or a failure to bring up the device or write the log.
pub fn measure(
    args: &RepeatabilityRequest,
    config: &Config,
    global: &Context,
) -> anyhow::Result<RepeatabilityRun> {
    let mut config = config.clone();
    let margin = &mut config.run.limits.joint_margin_rad;
    *margin = margin.min(ISO_MARGIN_DEG.to_radians());
    let config = &config;
    let limits = &config.run.limits;
    if !CYCLES.contains(&args.cycles) {
        return Err(Refusal::new(format!(
            "--cycles {} is outside {}..={}",
            args.cycles,
            CYCLES.start(),
            CYCLES.end()
        ))
        .into());
    }
    if !args.speed.is_finite() {
        return Err(Refusal::new(format!("--speed {} is not a number", args.speed)).into());
    }
    if args.speed.to_radians() > limits.max_rate_rad_s {
        return Err(Refusal::limit(
            format!(
                "--speed {} deg/s is above the {:.1} deg/s rate limit ([limits] max_rate_deg_s)",
                args.speed,
                limits.max_rate_rad_s.to_degrees()
            ),
            "rate",
        )
        .into());
    }
    if args.speed < crate::preflight::MIN_JOINT_SPEED_DEG_S {
        return Err(Refusal::new(format!(
            "--speed {} deg/s is below the slowest move, {} deg/s",
            args.speed,
            crate::preflight::MIN_JOINT_SPEED_DEG_S
        ))
        .into());
    }
    for (option, value, max) in [
        ("--load-kg", args.load_kg, MAX_LOAD_KG),
        ("--backlash-deg", args.backlash_deg, MAX_BACKLASH_DEG),
    ] {
        if !(value >= 0.0 && value.is_finite()) {
            return Err(
                Refusal::new(format!("{option} {value} must be a number of at least 0")).into(),
            );
        }
        if value > max {
            return Err(Refusal::new(format!(
                "{option} {value} is above the {max} the simulated device models"
            ))
            .into());
        }
    }
    if global.port.is_some() && (args.load_kg != 0.529 || args.backlash_deg != 0.0) {
        return Err(Refusal::new("--load-kg and --backlash-deg set the simulated device; on the real robot put the load on F and leave them out").into());
    }
    for (name, point) in CRITICAL_POSITIONS {
        refuse_unreachable(config, point).map_err(|e| Refusal {
            message: format!("position {name}: {}", e.message),
            limit: e.limit,
        })?;
    }
    let mut plant = nurse_sim::PlantConfig {
        geometry: config.geometry,
        ..nurse_sim::PlantConfig::default()
    };
    plant.contact.normal_load_f_n = args.load_kg * G;
    for drive in &mut plant.drives {
        drive.gearhead.backlash_rad = args.backlash_deg.to_radians();
    }
    let config = &config.for_joint_moves(crate::link::timing_exact(global));
    let mut motion = DeviceRun::open_with(global, config, "repeatability", plant)?;
    let mut attained: Vec<Vec<Point>> = vec![Vec::new(); CRITICAL_POSITIONS.len()];
    let mut stopped = Stopped::Completed;
    let mut measured_by = "encoders";
    let progress = crate::output::progress(
        u64::from(args.cycles) * CRITICAL_POSITIONS.len() as u64,
        "repeatability",
    );
    'cycles: for _ in 0..args.cycles {
        for (i, (_, point)) in CRITICAL_POSITIONS.iter().enumerate() {
            let target = config
                .geometry
                .inverse(*point)
                .map_err(|e| anyhow::anyhow!("{e}"))?;
            stopped = motion.move_joints(target, args.speed.to_radians(), |_| {})?;
            if stopped == Stopped::Completed {
                stopped = motion.hold(SETTLE_S)?;
            }
            if stopped != Stopped::Completed {
                break 'cycles;
            }
            let (f, by) = motion.true_f()?;
            measured_by = by;
            attained[i].push(f);
            progress.inc(1);
        }
    }
    progress.finish_and_clear();
    let log = motion.close(&mut stopped);
    let positions = CRITICAL_POSITIONS
        .iter()
        .zip(&attained)
        .filter_map(|(&(name, point), samples)| {
            let stats = PoseStats::new(point, samples).ok()?;
            Some(PositionResult {
                name,
                x_mm: point.x_mm,
                y_mm: point.y_mm,
                accuracy_mm: stats.accuracy_mm,
                repeatability_mm: stats.repeatability_mm,
                mean_x_mm: stats.mean.x_mm,
                mean_y_mm: stats.mean.y_mm,
            })
        })
        .collect();
    let result = RepeatabilityResult {
        cycles: args.cycles,
        speed_deg_s: args.speed,
        load_kg: args.load_kg,
        backlash_deg: args.backlash_deg,
        measured_by,
        positions,
        stopped: stopped.word(),
        log: log.display().to_string(),
    };
    Ok(RepeatabilityRun {
        result,
        attained,
        stopped,
    })
}
