//! Lagrangian dynamics of the wrist, the paper's equations (10)-(22):
//! `M(q) q'' + V(q, q') + G(q) = Q`, with
//!
//! - (15) `M = sum_i (J_vi^T m_i J_vi + J_wi^T I_i J_wi)`, J_vi and J_wi the geometric Jacobian
//!   of link i's centre of mass (equation (13)) and I_i its inertia tensor turned into frame 0;
//! - (22) `V_i = sum_jk (dM_ij/dq_k - 1/2 dM_jk/dq_i) q'_j q'_k`, with dM/dq worked out in
//!   closed form from the derivatives of the Jacobian columns (no numerical differentiation);
//! - (22) `G_i = -sum_j m_j g^T J_vj(:, i)`, g the gravity vector in frame 0.
//!
//! The moving bodies are links 2, 3 and 4 of table 2 (link 1 is the fixed mount); q is
//! (theta2, theta3, theta4). Masses in kg and lengths in mm make M come out in kg mm^2 and
//! M q'' in kg mm^2 / s^2 = 1e-3 N mm; the torque functions convert to N mm. Joint-space
//! vectors (rates, accelerations, torques) are `[f64; 3]` in that order.

use super::dh::{Mat3, Vec3};
use super::geometry::{VaroneGeometry, WristAngles};
use super::jacobian::point_jacobian;

/// kg mm^2 / s^2 per N mm.
const KG_MM2_S2_PER_NMM: f64 = 1000.0;

/// Standard gravity, mm/s^2.
pub const G_MM_S2: f64 = 9806.65;

/// The whole VARONE prototype as the paper weighs it, base, links and handgrip, without the
/// hand, kg: what NURSE carries at F in the 5-DoF session (the hand's weight is the patient's
/// arm load, there already).
pub const DEVICE_MASS_KG: f64 = 0.858;

/// One moving link's mass properties, in its own DH frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LinkInertia {
    /// Mass, kg.
    pub mass_kg: f64,
    /// Centre of mass in the link's DH frame, mm.
    pub com_mm: Vec3,
    /// Inertia tensor about the centre of mass, axes of the link's DH frame, kg mm^2.
    pub inertia_kg_mm2: Mat3,
}

impl LinkInertia {
    /// A slender homogeneous rod from the link's previous origin to its own along -x (the
    /// paper's "homogeneous links of small cross-section"): centre of mass at the middle,
    /// `m L^2 / 12` about the two axes across it.
    #[must_use]
    pub fn rod(mass_kg: f64, length_mm: f64) -> Self {
        let across = mass_kg * length_mm * length_mm / 12.0;
        Self {
            mass_kg,
            com_mm: Vec3::new(-0.5 * length_mm, 0.0, 0.0),
            inertia_kg_mm2: Mat3::from_diagonal(&Vec3::new(0.0, across, across)),
        }
    }
}

/// The wrist's mass model: geometry, the three moving links and gravity.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WristDynamics {
    /// The kinematic chain.
    pub geometry: VaroneGeometry,
    /// Links 2, 3 and 4 (moved by theta2; theta2, theta3; all three).
    pub links: [LinkInertia; 3],
    /// Gravity in VARONE's base frame (NURSE's axes, Z up), mm/s^2.
    pub gravity_mm_s2: Vec3,
}

impl WristDynamics {
    /// An estimate for the PLA prototype holding an adult hand: the paper weighs the whole
    /// device at 0.858 kg (base included) and the hand at 0.406 kg. Links 2 and 3 are taken as
    /// rods of 0.20 kg and 0.15 kg over a2 and a3; link 4 is the 0.10 kg handgrip plus the hand,
    /// 0.506 kg centred on the handgrip frame, inertia of a 110 mm grip about its axis and
    /// across it. Gravity along NURSE's -Z.
    #[must_use]
    pub fn prototype(geometry: VaroneGeometry) -> Self {
        let p = geometry.params();
        let hand_kg = 0.506;
        let grip_mm: f64 = 110.0;
        let across = hand_kg * grip_mm * grip_mm / 12.0;
        Self {
            geometry,
            links: [
                LinkInertia::rod(0.20, p.a2_mm),
                LinkInertia::rod(0.15, p.a3_mm),
                LinkInertia {
                    mass_kg: hand_kg,
                    com_mm: Vec3::zeros(),
                    inertia_kg_mm2: Mat3::from_diagonal(&Vec3::new(across, across, 0.5 * across)),
                },
            ],
            gravity_mm_s2: Vec3::new(0.0, 0.0, -G_MM_S2),
        }
    }

