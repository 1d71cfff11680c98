//! The drives' force at F over the workspace (`docs/assist.md`, "What the drives can do"): the
//! map of `Jacobian::force_capacity` at the motors' nominal torque (1657 N mm) and at the
//! supervisor's 3 A (3314 N mm at 1104.7 N mm/A), on a 10 mm grid.

use nurse_kinematics::{Geometry, WorkspaceGrid};

#[test]
fn the_force_every_direction_gets_is_the_same_everywhere_and_the_best_grows_off_the_square() {
    let g = Geometry::prototype();
    let grid = WorkspaceGrid::new(&g, g.reach_window(), 10.0).unwrap();
    let (mut n, mut best_min, mut best_max, mut best_sum) = (0usize, f64::INFINITY, 0.0f64, 0.0);
    let (mut n_good, mut best_good_max) = (0usize, 0.0f64);
    for sample in grid {
        let Ok(reach) = sample.reach else { continue };
        let cap = g.jacobian(reach.angles).force_capacity([1657.0, 1657.0]);
        assert!((cap.every_direction_n - 1657.0 / 720.0).abs() < 1e-9);
        n += 1;
        best_min = best_min.min(cap.best_direction_n);
        best_max = best_max.max(cap.best_direction_n);
        if reach.ti >= 0.8 {
            best_sum += cap.best_direction_n;
            n_good += 1;
            best_good_max = best_good_max.max(cap.best_direction_n);
        }
        let at_3a = g.jacobian(reach.angles).force_capacity([3314.0, 3314.0]);
        assert!((at_3a.every_direction_n - 2.0 * cap.every_direction_n).abs() < 1e-9);
    }
    let mean = best_sum / n_good as f64;
    println!(
        "{n} points: every direction {:.3} N; best direction {best_min:.3} to {best_max:.1} N; where TI >= 0.8 ({n_good} points) {mean:.3} N on average, at most {best_good_max:.3} N",
        1657.0 / 720.0
    );
    // The square five-bar is the best direction's minimum: sqrt(2) x 2.301 N.
    assert!(
        (best_min - 1657.0 / 720.0 * std::f64::consts::SQRT_2).abs() < 0.01,
        "{best_min}"
    );
    // Where TI >= 0.8 the links' normals are 53 to 127 degrees apart, so the farthest corner
    // is at most 2.301 / sin(26.6 deg) = 5.14 N away.
    let bound = 1657.0 / 720.0 / (0.8f64.asin() / 2.0).sin();
    assert!(best_good_max <= bound + 1e-6, "{best_good_max} > {bound}");
}
