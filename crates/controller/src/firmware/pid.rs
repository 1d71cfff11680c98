//! The PID filter of datasheet §4.3: error in counts in, PWM magnitude and direction out.
//!
//! The position-error trip lives here too, because it is decided on the same error the filter
//! sees; the servo composition turns a trip into "servo off, `POS_ERR` latched".

use core::fmt;

/// Set Gain parameters (datasheet §5.2, Set Gain), as the chip stores them.
///
/// This is also the wire codec's `Gains`: every field is a raw Set Gain word of its wire width,
/// so any value a host can send is representable and the emulator hands a decoded Set Gain to
/// [`Servo::set_gains`](super::Servo::set_gains) unchanged.
///
/// The step-rate multiplier SM is not here: it belongs to Step & Direction input, not to the
/// filter.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct Gains {
    /// Position gain Kp.
    pub kp: u16,
    /// Derivative gain Kd.
    pub kd: u16,
    /// Integral gain Ki.
    pub ki: u16,
    /// Integration limit IL: the bound on the integral term's `Σe / 256` (see [`Pid::step`]).
    pub integration_limit: u16,
    /// Output limit OL, the largest PWM magnitude the filter may ask for.
    pub output_limit: u8,
    /// Current limit CL; odd: overcurrent when CUR_SENSE > CL, even: when CUR_SENSE < CL.
    pub current_limit: u8,
    /// Position-error limit EL in counts: the servo trips when |e| > EL.
    pub position_error_limit_counts: u16,
    /// Servo rate divisor SR: how many ticks back the derivative term looks.
    pub derivative_lookback_ticks: u8,
    /// Deadband compensation DB, added to the PWM magnitude.
    pub deadband: u8,
}

impl Gains {
    /// The largest value the datasheet allows for Kp, Kd, Ki, IL and EL (the chip takes any
    /// 16-bit word; this is the range the host should stay within).
    pub const MAX_GAIN: u16 = 32_767;

    /// NURSE's gains, the same for both boards: tuned on the simulated device along the figure
    /// eight (Kp 250, Kd 400, Ki 20 gave 0.34 mm RMS and 1.0 mm peak tracking error at F with
    /// the current below 1.6 A; a larger Kd tracked slightly better but made the current ring
    /// towards the 3 A trip). The current limit is off (0); the position-error limit, 4000
    /// counts (5 degrees at the joint with the prototype's encoders), backs up the supervisor.
    pub const NURSE: Self = Self {
        kp: 250,
        kd: 400,
        ki: 20,
        integration_limit: 200,
        output_limit: 255,
        current_limit: 0,
        position_error_limit_counts: 4000,
        derivative_lookback_ticks: 1,
        deadband: 0,
    };

    /// NURSE's gains while the patient leads (assist levels below 100): a soft servo, Kp 16
    /// (about 0.3 N/mm at F at the home pose, against 4.7 N/mm with [`Gains::NURSE`]), Kd 200,
    /// no integral term, the output limited to 64 (3 A into a stalled motor, the supervisor's
    /// current limit).
    ///
    /// Why soft: the boards' servo is then a spring between the streamed set-point and the
    /// linkage, so the motor current follows the interaction force rather than the stiff
    /// servo's corrections of every count (one current sample per cycle caught those as
    /// +-2 N of noise, and the assist law's admittance loop rang on them); the estimate along
    /// the figure eight improves from 0.71 to 0.24 N RMS (`docs/assist.md`). Why no integral:
    /// the host then knows which way the current flows from the position error alone (the
    /// current sense reports only its magnitude), and an integral wound up while a patient
    /// holds the arm cannot kick it when they let go.
    pub const ASSIST: Self = Self {
        kp: 16,
        kd: 200,
        ki: 0,
        integration_limit: 0,
        output_limit: 64,
        ..Self::NURSE
    };

    /// The datasheet's example gains (Kp 100, Kd 1000, Ki 50, IL 200, OL 255, EL 4000), with
    /// the current limit off: they hold the emulator's ideal plant stiffly, and the tests and
    /// benchmarks of the firmware and the driver start from them.
    pub const EXAMPLE: Self = Self {
        kp: 100,
        kd: 1000,
        ki: 50,
        integration_limit: 200,
        output_limit: 255,
        current_limit: 0,
        position_error_limit_counts: 4000,
        derivative_lookback_ticks: 1,
        deadband: 0,
    };

    /// The power-up values: every gain and limit 0, SR = 1 (datasheet "Powerup and Reset").
    pub const RESET: Self = Self {
        kp: 0,
        kd: 0,
        ki: 0,
        integration_limit: 0,
        output_limit: 0,
        current_limit: 0,
        position_error_limit_counts: 0,
        derivative_lookback_ticks: 1,
        deadband: 0,
    };
}

impl Default for Gains {
    fn default() -> Self {
        Self::RESET
    }
}

/// What the output stage is asked to drive: an 8-bit PWM magnitude and the DIR bit.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub struct Drive {
    /// PWM magnitude, 0 (0 %) ..= 255 (100 %).
    pub pwm: u8,
    /// The DIR output: `false` forward (positive output), `true` reverse.
    pub reverse: bool,
}

