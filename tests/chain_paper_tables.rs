//! The design paper's dynamic analysis (tables 4 and 5) against the simulated device along the
//! default figure eight.
//!
//! The paper drove an ADAMS model of the linkage with the motor velocities of its own number
//! eight and reported, per motor, the range of the input velocity, of the angular displacement
//! (from the start pose, so it starts at 0) and of the torque. Here the same figures come from
//! the whole simulated chain (driver, emulated boards, drive trains, rapier2d linkage) playing
//! the project's default figure eight.
//!
//! They cannot agree closely, and the test does not pretend they should:
//! - the paths differ: the paper's eight comes from a regression of healthy subjects' motion
//!   and is not published; ours is a lemniscate of Gerono sized to the same motor travel
//!   (`docs/device.md`), started at its left tip;
//! - the table contact differs: the paper slides its wheels with mu_k = 0.20 under the 37 N
//!   arm; ours roll with a resistance coefficient of 0.01 (`docs/device.md`), so
//!   the torque that friction asks for is twenty times smaller;
//! - our torque is what a real servo gives: a PID on the boards corrects the following error
//!   every 0.512 ms with an 8-bit PWM, and the reflected rotor inertia (5.4e-3 kg m^2 per
//!   motor) and the gearhead's losses are in it; the paper's torque is the ideal inverse
//!   dynamics of a velocity-driven model. The servo's corrections dominate our torque from step
//!   to step (peaks of about 3 N m), so it is compared after averaging over each 20 ms control
//!   cycle, and only within [`TORQUE_FACTOR`]: rolling resistance asks about 0.37 N x 720 mm =
//!   270 N mm of a motor where the paper's sliding asked several N m, so our peaks (0.6 and
//!   1.1 N m when this was written) are a third and two thirds of the paper's.
//!
//! What the test protects: the default exercise asks of both motors the travel and speed the
//! paper designed them for, and the simulated device plays it with torques of the same order.

mod chain;

use nurse_sim::PlantConfig;

/// One motor's row of the paper's table: (min, max) of each quantity.
#[derive(Debug, Clone, Copy)]
struct MotorFigures {
    /// Input (set-point) velocity, deg/s.
    input_velocity_deg_s: (f64, f64),
    /// Angular displacement from the start pose, deg.
    displacement_deg: (f64, f64),
    /// Output torque, N mm.
    torque_nmm: (f64, f64),
}

/// Design paper, table 4 (motor 1) and table 5 (motor 2).
const PAPER: [MotorFigures; 2] = [
    MotorFigures {
        input_velocity_deg_s: (-14.73, 12.53),
        displacement_deg: (-18.25, 0.95),
        torque_nmm: (-1756.0, 916.0),
    },
    MotorFigures {
        input_velocity_deg_s: (-13.18, 13.19),
        displacement_deg: (-20.12, 1.74),
        torque_nmm: (-1326.0, 1821.0),
    },
];

/// How far our cycle-mean peak torque may be from the paper's, as a factor either way.
const TORQUE_FACTOR: f64 = 4.0;

/// Physics steps per control cycle (1 ms steps, 20 ms cycles).
const STEPS_PER_CYCLE: usize = 20;

fn min_max(values: impl IntoIterator<Item = f64>) -> (f64, f64) {
    values
        .into_iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| {
            (lo.min(v), hi.max(v))
        })
}

fn peak((lo, hi): (f64, f64)) -> f64 {
    lo.abs().max(hi.abs())
}

/// Our figures, plus the measured velocity and the raw (per-step) torque for the print-out.
struct Measured {
    figures: [MotorFigures; 2],
    measured_velocity_deg_s: [(f64, f64); 2],
    raw_torque_nmm: [(f64, f64); 2],
}

fn measure() -> Measured {
    let run = chain::play_figure_eight(PlantConfig::default());
    let steps: Vec<_> = run.during_exercise().copied().collect();
    let duration_s = run.exercise.duration_s();
    let start = run.start.to_array();
    let per_axis = |axis: usize| {
        // The input velocity: the set-point's rate, sampled at 1 kHz.
        let input = min_max((0..=(duration_s * 1e3).round() as u32).map(|ms| {
            let sp = run
                .exercise
                .setpoint(f64::from(ms) * 1e-3)
                .expect("set-point");
            sp.rates_rad_s[axis].to_degrees()
        }));
        let displacement = min_max(
            steps
                .iter()
                .map(|s| (s.angles.to_array()[axis] - start[axis]).to_degrees()),
        );
        let cycle_mean_torque = steps.chunks_exact(STEPS_PER_CYCLE).map(|cycle| {
            cycle
                .iter()
                .map(|s| s.output_torque_nm[axis] * 1e3)
                .sum::<f64>()
                / STEPS_PER_CYCLE as f64
        });
        let cycle_velocity = steps.chunks_exact(STEPS_PER_CYCLE).map(|cycle| {
            let (first, last) = (cycle[0], cycle[STEPS_PER_CYCLE - 1]);
            let turned = last.angles.to_array()[axis] - first.angles.to_array()[axis];
            (turned / (last.t_s - first.t_s)).to_degrees()
        });
        let raw_torque = min_max(steps.iter().map(|s| s.output_torque_nm[axis] * 1e3));
        (
            MotorFigures {
                input_velocity_deg_s: input,
                displacement_deg: displacement,
                torque_nmm: min_max(cycle_mean_torque),
            },
            min_max(cycle_velocity),
            raw_torque,
        )
    };
    let [m1, m2] = [per_axis(0), per_axis(1)];
    Measured {
        figures: [m1.0, m2.0],
        measured_velocity_deg_s: [m1.1, m2.1],
        raw_torque_nmm: [m1.2, m2.2],
    }
}

