//! The patient's hand on the handgrip: it tries to follow the prescribed motion through a
//! spring and a damper per joint, and carries its own weight.
//!
//! A person following a target with the wrist does not let the hand hang: they hold it up
//! (the gravity torque of the wrist and device is compensated, fully by default) and correct
//! the remaining error like a spring-damper. What the spring must stretch by is then the
//! device's resistance and inertia, which is the point: a higher resistance level makes the
//! hand fall behind the prescription and push harder.

/// A spring-damper hand per joint, with a torque limit.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WristHand {
    /// Spring towards the prescribed angle, N mm/rad, per joint.
    pub stiffness_nmm_rad: [f64; 3],
    /// Damper on the rate error (prescribed rate - joint rate), N mm s/rad, per joint.
    pub damping_nmm_s_rad: [f64; 3],
    /// Largest torque the hand applies on a joint, N mm.
    pub max_torque_nmm: f64,
    /// Share of the gravity torque the hand carries (1: all, 0: lets the hand hang).
    pub gravity_compensation: f64,
}

impl WristHand {
    /// An estimate for a healthy adult following a slow target: 1.5 N m/rad on every joint
    /// (a 6 deg error against 160 N mm of friction), damping near half the critical value for
    /// the hand's inertia on flexion, a 3 N m limit (well under a wrist's maximum voluntary
    /// torque of several N m), its weight carried.
    pub const HEALTHY: WristHand = WristHand {
        stiffness_nmm_rad: [1500.0; 3],
        damping_nmm_s_rad: [60.0; 3],
        max_torque_nmm: 3000.0,
        gravity_compensation: 1.0,
    };

    /// The hand's joint torques, N mm, towards the prescribed `target` posture and rates,
    /// with the wrist at `q` moving at `qd`, given the gravity torques `gravity_nmm` it holds.
    #[must_use]
    pub fn torques_nmm(
        &self,
        target: ([f64; 3], [f64; 3]),
        q: [f64; 3],
        qd: [f64; 3],
        gravity_nmm: [f64; 3],
    ) -> [f64; 3] {
        let (qt, qdt) = target;
        core::array::from_fn(|i| {
            let raw = self.gravity_compensation * gravity_nmm[i]
                + self.stiffness_nmm_rad[i] * (qt[i] - q[i])
                + self.damping_nmm_s_rad[i] * (qdt[i] - qd[i]);
            raw.clamp(-self.max_torque_nmm, self.max_torque_nmm)
        })
    }

    /// `-d torque / d rate` per joint (the damper), N mm s/rad, for the implicit step.
    #[must_use]
    pub fn damping(&self) -> [f64; 3] {
        self.damping_nmm_s_rad
    }
}

impl Default for WristHand {
    fn default() -> Self {
        Self::HEALTHY
    }
}
