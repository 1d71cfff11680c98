//! VARONE, the 3-DoF passive wrist: the resistance its electromagnets put up, the per-patient
//! levels that set them, the paper's prescribed motion, and the assessment of a recorded IMU
//! stream. The geometry (DH chain, inverse kinematics, dynamics) is in
//! `nurse_kinematics::varone`; the simulated wrist in `nurse-sim`.
//!
//! - [`WristJoint`]: pronosupination, deviation, flexion by stable name.
//! - [`ElectromagnetCommand`], [`LevelScale`], [`PatientResistance`]: coil duty 0..1 and the
//!   therapist's levels 0..=10 mapped onto it (even steps of torque).
//! - [`WristResistance`]: friction ([`FrictionBrake`]) on deviation and flexion, eddy drag
//!   ([`EddyBrake`]) on pronosupination, torque and its slope per joint; the laws and which
//!   numbers are estimates are in [`resistance`].
//! - [`PrescribedMotion`]: p = 30 cos(2 t) deg on one joint, the others at neutral; anatomical
//!   angles (deviation = DH theta3 - 90 deg, `nurse_kinematics::varone::AnatomicalAngles`).
//! - [`ImuSample`], [`AngleTracker`]: the handgrip's orientation -> wrist angles, holding
//!   pronosupination through the gimbal lock.
//! - [`Butterworth2`] and, with `alloc`, [`filtfilt`], [`assess`] ([`Assessment`]): range of
//!   motion, RMS tracking error, lag and SPARC smoothness, all in anatomical angles.
//!
//! Everything is `no_std`; the filtering over a whole record and the assessment need `alloc`.
//!
//! ```
//! use nurse_controller::varone::{LevelScale, WristJoint, WristResistance};
//!
//! let full = LevelScale::DEFAULT.command(10)?;
//! let torques = WristResistance::PROTOTYPE.torques_nmm([full; 3], [0.0, 0.0, 1.0]);
//! assert_eq!(torques[WristJoint::Deviation.index()], 0.0); // friction is 0 at rest
//! assert!(torques[2] < -150.0); // and opposes the flexion rate
//! # Ok::<(), nurse_controller::varone::VaroneError>(())
//! ```

#[cfg(feature = "alloc")]
mod assessment;
mod butterworth;
mod command;
mod error;
mod imu;
mod joint;
mod prescribed;
pub mod resistance;

#[cfg(feature = "alloc")]
pub use assessment::{Assessment, AssessmentParams, MIN_SAMPLES, Tracking, assess, recover_angles};
#[cfg(feature = "alloc")]
pub use butterworth::filtfilt;
pub use butterworth::{Butterworth2, default_pad};
pub use command::{ElectromagnetCommand, LevelScale, PatientResistance};
pub use error::VaroneError;
pub use imu::{AngleTracker, ImuSample, NEAR_SINGULAR_DEG, Recovered};
pub use joint::WristJoint;
pub use prescribed::PrescribedMotion;
pub use resistance::{EddyBrake, FrictionBrake, JointResistance, WristResistance};
