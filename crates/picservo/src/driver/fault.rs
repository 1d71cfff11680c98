//! A [`Transport`] that damages the bytes crossing it, on purpose and reproducibly: the test
//! double for the driver's resilience (dropped, corrupted, duplicated and delayed bytes, a
//! link that goes silent).

use std::time::Duration;

use rand_core::{Rng, SeedableRng};
use rand_xoshiro::SplitMix64;

use super::transport::{Clock, Transport, TransportError};

/// Chances, per byte, of each kind of damage, and an optional moment the link goes silent.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Faults {
    /// A byte vanishes.
    pub drop: f64,
    /// A byte has one bit flipped.
    pub corrupt: f64,
    /// A byte arrives twice.
    pub duplicate: f64,
    /// A read waits this much longer before it returns what arrived.
    pub delay: Duration,
    /// And up to this much more, drawn anew for every read: a USB adapter's latency, which
    /// varies from one transfer to the next.
    pub jitter: Duration,
    /// From this time on (the link's clock), nothing gets through either way: a pulled cable.
    pub silent_after: Option<Duration>,
}

impl Faults {
    /// No damage at all.
    pub const NONE: Faults = Faults {
        drop: 0.0,
        corrupt: 0.0,
        duplicate: 0.0,
        delay: Duration::ZERO,
        jitter: Duration::ZERO,
        silent_after: None,
    };
}

/// The damage itself, with no link attached: what a byte becomes on its way, drawn from a
/// seeded generator so that a failing run can be replayed exactly. [`FaultInjector`] puts it
/// in front of any transport; the simulated device applies it on its own wire.
#[derive(Debug, Clone)]
pub struct LineNoise {
    faults: Faults,
    rng: SplitMix64,
    /// Bytes damaged so far (dropped, corrupted or duplicated).
    damaged: u64,
}

impl LineNoise {
    /// `faults`, the damage drawn from `seed`.
    #[must_use]
    pub fn new(faults: Faults, seed: u64) -> Self {
        Self {
            faults,
            // The seed is mixed with SplitMix64's own increment, as it always was, so the
            // seeds in RELIABILITY.md replay the same damage.
            rng: SplitMix64::seed_from_u64(seed ^ 0x9E37_79B9_7F4A_7C15),
            damaged: 0,
        }
    }

    /// The damage it does.
    #[must_use]
    pub const fn faults(&self) -> &Faults {
        &self.faults
    }

    /// How many bytes have been damaged so far.
    #[must_use]
    pub const fn damaged(&self) -> u64 {
        self.damaged
    }

    /// Changes the damage from now on (to pull the cable mid-run, say).
    pub fn set_faults(&mut self, faults: Faults) {
        self.faults = faults;
    }

    /// Whether the link is silent at `now` on its clock.
    #[must_use]
    pub fn silent_at(&self, now: Duration) -> bool {
        self.faults.silent_after.is_some_and(|t| now >= t)
    }

    /// How much longer the next read waits: [`Faults::delay`], plus a draw of up to
    /// [`Faults::jitter`] (drawn only where there is jitter, so that the damage of a seed
    /// without it stays as it was).
    pub fn read_delay(&mut self) -> Duration {
        let jitter = self.faults.jitter;
        if jitter.is_zero() {
            self.faults.delay
        } else {
            self.faults.delay + jitter.mul_f64(self.next_unit())
        }
    }

    /// Whether reads return their bytes late: then a reply's arrival no longer tells when
    /// its board sampled it.
    #[must_use]
    pub fn delays_reads(&self) -> bool {
        !(self.faults.delay.is_zero() && self.faults.jitter.is_zero())
    }

    /// Uniform in [0, 1): the generator's top 53 bits as a fraction.
    fn next_unit(&mut self) -> f64 {
        (self.rng.next_u64() >> 11) as f64 / (1u64 << 53) as f64
    }

    /// `bytes` as they come out of the damaged link.
    pub fn damage(&mut self, bytes: &[u8]) -> Vec<u8> {
        let mut out = Vec::with_capacity(bytes.len() + 2);
        for &byte in bytes {
            if self.next_unit() < self.faults.drop {
                self.damaged += 1;
                continue;
            }
            let mut b = byte;
            if self.next_unit() < self.faults.corrupt {
                self.damaged += 1;
                b ^= 1 << (self.next_unit() * 8.0) as u32;
            }
            out.push(b);
            if self.next_unit() < self.faults.duplicate {
                self.damaged += 1;
                out.push(b);
            }
        }
        out
    }

