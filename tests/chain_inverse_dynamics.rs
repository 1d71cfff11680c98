//! Inverse-dynamics cross-check: the torques the physics applies at the gear outputs along the
//! figure eight agree with the torques an independent rigid-body model says the motion needs.
//! The model is `nurse_controller::dynamics::LinkageDynamics`, the one the preflight's
//! current check uses on every dose; here it gets the table's and the hand's forces as the
//! physics read them (its own table model switched off).
//!
//! The model, by the principle of virtual work on the eight links as rigid bars:
//!
//! ```text
//! tau_k = sum_i [ m_i a_i . dc_i/dq_k + I_i alpha_i dphi_i/dq_k ] + I_r,k qdd_k
//!         - (J_F^T (f_table,F + f_hand))_k - (J_E^T f_table,E)_k
//! ```
//!
//! - link i is a solid bar between its two end pivots, centre of mass c_i at the midpoint,
//!   angle phi_i along it; m_i = rho L w h and I_i = m_i (L^2 + w^2) / 12 are worked out
//!   from the bar section (25 x 16 mm aluminium), not taken from the simulator's bodies;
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

use nurse_controller::dynamics::{BarSpec, LinkageDynamics, TableLoads};
use nurse_kinematics::{Geometry, JointAngles, Point};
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

/// Seed of the patient's hand (the golden run's).
const SEED: u64 = 2024;

/// The prototype's linkage as the model sees it: its bars, the rotors through the
/// gearheads, and no table model (the physics' contact forces are given instead).
fn model() -> LinkageDynamics {
    let section = BarSection::PROTOTYPE;
    LinkageDynamics::new(
        Geometry::prototype(),
        BarSpec {
            kg_per_m: section.kg_per_m(),
            width_mm: section.width_mm,
        },
        DriveParams::PROTOTYPE.reflected_inertia_kg_m2(),
        TableLoads {
            rolling_coefficient: 0.0,
            load_f_n: 0.0,
            load_e_n: 0.0,
        },
    )
}

/// The model's torques (N mm) through `q[0] -> q[1] -> q[2]` (one step `dt_s` apart)
/// against the external forces of the step that ends at `q[2]`.
fn torques_nmm(
    model: &LinkageDynamics,
    q: [JointAngles; 3],
    dt_s: f64,
    external: &StepSample,
) -> [f64; 2] {
    let at_f = Point::new(
        external.table_force_f_n.x_mm + external.patient_force_n.x_mm,
        external.table_force_f_n.y_mm + external.patient_force_n.y_mm,
    );
    model
        .torques_nmm(q, dt_s, at_f, external.table_force_e_n)
        .expect("the measured pose is reachable")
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
    let model = model();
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
        let full = torques_nmm(&model, q, dt_s, &w[2]);
        let no_forces = StepSample {
            table_force_e_n: Point::ORIGIN,
            table_force_f_n: Point::ORIGIN,
            patient_force_n: Point::ORIGIN,
            ..w[2]
        };
        let inertia = torques_nmm(&model, q, dt_s, &no_forces);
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
