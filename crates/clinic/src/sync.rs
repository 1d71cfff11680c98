//! The device's sync with the clinic (`nurse-ctl sync`, and after each session when the
//! configuration names a clinic): the outbox of the SQLite store pushed through [`super::push`],
//! then the clinic's prescriptions (the exercises' and VARONE's levels) pulled through
//! [`super::pull`].
//!
//! Each record is acknowledged in the outbox only after the clinic's transaction for it has
//! committed, so a sync cut anywhere (the server killed, the connection lost, this process
//! killed) loses nothing and, the pushes being idempotent by UUID, duplicates nothing: the next
//! sync sends again what was not acknowledged. A record the clinic refuses (another device's,
//! or one its rules reject: a figure that is not finite, a bound of the device's) is left in
//! the outbox, named, and the sync goes on with the others; it ends refused, naming it.

use std::io::Read as _;
use std::path::Path;

use postgres::Client;
use serde::Serialize;
use uuid::Uuid;

use super::ClinicError;
use super::pull;
use super::push::{self, PatientRecord, RepetitionRecord, SessionRecord};
use nurse_store::folder::{DEFAULT_LOG_LIMIT_MIB, MIB};
use nurse_store::{
    OutboxEntry, OutboxItem, Pulled, PulledPrescription, PulledVaroneLevels, SessionToSync, Store,
    StoreError,
};

/// The longest a sync's statement waits for a lock another session holds, ms.
pub const LOCK_TIMEOUT_MS: u32 = 3_000;

/// The longest one statement of a sync may run (a session's 64 MiB log among them), ms.
pub const STATEMENT_TIMEOUT_MS: u32 = 60_000;

/// A sync's connection silent this long, s, is probed by the server (TCP keepalive)...
pub const KEEPALIVE_IDLE_S: u32 = 30;
/// ... every this many seconds ...
pub const KEEPALIVE_INTERVAL_S: u32 = 10;
/// ... and ended after this many unanswered probes: a dead link (and the transaction it left
/// open, with its row locks) is ended within about a minute.
pub const KEEPALIVE_COUNT: u32 = 3;

/// How a sync runs.
#[derive(Debug, Clone, Copy)]
pub struct SyncOptions {
    /// A session's MCAP log larger than this is not sent (the session is).
    pub log_limit_bytes: u64,
    /// The progress bar to show, made by the caller from the number of records and what they
    /// are (`nurse-ctl`'s on stderr when it is a terminal); none without it.
    pub progress: Option<fn(u64, &str) -> indicatif::ProgressBar>,
}

impl Default for SyncOptions {
    fn default() -> Self {
        Self {
            log_limit_bytes: u64::from(DEFAULT_LOG_LIMIT_MIB) * MIB,
            progress: None,
        }
    }
}

/// What a sync did (`nurse-ctl sync --json`).
#[derive(Debug, Clone, Default, PartialEq, Eq, Serialize)]
pub struct SyncReport {
    /// Patients new or changed at the clinic.
    pub pushed_patients: usize,
    /// Sessions new or changed at the clinic.
    pub pushed_sessions: usize,
    /// Records the clinic already had as they are (sent again after a cut): acknowledged,
    /// nothing written.
    pub skipped: usize,
    /// Logs stored at the clinic.
    pub logs_sent: usize,
    /// Sessions whose log was larger than the limit and was left out (the session was sent).
    pub logs_over_limit: usize,
    /// Prescriptions pulled: new or changed on the device, withdrawn, refused.
    pub pulled: Pulled,
    /// VARONE prescriptions pulled (the latest per patient): levels new or changed on the
    /// device, withdrawn, refused.
    pub pulled_varone: Pulled,
    /// Records the clinic refused (another device's, or rejected by its rules), one line each
    /// naming the record and the reason: kept in the outbox, sent again at the next sync.
    pub refused: Vec<String>,
    /// Sessions kept in the outbox behind a refused one (or one whose patient was refused),
    /// so that the clinic numbers the device's sessions in the device's order.
    pub waiting: usize,
    /// Entries left in the outbox (changed during the sync, or refused).
    pub outbox_left: usize,
}

