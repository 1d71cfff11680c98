//! VARONE's per-patient resistance levels: one row per patient, set by
//! `patient prescribe ... --varone-levels P,D,F` and read by the wrist's sessions.

use nurse_controller::varone::{LevelScale, PatientResistance};
use rusqlite::{OptionalExtension, params};

use super::{Store, StoreError};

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
                 flexion = ?4, updated_at = strftime('%Y-%m-%dT%H:%M:%SZ', 'now')",
            params![patient_id, p, d, f],
        )?;
        Ok(())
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
}
