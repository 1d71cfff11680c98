//! The law against patients written as plain functions, with the robot an ideal position
//! servo one cycle behind the set-point (the streamed boards reach each set-point by the next
//! cycle).

use nurse_kinematics::Point;
use proptest::prelude::*;

use super::*;
use crate::path::{FigureEight, Line, MinimumJerk, SmoothLoop, Timed, Trajectory};

const CYCLE_S: f64 = 0.02;

fn line() -> Timed<Line, MinimumJerk> {
    Timed::new(
        Line::new(Point::new(-100.0, 420.0), Point::new(100.0, 420.0)).unwrap(),
        MinimumJerk::new(3.0).unwrap(),
    )
}

fn figure_eight() -> Timed<FigureEight, SmoothLoop> {
    Timed::new(
        FigureEight::device_default(),
        SmoothLoop::new(8.0, 1).unwrap(),
    )
}

fn level(p: i32) -> AssistLevel {
    AssistLevel::new(p).unwrap()
}

/// What a run of the law gave.
struct Run {
    outcome: Option<Outcome>,
    steps: Vec<(AssistInput, AssistOutput)>,
    summary: AssistSummary,
}

/// Runs `law` (stepped once at t = 0 with F at `f0`) for up to `max_s` with the patient
/// `hand(t, F, v, target) -> force`. The boards reach each set-point a cycle after it is sent
/// and report it a cycle later still: F measured at a cycle is the set-point of two cycles
/// before (`docs/assist.md`, "Stability").
fn run<T: Trajectory>(
    mut law: AssistLaw<T>,
    f0: Point,
    max_s: f64,
    mut hand: impl FnMut(f64, Point, Point, Point) -> Point,
) -> Run {
    let mut seen = [(f0, Point::ORIGIN); 2];
    let mut target = f0;
    let mut steps = Vec::new();
    let mut outcome = None;
    let n = (max_s / CYCLE_S).round() as u32;
    for k in 1..=n {
        let t_s = f64::from(k) * CYCLE_S;
        let (f, v) = seen[0];
        let input = AssistInput {
            t_s,
            measured_f_mm: f,
            measured_v_mm_s: v,
            patient_force_n: hand(t_s, f, v, target),
            force_resolved: true,
        };
        let out = law.step(&input);
        steps.push((input, out));
        seen = [seen[1], (out.setpoint.position, out.setpoint.velocity_mm_s)];
        target = out.target_mm;
        if let AssistState::Finished(o) = out.state {
            outcome = Some(o);
            break;
        }
    }
    Run {
        outcome,
        steps,
        summary: *law.summary(),
    }
}

/// A patient who follows the target shown with a spring of `k` N/mm, `delay` cycles late,
/// within `strength` N.
fn follower(k: f64, strength: f64) -> impl FnMut(f64, Point, Point, Point) -> Point {
    move |_t, f, v, target| {
        let raw = (target - f) * k - v * 0.005;
        let n = raw.norm();
        if n > strength {
            raw * (strength / n)
        } else {
            raw
        }
    }
}

fn start_run<T: Trajectory + Clone>(
    path: &T,
    lvl: i32,
    max_s: f64,
    hand: impl FnMut(f64, Point, Point, Point) -> Point,
) -> Run {
    let mut law = AssistLaw::new(path.clone(), level(lvl), AssistParams::PROTOTYPE).unwrap();
    // The first step places the virtual point where F is: at the path's start.
    let first = law.step(&AssistInput {
        t_s: 0.0,
        measured_f_mm: path.position(0.0),
        measured_v_mm_s: Point::ORIGIN,
        patient_force_n: Point::ORIGIN,
        force_resolved: true,
    });
    assert_eq!(first.state, AssistState::Running);
    run(law, path.position(0.0), max_s, hand)
}

