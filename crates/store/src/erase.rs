//! Erasing a patient: every row that is theirs and every log of their sessions, with the bytes
//! gone from the database file and its `-wal`, not only the rows from its tables.
//!
//! SQLite leaves deleted content in free pages and in the `-wal` until they are reused;
//! `secure_delete` zeroes what a delete frees, `VACUUM` rewrites the file without free pages,
//! and a `TRUNCATE` checkpoint copies everything into the file and empties the `-wal`.

use std::path::{Path, PathBuf};

use rusqlite::{Transaction, TransactionBehavior};
use serde::Serialize;

use super::backup::{KnownBackup, known_backups};
use super::folder::LOGS_FOLDER;
use super::{Store, StoreError};

/// What erasing a patient removed, and what still holds them.
#[derive(Debug, Clone, Serialize)]
pub struct Erased {
    /// The patient's id.
    pub patient: String,
    /// Their sessions removed.
    pub sessions: usize,
    /// Their prescriptions removed.
    pub prescriptions: usize,
    /// Their recordings removed.
    pub recordings: usize,
    /// Their run logs removed.
    pub logs_removed: Vec<PathBuf>,
    /// Their run logs outside the data folder's `logs/` (a `--log` the user named), left for
    /// the user to remove.
    pub logs_elsewhere: Vec<PathBuf>,
    /// Whether the `-wal` was emptied; `false` if another process kept reading it, in which
    /// case the next checkpoint empties it.
    pub wal_emptied: bool,
    /// Backups taken before, which still hold the patient.
    pub backups_holding_them: Vec<KnownBackup>,
    /// Stores replaced by a `restore`, kept in the data folder, which may still hold them.
    pub replaced_stores: Vec<PathBuf>,
}

impl Store {
    /// Removes patient `id`: their sessions, prescriptions, recordings and profile, and the
    /// run logs of their sessions; the other patients' history is untouched. The file is then
    /// vacuumed and its `-wal` emptied, so that no byte of the removed rows is left.
    ///
    /// The logs go first, then the rows in one transaction: a process killed half-way leaves
    /// the patient, or part of their logs, for the same command to finish.
    ///
    /// # Errors
    /// [`StoreError::NotFound`] for an unknown patient; a database or file-system error.
    pub fn erase_patient(&self, id: &str) -> Result<Erased, StoreError> {
        self.patient(id)?;
        let logs: Vec<String> = {
            let mut stmt = self.conn.prepare(
                "SELECT log_path FROM sessions WHERE patient_id = ?1 AND log_path IS NOT NULL",
            )?;
            stmt.query_map([id], |r| r.get(0))?
                .collect::<Result<_, _>>()?
        };
        let logs_folder = self
            .file()
            .as_deref()
            .and_then(Path::parent)
            .map(|f| f.join(LOGS_FOLDER));
        let (mut logs_removed, mut logs_elsewhere) = (Vec::new(), Vec::new());
        for log in logs {
            let path = PathBuf::from(&log);
            let Ok(meta) = std::fs::symlink_metadata(&path) else {
                continue; // already gone
            };
            let ours = logs_folder.as_deref().is_some_and(|folder| {
                let (Ok(folder), Ok(parent)) = (
                    std::fs::canonicalize(folder),
                    path.parent()
                        .map_or(Ok(PathBuf::from(".")), std::fs::canonicalize),
                ) else {
                    return false;
                };
                parent == folder
            });
            if ours && meta.is_file() {
                std::fs::remove_file(&path)?;
                logs_removed.push(path);
            } else {
                logs_elsewhere.push(path);
            }
        }
        self.conn.pragma_update(None, "secure_delete", "ON")?;
        let tx = Transaction::new_unchecked(&self.conn, TransactionBehavior::Immediate)?;
        let sessions = tx.execute("DELETE FROM sessions WHERE patient_id = ?1", [id])?;
        let recordings = tx.execute("DELETE FROM recordings WHERE patient_id = ?1", [id])?;
        let prescriptions = tx.execute("DELETE FROM prescriptions WHERE patient_id = ?1", [id])?;
        tx.execute("DELETE FROM varone_levels WHERE patient_id = ?1", [id])?;
        tx.execute("DELETE FROM assist_levels WHERE patient_id = ?1", [id])?;
        tx.execute("DELETE FROM patients WHERE id = ?1", [id])?;
        tx.commit()?;
        self.conn.execute_batch("VACUUM")?;
        let wal_emptied = self.empty_wal()?;
        let backups_holding_them = self
            .file()
            .as_deref()
            .and_then(Path::parent)
            .map(known_backups)
            .unwrap_or_default()
            .into_iter()
            .filter(|b| b.file.exists())
            .collect();
        let replaced_stores = self.replaced_stores();
        Ok(Erased {
            patient: id.to_owned(),
            sessions,
            prescriptions,
            recordings,
            logs_removed,
            logs_elsewhere,
            wal_emptied,
            backups_holding_them,
            replaced_stores,
        })
    }

