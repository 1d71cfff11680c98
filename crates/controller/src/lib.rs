//! The NURSE controller: what runs on each PIC-SERVO SC board, and what runs above it on the
//! host.
//!
//! **Firmware layer** ([`firmware`]). A firmware-equivalent model of one PIC-SERVO SC axis,
//! advanced tick by tick at 1953.125 Hz in the chip's integer arithmetic: the PID filter with
//! its output, current and position-error limits, the trapezoidal and velocity profile
//! generators, path-point interpolation, the stop modes and the status flags. The board
//! emulator runs exactly this code, so the simulated robot moves the way the real boards
//! command it. It is `no_std` and never allocates.
//!
//! **Host layers.** All in millimetres and radians, over `nurse-kinematics`; `no_std`
//! and allocation-free except recorded paths, learning mode and SPARC (feature `alloc`).
//! - [`path`]: curves (line, arc, circle, the figure eight) joined to time laws (minimum jerk,
//!   out-and-back, smooth loop) by the chain rule: exact position, velocity and acceleration at
//!   any t, at rest at both ends; recorded paths by Hermite interpolation.
//! - [`exercise`]: the papers' four exercises by stable name, customised per patient (centre,
//!   scale, period, repetitions, arm side, arm lengths), accepted only after a sampled workspace
//!   check that names the first refused sample; a [`exercise::CheckedExercise`] yields joint
//!   set-points. [`exercise::dose::Dose`] is the one validated dose (exercise, scale, centre,
//!   repetition time, repetitions) the store, the clinic and the front ends carry (with `alloc`;
//!   its JSON with the feature `serde`).
//! - [`dynamics`]: the linkage's rigid-body inverse dynamics, the torques a motion needs at
//!   the gear outputs (the exercises' current check).
//! - [`mode`]: joint, Cartesian, exercise and learning modes as one state machine with its
//!   allowed transitions, stop and fault.
//! - [`safety`]: the per-cycle supervisor (joint limits, workspace, rate, acceleration,
//!   following error, current, communication, emergency stop) and the [`safety::StopPlan`] to
//!   run after a trip.
//! - [`analysis`]: ISO 9283 accuracy and repeatability, tracking error, path length ratio,
//!   speed, SPARC, range of motion.
//! - [`assist`]: assist as needed: the patient's force at F estimated from the motor
//!   currents, and the admittance law that lets the patient lead while the robot helps along
//!   the path, keeps F in a channel and stops smoothly with a named reason; the assist level
//!   and its progression between sessions.
//! - [`varone`]: the VARONE wrist's electromagnet resistance and per-patient levels, its
//!   prescribed motion, and the assessment of a recorded IMU stream (angles through the
//!   inverse kinematics, zero-phase Butterworth filter, RMS, range of motion, SPARC).
//!
//! ```
//! use nurse_controller::exercise::{Exercise, ExerciseKind, ExerciseParams, WorkspaceCheck};
//! use nurse_kinematics::Geometry;
//!
//! let kind = ExerciseKind::from_name("figure-eight").unwrap();
//! let params = ExerciseParams { repetitions: 3, ..ExerciseParams::defaults(kind) };
//! let play = Exercise::new(kind, &params)?.check(&Geometry::prototype(), &WorkspaceCheck::DEFAULT)?;
//! assert_eq!(play.duration_s(), 24.0);
//! let setpoint = play.setpoint(0.0).map_err(|e| e.to_string())?; // the left tip, at rest
//! assert_eq!(setpoint.rates_rad_s, [0.0, 0.0]);
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```
//!
//! ```
//! use nurse_controller::firmware::{
//!     AccelerationWord, Gains, Servo, StatusFlags, StopCommand, StopMode, TickInput,
//!     TrajectoryCommand, VelocityWord,
//! };
//!
//! let mut servo = Servo::new();
//! servo.set_gains(Gains {
//!     kp: 100,
//!     kd: 1000,
//!     output_limit: 255,
//!     position_error_limit_counts: 4000,
//!     ..Gains::RESET
//! });
//! // Amplifier on, servo on where the motor is (the datasheet's enable sequence).
//! servo.stop(StopCommand { amplifier_enable: true, mode: StopMode::Abrupt });
//! servo.load_trajectory(TrajectoryCommand::move_to(
//!     200,
//!     VelocityWord::from_counts_per_s(2000.0).unwrap(),
//!     AccelerationWord::from_counts_per_s2(20_000.0).unwrap(),
//! ));
//! // An ideal motor that lands on last tick's command position.
//! let mut motor_counts = 0;
//! for _ in 0..1000 {
//!     servo.tick(TickInput { position_counts: motor_counts, current_sense: 0 });
//!     motor_counts = servo.command_position_counts();
//! }
//! assert!(servo.status_flags().contains(StatusFlags::MOVE_DONE));
//! assert_eq!(servo.command_position_counts(), 200);
//! ```
#![cfg_attr(not(any(test, feature = "std")), no_std)]
#![forbid(unsafe_code)]

pub mod firmware;

#[cfg(feature = "alloc")]
extern crate alloc;

pub mod analysis;
pub mod assist;
pub mod dynamics;
pub mod exercise;
pub mod mode;
pub mod path;
pub mod safety;
pub mod varone;
