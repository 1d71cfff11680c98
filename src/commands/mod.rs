//! One module per subcommand, each with a `run()`.

pub mod estop;
pub mod exercise;
pub mod goto;
pub mod joint;
pub mod kin;
pub mod learn;
pub mod motion;
pub mod patient;
pub mod repeatability;
pub mod session;
pub mod sim;
pub mod status;
pub mod varone;
pub mod workspace;

use nurse_kinematics::{Point, Unreachable};

use crate::failure::Refusal;

/// The refusal for a target point the linkage cannot reach, naming the limit.
pub fn unreachable_point(f: Point, why: Unreachable) -> Refusal {
    Refusal::limit(
        format!("F = ({}, {}) mm is out of reach: {why}", f.x_mm, f.y_mm),
        why.limit_name(),
    )
}

/// Refuses a name a user types as a key (a patient id, a recording name) unless it is 1 to
/// `max_len` letters, digits, `-` or `_`: safe in file names, logs and the shell.
pub fn check_key(what: &str, value: &str, max_len: usize) -> Result<(), Refusal> {
    let ok = !value.is_empty()
        && value.len() <= max_len
        && value
            .chars()
            .all(|c| c.is_ascii_alphanumeric() || c == '-' || c == '_');
    if ok {
        Ok(())
    } else {
        Err(Refusal::new(format!(
            "{what} '{value}' must be 1 to {max_len} letters, digits, '-' or '_'"
        )))
    }
}
