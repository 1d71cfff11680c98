//! The byte link between the host driver and the boards. The protocol code never touches a
//! file descriptor: a serial port, a simulated bus with a virtual clock and a fault injector
//! are all just [`Transport`]s.

use std::time::Duration;

use thiserror::Error;

/// Why the link itself failed (as opposed to a board answering badly).
#[derive(Debug, Error)]
pub enum TransportError {
    /// The operating system refused an operation on the port.
    #[error("serial port: {0}")]
    Io(#[from] std::io::Error),
    /// The port could not be opened or configured.
    #[error("serial port: {0}")]
    Port(String),
    /// The other end is gone (a simulated bus that was shut down, a pulled USB adapter).
    #[error("link closed")]
    Closed,
}

/// A full-duplex byte link to the RS-485 bus.
///
/// Time passes on the transport's own clock: wall time for a serial port, virtual time for a
/// simulated bus, so that the same driver code is deterministic in tests.
pub trait Transport {
    /// Sends every byte of `bytes`, in order.
    ///
    /// # Errors
    /// The link failed.
    fn write_all(&mut self, bytes: &[u8]) -> Result<(), TransportError>;

    /// Reads what has arrived into `buf`, waiting up to `timeout` for the first byte. Returns
    /// the number of bytes read; 0 means nothing arrived in time. May return fewer bytes than
    /// a whole reply: framing is the caller's job.
    ///
    /// # Errors
    /// The link failed.
    fn read(&mut self, buf: &mut [u8], timeout: Duration) -> Result<usize, TransportError>;

    /// Changes the host side's bit rate (after a Set Baud Rate command to the boards).
    ///
    /// # Errors
    /// The port refused the rate.
    fn set_baud(&mut self, bits_per_second: u32) -> Result<(), TransportError>;

    /// Throws away everything received and not yet read.
    ///
    /// # Errors
    /// The link failed.
    fn clear_input(&mut self) -> Result<(), TransportError>;

    /// Lets `duration` pass on the transport's clock, for the waits the datasheet asks for
    /// (after a reset, after a baud change).
    fn delay(&mut self, duration: Duration);
}

/// The time base of a link: wall time since a serial port was opened, virtual time on a
/// simulated bus. The run loop paces its cycles with it, so the same loop runs in real time
/// on hardware and as fast as the machine allows on the simulator.
pub trait Clock {
    /// Time since the link's epoch.
    fn now(&self) -> Duration;

    /// Whether a reply's arrival on this clock, less its time on the wire, is when the board
    /// sampled it, to within a servo tick: true on an emulated bus in virtual time; false on a
    /// serial port (a USB adapter delivers bytes up to 16 ms late, and by a varying amount),
    /// which is the default. Path mode reckons the segments the boards have begun from this
    /// clock only where it is exact.
    fn timing_exact(&self) -> bool {
        false
    }
}

impl<T: Transport + ?Sized> Transport for &mut T {
    fn write_all(&mut self, bytes: &[u8]) -> Result<(), TransportError> {
        (**self).write_all(bytes)
    }
    fn read(&mut self, buf: &mut [u8], timeout: Duration) -> Result<usize, TransportError> {
        (**self).read(buf, timeout)
    }
    fn set_baud(&mut self, bits_per_second: u32) -> Result<(), TransportError> {
        (**self).set_baud(bits_per_second)
    }
    fn clear_input(&mut self) -> Result<(), TransportError> {
        (**self).clear_input()
    }
    fn delay(&mut self, duration: Duration) {
        (**self).delay(duration);
    }
}

impl<T: Transport + ?Sized> Transport for Box<T> {
    fn write_all(&mut self, bytes: &[u8]) -> Result<(), TransportError> {
        (**self).write_all(bytes)
    }
    fn read(&mut self, buf: &mut [u8], timeout: Duration) -> Result<usize, TransportError> {
        (**self).read(buf, timeout)
    }
    fn set_baud(&mut self, bits_per_second: u32) -> Result<(), TransportError> {
        (**self).set_baud(bits_per_second)
    }
    fn clear_input(&mut self) -> Result<(), TransportError> {
        (**self).clear_input()
    }
    fn delay(&mut self, duration: Duration) {
        (**self).delay(duration);
    }
}
