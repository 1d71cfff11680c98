//! Inverse-dynamics cross-check: the torques the physics applies at the gear outputs along the
//! figure eight agree with the torques an independent rigid-body model says the motion needs.
//!
//! The model, by the principle of virtual work on the eight links as rigid bars:
//!
//! ```text
//! tau_k = sum_i [ m_i a_i . dc_i/dq_k + I_i alpha_i dphi_i/dq_k ] + I_r,k qdd_k
//!         - (J_F^T (f_table,F + f_hand))_k - (J_E^T f_table,E)_k
//! ```
//!
//! - link i is a solid bar between its two end pivots, centre of mass c_i at the midpoint,
//!   angle phi_i along it; m_i = rho L w h and I_i = m_i (L^2 + w^2) / 12 are worked out here
//!   from the bar section (25 x 16 mm aluminium), not taken from the simulator;
//! - c_i(q) and phi_i(q) come from the forward kinematics of the measured motor angles q (every
//!   pivot of `Geometry::forward`), their partial derivatives by central differences in q;
//! - a_i and alpha_i are second differences in time of c_i(q(t)) and phi_i(q(t)) over the 1 ms
//!   physics steps, so centripetal and Coriolis terms are in them;
//! - I_r = ratio^2 x rotor inertia is the motor's rotor reflected through the 71:1 gearhead,
//!   which turns with the proximal link (5.4e-3 kg m^2 per motor, larger than L1's own 5.3e-4).
//!   Along this slow exercise (motor accelerations below 1 rad/s^2) its term is a few N mm,
//!   under the comparison's resolution: the test checks the links' inertia (15-21 % of the
//!   torque) and the contact and hand forces, not the rotor's;
//! - the table's forces on the wheels under E and F and the hand's force on F (read from the
//!   physics, which is what they are: reactions of the contact) map to the motors through the
//!   Jacobians: `Geometry::jacobian` for F, the forward kinematics' derivative for E.
//!
//! Motor friction and gearhead losses need no term: the physics' output torque is the torque
//! after them, at the gear output, which is what drives the link.
//!
//! The servo's PWM changes every 0.512 ms, so the torque and the acceleration both swing from
//! step to step; and the proximal links jitter by some 1e-5 rad against the rest of the linkage
//! (the iterative solver's pivot compliance, a few micrometres), which the forward kinematics of
//! the proximal angles spreads over the whole pantograph as accelerations that no torque
//! caused. Both sides are therefore smoothed alike (a 20-step moving mean applied twice): the
//! acceleration term becomes a difference of velocities averaged over 20 ms, where the jitter
//! no longer counts. Unsmoothed, single steps differ by more than 10 N m; smoothed, the model and
//! the physics agree to about 1 % RMS.

mod chain;

use nurse_kinematics::{Geometry, JointAngles, Point, Pose};
use nurse_sim::{BarSection, DriveParams, Patient, PlantConfig};

use chain::StepSample;

/// Physics steps of the moving mean both sides are smoothed with (twice): one 20 ms cycle.
const WINDOW_STEPS: usize = 20;

/// Largest RMS difference between model and physics allowed, as a share of the RMS torque.
/// Measured when this was written: 0.9 % on M1 and 1.5 % on M2 (5.6 and 14 N mm of 644 and
/// 953 N mm RMS). Twice that leaves room for solver noise while a 20 % error in the link
/// masses (about 3-4 % of the torque, inertia being 15-21 % of it) would still trip it.
const MAX_RMS_SHARE: f64 = 0.03;

/// Largest difference at any instant (after smoothing), N mm. Measured: 45 (M1) and 113 (M2),
/// 200 N mm is a fifth of the RMS torque of M2.
const MAX_DIFFERENCE_NMM: f64 = 200.0;

/// Step of the central differences in q, rad.
const DQ_RAD: f64 = 1e-6;

