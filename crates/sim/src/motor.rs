//! The brushed DC motor: armature circuit, back-EMF and brush/bearing friction.

/// Electrical and mechanical constants of the motor, at the motor shaft.
///
/// Defaults: [`DcMotorParams::PROTOTYPE`], a 24 V winding matched to the figures the design
/// paper gives for maxon package 438494 (24 V, 1.5 A nominal, 1657 N mm nominal output torque,
/// 818.87 deg/s top output speed, 71:1). Where each number comes from:
/// - torque constant 23.57 mN m/A (= back-EMF constant, V s/rad, in SI): derived so that the
///   no-load speed at 24 V, after the no-load current's resistive drop, is the paper's
///   818.87 deg/s x 71 = 1014.7 rad/s (9690 rpm), i.e. a speed constant of about 405 rpm/V.
///   Check: 1.5 A nominal gives 35.4 mN m at the motor and 1.76 N m at the output through
///   71:1 at 70 %, within 6 % of the paper's 1657 N mm.
/// - terminal resistance 2.0 ohm and inductance 0.20 mH: assumed, typical of maxon's 20-40 W
///   graphite-brush 24 V windings of this speed constant (RE 25 / RE 30 class, electrical time
///   constant about 0.1 ms); not checked against the package's own sheet.
/// - rotor inertia 10.8 g cm^2: assumed, the RE 25 class value (the RE 30 class is about three
///   times that); reflected through 71:1 it is 5.4e-3 kg m^2 at each output.
/// - no-load current 40 mA: assumed, typical of this class; it sets the friction torque.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DcMotorParams {
    /// Torque constant, N m/A; also the back-EMF constant in V s/rad.
    pub torque_constant_nm_per_a: f64,
    /// Terminal resistance, ohm.
    pub terminal_resistance_ohm: f64,
    /// Terminal inductance, H. Zero selects the quasi-static model (current settles within
    /// each step).
    pub terminal_inductance_h: f64,
    /// Rotor inertia, kg m^2.
    pub rotor_inertia_kg_m2: f64,
    /// No-load current, A: the friction torque is `torque_constant * no_load_current`.
    pub no_load_current_a: f64,
    /// Motor speed below which the friction torque is scaled down linearly to zero, rad/s: a
    /// regularised Coulomb friction that stays stable with an explicit step (10 rad/s at the
    /// motor is 8 deg/s at the output).
    pub friction_smoothing_rad_s: f64,
}

impl DcMotorParams {
    /// The prototype's motor, see the type's documentation.
    pub const PROTOTYPE: DcMotorParams = DcMotorParams {
        torque_constant_nm_per_a: 0.023_573,
        terminal_resistance_ohm: 2.0,
        terminal_inductance_h: 0.20e-3,
        rotor_inertia_kg_m2: 10.8e-7,
        no_load_current_a: 0.040,
        friction_smoothing_rad_s: 10.0,
    };

    /// Friction torque at full slip, N m at the motor shaft.
    #[must_use]
    pub fn friction_torque_nm(&self) -> f64 {
        self.torque_constant_nm_per_a * self.no_load_current_a
    }

    /// Steady no-load speed at `voltage_v`, rad/s at the motor: the back-EMF takes what the
    /// friction current's resistive drop leaves (valid above the friction smoothing band).
    #[must_use]
    pub fn no_load_speed_rad_s(&self, voltage_v: f64) -> f64 {
        let drop_v = self.terminal_resistance_ohm * self.no_load_current_a * voltage_v.signum();
        (voltage_v - drop_v) / self.torque_constant_nm_per_a
    }
}

impl Default for DcMotorParams {
    fn default() -> Self {
        Self::PROTOTYPE
    }
}

/// The motor's electrical state.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct DcMotor {
    params: DcMotorParams,
    current_a: f64,
}

impl DcMotor {
    pub(crate) fn new(params: DcMotorParams) -> Self {
        Self {
            params,
            current_a: 0.0,
        }
    }

    /// Armature current, A (positive drives counter-clockwise).
    pub(crate) fn current_a(&self) -> f64 {
        self.current_a
    }

    /// Advances the armature circuit by `dt_s` with `voltage_v` at the terminals (`None`: the
    /// bridge is off and the circuit open) and the shaft turning at `speed_rad_s`.
    ///
    /// L di/dt = V - R i - k w is solved exactly for V and w held over the step, so the step
    /// is stable whatever the ratio of the electrical time constant to `dt_s`.
    pub(crate) fn step(&mut self, voltage_v: Option<f64>, speed_rad_s: f64, dt_s: f64) {
        let Some(voltage_v) = voltage_v else {
            // Open circuit: the current collapses through the bridge's diodes within a few
            // electrical time constants, far below a physics step.
            self.current_a = 0.0;
            return;
        };
        let p = &self.params;
        let steady_a =
            (voltage_v - p.torque_constant_nm_per_a * speed_rad_s) / p.terminal_resistance_ohm;
        self.current_a = if p.terminal_inductance_h > 0.0 {
            let decay = libm::exp(-dt_s * p.terminal_resistance_ohm / p.terminal_inductance_h);
            steady_a + (self.current_a - steady_a) * decay
        } else {
            steady_a
        };
    }

    /// Torque on the shaft, N m: electromagnetic torque less friction at `speed_rad_s`.
    pub(crate) fn shaft_torque_nm(&self, speed_rad_s: f64) -> f64 {
        let p = &self.params;
        let slip = (speed_rad_s / p.friction_smoothing_rad_s).clamp(-1.0, 1.0);
        p.torque_constant_nm_per_a * self.current_a - p.friction_torque_nm() * slip
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn prototype_no_load_speed_is_the_papers_top_speed() {
        let p = DcMotorParams::PROTOTYPE;
        let out_deg_s = p.no_load_speed_rad_s(24.0).to_degrees() / 71.0;
        assert!((out_deg_s - 818.87).abs() < 0.5, "{out_deg_s} deg/s");
    }

    #[test]
    fn current_settles_to_the_stall_value_without_overshoot() {
        let mut m = DcMotor::new(DcMotorParams::PROTOTYPE);
        let mut last = 0.0;
        for _ in 0..20 {
            m.step(Some(24.0), 0.0, 1e-3);
            assert!(m.current_a() >= last && m.current_a() <= 12.0 + 1e-12);
            last = m.current_a();
        }
        assert!((m.current_a() - 12.0).abs() < 1e-9);
        m.step(None, 0.0, 1e-3);
        assert_eq!(m.current_a(), 0.0);
    }

    #[test]
    fn inductance_delays_the_current_by_its_time_constant() {
        let p = DcMotorParams::PROTOTYPE;
        let tau_s = p.terminal_inductance_h / p.terminal_resistance_ohm;
        let mut m = DcMotor::new(p);
        m.step(Some(24.0), 0.0, tau_s);
        // One time constant: 1 - 1/e of the final 12 A.
        assert!((m.current_a() - 12.0 * (1.0 - (-1.0_f64).exp())).abs() < 1e-9);
    }

    #[test]
    fn friction_opposes_motion_and_vanishes_at_rest() {
        let m = DcMotor::new(DcMotorParams::PROTOTYPE);
        let f = DcMotorParams::PROTOTYPE.friction_torque_nm();
        assert_eq!(m.shaft_torque_nm(0.0), 0.0);
        assert!((m.shaft_torque_nm(100.0) + f).abs() < 1e-15);
        assert!((m.shaft_torque_nm(-100.0) - f).abs() < 1e-15);
    }
}
