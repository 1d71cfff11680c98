//! The hand's figures of a session (F measured over the exercise): its mean and peak speed and
//! the smoothness of its speed profile, SPARC, recorded with the session for the clinic
//! (`docs/clinic.md`). The figures are the controller's analysis functions' (`SpeedStats`,
//! `speed_profile`, `sparc`), as the therapist's history charts compute them from the log.
//!
//! SPARC's direct DFT (`analysis::sparc`) costs the samples times the bins below its 10 Hz
//! ceiling, and the bins grow with the samples too (the profile is padded 16-fold): for 8,192
//! samples at 50 Hz (2.7 min) about 2 x 10^8 complex products, a fraction of a second at the
//! end of a session; for half an hour, 4 x 10^10, minutes on the device. So the trace keeps at
//! most [`MAX_SPARC_SAMPLES`] points (16 bytes each), and a longer exercise's SPARC is left out:
//! its speeds are still taken over the whole of it, in constant memory.

use nurse_controller::analysis::{SparcParams, SpeedStats, sparc, speed_profile};
use nurse_kinematics::Point;
use nurse_store::HandFigures;

/// The longest speed profile whose SPARC is taken at a session's end: 2.7 minutes at 50 Hz
/// (a power of two: the padded length, and so the cost, steps at each one).
pub const MAX_SPARC_SAMPLES: usize = 8192;

/// The measured F of each exercise cycle, in order.
#[derive(Debug, Clone)]
pub struct HandTrace {
    points: Vec<Point>,
    rate_hz: f64,
    path_mm: f64,
    peak_mm_s: f64,
    last: Option<Point>,
    samples: usize,
}

impl HandTrace {
    /// A trace of cycles `cycle_s` apart.
    #[must_use]
    pub fn new(cycle_s: f64) -> Self {
        Self {
            points: Vec::new(),
            rate_hz: 1.0 / cycle_s,
            path_mm: 0.0,
            peak_mm_s: 0.0,
            last: None,
            samples: 0,
        }
    }

    /// Adds the hand's measured position of one cycle (a position that is not finite, a
    /// reading lost, is left out).
    pub fn push(&mut self, measured: Point) {
        if !(measured.x_mm.is_finite() && measured.y_mm.is_finite()) {
            return;
        }
        if let Some(last) = self.last {
            let step_mm = last.distance(measured);
            self.path_mm += step_mm;
            self.peak_mm_s = self.peak_mm_s.max(step_mm * self.rate_hz);
        }
        self.last = Some(measured);
        self.samples += 1;
        if self.samples <= MAX_SPARC_SAMPLES + 1 {
            self.points.push(measured);
        } else if !self.points.is_empty() {
            // Too long for SPARC: only the running speeds are kept from here on.
            self.points = Vec::new();
        }
    }

    /// The figures, or `None` for fewer than two samples (a session stopped before its
    /// exercise). SPARC is `None` for a hand that never moved or an exercise longer than
    /// [`MAX_SPARC_SAMPLES`].
    #[must_use]
    pub fn figures(&self) -> Option<HandFigures> {
        if self.samples < 2 {
            return None;
        }
        let long = self.samples > MAX_SPARC_SAMPLES + 1;
        let (mean_speed_mm_s, peak_speed_mm_s) = if long {
            let duration_s = (self.samples - 1) as f64 / self.rate_hz;
            (self.path_mm / duration_s, self.peak_mm_s)
        } else {
            let s = SpeedStats::new(&self.points, self.rate_hz).ok()?;
            (s.mean_mm_s, s.peak_mm_s)
        };
        let sparc = (!long)
            .then(|| {
                speed_profile(&self.points, self.rate_hz)
                    .and_then(|v| sparc(&v, self.rate_hz, &SparcParams::STANDARD))
                    .ok()
                    .map(|s| s.value)
            })
            .flatten();
        Some(HandFigures {
            mean_speed_mm_s,
            peak_speed_mm_s,
            sparc,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const CYCLE_S: f64 = 0.02;

    /// A smooth stroke: 100 mm in 2 s with a minimum-jerk profile, then still.
    fn stroke(t_s: f64) -> Point {
        let u = (t_s / 2.0).clamp(0.0, 1.0);
        let s = u * u * u * (10.0 - 15.0 * u + 6.0 * u * u);
        Point::new(100.0 * s, 0.0)
    }

    #[test]
    fn a_smooth_stroke_has_its_speeds_and_a_bell_shaped_sparc() {
        let mut trace = HandTrace::new(CYCLE_S);
        for k in 0..=150 {
            trace.push(stroke(k as f64 * CYCLE_S));
        }
        let f = trace.figures().unwrap();
        // 100 mm over 3 s; the minimum-jerk peak is 1.875 x 100 mm / 2 s.
        assert!((f.mean_speed_mm_s - 100.0 / 3.0).abs() < 1e-9, "{f:?}");
        assert!((f.peak_speed_mm_s - 93.75).abs() < 0.5, "{f:?}");
        let sparc = f.sparc.unwrap();
        assert!((-1.7..-1.3).contains(&sparc), "{sparc}");
    }

    #[test]
    fn a_tremor_is_less_smooth_and_a_lost_reading_is_left_out() {
        let mut smooth = HandTrace::new(CYCLE_S);
        let mut shaky = HandTrace::new(CYCLE_S);
        for k in 0..=150 {
            let t = k as f64 * CYCLE_S;
            smooth.push(stroke(t));
            shaky.push(stroke(t) + Point::new(0.0, 1.5 * (std::f64::consts::TAU * 3.0 * t).sin()));
            if k == 40 {
                shaky.push(Point::new(f64::NAN, 0.0));
            }
        }
        let (a, b) = (smooth.figures().unwrap(), shaky.figures().unwrap());
        assert!(b.sparc.unwrap() < a.sparc.unwrap() - 0.5, "{a:?} {b:?}");
        // The tremor adds to the stroke's speed.
        assert!(b.peak_speed_mm_s > a.peak_speed_mm_s, "{a:?} {b:?}");
        assert!(b.mean_speed_mm_s.is_finite());
    }

    #[test]
    fn too_few_samples_give_none_and_too_many_no_sparc() {
        let mut trace = HandTrace::new(CYCLE_S);
        assert_eq!(trace.figures(), None);
        trace.push(Point::new(0.0, 0.0));
        assert_eq!(trace.figures(), None);
        let mut long = HandTrace::new(CYCLE_S);
        for k in 0..MAX_SPARC_SAMPLES + 10 {
            // 1 mm per cycle: 50 mm/s throughout.
            long.push(Point::new(k as f64, 0.0));
        }
        let f = long.figures().unwrap();
        assert_eq!(f.sparc, None);
        assert!((f.mean_speed_mm_s - 50.0).abs() < 1e-9 && (f.peak_speed_mm_s - 50.0).abs() < 1e-9);
    }
}
