//! The handgrip's serial link: the MPU-9250's samples as they come from its wireless module.
//!
//! - [`frame`]: the frame format (COBS-delimited, CRC-16, sequence-numbered) and its codec;
//! - [`sequence`]: what the sequence numbers and time stamps tell about the stream (gaps,
//!   reordering, duplicates), and the samples in time order;
//! - [`emulator`]: an emulated handgrip (the simulated hand and IMU of `nurse_sim::varone`)
//!   served on a pseudo-terminal, with faults to inject.
//!
//! `docs/handgrip.md` documents the format; `nurse-ctl varone live`
//! reads it, `nurse-ctl sim handgrip` serves it.

#![forbid(unsafe_code)]

pub mod emulator;
pub mod frame;
pub mod sequence;
