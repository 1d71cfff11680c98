//! The figures of a run: tracking error at F and, per joint, range, peak rate, acceleration
//! and torque — the numbers of `exercise run`'s JSON result and the design paper's tables.

use nurse_kinematics::Point;
use serde::Serialize;

/// One joint's figures.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct JointFigures {
    /// Lowest angle reached, degrees.
    pub min_deg: f64,
    /// Highest angle reached, degrees.
    pub max_deg: f64,
    /// Largest |rate|, degrees per second.
    pub max_abs_vel_deg_s: f64,
    /// Largest |acceleration|, degrees per second squared.
    pub max_abs_acc_deg_s2: f64,
    /// Largest |output torque| estimated from the motor current, N mm.
    pub peak_torque_nmm: f64,
    /// RMS of the measured minus the commanded acceleration, degrees per second squared: how
    /// much the arm is shaken beyond what the motion asks (both from the same central
    /// differences of rates between samples).
    pub rms_acc_error_deg_s2: f64,
}

/// Accumulates a run cycle by cycle, in constant memory: an hour-long session is 180,000
/// cycles, and nothing here needs more than the last two of them.
#[derive(Debug, Clone, Default)]
pub struct RunStats {
    samples: usize,
    sum_sq_error_mm2: f64,
    max_error_mm: f64,
    joints: [JointAccumulator; 2],
    cycle_s: f64,
}

/// One joint's running figures.
#[derive(Debug, Clone, Copy)]
struct JointAccumulator {
    min_rad: f64,
    max_rad: f64,
    max_abs_rate_rad_s: f64,
    /// The last two rates, oldest first, for the central difference.
    recent_rates_rad_s: [Option<f64>; 2],
    max_abs_accel_rad_s2: f64,
    peak_torque_nmm: f64,
    /// The last commanded angle and its time, for the commanded rate between samples.
    last_command: Option<(f64, f64)>,
    /// The last two commanded rates, oldest first.
    recent_command_rates_rad_s: [Option<f64>; 2],
    sum_sq_accel_error: f64,
    accel_errors: usize,
}

impl Default for JointAccumulator {
    fn default() -> Self {
        Self {
            min_rad: f64::INFINITY,
            max_rad: f64::NEG_INFINITY,
            max_abs_rate_rad_s: 0.0,
            recent_rates_rad_s: [None; 2],
            max_abs_accel_rad_s2: 0.0,
            peak_torque_nmm: 0.0,
            last_command: None,
            recent_command_rates_rad_s: [None; 2],
            sum_sq_accel_error: 0.0,
            accel_errors: 0,
        }
    }
}

impl RunStats {
    /// Statistics of cycles `cycle_s` apart.
    #[must_use]
    pub fn new(cycle_s: f64) -> Self {
        Self {
            cycle_s,
            ..Self::default()
        }
    }

    /// Adds one cycle at run time `t_s`: `commanded` and `measured` F, the commanded and the
    /// measured angles, the measured rates (from the change of position since the last sample)
    /// and the torques.
    #[allow(clippy::too_many_arguments)]
    pub fn push(
        &mut self,
        t_s: f64,
        commanded: Point,
        measured: Point,
        commanded_rad: [f64; 2],
        angles_rad: [f64; 2],
        rates_rad_s: [f64; 2],
        torque_nmm: [f64; 2],
    ) {
        self.samples += 1;
        let d = commanded.distance(measured);
        self.sum_sq_error_mm2 += d * d;
        self.max_error_mm = self.max_error_mm.max(d);
        for (j, joint) in self.joints.iter_mut().enumerate() {
            joint.min_rad = joint.min_rad.min(angles_rad[j]);
            joint.max_rad = joint.max_rad.max(angles_rad[j]);
            joint.max_abs_rate_rad_s = joint.max_abs_rate_rad_s.max(rates_rad_s[j].abs());
            // The commanded rate between samples, as the measured one is taken.
            let command_rate = joint
                .last_command
                .filter(|(t, _)| t_s > *t)
                .map(|(t, angle)| (commanded_rad[j] - angle) / (t_s - t));
            joint.last_command = Some((t_s, commanded_rad[j]));
            // Central differences of the rate: the acceleration at each interior cycle.
            if let [Some(before), Some(_)] = joint.recent_rates_rad_s {
                let accel = (rates_rad_s[j] - before) / (2.0 * self.cycle_s);
                joint.max_abs_accel_rad_s2 = joint.max_abs_accel_rad_s2.max(accel.abs());
                if let ([Some(command_before), Some(_)], Some(command_now)) =
                    (joint.recent_command_rates_rad_s, command_rate)
                {
                    let command_accel = (command_now - command_before) / (2.0 * self.cycle_s);
                    joint.sum_sq_accel_error += (accel - command_accel).powi(2);
                    joint.accel_errors += 1;
                }
            }
            joint.recent_rates_rad_s = [joint.recent_rates_rad_s[1], Some(rates_rad_s[j])];
            joint.recent_command_rates_rad_s = [joint.recent_command_rates_rad_s[1], command_rate];
            joint.peak_torque_nmm = joint.peak_torque_nmm.max(torque_nmm[j].abs());
        }
    }

    /// Cycles recorded.
    #[must_use]
    pub const fn samples(&self) -> usize {
        self.samples
    }

    /// RMS and largest distance between commanded and measured F, mm (zero for no samples).
    #[must_use]
    pub fn tracking_error_mm(&self) -> (f64, f64) {
        if self.samples == 0 {
            return (0.0, 0.0);
        }
        (
            (self.sum_sq_error_mm2 / self.samples as f64).sqrt(),
            self.max_error_mm,
        )
    }

