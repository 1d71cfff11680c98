//! Servo composition tests: modes, stop modes, trips, current limit, path mode and flags.

use super::*;
use crate::firmware::path::{PathPoint, PathRate};
use crate::firmware::status::{AuxStatus, StatusFlags};
use crate::firmware::units::ONE_Q16;

/// The datasheet's example gains without the integrator.
fn gains() -> Gains {
    Gains {
        ki: 0,
        integration_limit: 0,
        ..Gains::EXAMPLE
    }
}

fn velocity(counts_per_tick: u32) -> VelocityWord {
    VelocityWord::from_counts_per_tick(counts_per_tick).unwrap()
}

fn accel(raw: u32) -> AccelerationWord {
    AccelerationWord::from_raw(raw).unwrap()
}

const ABRUPT: StopCommand = StopCommand {
    amplifier_enable: true,
    mode: StopMode::Abrupt,
};

/// A servo with gains set and the servo on at position 0 (the datasheet enable sequence).
fn enabled_servo() -> Servo {
    let mut servo = Servo::new();
    servo.set_gains(gains());
    servo.stop(StopCommand {
        amplifier_enable: true,
        mode: StopMode::MotorOff,
    });
    servo.stop(ABRUPT);
    servo.clear_latched();
    servo
}

/// An ideal motor: the encoder reads the previous tick's command position.
struct FollowingMotor {
    position_counts: i32,
}

impl FollowingMotor {
    fn tick(&mut self, servo: &mut Servo) -> TickOutput {
        let out = servo.tick(TickInput {
            position_counts: self.position_counts,
            current_sense: 0,
        });
        self.position_counts = servo.command_position_counts();
        out
    }
}

#[test]
fn power_up_state() {
    let servo = Servo::new();
    let (status, aux) = (servo.status_flags(), servo.aux_status());
    assert_eq!(status, StatusFlags::MOVE_DONE | StatusFlags::POS_ERROR);
    assert_eq!(aux, AuxStatus::empty());
    assert!(!servo.amplifier_enabled());
}

#[test]
fn servo_off_tracks_the_motor() {
    let mut servo = Servo::new();
    for position_counts in [0, 5, 12, 20] {
        let out = servo.tick(TickInput {
            position_counts,
            current_sense: 0,
        });
        assert_eq!(out.drive, Drive::OFF);
        assert_eq!(servo.command_position_counts(), position_counts);
    }
    assert_eq!(servo.command_velocity_q16(), 8 * ONE_Q16);
    assert_eq!(servo.position_error_counts(), 0);
}

#[test]
fn abrupt_stop_enables_at_the_current_position() {
    let mut servo = Servo::new();
    servo.set_gains(gains());
    servo.tick(TickInput {
        position_counts: 321,
        current_sense: 0,
    });
    servo.stop(ABRUPT);
    let (status, aux) = (servo.status_flags(), servo.aux_status());
    assert!(
        aux.contains(AuxStatus::SERVO_ON)
            && status.contains(StatusFlags::MOVE_DONE)
            && servo.amplifier_enabled()
    );
    let out = servo.tick(TickInput {
        position_counts: 321,
        current_sense: 0,
    });
    assert_eq!(out.drive, Drive::OFF);
    assert_eq!(servo.command_position_counts(), 321);
}

#[test]
fn trapezoidal_move_through_the_servo() {
    let mut servo = enabled_servo();
    servo.load_trajectory(TrajectoryCommand::move_to(
        1000,
        velocity(4),
        accel(1 << 14),
    ));
    assert!(!servo.status_flags().contains(StatusFlags::MOVE_DONE));
    let mut motor = FollowingMotor { position_counts: 0 };
    let mut ticks = 0;
    while !servo.status_flags().contains(StatusFlags::MOVE_DONE) {
        motor.tick(&mut servo);
        ticks += 1;
        assert!(ticks < 10_000);
    }
    assert_eq!(servo.command_position_counts(), 1000);
    // 1000 counts at 4 counts/tick = 250 ticks, plus 16 for the two 16-tick ramps.
    assert!((265..=268).contains(&ticks), "{ticks}");
    assert!(
        !servo.aux_status().contains(AuxStatus::SLEW),
        "landing tick still decelerates"
    );
    motor.tick(&mut servo);
    assert!(
        servo.status_flags().contains(StatusFlags::MOVE_DONE)
            && servo.aux_status().contains(AuxStatus::SLEW)
    );
    assert_eq!(servo.command_velocity_q16(), 0);
}

