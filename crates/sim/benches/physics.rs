//! Simulated seconds per wall second of the full plant (eight links, two drives, rolling
//! contact under E and F, a hand on F) at the default 1 kHz.
//!
//! `one_simulated_second` runs 1000 steps: its median time t gives a speed-up of 1 s / t
//! over real time. Latest figures (2-core machine shared with other builds, default solver
//! 4 substeps x 6 passes): one simulated second median 24.3 ms (fastest 18.9 ms), i.e. 41x
//! (53x) real time; one step median 17.6 to 25.4 us depending on the load. Re-measure with
//! `cargo bench -p nurse-sim --bench physics`.

use std::time::Duration;

use nurse_kinematics::{JointAngles, Point};
use nurse_sim::{Axis, Patient, Plant, PlantConfig, SpringDamperHand};

fn main() {
    divan::main();
}

fn plant() -> Plant {
    let hand = SpringDamperHand {
        centre_mm: Point::new(0.0, 424.0),
        amplitude_mm: Point::new(60.0, 30.0),
        frequency_hz: [0.5, 0.8],
        stiffness_n_per_mm: 0.1,
        damping_n_s_per_mm: 0.002,
        max_force_n: 10.0,
    };
    let config = PlantConfig {
        patient: Patient::SpringDamper(hand),
        ..PlantConfig::default()
    };
    let mut p = Plant::new(config, JointAngles::from_degrees(120.0, 55.0)).expect("pose");
    p.set_duty(Axis::M1, 0.02).expect("duty");
    p.set_duty(Axis::M2, -0.02).expect("duty");
    p
}

#[divan::bench(sample_count = 20)]
fn one_simulated_second(bencher: divan::Bencher<'_, '_>) {
    bencher.with_inputs(plant).bench_local_values(|mut p| {
        p.advance(Duration::from_secs(1));
        divan::black_box(p.encoder_counts(Axis::M1))
    });
}

#[divan::bench(sample_count = 200)]
fn one_step(bencher: divan::Bencher<'_, '_>) {
    let mut p = plant();
    bencher.bench_local(|| {
        p.step();
        divan::black_box(p.encoder_counts(Axis::M2))
    });
}
