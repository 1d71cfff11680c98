//! Regression (issue 24): one corrupted reply to Set Address ended the bring-up ("not retried
//! because the command is not idempotent"): `nurse-ctl --sim-fault corrupt=1e-3 exercise run
//! figure-eight` failed before the arm moved with the default seed (0) and seeds 8 and 13. The
//! simulated device here is the one the command runs on, with the same noise and seeds
//! (`--sim-fault corrupt=1e-3[,seed=N]`), and both bring-ups must come up: the Hard Reset one
//! (`Network::init`, for homing) and the one that keeps the counters (`Network::find`).

use std::f64::consts::PI;
use std::time::Duration;

use nurse_kinematics::JointAngles;
use nurse_picservo::codec::{SetGain, StatusItems};
use nurse_picservo::driver::{Faults, Network, NetworkConfig, Timing, Transport};
use nurse_sim::{CommandLimits, FaultPlan, PlantConfig, SimulatedDevice};

const LIMITS: CommandLimits = CommandLimits {
    joint_min_rad: 0.0,
    joint_max_rad: PI,
    max_rate_rad_s: 120.0 * PI / 180.0,
    max_accel_rad_s2: 360.0 * PI / 180.0,
};

/// The seeds of the issue: the default and the two of 1 to 25 that failed.
const SEEDS: [u64; 3] = [0, 8, 13];

fn corrupting_device(seed: u64) -> SimulatedDevice {
    let home = JointAngles::new(135f64.to_radians(), 45f64.to_radians());
    let plan = FaultPlan {
        noise: Faults {
            corrupt: 1e-3,
            ..Faults::NONE
        },
        seed,
        ..FaultPlan::none()
    };
    SimulatedDevice::new(PlantConfig::default(), home, LIMITS, &plan).unwrap()
}

/// The bus as the run loop configures it in each motion mode: streamed, and path mode (the
/// default), whose replies also carry the path buffer's fill.
fn configs() -> [NetworkConfig; 2] {
    let mut path = NetworkConfig::NURSE;
    path.status_items |= StatusItems::PATH_POINTS_LEFT;
    [NetworkConfig::NURSE, path]
}

/// What the run loop does after the bus is up (`Device::connect`): gains, clear, servo on.
fn enable<T: Transport>(network: &mut Network<T>) {
    for axis in 0..2 {
        let mut a = network.axis(axis).unwrap();
        a.set_gains(SetGain::NURSE).unwrap();
        a.clear_bits().unwrap();
        a.enable().unwrap();
    }
}

#[test]
fn hard_reset_bring_up_survives_a_corrupted_set_address_reply() {
    for (seed, config) in SEEDS.into_iter().flat_map(|s| configs().map(|c| (s, c))) {
        let device = corrupting_device(seed);
        let mut network = Network::init(device, &config, Timing::default())
            .unwrap_or_else(|e| panic!("seed {seed}, {:?}: {e}", config.status_items));
        assert_eq!(network.boards().len(), 2, "seed {seed}");
        enable(&mut network);
        assert!(
            network.transport().damaged_bytes() > 0,
            "seed {seed}: the noise did bite"
        );
    }
}

#[test]
fn counter_keeping_bring_up_survives_the_same_line_twice() {
    for (seed, config) in SEEDS.into_iter().flat_map(|s| configs().map(|c| (s, c))) {
        let device = corrupting_device(seed);
        let (mut network, found) = Network::find(device, &config, Timing::default())
            .unwrap_or_else(|e| panic!("seed {seed}, {:?}: {e}", config.status_items));
        assert!(found.fresh, "seed {seed}: born at power-up");
        enable(&mut network);
        // A second process on the same line after this one died with the servos on.
        network.transport_mut().delay(Duration::from_millis(200));
        let held = network.read_positions().unwrap();
        let device = network.into_transport();
        let (_network, found) = Network::find(device, &config, Timing::default())
            .unwrap_or_else(|e| panic!("seed {seed}, second process: {e}"));
        assert!(!found.fresh, "seed {seed}");
        for (axis, counts) in held.iter().enumerate() {
            assert!(
                (found.boards[axis].position_counts - counts).abs() <= 2,
                "seed {seed} axis {axis}: {found:?} vs {held:?}"
            );
        }
    }
}
