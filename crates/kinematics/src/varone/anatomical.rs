//! The wrist's posture as a person reads it: pronosupination, ulnar/radial deviation and
//! flexion/extension, each zero at the anatomical neutral posture; and the one conversion to and
//! from the chain's Denavit-Hartenberg angles ([`WristAngles`]).
//!
//! The two sets differ in deviation only. With table 2, DH theta3 = 0 puts the flexion axis
//! along the pronosupination axis: the gimbal lock, where the orientation fixes only
//! theta2 + theta4 (the paper's inverse, equation (5), divides by sin(theta3)). The neutral
//! wrist has its three axes orthogonal instead, at theta3 = 90 deg, so
//!
//! ```text
//! deviation = theta3 - 90 deg      pronosupination = theta2      flexion = theta4
//! ```
//!
//! and the lock lies at +-90 deg of deviation, far outside a wrist's range (about -30 deg ulnar
//! to +20 deg radial). Positive deviation is the sense of positive theta3 (about z2).
//!
//! The names keep the two apart: [`WristAngles`] has `theta2_rad`, `theta3_rad`, `theta4_rad`
//! and stays inside the kinematics and the simulation's integrator; [`AnatomicalAngles`] has
//! `pronosupination_rad`, `deviation_rad`, `flexion_rad` and is what every interface a person
//! reads carries (the command line, logs, plots, Python), as `*_deg` there.

use core::f64::consts::FRAC_PI_2;

use super::geometry::WristAngles;

/// DH theta3 at neutral deviation, rad: the posture with all three gimbal axes orthogonal.
pub const NEUTRAL_THETA3_RAD: f64 = FRAC_PI_2;

/// The wrist's anatomical angles, rad, each zero at the neutral posture.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct AnatomicalAngles {
    /// Forearm pronosupination (DH theta2), rad.
    pub pronosupination_rad: f64,
    /// Ulnar/radial deviation (DH theta3 - 90 deg), rad.
    pub deviation_rad: f64,
    /// Flexion/extension (DH theta4), rad.
    pub flexion_rad: f64,
}

impl AnatomicalAngles {
    /// The neutral posture: every angle zero.
    pub const NEUTRAL: AnatomicalAngles = AnatomicalAngles {
        pronosupination_rad: 0.0,
        deviation_rad: 0.0,
        flexion_rad: 0.0,
    };

    /// Angles in radians.
    #[must_use]
    pub const fn new(pronosupination_rad: f64, deviation_rad: f64, flexion_rad: f64) -> Self {
        Self {
            pronosupination_rad,
            deviation_rad,
            flexion_rad,
        }
    }

    /// Angles in degrees, as a therapist types them.
    #[must_use]
    pub fn from_degrees(pronosupination_deg: f64, deviation_deg: f64, flexion_deg: f64) -> Self {
        Self::new(
            pronosupination_deg.to_radians(),
            deviation_deg.to_radians(),
            flexion_deg.to_radians(),
        )
    }

    /// `[pronosupination, deviation, flexion]`, rad (the chain's joint order).
    #[must_use]
    pub const fn to_array(self) -> [f64; 3] {
        [
            self.pronosupination_rad,
            self.deviation_rad,
            self.flexion_rad,
        ]
    }

    /// From `[pronosupination, deviation, flexion]`, rad.
    #[must_use]
    pub const fn from_array(q: [f64; 3]) -> Self {
        Self::new(q[0], q[1], q[2])
    }

    /// `[pronosupination, deviation, flexion]`, deg.
    #[must_use]
    pub fn to_degrees(self) -> [f64; 3] {
        self.to_array().map(f64::to_degrees)
    }

    /// The chain's DH angles of this posture.
    #[must_use]
    pub fn to_dh(self) -> WristAngles {
        WristAngles::new(
            self.pronosupination_rad,
            self.deviation_rad + NEUTRAL_THETA3_RAD,
            self.flexion_rad,
        )
    }

    /// The anatomical angles of the chain's DH angles.
    #[must_use]
    pub fn from_dh(q: WristAngles) -> Self {
        Self::new(
            q.theta2_rad,
            q.theta3_rad - NEUTRAL_THETA3_RAD,
            q.theta4_rad,
        )
    }

    /// Whether every angle is a finite number.
    #[must_use]
    pub fn is_finite(&self) -> bool {
        self.to_array().iter().all(|v| v.is_finite())
    }
}

impl WristAngles {
    /// These DH angles read anatomically ([`AnatomicalAngles::from_dh`]).
    #[must_use]
    pub fn anatomical(self) -> AnatomicalAngles {
        AnatomicalAngles::from_dh(self)
    }
}

impl From<AnatomicalAngles> for WristAngles {
    fn from(a: AnatomicalAngles) -> Self {
        a.to_dh()
    }
}

impl From<WristAngles> for AnatomicalAngles {
    fn from(q: WristAngles) -> Self {
        Self::from_dh(q)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn only_deviation_is_offset_and_the_conversion_round_trips() {
        let a = AnatomicalAngles::from_degrees(20.0, -15.0, 36.8);
        let q = a.to_dh();
        assert!((q.theta2_rad.to_degrees() - 20.0).abs() < 1e-12);
        assert!((q.theta3_rad.to_degrees() - 75.0).abs() < 1e-12);
        assert!((q.theta4_rad.to_degrees() - 36.8).abs() < 1e-12);
        let back = AnatomicalAngles::from(q);
        for (x, y) in back.to_array().iter().zip(a.to_array()) {
            assert!((x - y).abs() < 1e-15);
        }
        assert_eq!(
            WristAngles::from(AnatomicalAngles::NEUTRAL).theta3_rad,
            FRAC_PI_2
        );
    }
}
