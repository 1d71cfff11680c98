//! The assist law in closed loop with the simulated device and a simulated patient who tries:
//! the host streams the law's set-points at 50 Hz to the emulated boards (assist gains), the
//! law is fed the force estimated from what the boards report, and the patient is shown the
//! law's target every cycle. Figures for BENCHMARKS.md ("Assist as needed") come from the
//! printed lines (`cargo test -p nurse-sim --test assist_loop -- --nocapture`).

mod assist_host;

use assist_host::{Host, rms};
use nurse_controller::analysis::{SparcParams, TrackingError, sparc, speed_profile};
use nurse_controller::assist::{
    AssistInput, AssistLaw, AssistLevel, AssistParams, AssistState, Outcome, Progression,
    RepetitionResult, StopReason,
};
use nurse_controller::exercise::JointSetpoint;
use nurse_controller::path::{FigureEight, SmoothLoop, Timed, Trajectory};
use nurse_controller::safety::{Cycle, Measured, SafetyLimits, Supervisor, Trip};
use nurse_kinematics::Point;
use nurse_sim::{Patient, PatientSpec, TryingPatient};

/// What one repetition gave.
#[derive(Debug)]
struct Repetition {
    outcome: Option<Outcome>,
    duration_s: f64,
    share: f64,
    true_share: f64,
    peak_robot_n: f64,
    peak_current_a: f64,
    estimate_rms_n: f64,
    rms_off_path_mm: f64,
    /// The largest force between the patient's hand and F, N (the plant's truth).
    peak_hand_n: f64,
    /// SPARC of F's measured speed (closer to 0 is smoother).
    sparc: f64,
    /// F against the set-point streamed a cycle before, mm RMS.
    tracking_rms_mm: f64,
    /// The supervisor's first trip, if any (it judges every cycle as the run loop's does).
    trip: Option<Trip>,
}

fn repetition(strength_n: f64, level: i32) -> Repetition {
    let spec = PatientSpec {
        seed: 7,
        ..PatientSpec::with_strength(strength_n)
    };
    let mut host = Host::new(Patient::Trying(Box::new(TryingPatient::new(spec))));
    let eight = Timed::new(
        FigureEight::device_default(),
        SmoothLoop::new(8.0, 1).unwrap(),
    );
    let mut m = host.approach(eight.position(0.0));
    let level = AssistLevel::new(level).unwrap();
    let mut law = AssistLaw::new(eight, level, AssistParams::PROTOTYPE).unwrap();
    let geometry = *host.geometry();
    let mut supervisor = Supervisor::new(&geometry, SafetyLimits::PROTOTYPE).unwrap();
    let mut trip = None;
    let (mut outcome, mut peak_current_a, mut started) = (None, 0.0f64, None);
    let (mut errors, mut off_path) = (Vec::new(), Vec::new());
    let (mut true_patient_j, mut true_help_j) = (0.0, 0.0);
    let (mut measured_f, mut streamed) = (Vec::new(), Vec::new());
    let mut peak_hand_n = 0.0f64;
    for _ in 0..1500 {
        let out = law.step(&AssistInput {
            t_s: m.t_s,
            measured_f_mm: m.f_mm,
            measured_v_mm_s: m.v_mm_s,
            patient_force_n: m.estimate.force_n,
            force_resolved: m.estimate.resolved,
        });
        started.get_or_insert(m.t_s);
        host.show_patient(out.target_mm);
        if let AssistState::Finished(o) = out.state {
            outcome = Some(o);
            break;
        }
        streamed.push(out.setpoint.position);
        m = host.cycle(out.setpoint.position);
        measured_f.push(m.f_mm);
        peak_hand_n = peak_hand_n.max(m.true_hand_n.norm());
        let angles = geometry.inverse(out.setpoint.position).unwrap();
        let commanded = JointSetpoint {
            f: out.setpoint.position,
            angles,
            rates_rad_s: geometry
                .jacobian(angles)
                .joint_rates(out.setpoint.velocity_mm_s)
                .unwrap(),
        };
        let judged = supervisor.check(&Cycle {
            t_s: m.t_s,
            commanded,
            commanded_t_s: m.t_s,
            measured: Measured {
                angles: m.angles,
                rates_rad_s: m.rates_rad_s,
                current_a: m.current_a,
                status_t_s: m.t_s,
            },
            emergency_stop: false,
        });
        if let Err(t) = judged {
            trip.get_or_insert(t);
        }
        errors.push(m.estimate.force_n - m.true_hand_n);
        off_path.push(Point::new(distance_from(&eight, m.f_mm), 0.0));
        peak_current_a = peak_current_a.max(m.peak_current_a());
        true_patient_j += m.true_hand_n.dot(m.v_mm_s).max(0.0) * 1e-3 * 0.02;
        true_help_j += out.help_force_n.dot(m.v_mm_s).max(0.0) * 1e-3 * 0.02;
    }
    let summary = law.summary();
    Repetition {
        outcome,
        duration_s: summary.elapsed_s,
        share: summary.patient_work_share(),
        true_share: if true_patient_j + true_help_j > 1e-3 {
            true_patient_j / (true_patient_j + true_help_j)
        } else {
            0.0
        },
        peak_robot_n: summary.peak_robot_force_n,
        peak_current_a,
        estimate_rms_n: rms(&errors),
        rms_off_path_mm: rms(&off_path),
        peak_hand_n,
        sparc: smoothness(&measured_f),
        tracking_rms_mm: tracking(&streamed, &measured_f),
        trip,
    }
}

