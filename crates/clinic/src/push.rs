//! The clinic's half of a device's sync: a patient or a session with its figures written as
//! the device's role, idempotent by the records' UUIDs (`INSERT ... ON CONFLICT (id)`), so that
//! sending a record again, after a cut or a crash, neither duplicates nor loses it.
//!
//! Who owns what (`docs/clinic.md`): the device owns its patients and sessions, so a newer
//! state of a record replaces the older one; a session that has ended is never set back to
//! running by a late copy of its start. A device writes only through the schema's functions
//! (migration V4), which write the calling device's rows and refuse a record whose id another
//! device's record has: it is never overwritten.
//!
//! The device side is [`super::sync`]: it reads the outbox of the SQLite store and calls these
//! for each record, acknowledging it only once the transaction here has committed.

use nurse_store::{HandFigures, VaroneFigures};
use postgres::Client;
use serde::Serialize;
use uuid::Uuid;

use super::ClinicError;

/// The longest reason of a session's stop the clinic keeps, in characters (migration V4's
/// `sessions_reason_length` check); the device cuts a longer one to it before sending.
pub const MAX_REASON_CHARS: usize = 1000;

/// `reason` cut to [`MAX_REASON_CHARS`] characters (on a character boundary, as the clinic's
/// `length` counts them).
#[must_use]
pub fn clinic_reason(reason: &str) -> &str {
    reason
        .char_indices()
        .nth(MAX_REASON_CHARS)
        .map_or(reason, |(end, _)| &reason[..end])
}

/// A patient as the device sends it: the pseudonym and the arm's figures, nothing else.
#[derive(Debug, Clone, PartialEq)]
pub struct PatientRecord {
    /// Stable id, made on the device.
    pub id: Uuid,
    /// The id the device knows the patient by.
    pub pseudonym: String,
    /// `left` or `right`.
    pub arm: String,
    /// Shoulder to elbow, mm.
    pub upper_arm_mm: f64,
    /// Elbow to the middle of the hand, mm.
    pub forearm_mm: f64,
}

/// The figures of one repetition of a session.
#[derive(Debug, Clone, PartialEq)]
pub struct RepetitionRecord {
    /// Stable id, made on the device.
    pub id: Uuid,
    /// 1 for the first.
    pub repetition: i32,
    /// How long it took, s.
    pub duration_s: Option<f64>,
    /// RMS tracking error at F, mm.
    pub rms_error_mm: Option<f64>,
    /// Largest tracking error at F, mm.
    pub max_error_mm: Option<f64>,
}

/// A session as the device sends it.
#[derive(Debug, Clone, PartialEq)]
pub struct SessionRecord {
    /// Stable id, made on the device.
    pub id: Uuid,
    /// The session's number in the device's history, once the clinic has given it one; `None`
    /// for a session never pushed, which takes the next after the device's last at the clinic
    /// (so a store made again, or restored from an older backup, never renumbers into the
    /// history the clinic holds).
    pub device_seq: Option<i64>,
    /// The patient's record id, if the run was for one.
    pub patient_id: Option<Uuid>,
    /// Exercise (or mode) name.
    pub exercise: String,
    /// Start, RFC 3339, the device's clock.
    pub started_at: String,
    /// End, RFC 3339; `None` while running.
    pub ended_at: Option<String>,
    /// `running`, `completed`, `estop` or `fault`.
    pub stopped: String,
    /// The reason of a stop.
    pub reason: Option<String>,
    /// Time played, s.
    pub duration_s: Option<f64>,
    /// Time planned, s.
    pub planned_s: Option<f64>,
    /// Control cycles recorded.
    pub samples: Option<i64>,
    /// RMS tracking error at F, mm.
    pub rms_error_mm: Option<f64>,
    /// Largest tracking error at F, mm.
    pub max_error_mm: Option<f64>,
    /// The run's whole result, JSON text.
    pub summary_json: Option<String>,
    /// VARONE's figures, for a session in which the wrist worked too.
    pub varone: Option<VaroneFigures>,
    /// The hand's speed and smoothness over the exercise.
    pub hand: Option<HandFigures>,
    /// The figures per repetition.
    pub repetitions: Vec<RepetitionRecord>,
    /// The run's MCAP log, with its record id, if it is to be sent.
    pub log: Option<(Uuid, Vec<u8>)>,
}

/// What a push of one session did.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub struct Pushed {
    /// The session's number in the device's history at the clinic (the one it had, or the one
    /// it was given now): the device keeps it.
    pub device_seq: i64,
    /// The session's row was new or changed (false: the clinic had it as it is, or had it ended
    /// and this copy was an older, running one).
    pub session_written: bool,
    /// Repetition rows new or changed.
    pub repetitions_written: u64,
    /// The log was stored now (false: none sent, already there, or over the limit).
    pub log_written: bool,
    /// The log was left out because it is larger than the limit.
    pub log_over_limit: bool,
}

/// Writes `patient` as the connected device's: new, or its figures updated
/// (`clinic.push_patient`, migration V4: a device writes through the schema's functions only).
///
/// # Errors
/// [`ClinicError::Refused`] for another device's record with this id; [`ClinicError::Rejected`]
/// for a record the clinic's rules refuse (a figure that is not finite, a pseudonym the device
/// already has under another id); a database error.
pub fn push_patient(client: &mut Client, patient: &PatientRecord) -> Result<bool, ClinicError> {
    let what = format!("patient {}", patient.id);
    client
        .query_one(
            "SELECT clinic.push_patient($1, $2, $3, $4, $5)",
            &[
                &patient.id,
                &patient.pseudonym,
                &patient.arm,
                &patient.upper_arm_mm,
                &patient.forearm_mm,
            ],
        )
        .map(|row| row.get(0))
        .map_err(|e| ClinicError::record("pushing a patient", &what, &e))
}

