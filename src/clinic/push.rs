//! The clinic's half of a device's sync: a patient or a session with its figures written as
//! the device's role, idempotent by the records' UUIDs (`INSERT ... ON CONFLICT (id)`), so that
//! sending a record again, after a cut or a crash, neither duplicates nor loses it.
//!
//! Who owns what (`docs/clinic.md`): the device owns its patients and sessions, so a newer
//! state of a record replaces the older one; a session that has ended is never set back to
//! running by a late copy of its start. Row-level security decides whose records these are: a
//! record whose id another device's record has is refused by the database, not overwritten.
//!
//! The device side is [`super::sync`]: it reads the outbox of the SQLite store and calls these
//! for each record, acknowledging it only once the transaction here has committed.

use postgres::Client;
use serde::Serialize;
use uuid::Uuid;

use super::ClinicError;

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

/// Writes `patient` as the connected device's: new, or its figures updated.
///
/// # Errors
/// A database error: another device's record with this id (row-level security), a pseudonym
/// the device already has under another id.
pub fn push_patient(client: &mut Client, patient: &PatientRecord) -> Result<bool, ClinicError> {
    let written = client
        .execute(
            "INSERT INTO clinic.patients (id, pseudonym, arm, upper_arm_mm, forearm_mm)
             VALUES ($1, $2, $3, $4, $5)
             ON CONFLICT (id) DO UPDATE
                SET arm = EXCLUDED.arm, upper_arm_mm = EXCLUDED.upper_arm_mm,
                    forearm_mm = EXCLUDED.forearm_mm, updated_at = now()
                WHERE (clinic.patients.arm, clinic.patients.upper_arm_mm,
                       clinic.patients.forearm_mm)
                      IS DISTINCT FROM (EXCLUDED.arm, EXCLUDED.upper_arm_mm, EXCLUDED.forearm_mm)",
            &[
                &patient.id,
                &patient.pseudonym,
                &patient.arm,
                &patient.upper_arm_mm,
                &patient.forearm_mm,
            ],
        )
        .map_err(|e| refused_or("pushing a patient", "patient", patient.id, &e))?;
    if written == 0 {
        require_own(client, "patients", "patient", patient.id)?;
    }
    Ok(written > 0)
}

