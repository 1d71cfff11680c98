//! Progression: the level adapts to the patient's performance, one step at a time.

use super::law::Outcome;
use super::level::AssistLevel;

/// How one repetition went, as the progression rule reads it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RepetitionResult {
    /// How it ended.
    pub outcome: Outcome,
    /// Its duration over the prescribed one.
    pub time_ratio: f64,
    /// The patient's share of the work (`AssistSummary::patient_work_share`).
    pub patient_work_share: f64,
}

impl RepetitionResult {
    /// Done by the patient: completed, within `time_ratio_ok` of the prescribed time, with at
    /// least `share_ok` of the work their own.
    fn succeeded(&self, rule: &Progression) -> bool {
        self.outcome == Outcome::Completed
            && self.time_ratio <= rule.time_ratio_ok
            && self.patient_work_share >= rule.share_ok
    }

    fn failed(&self) -> bool {
        !matches!(self.outcome, Outcome::Completed)
    }
}

/// The rule: after a session, the assistance falls by one step when the patient did most
/// repetitions themselves, rises by one step when they failed many, and holds otherwise. One
/// step per session at most, so the level never swings by more than a step between sessions;
/// the hold band between the two thresholds keeps it from flipping on a borderline session.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Progression {
    /// The step, percent.
    pub step: u8,
    /// The lowest level the rule goes to (0: active; negative to progress into resistance).
    pub floor: AssistLevel,
    /// The highest level the rule goes to (99: the most assisted interactive level).
    pub ceiling: AssistLevel,
    /// The share of repetitions that must succeed to lower the assistance.
    pub lower_when_succeeded: f64,
    /// The share of repetitions that failed (stopped early) that raises it.
    pub raise_when_failed: f64,
    /// A success is within this many prescribed durations ...
    pub time_ratio_ok: f64,
    /// ... with at least this share of the work the patient's.
    pub share_ok: f64,
}

impl Progression {
    /// Steps of 10, between 0 and 90; lower after 80 % successes, raise after 50 % failures; a
    /// success is complete within 1.25 prescribed durations with 60 % of the work the
    /// patient's.
    pub const DEFAULT: Self = Self {
        step: 10,
        floor: AssistLevel::ACTIVE,
        ceiling: match AssistLevel::new(90) {
            Ok(l) => l,
            Err(_) => AssistLevel::PASSIVE,
        },
        lower_when_succeeded: 0.8,
        raise_when_failed: 0.5,
        time_ratio_ok: 1.25,
        share_ok: 0.6,
    };

    /// The level for the next session after one at `level` with these repetitions.
    #[must_use]
    pub fn next_level(&self, level: AssistLevel, repetitions: &[RepetitionResult]) -> AssistLevel {
        if repetitions.is_empty() {
            return level;
        }
        let n = repetitions.len() as f64;
        let succeeded = repetitions.iter().filter(|r| r.succeeded(self)).count() as f64 / n;
        let failed = repetitions.iter().filter(|r| r.failed()).count() as f64 / n;
        let steps = if failed >= self.raise_when_failed {
            1
        } else if succeeded >= self.lower_when_succeeded {
            -1
        } else {
            0
        };
        level
            .stepped(steps, self.step)
            .clamp(self.floor, self.ceiling)
    }
}

impl Default for Progression {
    fn default() -> Self {
        Self::DEFAULT
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::assist::StopReason;

    fn rep(outcome: Outcome, time_ratio: f64, share: f64) -> RepetitionResult {
        RepetitionResult {
            outcome,
            time_ratio,
            patient_work_share: share,
        }
    }

    const STALLED: Outcome = Outcome::Stopped(StopReason::Stalled { elapsed_s: 16.0 });

    #[test]
    fn success_lowers_failure_raises_a_mixed_session_holds() {
        let rule = Progression::DEFAULT;
        let l = |p| AssistLevel::new(p).unwrap();
        let good = [rep(Outcome::Completed, 1.05, 0.9); 5];
        assert_eq!(rule.next_level(l(50), &good), l(40));
        let bad = [rep(STALLED, 2.0, 0.1); 5];
        assert_eq!(rule.next_level(l(50), &bad), l(60));
        let helped = [rep(Outcome::Completed, 1.1, 0.3); 5];
        assert_eq!(rule.next_level(l(50), &helped), l(50));
        assert_eq!(rule.next_level(l(0), &good), l(0), "floor");
        assert_eq!(rule.next_level(l(90), &bad), l(90), "ceiling");
        assert_eq!(rule.next_level(l(50), &[]), l(50));
    }

    /// A patient whose ability grows steadily over ten sessions sees the level fall, one whose
    /// ability falls sees it rise, and no session moves it more than one step, whatever
    /// happened in it.
    #[test]
    fn ten_sessions_move_at_most_one_step_each() {
        let rule = Progression::DEFAULT;
        // The share of the work a patient of strength s does at level L, a crude monotone
        // stand-in for the simulation: more strength, more share; more help, less.
        let session = |strength_n: f64, level: AssistLevel| {
            let share = (strength_n / (strength_n + 1.0 + 0.05 * f64::from(level.percent())))
                .clamp(0.0, 1.0);
            let completes = strength_n + 0.05 * f64::from(level.percent()) > 1.0;
            let outcome = if completes {
                Outcome::Completed
            } else {
                STALLED
            };
            [rep(outcome, 1.1, share); 5]
        };
        for (from, to, falls) in [(0.5, 10.0, true), (10.0, 0.5, false)] {
            let mut level = AssistLevel::new(if falls { 90 } else { 0 }).unwrap();
            let first = level;
            for k in 0..10 {
                let strength = from + (to - from) * f64::from(k) / 9.0;
                let next = rule.next_level(level, &session(strength, level));
                assert!(
                    (i16::from(next.percent()) - i16::from(level.percent())).abs()
                        <= i16::from(rule.step)
                );
                level = next;
            }
            if falls {
                assert!(level < first, "{level}");
            } else {
                assert!(level > first, "{level}");
            }
        }
    }
}
