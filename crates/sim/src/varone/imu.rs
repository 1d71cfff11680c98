//! The simulated MPU-9250 in the handgrip: orientation from the forward kinematics of the
//! handgrip frame, angular rate from the Jacobian turned into the handgrip's frame, each with
//! optional seeded white noise.

use nurse_controller::varone::ImuSample;
use nurse_kinematics::varone::{UnitQuaternion, VaroneGeometry, Vec3, WristAngles, quaternion};

use super::noise::Gaussian;

/// Noise of the simulated IMU; zero by default (exact readings).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct ImuNoise {
    /// Standard deviation of the orientation error about each handgrip axis, deg.
    pub orientation_deg: f64,
    /// Standard deviation of each gyro axis, deg/s.
    pub rate_deg_s: f64,
    /// Seed of the noise; the same seed gives the same readings.
    pub seed: u64,
}

/// Turns wrist states into IMU samples.
#[derive(Debug, Clone, PartialEq)]
pub struct SimulatedImu {
    geometry: VaroneGeometry,
    noise: ImuNoise,
    gaussian: Gaussian,
}

impl SimulatedImu {
    /// An IMU on the handgrip of `geometry`.
    #[must_use]
    pub fn new(geometry: VaroneGeometry, noise: ImuNoise) -> Self {
        Self {
            geometry,
            noise,
            gaussian: Gaussian::new(noise.seed),
        }
    }

    /// The reading at `t_s` for angles `q` moving at `qd_rad_s`.
    pub fn read(&mut self, t_s: f64, q: WristAngles, qd_rad_s: [f64; 3]) -> ImuSample {
        let pose = self.geometry.forward(q);
        let (_, omega_base) = self.geometry.jacobian(q).velocity(qd_rad_s);
        let omega_body = pose.rotation.inverse_transform_vector(&omega_base);
        let mut orientation = quaternion::from_rotation(&pose.rotation);
        let mut rate = omega_body;
        if self.noise.orientation_deg > 0.0 {
            let sigma = self.noise.orientation_deg.to_radians();
            let e = Vec3::new(
                sigma * self.gaussian.next(),
                sigma * self.gaussian.next(),
                sigma * self.gaussian.next(),
            );
            // A small rotation about the handgrip's own axes, applied after the true one.
            orientation *= UnitQuaternion::from_scaled_axis(e);
        }
        if self.noise.rate_deg_s > 0.0 {
            let sigma = self.noise.rate_deg_s.to_radians();
            rate += Vec3::new(
                sigma * self.gaussian.next(),
                sigma * self.gaussian.next(),
                sigma * self.gaussian.next(),
            );
        }
        ImuSample {
            t_s,
            orientation,
            rate_rad_s: rate,
        }
    }
}
