use nurse_kinematics::{Geometry, Joint, JointAngles, Point, Unreachable};

use super::*;
use crate::exercise::{Exercise, ExerciseKind, ExerciseParams, JointSetpoint, WorkspaceCheck};

const EPS: f64 = 1e-9;

fn supervisor() -> Supervisor {
    Supervisor::new(&Geometry::prototype(), SafetyLimits::PROTOTYPE).unwrap()
}

/// At rest at the figure eight's centre, status fresh, nothing wrong.
fn nominal() -> Cycle {
    let f = Point::new(0.0, 424.0);
    let angles = Geometry::prototype().inverse(f).unwrap();
    Cycle {
        t_s: 1.0,
        commanded: JointSetpoint {
            f,
            angles,
            rates_rad_s: [0.0; 2],
        },
        commanded_t_s: 1.0,
        measured: Measured {
            angles,
            rates_rad_s: [0.0; 2],
            current_a: [0.5, -0.5],
            status_t_s: 1.0,
        },
        emergency_stop: false,
    }
}

/// Checks `before` passes and `past` trips with `expected` at `at`, on fresh supervisors.
fn assert_edge(before: Cycle, past: Cycle, expected: impl Fn(&TripKind) -> bool, at: Location) {
    assert_eq!(
        supervisor().check(&before),
        Ok(()),
        "tripped just before the limit"
    );
    let trip = supervisor().check(&past).unwrap_err();
    assert!(expected(&trip.kind), "wrong trip: {trip}");
    assert_eq!(trip.at, at);
    assert_eq!(trip.t_s, past.t_s);
}

#[test]
fn emergency_stop() {
    let past = Cycle {
        emergency_stop: true,
        ..nominal()
    };
    assert_edge(
        nominal(),
        past,
        |k| *k == TripKind::EmergencyStop,
        Location::Device,
    );
}

#[test]
fn lost_communication() {
    let timeout_s = SafetyLimits::PROTOTYPE.status_timeout_s;
    let with_silence = |silent_s: f64| {
        let mut c = nominal();
        c.measured.status_t_s = c.t_s - silent_s;
        c
    };
    assert_edge(
        with_silence(timeout_s - EPS),
        with_silence(timeout_s + EPS),
        |k| matches!(k, TripKind::LostCommunication { .. }),
        Location::Device,
    );
}

#[test]
fn over_current_either_sign() {
    let limit_a = SafetyLimits::PROTOTYPE.max_current_a;
    let with_current = |a: f64| {
        let mut c = nominal();
        c.measured.current_a = [0.1, a];
        c
    };
    for sign in [1.0, -1.0] {
        assert_edge(
            with_current(sign * (limit_a - EPS)),
            with_current(sign * (limit_a + EPS)),
            |k| matches!(k, TripKind::OverCurrent { limit_a: 3.0, .. }),
            Location::Joint(Joint::Theta2),
        );
    }
}

#[test]
fn joint_limits_with_margin_measured_and_commanded() {
    let margin = SafetyLimits::PROTOTYPE.joint_margin_rad;
    let with_theta2 = |signal: Signal, theta2: f64| {
        let mut c = nominal();
        let q = JointAngles::new(1.5, theta2);
        c.commanded.angles = q;
        // The measured angle is either the one under test or one just inside, so that the
        // following error stays negligible.
        c.measured.angles = match signal {
            Signal::Measured => q,
            Signal::Commanded => JointAngles::new(1.5, margin + EPS),
        };
        c
    };
    for signal in [Signal::Measured, Signal::Commanded] {
        assert_edge(
            with_theta2(signal, margin + EPS),
            with_theta2(signal, margin - EPS),
            |k| matches!(k, TripKind::JointLimit { signal: s, .. } if *s == signal),
            Location::Joint(Joint::Theta2),
        );
    }
    // Commanded alone past the upper limit.
    let mut c = nominal();
    c.commanded.angles.theta1_rad = core::f64::consts::PI - margin + EPS;
    let trip = supervisor().check(&c).unwrap_err();
    assert!(matches!(
        trip.kind,
        TripKind::JointLimit {
            signal: Signal::Commanded,
            ..
        }
    ));
    assert_eq!(trip.at, Location::Joint(Joint::Theta1));
}

#[test]
fn workspace_of_the_commanded_point() {
    let g = Geometry::prototype();
    let direction = Point::from_angle(30f64.to_radians());
    let at_reach = |r_mm: f64| {
        let mut c = nominal();
        c.commanded.f = g.pivot_a() + direction * r_mm;
        c
    };
    let past = at_reach(720.0 + 1e-6);
    assert_edge(
        at_reach(720.0 - 1e-6),
        past,
        |k| {
            matches!(
                k,
                TripKind::Workspace {
                    reason: Unreachable::PantographReach { .. }
                }
            )
        },
        Location::Point(past.commanded.f),
    );
}

#[test]
fn rate_commanded_and_measured() {
    let limit = SafetyLimits::PROTOTYPE.max_rate_rad_s;
    let with_rate = |signal: Signal, r: f64| {
        let mut c = nominal();
        match signal {
            Signal::Commanded => c.commanded.rates_rad_s = [-r, 0.0],
            Signal::Measured => c.measured.rates_rad_s = [-r, 0.0],
        }
        c
    };
    for signal in [Signal::Commanded, Signal::Measured] {
        assert_edge(
            with_rate(signal, limit - EPS),
            with_rate(signal, limit + EPS),
            |k| matches!(k, TripKind::Rate { signal: s, .. } if *s == signal),
            Location::Joint(Joint::Theta1),
        );
    }
}