    /// For each moving body: mass, centre of mass (frame 0), inertia (frame 0), its Jacobian
    /// blocks and the chain's joint axes and origins.
    fn bodies(&self, q: WristAngles) -> ([Body; 3], [Vec3; 3], [Vec3; 3]) {
        let frames = self.geometry.frames(q);
        // Joint j = 2, 3, 4 turns about z_{j-1} through o_{j-1}.
        let axes: [Vec3; 3] =
            core::array::from_fn(|k| frames[k + 1].rotation.matrix().column(2).into_owned());
        let origins: [Vec3; 3] = core::array::from_fn(|k| frames[k + 1].translation.vector);
        let bodies = core::array::from_fn(|b| {
            let link = b + 2;
            let l = &self.links[b];
            let frame = frames[link];
            let com = frame.transform_point(&l.com_mm.into()).coords;
            let r = frame.rotation.matrix();
            let jac = point_jacobian(&frames, link, com);
            Body {
                link,
                mass_kg: l.mass_kg,
                com,
                inertia: r * l.inertia_kg_mm2 * r.transpose(),
                jv: jac.linear,
                jw: jac.angular,
            }
        });
        (bodies, axes, origins)
    }

    /// The mass matrix of equation (15), kg mm^2: symmetric positive definite.
    #[must_use]
    pub fn mass_matrix_kg_mm2(&self, q: WristAngles) -> Mat3 {
        let (bodies, _, _) = self.bodies(q);
        bodies.iter().fold(Mat3::zeros(), |m, b| {
            m + b.jv.tr_mul(&b.jv) * b.mass_kg + b.jw.tr_mul(&(b.inertia * b.jw))
        })
    }

    /// `dM/dq_k` for k = theta2, theta3, theta4, kg mm^2 / rad, in closed form: the derivative
    /// of an axis a_j with respect to an earlier joint k is `a_k x a_j`, of a point carried by
    /// joint k is `a_k x (p - o_k)`, and of a turned inertia tensor `[a_k]x I - I [a_k]x`.
    #[must_use]
    pub fn mass_matrix_derivatives(&self, q: WristAngles) -> [Mat3; 3] {
        let (bodies, axes, origins) = self.bodies(q);
        core::array::from_fn(|k| {
            let joint_k = k + 2;
            let mut dm = Mat3::zeros();
            for body in &bodies {
                if joint_k > body.link {
                    continue;
                }
                let dp = axes[k].cross(&(body.com - origins[k]));
                let mut djv = Mat3::zeros();
                let mut djw = Mat3::zeros();
                for j in 0..3 {
                    let joint_j = j + 2;
                    if joint_j > body.link {
                        break;
                    }
                    let (daxis, dorigin) = if joint_k < joint_j {
                        (
                            axes[k].cross(&axes[j]),
                            axes[k].cross(&(origins[j] - origins[k])),
                        )
                    } else {
                        (Vec3::zeros(), Vec3::zeros())
                    };
                    djv.set_column(
                        j,
                        &(daxis.cross(&(body.com - origins[j])) + axes[j].cross(&(dp - dorigin))),
                    );
                    djw.set_column(j, &daxis);
                }
                let s = axes[k].cross_matrix();
                let di = s * body.inertia - body.inertia * s;
                let dv = djv.tr_mul(&body.jv);
                let dw = djw.tr_mul(&(body.inertia * body.jw));
                dm += (dv + dv.transpose()) * body.mass_kg
                    + dw
                    + dw.transpose()
                    + body.jw.tr_mul(&(di * body.jw));
            }
            dm
        })
    }

    /// The velocity coupling V of equation (22) (Coriolis and centrifugal torques), N mm.
    #[must_use]
    pub fn velocity_coupling_nmm(&self, q: WristAngles, rates_rad_s: [f64; 3]) -> [f64; 3] {
        let dm = self.mass_matrix_derivatives(q);
        let qd = Vec3::from(rates_rad_s);
        // V_i = sum_k q'_k (dM/dq_k q')_i - 1/2 q'^T (dM/dq_i) q'.
        let v = dm
            .iter()
            .zip(qd.iter())
            .fold(Vec3::zeros(), |acc, (dm_k, qd_k)| acc + dm_k * qd * *qd_k)
            - Vec3::from_fn(|i, _| 0.5 * qd.dot(&(dm[i] * qd)));
        (v / KG_MM2_S2_PER_NMM).into()
    }

    /// The gravity torques G of equation (22), N mm: what the joints must supply to hold the
    /// posture still against gravity.
    #[must_use]
    pub fn gravity_nmm(&self, q: WristAngles) -> [f64; 3] {
        let (bodies, _, _) = self.bodies(q);
        let g = bodies.iter().fold(Vec3::zeros(), |acc, b| {
            acc - b.jv.tr_mul(&self.gravity_mm_s2) * b.mass_kg
        });
        (g / KG_MM2_S2_PER_NMM).into()
    }

    /// Joint torques Q = M q'' + V + G (equation (22)) for a motion through `q` with rates
    /// `rates_rad_s` and accelerations `accelerations_rad_s2`, N mm.
    #[must_use]
    pub fn torques_nmm(
        &self,
        q: WristAngles,
        rates_rad_s: [f64; 3],
        accelerations_rad_s2: [f64; 3],
    ) -> [f64; 3] {
        let inertial = self.mass_matrix_kg_mm2(q) * Vec3::from(accelerations_rad_s2);
        let v = Vec3::from(self.velocity_coupling_nmm(q, rates_rad_s));
        let g = Vec3::from(self.gravity_nmm(q));
        (inertial / KG_MM2_S2_PER_NMM + v + g).into()
    }

