//! The linkage's rigid-body inverse dynamics: the torques at the two gear outputs that a
//! motion of the motor angles needs, by the principle of virtual work on the eight links as
//! solid bars:
//!
//! ```text
//! tau_k = sum_i [ m_i a_i . dc_i/dq_k + I_i alpha_i dphi_i/dq_k ] + I_r,k qdd_k
//!         - (J_F^T f_F)_k - (J_E^T f_E)_k
//! ```
//!
//! - link i is a bar between its two end pivots, its centre of mass c_i at the midpoint and
//!   its angle phi_i along it; `m_i` and `I_i = m_i (L^2 + w^2) / 12` from the bar's mass per
//!   length and width ([`BarSpec`]);
//! - c_i(q) and phi_i(q) come from the forward kinematics (every pivot of
//!   `Geometry::forward`), their derivatives in q by central differences;
//! - a_i and alpha_i are second differences in time of c_i(q(t)) and phi_i(q(t)), so the
//!   centripetal and Coriolis terms are in them;
//! - I_r is the motor's rotor reflected through the gearhead, turning with the proximal link;
//! - f_F and f_E are the table's rolling resistance under the wheels at F and E, against
//!   their motion ([`TableLoads`]), mapped to the motors through the forward kinematics'
//!   derivative.
//!
//! Near a singular pose the derivatives grow without bound, and so does the torque a motion
//! needs there: a dose can be inside the workspace and within the joint-rate and acceleration
//! limits and still ask the motors for more current than the drives may give. The
//! simulator's physics agrees with this model to about 1 % RMS along the figure eight
//! (`tests/chain_inverse_dynamics.rs`).

use nurse_kinematics::{Geometry, JointAngles, Point, Pose, Unreachable};

/// Step of the central differences in q, rad.
const DQ_RAD: f64 = 1e-6;

/// The bar the links are cut from.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BarSpec {
    /// Mass per metre of bar, kg/m.
    pub kg_per_m: f64,
    /// Width in the plane of motion, mm (it enters the rotational inertia).
    pub width_mm: f64,
}

/// The table's rolling resistance under the two wheels.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TableLoads {
    /// Rolling resistance coefficient (force over load).
    pub rolling_coefficient: f64,
    /// Load on the wheel under F (the patient's arm), N.
    pub load_f_n: f64,
    /// Load on the wheel under E, N.
    pub load_e_n: f64,
}

/// The two end pivots of a link in a pose, first to second along the bar.
type Ends = fn(&Pose) -> (Point, Point);

/// One link: which pivots bound it and its mass properties.
#[derive(Debug, Clone, Copy)]
struct Link {
    ends: Ends,
    mass_kg: f64,
    /// About the centre of mass, kg m^2.
    inertia_kg_m2: f64,
}

/// A link's configuration: centre of mass (m) and angle (rad).
#[derive(Debug, Clone, Copy)]
struct Place {
    x_m: f64,
    y_m: f64,
    angle_rad: f64,
}

impl Link {
    fn place(&self, pose: &Pose) -> Place {
        let (a, b) = (self.ends)(pose);
        Place {
            x_m: (a.x_mm + b.x_mm) * 0.5e-3,
            y_m: (a.y_mm + b.y_mm) * 0.5e-3,
            angle_rad: libm::atan2(b.y_mm - a.y_mm, b.x_mm - a.x_mm),
        }
    }
}

/// The difference of two angles, wrapped to (-pi, pi].
fn angle_difference(a: f64, b: f64) -> f64 {
    use core::f64::consts::{PI, TAU};
    let d = libm::fmod(a - b, TAU);
    let d = if d < 0.0 { d + TAU } else { d };
    if d > PI { d - TAU } else { d }
}

/// The rigid-body model of the linkage.
#[derive(Debug, Clone)]
pub struct LinkageDynamics {
    geometry: Geometry,
    links: [Link; 8],
    rotor_kg_m2: [f64; 2],
    table: TableLoads,
}

