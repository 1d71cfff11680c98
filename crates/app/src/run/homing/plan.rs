//! A homing as `nurse-ctl home` and the interface's device panel carry it out: checked first
//! ([`HomingPlan::check`], before the operator is asked), then done under the run lock and the
//! emergency stop ([`HomingPlan::home`]), the operator's word that the arm stands at the mark
//! given in between.

use super::procedure::{self, HomeError, HomeReport};
use super::{Commissioning, RecordPlace};
use crate::Context;
use crate::config::Config;
use crate::data::{data_dir, prepare_folder};
use crate::failure::{Fault, Refusal};
use crate::lock::RunLock;
use crate::stop::{ESTOP_FILE, EmergencyStop, EstopFile};

/// What a homing will do, checked before the operator is asked.
#[derive(Debug)]
pub struct HomingPlan {
    place: RecordPlace,
    /// The commissioned index angles; `None` when commissioning.
    commissioning: Option<Commissioning>,
}

impl HomingPlan {
    /// Checks that the device on `ctx`'s port can be homed (commissioned, with `commission`).
    ///
    /// # Errors
    /// A [`Refusal`]: no port (the in-process simulated device is born homed), a data folder
    /// that cannot be used, no commissioning.
    pub fn check(commission: bool, ctx: &Context) -> anyhow::Result<Self> {
        let Some(port) = ctx.port.as_deref() else {
            return Err(Refusal::new(
                "the in-process simulated device is born homed at every run: there is nothing \
                 to home; give --port for a robot (or a `nurse-ctl sim serve` link)",
            )
            .into());
        };
        let folder = data_dir(ctx);
        prepare_folder(&folder)?;
        let place = RecordPlace::new(&folder, port);
        let commissioning = place
            .load_commissioning()
            .map_err(|e| Refusal::new(format!("{e}; move it aside and commission again")))?;
        if !commission && commissioning.is_none() {
            return Err(Refusal::new(format!(
                "no index angles are commissioned for the device on {port}: run `nurse-ctl home \
                 --commission` once, with the arm set exactly at the mark (docs/device.md)"
            ))
            .into());
        }
        Ok(Self {
            place,
            commissioning: if commission { None } else { commissioning },
        })
    }

    /// Homes the device as planned, the operator's word that the arm stands at the mark
    /// given: `home` after its confirmation, and the interface's homing.
    ///
    /// # Errors
    /// A [`Refusal`] before anything moved (a run under way, the emergency stop or the port
    /// unusable); a [`Fault`] when homing stopped (the motors are then off and the device not
    /// homed).
    pub fn home(self, config: &Config, ctx: &Context) -> anyhow::Result<HomeReport> {
        let Self {
            place,
            commissioning,
        } = self;
        let folder = data_dir(ctx);
        let lock = RunLock::acquire(&folder)?;
        let stop = EmergencyStop::new();
        let mut estop_file = EstopFile::since_command_start(folder.join(ESTOP_FILE));
        estop_file.prepare(&stop)?;
        let _watch = estop_file.watch(stop.clone());
        let plant = nurse_sim::PlantConfig {
            geometry: config.geometry,
            ..nurse_sim::PlantConfig::default()
        };
        let link = crate::link::open_link(ctx, config, plant)?;
        let homed = procedure::home(link, ctx.baud, &config.run, &place, commissioning, &|| {
            stop.pressed()
        });
        drop(lock);
        homed.map_err(|e| match e {
            HomeError::Record(e) => anyhow::Error::from(Fault(format!(
                "{e}; the device is not homed: free the data folder's disk and home again"
            ))),
            other => Fault(format!(
                "homing: {other}; the motors are off and the device is not homed"
            ))
            .into(),
        })
    }
}