    /// Damages the `n` bytes a read put at the start of `buf` in place; returns how many the
    /// read returns now. A duplicated byte may not fit: the buffer bounds what one read
    /// returns.
    pub fn damage_read(&mut self, buf: &mut [u8], n: usize) -> usize {
        let damaged = self.damage(&buf[..n]);
        let len = damaged.len().min(buf.len());
        buf[..len].copy_from_slice(&damaged[..len]);
        len
    }
}

/// Wraps `inner`, damaging bytes in both directions as a [`LineNoise`] says.
pub struct FaultInjector<T: Transport + Clock> {
    inner: T,
    noise: LineNoise,
}

impl<T: Transport + Clock> FaultInjector<T> {
    /// `inner` behind `faults`, the damage drawn from `seed`.
    pub fn new(inner: T, faults: Faults, seed: u64) -> Self {
        Self {
            inner,
            noise: LineNoise::new(faults, seed),
        }
    }

    /// The undamaged link.
    pub const fn inner(&self) -> &T {
        &self.inner
    }

    /// The undamaged link, mutably.
    pub fn inner_mut(&mut self) -> &mut T {
        &mut self.inner
    }

    /// How many bytes have been damaged so far.
    #[must_use]
    pub const fn damaged(&self) -> u64 {
        self.noise.damaged()
    }

    /// Changes the damage from now on (to pull the cable mid-run, say).
    pub fn set_faults(&mut self, faults: Faults) {
        self.noise.set_faults(faults);
    }
}

impl<T: Transport + Clock> Transport for FaultInjector<T> {
    fn write_all(&mut self, bytes: &[u8]) -> Result<(), TransportError> {
        if self.noise.silent_at(self.inner.now()) {
            return Ok(());
        }
        let damaged = self.noise.damage(bytes);
        self.inner.write_all(&damaged)
    }

    fn read(&mut self, buf: &mut [u8], timeout: Duration) -> Result<usize, TransportError> {
        let delay = self.noise.read_delay();
        if !delay.is_zero() {
            self.inner.delay(delay);
        }
        if self.noise.silent_at(self.inner.now()) {
            self.inner.delay(timeout);
            return Ok(0);
        }
        let n = self.inner.read(buf, timeout)?;
        Ok(self.noise.damage_read(buf, n))
    }
    fn set_baud(&mut self, bits_per_second: u32) -> Result<(), TransportError> {
        self.inner.set_baud(bits_per_second)
    }

    fn clear_input(&mut self) -> Result<(), TransportError> {
        self.inner.clear_input()
    }

    fn delay(&mut self, duration: Duration) {
        self.inner.delay(duration);
    }
}

impl<T: Transport + Clock> Clock for FaultInjector<T> {
    fn now(&self) -> Duration {
        self.inner.now()
    }

    /// A delayed read returns its bytes late: the arrival no longer tells the sample instant.
    fn timing_exact(&self) -> bool {
        self.inner.timing_exact() && !self.noise.delays_reads()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn jitter_draws_each_read_delay_within_its_bound_and_repeats_by_seed() {
        let faults = Faults {
            delay: Duration::from_millis(1),
            jitter: Duration::from_millis(2),
            ..Faults::NONE
        };
        let draws = |seed| {
            let mut noise = LineNoise::new(faults, seed);
            (0..1000).map(|_| noise.read_delay()).collect::<Vec<_>>()
        };
        let delays = draws(7);
        assert_eq!(delays, draws(7));
        assert_ne!(delays, draws(8));
        for d in &delays {
            assert!(
                (Duration::from_millis(1)..Duration::from_millis(3)).contains(d),
                "{d:?}"
            );
        }
        let spread = delays
            .iter()
            .max()
            .unwrap()
            .saturating_sub(*delays.iter().min().unwrap());
        assert!(spread > Duration::from_micros(1900), "{spread:?}");
    }

    #[test]
    fn without_jitter_a_read_delay_draws_nothing_so_a_seed_damages_as_before() {
        let faults = Faults {
            corrupt: 0.5,
            delay: Duration::from_millis(3),
            ..Faults::NONE
        };
        let mut with_reads = LineNoise::new(faults, 11);
        let mut without = LineNoise::new(faults, 11);
        assert_eq!(with_reads.read_delay(), Duration::from_millis(3));
        assert_eq!(with_reads.damage(&[0u8; 64]), without.damage(&[0u8; 64]));
        assert!(with_reads.delays_reads());
        assert!(!LineNoise::new(Faults::NONE, 1).delays_reads());
    }
}
