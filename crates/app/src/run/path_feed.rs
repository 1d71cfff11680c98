//! The host side of path mode: which path points are due, the set-point each one stands for,
//! and the set-point at any instant of the path the boards are playing (for the supervisor and
//! the log).
//!
//! Point k reaches each board's command position at `epoch + k T` (T, the segment: 32 servo
//! ticks at 60 Hz), the boards moving in a straight joint-space line from one point to the
//! next; the motor follows its command position [`SERVO_LAG_S`] later. So point k is the
//! set-point the motion asks for at `epoch + k T + SERVO_LAG_S`, and F is where the exercise
//! says at each instant rather than a lag behind. The path is known ahead, so nothing is
//! estimated from the replies: the lead is planned, not corrected.

use std::collections::VecDeque;

use nurse_controller::exercise::JointSetpoint;
use nurse_controller::path::{MinimumJerk, TimeLaw};
use nurse_kinematics::JointAngles;

/// How long the motor's position lags its command position on a path at the project's gains,
/// s: what each point is planned ahead by. Short, because the boards' PID (with its integral
/// and derivative terms at Kp 250, Kd 400, Ki 20) follows a ramp of command positions closely.
/// Measured on the simulated device's figure eight (BENCHMARKS.md, "Path mode"): the RMS error
/// at F was least at this lead (0.085 mm, against 0.090 at none, 0.125 at 1 ms, 0.24 at 2 ms).
pub const SERVO_LAG_S: f64 = 0.0005;

/// How long the path takes to merge from where the boards hold into the motion, s. A board's
/// command position at rest can differ from where the motion begins by its position error
/// (a patient's hand pushing, friction after a hold): taken up in one segment, a few counts
/// are a jump of speed far past the acceleration limit (the bus monitor saw 830 deg/s^2 with a
/// patient's hand at 120 Hz); spread over this with a minimum-jerk blend they are nothing.
pub const MERGE_S: f64 = 0.2;

/// The path of one motion, as loaded so far.
#[derive(Debug, Clone)]
pub struct PathFeed {
    segment_s: f64,
    horizon_s: f64,
    /// Run time at which the boards started (predicted until [`PathFeed::started`]).
    epoch_s: f64,
    /// The motion's time at the start: the predicted start, kept when the real one is
    /// measured, so that the motion is sampled on one even grid (the loads before the start
    /// take a few milliseconds; moving the grid by them would skip that much of the motion
    /// between the points loaded before and after, a jump of speed).
    motion_epoch_s: f64,
    started: bool,
    /// Index of the next point to add; point 0 is the origin.
    next: u32,
    /// The set-points sent, each with the run time at which the motor should be on it,
    /// oldest first (the first is the origin).
    sent: VecDeque<(f64, JointSetpoint)>,
    /// The motion has ended: no more points.
    ended: bool,
    /// Where the boards held less where the motion begins, rad: blended out over [`MERGE_S`].
    offset_rad: [f64; 2],
}

impl PathFeed {
    /// A path from `origin` (where both boards' command positions are), with the boards
    /// expected to start at run time `expected_start_s`; points `segment_s` apart are kept
    /// loaded up to `horizon_s` ahead.
    #[must_use]
    pub fn new(
        origin: JointSetpoint,
        expected_start_s: f64,
        segment_s: f64,
        horizon_s: f64,
    ) -> Self {
        Self {
            segment_s,
            horizon_s,
            epoch_s: expected_start_s,
            motion_epoch_s: expected_start_s,
            started: false,
            next: 1,
            sent: VecDeque::from([(expected_start_s + SERVO_LAG_S, origin)]),
            ended: false,
            offset_rad: [0.0; 2],
        }
    }

    /// The time at which the motion should be asked where it begins (point 0).
    #[must_use]
    pub const fn motion_start_s(&self) -> f64 {
        self.motion_epoch_s + SERVO_LAG_S
    }

    /// The motion begins at `start`: the path merges into it from the origin over [`MERGE_S`].
    pub fn merge_from(&mut self, start: &JointSetpoint) {
        let origin = self.sent[0].1.angles;
        self.offset_rad = [
            origin.theta1_rad - start.angles.theta1_rad,
            origin.theta2_rad - start.angles.theta2_rad,
        ];
    }

    /// `setpoint`, the motion's next point, with what is left of the merge added.
    #[must_use]
    pub fn merged(&self, setpoint: JointSetpoint) -> JointSetpoint {
        let t_s = f64::from(self.next) * self.segment_s;
        let law = MinimumJerk::new(MERGE_S).expect("a positive duration");
        let left = if t_s >= MERGE_S {
            0.0
        } else {
            1.0 - law.phase(t_s).s
        };
        if left == 0.0 {
            return setpoint;
        }
        JointSetpoint {
            angles: JointAngles::new(
                setpoint.angles.theta1_rad + self.offset_rad[0] * left,
                setpoint.angles.theta2_rad + self.offset_rad[1] * left,
            ),
            ..setpoint
        }
    }

