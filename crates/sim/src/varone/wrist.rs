//! The simulated VARONE: three passive joints moved by the hand against the brakes, integrated
//! from the Lagrangian model `M(q) q'' = tau_hand + tau_resist - V(q, q') - G(q)`.
//!
//! rapier is not used here: a serial three-joint gimbal has no loop to close and the
//! kinematics crate already has its exact M, V and G (equations (10)-(22)), so a direct
//! integration is both simpler and exact to the model. The step is linearly implicit in the
//! joint rates (one 3x3 solve): the brakes' friction is smoothed through zero over about a
//! degree per second, which makes it a very stiff damper there (thousands of N mm s/rad on a
//! few N mm s^2 of inertia), and an explicit step would need microseconds to stay stable.
//! Solving `(M + dt D) dv = dt f(q, v)`, D the brakes' and the hand's `-d tau / d rate`, keeps
//! a millisecond step stable and still converges to first order; positions then advance with
//! the new rates (semi-implicit Euler). Fixed step, no wall clock: deterministic.

use nurse_controller::varone::{ElectromagnetCommand, PrescribedMotion, WristResistance};
use nurse_kinematics::varone::{Mat3, WristAngles, WristDynamics};

use super::hand::WristHand;

/// N mm per kg mm^2 / s^2 (the unit M q'' comes out in).
const KG_MM2_S2_PER_NMM: f64 = 1000.0;

/// Everything that defines a simulated wrist exercise.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WristSimConfig {
    /// Masses, inertias, geometry and gravity.
    pub dynamics: WristDynamics,
    /// The brakes' laws.
    pub resistance: WristResistance,
    /// Coil commands for `[pronosupination, deviation, flexion]`.
    pub commands: [ElectromagnetCommand; 3],
    /// The patient's hand.
    pub hand: WristHand,
    /// What the hand tries to follow.
    pub motion: PrescribedMotion,
    /// Integration step, s.
    pub dt_s: f64,
}

/// The wrist's state and what acted on it in the last step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WristState {
    /// Simulated time, s.
    pub t_s: f64,
    /// Joint angles, rad.
    pub q_rad: [f64; 3],
    /// Joint rates, rad/s.
    pub qd_rad_s: [f64; 3],
    /// The brakes' torques at the start of the last step, N mm.
    pub resistance_nmm: [f64; 3],
    /// The hand's torques at the start of the last step, N mm.
    pub hand_nmm: [f64; 3],
}

/// A wrist being simulated.
#[derive(Debug, Clone, PartialEq)]
pub struct SimulatedWrist {
    config: WristSimConfig,
    state: WristState,
}

impl SimulatedWrist {
    /// The wrist at rest on the prescribed posture at t = 0 (the hand starts where it wants
    /// to be).
    #[must_use]
    pub fn new(config: WristSimConfig) -> Self {
        let (q, _, _) = config.motion.posture(0.0);
        Self {
            config,
            state: WristState {
                t_s: 0.0,
                q_rad: q,
                qd_rad_s: [0.0; 3],
                resistance_nmm: [0.0; 3],
                hand_nmm: [0.0; 3],
            },
        }
    }

    /// The configuration.
    #[must_use]
    pub const fn config(&self) -> &WristSimConfig {
        &self.config
    }

    /// The current state.
    #[must_use]
    pub const fn state(&self) -> &WristState {
        &self.state
    }

    /// The angles as the kinematics' type.
    #[must_use]
    pub fn angles(&self) -> WristAngles {
        WristAngles::from_array(self.state.q_rad)
    }

    /// Kinetic plus potential energy, J.
    #[must_use]
    pub fn energy_j(&self) -> f64 {
        let d = &self.config.dynamics;
        d.kinetic_energy_j(self.angles(), self.state.qd_rad_s) + d.potential_energy_j(self.angles())
    }

    /// Advances one step of `dt_s`.
    pub fn step(&mut self) {
        let c = &self.config;
        let dt = c.dt_s;
        let s = &mut self.state;
        let q = WristAngles::from_array(s.q_rad);
        let v = s.qd_rad_s;
        let m = c.dynamics.mass_matrix_kg_mm2(q);
        let coupling = c.dynamics.velocity_coupling_nmm(q, v);
        let gravity = c.dynamics.gravity_nmm(q);
        let (qt, qdt, _) = c.motion.posture(s.t_s);
        let hand = c.hand.torques_nmm((qt, qdt), s.q_rad, v, gravity);
        let resist = c.resistance.torques_nmm(c.commands, v);
        let brake_slope = c.resistance.damping_nmm_s_rad(c.commands, v);
        let hand_slope = c.hand.damping();
        let f: [f64; 3] = core::array::from_fn(|i| hand[i] + resist[i] - coupling[i] - gravity[i]);
        let mut a = Mat3 {
            rows: core::array::from_fn(|r| core::array::from_fn(|k| m[r][k] / KG_MM2_S2_PER_NMM)),
        };
        for i in 0..3 {
            a.rows[i][i] += dt * (brake_slope[i] + hand_slope[i]);
        }
        let dv = solve3(&a, [dt * f[0], dt * f[1], dt * f[2]]);
        for i in 0..3 {
            s.qd_rad_s[i] = v[i] + dv[i];
            s.q_rad[i] += dt * s.qd_rad_s[i];
        }
        s.t_s += dt;
        s.resistance_nmm = resist;
        s.hand_nmm = hand;
    }
}

/// `A x = b` by Cramer's rule (A is a mass matrix plus a positive diagonal: symmetric positive
/// definite, far from singular).
fn solve3(a: &Mat3, b: [f64; 3]) -> [f64; 3] {
    let det = a.det();
    core::array::from_fn(|k| {
        let mut ak = *a;
        for (r, row) in ak.rows.iter_mut().enumerate() {
            row[k] = b[r];
        }
        ak.det() / det
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cramer_solves_a_known_system() {
        let a = Mat3 {
            rows: [[4.0, 1.0, 0.0], [1.0, 3.0, 1.0], [0.0, 1.0, 2.0]],
        };
        let x = solve3(&a, [6.0, 10.0, 8.0]);
        // x = (1, 2, 3): 4 + 2 = 6, 1 + 6 + 3 = 10, 2 + 6 = 8.
        for (a, b) in x.iter().zip([1.0, 2.0, 3.0]) {
            assert!((a - b).abs() < 1e-12);
        }
    }
}