#[test]
fn accel_and_slew_flags_follow_the_ramp() {
    let mut servo = enabled_servo();
    servo.load_trajectory(TrajectoryCommand::move_to(
        1000,
        velocity(4),
        accel(1 << 14),
    ));
    let mut motor = FollowingMotor { position_counts: 0 };
    motor.tick(&mut servo);
    let aux = servo.aux_status();
    assert!(aux.contains(AuxStatus::ACCEL) && !aux.contains(AuxStatus::SLEW));
    for _ in 0..50 {
        motor.tick(&mut servo);
    }
    assert!(servo.aux_status().contains(AuxStatus::SLEW), "cruising");
    for _ in 0..205 {
        motor.tick(&mut servo);
    }
    let aux = servo.aux_status();
    assert!(
        !aux.intersects(AuxStatus::ACCEL | AuxStatus::SLEW),
        "braking"
    );
}

#[test]
fn buffered_trajectory_waits_and_keeps_unsent_fields() {
    let mut servo = enabled_servo();
    let mut load = TrajectoryCommand::move_to(500, velocity(2), accel(1 << 15));
    load.start_now = false;
    servo.load_trajectory(load);
    let mut motor = FollowingMotor { position_counts: 0 };
    for _ in 0..10 {
        motor.tick(&mut servo);
    }
    assert_eq!(
        servo.command_position_counts(),
        0,
        "nothing before Start Motion"
    );
    servo.start_motion();
    assert!(servo.pending_trajectory().is_none());
    for _ in 0..1000 {
        motor.tick(&mut servo);
    }
    assert_eq!(servo.command_position_counts(), 500);
    // Only a position this time: velocity and acceleration are the stored ones.
    servo.load_trajectory(TrajectoryCommand {
        position_counts: Some(-100),
        start_now: true,
        ..TrajectoryCommand::new(TrajectoryMode::Trapezoidal { relative: false })
    });
    let mut max_speed = 0;
    for _ in 0..1000 {
        motor.tick(&mut servo);
        max_speed = max_speed.max(servo.command_velocity_q16().unsigned_abs());
    }
    assert_eq!(servo.command_position_counts(), -100);
    assert_eq!(max_speed, 2 << 16);
}

#[test]
fn second_load_overwrites_the_buffer_and_empty_start_does_nothing() {
    let mut servo = enabled_servo();
    let mut first = TrajectoryCommand::move_to(500, velocity(2), accel(1 << 15));
    first.start_now = false;
    let second = TrajectoryCommand {
        start_now: false,
        ..TrajectoryCommand::move_to(-20, velocity(2), accel(1 << 15))
    };
    servo.load_trajectory(first);
    servo.load_trajectory(second);
    servo.start_motion();
    assert_eq!(servo.goal_counts(), -20);
    servo.start_motion();
    assert_eq!(servo.goal_counts(), -20);
}

#[test]
fn relative_move_is_relative_to_the_command_position() {
    let mut servo = enabled_servo();
    servo.stop(StopCommand {
        amplifier_enable: true,
        mode: StopMode::Here {
            position_counts: 30,
        },
    });
    servo.load_trajectory(TrajectoryCommand {
        position_counts: Some(-50),
        velocity: Some(velocity(1)),
        acceleration: Some(accel(1 << 16)),
        start_now: true,
        ..TrajectoryCommand::new(TrajectoryMode::Trapezoidal { relative: true })
    });
    // The motor lags 30 counts behind; the goal must still be command + offset.
    assert_eq!(servo.goal_counts(), -20);
}

#[test]
fn position_error_trip_disables_and_latches() {
    let mut servo = enabled_servo();
    servo.load_trajectory(TrajectoryCommand::move_to(
        100_000,
        velocity(20),
        accel(1 << 16),
    ));
    // A stalled motor: the encoder never moves.
    let stalled = TickInput {
        position_counts: 0,
        current_sense: 0,
    };
    let mut ticks = 0;
    while servo.aux_status().contains(AuxStatus::SERVO_ON) {
        let out = servo.tick(stalled);
        ticks += 1;
        assert!(ticks < 1000);
        if !servo.aux_status().contains(AuxStatus::SERVO_ON) {
            assert_eq!(out.drive, Drive::OFF);
        }
    }
    let trip = servo.last_trip().unwrap();
    assert_eq!(trip.limit_counts, 4000);
    assert!(trip.error_counts > 4000 && trip.error_counts <= 4020);
    let (status, aux) = (servo.status_flags(), servo.aux_status());
    assert!(status.contains(StatusFlags::POS_ERROR | StatusFlags::MOVE_DONE));
    assert!(!aux.contains(AuxStatus::SERVO_ON));
    assert_eq!(
        servo.command_position_counts(),
        0,
        "command back on the motor"
    );
    servo.clear_latched();
    assert!(!servo.status_flags().contains(StatusFlags::POS_ERROR));
}