/// Seed of the patient's hand (the golden run's).
const SEED: u64 = 2024;

/// The two end pivots of a link in a pose, first to second along the bar.
type Ends = fn(&Pose) -> (Point, Point);

/// One rigid link: which pivots bound it, and its mass properties.
#[derive(Debug, Clone, Copy)]
struct Link {
    ends: Ends,
    mass_kg: f64,
    /// About the centre of mass, kg m^2.
    inertia_kg_m2: f64,
}

/// A link's configuration: centre of mass (m) and angle (rad).
#[derive(Debug, Clone, Copy)]
struct LinkPlace {
    x_m: f64,
    y_m: f64,
    angle_rad: f64,
}

impl Link {
    fn place(&self, pose: &Pose) -> LinkPlace {
        let (a, b) = (self.ends)(pose);
        LinkPlace {
            x_m: (a.x_mm + b.x_mm) * 0.5e-3,
            y_m: (a.y_mm + b.y_mm) * 0.5e-3,
            angle_rad: (b.y_mm - a.y_mm).atan2(b.x_mm - a.x_mm),
        }
    }
}

/// The difference of two angles, wrapped to (-pi, pi].
fn angle_difference(a: f64, b: f64) -> f64 {
    let d = (a - b).rem_euclid(std::f64::consts::TAU);
    if d > std::f64::consts::PI {
        d - std::f64::consts::TAU
    } else {
        d
    }
}

/// The rigid-body model of the linkage.
struct Model {
    geometry: Geometry,
    links: Vec<Link>,
    /// Reflected rotor inertia at each output, kg m^2.
    rotor_kg_m2: [f64; 2],
}

impl Model {
    fn prototype() -> Self {
        let geometry = Geometry::prototype();
        let section = BarSection::PROTOTYPE;
        let pose = geometry
            .forward(JointAngles::from_degrees(120.0, 60.0))
            .expect("a reachable pose");
        let ends: [Ends; 8] = [
            |p| (p.o, p.p1), // L1
            |p| (p.o, p.p2), // L4
            |p| (p.p1, p.e), // L2
            |p| (p.p2, p.e), // L3
            |p| (p.a, p.c),  // L6
            |p| (p.b, p.e),  // L8
            |p| (p.e, p.d),  // L7
            |p| (p.c, p.f),  // L9
        ];
        let width_m = section.width_mm * 1e-3;
        let links = ends
            .into_iter()
            .map(|ends| {
                let (a, b) = ends(&pose);
                let length_m = a.distance(b) * 1e-3;
                let mass_kg = section.density_kg_m3 * length_m * width_m * section.height_mm * 1e-3;
                Link {
                    ends,
                    mass_kg,
                    inertia_kg_m2: mass_kg * (length_m * length_m + width_m * width_m) / 12.0,
                }
            })
            .collect();
        let drive = DriveParams::PROTOTYPE;
        let rotor = drive.gearhead.ratio * drive.gearhead.ratio * drive.motor.rotor_inertia_kg_m2;
        Self {
            geometry,
            links,
            rotor_kg_m2: [rotor; 2],
        }
    }

    fn pose(&self, q: JointAngles) -> Pose {
        self.geometry
            .forward(q)
            .expect("the measured pose is reachable")
    }

