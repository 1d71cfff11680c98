//! Host CPU time of one coordinated two-axis update through the driver (two Load Trajectory
//! exchanges and a group Start Motion), against a far end that answers at once, so that only
//! the driver's own work (encoding, framing, decoding) is measured.
//!
//! Run with `cargo bench -p nurse-picservo --bench driver`.

use std::collections::VecDeque;
use std::time::Duration;

use nurse_picservo::codec::{
    AdcReading, AuxStatus, Counts, LoadTrajectory, ShortCounts, StatusFlags, StatusReply,
    TickVelocity,
};
use nurse_picservo::driver::{Network, NetworkConfig, Timing, Transport, TransportError};

fn main() {
    divan::main();
}

/// Two boards that answer every packet without delay: the power-up chain's short replies
/// while addresses are handed out, then the run loop's full status reply.
struct InstantBoards {
    full_reply: Vec<u8>,
    assigned: u8,
    /// Whether Define Status has been sent: until then replies carry the status byte only.
    defined: bool,
    pending: VecDeque<u8>,
}

impl InstantBoards {
    fn new() -> Self {
        let mut reply = StatusReply::new(StatusFlags::MOVE_DONE | StatusFlags::POWER_ON);
        reply.position = Some(Counts::new(1234));
        reply.current_sense = Some(AdcReading::new(10));
        reply.velocity = Some(TickVelocity::from_counts_per_tick(3));
        reply.aux = Some(AuxStatus::SERVO_ON);
        reply.position_error = Some(ShortCounts::new(-2));
        assert_eq!(reply.items(), NetworkConfig::NURSE.status_items);
        let mut buf = [0u8; 19];
        let len = reply.encode(&mut buf).expect("fits");
        Self {
            full_reply: buf[..len].to_vec(),
            assigned: 0,
            defined: false,
            pending: VecDeque::new(),
        }
    }
}

impl Transport for InstantBoards {
    fn write_all(&mut self, bytes: &[u8]) -> Result<(), TransportError> {
        let [0xAA, address, cmd, ..] = *bytes else {
            return Ok(()); // resynchronising nulls
        };
        let reply: &[u8] = match (address, cmd & 0x0F) {
            (0x00, 0x01) => {
                self.assigned += 1;
                if self.assigned <= 2 {
                    &[0x19, 0x19]
                } else {
                    &[]
                }
            }
            (_, 0x03) if bytes.get(3) == Some(&0x20) => &[0x19, 0x00, 0x0A, 0x23],
            (_, 0x0A | 0x0F) => &[],
            (_, 0x02) => {
                self.defined = true;
                &self.full_reply
            }
            _ if self.defined => &self.full_reply,
            _ => &[0x19, 0x19],
        };
        self.pending.extend(reply);
        Ok(())
    }

    fn read(&mut self, buf: &mut [u8], _timeout: Duration) -> Result<usize, TransportError> {
        let n = buf.len().min(self.pending.len());
        for (slot, byte) in buf.iter_mut().zip(self.pending.drain(..n)) {
            *slot = byte;
        }
        Ok(n)
    }

    fn set_baud(&mut self, _bits_per_second: u32) -> Result<(), TransportError> {
        Ok(())
    }

    fn clear_input(&mut self) -> Result<(), TransportError> {
        self.pending.clear();
        Ok(())
    }

    fn delay(&mut self, _duration: Duration) {}
}

#[divan::bench]
fn coordinated_update(bencher: divan::Bencher) {
    let mut network = Network::init(
        InstantBoards::new(),
        &NetworkConfig::NURSE,
        Timing::default(),
    )
    .expect("init");
    let load = |c: i32| LoadTrajectory::trapezoidal(c, 20_000.0, 284_000.0).unwrap();
    let mut i = 0;
    bencher.bench_local(|| {
        i += 1;
        network.move_together(&[load(i), load(-i)]).expect("update")
    });
}
