//! The no-progress rule: an arm that does not advance along the path while the robot's help
//! can grow no more (the level's whole share, or what it is once the target waits at the
//! path's end) is held (a patient holding it still against the robot)
//! or caught on something, and more time will not move it. The repetition ends with a smooth
//! stop well before the stall allowance (`docs/assist.md`, "Ending a repetition").

use crate::path::Trajectory;

/// Whether the measured arm advances along the path while the help can grow no more.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub(super) struct ProgressWatch {
    /// While the help has been spent: since when, s, and the pace time of the path point
    /// nearest the arm then (the anchor it must advance from).
    since: Option<(f64, f64)>,
}

impl ProgressWatch {
    /// One cycle at `t_s`, the measured arm nearest the path at pace time `arm_s`, the help
    /// able to grow or not (`help_spent`). The arm advances when the path
    /// point nearest it is at least `advance_mm` beyond the anchor, forward along the path:
    /// then the anchor moves there. Gives how long it has not advanced, s, once that is
    /// `window_s` or more; any cycle whose help could still grow starts the watch anew.
    pub(super) fn observe<T: Trajectory>(
        &mut self,
        path: &T,
        t_s: f64,
        arm_s: f64,
        help_spent: bool,
        advance_mm: f64,
        window_s: f64,
    ) -> Option<f64> {
        if !help_spent {
            self.since = None;
            return None;
        }
        let Some((since_s, anchor_s)) = self.since else {
            self.since = Some((t_s, arm_s));
            return None;
        };
        let advanced = arm_s > anchor_s
            && path.position(arm_s).distance(path.position(anchor_s)) >= advance_mm;
        if advanced {
            self.since = Some((t_s, arm_s));
            return None;
        }
        let held_s = t_s - since_s;
        (held_s >= window_s).then_some(held_s)
    }
}

#[cfg(test)]
mod tests {
    use nurse_kinematics::Point;

    use super::*;
    use crate::path::{Line, MinimumJerk, Timed};

    /// A 200 mm line over 2 s of pace, minimum jerk: about 185 mm per pace second about its
    /// middle.
    fn line() -> Timed<Line, MinimumJerk> {
        Timed::new(
            Line::new(Point::new(0.0, 400.0), Point::new(200.0, 400.0)).unwrap(),
            MinimumJerk::new(2.0).unwrap(),
        )
    }

    /// Watches an arm whose pace time is `arm_s(t)` for `span_s`, the help spent all along; the
    /// first time the rule fires, if it does.
    fn fires(arm_s: impl Fn(f64) -> f64, span_s: f64) -> Option<f64> {
        let path = line();
        let mut watch = ProgressWatch::default();
        (0..=(span_s / 0.02).round() as u32)
            .map(|k| f64::from(k) * 0.02)
            .find(|&t| watch.observe(&path, t, arm_s(t), true, 5.0, 2.0).is_some())
    }

    #[test]
    fn a_still_arm_fires_after_the_window() {
        let at = fires(|_| 1.0, 5.0).expect("a still arm is stopped");
        assert!((at - 2.0).abs() < 0.021, "{at}");
    }

    /// Going back along the path is no progress either.
    #[test]
    fn an_arm_pushed_back_fires_too() {
        let at = fires(|t| 1.0 - 0.05 * t, 5.0).expect("pushed back");
        assert!((at - 2.0).abs() < 0.021, "{at}");
    }

    /// About the line's middle: 0.01 pace s per second is under 2 mm/s, under 4 mm in the
    /// window (it fires); 0.04 is over 7 mm/s, over 14 mm in each window (it does not).
    #[test]
    fn a_slow_arm_is_progress_a_crawl_is_not() {
        assert!(fires(|t| 0.9 + 0.01 * t, 5.0).is_some());
        assert_eq!(fires(|t| 0.9 + 0.04 * t, 5.0), None);
    }

    /// Help that could still grow starts the watch anew.
    #[test]
    fn help_that_could_grow_resets_the_watch() {
        let path = line();
        let mut watch = ProgressWatch::default();
        for k in 0..500 {
            let t = f64::from(k) * 0.02;
            // Spent for 1.5 s out of every 1.6 s: never the 2 s the rule waits.
            let spent = (t % 1.6) < 1.5;
            assert_eq!(watch.observe(&path, t, 1.0, spent, 5.0, 2.0), None, "{t}");
        }
    }
}
