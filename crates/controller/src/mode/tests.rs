use nurse_kinematics::{Geometry, JointAngles, Point};

use super::*;
use crate::exercise::{CheckError, ExerciseKind, ExerciseParams};
#[cfg(feature = "alloc")]
use crate::path::Trajectory;
use crate::safety::{Location, TripKind};

const DECEL_RAD_S2: f64 = 6.0;
const DT_S: f64 = 0.005;

fn centre_pose() -> JointAngles {
    Geometry::prototype()
        .inverse(Point::new(0.0, 424.0))
        .unwrap()
}

fn machine() -> ModeMachine {
    ModeMachine::new(Geometry::prototype(), centre_pose(), DECEL_RAD_S2).unwrap()
}

fn setpoint(c: Command) -> JointSetpoint {
    match c {
        Command::Track(s) => s,
        other => panic!("expected a set-point, got {other:?}"),
    }
}

/// Ticks until the machine is Idle again; returns the last set-point and the time.
fn run_to_idle(m: &mut ModeMachine, mut t_s: f64) -> (JointSetpoint, f64) {
    let mut last = setpoint(m.tick(t_s, centre_pose()).unwrap());
    while m.mode() != ModeName::Idle {
        t_s += DT_S;
        last = setpoint(m.tick(t_s, centre_pose()).unwrap());
        assert!(t_s < 100.0, "never finished");
    }
    (last, t_s)
}

#[test]
fn joint_move_arrives_at_rest_at_the_requested_peak_rate() {
    let mut m = machine();
    let from = centre_pose();
    let target = JointAngles::new(from.theta1_rad + 0.3, from.theta2_rad - 0.1);
    m.start_joint(0.0, target, 0.5).unwrap();
    assert_eq!(m.mode(), ModeName::Joint);
    let first = setpoint(m.tick(0.0, from).unwrap());
    assert_eq!(first.angles, from);
    // The farther motor (0.3 rad) peaks at 0.5 rad/s half-way through 1.125 s.
    let mid = setpoint(m.tick(0.5625, from).unwrap());
    assert!((mid.rates_rad_s[0] - 0.5).abs() < 1e-12);
    let (last, _) = run_to_idle(&mut m, 0.6);
    assert_eq!(last.angles, target);
    assert_eq!(last.rates_rad_s, [0.0, 0.0]);
    // Idle now holds the target.
    assert_eq!(setpoint(m.tick(5.0, from).unwrap()).angles, target);
}

#[test]
fn no_switching_while_moving() {
    let mut m = machine();
    m.start_joint(0.0, JointAngles::new(2.0, 0.5), 0.5).unwrap();
    let kind = ExerciseKind::FigureEight;
    let play = Exercise::new(kind, &ExerciseParams::defaults(kind))
        .unwrap()
        .check(&Geometry::prototype(), &WorkspaceCheck::DEFAULT)
        .unwrap();
    assert_eq!(
        m.start_exercise(0.1, play),
        Err(ModeError::NotAllowed {
            from: ModeName::Joint,
            to: ModeName::Exercise
        })
    );
    assert_eq!(
        m.reset(centre_pose()).unwrap_err().to_string(),
        "cannot go from joint displacement to idle"
    );
}

#[test]
fn stop_decelerates_to_rest_then_idles() {
    let mut m = machine();
    let kind = ExerciseKind::FigureEight;
    let play = Exercise::new(kind, &ExerciseParams::defaults(kind))
        .unwrap()
        .check(&Geometry::prototype(), &WorkspaceCheck::DEFAULT)
        .unwrap();
    m.start_exercise(0.0, play).unwrap();
    let sp = setpoint(m.tick(4.0, centre_pose()).unwrap());
    assert!(
        sp.rates_rad_s[0].abs() > 0.05,
        "should be moving mid-exercise"
    );
    let current = JointState {
        angles: sp.angles,
        rates_rad_s: sp.rates_rad_s,
    };
    m.stop(4.0, current).unwrap();
    assert_eq!(m.mode(), ModeName::Stopping);
    let (last, t_end) = run_to_idle(&mut m, 4.0);
    assert_eq!(last.rates_rad_s, [0.0, 0.0]);
    let fastest = sp.rates_rad_s[0].abs().max(sp.rates_rad_s[1].abs());
    assert!(t_end - 4.0 <= fastest / DECEL_RAD_S2 + DT_S);
}

