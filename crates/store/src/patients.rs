//! Patient profiles and the exercises prescribed to them.

use nurse_controller::exercise::dose::Dose;
use rusqlite::{OptionalExtension as _, Row, params};
use serde::{Deserialize, Serialize};

use super::{Store, StoreError, read_row, taken};

/// The arm a patient trains; exercises are mirrored for the left arm.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Arm {
    /// Left arm.
    Left,
    /// Right arm.
    Right,
}

impl Arm {
    /// The name stored in the database and shown to users.
    #[must_use]
    pub const fn as_str(self) -> &'static str {
        match self {
            Arm::Left => "left",
            Arm::Right => "right",
        }
    }

    fn parse(s: &str) -> Option<Self> {
        match s {
            "left" => Some(Arm::Left),
            "right" => Some(Arm::Right),
            _ => None,
        }
    }
}

/// A patient profile.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Patient {
    /// The key a therapist types: letters, digits, `-` and `_`.
    pub id: String,
    /// Display name (may be empty, e.g. for pseudonymised studies).
    pub name: String,
    /// The arm being trained.
    pub arm: Arm,
    /// Shoulder to elbow, mm.
    pub upper_arm_mm: f64,
    /// Elbow to the middle of the hand, mm.
    pub forearm_mm: f64,
    /// Free text.
    pub notes: String,
    /// When the profile was created (UTC, RFC 3339); empty before it is stored.
    pub created_at: String,
}

/// An exercise prescribed to a patient with that patient's customisation: the dose, checked
/// ([`Dose::new`]), in the dose's one JSON spelling beside the row's `id` and `patient_id`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Prescription {
    /// Row id (0 before it is stored).
    pub id: i64,
    /// The patient.
    pub patient_id: String,
    /// The exercise and its dose.
    #[serde(flatten)]
    pub dose: Dose,
}

fn patient_from_row(row: &Row<'_>) -> rusqlite::Result<Result<(Patient, String), StoreError>> {
    read_row("patients", row, "id", patient_fields)
}

fn patient_fields(row: &Row<'_>) -> rusqlite::Result<(Patient, String)> {
    let arm: String = row.get("arm")?;
    Ok((
        Patient {
            id: row.get("id")?,
            name: row.get("name")?,
            arm: Arm::Right,
            upper_arm_mm: row.get("upper_arm_mm")?,
            forearm_mm: row.get("forearm_mm")?,
            notes: row.get("notes")?,
            created_at: row.get("created_at")?,
        },
        arm,
    ))
}

/// The arm side parsed, and the segment lengths checked: a hand edit that leaves a length of
/// 0 or 1e999 (which the schema's `> 0` lets through) would shape exercises round an arm that
/// cannot exist.
fn with_arm((mut patient, arm): (Patient, String)) -> Result<Patient, StoreError> {
    let corrupt = |reason: String| StoreError::Corrupt {
        table: "patients",
        id: patient.id.clone(),
        reason,
    };
    patient.arm = Arm::parse(&arm)
        .ok_or_else(|| corrupt(format!("arm '{arm}' is neither left nor right")))?;
    for (key, value) in [
        ("upper_arm_mm", patient.upper_arm_mm),
        ("forearm_mm", patient.forearm_mm),
    ] {
        if !(value.is_finite() && value > 0.0) {
            return Err(corrupt(format!("{key} {value} is not a positive length")));
        }
    }
    Ok(patient)
}

/// The dose of a prescription row, from the numbers SQLite holds: a row the dose's check
/// refuses (a hand-edited scale of 0, 1e-9 or 1e999, a centre at infinity, a million
/// repetitions, an exercise the library does not have) is damaged: played, it would make no
/// exercise or one that runs for days.
pub(super) fn dose_of_row(
    id: impl ToString,
    (exercise, scale, centre_mm, period_s, repetitions): RowDose,
) -> Result<Dose, StoreError> {
    Dose::new(&exercise, scale, centre_mm, period_s, repetitions).map_err(|e| StoreError::Corrupt {
        table: "prescriptions",
        id: id.to_string(),
        reason: e.to_string(),
    })
}

