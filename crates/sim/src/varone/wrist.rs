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
use nurse_kinematics::varone::{Mat3, Vec3, WristAngles, WristDynamics};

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
        let f = Vec3::from_fn(|i, _| hand[i] + resist[i] - coupling[i] - gravity[i]);
        let damping = Vec3::from_fn(|i, _| brake_slope[i] + hand_slope[i]);
        let a = m / KG_MM2_S2_PER_NMM + Mat3::from_diagonal(&(damping * dt));
        let dv = solve_spd(a, f * dt);
        for i in 0..3 {
            s.qd_rad_s[i] = v[i] + dv[i];
            s.q_rad[i] += dt * s.qd_rad_s[i];
        }
        s.t_s += dt;
        s.resistance_nmm = resist;
        s.hand_nmm = hand;
    }
}

/// `A x = b` by Cholesky: A is a mass matrix plus a non-negative diagonal, symmetric positive
/// definite and far from singular. A state that has turned non-finite has no factorisation and
/// gives NaN, as the arithmetic would anyway; nothing panics.
fn solve_spd(a: Mat3, b: Vec3) -> Vec3 {
    a.cholesky().map_or(Vec3::repeat(f64::NAN), |c| c.solve(&b))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn solves_a_known_system() {
        let a = Mat3::new(4.0, 1.0, 0.0, 1.0, 3.0, 1.0, 0.0, 1.0, 2.0);
        let x = solve_spd(a, Vec3::new(6.0, 10.0, 8.0));
        // x = (1, 2, 3): 4 + 2 = 6, 1 + 6 + 3 = 10, 2 + 6 = 8.
        assert!((x - Vec3::new(1.0, 2.0, 3.0)).amax() < 1e-12);
        let broken = solve_spd(a * f64::NAN, Vec3::new(6.0, 10.0, 8.0));
        assert!(broken.iter().all(|v| v.is_nan()));
    }
}