/// The id under which the connected device's patient `pseudonym` is at the clinic, if it is
/// there: a store made again gives its patients new ids, and takes these instead of pushing a
/// second record of the same patient (which the clinic's unique pseudonym refuses).
///
/// # Errors
/// A database error.
pub fn patient_id_at_clinic(
    client: &mut Client,
    pseudonym: &str,
) -> Result<Option<Uuid>, ClinicError> {
    Ok(client
        .query_opt(
            "SELECT id FROM clinic.patients WHERE pseudonym = $1",
            &[&pseudonym],
        )
        .map_err(|e| ClinicError::database("looking up a patient", &e))?
        .map(|r| r.get(0)))
}

/// Writes `session`, its repetitions and (if at most `log_limit_bytes`) its log as the
/// connected device's, in one transaction: all of it or none (`clinic.push_session_v5`,
/// migration V5, with the VARONE and hand figures; `push_repetition`, `push_log`, V4).
///
/// # Errors
/// [`ClinicError::Refused`] for another device's record with one of these ids;
/// [`ClinicError::Rejected`] for a session the clinic's rules refuse (a figure that is not
/// finite, a repetition beyond the device's bounds, a patient the device does not have,
/// another of the device's sessions with this `device_seq`), naming the session and the rule;
/// a database error.
pub fn push_session(
    client: &mut Client,
    session: &SessionRecord,
    log_limit_bytes: usize,
) -> Result<Pushed, ClinicError> {
    let what = format!("session {}", session.id);
    let fail = |e: postgres::Error| ClinicError::record("pushing a session", &what, &e);
    let mut tx = client.transaction().map_err(fail)?;
    let varone = session.varone.as_ref();
    let levels: Option<Vec<i32>> = varone.map(|v| v.levels.iter().map(|&l| i32::from(l)).collect());
    let range: Option<Vec<f64>> = varone.and_then(|v| v.range_of_motion_deg.map(Vec::from));
    let hand = session.hand.as_ref();
    let row = tx
        .query_one(
            "SELECT device_seq, written FROM clinic.push_session_v5($1, $2, $3, $4,
                 CAST($5::text AS timestamptz), CAST($6::text AS timestamptz), $7, $8, $9, $10,
                 $11, $12, $13, CAST($14::text AS jsonb), $15, $16, $17, $18, $19, $20, $21,
                 $22)",
            &[
                &session.id,
                &session.device_seq,
                &session.patient_id,
                &session.exercise,
                &session.started_at,
                &session.ended_at,
                &session.stopped,
                &session.reason,
                &session.duration_s,
                &session.planned_s,
                &session.samples,
                &session.rms_error_mm,
                &session.max_error_mm,
                &session.summary_json,
                &varone.map(|v| v.motion.as_str()),
                &levels,
                &varone.and_then(|v| v.rms_error_deg),
                &range,
                &varone.and_then(|v| v.sparc),
                &hand.map(|h| h.mean_speed_mm_s),
                &hand.map(|h| h.peak_speed_mm_s),
                &hand.and_then(|h| h.sparc),
            ],
        )
        .map_err(fail)?;
    let (device_seq, session_written): (i64, bool) = (row.get(0), row.get(1));
    let mut repetitions_written = 0;
    // Prepared once for the session's repetitions (a statement given as text is prepared at
    // each call: two round trips a repetition instead of one).
    let statement = if session.repetitions.is_empty() {
        None
    } else {
        Some(
            tx.prepare("SELECT clinic.push_repetition($1, $2, $3, $4, $5, $6)")
                .map_err(fail)?,
        )
    };
    for (rep, statement) in session.repetitions.iter().zip(statement.iter().cycle()) {
        let written: bool = tx
            .query_one(
                statement,
                &[
                    &rep.id,
                    &session.id,
                    &rep.repetition,
                    &rep.duration_s,
                    &rep.rms_error_mm,
                    &rep.max_error_mm,
                ],
            )
            .map_err(fail)?
            .get(0);
        repetitions_written += u64::from(written);
    }
    let (mut log_written, mut log_over_limit) = (false, false);
    if let Some((log_id, mcap)) = &session.log {
        if mcap.len() > log_limit_bytes {
            log_over_limit = true;
        } else {
            log_written = tx
                .query_one(
                    "SELECT clinic.push_log($1, $2, $3)",
                    &[log_id, &session.id, mcap],
                )
                .map_err(fail)?
                .get(0);
        }
    }
    tx.commit().map_err(fail)?;
    Ok(Pushed {
        device_seq,
        session_written,
        repetitions_written,
        log_written,
        log_over_limit,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_reason_limit_is_the_clinics_check() {
        let v4 = super::super::schema::migrations_sql()
            .into_iter()
            .find(|sql| sql.contains("sessions_reason_length"))
            .expect("migration V4");
        assert!(
            v4.contains(&format!("CHECK (length(reason) <= {MAX_REASON_CHARS})")),
            "V4's check is not MAX_REASON_CHARS"
        );
    }

    #[test]
    fn a_long_reason_is_cut_on_a_character_boundary() {
        let long = "é".repeat(MAX_REASON_CHARS + 5);
        let cut = clinic_reason(&long);
        assert_eq!(cut.chars().count(), MAX_REASON_CHARS);
        assert_eq!(cut.len(), 2 * MAX_REASON_CHARS);
        let short = "x".repeat(MAX_REASON_CHARS);
        assert_eq!(clinic_reason(&short), short);
    }
}