/// A dose's columns as a row holds them: exercise, scale, centre (x and y, both or neither),
/// repetition time, repetitions (any integer SQLite holds, checked by [`dose_of_row`]).
pub(super) type RowDose = (String, f64, Option<[f64; 2]>, Option<f64>, i64);

/// The dose's columns of `row`, from column `first` on: exercise, scale, centre x, centre y,
/// duration, repetitions.
pub(super) fn row_dose(row: &Row<'_>, first: usize) -> rusqlite::Result<RowDose> {
    let (cx, cy): (Option<f64>, Option<f64>) = (row.get(first + 2)?, row.get(first + 3)?);
    Ok((
        row.get(first)?,
        row.get(first + 1)?,
        cx.zip(cy).map(|(x, y)| [x, y]),
        row.get(first + 4)?,
        row.get(first + 5)?,
    ))
}

impl Store {
    /// Stores a new patient.
    ///
    /// # Errors
    /// [`StoreError::Exists`] if the id is taken.
    pub fn add_patient(&self, p: &Patient) -> Result<Patient, StoreError> {
        if self.patient(&p.id).is_ok() {
            return Err(StoreError::Exists {
                what: "patient",
                key: p.id.clone(),
            });
        }
        self.conn
            .execute(
                "INSERT INTO patients (id, name, arm, upper_arm_mm, forearm_mm, notes)
             VALUES (?1, ?2, ?3, ?4, ?5, ?6)",
                params![
                    p.id,
                    p.name,
                    p.arm.as_str(),
                    p.upper_arm_mm,
                    p.forearm_mm,
                    p.notes
                ],
            )
            .map_err(taken("patient", &p.id))?;
        self.patient(&p.id)
    }

    /// Changes a stored patient's name, arm, segment lengths and notes to those of `p`.
    ///
    /// # Errors
    /// [`StoreError::NotFound`] if there is no patient `p.id`.
    pub fn update_patient(&self, p: &Patient) -> Result<Patient, StoreError> {
        let changed = self.conn.execute(
            "UPDATE patients SET name = ?2, arm = ?3, upper_arm_mm = ?4, forearm_mm = ?5,
                                 notes = ?6
             WHERE id = ?1",
            params![
                p.id,
                p.name,
                p.arm.as_str(),
                p.upper_arm_mm,
                p.forearm_mm,
                p.notes
            ],
        )?;
        if changed == 0 {
            return Err(StoreError::NotFound {
                what: "patient",
                key: p.id.clone(),
            });
        }
        self.patient(&p.id)
    }

    /// The patient with `id`.
    ///
    /// # Errors
    /// [`StoreError::NotFound`] if there is none.
    pub fn patient(&self, id: &str) -> Result<Patient, StoreError> {
        let row = self
            .conn
            .query_row(
                "SELECT * FROM patients WHERE id = ?1",
                [id],
                patient_from_row,
            )
            .optional()?
            .transpose()?
            .ok_or_else(|| StoreError::NotFound {
                what: "patient",
                key: id.to_owned(),
            })?;
        with_arm(row)
    }

    /// Every patient, by id.
    ///
    /// # Errors
    /// A database error or a damaged row.
    pub fn patients(&self) -> Result<Vec<Patient>, StoreError> {
        let mut stmt = self.conn.prepare("SELECT * FROM patients ORDER BY id")?;
        let rows = stmt.query_map([], patient_from_row)?;
        rows.map(|r| with_arm(r??)).collect()
    }

