//! Seeded Gaussian noise for the simulated IMU: the workspace's seeded generator (SplitMix64)
//! for the bits, Box-Muller for the shape; the same on every platform, so a seeded run is
//! repeatable bit for bit.

use rand_core::{Rng, SeedableRng};
use rand_xoshiro::SplitMix64;

/// A seeded source of standard normal numbers.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Gaussian {
    rng: SplitMix64,
    spare: Option<f64>,
}

impl Gaussian {
    pub(crate) fn new(seed: u64) -> Self {
        Self {
            rng: SplitMix64::seed_from_u64(seed),
            spare: None,
        }
    }

    /// Uniform in (0, 1]: the top 53 bits, shifted off zero so the logarithm is finite.
    fn uniform(&mut self) -> f64 {
        ((self.rng.next_u64() >> 11) as f64 + 1.0) / (1u64 << 53) as f64
    }

    /// One standard normal number.
    pub(crate) fn next(&mut self) -> f64 {
        if let Some(v) = self.spare.take() {
            return v;
        }
        let (u1, u2) = (self.uniform(), self.uniform());
        let r = (-2.0 * libm::log(u1)).sqrt();
        let phi = std::f64::consts::TAU * u2;
        self.spare = Some(r * libm::sin(phi));
        r * libm::cos(phi)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn seeded_and_standard() {
        let mut a = Gaussian::new(7);
        let mut b = Gaussian::new(7);
        let xs: Vec<f64> = (0..20_000).map(|_| a.next()).collect();
        assert!(xs.iter().all(|x| *x == b.next()));
        let mean = xs.iter().sum::<f64>() / xs.len() as f64;
        let var = xs.iter().map(|x| (x - mean) * (x - mean)).sum::<f64>() / xs.len() as f64;
        assert!(
            mean.abs() < 0.03 && (var - 1.0).abs() < 0.05,
            "{mean} {var}"
        );
    }
}
