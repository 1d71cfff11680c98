//! Helpers shared by the plant tests: the default exercise and a position servo standing in
//! for the PIC-SERVO boards.
#![allow(dead_code, unreachable_pub)]

use std::f64::consts::TAU;

use nurse_kinematics::{Encoder, Geometry, JointAngles, Point};
use nurse_sim::{Axis, Plant};

/// The project's default figure eight (`docs/device.md`): a lemniscate of Gerono centred at
/// (0, 424) mm, half-width 150, half-height 75, period `period_s`, from its left tip.
pub fn figure_eight_mm(t_s: f64, period_s: f64) -> Point {
    let s = TAU * t_s / period_s;
    Point::new(-150.0 * s.cos(), 424.0 + 75.0 * (2.0 * s).sin())
}

/// Motor angles on the figure eight at `t_s`.
pub fn figure_eight_angles(t_s: f64, period_s: f64) -> JointAngles {
    Geometry::prototype()
        .inverse(figure_eight_mm(t_s, period_s))
        .expect("the figure eight is reachable")
}

/// A PD position loop on the encoder counts, like the boards' servo, with a feed-forward
/// of the reference velocity; output is a signed duty.
#[derive(Debug, Clone, Copy)]
pub struct Servo {
    /// Duty per count of error.
    pub kp: f64,
    /// Duty per (count/s) of velocity error.
    pub kd: f64,
}

impl Servo {
    pub const STIFF: Servo = Servo {
        kp: 2.0e-3,
        kd: 5.0e-6,
    };

    /// Sets both duties to track `q_ref` (moving at `rate_ref_rad_s`).
    pub fn drive(&self, plant: &mut Plant, q_ref: JointAngles, rate_ref_rad_s: [f64; 2]) {
        let enc = Encoder::PROTOTYPE;
        let rates = plant.joint_rates_rad_s();
        for (i, axis) in Axis::BOTH.into_iter().enumerate() {
            let target = q_ref.to_array()[i];
            let err_counts = enc.counts_per_s(target) - f64::from(plant.encoder_counts(axis));
            let rate_err = enc.counts_per_s(rate_ref_rad_s[i] - rates[i]);
            let ff = rate_ref_rad_s[i] / plant.drive_params(axis).no_load_output_speed_rad_s(1.0);
            let duty = (self.kp * err_counts + self.kd * rate_err + ff).clamp(-1.0, 1.0);
            plant.set_duty(axis, duty).expect("duty clamped");
        }
    }
}

/// Runs the figure eight for `duration_s` with the stiff servo and calls `each` after every
/// step.
pub fn run_figure_eight(
    plant: &mut Plant,
    period_s: f64,
    duration_s: f64,
    mut each: impl FnMut(&Plant),
) {
    let dt_s = plant.dt().as_secs_f64();
    let steps = (duration_s / dt_s).round() as usize;
    for _ in 0..steps {
        let t = plant.now().as_secs_f64() + dt_s;
        let q = figure_eight_angles(t, period_s);
        let q_next = figure_eight_angles(t + 1e-3, period_s);
        let rate = [
            (q_next.theta1_rad - q.theta1_rad) / 1e-3,
            (q_next.theta2_rad - q.theta2_rad) / 1e-3,
        ];
        Servo::STIFF.drive(plant, q, rate);
        plant.step();
        each(plant);
    }
}
