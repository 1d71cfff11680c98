//! A frictionless first-order motor per axis: the plant for tests.

use std::time::Duration;

use super::mechanism::{AxisDrive, AxisInputs, BoardInputs, Mechanism};

/// The parameters of one [`IdealPlant`] axis.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct IdealAxisParameters {
    /// Steady-state speed at full PWM (255) forward, counts/s.
    pub full_scale_speed_counts_per_s: f64,
    /// Time constant of the first-order lag from applied duty to speed, s.
    pub time_constant_s: f64,
    /// CUR_SENSE reading when the motor is stalled at full PWM; the reading is proportional to
    /// the motor current, |duty − speed / full-scale speed|, saturating at 255.
    pub stall_current_sense: u8,
    /// Encoder index: active for one count every this many counts (0 = no index pulse).
    pub index_period_counts: u32,
}

impl IdealAxisParameters {
    /// A small DC motor with a 500-line (2000-count) encoder: 100 rev/s at full PWM
    /// (200,000 counts/s), a 20 ms mechanical time constant, CUR_SENSE 200 at full stall, an
    /// index pulse once per revolution.
    pub const DEFAULT: Self = Self {
        full_scale_speed_counts_per_s: 200_000.0,
        time_constant_s: 0.020,
        stall_current_sense: 200,
        index_period_counts: 2000,
    };
}

impl Default for IdealAxisParameters {
    fn default() -> Self {
        Self::DEFAULT
    }
}

/// The state of one axis.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
struct AxisState {
    position_counts: f64,
    speed_counts_per_s: f64,
    duty: f64,
    amplifier_enabled: bool,
}

/// Independent axes, each a motor whose speed follows the applied duty with a first-order lag:
/// `τ·dv/dt = duty·v_max − v`. No friction and no load; the encoder is exact (the count is the
/// position rounded toward −∞, as an edge counter reads it).
///
/// Each step integrates the lag exactly for the duty held over the step, so the result does not
/// depend on the step length. With the amplifier disabled the bridge is open: no current, and the
/// motor coasts at its present speed (there is no friction to stop it).
#[derive(Clone, Debug)]
pub struct IdealPlant {
    parameters: Vec<IdealAxisParameters>,
    axes: Vec<AxisState>,
}

impl IdealPlant {
    /// `axis_count` axes with [`IdealAxisParameters::DEFAULT`], at rest at count 0.
    pub fn new(axis_count: usize) -> Self {
        Self::with_parameters(vec![IdealAxisParameters::DEFAULT; axis_count])
    }

    /// One axis per entry of `parameters`, at rest at count 0.
    pub fn with_parameters(parameters: Vec<IdealAxisParameters>) -> Self {
        let axes = vec![AxisState::default(); parameters.len()];
        Self { parameters, axes }
    }

    /// The position of `axis` including its fraction, counts.
    pub fn position_counts(&self, axis: usize) -> f64 {
        self.axes[axis].position_counts
    }

    /// The speed of `axis`, counts/s.
    pub fn speed_counts_per_s(&self, axis: usize) -> f64 {
        self.axes[axis].speed_counts_per_s
    }

    /// Moves `axis` to `position_counts` at rest, as if turned by hand with the power off.
    pub fn place(&mut self, axis: usize, position_counts: f64) {
        self.axes[axis] = AxisState {
            position_counts,
            ..AxisState::default()
        };
    }

    /// Runs every axis for `dt` with `drives[i]` on axis `i`, integrating the lag exactly.
    pub fn step(&mut self, dt: Duration, drives: &[AxisDrive]) {
        let dt_s = dt.as_secs_f64();
        for ((axis, parameters), drive) in self.axes.iter_mut().zip(&self.parameters).zip(drives) {
            axis.duty = drive.duty();
            axis.amplifier_enabled = drive.amplifier_enabled;
            let start_speed = axis.speed_counts_per_s;
            if !drive.amplifier_enabled {
                axis.position_counts += start_speed * dt_s;
                continue;
            }
            let target = axis.duty * parameters.full_scale_speed_counts_per_s;
            let tau = parameters.time_constant_s;
            let decay = libm::exp(-dt_s / tau);
            axis.speed_counts_per_s = target + (start_speed - target) * decay;
            axis.position_counts += target * dt_s + (start_speed - target) * tau * (1.0 - decay);
        }
    }