#[test]
fn level_100_is_passive_guidance_not_the_law() {
    assert_eq!(
        AssistLaw::new(line(), AssistLevel::PASSIVE, AssistParams::PROTOTYPE).err(),
        Some(LawError::Passive)
    );
}

/// A patient who does nothing at level 60 is carried to the end by help that never exceeds
/// 60 % of `assist_force_n`; all the work is the robot's.
#[test]
fn a_passive_patient_is_carried_by_help_within_the_level() {
    let r = start_run(&figure_eight(), 60, 30.0, |_, _, _, _| Point::ORIGIN);
    assert_eq!(r.outcome, Some(Outcome::Completed));
    let peak = r.summary.peak_robot_force_n;
    assert!(peak <= 2.3 + 1e-9, "{peak}");
    let peak_help = r
        .steps
        .iter()
        .map(|(_, o)| o.help_force_n.norm())
        .fold(0.0, f64::max);
    assert!(
        peak_help <= 0.6 * 2.3 + 1e-9 && peak_help > 1.0,
        "{peak_help}"
    );
    assert_eq!(r.summary.patient_work_share(), 0.0);
    // It took longer than the prescribed 8 s but within the allowance.
    assert!(
        r.summary.elapsed_s > 8.0 && r.summary.elapsed_s < 16.0,
        "{}",
        r.summary.elapsed_s
    );
}

/// At level 0 nobody helps: a patient who does nothing does not move, and the repetition
/// stops as stalled after twice the prescribed time.
#[test]
fn at_level_0_a_passive_patient_stalls() {
    let r = start_run(&line(), 0, 10.0, |_, _, _, _| Point::ORIGIN);
    assert!(
        matches!(
            r.outcome,
            Some(Outcome::Stopped(StopReason::Stalled { .. }))
        ),
        "{:?}",
        r.outcome
    );
    assert!(r.summary.elapsed_s > 6.0 && r.summary.elapsed_s < 6.2);
    assert_eq!(r.summary.peak_robot_force_n, 0.0);
}

/// A patient strong enough to follow the target does nearly all the work at level 60, and a
/// weaker one less: the share rises with strength.
#[test]
fn the_patients_share_rises_with_strength() {
    let share = |strength| {
        let r = start_run(&figure_eight(), 60, 30.0, follower(0.2, strength));
        assert_eq!(r.outcome, Some(Outcome::Completed), "strength {strength}");
        assert!(r.summary.peak_robot_force_n <= 2.3 + 1e-9);
        r.summary.patient_work_share()
    };
    let shares = [0.3, 1.0, 3.0, 10.0].map(share);
    // Those who keep up need no help at all: the share reaches 1 and stays there.
    assert!(shares.windows(2).all(|w| w[1] >= w[0]), "{shares:?}");
    assert!(shares[0] < 0.3 && shares[1] > shares[0] + 0.2, "{shares:?}");
    assert!(shares[3] > 0.99, "{shares:?}");
}

/// Resisting, the robot's force opposes the motion along the path, and a patient strong
/// enough still completes.
#[test]
fn resistance_opposes_the_motion() {
    let r = start_run(&line(), -60, 12.0, follower(0.2, 5.0));
    assert_eq!(r.outcome, Some(Outcome::Completed));
    let mut opposed = 0;
    for (input, out) in &r.steps {
        let p = out.robot_force_n.dot(input.measured_v_mm_s);
        assert!(p <= 1e-9, "the robot pushed along the motion: {out:?}");
        if p < 0.0 {
            opposed += 1;
        }
    }
    assert!(opposed > 50);
    assert_eq!(r.summary.robot_work_j, 0.0);
}

