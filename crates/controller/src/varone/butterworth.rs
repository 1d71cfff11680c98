//! The low-pass filter of the assessment. The VARONE paper says only that "a lower pass
//! filter" was applied; this project uses a second-order Butterworth (maximally flat, no
//! overshoot to speak of on a step), designed by the bilinear transform with the cut-off
//! pre-warped so that the -3 dB point is where it is asked to be.
//!
//! On a live stream [`Butterworth2`] runs causally (delay about 1 / (2 pi fc) s at low
//! frequency). Offline, [`filtfilt`] runs it forwards and backwards: zero phase, so the
//! filtered angle is not late against the prescribed motion and the tracking error is not
//! inflated by the filter itself; the double pass squares the magnitude response (-6 dB at
//! the cut-off, fourth-order roll-off beyond).

use super::error::VaroneError;

/// A second-order Butterworth low-pass section, direct form I.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Butterworth2 {
    b: [f64; 3],
    a: [f64; 2],
    x: [f64; 2],
    y: [f64; 2],
}

impl Butterworth2 {
    /// A low-pass at `cutoff_hz` for samples at `rate_hz`, its state at rest at 0.
    ///
    /// # Errors
    /// [`VaroneError::BadParameter`] unless `0 < cutoff_hz < rate_hz / 2` (the Nyquist
    /// limit) and both are finite.
    pub fn low_pass(cutoff_hz: f64, rate_hz: f64) -> Result<Self, VaroneError> {
        if !(rate_hz.is_finite() && rate_hz > 0.0) {
            return Err(VaroneError::BadParameter {
                what: "filter sample rate (Hz)",
                value: rate_hz,
            });
        }
        if !(cutoff_hz.is_finite() && cutoff_hz > 0.0 && cutoff_hz < 0.5 * rate_hz) {
            return Err(VaroneError::BadParameter {
                what: "filter cut-off (Hz), which must be below half the sample rate",
                value: cutoff_hz,
            });
        }
        let k = libm::tan(core::f64::consts::PI * cutoff_hz / rate_hz);
        let sqrt2 = core::f64::consts::SQRT_2;
        let norm = 1.0 / (1.0 + sqrt2 * k + k * k);
        let b0 = k * k * norm;
        Ok(Self {
            b: [b0, 2.0 * b0, b0],
            a: [2.0 * (k * k - 1.0) * norm, (1.0 - sqrt2 * k + k * k) * norm],
            x: [0.0; 2],
            y: [0.0; 2],
        })
    }

    /// Sets the state as if `value` had been the input forever (the output is then `value`:
    /// the DC gain is 1), so a stream that starts away from 0 does not ring.
    pub fn settle(&mut self, value: f64) {
        self.x = [value; 2];
        self.y = [value; 2];
    }

    /// Filters one sample.
    pub fn step(&mut self, x: f64) -> f64 {
        let y = self.b[0] * x + self.b[1] * self.x[0] + self.b[2] * self.x[1]
            - self.a[0] * self.y[0]
            - self.a[1] * self.y[1];
        self.x = [x, self.x[0]];
        self.y = [y, self.y[0]];
        y
    }
}

/// Zero-phase filtering of `signal` by `filter` run forwards then backwards. The ends are
/// padded with the signal's odd reflection (three cut-off periods or the whole signal,
/// whichever is shorter) and the filter settled on the padded start, so that neither end
/// starts from a jump.
#[cfg(feature = "alloc")]
#[must_use]
pub fn filtfilt(filter: &Butterworth2, signal: &[f64], pad: usize) -> alloc::vec::Vec<f64> {
    use alloc::vec::Vec;
    let n = signal.len();
    if n < 2 {
        return signal.to_vec();
    }
    let pad = pad.min(n - 1);
    let (first, last) = (signal[0], signal[n - 1]);
    let mut padded = Vec::with_capacity(n + 2 * pad);
    padded.extend((1..=pad).rev().map(|i| 2.0 * first - signal[i]));
    padded.extend_from_slice(signal);
    padded.extend((1..=pad).map(|i| 2.0 * last - signal[n - 1 - i]));

    let mut f = *filter;
    f.settle(padded[0]);
    for v in &mut padded {
        *v = f.step(*v);
    }
    let mut b = *filter;
    b.settle(padded[padded.len() - 1]);
    for v in padded.iter_mut().rev() {
        *v = b.step(*v);
    }
    padded[pad..pad + n].to_vec()
}

