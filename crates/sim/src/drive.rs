//! One motor package as the PIC-SERVO board sees it: PWM in, encoder count and current out.

use crate::encoder::EncoderParams;
use crate::error::SimError;
use crate::gearhead::GearheadParams;
use crate::motor::{DcMotor, DcMotorParams};

/// The PWM output of a PIC-SERVO: an 8-bit magnitude and a direction bit.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct PwmCommand {
    /// Duty cycle, 0-255 of 255.
    pub magnitude: u8,
    /// Direction bit: `false` drives towards increasing counts (counter-clockwise, positive
    /// angle), `true` the other way (the PIC-SERVO sets DIR = 1 for a negative output).
    pub reverse: bool,
}

impl PwmCommand {
    /// No drive.
    pub const OFF: PwmCommand = PwmCommand {
        magnitude: 0,
        reverse: false,
    };

    /// The signed duty in [-1, 1]: magnitude / 255, negative when `reverse`.
    #[must_use]
    pub fn duty(self) -> f64 {
        let d = f64::from(self.magnitude) / 255.0;
        if self.reverse { -d } else { d }
    }
}

/// The current-sense path into the board's 8-bit A/D converter.
///
/// The PIC-SERVO reads 0-5 V as 0-255. The default scale, 39 counts per amp, is the one
/// figure on record for a PIC-SERVO board's current input (the SC 3PH board, `docs/device.md`);
/// it saturates at 255 counts, 6.5 A. The sense is of magnitude only, like the bridge's
/// current-sense output.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CurrentSenseParams {
    /// A/D counts per amp of motor current.
    pub counts_per_amp: f64,
}

impl CurrentSenseParams {
    /// 39 counts per amp.
    pub const PROTOTYPE: CurrentSenseParams = CurrentSenseParams {
        counts_per_amp: 39.0,
    };

    /// The A/D reading for `current_a`: |I| x scale, rounded to nearest, saturating at 255.
    #[must_use]
    pub fn reading(&self, current_a: f64) -> u8 {
        (current_a.abs() * self.counts_per_amp)
            .round()
            .clamp(0.0, 255.0) as u8
    }
}

impl Default for CurrentSenseParams {
    fn default() -> Self {
        Self::PROTOTYPE
    }
}

/// Everything about one drive: supply, motor, gearhead, encoder, current sense.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DriveParams {
    /// Supply voltage of the H-bridge, V (24 V on the prototype). The bridge applies
    /// duty x supply on average: at the 19.53 kHz PWM carrier the motor's 0.1 ms electrical
    /// time constant smooths the pulses, so the average-voltage model is accurate at 1 kHz.
    pub supply_v: f64,
    /// The motor.
    pub motor: DcMotorParams,
    /// The gearhead.
    pub gearhead: GearheadParams,
    /// The encoder on the motor shaft.
    pub encoder: EncoderParams,
    /// The current sense.
    pub current_sense: CurrentSenseParams,
}

impl DriveParams {
    /// The prototype's drive (maxon package 438494, see the parts' documentation).
    pub const PROTOTYPE: DriveParams = DriveParams {
        supply_v: 24.0,
        motor: DcMotorParams::PROTOTYPE,
        gearhead: GearheadParams::PROTOTYPE,
        encoder: EncoderParams::PROTOTYPE,
        current_sense: CurrentSenseParams::PROTOTYPE,
    };

    /// Encoder counts per output turn (4 x lines x ratio, rounded to nearest).
    #[must_use]
    pub fn counts_per_output_rev(&self) -> f64 {
        (f64::from(self.encoder.counts_per_motor_rev()) * self.gearhead.ratio).round()
    }

    /// Steady no-load output speed for a signed `duty`, rad/s.
    #[must_use]
    pub fn no_load_output_speed_rad_s(&self, duty: f64) -> f64 {
        self.motor.no_load_speed_rad_s(duty * self.supply_v) / self.gearhead.ratio
    }

    /// The drive as the host's force estimator models it
    /// (`nurse_controller::assist::DriveModel`): these catalogue figures, nothing of a
    /// simulation's state.
    #[must_use]
    pub fn model(&self) -> nurse_controller::assist::DriveModel {
        nurse_controller::assist::DriveModel {
            torque_constant_nm_per_a: self.motor.torque_constant_nm_per_a,
            terminal_resistance_ohm: self.motor.terminal_resistance_ohm,
            supply_v: self.supply_v,
            ratio: self.gearhead.ratio,
            efficiency: self.gearhead.efficiency,
            friction_torque_nm: self.motor.friction_torque_nm(),
            smoothing_rad_s: self.motor.friction_smoothing_rad_s,
        }
    }

