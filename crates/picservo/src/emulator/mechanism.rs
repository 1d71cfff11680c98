//! What the boards drive: the motors and the load of every axis, run together.
//!
//! On NURSE both motors drive one closed linkage, so one axis cannot be run without the
//! other: a [`Mechanism`] owns all axes and takes every board's output in one
//! [`Mechanism::run_to`]. The simulator's physics implements it; [`IdealPlant`](super::IdealPlant)
//! is a frictionless stand-in for tests.

use std::time::Duration;

/// What one board's output stage applies to its motor during a plant step.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub struct AxisDrive {
    /// PWM magnitude, 0 (0 %) ..= 255 (100 %).
    pub pwm: u8,
    /// The DIR output: `false` drives toward increasing encoder counts.
    pub reverse: bool,
    /// The amplifier ENABLE output. With it low the bridge is off and the PWM has no effect.
    pub amplifier_enabled: bool,
}

impl AxisDrive {
    /// The applied duty cycle as a signed fraction, −1 ..= 1; 0 when the amplifier is off.
    pub fn duty(self) -> f64 {
        if !self.amplifier_enabled {
            return 0.0;
        }
        let magnitude = f64::from(self.pwm) / f64::from(u8::MAX);
        if self.reverse { -magnitude } else { magnitude }
    }
}

/// The digital inputs of one board that come from the mechanism.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub struct AxisInputs {
    /// The LIMIT1 input level (`true` = active).
    pub limit1: bool,
    /// The LIMIT2 input level.
    pub limit2: bool,
    /// The encoder index level.
    pub index: bool,
}

/// What a board reads at the start of a servo tick.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct BoardInputs {
    /// The encoder counter (hardware quadrature count, before Reset Position offsets).
    pub encoder_counts: i32,
    /// The CUR_SENSE A/D reading.
    pub current_sense: u8,
    /// The limit and index pins.
    pub pins: AxisInputs,
}

/// The motors and the load of every axis on the bus. Axis `i` is driven by board `i` of the
/// [`Bus`](super::Bus).
///
/// Time is the bus's: the bus calls [`Mechanism::run_to`] with its own clock at every servo
/// tick, before the boards read their inputs, and a mechanism keeps no clock of its own beyond
/// the moment its state is at.
pub trait Mechanism {
    /// How many axes the mechanism has (at least the number of boards on the bus).
    fn axis_count(&self) -> usize;

    /// Runs the mechanism from bus time `from` to bus time `to`, each axis's drive held
    /// constant: `drives[i]` is axis `i`'s, and there is one per board. A mechanism with a
    /// fixed step of its own runs the whole steps that end by `to`; the rest of the span waits
    /// for the next call, which starts where this one ended.
    fn run_to(&mut self, from: Duration, to: Duration, drives: &[AxisDrive]);

    /// What the board on `axis` reads from the mechanism at a tick: its encoder counter (in
    /// quadrature counts, wrapping at 32 bits), its CUR_SENSE reading (0 = 0 V ..= 255 = 5 V)
    /// and its limit and index inputs.
    fn inputs(&self, axis: usize) -> BoardInputs;
}