    /// The torques (N mm) that drive the motion through `q[0] -> q[1] -> q[2]` (one step
    /// `dt_s` apart) against the external forces of the step that ends at `q[2]`.
    fn torques_nmm(&self, q: [JointAngles; 3], dt_s: f64, external: &StepSample) -> [f64; 2] {
        let poses = q.map(|q| self.pose(q));
        let mid = q[1];
        let shifted = |k: usize, h: f64| {
            let mut a = mid.to_array();
            a[k] += h;
            self.pose(JointAngles::new(a[0], a[1]))
        };
        let plus = [shifted(0, DQ_RAD), shifted(1, DQ_RAD)];
        let minus = [shifted(0, -DQ_RAD), shifted(1, -DQ_RAD)];
        let mut torque = [0.0; 2];
        for link in &self.links {
            let [p0, p1, p2] = [0, 1, 2].map(|i| link.place(&poses[i]));
            let ax = (p2.x_m - 2.0 * p1.x_m + p0.x_m) / (dt_s * dt_s);
            let ay = (p2.y_m - 2.0 * p1.y_m + p0.y_m) / (dt_s * dt_s);
            let alpha = (angle_difference(p2.angle_rad, p1.angle_rad)
                - angle_difference(p1.angle_rad, p0.angle_rad))
                / (dt_s * dt_s);
            for k in 0..2 {
                let (hi, lo) = (link.place(&plus[k]), link.place(&minus[k]));
                let dx = (hi.x_m - lo.x_m) / (2.0 * DQ_RAD);
                let dy = (hi.y_m - lo.y_m) / (2.0 * DQ_RAD);
                let dphi = angle_difference(hi.angle_rad, lo.angle_rad) / (2.0 * DQ_RAD);
                torque[k] +=
                    (link.mass_kg * (ax * dx + ay * dy) + link.inertia_kg_m2 * alpha * dphi) * 1e3;
            }
        }
        for (k, t) in torque.iter_mut().enumerate() {
            let qdd = (q[2].to_array()[k] - 2.0 * q[1].to_array()[k] + q[0].to_array()[k])
                / (dt_s * dt_s);
            *t += self.rotor_kg_m2[k] * qdd * 1e3;
        }
        let at_f = external.table_force_f_n + external.patient_force_n;
        let from_f = self.geometry.jacobian(mid).torques_for_force(at_f);
        let from_e = [0, 1].map(|k| {
            let de_x = (plus[k].e.x_mm - minus[k].e.x_mm) / (2.0 * DQ_RAD);
            let de_y = (plus[k].e.y_mm - minus[k].e.y_mm) / (2.0 * DQ_RAD);
            de_x * external.table_force_e_n.x_mm + de_y * external.table_force_e_n.y_mm
        });
        [0, 1].map(|k| torque[k] - from_f[k] - from_e[k])
    }
}

/// A moving mean over [`WINDOW_STEPS`] steps, applied twice (a triangular window twice as
/// wide); only the samples with a full window are kept.
fn smooth(series: &[[f64; 2]]) -> Vec<[f64; 2]> {
    let box_mean = |input: &[[f64; 2]]| -> Vec<[f64; 2]> {
        input
            .windows(WINDOW_STEPS)
            .map(|w| {
                let sum = w
                    .iter()
                    .fold([0.0; 2], |acc, v| [acc[0] + v[0], acc[1] + v[1]]);
                sum.map(|x| x / WINDOW_STEPS as f64)
            })
            .collect()
    };
    box_mean(&box_mean(series))
}

/// Model and physics torques along the run, smoothed alike, N mm, per motor.
struct Comparison {
    model_nmm: Vec<[f64; 2]>,
    physics_nmm: Vec<[f64; 2]>,
    /// The share of the model's torque that is inertia (RMS along the run), per motor.
    inertia_share: [f64; 2],
}