#[test]
fn stop_here_beyond_el_trips_on_the_next_tick() {
    let mut servo = enabled_servo();
    let mut motor = FollowingMotor { position_counts: 0 };
    servo.stop(StopCommand {
        amplifier_enable: true,
        mode: StopMode::Here {
            position_counts: 4000,
        },
    });
    motor.tick(&mut servo);
    assert!(
        servo.aux_status().contains(AuxStatus::SERVO_ON),
        "exactly EL is allowed"
    );
    assert_eq!(servo.command_position_counts(), 4000);

    let mut servo = enabled_servo();
    servo.stop(StopCommand {
        amplifier_enable: true,
        mode: StopMode::Here {
            position_counts: -4001,
        },
    });
    assert!(servo.status_flags().contains(StatusFlags::MOVE_DONE));
    FollowingMotor { position_counts: 0 }.tick(&mut servo);
    assert!(!servo.aux_status().contains(AuxStatus::SERVO_ON));
    assert!(servo.status_flags().contains(StatusFlags::POS_ERROR));
}

#[test]
fn motor_off_mid_move() {
    let mut servo = enabled_servo();
    servo.load_trajectory(TrajectoryCommand::move_to(
        10_000,
        velocity(4),
        accel(1 << 14),
    ));
    let mut motor = FollowingMotor { position_counts: 0 };
    for _ in 0..40 {
        motor.tick(&mut servo);
    }
    servo.stop(StopCommand {
        amplifier_enable: false,
        mode: StopMode::MotorOff,
    });
    let (status, aux) = (servo.status_flags(), servo.aux_status());
    assert!(status.contains(StatusFlags::MOVE_DONE | StatusFlags::POS_ERROR));
    assert!(!aux.contains(AuxStatus::SERVO_ON));
    let out = motor.tick(&mut servo);
    assert_eq!(out.drive, Drive::OFF);
    assert!(!out.amplifier_enable);
}

#[test]
fn abrupt_stop_mid_move_holds_the_command_position() {
    let mut servo = enabled_servo();
    servo.load_trajectory(TrajectoryCommand::move_to(
        10_000,
        velocity(4),
        accel(1 << 14),
    ));
    let mut motor = FollowingMotor { position_counts: 0 };
    for _ in 0..40 {
        motor.tick(&mut servo);
    }
    let held = servo.command_position_counts();
    // The motor lags 7 counts behind the command: the command position must win.
    servo.stop(ABRUPT);
    assert!(servo.status_flags().contains(StatusFlags::MOVE_DONE));
    for _ in 0..5 {
        servo.tick(TickInput {
            position_counts: held - 7,
            current_sense: 0,
        });
        assert_eq!(servo.command_position_counts(), held);
        assert_eq!(servo.command_velocity_q16(), 0);
    }
}

#[test]
fn smooth_stop_decelerates_at_the_programmed_acceleration() {
    let mut servo = enabled_servo();
    let a = 1 << 13; // 1/8 count/tick²
    servo.load_trajectory(TrajectoryCommand::move_to(100_000, velocity(4), accel(a)));
    let mut motor = FollowingMotor { position_counts: 0 };
    for _ in 0..100 {
        motor.tick(&mut servo);
    }
    assert_eq!(servo.command_velocity_q16(), 4 << 16);
    let from = i64::from(servo.command_position_counts());
    servo.stop(StopCommand {
        amplifier_enable: true,
        mode: StopMode::Smooth,
    });
    assert!(!servo.status_flags().contains(StatusFlags::MOVE_DONE));
    let mut ticks = 0;
    while !servo.status_flags().contains(StatusFlags::MOVE_DONE) {
        let before = servo.command_velocity_q16();
        motor.tick(&mut servo);
        assert_eq!(before - servo.command_velocity_q16(), i64::from(a));
        ticks += 1;
    }
    // v = 4 counts/tick at 1/8 count/tick²: 32 ticks, distance Σ(4 − k/8), k = 1..32 = 62.
    assert_eq!(ticks, 32);
    let travelled = i64::from(servo.command_position_counts()) - from;
    assert!((61..=63).contains(&travelled), "{travelled}");
    for _ in 0..10 {
        motor.tick(&mut servo);
    }
    assert_eq!(i64::from(servo.command_position_counts()) - from, travelled);
}

