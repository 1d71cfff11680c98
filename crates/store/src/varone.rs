//! VARONE's per-patient resistance levels: one row per patient, set by
//! `patient prescribe ... --varone-levels P,D,F` or pulled from the clinic (its VARONE
//! prescription, `docs/clinic.md`), and read by the wrist's sessions. Whichever was set last
//! is played: a level set on the device stays until the clinic prescribes anew.

use nurse_controller::varone::{LevelScale, PatientResistance};
use rusqlite::{OptionalExtension, params};

use super::{Pulled, Store, StoreError};

/// A patient's VARONE levels as the clinic prescribed them (its latest for the patient).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct PulledVaroneLevels {
    /// The clinic's id of the prescription.
    pub uuid: String,
    /// The patient's stable id.
    pub patient_uuid: String,
    /// `[pronosupination, deviation, flexion]`, as the clinic holds them (checked here).
    pub levels: [i32; 3],
}

/// The top of the stored levels' scale (the schema's CHECK says the same).
pub(super) const MAX_LEVEL: u8 = 10;

impl Store {
    /// Sets patient `patient_id`'s VARONE levels, `[pronosupination, deviation, flexion]`,
    /// replacing the ones stored.
    ///
    /// # Errors
    /// [`StoreError::NotFound`] for an unknown patient; a level above the default scale's top
    /// is refused by the schema (the command line checks it first).
    pub fn set_varone_levels(
        &self,
        patient_id: &str,
        resistance: &PatientResistance,
    ) -> Result<(), StoreError> {
        self.patient(patient_id)?;
        let [p, d, f] = resistance.levels;
        self.conn.execute(
            "INSERT INTO varone_levels (patient_id, pronosupination, deviation, flexion)
             VALUES (?1, ?2, ?3, ?4)
             ON CONFLICT (patient_id) DO UPDATE SET pronosupination = ?2, deviation = ?3,
                 flexion = ?4, from_clinic = 0,
                 updated_at = strftime('%Y-%m-%dT%H:%M:%SZ', 'now')",
            params![patient_id, p, d, f],
        )?;
        Ok(())
    }