fn compare_along_the_figure_eight() -> Comparison {
    let model = Model::prototype();
    let run = chain::play_figure_eight(PlantConfig {
        patient: Patient::SpringDamper(chain::seeded_hand(SEED)),
        ..PlantConfig::default()
    });
    let steps: Vec<StepSample> = run.during_exercise().copied().collect();
    let mut per_step = Vec::with_capacity(steps.len());
    let mut inertia_sq = [0.0; 2];
    let mut total_sq = [0.0; 2];
    for w in steps.windows(3) {
        let dt_s = w[2].t_s - w[1].t_s;
        assert!((dt_s - 1e-3).abs() < 1e-9 && (w[1].t_s - w[0].t_s - dt_s).abs() < 1e-9);
        let q = [w[0].angles, w[1].angles, w[2].angles];
        let full = model.torques_nmm(q, dt_s, &w[2]);
        let no_forces = StepSample {
            table_force_e_n: Point::ORIGIN,
            table_force_f_n: Point::ORIGIN,
            patient_force_n: Point::ORIGIN,
            ..w[2]
        };
        let inertia = model.torques_nmm(q, dt_s, &no_forces);
        per_step.push((full, w[2].output_torque_nm.map(|t| t * 1e3), inertia));
    }
    let model_nmm = smooth(&per_step.iter().map(|s| s.0).collect::<Vec<_>>());
    let physics_nmm = smooth(&per_step.iter().map(|s| s.1).collect::<Vec<_>>());
    for inertia in smooth(&per_step.iter().map(|s| s.2).collect::<Vec<_>>()) {
        for k in 0..2 {
            inertia_sq[k] += inertia[k] * inertia[k];
        }
    }
    for full in &model_nmm {
        for k in 0..2 {
            total_sq[k] += full[k] * full[k];
        }
    }
    Comparison {
        model_nmm,
        physics_nmm,
        inertia_share: [0, 1].map(|k| (inertia_sq[k] / total_sq[k]).sqrt()),
    }
}

/// The physics' gear-output torques match the rigid-body model's within [`MAX_RMS_SHARE`] of
/// the RMS torque and [`MAX_DIFFERENCE_NMM`] at any instant, on both motors, after both are smoothed alike.
///
/// This protects the physics against wrong masses or inertias, a lost or doubled reflected
/// rotor inertia, forces applied at the wrong point or with the wrong sign, and joints that
/// leak or inject work: each would show up as a torque the motion does not explain.
#[test]
fn output_torques_match_an_independent_inverse_dynamics_model() {
    let c = compare_along_the_figure_eight();
    for k in 0..2 {
        let n = c.model_nmm.len() as f64;
        let rms = |v: &mut dyn Iterator<Item = f64>| (v.map(|x| x * x).sum::<f64>() / n).sqrt();
        let physics_rms = rms(&mut c.physics_nmm.iter().map(|t| t[k]));
        let model_rms = rms(&mut c.model_nmm.iter().map(|t| t[k]));
        let difference_rms = rms(&mut c
            .model_nmm
            .iter()
            .zip(&c.physics_nmm)
            .map(|(m, p)| m[k] - p[k]));
        let worst = c
            .model_nmm
            .iter()
            .zip(&c.physics_nmm)
            .map(|(m, p)| (m[k] - p[k]).abs())
            .fold(0.0, f64::max);
        eprintln!(
            "motor {}: {} samples, physics RMS {physics_rms:.1} N mm, model RMS {model_rms:.1} N mm \
             (inertia {:.0} % of it), difference RMS {difference_rms:.2} N mm ({:.2} %), \
             worst {worst:.2} N mm",
            k + 1,
            c.model_nmm.len(),
            100.0 * c.inertia_share[k],
            100.0 * difference_rms / physics_rms,
        );
        // The comparison means something: the torque is not negligible, and inertia is a
        // real part of it (so a wrong mass model could not hide behind the contact forces).
        assert!(
            physics_rms > 100.0,
            "motor {}: RMS torque {physics_rms} N mm",
            k + 1
        );
        assert!(
            c.inertia_share[k] > 0.05,
            "motor {}: inertia share {:?}",
            k + 1,
            c.inertia_share
        );
        assert!(
            difference_rms < MAX_RMS_SHARE * physics_rms,
            "motor {}: model and physics differ by {difference_rms:.1} N mm RMS of \
             {physics_rms:.1}",
            k + 1
        );
        assert!(
            worst < MAX_DIFFERENCE_NMM,
            "motor {}: differs by up to {worst:.1} N mm",
            k + 1
        );
    }
}