impl LinkageDynamics {
    /// The linkage of `geometry` cut from `bar`, with `rotor_kg_m2` reflected at each output
    /// and the table's `loads`.
    #[must_use]
    pub fn new(geometry: Geometry, bar: BarSpec, rotor_kg_m2: f64, table: TableLoads) -> Self {
        let p = *geometry.params();
        let width_m = bar.width_mm * 1e-3;
        let link = |ends: Ends, length_mm: f64| {
            let length_m = length_mm * 1e-3;
            let mass_kg = bar.kg_per_m * length_m;
            Link {
                ends,
                mass_kg,
                inertia_kg_m2: mass_kg * (length_m * length_m + width_m * width_m) / 12.0,
            }
        };
        let links = [
            link(|p| (p.o, p.p1), p.h_mm), // L1
            link(|p| (p.o, p.p2), p.h_mm), // L4
            link(|p| (p.p1, p.e), p.h_mm), // L2
            link(|p| (p.p2, p.e), p.h_mm), // L3
            link(|p| (p.a, p.c), p.l6_mm), // L6
            link(|p| (p.b, p.e), p.l8_mm), // L8
            link(|p| (p.e, p.d), p.l7_mm), // L7
            link(|p| (p.c, p.f), p.l9_mm), // L9
        ];
        Self {
            geometry,
            links,
            rotor_kg_m2: [rotor_kg_m2; 2],
            table,
        }
    }

    /// The geometry.
    #[must_use]
    pub const fn geometry(&self) -> &Geometry {
        &self.geometry
    }