#[test]
fn commanded_acceleration_between_cycles() {
    let limit = SafetyLimits::PROTOTYPE.max_accel_rad_s2;
    let dt_s = 0.01;
    let run = |factor: f64| {
        let mut s = supervisor();
        s.check(&nominal()).unwrap();
        let mut c = nominal();
        c.t_s += dt_s;
        c.commanded_t_s += dt_s;
        c.measured.status_t_s = c.t_s;
        c.commanded.rates_rad_s = [0.0, limit * dt_s * factor];
        s.check(&c)
    };
    assert_eq!(run(1.0 - 1e-6), Ok(()));
    let trip = run(1.0 + 1e-6).unwrap_err();
    assert!(matches!(trip.kind, TripKind::Acceleration { .. }), "{trip}");
    assert_eq!(trip.at, Location::Joint(Joint::Theta2));
}

/// The change of commanded rate is taken over the set-points' own time, not the cycles':
/// a set-point whose exchange came back late, or one of the cycles run back to back to catch
/// up (7.7 ms apart here), is judged on how fast its rates change where it was computed for.
/// A change too fast in that time trips however far apart the cycles are; one within the
/// limit there passes though the cycles come close together.
#[test]
fn commanded_acceleration_is_judged_in_the_set_points_own_time() {
    let limit = SafetyLimits::PROTOTYPE.max_accel_rad_s2;
    let run = |cycle_dt_s: f64, own_dt_s: f64, factor: f64| {
        let mut s = supervisor();
        s.check(&nominal()).unwrap();
        let mut c = nominal();
        c.t_s += cycle_dt_s;
        c.commanded_t_s += own_dt_s;
        c.measured.status_t_s = c.t_s;
        c.commanded.rates_rad_s = [limit * own_dt_s * factor, 0.0];
        s.check(&c)
    };
    // Back to back: 7.7 ms between cycles, 20 ms between the set-points' instants.
    assert_eq!(run(0.0077, 0.02, 0.99), Ok(()));
    assert!(matches!(
        run(0.0077, 0.02, 1.01).unwrap_err().kind,
        TripKind::Acceleration { .. }
    ));
    // Late: 44 ms between cycles, 20 ms between the set-points' instants.
    assert!(matches!(
        run(0.044, 0.02, 1.01).unwrap_err().kind,
        TripKind::Acceleration { .. }
    ));
}

#[test]
fn following_error() {
    let limit = SafetyLimits::PROTOTYPE.max_following_error_rad;
    let lagging = |e: f64| {
        let mut c = nominal();
        c.measured.angles.theta1_rad -= e;
        c
    };
    assert_edge(
        lagging(limit - EPS),
        lagging(limit + EPS),
        |k| matches!(k, TripKind::FollowingError { .. }),
        Location::Joint(Joint::Theta1),
    );
}

#[test]
fn a_trip_latches_until_reset() {
    let mut s = supervisor();
    let trip = s
        .check(&Cycle {
            emergency_stop: true,
            ..nominal()
        })
        .unwrap_err();
    assert_eq!(s.check(&nominal()), Err(trip));
    assert_eq!(s.tripped(), Some(trip));
    s.reset();
    assert_eq!(s.check(&nominal()), Ok(()));
    assert!(trip.to_string().contains("emergency stop"));
}

#[test]
fn trip_messages_name_value_and_limit() {
    let mut c = nominal();
    c.measured.current_a = [3.25, 0.0];
    let text = supervisor().check(&c).unwrap_err().to_string();
    assert!(text.contains("3.250 A") && text.contains("3.000 A") && text.contains("theta1"));
}

#[test]
fn the_default_figure_eight_played_perfectly_never_trips() {
    let g = Geometry::prototype();
    let kind = ExerciseKind::FigureEight;
    let checked = Exercise::new(kind, &ExerciseParams::defaults(kind))
        .unwrap()
        .check(&g, &WorkspaceCheck::DEFAULT)
        .unwrap();
    let mut s = supervisor();
    for i in 0..=800 {
        let t_s = f64::from(i) * 0.01;
        let commanded = checked.setpoint(t_s).unwrap();
        let cycle = Cycle {
            t_s,
            commanded,
            commanded_t_s: t_s,
            measured: Measured {
                angles: commanded.angles,
                rates_rad_s: commanded.rates_rad_s,
                current_a: [1.0, 1.0],
                status_t_s: t_s,
            },
            emergency_stop: false,
        };
        s.check(&cycle).unwrap();
    }
}

#[test]
fn refuses_malformed_limits() {
    let g = Geometry::prototype();
    let bad_rate = SafetyLimits {
        max_rate_rad_s: 0.0,
        ..SafetyLimits::PROTOTYPE
    };
    assert!(matches!(
        Supervisor::new(&g, bad_rate),
        Err(SafetyError::NotPositive { .. })
    ));
    let bad_margin = SafetyLimits {
        joint_margin_rad: 2.0,
        ..SafetyLimits::PROTOTYPE
    };
    assert_eq!(
        Supervisor::new(&g, bad_margin),
        Err(SafetyError::BadMargin { margin_rad: 2.0 })
    );
}
