//! The handgrip's serial port (its wireless module, or `nurse-ctl sim handgrip`'s
//! pseudo-terminal), opened with the refusals a user can act on.

use std::path::Path;
use std::time::Duration;

use crate::failure::Refusal;

/// The port's speed when none is given, baud (the module's; a pseudo-terminal ignores it).
pub const DEFAULT_BAUD: u32 = 115_200;

/// How long one read of the port waits, at most: a reader looks at its stop signal and the
/// silence this often.
pub const READ_TIMEOUT: Duration = Duration::from_millis(20);

/// Opens the handgrip's port at `path`, reads waiting at most [`READ_TIMEOUT`].
///
/// # Errors
/// A [`Refusal`] naming `--imu-port` and the path: no such port, or one that cannot be opened.
pub fn open(path: &str, baud: u32) -> Result<Box<dyn serialport::SerialPort>, Refusal> {
    if !Path::new(path).exists() {
        return Err(Refusal::new(format!(
            "--imu-port {path}: no such port; pair the handgrip (or start `nurse-ctl sim handgrip`) and give its port"
        )));
    }
    serialport::new(path, baud)
        .timeout(READ_TIMEOUT)
        .open()
        .map_err(|e| {
            Refusal::new(format!(
                "--imu-port {path}: cannot open it at {baud} baud: {e}; check the path and that no other program holds it"
            ))
        })
}
