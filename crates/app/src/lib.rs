//! The NURSE application below its front ends (the command line, the interface in the browser,
//! the Python bindings): the run loop and its log, the configuration, the refusals before
//! anything moves, the link to the device, the locks and the emergency stop. It knows nothing
//! of clap or of HTTP: a front end fills a [`Context`] and calls in.
//!
//! - [`context`]: what a command needs besides its arguments (data folder, configuration,
//!   port, simulated faults, output mode).
//! - [`config`]: the TOML device configuration, validated with the key and the reason.
//! - [`data`]: where the database and the logs live, and the one store of a command
//!   ([`data::CommandStore`]).
//! - [`failure`]: one-line errors and the exit statuses (1 fault, 2 refused).
//! - [`handgrip`]: the real handgrip's IMU stream, live: its port, its frames, its health.
//! - [`input`]: files the user names, read only when regular and never beyond a bound.
//! - [`link`]: the serial port or the simulated device.
//! - [`lock`]: one device, one run: the run lock and the serial port's lock.
//! - [`output`]: JSON or human-readable results, and new output files.
//! - [`patients`]: patients' profiles and prescriptions, checked before they are stored.
//! - [`preflight`]: the refusals before anything moves.
//! - [`repeatability`]: the ISO 9283 pose test at the five critical positions.
//! - [`run`](mod@run): the run loop, generic over the transport and its clock.
//! - [`runlog`]: the MCAP log of each run.
//! - [`sim_faults`]: `--sim-fault`, faults and noise for the simulated device.
//! - [`status`]: the boards on the bus and whether the device is homed, moving nothing.
//! - [`stop`]: the emergency stop: signals, the data folder's emergency-stop file and its
//!   press.
//! - `sync` (with the `clinic` feature): the sync with the clinic's database, on demand and
//!   after each session.
//! - [`varone_stream`]: recorded VARONE IMU streams on disk (CSV and MCAP).
//!
//! The store (`nurse_store`) and the clinic (`nurse_clinic`) are below it.

pub mod config;
pub mod context;
pub mod data;
pub mod failure;
pub mod handgrip;
pub mod input;
pub mod link;
pub mod lock;
pub mod output;
pub mod patients;
pub mod preflight;
pub mod repeatability;
pub mod run;
pub mod runlog;
pub mod sim_faults;
pub mod status;
pub mod stop;
#[cfg(feature = "clinic")]
pub mod sync;
pub mod varone_stream;

pub use context::Context;
