//! A patient's data in open formats, for the patient or another clinic: JSON with everything,
//! CSV of the sessions and prescriptions for a spreadsheet, and the MCAP logs as recorded.

use std::path::{Path, PathBuf};

use serde::Serialize;

use super::folder::create_private_folder;
use super::{Patient, Prescription, Recording, Session, Store, StoreError};

/// The files of an export, inside its folder.
pub const PATIENT_JSON: &str = "patient.json";
/// One row per session.
pub const SESSIONS_CSV: &str = "sessions.csv";
/// One row per prescription.
pub const PRESCRIPTIONS_CSV: &str = "prescriptions.csv";
/// The run logs of the sessions.
pub const LOGS_FOLDER: &str = "logs";

/// What an export wrote.
#[derive(Debug, Clone, Serialize)]
pub struct Exported {
    /// The new folder.
    pub folder: PathBuf,
    /// The files written in it.
    pub files: Vec<PathBuf>,
    /// Sessions exported.
    pub sessions: usize,
    /// Logs copied.
    pub logs: usize,
    /// Logs that sessions name but that are no longer there.
    pub logs_missing: Vec<String>,
    /// Files that sessions name as their logs but that are not copied, each with the reason:
    /// not a regular MCAP file inside the data folder (the interface's rule).
    pub logs_refused: Vec<String>,
}

/// A session with its full result, as `patient.json` holds it.
#[derive(Serialize)]
struct SessionRecord {
    #[serde(flatten)]
    session: Session,
    /// The log's file inside the export, if it was copied.
    log_file: Option<String>,
    /// The run's result as `exercise run --json` printed it.
    result: Option<serde_json::Value>,
}

#[derive(Serialize)]
struct PatientRecord<'a> {
    format: &'static str,
    schema_version: i64,
    exported_at: String,
    patient: &'a Patient,
    prescriptions: &'a [Prescription],
    recordings: &'a [Recording],
    sessions: &'a [SessionRecord],
}

/// A `sessions.csv` row.
#[derive(Serialize)]
struct SessionRow<'a> {
    id: i64,
    exercise: &'a str,
    started_at: &'a str,
    ended_at: Option<&'a str>,
    stopped: &'a str,
    reason: Option<&'a str>,
    rms_error_mm: Option<f64>,
    max_error_mm: Option<f64>,
    log_file: Option<&'a str>,
}

/// A `prescriptions.csv` row.
#[derive(Serialize)]
struct PrescriptionRow<'a> {
    id: i64,
    exercise: &'a str,
    scale: f64,
    center_x_mm: Option<f64>,
    center_y_mm: Option<f64>,
    duration_s: Option<f64>,
    repetitions: u32,
}

