//! The store's unit tests' one patient.

use crate::{Arm, Patient, Store};

/// A right-armed patient `id` with no name or notes.
pub(crate) fn patient(id: &str) -> Patient {
    Patient {
        id: id.into(),
        name: String::new(),
        arm: Arm::Right,
        upper_arm_mm: 300.0,
        forearm_mm: 367.5,
        notes: String::new(),
        created_at: String::new(),
    }
}

/// A store in memory holding [`patient`] P1.
pub(crate) fn store_with_patient() -> Store {
    let store = Store::in_memory().unwrap();
    store.add_patient(&patient("P1")).unwrap();
    store
}