fn print_tables(m: &Measured) {
    let row = |name: &str, unit: &str, paper: (f64, f64), ours: (f64, f64)| {
        eprintln!(
            "  {name:<34} {:>9.2} {:>9.2}   {:>9.2} {:>9.2}  {unit}",
            paper.0, paper.1, ours.0, ours.1
        );
    };
    for (axis, (paper, ours)) in PAPER.iter().zip(&m.figures).enumerate() {
        eprintln!(
            "motor {} (paper table {})          paper min       max        ours min       max",
            axis + 1,
            axis + 4
        );
        row(
            "input velocity",
            "deg/s",
            paper.input_velocity_deg_s,
            ours.input_velocity_deg_s,
        );
        row(
            "measured velocity (20 ms)",
            "deg/s",
            paper.input_velocity_deg_s,
            m.measured_velocity_deg_s[axis],
        );
        row(
            "angular displacement",
            "deg",
            paper.displacement_deg,
            ours.displacement_deg,
        );
        row(
            "torque (20 ms cycle mean)",
            "N mm",
            paper.torque_nmm,
            ours.torque_nmm,
        );
        row(
            "torque (every 1 ms step)",
            "N mm",
            paper.torque_nmm,
            m.raw_torque_nmm[axis],
        );
    }
}

/// Travel, speed and torque of both motors along the default figure eight are of the paper's
/// size: displacements within a few degrees of tables 4 and 5, peak speeds between 10 and
/// 30 deg/s, and peak torques within a factor of [`TORQUE_FACTOR`] of the paper's.
#[test]
fn figure_eight_matches_the_papers_dynamic_analysis_in_size() {
    let m = measure();
    print_tables(&m);
    for (axis, (paper, ours)) in PAPER.iter().zip(&m.figures).enumerate() {
        let motor = axis + 1;
        // About 20 degrees of travel, starting near 0: the exercise's stated design goal.
        let travel = ours.displacement_deg.1 - ours.displacement_deg.0;
        let paper_travel = paper.displacement_deg.1 - paper.displacement_deg.0;
        assert!(
            (15.0..30.0).contains(&travel),
            "motor {motor}: {travel:.2} deg of travel"
        );
        assert!(
            (travel - paper_travel).abs() < 5.0,
            "motor {motor}: {travel:.2} deg of travel against the paper's {paper_travel:.2}"
        );
        assert!(
            (ours.displacement_deg.0 - paper.displacement_deg.0).abs() < 4.0
                && (ours.displacement_deg.1 - paper.displacement_deg.1).abs() < 4.0,
            "motor {motor}: displacement {:?} against the paper's {:?}",
            ours.displacement_deg,
            paper.displacement_deg
        );
        // Peak speeds of the paper's order, and the motors really reach the input's.
        let input_peak = peak(ours.input_velocity_deg_s);
        assert!(
            (10.0..30.0).contains(&input_peak),
            "motor {motor}: peak input velocity {input_peak:.2} deg/s"
        );
        let measured_peak = peak(m.measured_velocity_deg_s[axis]);
        assert!(
            (measured_peak - input_peak).abs() < 0.1 * input_peak,
            "motor {motor}: measured peak {measured_peak:.2} deg/s against the input's \
             {input_peak:.2}"
        );
        // Torques of the same order: both signs used, peak within a factor of a few.
        let (paper_peak, our_peak) = (peak(paper.torque_nmm), peak(ours.torque_nmm));
        assert!(
            ours.torque_nmm.0 < 0.0 && ours.torque_nmm.1 > 0.0,
            "motor {motor}: torque {:?} keeps one sign",
            ours.torque_nmm
        );
        assert!(
            our_peak > paper_peak / TORQUE_FACTOR && our_peak < paper_peak * TORQUE_FACTOR,
            "motor {motor}: peak torque {our_peak:.0} N mm against the paper's {paper_peak:.0}"
        );
    }
}