/// What a sync can end with.
#[derive(Debug, thiserror::Error)]
pub enum SyncError {
    /// The clinic refused or failed.
    #[error(transparent)]
    Clinic(#[from] ClinicError),
    /// The local store failed.
    #[error(transparent)]
    Store(#[from] StoreError),
}

/// A clinic database found fit for a sync by [`check`]: [`sync`] takes one, so that a sync
/// runs after the checks, and they run once per sync.
#[derive(Debug)]
pub struct Checked(());

/// Refuses a clinic database whose schema is not this build's version
/// ([`super::schema::require_current`]) or whose rules are not the schema's
/// ([`super::security::check`]), before anything is read or written.
///
/// # Errors
/// [`ClinicError::Refused`] for a schema too old or too new; [`ClinicError::Unsafe`]; a
/// database error.
pub fn check(client: &mut Client) -> Result<Checked, ClinicError> {
    super::schema::require_current(client)?;
    super::security::check(client)?;
    Ok(Checked(()))
}

/// Pushes the outbox of `store` and pulls the prescriptions, as the device connected on
/// `client`, once [`check`] has found the clinic fit.
///
/// # Errors
/// A database error that stopped the sync (what was acknowledged stays acknowledged, the rest
/// queued); a store error.
pub fn sync(
    store: &Store,
    client: &mut Client,
    checked: Checked,
    options: &SyncOptions,
) -> Result<SyncReport, SyncError> {
    sync_checked(store, client, checked, options, &|_| true)
}

/// [`sync`], keeping only the pulled prescriptions `playable` accepts (the device's dose
/// checks: `run::exercise::check_prescription`); the others count as refused.
///
/// # Errors
/// As [`sync`].
pub fn sync_checked(
    store: &Store,
    client: &mut Client,
    _checked: Checked,
    options: &SyncOptions,
    playable: &dyn Fn(&nurse_store::Prescription) -> bool,
) -> Result<SyncReport, SyncError> {
    // A record leaves the outbox when its commit returns: the commit must then be durable,
    // whatever the server's default (a server that crashes after acknowledging an
    // asynchronous commit loses it, and the device would not send it again). And a sync never
    // waits long on another session: a lock it cannot have within LOCK_TIMEOUT_MS stops it
    // (exit 1, the rest queued) instead of hanging the device.
    // The idle-in-transaction timeout is off for the sync's own connection: while the server
    // reads one large message (a session's log, sent as one Bind over a slow home link) it
    // counts the session as idle in its transaction, and a timeout would end the connection
    // under every upload of that log, at every sync. The role's timeout is for a client that
    // forgets an open transaction; the sync's transactions are its own, a session each. A
    // link that dies mid-transaction is found by TCP keepalives instead (KEEPALIVE_*): the
    // device's kernel answers them however slowly the upload goes.
    client
        .batch_execute(&format!(
            "SET synchronous_commit = on; SET lock_timeout = {LOCK_TIMEOUT_MS};
             SET statement_timeout = {STATEMENT_TIMEOUT_MS};
             SET idle_in_transaction_session_timeout = 0;
             SET tcp_keepalives_idle = {KEEPALIVE_IDLE_S};
             SET tcp_keepalives_interval = {KEEPALIVE_INTERVAL_S};
             SET tcp_keepalives_count = {KEEPALIVE_COUNT}"
        ))
        .map_err(|e| ClinicError::database("setting up the sync", &e))?;
    let mut report = SyncReport::default();
    let outbox = store.outbox()?;
    let bar = options
        .progress
        .map_or_else(indicatif::ProgressBar::hidden, |progress| {
            progress(outbox.len() as u64, "sync")
        });
    // Patients refused this time: their sessions wait with them. Behind another device's
    // record, so does every later session (the clinic numbers sessions in the order they
    // arrive, which must be the device's, and the administrator can give the record back).
    // A record the clinic's rules reject holds back nothing else: it would be rejected at
    // every sync, and the device's sessions would never reach the clinic again.
    // (patient, whether its refusal holds back every later session)
    let mut held: Vec<(String, bool)> = Vec::new();
    let mut sessions_held = false;
    for entry in &outbox {
        let outcome = match &entry.item {
            OutboxItem::Patient(id) => push_patient(store, client, entry, id, &mut report),
            OutboxItem::Session(_) if sessions_held => {
                report.waiting += 1;
                Ok(())
            }
            OutboxItem::Session(id) => match waits_for(store, *id, &held)? {
                Some(holds_later) => {
                    sessions_held |= holds_later;
                    report.waiting += 1;
                    Ok(())
                }
                None => push_session(store, client, entry, *id, options, &mut report),
            },
        };
        match outcome {
            Ok(()) => {}
            Err(SyncError::Clinic(ClinicError::Refused(reason))) => {
                match &entry.item {
                    OutboxItem::Patient(id) => held.push((id.clone(), true)),
                    OutboxItem::Session(_) => {
                        sessions_held = true;
                        report.waiting += 1;
                    }
                }
                report.refused.push(reason);
            }
            Err(SyncError::Clinic(ClinicError::Rejected(reason))) => {
                if let OutboxItem::Patient(id) = &entry.item {
                    held.push((id.clone(), false));
                }
                report.refused.push(reason);
            }
            Err(e) => {
                bar.finish_and_clear();
                return Err(e);
            }
        }
        bar.inc(1);
    }
    bar.finish_and_clear();
    report.pulled = pull_prescriptions(store, client, playable)?;
    report.pulled_varone = pull_varone_prescriptions(store, client)?;
    report.outbox_left = store.outbox()?.len();
    Ok(report)
}

fn push_patient(
    store: &Store,
    client: &mut Client,
    entry: &OutboxEntry,
    id: &str,
    report: &mut SyncReport,
) -> Result<(), SyncError> {
    let mut patient = store.patient_to_sync(id)?;
    if let Some(known) = push::patient_id_at_clinic(client, &patient.id)?
        && known.to_string() != patient.uuid
    {
        store.adopt_patient_uuid(id, &known.to_string())?;
        patient.uuid = known.to_string();
    }
    let written = push::push_patient(
        client,
        &PatientRecord {
            id: parse_uuid("patients", id, &patient.uuid)?,
            pseudonym: patient.id,
            arm: patient.arm,
            upper_arm_mm: patient.upper_arm_mm,
            forearm_mm: patient.forearm_mm,
        },
    )?;
    if written {
        report.pushed_patients += 1;
    } else {
        report.skipped += 1;
    }
    store.acknowledge(entry, None)?;
    Ok(())
}

/// Whether session `id` is of a patient the clinic refused in this sync, and if so whether
/// that refusal holds back every later session too.
fn waits_for(store: &Store, id: i64, held: &[(String, bool)]) -> Result<Option<bool>, SyncError> {
    if held.is_empty() {
        return Ok(None);
    }
    let patient = store.session_to_sync(id)?.patient_uuid;
    Ok(held
        .iter()
        .find(|(p, _)| {
            store
                .patient_to_sync(p)
                .is_ok_and(|h| Some(&h.uuid) == patient.as_ref())
        })
        .map(|(_, holds_later)| *holds_later))
}

fn push_session(
    store: &Store,
    client: &mut Client,
    entry: &OutboxEntry,
    id: i64,
    options: &SyncOptions,
    report: &mut SyncReport,
) -> Result<(), SyncError> {
    let session = store.session_to_sync(id)?;
    let (log, over_limit) = read_log(&session, options.log_limit_bytes);
    let record = session_record(&session, log)?;
    let limit = usize::try_from(options.log_limit_bytes).unwrap_or(usize::MAX);
    let pushed = push::push_session(client, &record, limit)?;
    if pushed.session_written || pushed.repetitions_written > 0 || pushed.log_written {
        report.pushed_sessions += 1;
    } else {
        report.skipped += 1;
    }
    report.logs_sent += usize::from(pushed.log_written);
    report.logs_over_limit += usize::from(over_limit || pushed.log_over_limit);
    store.acknowledge(entry, Some(pushed.device_seq))?;
    Ok(())
}

/// The session's log if it is there and within the limit (the clinic's id of it is the
/// session's own: one log per session), and whether it was over the limit.
fn read_log(session: &SessionToSync, limit: u64) -> (Option<Vec<u8>>, bool) {
    let Some(path) = session.log_path.as_deref().map(Path::new) else {
        return (None, false);
    };
    // A running session's log is still being written: it goes with its end.
    if session.stopped == "running" {
        return (None, false);
    }
    let Ok(mut file) = std::fs::File::open(path) else {
        return (None, false);
    };
    match file.metadata() {
        Ok(meta) if meta.len() > limit => return (None, true),
        Ok(_) => {}
        Err(_) => return (None, false),
    }
    let mut bytes = Vec::new();
    // Read at most one byte over the limit: a log that grew since is over it.
    match file.by_ref().take(limit + 1).read_to_end(&mut bytes) {
        Ok(n) if n as u64 > limit => (None, true),
        Ok(_) => (Some(bytes), false),
        Err(_) => (None, false),
    }
}

fn session_record(
    session: &SessionToSync,
    log: Option<Vec<u8>>,
) -> Result<SessionRecord, SyncError> {
    let key = session.id.to_string();
    let id = parse_uuid("sessions", &key, &session.uuid)?;
    let summary: Option<serde_json::Value> = session
        .summary_json
        .as_deref()
        .and_then(|s| serde_json::from_str(s).ok());
    let figure = |name: &str| summary.as_ref().and_then(|v| v.get(name)?.as_f64());
    let repetitions = session
        .repetitions
        .iter()
        .map(|(uuid, rep)| {
            Ok(RepetitionRecord {
                id: parse_uuid("session_repetitions", uuid, uuid)?,
                repetition: i32::try_from(rep.repetition).unwrap_or(i32::MAX),
                duration_s: Some(rep.duration_s),
                rms_error_mm: Some(rep.rms_error_mm),
                max_error_mm: Some(rep.max_error_mm),
            })
        })
        .collect::<Result<_, SyncError>>()?;
    Ok(SessionRecord {
        id,
        device_seq: session.device_seq,
        patient_id: session
            .patient_uuid
            .as_deref()
            .map(|p| parse_uuid("patients", &key, p))
            .transpose()?,
        exercise: session.exercise.clone(),
        started_at: session.started_at.clone(),
        ended_at: session.ended_at.clone(),
        stopped: session.stopped.clone(),
        // A reason longer than the clinic keeps would be rejected at every sync.
        reason: session
            .reason
            .as_deref()
            .map(|r| push::clinic_reason(r).to_owned()),
        duration_s: figure("duration_s"),
        planned_s: figure("planned_s"),
        samples: summary.as_ref().and_then(|v| v.get("samples")?.as_i64()),
        rms_error_mm: session.rms_error_mm,
        max_error_mm: session.max_error_mm,
        summary_json: session.summary_json.clone().filter(|_| summary.is_some()),
        varone: session.varone.clone(),
        hand: session.hand,
        repetitions,
        log: log.map(|bytes| (id, bytes)),
    })
}

fn pull_prescriptions(
    store: &Store,
    client: &mut Client,
    playable: &dyn Fn(&nurse_store::Prescription) -> bool,
) -> Result<Pulled, SyncError> {
    let records = pull::prescriptions(client)?;
    // A record whose dose the device refuses is not kept (and one the device held before under
    // its id is removed with the withdrawn ones): it counts as refused.
    let mut pulled: Vec<PulledPrescription> = Vec::with_capacity(records.len());
    let mut refused = 0;
    for record in &records {
        match record.pulled() {
            Ok(rx) => pulled.push(rx),
            Err(_) => refused += 1,
        }
    }
    let mut report = store.store_pulled_prescriptions_if(&pulled, playable)?;
    report.refused += refused;
    Ok(report)
}

fn pull_varone_prescriptions(store: &Store, client: &mut Client) -> Result<Pulled, SyncError> {
    let pulled: Vec<PulledVaroneLevels> = pull::varone_prescriptions(client)?
        .into_iter()
        .map(|r| PulledVaroneLevels {
            uuid: r.id.to_string(),
            patient_uuid: r.patient_id.to_string(),
            levels: r.levels,
        })
        .collect();
    Ok(store.store_pulled_varone_levels(&pulled)?)
}

fn parse_uuid(table: &'static str, key: &str, text: &str) -> Result<Uuid, SyncError> {
    Uuid::parse_str(text).map_err(|e| {
        StoreError::Corrupt {
            table,
            id: key.to_owned(),
            reason: format!("uuid '{text}': {e}"),
        }
        .into()
    })
}
