//! VARONE's prescriptions as the therapist reads and writes them (migration V5): a patient's
//! resistance levels per joint, written under the connected role's name (the database refuses
//! any other), pulled by the patient's device at its next sync, which plays the latest.

use nurse_controller::varone::LevelScale;
use postgres::Client;
use serde::Serialize;
use uuid::Uuid;

use super::super::ClinicError;
use super::{MAX_PRESCRIPTIONS, utc};

/// A VARONE prescription as the view shows it.
#[derive(Debug, Clone, PartialEq, Eq, Serialize)]
pub struct VaronePrescriptionRow {
    /// Its record id.
    pub id: Uuid,
    /// The patient's record id.
    pub patient_id: Uuid,
    /// `[pronosupination, deviation, flexion]`, 0 (coils off) to 10 (full current).
    pub levels: [i32; 3],
    /// The therapist's role that wrote it.
    pub prescribed_by: String,
    /// When (UTC, RFC 3339).
    pub created_at: String,
}

fn query(filter: &str) -> String {
    format!(
        "SELECT id, patient_id, pronosupination, deviation, flexion, prescribed_by::text, {}
         FROM clinic.varone_prescriptions WHERE {filter}",
        utc("created_at")
    )
}

fn row(r: &postgres::Row) -> VaronePrescriptionRow {
    VaronePrescriptionRow {
        id: r.get(0),
        patient_id: r.get(1),
        levels: [r.get(2), r.get(3), r.get(4)],
        prescribed_by: r.get(5),
        created_at: r.get(6),
    }
}

/// The VARONE prescriptions of patient `id`, newest first (the first is the one its device
/// plays): the newest [`MAX_PRESCRIPTIONS`].
///
/// # Errors
/// [`ClinicError::Refused`] for a patient the role does not see; a database error.
pub fn varone_prescriptions(
    client: &mut Client,
    id: Uuid,
) -> Result<Vec<VaronePrescriptionRow>, ClinicError> {
    super::patient(client, id)?;
    Ok(client
        .query(
            &format!(
                "{} ORDER BY created_at DESC, id DESC LIMIT $2",
                query("patient_id = $1")
            ),
            &[&id, &MAX_PRESCRIPTIONS],
        )
        .map_err(|e| ClinicError::database("reading VARONE prescriptions", &e))?
        .iter()
        .map(row)
        .collect())
}

/// Writes VARONE levels `levels` (`[pronosupination, deviation, flexion]`) for patient `id`
/// under the connected role's name.
///
/// # Errors
/// [`ClinicError::Refused`] for a level off the device's scale (0 to 10), a patient the role
/// does not see or a role that may not prescribe; a database error.
pub fn prescribe_varone(
    client: &mut Client,
    id: Uuid,
    levels: [i32; 3],
) -> Result<VaronePrescriptionRow, ClinicError> {
    let top = i32::from(LevelScale::DEFAULT.max_level());
    if let Some(bad) = levels.iter().find(|l| !(0..=top).contains(*l)) {
        return Err(ClinicError::Refused(format!(
            "VARONE level {bad} is outside 0 to {top} (pronosupination, deviation, flexion)"
        )));
    }
    super::patient(client, id)?;
    let written: Uuid = client
        .query_one(
            "INSERT INTO clinic.varone_prescriptions
                 (patient_id, pronosupination, deviation, flexion)
             VALUES ($1, $2, $3, $4) RETURNING id",
            &[&id, &levels[0], &levels[1], &levels[2]],
        )
        .map_err(|e| ClinicError::database("writing a VARONE prescription", &e))?
        .get(0);
    let r = client
        .query_one(&query("id = $1"), &[&written])
        .map_err(|e| ClinicError::database("reading the VARONE prescription back", &e))?;
    Ok(row(&r))
}
