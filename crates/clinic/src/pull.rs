//! The clinic's prescriptions for the connected device's patients, as the device pulls them.
//! The clinic owns prescriptions (`docs/clinic.md`): the device reads them and never writes
//! them back. Row-level security gives a device only its own patients' prescriptions.

use nurse_controller::exercise::dose::{Dose, DoseError};
use nurse_store::PulledPrescription;
use postgres::Client;
use uuid::Uuid;

use super::ClinicError;

/// A prescription as the clinic holds it.
#[derive(Debug, Clone, PartialEq)]
pub struct PrescriptionRecord {
    /// The clinic's id of it.
    pub id: Uuid,
    /// The patient's record id.
    pub patient_id: Uuid,
    /// Exercise name.
    pub exercise: String,
    /// Size factor.
    pub scale: f64,
    /// Centre, mm (both or neither, by the schema's check).
    pub center_mm: Option<[f64; 2]>,
    /// Duration of one repetition, s.
    pub duration_s: Option<f64>,
    /// Repetitions per session (1 to 1000, by the schema's check).
    pub repetitions: i32,
}

impl PrescriptionRecord {
    /// The prescription as the device keeps it, its dose through the dose's one check: the
    /// clinic's schema holds the scale only above 0 and older servers the repetitions not at
    /// all, so a record the device could not play (a scale of 1e-9, a count of 0) is refused
    /// here, where it enters, naming the value and the limit.
    ///
    /// # Errors
    /// The [`DoseError`].
    pub fn pulled(&self) -> Result<PulledPrescription, DoseError> {
        Ok(PulledPrescription {
            uuid: self.id.to_string(),
            patient_uuid: self.patient_id.to_string(),
            dose: Dose::new(
                &self.exercise,
                self.scale,
                self.center_mm,
                self.duration_s,
                self.repetitions,
            )?,
        })
    }
}

/// Every prescription the connected device may read, oldest first (the order the device
/// plays the latest of).
///
/// # Errors
/// A database error.
pub fn prescriptions(client: &mut Client) -> Result<Vec<PrescriptionRecord>, ClinicError> {
    let rows = client
        .query(
            "SELECT id, patient_id, exercise, scale, center_x_mm, center_y_mm, duration_s,
                    repetitions
             FROM clinic.prescriptions ORDER BY created_at, id",
            &[],
        )
        .map_err(|e| ClinicError::database("pulling the prescriptions", &e))?;
    Ok(rows
        .iter()
        .map(|r| {
            let (x, y): (Option<f64>, Option<f64>) = (r.get(4), r.get(5));
            PrescriptionRecord {
                id: r.get(0),
                patient_id: r.get(1),
                exercise: r.get(2),
                scale: r.get(3),
                center_mm: x.zip(y).map(|(x, y)| [x, y]),
                duration_s: r.get(6),
                repetitions: r.get(7),
            }
        })
        .collect())
}

/// A patient's VARONE levels as the clinic prescribed them (migration V5).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct VaronePrescriptionRecord {
    /// The clinic's id of it.
    pub id: Uuid,
    /// The patient's record id.
    pub patient_id: Uuid,
    /// `[pronosupination, deviation, flexion]`, 0 to 10 (by the schema's checks).
    pub levels: [i32; 3],
}

/// The latest VARONE prescription of each of the connected device's patients that has one
/// (the one the device plays; an older one it never needs).
///
/// # Errors
/// A database error.
pub fn varone_prescriptions(
    client: &mut Client,
) -> Result<Vec<VaronePrescriptionRecord>, ClinicError> {
    let rows = client
        .query(
            "SELECT DISTINCT ON (patient_id) id, patient_id, pronosupination, deviation, flexion
             FROM clinic.varone_prescriptions ORDER BY patient_id, created_at DESC, id DESC",
            &[],
        )
        .map_err(|e| ClinicError::database("pulling the VARONE prescriptions", &e))?;
    Ok(rows
        .iter()
        .map(|r| VaronePrescriptionRecord {
            id: r.get(0),
            patient_id: r.get(1),
            levels: [r.get(2), r.get(3), r.get(4)],
        })
        .collect())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn record(scale: f64, repetitions: i32) -> PrescriptionRecord {
        PrescriptionRecord {
            id: Uuid::from_u128(1),
            patient_id: Uuid::from_u128(2),
            exercise: "circle".into(),
            scale,
            center_mm: Some([0.0, 420.0]),
            duration_s: Some(6.0),
            repetitions,
        }
    }

    #[test]
    fn a_record_in_range_is_pulled_with_its_dose() {
        let rx = record(0.8, 3).pulled().unwrap();
        assert_eq!(rx.uuid, Uuid::from_u128(1).to_string());
        assert_eq!(rx.patient_uuid, Uuid::from_u128(2).to_string());
        assert_eq!(
            rx.dose,
            Dose::new("circle", 0.8, Some([0.0, 420.0]), Some(6.0), 3).unwrap()
        );
    }

    /// Issue 27: the pull turned a count out of range into 0 (`unwrap_or(0)`); it is refused
    /// with its value and the limit.
    #[test]
    fn a_count_out_of_range_is_refused_not_made_zero() {
        for n in [0, -5, 1001, i32::MAX] {
            let e = record(1.0, n).pulled().unwrap_err();
            assert_eq!(
                e.to_string(),
                format!("{n} repetitions is outside 1..=1000")
            );
        }
    }

    /// Issue 27: a scale of 1e-9 passes the clinic's schema (`scale > 0`); the pull refuses
    /// it as the store and the preflight do.
    #[test]
    fn a_scale_of_1e_9_is_refused_by_the_pull_as_by_preflight() {
        let e = record(1e-9, 1).pulled().unwrap_err();
        assert_eq!(
            e.to_string(),
            "scale 0.000000001 is below the smallest, 0.05"
        );
    }
}
