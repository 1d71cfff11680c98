//! Assist as needed's per-patient level: one row per patient, where the progression rule
//! (`nurse_controller::assist::Progression`) left it after their last assisted session, read
//! by the next `exercise run --patient` that gives no `--assist` (`docs/assist.md`).

use nurse_controller::assist::AssistLevel;
use rusqlite::{OptionalExtension, params};

use super::{Store, StoreError};

impl Store {
    /// Sets patient `patient_id`'s assist level, replacing the one stored.
    ///
    /// # Errors
    /// [`StoreError::NotFound`] for an unknown patient.
    pub fn set_assist_level(&self, patient_id: &str, level: AssistLevel) -> Result<(), StoreError> {
        self.patient(patient_id)?;
        self.conn.execute(
            "INSERT INTO assist_levels (patient_id, level) VALUES (?1, ?2)
             ON CONFLICT (patient_id) DO UPDATE SET level = ?2,
                 updated_at = strftime('%Y-%m-%dT%H:%M:%SZ', 'now')",
            params![patient_id, level.percent()],
        )?;
        Ok(())
    }

    /// Patient `patient_id`'s assist level, or `None` if none was stored (they have had no
    /// assisted session).
    ///
    /// # Errors
    /// [`StoreError::NotFound`] for an unknown patient; [`StoreError::Corrupt`] for a stored
    /// level outside -100 ..= 100 (a hand-edited row the schema let through).
    pub fn assist_level(&self, patient_id: &str) -> Result<Option<AssistLevel>, StoreError> {
        self.patient(patient_id)?;
        let level: Option<i64> = self
            .conn
            .query_row(
                "SELECT level FROM assist_levels WHERE patient_id = ?1",
                [patient_id],
                |r| r.get(0),
            )
            .optional()?;
        level
            .map(|v| {
                i32::try_from(v)
                    .ok()
                    .and_then(|v| AssistLevel::new(v).ok())
                    .ok_or_else(|| StoreError::Corrupt {
                        table: "assist_levels",
                        id: patient_id.to_owned(),
                        reason: format!("level {v} is not one of -100..=100"),
                    })
            })
            .transpose()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::fixtures::store_with_patient;

    #[test]
    fn a_level_is_set_replaced_read_back_and_checked() {
        let store = store_with_patient();
        assert_eq!(store.assist_level("P1").unwrap(), None);
        let l = |p| AssistLevel::new(p).unwrap();
        store.set_assist_level("P1", l(60)).unwrap();
        assert_eq!(store.assist_level("P1").unwrap(), Some(l(60)));
        store.set_assist_level("P1", l(-30)).unwrap();
        assert_eq!(store.assist_level("P1").unwrap(), Some(l(-30)));
        assert!(matches!(
            store.set_assist_level("P9", l(50)),
            Err(StoreError::NotFound { .. })
        ));
        assert!(matches!(
            store.assist_level("P9"),
            Err(StoreError::NotFound { .. })
        ));
        // The schema refuses a level out of range, whoever writes it.
        let bad = store.conn.execute(
            "UPDATE assist_levels SET level = 101 WHERE patient_id = 'P1'",
            [],
        );
        assert!(bad.is_err());
        // Erasing the patient erases their level.
        store
            .conn
            .execute("DELETE FROM patients WHERE id = 'P1'", [])
            .unwrap();
        let left: i64 = store
            .conn
            .query_row("SELECT count(*) FROM assist_levels", [], |r| r.get(0))
            .unwrap();
        assert_eq!(left, 0);
    }
}
