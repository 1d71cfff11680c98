//! What a user asks of VARONE for one 5-DoF session, and the [`VaroneRide`] it makes: the
//! command line (`exercise run --varone-levels P,D,F --varone-motion M`) and the interface
//! (`POST /api/runs` with `"varone": {"levels": [P, D, F], "motion": "flexion"}`) both pass
//! through [`RideRequest::ride`], so the levels' origin and the refusals are the same.
//!
//! The levels given, else the patient's stored ones (`patient prescribe --varone-levels`),
//! else the configuration's `[varone]` levels; the motion given, else flexion.

use nurse_controller::varone::{LevelScale, VaroneError, WristJoint};

use super::fivedof::VaroneRide;
use crate::config::Config;
use crate::data::{CommandStore, refuse_user_errors};
use crate::failure::Refusal;

/// The wrist motion of a 5-DoF session whose motion is left out: flexion/extension, the joint
/// the paper assessed.
pub const DEFAULT_MOTION: WristJoint = WristJoint::Flexion;

/// VARONE on F, as asked: what is left out comes from the patient, else the configuration.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct RideRequest {
    /// Resistance levels, `[pronosupination, deviation, flexion]`; each must be 0..=10.
    pub levels: Option<[u8; 3]>,
    /// The joint that follows the prescription; left out, [`DEFAULT_MOTION`].
    pub motion: Option<WristJoint>,
}

impl RideRequest {
    /// The ride for a session of `patient` (if any): the levels checked.
    ///
    /// # Errors
    /// A [`Refusal`] for a level above the scale's top, or an unknown patient; a store that
    /// cannot be read.
    pub fn ride(
        &self,
        patient: Option<&str>,
        config: &Config,
        store: &CommandStore<'_>,
    ) -> anyhow::Result<VaroneRide> {
        if let Some(levels) = self.levels {
            check_levels(levels).map_err(|e| Refusal::new(format!("--varone-levels: {e}")))?;
        }
        let stored = match (self.levels, patient) {
            (None, Some(id)) => {
                let store = store.get()?;
                store.patient(id).map_err(refuse_user_errors)?;
                store.varone_levels(id).map_err(refuse_user_errors)?
            }
            _ => None,
        };
        let levels = self
            .levels
            .or(stored.map(|r| r.levels))
            .unwrap_or(config.varone.levels.levels);
        Ok(VaroneRide {
            motion: self.motion.unwrap_or(DEFAULT_MOTION),
            levels,
        })
    }
}

/// The joint of a motion's name (`pronosupination`, `deviation`, `flexion`).
///
/// # Errors
/// A [`Refusal`] naming the three.
pub fn motion_named(name: &str) -> Result<WristJoint, Refusal> {
    WristJoint::from_name(name).ok_or_else(|| {
        let names: Vec<_> = WristJoint::ALL.iter().map(|j| j.name()).collect();
        Refusal::new(format!(
            "--varone-motion: '{name}' is not a wrist motion: one of {}",
            names.join(", ")
        ))
    })
}

/// `levels` if each is on the default scale (0..=10).
///
/// # Errors
/// [`VaroneError::BadLevel`] for the first level above the top.
pub fn check_levels(levels: [u8; 3]) -> Result<[u8; 3], VaroneError> {
    for l in levels {
        LevelScale::DEFAULT.command(l)?;
    }
    Ok(levels)
}

#[cfg(test)]
mod tests {
    use super::{check_levels, motion_named};
    use nurse_controller::varone::WristJoint;

    #[test]
    fn levels_above_ten_are_refused_by_name() {
        assert_eq!(check_levels([0, 5, 10]).unwrap(), [0, 5, 10]);
        let e = check_levels([2, 11, 0]).unwrap_err().to_string();
        assert_eq!(e, "resistance level 11 is above the top level 10");
    }

    #[test]
    fn motions_are_the_three_joints() {
        for j in WristJoint::ALL {
            assert_eq!(motion_named(j.name()).unwrap(), j);
        }
        let e = motion_named("twist").unwrap_err().to_string();
        assert!(e.contains("pronosupination, deviation, flexion"), "{e}");
    }
}
