//! The real handgrip's IMU stream, live: its serial port opened, its frames decoded
//! (`nurse_handgrip::frame`), the stream's health checked as it comes (bad frames, gaps,
//! reordered and duplicated frames, a silent sensor, a closed port, a restarted handgrip), and
//! the figures kept up. `varone live` reads the stream alone; a 5-DoF session
//! (`exercise run --imu-port`, or a [`crate::Context`] with `imu_port` set) reads it beside
//! NURSE on a thread of its own ([`ride`]).
//!
//! - [`port`]: opening the port, with the refusals before anything moves.
//! - [`stream`]: one read of the port at a time, the samples decoded and the health counted.
//! - [`figures`]: the running figures of `varone live`'s progress lines.
//! - [`ride`]: the stream read during a NURSE session and logged on the run's clock.

pub mod figures;
pub mod port;
pub mod ride;
pub mod stream;

use nurse_controller::varone::AssessmentParams;

/// The assessment's tuning for a live stream: a gap is one long sample interval to the
/// filter. Every gap is shorter than the silence that ends the stream, and each is counted.
pub const LIVE_PARAMS: AssessmentParams = AssessmentParams {
    max_interval_ratio: f64::INFINITY,
    ..AssessmentParams::DEFAULT
};