    /// The time at which the motion should be asked for its next point (on the motion's own
    /// grid, the servo lag ahead), if that point is due to be loaded at run time `now_s`.
    #[must_use]
    pub fn due(&self, now_s: f64) -> Option<f64> {
        let offset_s = f64::from(self.next) * self.segment_s;
        let on_the_boards_s = self.epoch_s + offset_s;
        (!self.ended && on_the_boards_s <= now_s + self.horizon_s)
            .then_some(self.motion_epoch_s + offset_s + SERVO_LAG_S)
    }

    /// Records the next point: `setpoint`, the motion at the time [`PathFeed::due`] gave; the
    /// motors should be on it that long after the boards' start.
    pub fn push(&mut self, setpoint: JointSetpoint) {
        let at = self.epoch_s + f64::from(self.next) * self.segment_s + SERVO_LAG_S;
        self.sent.push_back((at, setpoint));
        self.next += 1;
    }

    /// No more points: the motion has ended (the last point pushed is where it rests).
    pub fn end(&mut self) {
        self.ended = true;
    }

    /// Whether the motion has ended.
    #[must_use]
    pub const fn is_ended(&self) -> bool {
        self.ended
    }

    /// The boards started at run time `epoch_s`: every point moves with the start.
    pub fn started(&mut self, epoch_s: f64) {
        let shift = epoch_s - self.epoch_s;
        for (t, _) in &mut self.sent {
            *t += shift;
        }
        self.epoch_s = epoch_s;
        self.started = true;
    }

    /// Whether the boards were started.
    #[must_use]
    pub const fn is_started(&self) -> bool {
        self.started
    }

    /// When the motor should be on the last point sent, run time.
    #[must_use]
    pub fn last_time_s(&self) -> f64 {
        self.sent.back().map_or(self.epoch_s, |(t, _)| *t)
    }

    /// The set-point the path puts the motors on at run time `t_s`: the straight joint-space
    /// segment between the points either side, as the boards interpolate it. Points before
    /// the segment of `t_s` are dropped (the loop asks for times in order).
    pub fn commanded_at(&mut self, t_s: f64) -> JointSetpoint {
        while self.sent.len() > 2 && self.sent.get(1).is_some_and(|(t, _)| *t <= t_s) {
            self.sent.pop_front();
        }
        let (t0, a) = self.sent[0];
        match self.sent.get(1) {
            Some(&(t1, b)) if t_s > t0 => a.lerp(&b, ((t_s - t0) / (t1 - t0)).min(1.0)),
            _ => a,
        }
    }
}

#[cfg(test)]
mod tests {
    use nurse_kinematics::{JointAngles, Point};

    use super::*;

    fn at(theta1_rad: f64) -> JointSetpoint {
        JointSetpoint {
            f: Point::new(theta1_rad, 0.0),
            angles: JointAngles::new(theta1_rad, 0.0),
            rates_rad_s: [0.0; 2],
        }
    }

    #[test]
    fn points_are_due_up_to_the_horizon_and_move_with_the_start() {
        let mut feed = PathFeed::new(at(0.0), 1.0, 0.02, 0.05);
        let mut asked = Vec::new();
        while let Some(t) = feed.due(1.0) {
            asked.push(t);
            feed.push(at(f64::from(u32::try_from(asked.len()).unwrap())));
        }
        // Points at 1.02 and 1.04 are within 50 ms; 1.06 is not.
        assert_eq!(asked.len(), 2);
        assert!((asked[0] - (1.02 + SERVO_LAG_S)).abs() < 1e-12);
        feed.started(1.001);
        // The next point on the motion's own grid (1.06), not moved by the later start: moving
        // it skipped a millisecond of the motion between the points (a jump of speed).
        assert!((feed.due(1.03).unwrap() - (1.06 + SERVO_LAG_S)).abs() < 1e-12);
        // Half-way between points 1 and 2 (1.031 + lag and 1.041 + lag).
        let sp = feed.commanded_at(1.001 + 0.03 + SERVO_LAG_S);
        assert!((sp.angles.theta1_rad - 1.5).abs() < 1e-9, "{sp:?}");
        // Past the last point: held there.
        assert_eq!(feed.commanded_at(2.0).angles.theta1_rad, 2.0);
        feed.end();
        assert_eq!(feed.due(5.0), None);
        assert!((feed.last_time_s() - (1.041 + SERVO_LAG_S)).abs() < 1e-12);
    }
}
