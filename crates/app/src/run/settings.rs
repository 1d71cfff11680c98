//! How the run loop drives the boards: cycle rate, gains, limits and the drive model that
//! turns current readings into torques.

use std::time::Duration;

use nurse_controller::safety::SafetyLimits;
use nurse_kinematics::{Encoder, Geometry, JointAngles};
use nurse_picservo::codec::{PathRate, SetGain};

/// How continuous motions (exercises, the approach to their start, `goto`'s line, learning
/// replays) reach the boards. Joint moves and holds are streamed in either setting.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Motion {
    /// One coordinated trapezoidal goal per board every cycle (`Device::command`), started by
    /// a group Start Motion. Kept for comparison and for hosts that cannot keep a path buffer
    /// fed on time.
    Stream,
    /// Path control mode: joint-space points loaded ahead into each board's path buffer and
    /// started together; each board interpolates them at the servo rate (`Player` keeps the
    /// buffers topped up from the points-left count of the replies).
    Path,
}

impl Motion {
    /// The word of the configuration file.
    #[must_use]
    pub const fn word(self) -> &'static str {
        match self {
            Motion::Stream => "stream",
            Motion::Path => "path",
        }
    }
}

/// The motors' nominal (continuous) current, A: maxon 438494's 1.5 A, at which it gives its
/// nominal 1657 N mm at the gear output.
pub const NOMINAL_CURRENT_A: f64 = 1.5;

/// Everything the loop needs besides the geometry.
#[derive(Debug, Clone, PartialEq)]
pub struct RunSettings {
    /// Control cycle: one coordinated set-point to both boards per cycle (stream mode), or one
    /// status poll and buffer top-up (path mode).
    pub cycle: Duration,
    /// Board gains (the same for both axes).
    pub gains: SetGain,
    /// Limits the safety supervisor enforces.
    pub limits: SafetyLimits,
    /// The pose in which the boards' counters read zero: the linkage must be in it when the
    /// boards are powered up (on the simulator it starts there).
    pub home: JointAngles,
    /// Counts per output revolution of each motor's encoder.
    pub counts_per_rev: u32,
    /// Motor current per CUR_SENSE count, A.
    pub amps_per_adc_count: f64,
    /// Output torque per ampere of motor current (torque constant x ratio x efficiency), N mm/A.
    pub torque_nmm_per_a: f64,
    /// Speed of the approach to an exercise's start, mm/s.
    pub approach_speed_mm_s: f64,
    /// Longest wait for both axes to come to rest in a smooth stop before the motors are cut.
    pub stop_timeout: Duration,
    /// How continuous motions are played.
    pub motion: Motion,
    /// Spacing of the path points in path mode (60 Hz, or 120 Hz with the fast-path option).
    pub path_rate: PathRate,
    /// How far ahead of now the path buffers are kept filled in path mode: what a host that
    /// falls silent leaves the arm to play before it stops, and the room a late cycle, a
    /// retried exchange or a slow adapter has before the buffer runs dry.
    pub path_horizon: Duration,
    /// The largest force the robot may put on the patient at F in assist as needed, N
    /// (`[limits] assist_force_n`, `docs/assist.md`): by default what the drives give there
    /// continuously in every direction ([`RunSettings::continuous_force_n`]).
    pub assist_force_n: f64,
}

impl RunSettings {
    /// The prototype at the device: 50 Hz cycles and the project's gains ([`SetGain::NURSE`]).
    #[must_use]
    pub fn prototype() -> Self {
        let mut settings = Self {
            cycle: Duration::from_millis(20),
            gains: SetGain::NURSE,
            limits: SafetyLimits::PROTOTYPE,
            home: JointAngles::from_degrees(135.0, 45.0),
            counts_per_rev: Encoder::PROTOTYPE.counts_per_rev(),
            // The PIC-SERVO SC 3PH board reports about 39 A/D counts per ampere.
            amps_per_adc_count: 1.0 / 39.0,
            // Maxon 438494 (RE 25 class motor, 71:1 planetary gearhead): about 1657 N mm of
            // nominal output torque at about 1.5 A nominal current.
            torque_nmm_per_a: 1657.0 / NOMINAL_CURRENT_A,
            approach_speed_mm_s: 60.0,
            stop_timeout: Duration::from_millis(1500),
            motion: Motion::Path,
            path_rate: PathRate::Hz60,
            // BENCHMARKS.md ("Path mode: the horizon") measured the trade.
            path_horizon: Duration::from_millis(200),
            assist_force_n: 0.0,
        };
        settings.assist_force_n = settings.continuous_force_n(&Geometry::prototype());
        settings
    }

    /// What the drives give at F continuously in every direction, N: the nominal current's
    /// torque on each motor through the Jacobian (`Jacobian::force_capacity`; 2.30 N on the
    /// prototype). Each column of the Jacobian is k H long wherever the arm is, so this is the
    /// same over the whole workspace; it is evaluated at home.
    #[must_use]
    pub fn continuous_force_n(&self, geometry: &Geometry) -> f64 {
        self.force_in_every_direction_n(geometry, NOMINAL_CURRENT_A)
    }

    /// The largest `assist_force_n` the device allows, N: what the drives give at F in every
    /// direction at the preflight's share of the supervisor's current limit
    /// ([`crate::preflight::CURRENT_MARGIN`] of `max_current_a`; 3.68 N on the prototype).
    #[must_use]
    pub fn largest_assist_force_n(&self, geometry: &Geometry) -> f64 {
        self.force_in_every_direction_n(
            geometry,
            crate::preflight::CURRENT_MARGIN * self.limits.max_current_a,
        )
    }

    fn force_in_every_direction_n(&self, geometry: &Geometry, current_a: f64) -> f64 {
        let torque_nmm = current_a * self.torque_nmm_per_a;
        geometry
            .jacobian(self.home)
            .force_capacity([torque_nmm; 2])
            .every_direction_n
    }

    /// The encoders of both motors, count zero at [`RunSettings::home`].
    #[must_use]
    pub fn encoders(&self) -> [Encoder; 2] {
        let make = |zero| Encoder::new(self.counts_per_rev, zero).expect("validated settings");
        [make(self.home.theta1_rad), make(self.home.theta2_rad)]
    }
}
