//! The exercise library: the papers' four arm exercises, by stable name.

use core::f64::consts::PI;
use core::fmt;

/// One of the four exercises of the NURSE papers (operation-safety paper, figure 4).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum ExerciseKind {
    /// Trajectory 1, the shoulder: the hand sweeps an arc about the shoulder, elbow angle fixed.
    Shoulder,
    /// Trajectory 2, the elbow: the hand sweeps an arc about the elbow, upper arm fixed.
    Elbow,
    /// Trajectory 3, both joints: the figure eight of `docs/device.md`.
    FigureEight,
    /// Trajectory 4, both joints: a circle about the centre.
    Circle,
}

impl ExerciseKind {
    /// Every exercise, in the papers' order.
    pub const ALL: [ExerciseKind; 4] = [
        ExerciseKind::Shoulder,
        ExerciseKind::Elbow,
        ExerciseKind::FigureEight,
        ExerciseKind::Circle,
    ];

    /// Stable kebab-case name, used on the command line and in stored prescriptions.
    #[must_use]
    pub const fn name(self) -> &'static str {
        match self {
            ExerciseKind::Shoulder => "shoulder",
            ExerciseKind::Elbow => "elbow",
            ExerciseKind::FigureEight => "figure-eight",
            ExerciseKind::Circle => "circle",
        }
    }

    /// The exercise with this name, if any.
    #[must_use]
    pub fn from_name(name: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|k| k.name() == name)
    }

    /// One sentence for the therapist.
    #[must_use]
    pub const fn description(self) -> &'static str {
        match self {
            ExerciseKind::Shoulder => {
                "Trajectory 1 (shoulder): horizontal shoulder flexion and extension, the hand swept out and back on an arc about the shoulder with the elbow held at its angle at the centre."
            }
            ExerciseKind::Elbow => {
                "Trajectory 2 (elbow): elbow flexion and extension, the hand swept out and back on an arc about the elbow with the upper arm still."
            }
            ExerciseKind::FigureEight => {
                "Trajectory 3 (shoulder and elbow): a horizontal figure eight (lemniscate of Gerono) started at its left tip."
            }
            ExerciseKind::Circle => {
                "Trajectory 4 (shoulder and elbow): a counter-clockwise circle about the centre, started at its left point."
            }
        }
    }

    /// Default time for one repetition, s. The figure eight is the papers' 8 s; the sweeps take
    /// 6 s out and back, the circle 8 s per turn.
    #[must_use]
    pub const fn default_period_s(self) -> f64 {
        match self {
            ExerciseKind::Shoulder | ExerciseKind::Elbow => 6.0,
            ExerciseKind::FigureEight | ExerciseKind::Circle => 8.0,
        }
    }

    /// Size at scale 1: the sweep of the arc exercises (rad) or, for the closed curves, the
    /// figure eight's half-width (its half-height is half of it) and the circle's radius (mm).
    #[must_use]
    pub const fn base_size(self) -> f64 {
        match self {
            // +/- 30 degrees about the centre.
            ExerciseKind::Shoulder | ExerciseKind::Elbow => PI / 3.0,
            ExerciseKind::FigureEight => 150.0,
            ExerciseKind::Circle => 100.0,
        }
    }
}

impl fmt::Display for ExerciseKind {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_round_trip_and_are_kebab_case() {
        for kind in ExerciseKind::ALL {
            assert_eq!(ExerciseKind::from_name(kind.name()), Some(kind));
            assert!(
                kind.name()
                    .chars()
                    .all(|c| c.is_ascii_lowercase() || c == '-')
            );
            assert!(!kind.description().is_empty());
        }
        assert_eq!(ExerciseKind::from_name("figure_eight"), None);
    }
}