/// The padding [`filtfilt`] uses for a cut-off: three of its periods, in samples.
#[must_use]
pub fn default_pad(cutoff_hz: f64, rate_hz: f64) -> usize {
    libm::ceil(3.0 * rate_hz / cutoff_hz) as usize
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Amplitude of the steady-state response to a sine at `f_hz`.
    fn gain(f_hz: f64, cutoff_hz: f64, rate_hz: f64) -> f64 {
        let mut bw = Butterworth2::low_pass(cutoff_hz, rate_hz).unwrap();
        let mut peak: f64 = 0.0;
        for i in 0..20_000 {
            let t = i as f64 / rate_hz;
            let y = bw.step(libm::sin(core::f64::consts::TAU * f_hz * t));
            if i > 10_000 {
                peak = peak.max(y.abs());
            }
        }
        peak
    }

    #[test]
    fn minus_three_db_at_the_cut_off_flat_below_steep_above() {
        let g = gain(5.0, 5.0, 100.0);
        assert!((g - core::f64::consts::FRAC_1_SQRT_2).abs() < 2e-3, "{g}");
        assert!((gain(0.3, 5.0, 100.0) - 1.0).abs() < 1e-3);
        // Two octaves up: -24 dB for a second-order section, about 0.0625.
        assert!(gain(20.0, 5.0, 100.0) < 0.08);
    }

    #[test]
    fn settled_on_a_constant_it_stays_there() {
        let mut bw = Butterworth2::low_pass(5.0, 100.0).unwrap();
        bw.settle(30.0);
        for _ in 0..10 {
            assert!((bw.step(30.0) - 30.0).abs() < 1e-12);
        }
    }

    #[test]
    fn refuses_a_cut_off_at_or_above_nyquist() {
        assert!(Butterworth2::low_pass(50.0, 100.0).is_err());
        assert!(Butterworth2::low_pass(0.0, 100.0).is_err());
        assert!(Butterworth2::low_pass(5.0, f64::NAN).is_err());
    }

    #[test]
    fn zero_phase_keeps_a_slow_cosine_in_time_and_removes_tremor() {
        let rate = 100.0;
        let bw = Butterworth2::low_pass(5.0, rate).unwrap();
        let n = 1000;
        let clean: alloc::vec::Vec<f64> = (0..n)
            .map(|i| 30.0 * libm::cos(2.0 * i as f64 / rate))
            .collect();
        let noisy: alloc::vec::Vec<f64> = clean
            .iter()
            .enumerate()
            .map(|(i, c)| c + 2.0 * libm::sin(core::f64::consts::TAU * 10.0 * i as f64 / rate))
            .collect();
        let out = filtfilt(&bw, &noisy, default_pad(5.0, rate));
        let error: alloc::vec::Vec<f64> =
            out.iter().zip(&clean).map(|(a, b)| (a - b).abs()).collect();
        let worst = |e: &[f64]| e.iter().copied().fold(0.0, f64::max);
        // 10 Hz tremor of 2 deg is cut to 2 / 17 ~ 0.12 deg (gain 1 / sqrt(17), twice); no lag.
        let inner = worst(&error[100..900]);
        assert!(inner < 0.15, "{inner}");
        // The odd reflection pins each end to its own (noisy) sample: at most the tremor there.
        assert!(worst(&error) < 2.0);
    }
}