/// How far `f` lies from the path (sampled every 20 ms of its pace), mm.
fn distance_from(path: &impl Trajectory, f: Point) -> f64 {
    let samples = (path.duration_s() / 0.02).round() as u32;
    (0..=samples)
        .map(|i| path.position(f64::from(i) * 0.02).distance(f))
        .fold(f64::INFINITY, f64::min)
}

/// SPARC of F's speed sampled every cycle (NaN for an arm that did not move).
fn smoothness(f: &[Point]) -> f64 {
    let speed = speed_profile(f, 50.0).unwrap();
    sparc(&speed, 50.0, &SparcParams::STANDARD).map_or(f64::NAN, |s| s.value)
}

/// F measured a cycle after each set-point was streamed (when the boards should have reached
/// it) against it, mm RMS.
fn tracking(streamed: &[Point], measured: &[Point]) -> f64 {
    let n = streamed.len().min(measured.len()).saturating_sub(1);
    TrackingError::new(&streamed[..n], &measured[1..=n])
        .unwrap()
        .rms_mm
}

fn line(level: i32, strength: f64, r: &Repetition) {
    println!(
        "level {level:>3}, strength {strength:>4} N: {:?} in {:.2} s, patient share {:.3} (from the plant's truth {:.3}), peak robot force {:.2} N, peak hand force {:.2} N, peak current {:.2} A, estimate error {:.2} N RMS, {:.1} mm RMS from the path, tracking {:.2} mm RMS, SPARC {:.2}",
        r.outcome,
        r.duration_s,
        r.share,
        r.true_share,
        r.peak_robot_n,
        r.peak_hand_n,
        r.peak_current_a,
        r.estimate_rms_n,
        r.rms_off_path_mm,
        r.tracking_rms_mm,
        r.sparc
    );
}

/// Patients of 0, 1, 3 and 10 N at level 80 all complete the figure eight; the share of the
/// work that is theirs rises with strength; the robot's force stays within `assist_force_n`
/// and no motor comes near the 3 A trip, the 10 N patient included (in passive mode a 5 N
/// pull trips the current limit); the supervisor, judging every cycle, never trips.
#[test]
fn patients_of_every_strength_complete_and_their_share_rises() {
    let mut shares = Vec::new();
    for strength in [0.0, 1.0, 3.0, 10.0] {
        let r = repetition(strength, 80);
        line(80, strength, &r);
        assert_eq!(
            r.outcome,
            Some(Outcome::Completed),
            "strength {strength}: {r:?}"
        );
        assert!(r.peak_robot_n <= 2.3 + 1e-9, "{r:?}");
        assert!(r.peak_current_a < 2.5, "{r:?}");
        assert_eq!(r.trip, None, "{r:?}");
        shares.push(r.true_share);
    }
    assert!(shares.windows(2).all(|w| w[1] >= w[0] - 0.01), "{shares:?}");
    assert!(shares[0] < 0.2 && shares[3] > 0.8, "{shares:?}");
}