    /// The stores a `restore` replaced and kept beside this one (not their journal files).
    fn replaced_stores(&self) -> Vec<PathBuf> {
        let Some(file) = self.file() else {
            return Vec::new();
        };
        let (Some(folder), Some(name)) = (file.parent(), file.file_name()) else {
            return Vec::new();
        };
        let prefix = format!(
            "{}{}",
            name.to_string_lossy(),
            super::backup::REPLACED_SUFFIX
        );
        let mut found: Vec<PathBuf> = std::fs::read_dir(folder)
            .into_iter()
            .flatten()
            .flatten()
            .filter(|e| {
                let n = e.file_name().to_string_lossy().into_owned();
                n.starts_with(&prefix) && n[prefix.len()..].bytes().all(|b| b.is_ascii_digit())
            })
            .map(|e| e.path())
            .collect();
        found.sort();
        found
    }

    /// Copies every frame of the `-wal` into the database and truncates the `-wal` to zero
    /// bytes, waiting (the busy timeout) for readers of it; `false` if one kept it.
    fn empty_wal(&self) -> Result<bool, StoreError> {
        let mode: String = self
            .conn
            .query_row("PRAGMA journal_mode", [], |r| r.get(0))?;
        if mode != "wal" {
            return Ok(true);
        }
        let busy: i64 = self
            .conn
            .query_row("PRAGMA wal_checkpoint(TRUNCATE)", [], |r| r.get(0))?;
        Ok(busy == 0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{Patient, Prescription, SessionStart};

    fn patient(id: &str, name: &str) -> Patient {
        Patient {
            name: name.into(),
            ..crate::fixtures::patient(id)
        }
    }

    #[test]
    fn erasing_one_patient_keeps_the_others_history() {
        let store = Store::in_memory().unwrap();
        for (id, name) in [("P1", "Ada"), ("P2", "Bea")] {
            store.add_patient(&patient(id, name)).unwrap();
            store
                .prescribe(&Prescription {
                    id: 0,
                    patient_id: id.into(),
                    dose: nurse_controller::exercise::dose::Dose::defaults(
                        nurse_controller::exercise::ExerciseKind::Circle,
                    ),
                })
                .unwrap();
            store
                .begin_session(&SessionStart {
                    patient_id: Some(id.into()),
                    exercise: "circle".into(),
                    log_path: None,
                })
                .unwrap();
        }
        let erased = store.erase_patient("P1").unwrap();
        assert_eq!(
            (erased.sessions, erased.prescriptions, erased.recordings),
            (1, 1, 0)
        );
        assert!(store.patient("P1").is_err());
        assert_eq!(store.sessions(None).unwrap().len(), 1);
        assert_eq!(store.prescriptions("P2").unwrap().len(), 1);
        assert!(matches!(
            store.erase_patient("P1"),
            Err(StoreError::NotFound { .. })
        ));
    }
}
