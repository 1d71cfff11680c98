//! Per-call cost of the kinematics, and of a full workspace + transmission-index map.
//!
//! Run with `cargo bench -p nurse-kinematics --bench kinematics`; figures go in BENCHMARKS.md.

use divan::{Bencher, black_box};
use nurse_kinematics::{Geometry, JointAngles, Point, WorkspaceGrid, WorkspaceStats};

fn main() {
    divan::main();
}

/// A few points spread over the workspace, so branch prediction sees some variety.
const POINTS: [Point; 4] = [
    Point::new(0.0, 424.0),
    Point::new(-496.0, 700.0),
    Point::new(496.0, 148.0),
    Point::new(120.0, 300.0),
];

#[divan::bench]
fn inverse(bencher: Bencher) {
    let g = Geometry::prototype();
    let mut i = 0;
    bencher.bench_local(|| {
        i = (i + 1) % POINTS.len();
        g.inverse(black_box(POINTS[i]))
    });
}

#[divan::bench]
fn forward(bencher: Bencher) {
    let g = Geometry::prototype();
    let angles = POINTS.map(|p| g.inverse(p).unwrap());
    let mut i = 0;
    bencher.bench_local(|| {
        i = (i + 1) % angles.len();
        g.forward(black_box(angles[i]))
    });
}

#[divan::bench]
fn jacobian(bencher: Bencher) {
    let g = Geometry::prototype();
    let q = JointAngles::from_degrees(128.0, 52.0);
    bencher.bench_local(|| g.jacobian(black_box(q)));
}

/// The whole reach window at 1 mm (1441 x 1441 points) with IK and TI at each.
#[divan::bench(sample_count = 10)]
fn workspace_map_1mm(bencher: Bencher) {
    let g = Geometry::prototype();
    bencher.bench_local(|| {
        let grid = WorkspaceGrid::new(&g, g.reach_window(), black_box(1.0)).unwrap();
        WorkspaceStats::from_grid(grid)
    });
}

/// The Jacobian's solve: motor rates for an end-effector velocity.
#[divan::bench]
fn jacobian_joint_rates(bencher: Bencher) {
    let g = Geometry::prototype();
    let j = g.jacobian(JointAngles::from_degrees(128.0, 52.0));
    bencher.bench_local(|| black_box(j).joint_rates(black_box(Point::new(35.0, -12.0))));
}

mod varone {
    use divan::{Bencher, black_box};
    use nurse_kinematics::varone::{VaroneGeometry, WristAngles, WristDynamics, quaternion};

    const Q: WristAngles = WristAngles::new(0.35, -0.26, 0.64);

    /// The four DH transforms chained: angles -> handgrip frame.
    #[divan::bench]
    fn forward(bencher: Bencher) {
        let g = VaroneGeometry::PROTOTYPE;
        bencher.bench_local(|| g.forward(black_box(Q)));
    }

    /// Closed-form inverse from the full pose, with its forward check.
    #[divan::bench]
    fn inverse(bencher: Bencher) {
        let g = VaroneGeometry::PROTOTYPE;
        let pose = g.forward(Q);
        bencher.bench_local(|| g.inverse(black_box(&pose)));
    }

    /// Inverse from the orientation alone (what the IMU gives).
    #[divan::bench]
    fn inverse_orientation(bencher: Bencher) {
        let g = VaroneGeometry::PROTOTYPE;
        let r = g.forward(Q).rotation;
        bencher.bench_local(|| g.inverse_orientation(black_box(&r), 0.0));
    }

    /// Rotation matrix -> quaternion -> rotation matrix.
    #[divan::bench]
    fn quaternion_round_trip(bencher: Bencher) {
        let r = VaroneGeometry::PROTOTYPE.forward(Q).rotation;
        bencher.bench_local(|| quaternion::from_rotation(black_box(&r)).to_rotation_matrix());
    }

    /// The 6x3 geometric Jacobian.
    #[divan::bench]
    fn jacobian(bencher: Bencher) {
        let g = VaroneGeometry::PROTOTYPE;
        bencher.bench_local(|| g.jacobian(black_box(Q)));
    }

    /// Joint torques M q'' + V + G.
    #[divan::bench]
    fn torques(bencher: Bencher) {
        let d = WristDynamics::prototype(VaroneGeometry::PROTOTYPE);
        bencher.bench_local(|| {
            d.torques_nmm(black_box(Q), black_box([0.4, -0.2, 0.9]), [1.0, 0.5, -0.3])
        });
    }
}
