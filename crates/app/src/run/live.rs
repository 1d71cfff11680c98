//! The run as it happens, for whoever watches it live (the interface's patient view): a
//! [`LiveSink`] is handed the session's start and one [`LiveSample`] per control cycle, from
//! the run loop's thread, right after the cycle is logged.
//!
//! A sink must never block the loop: it drops what its readers cannot take (the interface's
//! sink is a broadcast channel whose slow readers lose the oldest frames).

use nurse_controller::exercise::CheckedExercise;
use serde::Serialize;

/// Points of the path in [`RunStarted::path_mm`] and in an exercise's preview.
pub const PATH_POINTS: usize = 240;

/// Which motion of a session a sample belongs to.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Phase {
    /// The straight line from where F was to the exercise's start.
    Approach,
    /// The exercise itself.
    Exercise,
}

/// One control cycle as a live view shows it.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct LiveSample {
    /// Run time of the cycle, s: the `t_s` of the log's `/end_effector` message of that cycle.
    pub t_s: f64,
    /// Time since the exercise started, s (0 during the approach).
    pub exercise_t_s: f64,
    /// Approach or exercise.
    pub phase: Phase,
    /// The commanded F (the target), mm.
    pub target_mm: [f64; 2],
    /// F from the measured motor angles (the hand), mm.
    pub measured_mm: [f64; 2],
    /// The repetition under way, from 1 (0 during the approach).
    pub repetition: u32,
    /// When the sample was handed over, ms since the Unix epoch on this machine's clock: a
    /// viewer on the same machine measures its delay with it.
    pub wall_ms: f64,
    /// In a 5-DoF session, the wrist's latest sample (`/varone/joints`); none before the
    /// exercise's first wrist sample and without VARONE.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub wrist: Option<LiveWrist>,
}

/// The wrist on VARONE as a live view shows it: the latest `/varone/joints` record.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct LiveWrist {
    /// Run time of the wrist's sample, s (at most one control cycle behind the NURSE sample's).
    pub t_s: f64,
    /// The exercised joint (`pronosupination`, `deviation`, `flexion`).
    pub joint: &'static str,
    /// Anatomical angles `[pronosupination, deviation, flexion]`, deg (0 neutral).
    pub angles_deg: [f64; 3],
    /// The exercised joint's prescribed angle now, deg.
    pub prescribed_deg: f64,
}

/// What a live view needs to know when a session starts moving.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct RunStarted {
    /// The session's number in the history.
    pub session: i64,
    /// Exercise name.
    pub exercise: String,
    /// The patient, if any.
    pub patient: Option<String>,
    /// How long the exercise lasts (all repetitions, without the approach), s.
    pub planned_s: f64,
    /// Repetitions.
    pub repetitions: u32,
    /// The path of F over the whole exercise, [`PATH_POINTS`] points, mm.
    pub path_mm: Vec<[f64; 2]>,
    /// The run's MCAP log.
    pub log: Option<String>,
}

/// Whoever watches a run live. Called from the run loop's thread: must return at once.
pub trait LiveSink: Send + Sync {
    /// The session has started; the approach follows.
    fn started(&self, run: &RunStarted);
    /// One control cycle.
    fn sample(&self, sample: &LiveSample);
}

/// A live view of one session: the sink and how the exercise divides into repetitions.
#[derive(Clone, Copy)]
pub struct LiveRun<'a> {
    /// Where the samples go.
    pub sink: &'a dyn LiveSink,
    /// Repetitions in the exercise (1 if not known).
    pub repetitions: u32,
    /// The viewer's own emergency stop: pressing it stops the run (besides the data folder's
    /// emergency-stop file, Ctrl-C and `nurse-ctl estop`).
    pub stop: &'a crate::stop::EmergencyStop,
}

/// `PATH_POINTS` points of F along `play`, evenly spaced in time, start and end included,
/// to the micrometre.
#[must_use]
pub fn path_points(play: &CheckedExercise) -> Vec<[f64; 2]> {
    let duration_s = play.duration_s();
    (0..PATH_POINTS)
        .filter_map(|i| {
            let t_s = duration_s * i as f64 / (PATH_POINTS - 1) as f64;
            play.setpoint(t_s)
                .ok()
                .map(|sp| [round_to_um(sp.f.x_mm), round_to_um(sp.f.y_mm)])
        })
        .collect()
}

/// `mm` to the nearest micrometre (a drawn path needs no more; the JSON is a third as long).
fn round_to_um(mm: f64) -> f64 {
    (mm * 1e3).round() / 1e3
}

/// The repetition under way `exercise_t_s` into an exercise of `repetitions` lasting
/// `duration_s`, from 1, at most `repetitions`.
#[must_use]
pub fn repetition_at(exercise_t_s: f64, duration_s: f64, repetitions: u32) -> u32 {
    let n = repetitions.max(1);
    if duration_s.is_nan() || duration_s <= 0.0 {
        return 1;
    }
    let done = (exercise_t_s.max(0.0) / duration_s * f64::from(n)).floor();
    // Rounds down; clamped to the last repetition at and after the end.
    (done as u32).saturating_add(1).min(n)
}

/// Now in ms since the Unix epoch.
#[must_use]
pub fn wall_ms() -> f64 {
    std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0.0, |d| d.as_secs_f64() * 1e3)
}

#[cfg(test)]
mod tests {
    use super::repetition_at;

    #[test]
    fn repetitions_count_from_one_and_stop_at_the_last() {
        assert_eq!(repetition_at(0.0, 30.0, 3), 1);
        assert_eq!(repetition_at(9.99, 30.0, 3), 1);
        assert_eq!(repetition_at(10.0, 30.0, 3), 2);
        assert_eq!(repetition_at(29.9, 30.0, 3), 3);
        assert_eq!(repetition_at(31.0, 30.0, 3), 3);
        assert_eq!(repetition_at(5.0, 0.0, 3), 1);
        assert_eq!(repetition_at(-1.0, 10.0, 0), 1);
    }
}