#[test]
fn velocity_mode_ramps_then_reports_done() {
    let mut servo = enabled_servo();
    servo.load_trajectory(TrajectoryCommand {
        velocity: Some(velocity(3)),
        acceleration: Some(accel(1 << 15)),
        start_now: true,
        ..TrajectoryCommand::new(TrajectoryMode::Velocity { reverse: true })
    });
    let mut motor = FollowingMotor { position_counts: 0 };
    for _ in 0..5 {
        motor.tick(&mut servo);
        assert!(!servo.status_flags().contains(StatusFlags::MOVE_DONE));
    }
    motor.tick(&mut servo);
    assert!(servo.status_flags().contains(StatusFlags::MOVE_DONE));
    assert_eq!(servo.command_velocity_q16(), -3 << 16);
    // 0.5 + 1 + … + 3 = 10.5 counts, floored toward −∞: −11.
    assert_eq!(servo.command_position_counts(), -11);
    motor.tick(&mut servo);
    assert_eq!(servo.command_position_counts(), -14);
}

#[test]
fn pwm_mode_is_raw_output_with_current_limit() {
    let mut servo = enabled_servo();
    servo.set_gains(Gains {
        output_limit: 10,
        current_limit: 101,
        ..gains()
    });
    servo.load_trajectory(TrajectoryCommand {
        pwm: Some(200),
        start_now: true,
        ..TrajectoryCommand::new(TrajectoryMode::Pwm { reverse: true })
    });
    assert!(!servo.aux_status().contains(AuxStatus::SERVO_ON));
    let out = servo.tick(TickInput {
        position_counts: -3,
        current_sense: 50,
    });
    assert_eq!(
        out.drive,
        Drive {
            pwm: 200,
            reverse: true
        },
        "OL ignored"
    );
    assert_eq!(servo.command_position_counts(), -3);
    let out = servo.tick(TickInput {
        position_counts: -6,
        current_sense: 150,
    });
    assert_eq!(out.drive.pwm, 198);
    assert!(servo.status_flags().contains(StatusFlags::OVERCURRENT));
    // A PWM-mode load without a PWM byte keeps the output asked for.
    servo.load_trajectory(TrajectoryCommand {
        start_now: true,
        ..TrajectoryCommand::new(TrajectoryMode::Pwm { reverse: false })
    });
    let out = servo.tick(TickInput {
        position_counts: -6,
        current_sense: 150,
    });
    assert_eq!(
        out.drive,
        Drive {
            pwm: 196,
            reverse: false
        }
    );
}

#[test]
fn velocity_mode_from_pwm_mode_starts_at_the_motor_velocity() {
    let mut servo = Servo::new();
    servo.set_gains(gains());
    for position_counts in [0, 2, 4] {
        servo.tick(TickInput {
            position_counts,
            current_sense: 0,
        });
    }
    servo.load_trajectory(TrajectoryCommand {
        velocity: Some(velocity(2)),
        acceleration: Some(accel(1)),
        start_now: true,
        ..TrajectoryCommand::new(TrajectoryMode::Velocity { reverse: false })
    });
    assert!(
        servo.status_flags().contains(StatusFlags::MOVE_DONE),
        "already at the goal velocity"
    );
    assert_eq!(servo.command_velocity_q16(), 2 << 16);
}

#[test]
fn current_limit_under_the_pid_and_overcurrent_latch() {
    let mut servo = enabled_servo();
    servo.set_gains(Gains {
        kp: 256,
        kd: 0,
        current_limit: 100, // even: overcurrent when the reading is below 100
        ..gains()
    });
    servo.stop(StopCommand {
        amplifier_enable: true,
        mode: StopMode::Here {
            position_counts: 50,
        },
    });
    let input = |current_sense| TickInput {
        position_counts: 0,
        current_sense,
    };
    let pwms: [u8; 4] = core::array::from_fn(|_| servo.tick(input(20)).drive.pwm);
    assert_eq!(pwms, [48, 46, 44, 42]);
    let pwms: [u8; 5] = core::array::from_fn(|_| servo.tick(input(200)).drive.pwm);
    assert_eq!(pwms, [44, 46, 48, 50, 50]);
    assert!(
        servo.status_flags().contains(StatusFlags::OVERCURRENT),
        "latched after recovery"
    );
    servo.clear_latched();
    assert!(!servo.status_flags().contains(StatusFlags::OVERCURRENT));
}

