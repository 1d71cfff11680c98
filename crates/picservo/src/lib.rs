//! The PIC-SERVO SC protocol, as spoken on the NURSE robot's RS-485 bus.
//!
//! NURSE drives its two motors through Jeffrey Kerr PIC-SERVO SC boards that share one
//! full-duplex RS-485 line: the host sends command packets on one pair, the addressed board
//! answers with a status packet on the other. This crate is organised in three layers, each
//! usable without the ones above it.
//!
//! - [`codec`] turns bytes into typed values and back: the command packet, every command of
//!   the SC with its control bytes, the status items and the status reply, and the checksums.
//!   It is `no_std`, allocates nothing and never panics on any input, so the same code can run
//!   on a microcontroller, in the host driver and in the board emulator. Use it directly only
//!   if you are writing one of those; everyone else wants the driver.
//! - `driver` (behind the `std` feature) owns the network: start-up and addressing (with a
//!   reset at every speed when a host that died left the boards at another), baud changes,
//!   groups and leaders, one handle per axis, retries and resynchronisation, all over a
//!   `Transport` trait so that a serial port, the board emulator's bus, a fault injector and the
//!   simulated device are interchangeable.
//! - [`emulator`] (behind the `std` feature) is a PIC-SERVO SC chip in software: the
//!   byte-level receive state machine, the address chain, groups, and the servo firmware from
//!   `nurse-controller`, driving a `Plant` of all axes at once. A `Bus` of boards keeps a
//!   virtual clock (wire time per byte, the servo cycle's reply latency, pre-emption) and is
//!   itself a driver `Transport`, so tests and the simulator sit at the far end of the same
//!   wire as a real board; `serve_pty` puts it behind a pseudo-terminal in real time.
//!
//! # Example
//!
//! Build the datasheet's "move to −1024" Load Trajectory for the board at address 1, then read
//! the board's answer when it reports its position:
//!
//! ```
//! use nurse_picservo::codec::{
//!     Acceleration, Address, Command, Counts, LoadTrajectory, Request, StatusItems,
//!     StatusReply, TrajectoryFlags, Velocity,
//! };
//!
//! let request = Request {
//!     address: Address::new(1),
//!     command: Command::from(LoadTrajectory {
//!         flags: TrajectoryFlags::SERVO_ON | TrajectoryFlags::START_NOW,
//!         position: Some(Counts::new(-1024)),
//!         velocity: Some(Velocity::from_raw(100_000)),
//!         acceleration: Some(Acceleration::from_raw(100)),
//!         pwm: None,
//!     }),
//! };
//! let mut buf = [0u8; 19];
//! let len = request.encode(&mut buf)?;
//! assert_eq!(
//!     &buf[..len],
//!     &[0xAA, 0x01, 0xD4, 0x97, 0x00, 0xFC, 0xFF, 0xFF, 0xA0, 0x86, 0x01, 0x00,
//!       0x64, 0x00, 0x00, 0x00, 0xF1],
//! );
//!
//! let reply = StatusReply::decode(&[0x09, 0xD0, 0x07, 0x00, 0x00, 0xE0], StatusItems::POSITION)?;
//! assert_eq!(reply.position, Some(Counts::new(2000)));
//! # Ok::<(), nurse_picservo::codec::Error>(())
//! ```
#![cfg_attr(not(any(test, feature = "std")), no_std)]
#![forbid(unsafe_code)]

pub mod codec;
#[cfg(feature = "std")]
pub mod driver;
#[cfg(feature = "std")]
pub mod emulator;