/// A steady sideways push stronger than the walls takes F out of the channel: the law names
/// the reason and stops smoothly, never faster than its deceleration.
#[test]
fn leaving_the_channel_stops_smoothly_with_its_reason() {
    let r = start_run(&line(), 0, 10.0, |_, _, _, _| Point::new(0.0, 4.0));
    let Some(Outcome::Stopped(StopReason::LeftChannel { distance_mm })) = r.outcome else {
        panic!("{:?}", r.outcome);
    };
    assert!(distance_mm > 30.0 && distance_mm < 40.0, "{distance_mm}");
    let stopping: Vec<_> = r
        .steps
        .iter()
        .filter(|(_, o)| matches!(o.state, AssistState::Stopping(_) | AssistState::Finished(_)))
        .collect();
    assert!(!stopping.is_empty());
    for w in stopping.windows(2) {
        let (a, b) = (w[0].1.setpoint.velocity_mm_s, w[1].1.setpoint.velocity_mm_s);
        assert!(b.norm() <= a.norm() + 1e-9);
        assert!((a - b).norm() <= 500.0 * CYCLE_S + 1e-9, "{a:?} -> {b:?}");
        assert_eq!(w[1].1.robot_force_n, Point::ORIGIN);
    }
}

/// A pull that rises to 12 N within 40 ms is no voluntary movement: stopped as spasm-like.
/// The same 12 N built up over two seconds is not.
#[test]
fn a_sudden_strong_pull_is_spasm_like_a_slow_one_is_not() {
    let sudden = start_run(&line(), 30, 10.0, |t, _, _, _| {
        Point::new(12.0 * ((t - 1.0) / 0.04).clamp(0.0, 1.0), 0.0)
    });
    assert!(
        matches!(sudden.outcome, Some(Outcome::Stopped(StopReason::SpasmLikePull { force_n })) if force_n > 6.0),
        "{:?}",
        sudden.outcome
    );
    let slow = start_run(&line(), 30, 10.0, |t, _, _, _| {
        Point::new(12.0 * (t / 2.0).clamp(0.0, 1.0), 0.0)
    });
    assert!(
        !matches!(
            slow.outcome,
            Some(Outcome::Stopped(StopReason::SpasmLikePull { .. }))
        ),
        "{:?}",
        slow.outcome
    );
}

#[test]
fn an_unresolved_estimate_stops_with_its_reason() {
    let mut law = AssistLaw::new(line(), level(50), AssistParams::PROTOTYPE).unwrap();
    let input = |t_s, force_resolved| AssistInput {
        t_s,
        measured_f_mm: Point::new(-100.0, 420.0),
        measured_v_mm_s: Point::ORIGIN,
        patient_force_n: Point::ORIGIN,
        force_resolved,
    };
    law.step(&input(0.0, true));
    let out = law.step(&input(0.02, false));
    // At rest already: the stop is over in the cycle it began.
    assert_eq!(
        out.state,
        AssistState::Finished(Outcome::Stopped(StopReason::ForceBeyondEstimate))
    );
    assert_eq!(
        StopReason::ForceBeyondEstimate.name(),
        "force_beyond_estimate"
    );
}

/// The margin the design relies on (`docs/assist.md`, "Stability"): a patient holding the arm
/// at a point with a spring of K and a damper of B, seen one cycle late, is held without
/// sustained oscillation by the law for K up to 0.3 N/mm (the stiff end of a relaxed arm) and
/// B from 0 to 20 N s/m; the limit without the arm's damping lies between 0.3 and 0.45 N/mm.
#[test]
fn the_loop_through_the_bus_is_stable_against_a_stiff_arm() {
    // Settles: over the last two seconds of ten the set-point moves less than 0.05 mm per
    // cycle.
    let settles = |k_n_per_mm: f64, b_n_s_per_mm: f64| {
        // Held 6 mm along and 4 mm across from where F starts.
        let hold = Point::new(-94.0, 424.0);
        let long = Timed::new(
            Line::new(Point::new(-100.0, 420.0), Point::new(100.0, 420.0)).unwrap(),
            MinimumJerk::new(30.0).unwrap(),
        );
        let r = start_run(&long, 0, 10.0, |_, f, v, _| {
            (hold - f) * k_n_per_mm - v * b_n_s_per_mm
        });
        r.outcome.is_none()
            && r.steps[400..]
                .windows(2)
                .all(|w| w[0].1.setpoint.position.distance(w[1].1.setpoint.position) < 0.05)
    };
    for k in [0.05, 0.1, 0.2, 0.3] {
        for b in [0.0, 0.005, 0.01, 0.02] {
            assert!(settles(k, b), "oscillates at K = {k} N/mm, B = {b} N s/mm");
        }
    }
    // Beyond that, the arm's own damping buys more: 5 N s/m holds 0.45 N/mm; without it that
    // stiffness rings.
    assert!(settles(0.45, 0.005));
    assert!(!settles(0.45, 0.0));
    assert!(
        !settles(1.5, 0.0),
        "the test would not see an unstable loop"
    );
}