#[test]
fn path_mode_interpolates_hand_computed_points() {
    let mut servo = enabled_servo();
    // 60 Hz (32 ticks): +64 then −32, then 30 Hz (64 ticks): +128.
    let words = [
        PathPoint::new(64, PathRate::Hz60).to_word(false).unwrap(),
        PathPoint::new(-32, PathRate::Hz60).to_word(false).unwrap(),
        PathPoint::new(128, PathRate::Hz30).to_word(false).unwrap(),
    ];
    servo.add_path_points(&words).unwrap();
    assert_eq!(servo.path_points_buffered(), 3);
    let mut motor = FollowingMotor { position_counts: 0 };
    motor.tick(&mut servo);
    assert_eq!(servo.command_position_counts(), 0, "not started");
    servo.start_path();
    assert!(servo.aux_status().contains(AuxStatus::PATH_MODE));
    let mut positions = [0i32; 128];
    for p in &mut positions {
        motor.tick(&mut servo);
        *p = servo.command_position_counts();
    }
    // Segment 1: 2 counts/tick. Segment 2: −1 count/tick. Segment 3: 2 counts/tick.
    assert_eq!(positions[0], 2);
    assert_eq!(positions[15], 32);
    assert_eq!(positions[31], 64);
    assert_eq!(positions[32], 63);
    assert_eq!(positions[63], 32);
    assert_eq!(positions[64], 34);
    assert_eq!(positions[127], 160);
    assert!(
        servo.aux_status().contains(AuxStatus::PATH_MODE),
        "last segment just finished"
    );
    assert!(servo.status_flags().contains(StatusFlags::MOVE_DONE));
    motor.tick(&mut servo);
    assert!(!servo.aux_status().contains(AuxStatus::PATH_MODE));
    assert_eq!(servo.command_position_counts(), 160);
    assert_eq!(servo.command_velocity_q16(), 0);
}

#[test]
fn path_mode_fractional_interpolation() {
    let mut servo = enabled_servo();
    servo.set_fast_path(true);
    // 120 Hz (16 ticks): −3 counts, i.e. −3/16 count per tick.
    servo
        .add_path_points(&[PathPoint::new(-3, PathRate::Hz120).to_word(true).unwrap()])
        .unwrap();
    servo.start_path();
    let mut motor = FollowingMotor { position_counts: 0 };
    let mut positions = [0i32; 16];
    for p in &mut positions {
        motor.tick(&mut servo);
        *p = servo.command_position_counts();
    }
    // ⌊−3k/16⌋ for k = 1..16.
    let expected: [i32; 16] = core::array::from_fn(|i| (-3 * (i as i32 + 1)).div_euclid(16));
    assert_eq!(positions, expected);
    assert_eq!(positions[15], -3);
}

#[test]
fn stop_ends_path_mode_and_empties_the_buffer() {
    let mut servo = enabled_servo();
    let word = PathPoint::new(10, PathRate::Hz60).to_word(false).unwrap();
    servo.add_path_points(&[word; 5]).unwrap();
    servo.start_path();
    let mut motor = FollowingMotor { position_counts: 0 };
    for _ in 0..40 {
        motor.tick(&mut servo);
    }
    assert_eq!(servo.path_points_buffered(), 3);
    servo.stop(ABRUPT);
    assert!(!servo.aux_status().contains(AuxStatus::PATH_MODE));
    assert_eq!(servo.path_points_buffered(), 0);
    let held = servo.command_position_counts();
    motor.tick(&mut servo);
    assert_eq!(servo.command_position_counts(), held);
}

#[test]
fn start_path_with_servo_off_is_ignored() {
    let mut servo = Servo::new();
    let word = PathPoint::new(10, PathRate::Hz60).to_word(false).unwrap();
    servo.add_path_points(&[word]).unwrap();
    servo.start_path();
    assert!(!servo.aux_status().contains(AuxStatus::PATH_MODE));
    assert_eq!(servo.path_points_buffered(), 1);
}

