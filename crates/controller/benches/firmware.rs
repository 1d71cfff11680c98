//! Cost of the per-tick firmware work: one PID step and one trapezoidal profile step mid-move.
//!
//! Run with `cargo bench -p nurse-controller --bench firmware`. The chip has 512 µs per tick for
//! everything; these figures show how much of a host core one emulated axis takes.

use divan::{Bencher, black_box};
use nurse_controller::firmware::pid::Pid;
use nurse_controller::firmware::profile::ProfileGenerator;
use nurse_controller::firmware::{
    AccelerationWord, Gains, Servo, TickInput, TrajectoryCommand, VelocityWord,
};

fn main() {
    divan::main();
}

/// The datasheet's example gains with every stage of the filter in use.
fn gains() -> Gains {
    Gains {
        current_limit: 53,
        derivative_lookback_ticks: 3,
        deadband: 4,
        ..Gains::EXAMPLE
    }
}

/// One PID filter step on a non-trivial error, with the integral and history warmed up.
#[divan::bench]
fn pid_tick(bencher: Bencher) {
    let gains = gains();
    let mut pid = Pid::new();
    for e in -50..50 {
        pid.step(&gains, e).unwrap();
    }
    let mut error_counts = 17;
    bencher.bench_local(|| {
        error_counts = -error_counts;
        pid.step(black_box(&gains), black_box(error_counts))
    });
}

/// One trapezoidal step from a state in the middle of a long move (cruising, braking point
/// recomputed every tick).
#[divan::bench]
fn profile_tick_trapezoidal_mid_move(bencher: Bencher) {
    let velocity = VelocityWord::from_counts_per_s(50_000.0).unwrap();
    let acceleration = AccelerationWord::from_counts_per_s2(200_000.0).unwrap();
    let goal_counts = 1_000_000;
    let mut mid_move = ProfileGenerator::at(0);
    for _ in 0..2_000 {
        mid_move.step_trapezoidal(goal_counts, velocity, acceleration);
    }
    assert!(mid_move.velocity_q16() > 0);
    bencher
        .with_inputs(|| mid_move)
        .bench_local_refs(|profile| {
            profile.step_trapezoidal(black_box(goal_counts), velocity, acceleration)
        });
}

/// A whole servo tick (profile + PID + current limit + flags) mid-move, for scale.
#[divan::bench]
fn servo_tick_mid_move(bencher: Bencher) {
    let mut servo = Servo::new();
    servo.set_gains(gains());
    servo.stop(nurse_controller::firmware::StopCommand {
        amplifier_enable: true,
        mode: nurse_controller::firmware::StopMode::Abrupt,
    });
    servo.load_trajectory(TrajectoryCommand::move_to(
        1_000_000,
        VelocityWord::from_counts_per_s(50_000.0).unwrap(),
        AccelerationWord::from_counts_per_s2(200_000.0).unwrap(),
    ));
    let mut motor_counts = 0;
    for _ in 0..2_000 {
        servo.tick(TickInput {
            position_counts: motor_counts,
            current_sense: 0,
        });
        motor_counts = servo.command_position_counts();
    }
    bencher.bench_local(|| {
        let out = servo.tick(black_box(TickInput {
            position_counts: motor_counts,
            current_sense: 0,
        }));
        motor_counts = servo.command_position_counts();
        out
    });
}
