//! A device carried at F (`PlantConfig::payload_at_f_kg`, VARONE in the 5-DoF session): the
//! same push on F moves a loaded linkage less, a point mass at rest adds no force of its own,
//! and a mass that is not a non-negative number is refused.

use nurse_kinematics::{JointAngles, Point};
use nurse_sim::{Axis, ContactParams, Patient, Plant, PlantConfig};

fn pushed(payload_at_f_kg: f64, force_n: Point) -> (Point, Point) {
    let config = PlantConfig {
        contact: ContactParams::FRICTIONLESS,
        patient: Patient::Constant(force_n),
        payload_at_f_kg,
        ..PlantConfig::default()
    };
    let mut plant = Plant::new(config, JointAngles::from_degrees(115.0, 55.0)).unwrap();
    for axis in Axis::BOTH {
        plant.set_amplifier_enabled(axis, false);
    }
    let start = plant.f_mm();
    for _ in 0..100 {
        plant.step();
    }
    (start, plant.f_mm())
}

#[test]
fn a_payload_at_f_makes_the_same_push_move_f_less() {
    let push = Point::new(0.5, 0.0);
    let (start, bare) = pushed(0.0, push);
    let (_, loaded) = pushed(0.858, push);
    let (d_bare, d_loaded) = (start.distance(bare), start.distance(loaded));
    assert!(d_bare > 1.0, "the bare linkage moves: {d_bare} mm");
    // 0.858 kg at F against a linkage whose apparent mass at F is of the same order: the
    // loaded one moves clearly less, but not frozen.
    assert!(
        d_loaded < 0.85 * d_bare && d_loaded > 0.1 * d_bare,
        "{d_loaded} mm loaded, {d_bare} mm bare"
    );
}

#[test]
fn a_payload_at_rest_adds_no_force() {
    let (start, end) = pushed(0.858, Point::ORIGIN);
    assert!(start.distance(end) < 1e-3, "{start:?} -> {end:?}");
}

#[test]
fn a_payload_that_is_not_a_mass_is_refused() {
    for kg in [-0.1, f64::NAN, f64::INFINITY] {
        let config = PlantConfig {
            payload_at_f_kg: kg,
            ..PlantConfig::default()
        };
        let refused = Plant::new(config, JointAngles::from_degrees(115.0, 55.0));
        assert!(refused.is_err(), "{kg} kg accepted");
    }
}