#[test]
fn reset_position_rebases_without_a_jump() {
    let mut servo = enabled_servo();
    let mut motor = FollowingMotor { position_counts: 0 };
    servo.load_trajectory(TrajectoryCommand::move_to(
        1000,
        velocity(4),
        accel(1 << 14),
    ));
    for _ in 0..20 {
        motor.tick(&mut servo);
    }
    servo.reset_position(0);
    motor.position_counts = 0;
    let out = motor.tick(&mut servo);
    assert_eq!(out.drive, Drive::OFF);
    assert_eq!(servo.command_position_counts(), 0);
    assert!(servo.status_flags().contains(StatusFlags::MOVE_DONE));
}

/// The conservative reading of a dry buffer: the command stops on the last point in one tick,
/// with no ramp, and `PATH_MODE` clears.
#[test]
fn a_dry_path_buffer_stops_at_once_on_the_last_point() {
    let mut servo = enabled_servo();
    let word = PathPoint::new(64, PathRate::Hz60).to_word(false).unwrap();
    servo.add_path_points(&[word; 2]).unwrap();
    servo.start_path();
    let mut motor = FollowingMotor { position_counts: 0 };
    for _ in 0..64 {
        motor.tick(&mut servo);
    }
    assert_eq!(servo.command_position_counts(), 128);
    assert_eq!(
        servo.command_velocity_q16(),
        2 << 16,
        "still at segment speed"
    );
    motor.tick(&mut servo);
    assert_eq!(servo.command_velocity_q16(), 0);
    assert_eq!(servo.command_position_counts(), 128);
    assert!(!servo.aux_status().contains(AuxStatus::PATH_MODE));
    assert!(servo.status_flags().contains(StatusFlags::MOVE_DONE));
    // Points added after the path ended wait for a new Start Path.
    servo.add_path_points(&[word]).unwrap();
    for _ in 0..40 {
        motor.tick(&mut servo);
    }
    assert_eq!(servo.command_position_counts(), 128);
}

/// A smooth stop mid-path ramps down from the path's velocity at the acceleration of the last
/// started trajectory, and ends path mode with the buffer emptied.
#[test]
fn smooth_stop_mid_path_ramps_at_the_last_started_acceleration() {
    let mut servo = enabled_servo();
    let a = 1 << 14; // 1/4 count/tick²
    // A move to where the motor is programs the acceleration without moving.
    servo.load_trajectory(TrajectoryCommand::move_to(0, velocity(1), accel(a)));
    servo.start_motion();
    let word = PathPoint::new(128, PathRate::Hz60).to_word(false).unwrap();
    servo.add_path_points(&[word; 10]).unwrap();
    servo.start_path();
    let mut motor = FollowingMotor { position_counts: 0 };
    for _ in 0..40 {
        motor.tick(&mut servo);
    }
    assert_eq!(servo.command_velocity_q16(), 4 << 16);
    servo.stop(StopCommand {
        amplifier_enable: true,
        mode: StopMode::Smooth,
    });
    assert!(!servo.aux_status().contains(AuxStatus::PATH_MODE));
    assert_eq!(servo.path_points_buffered(), 0);
    let mut ticks = 0;
    while !servo.status_flags().contains(StatusFlags::MOVE_DONE) {
        let before = servo.command_velocity_q16();
        motor.tick(&mut servo);
        assert_eq!(before - servo.command_velocity_q16(), i64::from(a));
        ticks += 1;
    }
    assert_eq!(ticks, 16, "4 counts/tick at 1/4 count/tick²");
}

/// With no acceleration ever programmed, a smooth stop mid-path holds the command position at
/// once instead of coasting along the path's velocity for ever.
#[test]
fn smooth_stop_mid_path_without_an_acceleration_holds() {
    let mut servo = enabled_servo();
    let word = PathPoint::new(128, PathRate::Hz60).to_word(false).unwrap();
    servo.add_path_points(&[word; 10]).unwrap();
    servo.start_path();
    let mut motor = FollowingMotor { position_counts: 0 };
    for _ in 0..40 {
        motor.tick(&mut servo);
    }
    servo.stop(StopCommand {
        amplifier_enable: true,
        mode: StopMode::Smooth,
    });
    let held = servo.command_position_counts();
    for _ in 0..10 {
        motor.tick(&mut servo);
    }
    assert_eq!(servo.command_position_counts(), held);
    assert_eq!(servo.command_velocity_q16(), 0);
    assert!(servo.status_flags().contains(StatusFlags::MOVE_DONE));
}