    /// Rotor inertia reflected to the output, kg m^2.
    #[must_use]
    pub fn reflected_inertia_kg_m2(&self) -> f64 {
        self.gearhead
            .reflected_inertia_kg_m2(self.motor.rotor_inertia_kg_m2)
    }

    /// Checks that every value is usable.
    ///
    /// # Errors
    /// The first parameter out of range.
    pub fn validate(&self) -> Result<(), SimError> {
        let positive = [
            ("drive.supply_v", self.supply_v),
            (
                "drive.motor.torque_constant_nm_per_a",
                self.motor.torque_constant_nm_per_a,
            ),
            (
                "drive.motor.terminal_resistance_ohm",
                self.motor.terminal_resistance_ohm,
            ),
            (
                "drive.motor.rotor_inertia_kg_m2",
                self.motor.rotor_inertia_kg_m2,
            ),
            (
                "drive.motor.friction_smoothing_rad_s",
                self.motor.friction_smoothing_rad_s,
            ),
            ("drive.gearhead.ratio", self.gearhead.ratio),
            (
                "drive.current_sense.counts_per_amp",
                self.current_sense.counts_per_amp,
            ),
        ];
        for (name, value) in positive {
            if !(value.is_finite() && value > 0.0) {
                return Err(SimError::BadParameter {
                    name,
                    value,
                    why: "must be positive and finite",
                });
            }
        }
        let non_negative = [
            (
                "drive.motor.terminal_inductance_h",
                self.motor.terminal_inductance_h,
            ),
            (
                "drive.motor.no_load_current_a",
                self.motor.no_load_current_a,
            ),
            ("drive.gearhead.backlash_rad", self.gearhead.backlash_rad),
        ];
        for (name, value) in non_negative {
            if !(value.is_finite() && value >= 0.0) {
                return Err(SimError::BadParameter {
                    name,
                    value,
                    why: "must be zero or positive and finite",
                });
            }
        }
        let eff = self.gearhead.efficiency;
        if !(eff > 0.0 && eff <= 1.0) {
            return Err(SimError::BadParameter {
                name: "drive.gearhead.efficiency",
                value: eff,
                why: "must be in (0, 1]",
            });
        }
        if self.encoder.lines == 0 {
            return Err(SimError::BadParameter {
                name: "drive.encoder.lines",
                value: 0.0,
                why: "must be at least 1",
            });
        }
        Ok(())
    }
}

impl Default for DriveParams {
    fn default() -> Self {
        Self::PROTOTYPE
    }
}

/// The state of one drive between physics steps.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Drive {
    params: DriveParams,
    motor: DcMotor,
    duty: f64,
    amplifier_enabled: bool,
    /// Output-side rotor angle at count 0, rad.
    zero_output_rad: f64,
    output_torque_nm: f64,
}

impl Drive {
    /// A drive at rest, amplifier enabled, PWM 0, count 0 at output angle `zero_output_rad`.
    pub(crate) fn new(params: DriveParams, zero_output_rad: f64) -> Self {
        Self {
            params,
            motor: DcMotor::new(params.motor),
            duty: 0.0,
            amplifier_enabled: true,
            zero_output_rad,
            output_torque_nm: 0.0,
        }
    }

    pub(crate) fn params(&self) -> &DriveParams {
        &self.params
    }

    pub(crate) fn set_duty(&mut self, duty: f64) {
        self.duty = duty;
    }

    pub(crate) fn duty(&self) -> f64 {
        self.duty
    }

    pub(crate) fn set_amplifier_enabled(&mut self, enabled: bool) {
        self.amplifier_enabled = enabled;
    }

    pub(crate) fn amplifier_enabled(&self) -> bool {
        self.amplifier_enabled
    }

    /// Advances the motor by `dt_s` with the rotor at `rotor_rate_rad_s` (output side) and
    /// returns the torque at the gear output for the coming step, N m.
    ///
    /// With the amplifier enabled the bridge applies duty x supply, PWM 0 included, which
    /// shorts the winding and brakes (sign-magnitude drive); disabled, the winding is open.
    pub(crate) fn step(&mut self, rotor_rate_rad_s: f64, dt_s: f64) -> f64 {
        let ratio = self.params.gearhead.ratio;
        let motor_speed = rotor_rate_rad_s * ratio;
        let voltage = self
            .amplifier_enabled
            .then_some(self.duty * self.params.supply_v);
        self.motor.step(voltage, motor_speed, dt_s);
        let shaft = self.motor.shaft_torque_nm(motor_speed);
        self.output_torque_nm = self.params.gearhead.output_torque_nm(
            shaft,
            motor_speed,
            self.params.motor.friction_smoothing_rad_s,
        );
        self.output_torque_nm
    }

