//! The host's models of a simulated device, built from its parts' figures (the bars, the
//! drives' catalogue data, the table's loads) as the host would build them from the real
//! robot's data sheets: what the preflight's current check and the assist law's force
//! estimator use. Nothing here reads a simulation's state.

use nurse_controller::assist::ForceEstimator;
use nurse_controller::dynamics::{BarSpec, LinkageDynamics, TableLoads};

use crate::contact::TableFriction;
use crate::plant::PlantConfig;

impl PlantConfig {
    /// The rigid-body model of this device's linkage: its bars, M1's rotor through its
    /// gearhead at both outputs, the table's rolling resistance (the default coefficient when
    /// the table is the stick-slip worst case).
    #[must_use]
    pub fn linkage_dynamics(&self) -> LinkageDynamics {
        let rolling_coefficient = match self.contact.friction {
            TableFriction::Rolling { coefficient } => coefficient,
            _ => TableFriction::DEFAULT_ROLLING_COEFFICIENT,
        };
        LinkageDynamics::new(
            self.geometry,
            BarSpec {
                kg_per_m: self.section.kg_per_m(),
                width_mm: self.section.width_mm,
            },
            self.drives[0].reflected_inertia_kg_m2(),
            TableLoads {
                rolling_coefficient,
                load_f_n: self.contact.normal_load_f_n,
                load_e_n: self.contact.normal_load_e_n,
            },
        )
    }

    /// The patient-force estimator for this device, trusting currents below
    /// `current_ceiling_a`.
    #[must_use]
    pub fn force_estimator(&self, current_ceiling_a: f64) -> ForceEstimator {
        ForceEstimator::new(
            self.linkage_dynamics(),
            [self.drives[0].model(), self.drives[1].model()],
            current_ceiling_a,
        )
    }
}
