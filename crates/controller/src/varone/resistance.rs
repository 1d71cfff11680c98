//! The resistance each passive joint puts up, as a function of its electromagnet command and
//! its rate: the "variable stiffness" of the VARONE paper.
//!
//! The paper (section 2.3, figures 6-8) names the principles and gives no law or number:
//! deviation and flexion/extension are resisted by **friction** (an electromagnet pulls a
//! rubber pad onto the ring), pronosupination by a **magnetic** principle. This module fixes a
//! law for each and says which numbers are this project's estimates.
//!
//! - Both brakes pull with the attraction of an electromagnet across a fixed gap, which grows
//!   with the square of the coil current: the brake part of the torque scales with `u^2`, u the
//!   duty of [`ElectromagnetCommand`]. (The level scale turns that back into even steps.)
//! - [`FrictionBrake`]: Coulomb friction `-(T_bearing + T_brake u^2) tanh(w / w_s)`. The tanh
//!   is the smooth zero crossing: the torque is 0 at rest and odd in the rate, so it always
//!   opposes the motion and never pushes, and the integrator sees a finite slope at w = 0
//!   instead of a jump. Below w_s (about a degree per second) the joint is in its "sticking"
//!   band; a real stick phase (holding up to the static limit) is not modelled, since the
//!   patient drives the joint and the torque that matters is the one felt while moving.
//! - [`EddyBrake`]: the field of the pronosupination electromagnet crosses the conducting
//!   ring, so the ring's motion induces eddy currents whose drag is proportional to the rate
//!   (well below the brake's critical speed, which for a ring of this size is hundreds of rad/s,
//!   far above a wrist's 2 rad/s): `-(c_brake u^2) w`, plus the ring's bearing friction as in
//!   the friction law. A position spring (a reluctance detent pulling the ring back to a rest
//!   angle) was the other candidate; it stores energy and returns the forearm, which a passive
//!   assessment device whose resistance the paper calls dissipative does not do, so it was
//!   not taken.
//!
//! The prototype numbers ([`WristResistance::PROTOTYPE`]) are estimates. The paper's one
//! measurement is a torque of about +/-80 N mm on the flexion joint along p = 30 cos(2 f) at
//! an unstated setting; the full-current torques are put at about twice that, so that the
//! paper's figure sits mid-scale.

use super::command::ElectromagnetCommand;

/// Coulomb-like friction of a pad pressed by an electromagnet, smoothed through zero.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FrictionBrake {
    /// Friction of the bearings alone (coil off), N mm.
    pub bearing_nmm: f64,
    /// Extra friction at full coil current, N mm.
    pub brake_nmm: f64,
    /// Rate at which the friction reaches 76 % (tanh 1) of its full value, rad/s.
    pub smoothing_rad_s: f64,
}

impl FrictionBrake {
    /// The full friction torque magnitude at `command`, N mm.
    #[must_use]
    pub fn level_nmm(&self, command: ElectromagnetCommand) -> f64 {
        let u = command.duty();
        self.bearing_nmm + self.brake_nmm * u * u
    }

    /// The joint torque at `rate_rad_s`, N mm (opposite in sign to the rate, 0 at rest).
    #[must_use]
    pub fn torque_nmm(&self, command: ElectromagnetCommand, rate_rad_s: f64) -> f64 {
        -self.level_nmm(command) * libm::tanh(rate_rad_s / self.smoothing_rad_s)
    }

    /// `-d torque / d rate` at `rate_rad_s`, N mm s/rad (never negative).
    #[must_use]
    pub fn damping_nmm_s_rad(&self, command: ElectromagnetCommand, rate_rad_s: f64) -> f64 {
        let c = libm::cosh(rate_rad_s / self.smoothing_rad_s);
        if c.is_finite() {
            self.level_nmm(command) / (self.smoothing_rad_s * c * c)
        } else {
            0.0
        }
    }
}

/// Eddy-current drag of a conducting ring in an electromagnet's field, plus bearing friction.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EddyBrake {
    /// Drag coefficient at full coil current, N mm s/rad.
    pub drag_nmm_s_rad: f64,
    /// The ring's bearing friction, coil off or on.
    pub bearing: FrictionBrake,
}

impl EddyBrake {
    /// The drag coefficient at `command`, N mm s/rad.
    #[must_use]
    pub fn drag_at(&self, command: ElectromagnetCommand) -> f64 {
        let u = command.duty();
        self.drag_nmm_s_rad * u * u
    }

    /// The joint torque at `rate_rad_s`, N mm.
    #[must_use]
    pub fn torque_nmm(&self, command: ElectromagnetCommand, rate_rad_s: f64) -> f64 {
        -self.drag_at(command) * rate_rad_s
            + self
                .bearing
                .torque_nmm(ElectromagnetCommand::OFF, rate_rad_s)
    }

    /// `-d torque / d rate`, N mm s/rad.
    #[must_use]
    pub fn damping_nmm_s_rad(&self, command: ElectromagnetCommand, rate_rad_s: f64) -> f64 {
        self.drag_at(command)
            + self
                .bearing
                .damping_nmm_s_rad(ElectromagnetCommand::OFF, rate_rad_s)
    }
}

/// The resistance law of one joint.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum JointResistance {
    /// Deviation and flexion/extension.
    Friction(FrictionBrake),
    /// Pronosupination.
    Eddy(EddyBrake),
}