    /// Prescribes an exercise to a patient; returns it with its row id.
    ///
    /// # Errors
    /// [`StoreError::NotFound`] for an unknown patient.
    pub fn prescribe(&self, rx: &Prescription) -> Result<Prescription, StoreError> {
        self.patient(&rx.patient_id)?;
        self.conn.execute(
            "INSERT INTO prescriptions (patient_id, exercise, scale, center_x_mm, center_y_mm,
                                        duration_s, repetitions)
             VALUES (?1, ?2, ?3, ?4, ?5, ?6, ?7)",
            params![
                rx.patient_id,
                rx.dose.exercise().name(),
                rx.dose.scale(),
                rx.dose.centre_mm().map(|c| c[0]),
                rx.dose.centre_mm().map(|c| c[1]),
                rx.dose.period_s(),
                rx.dose.repetitions(),
            ],
        )?;
        Ok(Prescription {
            id: self.conn.last_insert_rowid(),
            ..rx.clone()
        })
    }

    /// A patient's prescriptions, oldest first.
    ///
    /// # Errors
    /// A database error, or [`StoreError::Corrupt`] for a row the command line would refuse.
    pub fn prescriptions(&self, patient_id: &str) -> Result<Vec<Prescription>, StoreError> {
        let mut stmt = self.conn.prepare(
            "SELECT id, patient_id, exercise, scale, center_x_mm, center_y_mm, duration_s,
                    repetitions
             FROM prescriptions WHERE patient_id = ?1 ORDER BY id",
        )?;
        let rows = stmt.query_map([patient_id], |r| {
            read_row("prescriptions", r, "id", |r| {
                Ok((r.get::<_, i64>(0)?, r.get::<_, String>(1)?, row_dose(r, 2)?))
            })
        })?;
        rows.map(|r| {
            let (id, patient_id, dose) = r??;
            Ok(Prescription {
                id,
                patient_id,
                dose: dose_of_row(id, dose)?,
            })
        })
        .collect()
    }

    /// The most recent prescription of `exercise` for a patient, if any.
    ///
    /// # Errors
    /// A database error.
    pub fn latest_prescription(
        &self,
        patient_id: &str,
        exercise: &str,
    ) -> Result<Option<Prescription>, StoreError> {
        Ok(self
            .prescriptions(patient_id)?
            .into_iter()
            .rev()
            .find(|rx| rx.dose.exercise().name() == exercise))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    pub(crate) fn patient(id: &str) -> Patient {
        Patient {
            id: id.into(),
            name: "Test".into(),
            arm: Arm::Left,
            upper_arm_mm: 300.0,
            forearm_mm: 360.0,
            notes: String::new(),
            created_at: String::new(),
        }
    }

    #[test]
    fn an_update_changes_the_profile_and_an_unknown_id_is_not_found() {
        let store = Store::in_memory().unwrap();
        let stored = store.add_patient(&patient("P-001")).unwrap();
        let changed = store
            .update_patient(&Patient {
                arm: Arm::Right,
                forearm_mm: 340.0,
                ..stored.clone()
            })
            .unwrap();
        assert_eq!((changed.arm, changed.forearm_mm), (Arm::Right, 340.0));
        assert_eq!(changed.created_at, stored.created_at);
        assert!(matches!(
            store.update_patient(&patient("P-404")),
            Err(StoreError::NotFound { .. })
        ));
    }

    #[test]
    fn patients_round_trip_and_ids_are_unique() {
        let store = Store::in_memory().unwrap();
        let stored = store.add_patient(&patient("P-001")).unwrap();
        assert_eq!(stored.arm, Arm::Left);
        assert!(stored.created_at.ends_with('Z'));
        assert!(matches!(
            store.add_patient(&patient("P-001")),
            Err(StoreError::Exists { .. })
        ));
        store.add_patient(&patient("A-7")).unwrap();
        let ids: Vec<_> = store
            .patients()
            .unwrap()
            .into_iter()
            .map(|p| p.id)
            .collect();
        assert_eq!(ids, ["A-7", "P-001"]);
        assert!(matches!(
            store.patient("nobody"),
            Err(StoreError::NotFound { .. })
        ));
    }

    /// A patient added by another nurse-ctl between the check and the insert is "exists
    /// already" (before, the UNIQUE constraint failed as a database error, exit 1). The other
    /// process is played by a trigger that inserts the same id first.
    #[test]
    fn a_patient_added_meanwhile_by_another_process_exists_already() {
        let store = Store::in_memory().unwrap();
        store
            .conn
            .execute_batch(
                "CREATE TEMP TRIGGER racer BEFORE INSERT ON main.patients
                 WHEN NOT EXISTS (SELECT 1 FROM main.patients WHERE id = NEW.id)
                 BEGIN
                     INSERT INTO main.patients (id, arm, upper_arm_mm, forearm_mm)
                     VALUES (NEW.id, 'right', 300, 360);
                 END",
            )
            .unwrap();
        let err = store.add_patient(&patient("P1")).unwrap_err();
        assert!(matches!(err, StoreError::Exists { .. }), "{err}");
    }

    #[test]
    fn prescriptions_keep_their_customisation() {
        let store = Store::in_memory().unwrap();
        store.add_patient(&patient("P1")).unwrap();
        let rx = Prescription {
            id: 0,
            patient_id: "P1".into(),
            dose: Dose::new("figure-eight", 0.8, Some([-20.0, 430.0]), None, 3).unwrap(),
        };
        store.prescribe(&rx).unwrap();
        store
            .prescribe(&Prescription {
                dose: Dose::new("figure-eight", 0.9, Some([-20.0, 430.0]), None, 3).unwrap(),
                ..rx.clone()
            })
            .unwrap();
        let latest = store
            .latest_prescription("P1", "figure-eight")
            .unwrap()
            .unwrap();
        assert_eq!(
            (
                latest.dose.scale(),
                latest.dose.centre_mm(),
                latest.dose.repetitions()
            ),
            (0.9, Some([-20.0, 430.0]), 3)
        );
        assert!(
            store
                .prescribe(&Prescription {
                    patient_id: "P2".into(),
                    ..rx
                })
                .is_err()
        );
    }

    /// Issue 27: a stored scale of 1e-9 passed the store's own check (any positive number)
    /// and was refused by the preflight (below 0.05). The store now reads a row through the
    /// dose's one check, so the row is damaged, named with its value and the limit.
    #[test]
    fn a_scale_of_1e_9_is_refused_by_the_store_as_by_preflight() {
        let store = Store::in_memory().unwrap();
        store.add_patient(&patient("P1")).unwrap();
        let rx = store
            .prescribe(&Prescription {
                id: 0,
                patient_id: "P1".into(),
                dose: Dose::new("circle", 1.0, None, None, 2).unwrap(),
            })
            .unwrap();
        store
            .conn
            .execute("UPDATE prescriptions SET scale = 1e-9", [])
            .unwrap();
        match store.prescriptions("P1").unwrap_err() {
            StoreError::Corrupt { table, id, reason } => {
                assert_eq!((table, id), ("prescriptions", rx.id.to_string()));
                assert_eq!(reason, "scale 0.000000001 is below the smallest, 0.05");
            }
            other => panic!("{other}"),
        }
    }

    /// A repetition count no `u32` holds is refused with its value, not wrapped.
    #[test]
    fn a_stored_count_out_of_range_is_refused_with_its_value() {
        let store = Store::in_memory().unwrap();
        store.add_patient(&patient("P1")).unwrap();
        store
            .prescribe(&Prescription {
                id: 0,
                patient_id: "P1".into(),
                dose: Dose::new("circle", 1.0, None, None, 2).unwrap(),
            })
            .unwrap();
        store
            .conn
            .execute("UPDATE prescriptions SET repetitions = 4294967297", [])
            .unwrap();
        let err = store.prescriptions("P1").unwrap_err().to_string();
        assert!(
            err.contains("4294967297 repetitions is outside 1..=1000"),
            "{err}"
        );
    }

    /// A prescription's JSON: the dose's one spelling beside the row's keys, and the older
    /// keys (`centre_mm`, `period_s`, `repeat`) still read.
    #[test]
    fn a_prescription_s_json_reads_the_old_keys() {
        let rx = Prescription {
            id: 4,
            patient_id: "P1".into(),
            dose: Dose::new("elbow", 0.5, Some([0.0, 410.0]), Some(7.0), 2).unwrap(),
        };
        let json = serde_json::to_string(&rx).unwrap();
        assert_eq!(
            json,
            r#"{"id":4,"patient_id":"P1","exercise":"elbow","scale":0.5,"center_mm":[0.0,410.0],"duration_s":7.0,"repetitions":2}"#
        );
        let old: Prescription = serde_json::from_str(
            r#"{"id":4,"patient_id":"P1","exercise":"elbow","scale":0.5,"centre_mm":[0.0,410.0],"period_s":7.0,"repeat":2}"#,
        )
        .unwrap();
        assert_eq!(old, rx);
    }
}
