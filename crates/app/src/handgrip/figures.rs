//! The running figures of a live handgrip stream (`varone live`'s progress lines), kept up as
//! the samples come: the RMS against the prescription so far and over the last seconds, and the
//! exercised joint's range so far.
//!
//! They are the assessment's (`nurse_controller::varone::assess`: angles through the inverse
//! kinematics, a zero-phase low-pass, the error against p(t)), computed on what is new only.
//! A zero-phase filter needs what comes after a sample, so a sample is counted once the
//! filter's padding (three cut-off periods, 0.6 s at 5 Hz) has arrived after it; the filter
//! runs each time over the new samples and that padding on either side. The work per update
//! is the samples since the last one, whatever the length of the stream. Before, every second
//! re-ran the whole assessment over the whole stream on the read loop, which fell behind the
//! 100 Hz stream after about 100 s.

use std::collections::VecDeque;

use nurse_controller::varone::{
    AngleTracker, Butterworth2, ImuSample, MIN_SAMPLES, NEAR_SINGULAR_DEG, PrescribedMotion,
    default_pad, filtfilt,
};
use nurse_kinematics::varone::VaroneGeometry;

/// The figures at one moment.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Figures {
    /// The sensor's time of the newest sample, s from the first.
    pub t_s: f64,
    /// Samples counted in the figures (those whose filtered value is settled).
    pub counted: u64,
    /// RMS of the filtered exercised joint against the prescription, so far, deg.
    pub rms_deg: f64,
    /// The same over the counted samples of the last window, deg.
    pub rolling_rms_deg: f64,
    /// Smallest and largest filtered angle of the exercised joint so far, deg.
    pub min_deg: f64,
    /// See `min_deg`.
    pub max_deg: f64,
}

/// The running figures of one stream.
#[derive(Debug, Clone)]
pub struct LiveFigures {
    motion: PrescribedMotion,
    cutoff_hz: f64,
    window_s: f64,
    tracker: AngleTracker,
    last_angle_rad: Option<f64>,
    /// First and newest time stamp, s, and the number of samples: the mean rate.
    first_t_s: Option<f64>,
    newest_t_s: f64,
    received: usize,
    /// Recent samples, in time order: (t from the first, unwrapped angle, rad). The first
    /// `counted_here` of them are counted already and stay as the filter's history.
    recent: Vec<(f64, f64)>,
    counted_here: usize,
    sum_sq_deg2: f64,
    counted: u64,
    window: VecDeque<(f64, f64)>,
    window_sum_deg2: f64,
    min_rad: f64,
    max_rad: f64,
}

impl LiveFigures {
    /// Figures of `motion`'s joint, filtered at `cutoff_hz`, with a rolling window of
    /// `window_s`.
    #[must_use]
    pub fn new(motion: PrescribedMotion, cutoff_hz: f64, window_s: f64) -> Self {
        Self {
            motion,
            cutoff_hz,
            window_s,
            tracker: AngleTracker::new(VaroneGeometry::PROTOTYPE, NEAR_SINGULAR_DEG),
            last_angle_rad: None,
            first_t_s: None,
            newest_t_s: 0.0,
            received: 0,
            recent: Vec::new(),
            counted_here: 0,
            sum_sq_deg2: 0.0,
            counted: 0,
            window: VecDeque::new(),
            window_sum_deg2: 0.0,
            min_rad: f64::INFINITY,
            max_rad: f64::NEG_INFINITY,
        }
    }

    /// Takes one sample (in the order they arrive). One older than what is counted already
    /// (a frame that came very late) is left to the final assessment.
    pub fn push(&mut self, sample: &ImuSample) {
        let Ok(r) = self.tracker.update(sample.orientation) else {
            return;
        };
        let angle = r.angles.anatomical().to_array()[self.motion.joint.index()];
        let angle = match self.last_angle_rad {
            Some(prev) => {
                let turns = ((prev - angle) / std::f64::consts::TAU).round();
                angle + turns * std::f64::consts::TAU
            }
            None => angle,
        };
        self.last_angle_rad = Some(angle);
        let t0 = *self.first_t_s.get_or_insert(sample.t_s);
        let t_s = sample.t_s - t0;
        if !t_s.is_finite() {
            return;
        }
        self.received += 1;
        self.newest_t_s = self.newest_t_s.max(t_s);
        let at = self.recent.partition_point(|&(t, _)| t < t_s);
        if at < self.counted_here {
            return;
        }
        self.recent.insert(at, (t_s, angle));
    }

    /// Counts the samples that are settled now and returns the figures, or `None` before
    /// there are enough samples to filter.
    pub fn update(&mut self) -> Option<Figures> {
        if self.received < MIN_SAMPLES || self.newest_t_s <= 0.0 {
            return None;
        }
        let rate_hz = (self.received - 1) as f64 / self.newest_t_s;
        let filter = Butterworth2::low_pass(self.cutoff_hz, rate_hz).ok()?;
        let pad = default_pad(self.cutoff_hz, rate_hz);
        let settled_end = self.recent.len().saturating_sub(pad);
        if settled_end > self.counted_here {
            let series: Vec<f64> = self.recent.iter().map(|&(_, a)| a).collect();
            let filtered = filtfilt(&filter, &series, pad);
            let newly: Vec<(f64, f64)> = (self.counted_here..settled_end)
                .map(|i| (self.recent[i].0, filtered[i]))
                .collect();
            for (t_s, value) in newly {
                self.count(t_s, value);
            }
            // Keep a padding of counted samples before the first uncounted one: the next
            // filtering starts from them, as the whole stream's would.
            let drop = settled_end.saturating_sub(pad);
            self.recent.drain(..drop);
            self.counted_here = settled_end - drop;
        }
        (self.counted > 0).then(|| self.figures())
    }