impl Drive {
    /// No output, forward.
    pub const OFF: Self = Self {
        pwm: 0,
        reverse: false,
    };
}

/// The result of one filter step.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct PidOutput {
    /// The raw filter sum `Kp·e + Kd·Δe + Ki·(Σe/256)`, 256 per PWM unit.
    pub filter_output: i64,
    /// The PWM magnitude (after deadband and output limit) and direction.
    pub drive: Drive,
}

/// |e| exceeded EL: the servo must be disabled and `POS_ERR` latched.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct PositionErrorTrip {
    /// The error (command − actual) that tripped, in counts.
    pub error_counts: i32,
    /// The limit EL in force, in counts.
    pub limit_counts: u16,
}

impl fmt::Display for PositionErrorTrip {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "position error {} counts exceeds the limit of {} counts; servo disabled",
            self.error_counts, self.limit_counts
        )
    }
}

/// Length of the past-error ring. SR is a `u8`, so 256 slots cover every look-back and let an
/// `u8` index wrap for free.
const HISTORY_LEN: usize = 256;

/// The filter state: the integral running sum and the past errors for the derivative term.
#[derive(Clone, Debug)]
pub struct Pid {
    /// Running sum of errors, in counts·ticks, kept within ±IL·256.
    error_sum: i64,
    /// Past errors; `history[next_slot - k]` is the error of k ticks ago.
    history_counts: [i32; HISTORY_LEN],
    next_slot: u8,
}

impl Default for Pid {
    fn default() -> Self {
        Self::new()
    }
}

impl Pid {
    /// A filter with an empty integral and a zero error history.
    pub const fn new() -> Self {
        Self {
            error_sum: 0,
            history_counts: [0; HISTORY_LEN],
            next_slot: 0,
        }
    }

    /// Restarts the filter as if the error had been `error_counts` forever: empty integral,
    /// history filled with this error so the first derivative term is zero.
    ///
    /// Choice (not in the datasheet): the servo composition calls this whenever the servo is
    /// switched on, so no stale integral or derivative from before the servo was off kicks the
    /// motor.
    pub fn reset(&mut self, error_counts: i32) {
        self.error_sum = 0;
        self.history_counts = [error_counts; HISTORY_LEN];
    }

    /// The integral term's input `Σe / 256` (truncated toward zero), in counts.
    pub const fn integral_error_counts(&self) -> i64 {
        self.error_sum / 256
    }

    /// One servo tick of the filter for the error `error_counts` (command − actual).
    ///
    /// Returns a trip, leaving the state untouched, when |e| > EL.
    ///
    /// Choices where the datasheet is ambiguous:
    /// - **Derivative sign.** The datasheet prints `− Kd·(e − e_prev)`, yet calls the term
    ///   stabilising damping that makes the shaft feel more sluggish as Kd rises; only
    ///   `+ Kd·(e − e_prev)` does that (with e = command − actual, a positive Kd·Δe opposes the
    ///   motion that makes e fall). We use `+`.
    /// - **Derivative look-back.** `e_prev` is the error SR ticks ago; SR = 0 (out of the
    ///   datasheet's 1 ..= 255 range) is treated as 1.
    /// - **Integration limit.** The running sum Σe is clamped to ±IL·256, so that the integral
    ///   error Σe/256 never exceeds IL. The datasheet example (Ki = 50, IL = 200) only gives a
    ///   useful integral term under this reading; IL = 0 empties the sum, as documented.
    /// - **Deadband.** DB is added only when the filter output is non-zero: a zero output gives
    ///   PWM 0 so a settled motor is not driven, and DIR stays defined.
    /// - **Direction at zero.** DIR = 0 (forward) when the output is exactly zero.
    pub fn step(
        &mut self,
        gains: &Gains,
        error_counts: i32,
    ) -> Result<PidOutput, PositionErrorTrip> {
        if error_counts.unsigned_abs() > u32::from(gains.position_error_limit_counts) {
            return Err(PositionErrorTrip {
                error_counts,
                limit_counts: gains.position_error_limit_counts,
            });
        }
        let error = i64::from(error_counts);

        let sum_limit = i64::from(gains.integration_limit) * 256;
        self.error_sum = (self.error_sum + error).clamp(-sum_limit, sum_limit);

        let lookback = gains.derivative_lookback_ticks.max(1);
        let past_error = self.history_counts[usize::from(self.next_slot.wrapping_sub(lookback))];
        self.history_counts[usize::from(self.next_slot)] = error_counts;
        self.next_slot = self.next_slot.wrapping_add(1);

        let filter_output = i64::from(gains.kp) * error
            + i64::from(gains.kd) * (error - i64::from(past_error))
            + i64::from(gains.ki) * self.integral_error_counts();
        Ok(PidOutput {
            filter_output,
            drive: drive_from_output(filter_output, gains),
        })
    }
}