    /// The torques at the gear outputs, N mm, that drive the motion through
    /// `q[0] -> q[1] -> q[2]` (`dt_s` apart), at the middle one, against `force_f_n` and
    /// `force_e_n` applied at F and E from outside (the table's, a hand's).
    ///
    /// # Errors
    /// A pose the forward kinematics cannot assemble.
    pub fn torques_nmm(
        &self,
        q: [JointAngles; 3],
        dt_s: f64,
        force_f_n: Point,
        force_e_n: Point,
    ) -> Result<[f64; 2], Unreachable> {
        let poses = [
            self.geometry.forward(q[0])?,
            self.geometry.forward(q[1])?,
            self.geometry.forward(q[2])?,
        ];
        let mid = q[1].to_array();
        let shifted = |k: usize, h: f64| {
            let mut a = mid;
            a[k] += h;
            self.geometry.forward(JointAngles::new(a[0], a[1]))
        };
        let plus = [shifted(0, DQ_RAD)?, shifted(1, DQ_RAD)?];
        let minus = [shifted(0, -DQ_RAD)?, shifted(1, -DQ_RAD)?];
        let dt2 = dt_s * dt_s;
        let mut torque = [0.0; 2];
        for link in &self.links {
            let [p0, p1, p2] = [0, 1, 2].map(|i| link.place(&poses[i]));
            let ax = (p2.x_m - 2.0 * p1.x_m + p0.x_m) / dt2;
            let ay = (p2.y_m - 2.0 * p1.y_m + p0.y_m) / dt2;
            let alpha = (angle_difference(p2.angle_rad, p1.angle_rad)
                - angle_difference(p1.angle_rad, p0.angle_rad))
                / dt2;
            for (k, t) in torque.iter_mut().enumerate() {
                let (hi, lo) = (link.place(&plus[k]), link.place(&minus[k]));
                let dx = (hi.x_m - lo.x_m) / (2.0 * DQ_RAD);
                let dy = (hi.y_m - lo.y_m) / (2.0 * DQ_RAD);
                let dphi = angle_difference(hi.angle_rad, lo.angle_rad) / (2.0 * DQ_RAD);
                *t +=
                    (link.mass_kg * (ax * dx + ay * dy) + link.inertia_kg_m2 * alpha * dphi) * 1e3;
            }
        }
        for (k, t) in torque.iter_mut().enumerate() {
            let qdd = (q[2].to_array()[k] - 2.0 * mid[k] + q[0].to_array()[k]) / dt2;
            *t += self.rotor_kg_m2[k] * qdd * 1e3;
        }
        // The table's resistance against the motion of F and E over the three poses.
        let against = |from: Point, to: Point, load_n: f64| {
            let (dx, dy) = (to.x_mm - from.x_mm, to.y_mm - from.y_mm);
            let norm = libm::hypot(dx, dy);
            if norm < 1e-9 {
                return Point::ORIGIN;
            }
            let f = self.table.rolling_coefficient * load_n / norm;
            Point::new(-dx * f, -dy * f)
        };
        let table_f = against(poses[0].f, poses[2].f, self.table.load_f_n);
        let table_e = against(poses[0].e, poses[2].e, self.table.load_e_n);
        let at_f = Point::new(force_f_n.x_mm + table_f.x_mm, force_f_n.y_mm + table_f.y_mm);
        let at_e = Point::new(force_e_n.x_mm + table_e.x_mm, force_e_n.y_mm + table_e.y_mm);
        for (k, t) in torque.iter_mut().enumerate() {
            let d = |hi: Point, lo: Point, f: Point| {
                ((hi.x_mm - lo.x_mm) * f.x_mm + (hi.y_mm - lo.y_mm) * f.y_mm) / (2.0 * DQ_RAD)
            };
            *t -= d(plus[k].f, minus[k].f, at_f) + d(plus[k].e, minus[k].e, at_e);
        }
        Ok(torque)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const BAR: BarSpec = BarSpec {
        kg_per_m: 1.08,
        width_mm: 25.0,
    };
    const NO_TABLE: TableLoads = TableLoads {
        rolling_coefficient: 0.0,
        load_f_n: 0.0,
        load_e_n: 0.0,
    };

    #[test]
    fn at_rest_without_forces_no_torque_is_needed() {
        let model = LinkageDynamics::new(Geometry::prototype(), BAR, 5.4e-3, NO_TABLE);
        let q = JointAngles::from_degrees(135.0, 45.0);
        let t = model
            .torques_nmm([q; 3], 5e-3, Point::ORIGIN, Point::ORIGIN)
            .unwrap();
        assert!(t.iter().all(|t| t.abs() < 1e-9), "{t:?}");
    }

    /// Holding still against a force at F takes minus the Jacobian's transpose of it: the
    /// finite differences of the forward kinematics agree with the analytic Jacobian.
    #[test]
    fn a_force_at_f_is_held_by_the_jacobians_transpose() {
        let geometry = Geometry::prototype();
        let model = LinkageDynamics::new(geometry, BAR, 5.4e-3, NO_TABLE);
        let q = JointAngles::from_degrees(120.0, 60.0);
        let force = Point::new(3.0, -7.0);
        let t = model
            .torques_nmm([q; 3], 5e-3, force, Point::ORIGIN)
            .unwrap();
        let expected = geometry.jacobian(q).torques_for_force(force);
        for k in 0..2 {
            let scale = expected[k].abs().max(1.0);
            assert!(
                (t[k] + expected[k]).abs() < 1e-4 * scale,
                "motor {}: {} against {}",
                k + 1,
                t[k],
                -expected[k]
            );
        }
    }

    /// The rotor alone: an acceleration of motor 1 only, with massless bars, needs I_r qdd.
    #[test]
    fn the_rotor_inertia_takes_its_share() {
        let massless = BarSpec {
            kg_per_m: 0.0,
            width_mm: 25.0,
        };
        let model = LinkageDynamics::new(Geometry::prototype(), massless, 5.4e-3, NO_TABLE);
        let dt_s = 1e-2;
        let qdd = 2.0;
        let q = |k: f64| JointAngles::new(2.0 + 0.5 * qdd * (k * dt_s).powi(2), 0.8);
        let t = model
            .torques_nmm(
                [q(-1.0), q(0.0), q(1.0)],
                dt_s,
                Point::ORIGIN,
                Point::ORIGIN,
            )
            .unwrap();
        assert!((t[0] - 5.4e-3 * qdd * 1e3).abs() < 1e-6, "{t:?}");
        assert!(t[1].abs() < 1e-9, "{t:?}");
    }
}