/// Less help, less carried: at level 50 a patient who does nothing is brought round, but
/// more slowly than the progression rule counts as their own success (1.25 prescribed
/// durations); at level 0 they stall, and only those who can move the arm themselves
/// complete.
#[test]
fn less_help_leaves_the_weakest_behind() {
    for (level, strength, completes) in [
        (50, 0.0, true),
        (50, 1.0, true),
        (50, 10.0, true),
        (0, 0.0, false),
        (0, 3.0, true),
        (0, 10.0, true),
    ] {
        let r = repetition(strength, level);
        line(level, strength, &r);
        assert_eq!(r.outcome == Some(Outcome::Completed), completes, "{r:?}");
        if strength == 0.0 && completes {
            assert!(r.duration_s > 1.25 * 8.0, "{r:?}");
        }
        assert!(r.peak_robot_n <= 2.3 + 1e-9, "{r:?}");
        assert!(r.peak_current_a < 2.5, "{r:?}");
        assert_eq!(r.trip, None, "{r:?}");
    }
}

/// Ten sessions of two repetitions each, the level set after each session by the progression
/// rule from the law's own figures (outcome, time, the estimated work share): for a patient
/// whose strength grows from 0.5 to 10 N the level falls, for one whose strength falls from
/// 10 to 0.5 N it rises, and no session moves it by more than one step.
#[test]
fn ten_sessions_of_progression_follow_the_patients_strength() {
    let rule = Progression::DEFAULT;
    for (from_n, to_n, start) in [(0.5, 10.0, 90), (10.0, 0.5, 0)] {
        let mut level = AssistLevel::new(start).unwrap();
        let mut levels = vec![level.percent()];
        for session in 0..10 {
            let strength = from_n + (to_n - from_n) * f64::from(session) / 9.0;
            let results: Vec<RepetitionResult> = (0..2)
                .map(|_| {
                    let r = repetition(strength, i32::from(level.percent()));
                    RepetitionResult {
                        outcome: r.outcome.unwrap_or(Outcome::Stopped(StopReason::Stalled {
                            elapsed_s: r.duration_s,
                        })),
                        time_ratio: r.duration_s / 8.0,
                        patient_work_share: r.share,
                    }
                })
                .collect();
            let next = rule.next_level(level, &results);
            assert!(
                (i16::from(next.percent()) - i16::from(level.percent())).abs()
                    <= i16::from(rule.step),
                "{level} -> {next}"
            );
            level = next;
            levels.push(level.percent());
        }
        println!("strength {from_n} -> {to_n} N over ten sessions: levels {levels:?}");
        if from_n < to_n {
            assert!(level.percent() < start as i8, "{levels:?}");
        } else {
            assert!(level.percent() > start as i8, "{levels:?}");
        }
    }
}

/// Passive guidance (level 100, the project's gains) in the same host, for comparison: the
/// figure eight streamed by the clock, the same patients shown the path's point as their
/// target. Passive mode is not the law's: this prints what `BENCHMARKS.md` sets beside the
/// assisted runs. A strong patient who lags the target by their reaction delay pulls against
/// the stiff guidance: the 10 N patient takes a motor past the supervisor's 3 A (in the run
/// loop, a trip), while with assistance the same patient stays under 1.5 A.
#[test]
fn passive_guidance_beside_assistance() {
    use nurse_picservo::codec::SetGain;
    for strength in [0.0, 1.0, 3.0, 10.0] {
        let spec = PatientSpec {
            seed: 7,
            ..PatientSpec::with_strength(strength)
        };
        let patient = Patient::Trying(Box::new(TryingPatient::new(spec)));
        let mut host = Host::with_gains(patient, SetGain::NURSE);
        let eight = Timed::new(
            FigureEight::device_default(),
            SmoothLoop::new(8.0, 1).unwrap(),
        );
        host.approach(eight.position(0.0));
        let (mut measured_f, mut streamed, mut off_path) = (Vec::new(), Vec::new(), Vec::new());
        let mut peak_current_a = 0.0f64;
        for k in 0..=400 {
            let t_s = f64::from(k) * 0.02;
            host.show_patient(eight.position(t_s));
            let sp = eight.position(t_s + 0.02);
            streamed.push(sp);
            let m = host.cycle(sp);
            measured_f.push(m.f_mm);
            off_path.push(Point::new(distance_from(&eight, m.f_mm), 0.0));
            peak_current_a = peak_current_a.max(m.peak_current_a());
        }
        println!(
            "level 100, strength {strength:>4} N: peak current {peak_current_a:.2} A, {:.1} mm RMS from the path, tracking {:.2} mm RMS, SPARC {:.2}",
            rms(&off_path),
            tracking(&streamed, &measured_f),
            smoothness(&measured_f)
        );
        if strength == 10.0 {
            assert!(
                peak_current_a > 3.0,
                "strength {strength}: {peak_current_a} A"
            );
        }
    }
}