#[test]
fn a_fault_turns_the_motors_off_until_reset() {
    let mut m = machine();
    m.start_joint(0.0, JointAngles::new(2.0, 0.5), 0.5).unwrap();
    let trip = Trip {
        kind: TripKind::EmergencyStop,
        at: Location::Device,
        t_s: 0.2,
    };
    m.trip(trip);
    assert_eq!((m.mode(), m.fault()), (ModeName::Fault, Some(trip)));
    assert_eq!(m.tick(0.3, centre_pose()), Ok(Command::Off));
    assert!(m.start_joint(0.3, centre_pose(), 0.5).is_err());
    assert!(m.stop(0.3, JointState::default()).is_err());
    m.reset(centre_pose()).unwrap();
    assert_eq!(m.mode(), ModeName::Idle);
    assert_eq!(
        setpoint(m.tick(0.4, centre_pose()).unwrap()).angles,
        centre_pose()
    );
}

#[test]
fn cartesian_move_ends_on_target_and_refuses_a_point_out_of_reach() {
    let g = Geometry::prototype();
    let mut m = machine();
    let target = Point::new(-150.0, 424.0);
    m.start_cartesian(0.0, target, 100.0, &WorkspaceCheck::DEFAULT)
        .unwrap();
    let (last, t_end) = run_to_idle(&mut m, 0.0);
    assert!(last.f.distance(target) < 1e-9);
    // 150 mm at a 100 mm/s peak: 15/8 * 1.5 s.
    assert!((t_end - 2.8125).abs() <= DT_S);
    let far = Point::new(0.0, 1000.0);
    let err = m
        .start_cartesian(t_end, far, 100.0, &WorkspaceCheck::DEFAULT)
        .unwrap_err();
    assert!(
        matches!(err, ModeError::Check(CheckError::Refused(_))),
        "{err}"
    );
    assert_eq!(m.mode(), ModeName::Idle);
    assert!(g.forward_f(last.angles).unwrap().distance(target) < 1e-9);
}

#[cfg(feature = "alloc")]
#[test]
fn learning_records_and_replays_a_smoothed_path() {
    let g = Geometry::prototype();
    let mut m = machine();
    m.start_learning().unwrap();
    // The therapist draws a 100 mm arc in 2 s; the hand trembles by +/- 1 mm at 8 Hz.
    let hand = |t_s: f64| {
        let u = (t_s / 2.0).clamp(0.0, 1.0);
        let smooth = u * u * (3.0 - 2.0 * u);
        let tremor = libm::sin(core::f64::consts::TAU * 8.0 * t_s);
        Point::new(
            -50.0 + 100.0 * smooth,
            424.0 + 30.0 * libm::sin(core::f64::consts::PI * smooth) + tremor,
        )
    };
    for i in 0..=200 {
        let t_s = 10.0 + f64::from(i) * 0.01;
        let q = g.inverse(hand(t_s - 10.0)).unwrap();
        assert_eq!(m.tick(t_s, q), Ok(Command::Free));
    }
    let recorder = m.finish_learning(centre_pose()).unwrap();
    assert_eq!(m.mode(), ModeName::Idle);
    assert_eq!(recorder.samples().len(), 201);
    let exercise = recorder.to_exercise(&g, &Smoothing::DEFAULT, 2).unwrap();
    assert_eq!(exercise.name(), "recorded");
    // Two traversals of the 2 s recording, each half a ramp longer for its pace ramps.
    let traversal_s = 2.0 + crate::exercise::RAMP_S;
    assert!((exercise.duration_s() - 2.0 * traversal_s).abs() < 1e-9);
    // Forwards then backwards: ends where it started, at rest, and at rest at the turn.
    assert!(
        exercise
            .position(2.0 * traversal_s)
            .distance(exercise.position(0.0))
            < 1e-9
    );
    for t_s in [0.0, traversal_s, 2.0 * traversal_s] {
        let motion = exercise.motion(t_s);
        assert!(motion.velocity_mm_s.norm() < 1e-9, "moving at {t_s} s");
        assert!(
            motion.acceleration_mm_s2.norm() < 1e-6,
            "accelerating at {t_s} s"
        );
    }
    // Between the ramps the recording plays at its own pace, half a ramp late; the tremor is
    // mostly gone: within 0.5 mm of the tremor-free arc.
    for i in 50..=200 {
        let t_s = f64::from(i) * 0.01;
        let u = t_s - 0.5 * crate::exercise::RAMP_S;
        let clean = hand(u) - Point::new(0.0, libm::sin(core::f64::consts::TAU * 8.0 * u));
        let d = exercise.position(t_s).distance(clean);
        assert!(d < 0.5, "{d} mm off at t = {t_s} s");
    }
    assert!(exercise.check(&g, &WorkspaceCheck::DEFAULT).is_ok());
    assert!(m.finish_learning(centre_pose()).is_err());
}

