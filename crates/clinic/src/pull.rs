//! The clinic's prescriptions for the connected device's patients, as the device pulls them.
//! The clinic owns prescriptions (`docs/clinic.md`): the device reads them and never writes
//! them back. Row-level security gives a device only its own patients' prescriptions.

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