    /// Kinetic energy `1/2 q'^T M q'` (equation (14)), J.
    #[must_use]
    pub fn kinetic_energy_j(&self, q: WristAngles, rates_rad_s: [f64; 3]) -> f64 {
        let qd = Vec3::from(rates_rad_s);
        0.5 * qd.dot(&(self.mass_matrix_kg_mm2(q) * qd)) * 1e-6
    }

    /// Potential energy `-sum m g^T p_c` (equations (17)-(19)), J, zero at VARONE's base.
    #[must_use]
    pub fn potential_energy_j(&self, q: WristAngles) -> f64 {
        let (bodies, _, _) = self.bodies(q);
        -bodies
            .iter()
            .map(|b| b.mass_kg * self.gravity_mm_s2.dot(&b.com))
            .sum::<f64>()
            * 1e-6
    }
}

/// One moving link at a posture, everything in frame 0.
struct Body {
    /// Its index in table 2 (2, 3 or 4).
    link: usize,
    mass_kg: f64,
    com: Vec3,
    inertia: Mat3,
    /// J_v and J_w of equation (13), columns (theta2, theta3, theta4).
    jv: Mat3,
    jw: Mat3,
}

#[cfg(test)]
mod tests {
    use super::*;

    fn model() -> WristDynamics {
        WristDynamics::prototype(VaroneGeometry::PROTOTYPE)
    }

    #[test]
    fn mass_matrix_is_symmetric_and_positive_definite() {
        let m = model().mass_matrix_kg_mm2(WristAngles::new(0.4, -0.3, 1.1));
        assert!((m - m.transpose()).amax() < 1e-9 * m[(0, 0)]);
        // Sylvester: all leading minors positive.
        let d1 = m[(0, 0)];
        let d2 = m.fixed_view::<2, 2>(0, 0).determinant();
        let d3 = m.determinant();
        assert!(d1 > 0.0 && d2 > 0.0 && d3 > 0.0, "{d1} {d2} {d3}");
        assert!(m.cholesky().is_some());
    }

    #[test]
    fn mass_matrix_derivatives_match_finite_differences() {
        let dynamics = model();
        let q = [0.4, -0.3, 1.1];
        let dm = dynamics.mass_matrix_derivatives(WristAngles::from_array(q));
        let h = 1e-5;
        for (k, dm_k) in dm.iter().enumerate() {
            let (mut qp, mut qm) = (q, q);
            qp[k] += h;
            qm[k] -= h;
            let mp = dynamics.mass_matrix_kg_mm2(WristAngles::from_array(qp));
            let mm = dynamics.mass_matrix_kg_mm2(WristAngles::from_array(qm));
            let fd = (mp - mm) / (2.0 * h);
            assert!(
                (fd - dm_k).amax() < 1e-6 * mp[(0, 0)],
                "dM/dq{k}: {fd} vs {dm_k}"
            );
        }
    }

    #[test]
    fn gravity_is_the_gradient_of_the_potential() {
        let dynamics = model();
        let q = [0.2, 0.5, -0.7];
        let g = dynamics.gravity_nmm(WristAngles::from_array(q));
        let h = 1e-6;
        for (i, gi) in g.iter().enumerate() {
            let (mut qp, mut qm) = (q, q);
            qp[i] += h;
            qm[i] -= h;
            let du = dynamics.potential_energy_j(WristAngles::from_array(qp))
                - dynamics.potential_energy_j(WristAngles::from_array(qm));
            // J/rad -> N mm/rad.
            let fd = du / (2.0 * h) * 1000.0;
            assert!(
                (fd - gi).abs() < 1e-6 * gi.abs().max(1.0),
                "{i}: {fd} vs {gi}"
            );
        }
    }

    #[test]
    fn a_still_wrist_needs_only_gravity_and_a_weightless_one_only_inertia() {
        let dynamics = model();
        let q = WristAngles::new(0.1, 0.2, 0.3);
        assert_eq!(
            dynamics.torques_nmm(q, [0.0; 3], [0.0; 3]),
            dynamics.gravity_nmm(q)
        );
        let floating = WristDynamics {
            gravity_mm_s2: Vec3::zeros(),
            ..dynamics
        };
        assert_eq!(floating.gravity_nmm(q), [0.0; 3]);
        // Holding the hand level, the flexion joint carries a few hundred N mm: the hand's
        // 0.5 kg at a4 = 60 mm is at most 0.506 * 9.807 * 60 = 298 N mm.
        let g = dynamics.gravity_nmm(q);
        assert!(g[2].abs() <= 298.0 && g[2].abs() > 1.0, "{g:?}");
    }
}