fn figure_eight_play() -> CheckedExercise {
    let kind = ExerciseKind::FigureEight;
    Exercise::new(kind, &ExerciseParams::defaults(kind))
        .unwrap()
        .check(&Geometry::prototype(), &WorkspaceCheck::DEFAULT)
        .unwrap()
}

/// An assisted exercise is one more mode: started from Idle only and not at level 100, it
/// yields the law's set-point each tick through the geometry (angles for its F), and once the
/// law has come to rest (a still patient carried round at level 60) the machine is Idle,
/// holding where the law ended, with the law's outcome and work.
#[test]
fn an_assisted_exercise_runs_the_law_to_its_end_and_returns_to_idle() {
    use crate::assist::{AssistInput, AssistLevel, AssistParams, Outcome};
    let play = figure_eight_play();
    let start = play.setpoint(0.0).unwrap().angles;
    let mut m = ModeMachine::new(Geometry::prototype(), start, DECEL_RAD_S2).unwrap();
    assert_eq!(
        m.start_assisted(play.clone(), AssistLevel::PASSIVE, AssistParams::PROTOTYPE),
        Err(ModeError::Assist(crate::assist::LawError::Passive))
    );
    let level = AssistLevel::new(60).unwrap();
    m.start_assisted(play.clone(), level, AssistParams::PROTOTYPE)
        .unwrap();
    assert_eq!(m.mode(), ModeName::Assisted);
    assert!(matches!(
        m.start_exercise(0.0, play.clone()),
        Err(ModeError::NotAllowed { .. })
    ));
    let g = Geometry::prototype();
    let mut f = g.forward_f(start).unwrap();
    let mut v = Point::ORIGIN;
    let mut t_s = 0.0;
    let mut last = None;
    while m.mode() == ModeName::Assisted {
        let tick = m
            .tick_assisted(&AssistInput {
                t_s,
                measured_f_mm: f,
                measured_v_mm_s: v,
                patient_force_n: Point::ORIGIN,
                force_resolved: true,
            })
            .unwrap()
            .expect("an assisted tick");
        let sp = setpoint(tick.command);
        assert!(g.forward_f(sp.angles).unwrap().distance(sp.f) < 1e-6);
        assert_eq!(sp.f, tick.output.setpoint.position);
        f = sp.f;
        v = tick.output.setpoint.velocity_mm_s;
        last = Some(sp);
        t_s += 0.02;
        assert!(t_s < 20.0, "never finished");
    }
    let (outcome, summary) = m.assisted().expect("an outcome");
    assert_eq!(outcome, Outcome::Completed);
    assert!(summary.robot_work_j > 0.0 && summary.patient_work_share() == 0.0);
    // Idle holds where the law ended; tick_assisted is no longer the machine's.
    let held = setpoint(m.tick(t_s, start).unwrap());
    assert_eq!(held.angles, last.unwrap().angles);
    assert_eq!(
        m.tick_assisted(&AssistInput {
            t_s,
            measured_f_mm: f,
            measured_v_mm_s: Point::ORIGIN,
            patient_force_n: Point::ORIGIN,
            force_resolved: true,
        }),
        Ok(None)
    );
}

/// The channel around an exercise is checked before the law is started: the figure eight
/// scaled up to the edge of the workspace passes its own check but not with the 30 mm
/// channel around it.
#[test]
fn an_assisted_exercise_whose_channel_leaves_the_workspace_is_refused() {
    use crate::assist::{AssistLevel, AssistParams};
    let kind = ExerciseKind::FigureEight;
    let g = Geometry::prototype();
    // The largest scale the workspace check passes, to a hundredth.
    let mut scale = 1.0;
    while Exercise::new(
        kind,
        &ExerciseParams {
            scale: scale + 0.01,
            ..ExerciseParams::defaults(kind)
        },
    )
    .unwrap()
    .check(&g, &WorkspaceCheck::DEFAULT)
    .is_ok()
    {
        scale += 0.01;
        assert!(scale < 10.0);
    }
    let play = Exercise::new(
        kind,
        &ExerciseParams {
            scale,
            ..ExerciseParams::defaults(kind)
        },
    )
    .unwrap()
    .check(&g, &WorkspaceCheck::DEFAULT)
    .unwrap();
    let mut m = machine();
    let level = AssistLevel::new(50).unwrap();
    assert!(matches!(
        m.start_assisted(play, level, AssistParams::PROTOTYPE),
        Err(ModeError::Channel(CheckError::Refused(_)))
    ));
    assert_eq!(m.mode(), ModeName::Idle);
    assert!(figure_eight_play().check_channel(30.0).is_ok());
}