    /// The torque at the gear output applied in the last step, N m.
    pub(crate) fn output_torque_nm(&self) -> f64 {
        self.output_torque_nm
    }

    pub(crate) fn current_a(&self) -> f64 {
        self.motor.current_a()
    }

    pub(crate) fn current_reading(&self) -> u8 {
        self.params.current_sense.reading(self.motor.current_a())
    }

    /// The encoder count with the rotor at output angle `rotor_output_rad`.
    pub(crate) fn counts(&self, rotor_output_rad: f64) -> i32 {
        let motor_rad = (rotor_output_rad - self.zero_output_rad) * self.params.gearhead.ratio;
        self.params.encoder.counts(motor_rad)
    }

    /// Makes the current rotor position count 0.
    pub(crate) fn reset_counts(&mut self, rotor_output_rad: f64) {
        self.zero_output_rad = rotor_output_rad;
    }

    /// Shifts every later count by `counts` without the rotor moving: a glitch on the
    /// quadrature lines (noise counted as edges).
    pub(crate) fn slip_counts(&mut self, counts: i32) {
        let per_output_rad = f64::from(self.params.encoder.counts_per_motor_rev())
            * self.params.gearhead.ratio
            / core::f64::consts::TAU;
        self.zero_output_rad -= f64::from(counts) / per_output_rad;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn pwm_maps_to_signed_duty() {
        assert_eq!(PwmCommand::OFF.duty(), 0.0);
        let full = PwmCommand {
            magnitude: 255,
            reverse: true,
        };
        assert_eq!(full.duty(), -1.0);
        let half = PwmCommand {
            magnitude: 51,
            reverse: false,
        };
        assert!((half.duty() - 0.2).abs() < 1e-15);
    }

    #[test]
    fn current_sense_scales_rounds_and_saturates() {
        let s = CurrentSenseParams::PROTOTYPE;
        assert_eq!(s.reading(0.0), 0);
        assert_eq!(s.reading(1.5), 59); // 58.5 rounds up
        assert_eq!(s.reading(-1.0), 39);
        assert_eq!(s.reading(100.0), 255);
    }

    #[test]
    fn prototype_counts_and_validation() {
        let p = DriveParams::PROTOTYPE;
        assert_eq!(p.counts_per_output_rev(), 284_000.0);
        assert!(p.validate().is_ok());
        let bad = DriveParams {
            gearhead: GearheadParams {
                efficiency: 1.5,
                ..GearheadParams::PROTOTYPE
            },
            ..p
        };
        assert!(matches!(
            bad.validate(),
            Err(SimError::BadParameter {
                name: "drive.gearhead.efficiency",
                ..
            })
        ));
    }

    /// The host's drive model (`DriveParams::model`, the force estimator's) gives the torque
    /// the simulated drive puts out for its current, driving, braking and back-driven alike.
    #[test]
    fn the_estimators_drive_model_gives_the_drives_torque() {
        let params = DriveParams::PROTOTYPE;
        let model = params.model();
        for (duty, rate_rad_s) in [
            (0.3, 0.0),
            (0.3, 0.5),
            (-0.2, 0.5),
            (0.05, -1.0),
            (0.0, 0.3),
            (0.02, 0.08),
        ] {
            let mut drive = Drive::new(params, 0.0);
            drive.set_duty(duty);
            let mut torque_nm = 0.0;
            for _ in 0..20 {
                torque_nm = drive.step(rate_rad_s, 1e-3);
            }
            let modelled_nmm = model.output_torque_nmm(drive.current_a(), rate_rad_s);
            assert!(
                (modelled_nmm - torque_nm * 1e3).abs() < 1e-9,
                "duty {duty}, {rate_rad_s} rad/s: {modelled_nmm} N mm against {} N mm",
                torque_nm * 1e3
            );
        }
    }

    #[test]
    fn stalled_drive_at_full_duty_gives_its_stall_torque() {
        let mut d = Drive::new(DriveParams::PROTOTYPE, 0.0);
        d.set_duty(1.0);
        let mut torque = 0.0;
        for _ in 0..10 {
            torque = d.step(0.0, 1e-3);
        }
        // 12 A x 23.573 mN m/A x 71 x 0.7.
        assert!((torque - 12.0 * 0.023_573 * 71.0 * 0.7).abs() < 1e-9);
        assert_eq!(d.current_reading(), 255);
        d.set_amplifier_enabled(false);
        assert_eq!(d.step(0.0, 1e-3), 0.0);
    }
}
