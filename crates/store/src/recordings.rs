//! Paths recorded in learning mode: time-stamped motor angles, kept for replay.

use rusqlite::{OptionalExtension as _, params};
use serde::{Deserialize, Serialize};

use super::{Store, StoreError};

/// One recorded sample.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct RecordingSample {
    /// Time since the recording started, s.
    pub t_s: f64,
    /// Motor M1, rad.
    pub theta1_rad: f64,
    /// Motor M2, rad.
    pub theta2_rad: f64,
}

/// A stored recording.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Recording {
    /// Its name, the key for replay.
    pub name: String,
    /// The patient it was recorded with, if any.
    pub patient_id: Option<String>,
    /// Samples in time order.
    pub samples: Vec<RecordingSample>,
    /// When it was stored (UTC, RFC 3339).
    pub created_at: String,
}

impl Recording {
    /// Length in time, s.
    #[must_use]
    pub fn duration_s(&self) -> f64 {
        self.samples.last().map_or(0.0, |s| s.t_s)
    }
}

impl Store {
    /// Stores a recording under a new name.
    ///
    /// # Errors
    /// [`StoreError::Exists`] if the name is taken.
    pub fn save_recording(&self, rec: &Recording) -> Result<(), StoreError> {
        if self.recording(&rec.name).is_ok() {
            return Err(StoreError::Exists {
                what: "recording",
                key: rec.name.clone(),
            });
        }
        let json = serde_json::to_string(&rec.samples).expect("samples serialise");
        self.conn
            .execute(
                "INSERT INTO recordings (name, patient_id, duration_s, samples_json)
             VALUES (?1, ?2, ?3, ?4)",
                params![rec.name, rec.patient_id, rec.duration_s(), json],
            )
            .map_err(super::taken("recording", &rec.name))?;
        Ok(())
    }

    /// The recording called `name`, checked for finite, time-ordered samples.
    ///
    /// # Errors
    /// [`StoreError::NotFound`], or [`StoreError::Corrupt`] for samples that cannot be replayed.
    pub fn recording(&self, name: &str) -> Result<Recording, StoreError> {
        let row: Option<(Option<String>, String, String)> = self
            .conn
            .query_row(
                "SELECT patient_id, samples_json, created_at FROM recordings WHERE name = ?1",
                [name],
                |r| Ok((r.get(0)?, r.get(1)?, r.get(2)?)),
            )
            .optional()
            .map_err(super::damaged("recordings", name))?;
        let (patient_id, json, created_at) = row.ok_or_else(|| StoreError::NotFound {
            what: "recording",
            key: name.to_owned(),
        })?;
        let corrupt = |reason: String| StoreError::Corrupt {
            table: "recordings",
            id: name.to_owned(),
            reason,
        };
        let samples: Vec<RecordingSample> =
            serde_json::from_str(&json).map_err(|e| corrupt(format!("samples: {e}")))?;
        for (i, pair) in samples.windows(2).enumerate() {
            if pair[1].t_s.partial_cmp(&pair[0].t_s) != Some(std::cmp::Ordering::Greater) {
                return Err(corrupt(format!(
                    "sample {} is not later than sample {i}",
                    i + 1
                )));
            }
        }
        if let Some(i) = samples.iter().position(|s| {
            !(s.t_s.is_finite() && s.theta1_rad.is_finite() && s.theta2_rad.is_finite())
        }) {
            return Err(corrupt(format!("sample {i} is not finite")));
        }
        Ok(Recording {
            name: name.to_owned(),
            patient_id,
            samples,
            created_at,
        })
    }

    /// Names and durations of every recording.
    ///
    /// # Errors
    /// A database error.
    pub fn recordings(&self) -> Result<Vec<(String, f64)>, StoreError> {
        let mut stmt = self
            .conn
            .prepare("SELECT name, duration_s FROM recordings ORDER BY name")?;
        let rows = stmt.query_map([], |r| Ok((r.get(0)?, r.get(1)?)))?;
        Ok(rows.collect::<Result<_, _>>()?)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::strategy::Strategy as _;

    fn rec(name: &str) -> Recording {
        Recording {
            name: name.into(),
            patient_id: None,
            samples: (0..5)
                .map(|i| RecordingSample {
                    t_s: f64::from(i) * 0.1,
                    theta1_rad: 2.0,
                    theta2_rad: 1.0 + f64::from(i) * 0.01,
                })
                .collect(),
            created_at: String::new(),
        }
    }

    #[test]
    fn recordings_round_trip() {
        let store = Store::in_memory().unwrap();
        store.save_recording(&rec("reach")).unwrap();
        let back = store.recording("reach").unwrap();
        assert_eq!(back.samples, rec("reach").samples);
        assert!((back.duration_s() - 0.4).abs() < 1e-12);
        assert!(store.save_recording(&rec("reach")).is_err());
        assert_eq!(store.recordings().unwrap().len(), 1);
    }

    #[test]
    fn a_damaged_recording_is_refused_with_the_reason() {
        let store = Store::in_memory().unwrap();
        store.save_recording(&rec("bad")).unwrap();
        store
            .conn
            .execute(
                "UPDATE recordings SET samples_json = '[{\"t_s\":1,\"theta1_rad\":0,\"theta2_rad\":0},{\"t_s\":0.5,\"theta1_rad\":0,\"theta2_rad\":0}]'",
                [],
            )
            .unwrap();
        let err = store.recording("bad").unwrap_err().to_string();
        assert!(err.contains("not later"), "{err}");
        store
            .conn
            .execute("UPDATE recordings SET samples_json = 'nope'", [])
            .unwrap();
        assert!(
            store
                .recording("bad")
                .unwrap_err()
                .to_string()
                .contains("samples")
        );
    }

    proptest::proptest! {
        /// Whatever a damaged row's JSON holds, reading it never panics, and what is accepted
        /// is finite and strictly in time order: what replay relies on.
        #[test]
        fn any_stored_json_is_refused_or_replayable(
            json in proptest::prop_oneof![
                proptest::prelude::any::<String>(),
                proptest::collection::vec(
                    (-1e3f64..1e3, proptest::prelude::any::<f64>(), -10f64..10.0),
                    0..6,
                )
                .prop_map(|v| serde_json::to_string(&v.iter().map(|(t, a, b)| {
                    serde_json::json!({"t_s": t, "theta1_rad": a, "theta2_rad": b})
                }).collect::<Vec<_>>()).unwrap()),
            ]
        ) {
            let store = Store::in_memory().unwrap();
            store.save_recording(&rec("r")).unwrap();
            store
                .conn
                .execute("UPDATE recordings SET samples_json = ?1", [&json])
                .unwrap();
            if let Ok(r) = store.recording("r") {
                for pair in r.samples.windows(2) {
                    proptest::prop_assert!(pair[1].t_s > pair[0].t_s);
                }
                for s in &r.samples {
                    proptest::prop_assert!(s.t_s.is_finite() && s.theta1_rad.is_finite());
                }
            }
        }
    }
}
