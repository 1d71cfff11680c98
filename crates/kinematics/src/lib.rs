//! Kinematics of NURSE, the two-motor arm-rehabilitation linkage, without the standard library
//! and without allocation, so the same code runs on the host, in the simulator and on a
//! microcontroller.
//!
//! NURSE is a rhombic five-bar driven by two coaxial motors at the origin O (angles theta1,
//! theta2), whose tracing point E drives a 4x pantograph pivoted at A; the pantograph's tip F
//! carries the patient's hand. Millimetres and radians throughout; the frame and the default
//! dimensions are the prototype's (see [`GeometryParams::PROTOTYPE`]). [`Point`] is the
//! millimetre point of the table plane; matrices, 3-vectors, rotations and quaternions are
//! nalgebra's fixed-size f64 types, which need neither std nor an allocator.
//!
//! - [`Geometry`]: the link lengths and joint limits, validated on construction.
//! - [`Geometry::inverse`]: F -> (theta1, theta2) in closed form, or the [`Unreachable`] limit
//!   the point breaks. [`Geometry::forward`]: angles -> every joint point ([`Pose`]).
//! - [`Jacobian`]: velocities and forces between the motors and F; [`Geometry::transmission_index`]
//!   and [`Geometry::singularity_distance_mm`] say how well and how safely force gets through.
//! - [`Encoder`]: angles <-> PIC-SERVO position counts, with stated rounding.
//! - [`WorkspaceGrid`] and [`WorkspaceStats`]: workspace and transmission-index maps as an
//!   iterator and a fold.
//!
//! [`varone`] is the VARONE wrist that rides on F: three passive revolute joints in a gimbal
//! (pronosupination, ulnar/radial deviation, flexion/extension) on a constant mount angle. It
//! has its own Denavit-Hartenberg forward kinematics, the paper's closed-form inverse with the
//! gimbal-lock singularity reported rather than hidden, the geometric Jacobian, the Lagrangian
//! joint torques, and the combined 5-DoF chain that puts the handgrip in NURSE's frame. Use it
//! to turn handgrip poses (IMU orientation and position) into wrist angles for assessment.
//!
//! ```
//! use nurse_kinematics::{Geometry, Point};
//!
//! let geometry = Geometry::prototype();
//! let q = geometry.inverse(Point::new(0.0, 424.0))?;
//! let pose = geometry.forward(q)?;
//! assert!(pose.f.distance(Point::new(0.0, 424.0)) < 1e-9);
//! assert!(geometry.transmission_index(q) > 0.9);
//! # Ok::<(), nurse_kinematics::Unreachable>(())
//! ```
#![cfg_attr(not(any(test, feature = "std")), no_std)]
#![forbid(unsafe_code)]

mod encoder;
mod error;
mod forward;
mod geometry;
mod grid;
mod inverse;
mod jacobian;
mod joints;
mod math;
mod point;
mod transmission;
pub mod varone;

pub use encoder::Encoder;
pub use error::{EncoderError, GeometryError, GridError, Joint, Link, Singular, Unreachable};
pub use forward::Pose;
pub use geometry::{Geometry, GeometryParams, Side};
pub use grid::{GridSample, Reachable, Window, WorkspaceGrid, WorkspaceStats};
pub use jacobian::{ForceCapacity, Jacobian, SINGULAR_TI};
pub use joints::JointAngles;
pub use point::Point;
