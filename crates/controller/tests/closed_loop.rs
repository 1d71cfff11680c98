//! Closed-loop sanity check: the whole servo (profile + PID + output stage) drives a tiny ideal
//! integer plant whose velocity is proportional to the PWM output, follows a trapezoid to within
//! a few counts and settles exactly on the goal.

use nurse_controller::firmware::{
    AccelerationWord, AuxStatus, Gains, Servo, StatusFlags, StopCommand, StopMode, TickInput,
    TickOutput, TrajectoryCommand, VelocityWord,
};

/// Velocity per PWM unit: 1/8 count per tick, in 16.16.
const PLANT_VELOCITY_Q16_PER_PWM: i64 = 1 << 13;

/// A motor with no inertia: each tick it moves `pwm / 8` counts in the DIR direction, keeping
/// the fraction, and only while the amplifier is enabled.
#[derive(Default)]
struct IdealPlant {
    position_q16: i64,
}

impl IdealPlant {
    fn position_counts(&self) -> i32 {
        (self.position_q16 >> 16) as i32
    }

    fn apply(&mut self, output: TickOutput) {
        if !output.amplifier_enable {
            return;
        }
        let step = i64::from(output.drive.pwm) * PLANT_VELOCITY_Q16_PER_PWM;
        self.position_q16 += if output.drive.reverse { -step } else { step };
    }
}

fn run_tick(servo: &mut Servo, plant: &mut IdealPlant) {
    let output = servo.tick(TickInput {
        position_counts: plant.position_counts(),
        current_sense: 0,
    });
    plant.apply(output);
}

#[test]
fn pid_and_plant_follow_a_trapezoid_and_settle() {
    let mut servo = Servo::new();
    // PWM = 4·e (+ damping): the plant then closes half the error per tick.
    servo.set_gains(Gains {
        kp: 1024,
        kd: 256,
        ki: 0,
        integration_limit: 0,
        output_limit: 255,
        current_limit: 0,
        position_error_limit_counts: 100,
        derivative_lookback_ticks: 1,
        deadband: 0,
    });
    servo.stop(StopCommand {
        amplifier_enable: true,
        mode: StopMode::Abrupt,
    });
    let goal_counts = 3_000;
    servo.load_trajectory(TrajectoryCommand::move_to(
        goal_counts,
        VelocityWord::from_counts_per_tick(2).unwrap(),
        AccelerationWord::from_raw(1 << 12).unwrap(),
    ));

    let mut plant = IdealPlant::default();
    let mut worst_error_counts = 0;
    let mut ticks = 0;
    while !servo.status_flags().contains(StatusFlags::MOVE_DONE) {
        run_tick(&mut servo, &mut plant);
        worst_error_counts = worst_error_counts.max(servo.position_error_counts().abs());
        ticks += 1;
        assert!(ticks < 10_000, "profile never finished");
    }
    assert!(
        servo.aux_status().contains(AuxStatus::SERVO_ON),
        "no position-error trip"
    );
    // At 2 counts/tick the plant needs 16 PWM, i.e. about 4 counts of following error.
    assert!(
        worst_error_counts <= 6,
        "following error {worst_error_counts} counts"
    );

    for _ in 0..100 {
        run_tick(&mut servo, &mut plant);
    }
    assert_eq!(plant.position_counts(), goal_counts, "settled on the goal");
    for _ in 0..100 {
        run_tick(&mut servo, &mut plant);
        assert_eq!(plant.position_counts(), goal_counts, "and stays there");
    }
}