/// A write that row-level security refused is a record of another device's: refused, as
/// [`require_own`] says it; any other error is the database's.
fn refused_or(context: &'static str, what: &str, id: Uuid, err: &postgres::Error) -> ClinicError {
    let rls = err.code() == Some(&postgres::error::SqlState::INSUFFICIENT_PRIVILEGE)
        && err
            .as_db_error()
            .is_some_and(|db| db.message().contains("row-level security"));
    if rls {
        ClinicError::Refused(format!(
            "{what} {id} is another device's record: refused, nothing written"
        ))
    } else {
        ClinicError::database(context, err)
    }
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

/// Refuses a record `id` of `table` that was not written because the connected device cannot
/// see it: another device's. (An upsert whose `WHERE` finds nothing to change does not reach
/// the row-level security check, so the refusal is made here.)
fn require_own(
    client: &mut impl postgres::GenericClient,
    table: &str,
    what: &str,
    id: Uuid,
) -> Result<(), ClinicError> {
    let visible = client
        .query_opt(
            &format!("SELECT 1 FROM clinic.{table} WHERE id = $1"),
            &[&id],
        )
        .map_err(|e| ClinicError::database("checking a record's owner", &e))?
        .is_some();
    if visible {
        Ok(())
    } else {
        Err(ClinicError::Refused(format!(
            "{what} {id} is another device's record: refused, nothing written"
        )))
    }
}

/// Writes `session`, its repetitions and (if at most `log_limit_bytes`) its log as the
/// connected device's, in one transaction: all of it or none.
///
/// # Errors
/// A database error: another device's record with one of these ids (row-level security),
/// another of the device's sessions with this `device_seq`, a patient the device does not have.
pub fn push_session(
    client: &mut Client,
    session: &SessionRecord,
    log_limit_bytes: usize,
) -> Result<Pushed, ClinicError> {
    let fail = |e: postgres::Error| refused_or("pushing a session", "session", session.id, &e);
    let mut tx = client.transaction().map_err(fail)?;
    let device_seq = match session.device_seq {
        Some(seq) => seq,
        // Ignored by the upsert below if the clinic has the session already (a push whose
        // acknowledgement was lost): its number stays the one it was given.
        None => tx
            .query_one(
                "SELECT coalesce(max(device_seq), 0) + 1 FROM clinic.sessions",
                &[],
            )
            .map_err(fail)?
            .get(0),
    };
    let session_written = tx
        .execute(
            "INSERT INTO clinic.sessions (id, device_seq, patient_id, exercise, started_at,
                 ended_at, stopped, reason, duration_s, planned_s, samples, rms_error_mm,
                 max_error_mm, summary)
             VALUES ($1, $2, $3, $4, CAST($5::text AS timestamptz),
                 CAST($6::text AS timestamptz), $7, $8, $9, $10, $11, $12, $13,
                 CAST($14::text AS jsonb))
             ON CONFLICT (id) DO UPDATE
                SET ended_at = EXCLUDED.ended_at, stopped = EXCLUDED.stopped,
                    reason = EXCLUDED.reason, duration_s = EXCLUDED.duration_s,
                    planned_s = EXCLUDED.planned_s, samples = EXCLUDED.samples,
                    rms_error_mm = EXCLUDED.rms_error_mm, max_error_mm = EXCLUDED.max_error_mm,
                    summary = EXCLUDED.summary, received_at = now()
                -- A copy of the session that is not newer changes nothing: an ended session
                -- stays ended, and the same copy twice is written once.
                WHERE (clinic.sessions.stopped = 'running' OR EXCLUDED.stopped <> 'running')
                  AND (clinic.sessions.ended_at, clinic.sessions.stopped, clinic.sessions.reason,
                       clinic.sessions.duration_s, clinic.sessions.samples,
                       clinic.sessions.rms_error_mm, clinic.sessions.max_error_mm,
                       clinic.sessions.summary)
                      IS DISTINCT FROM
                      (EXCLUDED.ended_at, EXCLUDED.stopped, EXCLUDED.reason, EXCLUDED.duration_s,
                       EXCLUDED.samples, EXCLUDED.rms_error_mm, EXCLUDED.max_error_mm,
                       EXCLUDED.summary)",
            &[
                &session.id,
                &device_seq,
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
            ],
        )
        .map_err(fail)?
        > 0;
    if !session_written {
        require_own(&mut tx, "sessions", "session", session.id)?;
    }
    let device_seq: i64 = tx
        .query_one(
            "SELECT device_seq FROM clinic.sessions WHERE id = $1",
            &[&session.id],
        )
        .map_err(fail)?
        .get(0);
    let mut repetitions_written = 0;
    for rep in &session.repetitions {
        let written = tx
            .execute(
                "INSERT INTO clinic.session_repetitions
                     (id, session_id, repetition, duration_s, rms_error_mm, max_error_mm)
                 VALUES ($1, $2, $3, $4, $5, $6)
                 ON CONFLICT (id) DO UPDATE
                    SET duration_s = EXCLUDED.duration_s, rms_error_mm = EXCLUDED.rms_error_mm,
                        max_error_mm = EXCLUDED.max_error_mm
                    WHERE (clinic.session_repetitions.duration_s,
                           clinic.session_repetitions.rms_error_mm,
                           clinic.session_repetitions.max_error_mm)
                          IS DISTINCT FROM
                          (EXCLUDED.duration_s, EXCLUDED.rms_error_mm, EXCLUDED.max_error_mm)",
                &[
                    &rep.id,
                    &session.id,
                    &rep.repetition,
                    &rep.duration_s,
                    &rep.rms_error_mm,
                    &rep.max_error_mm,
                ],
            )
            .map_err(fail)?;
        if written == 0 {
            require_own(&mut tx, "session_repetitions", "repetition", rep.id)?;
        }
        repetitions_written += written;
    }
    let (mut log_written, mut log_over_limit) = (false, false);
    if let Some((log_id, mcap)) = &session.log {
        if mcap.len() > log_limit_bytes {
            log_over_limit = true;
        } else {
            log_written = tx
                .execute(
                    "INSERT INTO clinic.session_logs (id, session_id, mcap) VALUES ($1, $2, $3)
                     ON CONFLICT (id) DO NOTHING",
                    &[log_id, &session.id, mcap],
                )
                .map_err(fail)?
                > 0;
            if !log_written {
                require_own(&mut tx, "session_logs", "log", *log_id)?;
            }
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
