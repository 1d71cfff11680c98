//! The host's side of a [`Bus`]: the driver's [`Transport`], in virtual time.

use std::time::Duration;

use super::bus::Bus;
use super::mechanism::Mechanism;
use crate::driver::{Clock, Transport, TransportError};

impl<M: Mechanism> Transport for Bus<M> {
    /// Queues the bytes on the command pair from now; returns at once (a UART's transmit
    /// buffer), the bytes arrive over the following bit times.
    fn write_all(&mut self, bytes: &[u8]) -> Result<(), TransportError> {
        self.send(bytes);
        Ok(())
    }

    /// Runs the bus until at least one reply byte has arrived or `timeout` has passed, then
    /// returns what has arrived by that moment.
    fn read(&mut self, buf: &mut [u8], timeout: Duration) -> Result<usize, TransportError> {
        let deadline = self.now().saturating_add(timeout);
        loop {
            if buf.is_empty() {
                return Ok(0);
            }
            let count = self.take_received(buf);
            if count > 0 {
                return Ok(count);
            }
            if self.now() >= deadline {
                return Ok(0);
            }
            self.advance_to(self.next_event().min(deadline));
        }
    }

    /// Rates the boards do not support are accepted: the boards will not frame the bytes.
    fn set_baud(&mut self, bits_per_second: u32) -> Result<(), TransportError> {
        if bits_per_second == 0 {
            return Err(TransportError::Port("bit rate 0".to_owned()));
        }
        self.set_host_bits_per_second(bits_per_second);
        Ok(())
    }

    fn clear_input(&mut self) -> Result<(), TransportError> {
        self.clear_received();
        Ok(())
    }

    fn delay(&mut self, duration: Duration) {
        self.advance(duration);
    }
}

/// The bus's virtual time is the link's clock.
impl<M: Mechanism> Clock for Bus<M> {
    fn now(&self) -> Duration {
        Bus::now(self)
    }

    fn timing_exact(&self) -> bool {
        true
    }
}