    fn count(&mut self, t_s: f64, filtered_rad: f64) {
        let e = filtered_rad.to_degrees() - self.motion.angle_deg(t_s);
        self.sum_sq_deg2 += e * e;
        self.counted += 1;
        self.window.push_back((t_s, e * e));
        self.window_sum_deg2 += e * e;
        while self
            .window
            .front()
            .is_some_and(|&(t, _)| t < t_s - self.window_s)
        {
            if let Some((_, sq)) = self.window.pop_front() {
                self.window_sum_deg2 -= sq;
            }
        }
        self.min_rad = self.min_rad.min(filtered_rad);
        self.max_rad = self.max_rad.max(filtered_rad);
    }

    fn figures(&self) -> Figures {
        let mean = |sum: f64, n: usize| (sum.max(0.0) / n.max(1) as f64).sqrt();
        Figures {
            t_s: self.newest_t_s,
            counted: self.counted,
            rms_deg: mean(
                self.sum_sq_deg2,
                usize::try_from(self.counted).unwrap_or(usize::MAX),
            ),
            rolling_rms_deg: mean(self.window_sum_deg2, self.window.len()),
            min_deg: self.min_rad.to_degrees(),
            max_deg: self.max_rad.to_degrees(),
        }
    }

    /// How many samples it holds: the filter's padding on either side of what is new, not
    /// the stream.
    #[must_use]
    pub fn held(&self) -> usize {
        self.recent.len() + self.window.len()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nurse_controller::varone::{AssessmentParams, WristJoint, assess};
    use nurse_kinematics::varone::{AnatomicalAngles, Vec3, quaternion};

    /// A 100 Hz stream of a patient who follows the prescription 0.1 s late, 10 % short, with
    /// a 9 Hz tremor of 0.5 deg on top.
    fn stream(seconds: f64) -> Vec<ImuSample> {
        let g = VaroneGeometry::PROTOTYPE;
        let motion = PrescribedMotion::paper(WristJoint::Flexion);
        (0..(seconds * 100.0) as usize)
            .map(|i| {
                let t_s = i as f64 / 100.0;
                let flexion_deg = 0.9 * motion.angle_deg(t_s - 0.1)
                    + 0.5 * (2.0 * std::f64::consts::PI * 9.0 * t_s).sin();
                let a = AnatomicalAngles::new(0.0, 0.0, flexion_deg.to_radians());
                ImuSample {
                    t_s: 12.5 + t_s,
                    orientation: quaternion::from_rotation(&g.forward(a.to_dh()).rotation),
                    rate_rad_s: Vec3::new(0.0, 0.0, 1.0 + 0.5 * (2.0 * t_s).sin()),
                }
            })
            .collect()
    }

    #[test]
    fn the_figures_so_far_are_the_assessments_of_what_has_settled() {
        let motion = PrescribedMotion::paper(WristJoint::Flexion);
        let samples = stream(60.0);
        let mut live = LiveFigures::new(motion, 5.0, 5.0);
        let mut last = None;
        for chunk in samples.chunks(100) {
            for s in chunk {
                live.push(s);
            }
            last = live.update().or(last);
        }
        let live = last.expect("figures");
        let whole = assess(
            &VaroneGeometry::PROTOTYPE,
            &samples,
            &motion,
            &AssessmentParams::DEFAULT,
        )
        .unwrap();
        // Everything but the last padding (0.6 s of 60 s) is counted.
        assert!(live.counted >= 5930, "{}", live.counted);
        let (a, b) = (live.rms_deg, whole.tracking.rms_error_deg);
        assert!((a - b).abs() < 0.01 * b, "live {a} deg, assessment {b} deg");
        let range = whole.range[WristJoint::Flexion.index()];
        assert!((live.min_deg - range.min_rad.to_degrees()).abs() < 0.05);
        assert!((live.max_deg - range.max_rad.to_degrees()).abs() < 0.05);
    }

    /// Issue 29: the figures re-ran the assessment over the whole stream every second. What
    /// they hold now is bounded by the padding and the rolling window, however long the
    /// stream runs.
    #[test]
    fn the_figures_hold_a_window_not_the_stream() {
        let motion = PrescribedMotion::paper(WristJoint::Flexion);
        let mut live = LiveFigures::new(motion, 5.0, 5.0);
        let mut most = 0;
        for chunk in stream(300.0).chunks(100) {
            for s in chunk {
                live.push(s);
            }
            live.update();
            most = most.max(live.held());
        }
        // 5 s of window, and two paddings and a second of new samples at 100 Hz.
        assert!(most <= 500 + 2 * 60 + 100 + 1, "{most} samples held");
    }
}
