//! The drive train as the host models it: what a motor current gives at the gear output, and
//! which way the current flows when the board reports only its magnitude.

use crate::firmware::Gains;

/// One motor package (DC motor, gearhead) in the figures the estimator needs. Built from the
/// device's data (`nurse_sim::DriveParams::model` gives the simulated prototype's), never from
/// a simulator's state.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DriveModel {
    /// Torque constant (also the back-EMF constant), N m/A.
    pub torque_constant_nm_per_a: f64,
    /// Terminal resistance, ohm.
    pub terminal_resistance_ohm: f64,
    /// Supply of the H-bridge, V.
    pub supply_v: f64,
    /// Gear ratio (motor turns per output turn).
    pub ratio: f64,
    /// Gearhead efficiency when the motor drives the load; when the load drives the motor the
    /// gearhead takes 1 / efficiency times the ideal torque instead.
    pub efficiency: f64,
    /// The motor's own friction at the shaft (torque constant x no-load current), N m.
    pub friction_torque_nm: f64,
    /// Motor speed over which friction and the gearhead's direction of power flow change
    /// sign smoothly, rad/s.
    pub smoothing_rad_s: f64,
}

impl DriveModel {
    /// The torque at the gear output, N mm, of a motor carrying `current_a` (signed: positive
    /// drives towards increasing angle) with its output turning at `joint_rate_rad_s`.
    ///
    /// The motor's shaft torque is K i less its friction; the gearhead passes `efficiency` of
    /// it when the motor drives, and the load must put in 1 / `efficiency` of it when it drives
    /// the motor (a patient back-driving a braking motor), with a smooth change between the
    /// two over `smoothing_rad_s` of motor speed.
    #[must_use]
    pub fn output_torque_nmm(&self, current_a: f64, joint_rate_rad_s: f64) -> f64 {
        let motor_rad_s = joint_rate_rad_s * self.ratio;
        let slip = (motor_rad_s / self.smoothing_rad_s).clamp(-1.0, 1.0);
        let shaft_nm = self.torque_constant_nm_per_a * current_a - self.friction_torque_nm * slip;
        let ideal_nm = shaft_nm * self.ratio;
        let eta = self.efficiency;
        let out_nm = if shaft_nm * motor_rad_s >= 0.0 {
            ideal_nm * eta
        } else {
            let w = (libm::fabs(motor_rad_s) / self.smoothing_rad_s).min(1.0);
            ideal_nm * (eta + (1.0 / eta - eta) * w)
        };
        out_nm * 1e3
    }

    /// The motor current with its sign, A, from the magnitude `magnitude_a` the board's
    /// current sense reports (it cannot tell the direction).
    ///
    /// The sign is that of the current the board's filter drives: with the integral gain at 0
    /// (the assist gains, [`Gains::ASSIST`]) its output is Kp e (plus a derivative term that
    /// is small while the error changes slowly), so the bridge applies
    /// V = clamp(Kp e / 256, OL) / 255 x supply and the current is (V - K w) / R, back-EMF
    /// included. Where that model current is under a sense count the reading is about zero
    /// anyway and its sign does not matter.
    #[must_use]
    pub fn signed_current_a(
        &self,
        magnitude_a: f64,
        position_error_counts: i32,
        gains: &Gains,
        joint_rate_rad_s: f64,
    ) -> f64 {
        let model = self.model_current_a(position_error_counts, gains, joint_rate_rad_s);
        if model < 0.0 {
            -magnitude_a
        } else {
            magnitude_a
        }
    }

    /// The current the board's proportional term would drive, A ([`Self::signed_current_a`]).
    #[must_use]
    pub fn model_current_a(
        &self,
        position_error_counts: i32,
        gains: &Gains,
        joint_rate_rad_s: f64,
    ) -> f64 {
        let limit = f64::from(gains.output_limit);
        let pwm =
            (f64::from(gains.kp) * f64::from(position_error_counts) / 256.0).clamp(-limit, limit);
        let volts = pwm / 255.0 * self.supply_v;
        let back_emf_v = self.torque_constant_nm_per_a * joint_rate_rad_s * self.ratio;
        (volts - back_emf_v) / self.terminal_resistance_ohm
    }

    /// The output torque of `current_a` with the motor at rest and driving, N mm: the
    /// catalogue's torque per ampere (K x ratio x efficiency).
    #[must_use]
    pub fn torque_nmm_per_a(&self) -> f64 {
        self.torque_constant_nm_per_a * self.ratio * self.efficiency * 1e3
    }
}

/// The simulated prototype's figures (maxon 438494 as `nurse_sim::DriveParams::PROTOTYPE`), for
/// the module tests: this crate cannot see the simulator's.
#[cfg(test)]
pub(super) const TEST_PROTOTYPE: DriveModel = DriveModel {
    torque_constant_nm_per_a: 0.023_573,
    terminal_resistance_ohm: 2.0,
    supply_v: 24.0,
    ratio: 71.0,
    efficiency: 0.7,
    friction_torque_nm: 0.023_573 * 0.040,
    smoothing_rad_s: 10.0,
};

#[cfg(test)]
mod tests {
    use super::*;

    const PROTOTYPE: DriveModel = TEST_PROTOTYPE;

    /// By hand: 1 A at rest gives 23.573 mN m x 71 x 0.7 = 1171.6 N mm; moving forward the
    /// friction (0.943 mN m at the shaft) comes off first; back-driven (current against the
    /// motion) the load must supply 1/0.7 of the ideal torque.
    #[test]
    fn output_torque_by_hand() {
        let m = PROTOTYPE;
        assert!((m.output_torque_nmm(1.0, 0.0) - 1171.58).abs() < 0.01);
        assert!((m.torque_nmm_per_a() - 1171.58).abs() < 0.01);
        let fast = 1.0; // rad/s at the output: 71 rad/s at the motor, past the smoothing
        let driving = (0.023_573 - 0.023_573 * 0.040) * 71.0 * 0.7 * 1e3;
        assert!((m.output_torque_nmm(1.0, fast) - driving).abs() < 1e-6);
        let braking = (-0.023_573 - 0.023_573 * 0.040) * 71.0 / 0.7 * 1e3;
        assert!((m.output_torque_nmm(-1.0, fast) - braking).abs() < 1e-6);
    }

    /// The sign follows the proportional term and, at speed with a small error, the back-EMF:
    /// a patient pushing a holding motor forward makes it brake, the current flows backwards.
    #[test]
    fn the_sign_follows_the_bridge_voltage_less_the_back_emf() {
        let m = PROTOTYPE;
        let g = Gains::ASSIST;
        assert_eq!(m.signed_current_a(0.5, 40, &g, 0.0), 0.5);
        assert_eq!(m.signed_current_a(0.5, -40, &g, 0.0), -0.5);
        // 2 counts of error drive 2 x 250 / 256 = 1.95 PWM = 0.18 V; turning at 0.2 rad/s the
        // motor makes 0.023573 x 14.2 = 0.33 V back: the current is negative.
        assert!(m.model_current_a(2, &g, 0.2) < 0.0);
        assert_eq!(m.signed_current_a(0.1, 2, &g, 0.2), -0.1);
        // The output limit caps the drive.
        let capped = m.model_current_a(100_000, &g, 0.0);
        assert!((capped - 24.0 * f64::from(g.output_limit) / 255.0 / 2.0).abs() < 1e-9);
    }
}