impl JointResistance {
    /// The joint torque at `command` and `rate_rad_s`, N mm; it opposes the rate.
    #[must_use]
    pub fn torque_nmm(&self, command: ElectromagnetCommand, rate_rad_s: f64) -> f64 {
        match self {
            JointResistance::Friction(b) => b.torque_nmm(command, rate_rad_s),
            JointResistance::Eddy(b) => b.torque_nmm(command, rate_rad_s),
        }
    }

    /// `-d torque / d rate`, N mm s/rad: what an implicit integrator needs.
    #[must_use]
    pub fn damping_nmm_s_rad(&self, command: ElectromagnetCommand, rate_rad_s: f64) -> f64 {
        match self {
            JointResistance::Friction(b) => b.damping_nmm_s_rad(command, rate_rad_s),
            JointResistance::Eddy(b) => b.damping_nmm_s_rad(command, rate_rad_s),
        }
    }
}

/// The three joints' laws, in the chain's order (pronosupination, deviation, flexion).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WristResistance {
    /// One law per joint.
    pub joints: [JointResistance; 3],
}

/// Bearing friction of every joint, coil off: a few N mm for small roller bearings loaded by a
/// hand (estimate).
const BEARING: FrictionBrake = FrictionBrake {
    bearing_nmm: 3.0,
    brake_nmm: 0.0,
    smoothing_rad_s: 0.02,
};

impl WristResistance {
    /// This project's estimate of the prototype:
    ///
    /// - pronosupination: eddy drag up to 100 N mm s/rad, about 100 N mm at the prescribed
    ///   motion's peak rate (30 deg at 2 rad/s, 1.05 rad/s);
    /// - deviation: up to 120 N mm of friction (a smaller pad than flexion's);
    /// - flexion/extension: up to 160 N mm, twice the paper's +/-80 N mm;
    /// - 3 N mm of bearing friction on every joint, smoothed over 0.02 rad/s (1.1 deg/s).
    pub const PROTOTYPE: WristResistance = WristResistance {
        joints: [
            JointResistance::Eddy(EddyBrake {
                drag_nmm_s_rad: 100.0,
                bearing: BEARING,
            }),
            JointResistance::Friction(FrictionBrake {
                brake_nmm: 120.0,
                ..BEARING
            }),
            JointResistance::Friction(FrictionBrake {
                brake_nmm: 160.0,
                ..BEARING
            }),
        ],
    };

    /// The torques of all three joints, N mm.
    #[must_use]
    pub fn torques_nmm(
        &self,
        commands: [ElectromagnetCommand; 3],
        rates_rad_s: [f64; 3],
    ) -> [f64; 3] {
        core::array::from_fn(|i| self.joints[i].torque_nmm(commands[i], rates_rad_s[i]))
    }

    /// The three joints' `-d torque / d rate`, N mm s/rad.
    #[must_use]
    pub fn damping_nmm_s_rad(
        &self,
        commands: [ElectromagnetCommand; 3],
        rates_rad_s: [f64; 3],
    ) -> [f64; 3] {
        core::array::from_fn(|i| self.joints[i].damping_nmm_s_rad(commands[i], rates_rad_s[i]))
    }

    /// Power the brakes take out of the motion, W (never negative).
    #[must_use]
    pub fn dissipation_w(&self, commands: [ElectromagnetCommand; 3], rates_rad_s: [f64; 3]) -> f64 {
        let t = self.torques_nmm(commands, rates_rad_s);
        -(0..3).map(|i| t[i] * rates_rad_s[i]).sum::<f64>() * 1e-3
    }
}

impl Default for WristResistance {
    fn default() -> Self {
        Self::PROTOTYPE
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_prototype_at_full_current_matches_the_documented_figures() {
        let r = WristResistance::PROTOTYPE;
        let full = [ElectromagnetCommand::FULL; 3];
        let t = r.torques_nmm(full, [1.05, 1.0, 1.0]);
        assert!((t[0] + 108.0).abs() < 1.0, "{t:?}");
        assert!((t[1] + 123.0).abs() < 0.01, "{t:?}");
        assert!((t[2] + 163.0).abs() < 0.01, "{t:?}");
        let off = r.torques_nmm([ElectromagnetCommand::OFF; 3], [1.0; 3]);
        assert!(off.iter().all(|v| (v + 3.0).abs() < 1e-6), "{off:?}");
    }

    #[test]
    fn damping_is_the_slope_of_the_torque() {
        let r = WristResistance::PROTOTYPE;
        let c = [ElectromagnetCommand::from_duty(0.6).unwrap(); 3];
        for w in [-0.5, -0.01, 0.0, 0.003, 0.2] {
            let h = 1e-7;
            let fd: [f64; 3] = core::array::from_fn(|i| {
                let mut up = [w; 3];
                let mut down = [w; 3];
                up[i] += h;
                down[i] -= h;
                -(r.torques_nmm(c, up)[i] - r.torques_nmm(c, down)[i]) / (2.0 * h)
            });
            let d = r.damping_nmm_s_rad(c, [w; 3]);
            for i in 0..3 {
                assert!(
                    (fd[i] - d[i]).abs() < 1e-4 * d[i].max(1.0),
                    "{w} {i}: {fd:?} {d:?}"
                );
            }
        }
        // Far out on the tanh, cosh overflows: the slope is 0, not NaN.
        let d = r.damping_nmm_s_rad(c, [1e6; 3]);
        assert!(d.iter().all(|v| v.is_finite()));
    }
}