/// `PWM = min(|output/256| + DB, OL)`, `DIR = output < 0` (datasheet §4.3); deadband only for
/// a non-zero output (see [`Pid::step`]). The current-limit adjustment comes later.
fn drive_from_output(filter_output: i64, gains: &Gains) -> Drive {
    if filter_output == 0 {
        return Drive::OFF;
    }
    let scaled = (filter_output / 256).unsigned_abs();
    let with_deadband = scaled.saturating_add(u64::from(gains.deadband));
    let pwm = with_deadband.min(u64::from(gains.output_limit)) as u8;
    Drive {
        pwm,
        reverse: filter_output < 0,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn gains() -> Gains {
        Gains::EXAMPLE
    }

    #[test]
    fn proportional_only_sign_and_magnitude() {
        let g = Gains {
            kd: 0,
            ki: 0,
            ..gains()
        };
        let mut pid = Pid::new();
        // 100 · 512 = 51200 → 51200 / 256 = 200.
        let out = pid.step(&g, 512).unwrap();
        assert_eq!(out.filter_output, 51_200);
        assert_eq!(
            out.drive,
            Drive {
                pwm: 200,
                reverse: false
            }
        );
        let out = pid.step(&g, -512).unwrap();
        assert_eq!(
            out.drive,
            Drive {
                pwm: 200,
                reverse: true
            }
        );
    }

    #[test]
    fn full_pid_hand_computed() {
        let g = gains();
        let mut pid = Pid::new();
        // Tick 1: e = 10, Δe = 10 − 0, Σe = 10 → Σe/256 = 0.
        // 100·10 + 1000·10 + 50·0 = 11000 → PWM 42 (11000/256 = 42.97, truncated).
        let out = pid.step(&g, 10).unwrap();
        assert_eq!(out.filter_output, 11_000);
        assert_eq!(out.drive.pwm, 42);
        // Tick 2: e = 4, Δe = −6, Σe = 14 → 400 − 6000 = −5600 → PWM 21 reverse.
        let out = pid.step(&g, 4).unwrap();
        assert_eq!(out.filter_output, -5_600);
        assert_eq!(
            out.drive,
            Drive {
                pwm: 21,
                reverse: true
            }
        );
    }

    #[test]
    fn derivative_is_damping_with_plus_sign() {
        // Error growing (motor lagging a moving command) must push harder in the same direction.
        let g = Gains {
            kp: 0,
            ki: 0,
            ..gains()
        };
        let mut pid = Pid::new();
        pid.reset(100);
        let out = pid.step(&g, 101).unwrap();
        assert_eq!(out.filter_output, 1000);
        assert!(!out.drive.reverse);
    }

    #[test]
    fn derivative_looks_back_sr_ticks() {
        let g = Gains {
            kp: 0,
            ki: 0,
            kd: 256,
            derivative_lookback_ticks: 3,
            ..gains()
        };
        let mut pid = Pid::new();
        let errors = [1, 2, 4, 8, 16];
        let mut pwms = [0u8; 5];
        for (pwm, e) in pwms.iter_mut().zip(errors) {
            *pwm = pid.step(&g, e).unwrap().drive.pwm;
        }
        // e − e[n−3] with zeros before the start: 1, 2, 4, 8−1, 16−2.
        assert_eq!(pwms, [1, 2, 4, 7, 14]);
    }

    #[test]
    fn integral_sum_is_bounded_by_il_times_256() {
        let g = Gains {
            kp: 0,
            kd: 0,
            ki: 1,
            integration_limit: 2,
            ..gains()
        };
        let mut pid = Pid::new();
        for _ in 0..100 {
            pid.step(&g, 100).unwrap();
        }
        // Σe would be 10000; it is held at IL·256 = 512, so Σe/256 = IL = 2.
        assert_eq!(pid.integral_error_counts(), 2);
        let out = pid.step(&g, 100).unwrap();
        assert_eq!(out.filter_output, 2);
        // IL = 0 empties the integral.
        let zero_il = Gains {
            integration_limit: 0,
            ..g
        };
        pid.step(&zero_il, 100).unwrap();
        assert_eq!(pid.integral_error_counts(), 0);
    }

    #[test]
    fn output_limit_and_deadband() {
        let g = Gains {
            kp: 256,
            kd: 0,
            ki: 0,
            output_limit: 50,
            deadband: 10,
            ..gains()
        };
        let mut pid = Pid::new();
        assert_eq!(pid.step(&g, 5).unwrap().drive.pwm, 15);
        assert_eq!(pid.step(&g, 45).unwrap().drive.pwm, 50);
        assert_eq!(pid.step(&g, 1000).unwrap().drive.pwm, 50);
        // Zero output: no deadband, forward.
        assert_eq!(pid.step(&g, 0).unwrap().drive, Drive::OFF);
    }

    #[test]
    fn error_beyond_limit_trips() {
        let g = gains();
        let mut pid = Pid::new();
        assert!(pid.step(&g, 4000).is_ok());
        assert!(pid.step(&g, -4000).is_ok());
        let trip = pid.step(&g, -4001).unwrap_err();
        assert_eq!(
            trip,
            PositionErrorTrip {
                error_counts: -4001,
                limit_counts: 4000
            }
        );
        assert_eq!(
            trip.to_string(),
            "position error -4001 counts exceeds the limit of 4000 counts; servo disabled"
        );
    }
}