proptest! {
    /// Whatever the patient does, the robot's intended force stays within `assist_force_n`,
    /// and the set-point within the channel's edge of the path.
    #[test]
    fn the_robot_force_never_exceeds_the_limit(
        forces in proptest::collection::vec((-15.0f64..15.0, -15.0f64..15.0), 50..200),
        lvl in -100i32..100,
    ) {
        let path = figure_eight();
        let mut law = AssistLaw::new(path, level(lvl), AssistParams::PROTOTYPE).unwrap();
        let mut f = path.position(0.0);
        let mut v = Point::ORIGIN;
        for (k, (fx, fy)) in forces.iter().enumerate() {
            let out = law.step(&AssistInput {
                t_s: k as f64 * CYCLE_S,
                measured_f_mm: f,
                measured_v_mm_s: v,
                patient_force_n: Point::new(*fx, *fy),
                force_resolved: true,
            });
            prop_assert!(out.robot_force_n.norm() <= 2.3 + 1e-9);
            prop_assert!(out.setpoint.velocity_mm_s.norm() <= 400.0 + 1e-9);
            (f, v) = (out.setpoint.position, out.setpoint.velocity_mm_s);
        }
    }
}

/// A strong patient pulling straight across the path (10 N, far more than the walls' 2.3 N)
/// under resistance: the set-point never goes beyond the channel's edge, and comes to it
/// gently, its velocity changing in a cycle by at most the patient's push (the acceleration
/// cap) plus the smooth stop's deceleration. Before, its outward speed was cut at the edge in
/// one cycle: through the command line the commanded acceleration tripped the supervisor.
#[test]
fn a_set_point_pulled_off_the_path_comes_to_the_channels_edge_gently() {
    let p = AssistParams::PROTOTYPE;
    // Rising over a second (10 N/s): a step would be a spasm-like pull, which stops the law.
    let r = start_run(&line(), -50, 3.0, |t, _, _, _| {
        Point::new(0.0, 10.0 * t.min(1.0))
    });
    let mut before = Point::ORIGIN;
    for (input, out) in &r.steps {
        let off_mm = out.setpoint.position.y_mm - 420.0;
        assert!(
            off_mm <= p.channel_edge_mm + 1e-9,
            "{off_mm} mm at {}",
            input.t_s
        );
        let change = (out.setpoint.velocity_mm_s - before).norm() / CYCLE_S;
        assert!(
            change <= p.max_accel_mm_s2 + p.stop_decel_mm_s2 + 1e-6,
            "{change} mm/s^2 at {}",
            input.t_s
        );
        before = out.setpoint.velocity_mm_s;
    }
    // The set-point did reach the edge (the pull is far beyond the walls).
    let farthest = r
        .steps
        .iter()
        .map(|(_, o)| o.setpoint.position.y_mm - 420.0)
        .fold(0.0, f64::max);
    assert!(
        farthest > 0.9 * p.channel_edge_mm,
        "{farthest} mm, {:?}",
        r.outcome
    );
}

mod no_progress;