    /// Stores the clinic's VARONE prescriptions, the latest per patient: a new or amended one
    /// replaces the patient's levels (the device's own too: the clinic prescribed after them);
    /// one the device has applied already changes nothing (levels set on the device since
    /// stay); levels the clinic set and withdrew are removed. One for a patient the device does
    /// not have, or with a level off the scale, is refused. One transaction.
    ///
    /// # Errors
    /// A database error.
    pub fn store_pulled_varone_levels(
        &self,
        pulled: &[PulledVaroneLevels],
    ) -> Result<Pulled, StoreError> {
        let tx = self.conn.unchecked_transaction()?;
        let mut report = Pulled::default();
        let mut kept: Vec<String> = Vec::new();
        for rx in pulled {
            let patient: Option<String> = tx
                .query_row(
                    "SELECT id FROM patients WHERE uuid = ?1",
                    [&rx.patient_uuid],
                    |r| r.get(0),
                )
                .optional()?;
            let on_scale = rx
                .levels
                .iter()
                .all(|l| (0..=i32::from(MAX_LEVEL)).contains(l));
            let Some(patient_id) = patient.filter(|_| on_scale) else {
                report.refused += 1;
                continue;
            };
            let [p, d, f] = rx.levels;
            report.written += tx.execute(
                "INSERT INTO varone_levels (patient_id, pronosupination, deviation, flexion,
                     from_clinic, clinic_uuid)
                 VALUES (?1, ?2, ?3, ?4, 1, ?5)
                 ON CONFLICT (patient_id) DO UPDATE SET pronosupination = excluded.pronosupination,
                     deviation = excluded.deviation, flexion = excluded.flexion, from_clinic = 1,
                     clinic_uuid = excluded.clinic_uuid,
                     updated_at = strftime('%Y-%m-%dT%H:%M:%SZ', 'now')
                 WHERE varone_levels.clinic_uuid IS NOT excluded.clinic_uuid
                    OR (varone_levels.from_clinic = 1
                        AND (varone_levels.pronosupination, varone_levels.deviation,
                             varone_levels.flexion)
                            IS NOT (excluded.pronosupination, excluded.deviation,
                             excluded.flexion))",
                params![patient_id, p, d, f, rx.uuid],
            )?;
            kept.push(patient_id);
        }
        let mut stmt = tx.prepare("SELECT patient_id FROM varone_levels WHERE from_clinic = 1")?;
        let from_clinic: Vec<String> = stmt
            .query_map([], |r| r.get(0))?
            .collect::<Result<_, _>>()?;
        drop(stmt);
        for patient_id in from_clinic.iter().filter(|p| !kept.contains(p)) {
            report.removed += tx.execute(
                "DELETE FROM varone_levels WHERE patient_id = ?1 AND from_clinic = 1",
                [patient_id],
            )?;
        }
        tx.commit()?;
        Ok(report)
    }

    /// Patient `patient_id`'s VARONE levels on the default scale, or `None` if none were set.
    ///
    /// # Errors
    /// [`StoreError::NotFound`] for an unknown patient; [`StoreError::Corrupt`] for a stored
    /// level the scale does not have (a hand-edited row).
    pub fn varone_levels(&self, patient_id: &str) -> Result<Option<PatientResistance>, StoreError> {
        self.patient(patient_id)?;
        let row: Option<[i64; 3]> = self
            .conn
            .query_row(
                "SELECT pronosupination, deviation, flexion FROM varone_levels
                 WHERE patient_id = ?1",
                [patient_id],
                |r| Ok([r.get(0)?, r.get(1)?, r.get(2)?]),
            )
            .optional()?;
        let Some(row) = row else {
            return Ok(None);
        };
        let mut levels = [0u8; 3];
        for (slot, &v) in levels.iter_mut().zip(&row) {
            *slot = u8::try_from(v)
                .ok()
                .filter(|l| *l <= MAX_LEVEL)
                .ok_or_else(|| StoreError::Corrupt {
                    table: "varone_levels",
                    id: patient_id.to_owned(),
                    reason: format!("level {v} is not one of 0..={MAX_LEVEL}"),
                })?;
        }
        Ok(Some(PatientResistance {
            scale: LevelScale::DEFAULT,
            levels,
        }))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::fixtures::store_with_patient;
    use crate::{SessionStart, VaroneFigures};

    #[test]
    fn levels_are_set_replaced_and_read_back() {
        assert_eq!(LevelScale::DEFAULT.max_level(), MAX_LEVEL);
        let store = store_with_patient();
        assert_eq!(store.varone_levels("P1").unwrap(), None);
        let mut r = PatientResistance::uniform(3).unwrap();
        r.levels = [2, 4, 6];
        store.set_varone_levels("P1", &r).unwrap();
        assert_eq!(store.varone_levels("P1").unwrap(), Some(r));
        r.levels = [0, 0, 10];
        store.set_varone_levels("P1", &r).unwrap();
        assert_eq!(
            store.varone_levels("P1").unwrap().unwrap().levels,
            [0, 0, 10]
        );
        assert!(matches!(
            store.set_varone_levels("P9", &r),
            Err(StoreError::NotFound { .. })
        ));
        // The schema refuses a level beyond the scale, whoever writes it.
        let bad = store.conn.execute(
            "UPDATE varone_levels SET deviation = 11 WHERE patient_id = 'P1'",
            [],
        );
        assert!(bad.is_err());
    }

    #[test]
    fn a_session_carries_varone_figures_beside_nurses() {
        let store = store_with_patient();
        let id = store
            .begin_session(&SessionStart {
                patient_id: Some("P1".into()),
                exercise: "varone-flexion".into(),
                log_path: None,
            })
            .unwrap();
        assert_eq!(store.session(id).unwrap().varone, None);
        let figures = VaroneFigures {
            motion: "flexion".into(),
            levels: [1, 2, 3],
            rms_error_deg: Some(1.25),
            range_of_motion_deg: Some([4.0, 5.5, 38.25]),
            sparc: Some(-1.6),
        };
        store.record_varone(id, &figures).unwrap();
        assert_eq!(store.session(id).unwrap().varone, Some(figures.clone()));
        assert_eq!(store.sessions(Some("P1")).unwrap()[0].varone, Some(figures));
        store
            .conn
            .execute(
                "UPDATE sessions SET varone_levels = '1,2' WHERE id = ?1",
                [id],
            )
            .unwrap();
        assert!(matches!(store.session(id), Err(StoreError::Corrupt { .. })));
    }

    #[test]
    fn the_clinics_levels_are_applied_once_and_the_devices_kept_until_it_prescribes_anew() {
        let store = store_with_patient();
        let uuid = store.patient_to_sync("P1").unwrap().uuid;
        let rx = |id: &str, levels| PulledVaroneLevels {
            uuid: id.into(),
            patient_uuid: uuid.clone(),
            levels,
        };
        let levels = |s: &Store| s.varone_levels("P1").unwrap().map(|r| r.levels);
        let first = [rx("c1", [3, 2, 5])];
        assert_eq!(store.store_pulled_varone_levels(&first).unwrap().written, 1);
        assert_eq!(levels(&store), Some([3, 2, 5]));
        // Pulled again: nothing to write.
        assert_eq!(store.store_pulled_varone_levels(&first).unwrap().written, 0);
        // Set on the device afterwards: kept while the clinic's prescription is the same.
        let mut own = PatientResistance::uniform(1).unwrap();
        own.levels = [1, 1, 1];
        store.set_varone_levels("P1", &own).unwrap();
        assert_eq!(store.store_pulled_varone_levels(&first).unwrap().written, 0);
        assert_eq!(levels(&store), Some([1, 1, 1]));
        // Withdrawn at the clinic: the device's own levels are not the clinic's to remove.
        assert_eq!(store.store_pulled_varone_levels(&[]).unwrap().removed, 0);
        // A new prescription replaces them; its withdrawal removes it.
        let second = [rx("c2", [0, 4, 9])];
        assert_eq!(
            store.store_pulled_varone_levels(&second).unwrap().written,
            1
        );
        assert_eq!(levels(&store), Some([0, 4, 9]));
        // Amended at the clinic (same id, other levels): applied.
        let amended = [rx("c2", [0, 4, 8])];
        assert_eq!(
            store.store_pulled_varone_levels(&amended).unwrap().written,
            1
        );
        assert_eq!(levels(&store), Some([0, 4, 8]));
        assert_eq!(store.store_pulled_varone_levels(&[]).unwrap().removed, 1);
        assert_eq!(levels(&store), None);
        // Off the scale, or for a patient the device does not have: refused, nothing written.
        let bad = [
            rx("c3", [0, 11, 2]),
            PulledVaroneLevels {
                patient_uuid: "00000000-0000-4000-8000-000000000000".into(),
                ..rx("c4", [1, 1, 1])
            },
        ];
        let report = store.store_pulled_varone_levels(&bad).unwrap();
        assert_eq!((report.written, report.refused), (0, 2));
        assert_eq!(levels(&store), None);
    }
}