    /// The encoder counter of `axis`.
    pub fn encoder_counts(&self, axis: usize) -> i32 {
        // Two's-complement wrap like the chip's 32-bit counter.
        self.axes[axis].position_counts.floor() as i64 as i32
    }

    /// The CUR_SENSE reading of `axis`.
    pub fn current_sense(&self, axis: usize) -> u8 {
        let (state, parameters) = (&self.axes[axis], &self.parameters[axis]);
        let back_emf = state.speed_counts_per_s / parameters.full_scale_speed_counts_per_s;
        // An open bridge carries no current whatever the motor does.
        let current = if state.amplifier_enabled {
            (state.duty - back_emf).abs()
        } else {
            0.0
        };
        (current * f64::from(parameters.stall_current_sense))
            .round()
            .min(255.0) as u8
    }

    /// The index input of `axis` (no limit switches).
    pub fn axis_inputs(&self, axis: usize) -> AxisInputs {
        let period = self.parameters[axis].index_period_counts;
        let index =
            period != 0 && i64::from(self.encoder_counts(axis)).rem_euclid(i64::from(period)) == 0;
        AxisInputs {
            index,
            ..AxisInputs::default()
        }
    }
}

impl Mechanism for IdealPlant {
    fn axis_count(&self) -> usize {
        self.axes.len()
    }

    fn run_to(&mut self, from: Duration, to: Duration, drives: &[AxisDrive]) {
        self.step(to.saturating_sub(from), drives);
    }

    fn inputs(&self, axis: usize) -> BoardInputs {
        BoardInputs {
            encoder_counts: self.encoder_counts(axis),
            current_sense: self.current_sense(axis),
            pins: self.axis_inputs(axis),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn full_forward() -> [AxisDrive; 1] {
        [AxisDrive {
            pwm: 255,
            reverse: false,
            amplifier_enabled: true,
        }]
    }

    #[test]
    fn speed_follows_the_duty_with_the_time_constant() {
        let mut plant = IdealPlant::new(1);
        plant.step(Duration::from_millis(20), &full_forward());
        // One time constant: 1 − e⁻¹ of full speed.
        let expected = 200_000.0 * (1.0 - (-1.0f64).exp());
        assert!((plant.speed_counts_per_s(0) - expected).abs() < 1e-6);
        // Stepping in small pieces gives the same answer: the lag is integrated exactly.
        let mut fine = IdealPlant::new(1);
        for _ in 0..20_000 {
            fine.step(Duration::from_micros(1), &full_forward());
        }
        assert!((fine.speed_counts_per_s(0) - expected).abs() < 1e-3);
        assert!((fine.position_counts(0) - plant.position_counts(0)).abs() < 1e-3);
    }

    #[test]
    fn current_is_high_at_stall_and_falls_with_speed() {
        let mut plant = IdealPlant::new(1);
        plant.step(Duration::from_nanos(1), &full_forward());
        assert_eq!(plant.current_sense(0), 200);
        plant.step(Duration::from_secs(1), &full_forward());
        assert_eq!(plant.current_sense(0), 0);
    }

    #[test]
    fn disabled_amplifier_coasts_and_draws_nothing() {
        let mut plant = IdealPlant::new(1);
        plant.step(Duration::from_millis(100), &full_forward());
        let speed = plant.speed_counts_per_s(0);
        let off = [AxisDrive {
            amplifier_enabled: false,
            ..full_forward()[0]
        }];
        let before = plant.position_counts(0);
        plant.step(Duration::from_millis(10), &off);
        assert_eq!(plant.speed_counts_per_s(0), speed);
        assert!((plant.position_counts(0) - before - speed * 0.010).abs() < 1e-6);
        assert_eq!(plant.current_sense(0), 0);
    }

    #[test]
    fn encoder_counts_edges_and_index_marks_each_revolution() {
        let mut plant = IdealPlant::new(1);
        plant.place(0, -0.5);
        assert_eq!(plant.encoder_counts(0), -1);
        plant.place(0, 4000.25);
        assert_eq!(plant.encoder_counts(0), 4000);
        assert!(plant.axis_inputs(0).index);
        plant.place(0, 4001.0);
        assert!(!plant.axis_inputs(0).index);
    }
}
