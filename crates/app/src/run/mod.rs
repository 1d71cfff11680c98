//! The run loop of `nurse-ctl`: the same code on the real device (a serial port and wall
//! time) and on the simulated one (the emulated bus and its virtual clock).
//!
//! exercise -> F(t) -> inverse kinematics -> joint set-points in counts -> coordinated move of
//! both boards -> status replies -> forward kinematics -> supervisor and log -> next cycle.
//!
//! - [`assisted`]: the patient's force estimate an assisted exercise runs on.
//! - [`assisted_exercise`]: an assisted exercise in a session: its checks, its repetitions,
//!   its figures and the patient's next level.
//! - [`settings`]: cycle rate, gains, limits, the home pose, the drive model.
//! - [`device`]: the two boards as one device in radians and seconds.
//! - [`device_run`]: one run on the device: lock, emergency stop, log, motions, close.
//! - [`exercise`]: an exercise played as a session of a patient's history.
//! - [`fivedof`]: the 5-DoF session, VARONE riding on F with the wrist stepped in the loop.
//! - [`ride_request`]: what a user asks of VARONE for a session (levels, motion), checked.
//! - [`homing`]: whether the boards' counters are trusted, and `nurse-ctl home`.
//! - [`path_feed`]: path mode's points: which are due, what each stands for, the path
//!   played at any instant.
//! - [`live`]: the run as it happens, for a live view (the interface's patient view).
//! - [`player`]: the cycle loop and the safe stop.
//! - [`stats`]: the figures of a run.
//! - [`wrist_figures`]: VARONE's motion figures of a 5-DoF session, from its IMU samples.

pub mod assisted;
pub mod assisted_exercise;
pub mod device;
pub mod device_run;
pub mod exercise;
pub mod fivedof;
pub mod hand;
pub mod homing;
pub mod live;
pub mod path_feed;
pub mod player;
pub mod ride_request;
pub mod settings;
pub mod stats;
pub mod wrist_figures;

pub use device::{Device, Readout};
pub use device_run::DeviceRun;
pub use player::{CycleRecord, Player, Stopped};
pub use settings::{Motion, RunSettings};
pub use stats::{JointFigures, RepetitionStats, RunStats};