    /// The figures of joint `j`.
    #[must_use]
    pub fn joint(&self, j: usize) -> JointFigures {
        let joint = &self.joints[j];
        JointFigures {
            min_deg: joint.min_rad.to_degrees(),
            max_deg: joint.max_rad.to_degrees(),
            max_abs_vel_deg_s: joint.max_abs_rate_rad_s.to_degrees(),
            max_abs_acc_deg_s2: joint.max_abs_accel_rad_s2.to_degrees(),
            peak_torque_nmm: joint.peak_torque_nmm,
            rms_acc_error_deg_s2: if joint.accel_errors == 0 {
                0.0
            } else {
                (joint.sum_sq_accel_error / joint.accel_errors as f64)
                    .sqrt()
                    .to_degrees()
            },
        }
    }
}

/// The tracking error of each repetition of an exercise, for the session's figures per
/// repetition (`store::RepetitionFigures`, what the clinic's `session_repetitions` holds).
#[derive(Debug, Clone, Default)]
pub struct RepetitionStats {
    /// Per repetition from 1: first and last sample time, samples, sum of squared errors,
    /// largest error.
    reps: Vec<(f64, f64, usize, f64, f64)>,
    cycle_s: f64,
}

impl RepetitionStats {
    /// Statistics of cycles `cycle_s` apart.
    #[must_use]
    pub fn new(cycle_s: f64) -> Self {
        Self {
            reps: Vec::new(),
            cycle_s,
        }
    }

    /// One cycle of repetition `repetition` (from 1) at `t_s`.
    pub fn push(&mut self, repetition: u32, t_s: f64, commanded: Point, measured: Point) {
        let index = repetition.max(1) as usize - 1;
        if self.reps.len() <= index {
            self.reps.resize(index + 1, (t_s, t_s, 0, 0.0, 0.0));
        }
        let d = commanded.distance(measured);
        let rep = &mut self.reps[index];
        if rep.2 == 0 {
            rep.0 = t_s;
        }
        rep.1 = t_s;
        rep.2 += 1;
        rep.3 += d * d;
        rep.4 = rep.4.max(d);
    }

    /// The figures of each repetition that has samples, in order.
    #[must_use]
    pub fn figures(&self) -> Vec<nurse_store::RepetitionFigures> {
        self.reps
            .iter()
            .enumerate()
            .filter(|(_, r)| r.2 > 0)
            .map(
                |(i, &(first, last, n, sum_sq, max))| nurse_store::RepetitionFigures {
                    repetition: i as u32 + 1,
                    duration_s: last - first + self.cycle_s,
                    rms_error_mm: (sum_sq / n as f64).sqrt(),
                    max_error_mm: max,
                },
            )
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn figures_of_a_hand_made_run() {
        let mut stats = RunStats::new(0.5);
        let rates = [0.0, 1.0, 3.0, 3.0];
        for (i, &r) in rates.iter().enumerate() {
            let x = i as f64;
            stats.push(
                x * 0.5,
                Point::new(x, 0.0),
                Point::new(x, if i == 2 { 2.0 } else { 0.0 }),
                // Commanded at a constant rate of 1 rad/s: no commanded acceleration.
                [x * 0.5, -x * 0.5],
                [x * 0.1, -x * 0.1],
                [r, -r],
                [10.0 * x, -5.0],
            );
        }
        let (rms, max) = stats.tracking_error_mm();
        assert!((rms - 1.0).abs() < 1e-12 && (max - 2.0).abs() < 1e-12);
        // The same figures as the analysis crate's, which takes whole series.
        let commanded: Vec<Point> = (0..4).map(|i| Point::new(f64::from(i), 0.0)).collect();
        let mut measured = commanded.clone();
        measured[2].y_mm = 2.0;
        let reference =
            nurse_controller::analysis::TrackingError::new(&commanded, &measured).unwrap();
        assert!((rms - reference.rms_mm).abs() < 1e-12 && max == reference.max_mm);
        let j0 = stats.joint(0);
        assert!((j0.max_deg - 0.3f64.to_degrees()).abs() < 1e-12);
        assert!((j0.max_abs_vel_deg_s - 3f64.to_degrees()).abs() < 1e-12);
        // (3 - 0) / (2 x 0.5) = 3 rad/s^2 at the second cycle.
        assert!((j0.max_abs_acc_deg_s2 - 3f64.to_degrees()).abs() < 1e-12);
        assert_eq!(j0.peak_torque_nmm, 30.0);
        // The only cycle with commanded rates either side is the fourth: measured
        // (3 - 1) / (2 x 0.5) = 2 rad/s^2 there, against none commanded.
        assert!((j0.rms_acc_error_deg_s2 - 2f64.to_degrees()).abs() < 1e-12);
        assert!((stats.joint(1).min_deg + 0.3f64.to_degrees()).abs() < 1e-12);
    }

    #[test]
    fn each_repetition_has_its_own_figures() {
        let mut reps = super::RepetitionStats::new(0.5);
        let at = |x: f64| Point::new(x, 400.0);
        reps.push(1, 0.0, at(0.0), at(1.0));
        reps.push(1, 0.5, at(0.0), at(1.0));
        reps.push(2, 1.0, at(0.0), at(3.0));
        reps.push(2, 1.5, at(0.0), at(4.0));
        let figures = reps.figures();
        assert_eq!(figures.len(), 2);
        assert_eq!(figures[0].repetition, 1);
        assert!((figures[0].duration_s - 1.0).abs() < 1e-12);
        assert!((figures[0].rms_error_mm - 1.0).abs() < 1e-12);
        assert!((figures[1].rms_error_mm - 12.5f64.sqrt()).abs() < 1e-12);
        assert!((figures[1].max_error_mm - 4.0).abs() < 1e-12);
    }
}