impl Store {
    /// Writes everything stored about patient `id` into the new folder `out` (0700, files
    /// 0600): [`PATIENT_JSON`], [`SESSIONS_CSV`], [`PRESCRIPTIONS_CSV`] and the logs of their
    /// sessions under [`LOGS_FOLDER`]. Read in one transaction, so a run ending meanwhile is
    /// in every file or in none.
    ///
    /// # Errors
    /// [`StoreError::NotFound`] for an unknown patient, [`StoreError::Exists`] if `out`
    /// exists, a database or file-system error (the partial folder is removed).
    pub fn export_patient(&self, id: &str, out: &Path) -> Result<Exported, StoreError> {
        let tx = self.conn.unchecked_transaction()?;
        let patient = self.patient(id)?;
        if std::fs::symlink_metadata(out).is_ok() {
            return Err(StoreError::Exists {
                what: "folder",
                key: out.display().to_string(),
            });
        }
        let prescriptions = self.prescriptions(id)?;
        let recordings = {
            let mut stmt = self
                .conn
                .prepare("SELECT name FROM recordings WHERE patient_id = ?1 ORDER BY name")?;
            let names: Vec<String> = stmt
                .query_map([id], |r| r.get(0))?
                .collect::<Result<_, _>>()?;
            names
                .iter()
                .map(|n| self.recording(n))
                .collect::<Result<Vec<_>, _>>()?
        };
        let sessions = self.sessions(Some(id))?;
        let results = {
            let mut stmt = self.conn.prepare(
                "SELECT id, summary_json FROM sessions WHERE patient_id = ?1 \
                 AND summary_json IS NOT NULL",
            )?;
            stmt.query_map([id], |r| Ok((r.get::<_, i64>(0)?, r.get::<_, String>(1)?)))?
                .collect::<Result<std::collections::BTreeMap<_, _>, _>>()?
        };
        let exported_at: String =
            self.conn
                .query_row("SELECT strftime('%Y-%m-%dT%H:%M:%SZ', 'now')", [], |r| {
                    r.get(0)
                })?;
        let schema_version = self
            .conn
            .query_row("PRAGMA user_version", [], |r| r.get(0))?;
        drop(tx);

        create_private_folder(out)?;
        let written = (|| {
            let mut files = Vec::new();
            let mut logs_missing = Vec::new();
            let mut logs_refused = Vec::new();
            let mut records = Vec::new();
            let data_folder = self
                .file()
                .as_deref()
                .and_then(Path::parent)
                .map(Path::to_owned);
            for session in sessions {
                // The interface's rule: only a regular MCAP file inside the data folder is
                // the session's log; a row naming another file has it refused, not copied.
                let readable = session.log_path.as_deref().map(|log| {
                    data_folder
                        .as_deref()
                        .ok_or(super::folder::NotASessionLog::Missing)
                        .and_then(|folder| super::folder::session_log(folder, Path::new(log)))
                });
                let log_file = match (&session.log_path, readable) {
                    (Some(_), Some(Ok(log))) => {
                        let logs = out.join(LOGS_FOLDER);
                        if !logs.exists() {
                            create_private_folder(&logs)?;
                        }
                        let name = format!("session-{}.mcap", session.id);
                        let dest = logs.join(&name);
                        let mut to = crate::folder::create_private(&dest)?;
                        std::io::copy(&mut std::fs::File::open(&log)?, &mut to)?;
                        to.sync_all()?;
                        files.push(dest);
                        Some(format!("{LOGS_FOLDER}/{name}"))
                    }
                    (Some(log), Some(Err(super::folder::NotASessionLog::Missing))) => {
                        logs_missing.push(log.clone());
                        None
                    }
                    (Some(log), Some(Err(why))) => {
                        logs_refused.push(format!("{log} {why}"));
                        None
                    }
                    _ => None,
                };
                let result = results
                    .get(&session.id)
                    .and_then(|json| serde_json::from_str(json).ok());
                records.push(SessionRecord {
                    session,
                    log_file,
                    result,
                });
            }
            let json = out.join(PATIENT_JSON);
            let record = PatientRecord {
                format: "nurse-ctl patient export 1",
                schema_version,
                exported_at,
                patient: &patient,
                prescriptions: &prescriptions,
                recordings: &recordings,
                sessions: &records,
            };
            let mut file = crate::folder::create_private(&json)?;
            serde_json::to_writer_pretty(&mut file, &record).map_err(std::io::Error::other)?;
            file.sync_all()?;
            files.push(json);

            let csv_path = out.join(SESSIONS_CSV);
            let mut csv = csv::Writer::from_writer(crate::folder::create_private(&csv_path)?);
            for r in &records {
                let s = &r.session;
                csv.serialize(SessionRow {
                    id: s.id,
                    exercise: &s.exercise,
                    started_at: &s.started_at,
                    ended_at: s.ended_at.as_deref(),
                    stopped: &s.stopped,
                    reason: s.reason.as_deref(),
                    rms_error_mm: s.rms_error_mm,
                    max_error_mm: s.max_error_mm,
                    log_file: r.log_file.as_deref(),
                })
                .map_err(std::io::Error::other)?;
            }
            csv.flush()?;
            files.push(csv_path);

            let csv_path = out.join(PRESCRIPTIONS_CSV);
            let mut csv = csv::Writer::from_writer(crate::folder::create_private(&csv_path)?);
            for rx in &prescriptions {
                csv.serialize(PrescriptionRow {
                    id: rx.id,
                    exercise: rx.dose.exercise().name(),
                    scale: rx.dose.scale(),
                    center_x_mm: rx.dose.centre_mm().map(|c| c[0]),
                    center_y_mm: rx.dose.centre_mm().map(|c| c[1]),
                    duration_s: rx.dose.period_s(),
                    repetitions: rx.dose.repetitions(),
                })
                .map_err(std::io::Error::other)?;
            }
            csv.flush()?;
            files.push(csv_path);
            Ok::<_, std::io::Error>((files, records.len(), logs_missing, logs_refused))
        })();
        match written {
            Ok((files, sessions, logs_missing, logs_refused)) => Ok(Exported {
                folder: out.to_owned(),
                logs: files
                    .iter()
                    .filter(|f| f.extension().is_some_and(|e| e == "mcap"))
                    .count(),
                files,
                sessions,
                logs_missing,
                logs_refused,
            }),
            Err(e) => {
                let _ = std::fs::remove_dir_all(out);
                Err(e.into())
            }
        }
    }
}
