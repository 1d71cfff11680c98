//! The quadrature encoder on the motor shaft.

use core::f64::consts::TAU;

/// A quadrature encoder: four counts per line per motor turn.
///
/// The prototype's is a 1000-line encoder (design paper): 4000 counts per motor turn,
/// 284,000 per output turn through 71:1.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct EncoderParams {
    /// Lines (pulses) per motor turn.
    pub lines: u32,
}

impl EncoderParams {
    /// The prototype's 1000-line encoder.
    pub const PROTOTYPE: EncoderParams = EncoderParams { lines: 1000 };

    /// Quadrature counts per motor turn (4 x lines).
    #[must_use]
    pub const fn counts_per_motor_rev(&self) -> u32 {
        4 * self.lines
    }

    /// The count for a motor shaft turned `motor_rad` from the count-0 position.
    ///
    /// A quadrature counter steps at each edge, so the count is the number of whole count
    /// intervals passed: rounded towards minus infinity (floor). The result saturates at the
    /// i32 range, which the 32-bit PIC-SERVO position register would wrap instead; at 284,000
    /// counts per output turn that is 7,561 output turns away.
    #[must_use]
    pub fn counts(&self, motor_rad: f64) -> i32 {
        let counts = (motor_rad * f64::from(self.counts_per_motor_rev()) / TAU).floor();
        counts.clamp(f64::from(i32::MIN), f64::from(i32::MAX)) as i32
    }

    /// The level of the index channel with the motor shaft turned `motor_rad` from the
    /// shaft's zero: one pulse per motor turn, high for one count interval, the one that
    /// begins `phase_counts` counts after the zero (`phase_counts` below
    /// [`EncoderParams::counts_per_motor_rev`]).
    ///
    /// Choice: the pulse is one count wide and aligned to a count edge, as on encoders whose
    /// index is gated with both channels (a quarter of a line). The PIC-SERVO samples ENC_INDEX
    /// once per servo cycle, so a capture on it is exact at less than one count per cycle
    /// (datasheet, Homing), and the count captured is the pulse's own whichever way the shaft
    /// turns through it.
    #[must_use]
    pub fn index_level(&self, motor_rad: f64, phase_counts: u32) -> bool {
        let per_rev = f64::from(self.counts_per_motor_rev());
        let counts = (motor_rad * per_rev / TAU).floor();
        (counts - f64::from(phase_counts)).rem_euclid(per_rev) == 0.0
    }

    /// The phase of the index of each of `N` encoders, counts after the shaft's zero, drawn
    /// from `seed`: where the index lies on a motor turn is a property of how each encoder was
    /// mounted, fixed for one robot and unknown until measured.
    #[must_use]
    pub fn index_phases<const N: usize>(&self, seed: u64) -> [u32; N] {
        use rand_core::{Rng as _, SeedableRng as _};
        let mut rng = rand_xoshiro::SplitMix64::seed_from_u64(seed);
        let per_rev = u64::from(self.counts_per_motor_rev().max(1));
        core::array::from_fn(|_| {
            u32::try_from(rng.next_u64() % per_rev).expect("below the counts per turn")
        })
    }
}

impl Default for EncoderParams {
    fn default() -> Self {
        Self::PROTOTYPE
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn counts_floor_at_each_edge() {
        let e = EncoderParams::PROTOTYPE;
        let step = TAU / 4000.0;
        assert_eq!(e.counts(0.0), 0);
        assert_eq!(e.counts(0.999 * step), 0);
        assert_eq!(e.counts(1.001 * step), 1);
        assert_eq!(e.counts(-0.001 * step), -1);
        assert_eq!(e.counts(TAU * 71.0), 284_000);
        assert_eq!(e.counts(1e12), i32::MAX);
    }

    #[test]
    fn the_index_is_one_count_wide_once_per_turn() {
        let e = EncoderParams::PROTOTYPE;
        let step = TAU / 4000.0;
        let phase = 1234;
        let at = |counts: f64| e.index_level(counts * step, phase);
        assert!(!at(1233.99));
        assert!(at(1234.01));
        assert!(at(1234.99));
        assert!(!at(1235.01));
        // One motor turn later, and earlier.
        assert!(at(5234.5));
        assert!(at(-2765.5));
        assert!(!at(-2766.5));
        assert!(!at(-2764.5));
        let high = (0..40_000).filter(|&c| at(f64::from(c) + 0.5)).count();
        assert_eq!(high, 10, "one count in 4000");
    }

    #[test]
    fn index_phases_are_fixed_by_the_seed() {
        let e = EncoderParams::PROTOTYPE;
        let a: [u32; 2] = e.index_phases(7);
        assert_eq!(a, e.index_phases::<2>(7));
        assert_ne!(a, e.index_phases::<2>(8));
        assert!(a.iter().all(|&p| p < 4000));
    }
}
