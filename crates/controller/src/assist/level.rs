//! The one number of an exercise's assistance: `--assist LEVEL`.

use core::fmt;
use core::str::FromStr;

/// How much the robot does, in percent: 100 passive guidance (the robot carries the arm along
/// the path at the prescribed pace, today's exercises), 1 to 99 active-assisted (the patient
/// leads; the robot helps along the path with up to this share of `assist_force_n` when they
/// fall behind), 0 active (no help: only the channel's walls), -1 to -100 resistive (the robot
/// opposes the motion along the path with up to this share of `assist_force_n`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub struct AssistLevel(i8);

/// Why a level was refused.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum LevelError {
    /// Not a whole number.
    NotANumber,
    /// Outside -100 ..= 100 (the value, saturated to the `i32` range).
    OutOfRange(i32),
}

impl fmt::Display for LevelError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            LevelError::NotANumber => write!(
                f,
                "the assist level must be a whole number from -100 to 100 (100 passive, 0 active, negative resistive)"
            ),
            LevelError::OutOfRange(v) => write!(
                f,
                "assist level {v} is outside -100 ..= 100: use 100 for passive guidance, 0 for active, a negative level to resist"
            ),
        }
    }
}

impl core::error::Error for LevelError {}

impl AssistLevel {
    /// 100: the robot carries the arm (path mode, unchanged).
    pub const PASSIVE: Self = Self(100);
    /// 0: the patient moves alone inside the channel.
    pub const ACTIVE: Self = Self(0);
    /// The most resistive level.
    pub const MOST_RESISTIVE: Self = Self(-100);

    /// A level from a percentage.
    ///
    /// # Errors
    /// [`LevelError::OutOfRange`] outside -100 ..= 100.
    pub const fn new(percent: i32) -> Result<Self, LevelError> {
        if percent >= -100 && percent <= 100 {
            Ok(Self(percent as i8))
        } else {
            Err(LevelError::OutOfRange(percent))
        }
    }

    /// The level, percent.
    #[must_use]
    pub const fn percent(self) -> i8 {
        self.0
    }

    /// Whether this is passive guidance (the exercise's own path, no interaction law).
    #[must_use]
    pub const fn is_passive(self) -> bool {
        self.0 == 100
    }

    /// The share of `assist_force_n` the robot may add along the path: level / 100 from 0 to
    /// 99, 0 when resistive.
    #[must_use]
    pub fn help_share(self) -> f64 {
        f64::from(self.0.max(0)) / 100.0
    }

    /// The share of `assist_force_n` the robot opposes the motion with: -level / 100 when
    /// resistive, 0 otherwise.
    #[must_use]
    pub fn resistance_share(self) -> f64 {
        f64::from((-i16::from(self.0)).max(0)) / 100.0
    }

    /// The level `steps` steps of `step` percent away, held within -100 ..= 100.
    #[must_use]
    pub fn stepped(self, steps: i32, step: u8) -> Self {
        let v = (i32::from(self.0) + steps * i32::from(step)).clamp(-100, 100);
        Self(v as i8)
    }
}

impl Default for AssistLevel {
    /// Passive, as every exercise was before assistance existed.
    fn default() -> Self {
        Self::PASSIVE
    }
}

impl fmt::Display for AssistLevel {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}", self.0)
    }
}

impl FromStr for AssistLevel {
    type Err = LevelError;

    fn from_str(s: &str) -> Result<Self, LevelError> {
        let s = s.trim();
        let digits = s.strip_prefix(['-', '+']).unwrap_or(s);
        if digits.is_empty() || !digits.bytes().all(|b| b.is_ascii_digit()) {
            return Err(LevelError::NotANumber);
        }
        // Long numbers saturate: the error says the value is out of range, not malformed.
        let value = s.parse::<i32>().unwrap_or(if s.starts_with('-') {
            i32::MIN
        } else {
            i32::MAX
        });
        Self::new(value)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parses_the_range_and_names_what_is_wrong() {
        assert_eq!("100".parse(), Ok(AssistLevel::PASSIVE));
        assert_eq!(" 0 ".parse(), Ok(AssistLevel::ACTIVE));
        assert_eq!("-100".parse(), Ok(AssistLevel::MOST_RESISTIVE));
        assert_eq!(
            "+40".parse::<AssistLevel>().map(AssistLevel::percent),
            Ok(40)
        );
        assert_eq!(
            "101".parse::<AssistLevel>(),
            Err(LevelError::OutOfRange(101))
        );
        assert_eq!(
            "-101".parse::<AssistLevel>(),
            Err(LevelError::OutOfRange(-101))
        );
        assert_eq!(
            "99999999999".parse::<AssistLevel>(),
            Err(LevelError::OutOfRange(i32::MAX))
        );
        for bad in ["", "-", "4.5", "fifty", "1e2"] {
            assert_eq!(
                bad.parse::<AssistLevel>(),
                Err(LevelError::NotANumber),
                "{bad}"
            );
        }
        let line = LevelError::OutOfRange(150).to_string();
        assert!(
            line.contains("150") && line.contains("-100 ..= 100"),
            "{line}"
        );
    }

    #[test]
    fn shares_split_help_from_resistance() {
        let l = |p| AssistLevel::new(p).unwrap();
        assert_eq!(l(60).help_share(), 0.6);
        assert_eq!(l(60).resistance_share(), 0.0);
        assert_eq!(l(-30).help_share(), 0.0);
        assert_eq!(l(-30).resistance_share(), 0.3);
        assert_eq!(l(-100).resistance_share(), 1.0);
        assert!(AssistLevel::default().is_passive());
        assert_eq!(l(95).stepped(1, 10), AssistLevel::PASSIVE);
        assert_eq!(l(-95).stepped(-1, 10), AssistLevel::MOST_RESISTIVE);
        assert_eq!(l(40).stepped(-1, 10), l(30));
    }
}
