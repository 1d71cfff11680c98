//! A session's MCAP log as the clinic holds it (`clinic.session_logs`, written by the device's
//! `push_log`), for the therapist to download: read as the therapist, under row-level
//! security, as every other query of the view.

use postgres::Client;
use uuid::Uuid;

use super::super::ClinicError;

/// The log of session `session` of patient `patient`, or `None` if its device sent none (or
/// it is not this patient's session).
///
/// # Errors
/// [`ClinicError::Refused`] for a patient the role does not see; a database error.
pub fn session_log(
    client: &mut Client,
    patient: Uuid,
    session: Uuid,
) -> Result<Option<Vec<u8>>, ClinicError> {
    super::patient(client, patient)?;
    Ok(client
        .query_opt(
            "SELECT l.mcap FROM clinic.session_logs l
             JOIN clinic.sessions s ON s.id = l.session_id
             WHERE s.patient_id = $1 AND s.id = $2",
            &[&patient, &session],
        )
        .map_err(|e| ClinicError::database("reading a session's log", &e))?
        .map(|r| r.get(0)))
}
