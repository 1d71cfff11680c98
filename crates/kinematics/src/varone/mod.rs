//! VARONE, the 3-DoF passive wrist that rides on NURSE's end-effector F: its
//! Denavit-Hartenberg chain (the VARONE paper's table 2), forward and closed-form inverse
//! kinematics, the geometric Jacobian, the combined 5-DoF chain on NURSE, and the Lagrangian
//! joint torques.
//!
//! Joints, in table 2's order: theta1 the constant mount angle (part of [`VaroneGeometry`]),
//! theta2 pronosupination, theta3 ulnar/radial deviation, theta4 flexion/extension (together
//! [`WristAngles`], the DH angles). Millimetres and radians, as everywhere in the crate.
//!
//! - [`anatomical`]: the angles a person reads, [`AnatomicalAngles`] (pronosupination,
//!   deviation = theta3 - 90 deg, flexion; zero at the neutral posture, where the gimbal's
//!   axes are orthogonal), and the one conversion to and from the DH angles. Every interface a
//!   person reads uses them; the DH angles stay inside the kinematics.
//!
//! - [`dh`]: the standard DH transform `Rot_z(theta) Trans_z(d) Trans_x(a) Rot_x(alpha)`, and
//!   the names the chain gives nalgebra's fixed-size f64 types: [`Vec3`], [`Mat3`],
//!   [`Rotation`], [`Transform`] (a rigid transform kept as rotation matrix and translation).
//! - [`VaroneGeometry::forward`]: angles -> the handgrip frame in VARONE's base frame (origin
//!   at F, NURSE's axes). [`VaroneGeometry::inverse`]: that pose -> angles in closed form, or
//!   the [`WristIkError`] saying why not, including the gimbal-lock singularity at theta3 = 0.
//! - [`VaroneGeometry::inverse_orientation`]: the same from the handgrip's orientation alone
//!   (what the IMU measures), with a hint choosing between the two twin postures;
//!   [`quaternion`] checks an IMU's [`UnitQuaternion`] and carries it to and from rotation
//!   matrices.
//! - [`VaroneGeometry::jacobian`]: the 6x3 geometric Jacobian ([`WristJacobian`]).
//! - [`VaroneGeometry::forward_on_nurse`] and [`VaroneGeometry::jacobian_on_nurse`]: the
//!   5-DoF device in NURSE's frame.
//! - [`WristDynamics`]: mass matrix, velocity coupling and gravity of equations (10)-(22).
//!
//! ```
//! use nurse_kinematics::varone::{AnatomicalAngles, VaroneGeometry};
//!
//! let wrist = VaroneGeometry::PROTOTYPE;
//! let q = AnatomicalAngles::from_degrees(20.0, -15.0, 36.8).to_dh();
//! let pose = wrist.forward(q);
//! let back = wrist.inverse(&pose)?;
//! assert!((back.theta4_rad - q.theta4_rad).abs() < 1e-12);
//! # Ok::<(), nurse_kinematics::varone::WristIkError>(())
//! ```

pub mod anatomical;
pub mod dh;
mod dynamics;
mod error;
mod forward;
mod geometry;
mod inverse;
mod jacobian;
mod nurse;
mod orientation;
pub mod quaternion;

pub use anatomical::{AnatomicalAngles, NEUTRAL_THETA3_RAD};
pub use dh::{DhRow, Mat3, Rotation, Transform, Vec3, all_finite, is_finite, rotation_defect};
pub use dynamics::{DEVICE_MASS_KG, G_MM_S2, LinkInertia, WristDynamics};
pub use error::{VaroneGeometryError, WristDimension, WristIkError};
pub use geometry::{VaroneGeometry, VaroneParams, WristAngles};
pub use inverse::{PoseTolerance, ROTATION_TOLERANCE, SINGULAR_THETA3_RAD};
pub use jacobian::WristJacobian;
pub use nurse::CombinedJacobian;
pub use quaternion::{QuaternionError, UNIT_NORM_TOLERANCE, UnitQuaternion};
