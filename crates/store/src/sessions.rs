//! The session history: one row per run on the device, written when it starts and completed
//! when it ends.

use rusqlite::{OptionalExtension as _, Row, params};
use serde::Serialize;

use super::outbox::RepetitionFigures;
use super::{Store, StoreError};

/// What is known when a run starts.
#[derive(Debug, Clone, PartialEq)]
pub struct SessionStart {
    /// The patient, if the run is for one.
    pub patient_id: Option<String>,
    /// Exercise (or mode) name.
    pub exercise: String,
    /// The run's MCAP log.
    pub log_path: Option<String>,
}

/// How a run ended.
#[derive(Debug, Clone, PartialEq)]
pub struct SessionEnd {
    /// `completed`, `estop` or `fault` (the vocabulary of `exercise run`'s `stopped`).
    pub stopped: &'static str,
    /// For a stop, the one-line reason.
    pub reason: Option<String>,
    /// RMS tracking error at F, mm.
    pub rms_error_mm: Option<f64>,
    /// Largest tracking error at F, mm.
    pub max_error_mm: Option<f64>,
    /// The run's full JSON result.
    pub summary_json: Option<String>,
    /// The figures of each repetition played.
    pub repetitions: Vec<RepetitionFigures>,
}

/// A stored session.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Session {
    /// Row id.
    pub id: i64,
    /// The patient, if any.
    pub patient_id: Option<String>,
    /// Exercise (or mode) name.
    pub exercise: String,
    /// Start (UTC, RFC 3339).
    pub started_at: String,
    /// End (UTC, RFC 3339); `None` while running or if the process died.
    pub ended_at: Option<String>,
    /// `running`, `completed`, `estop` or `fault`.
    pub stopped: String,
    /// The reason of a stop.
    pub reason: Option<String>,
    /// The MCAP log.
    pub log_path: Option<String>,
    /// RMS tracking error at F, mm.
    pub rms_error_mm: Option<f64>,
    /// Largest tracking error at F, mm.
    pub max_error_mm: Option<f64>,
    /// VARONE's figures, for a session in which the wrist worked too.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub varone: Option<VaroneFigures>,
    /// The hand's speed and smoothness over the exercise (migration 5: older rows have none).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub hand: Option<HandFigures>,
}

/// What a session records of VARONE, beside NURSE's figures.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct VaroneFigures {
    /// The exercised wrist joint (`pronosupination`, `deviation`, `flexion`).
    pub motion: String,
    /// The resistance levels, `[pronosupination, deviation, flexion]`.
    pub levels: [u8; 3],
    /// RMS of the exercised joint's anatomical angle against the prescription, deg.
    pub rms_error_deg: Option<f64>,
    /// Range of motion per joint, `[pronosupination, deviation, flexion]`, deg (highest minus
    /// lowest angle reached; `None` for a session stored before migration 5).
    pub range_of_motion_deg: Option<[f64; 3]>,
    /// SPARC of the exercised joint's speed (closer to 0 is smoother).
    pub sparc: Option<f64>,
}

/// The arm's hand (F, measured) over a session's exercise: how fast and how smoothly it moved.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct HandFigures {
    /// Path length over duration, mm/s.
    pub mean_speed_mm_s: f64,
    /// Largest speed between two consecutive samples, mm/s.
    pub peak_speed_mm_s: f64,
    /// SPARC of the speed profile (closer to 0 is smoother); `None` if it could not be taken
    /// (a hand that never moved).
    pub sparc: Option<f64>,
}

/// `"P,D,F"` as the three levels, or why not.
fn levels_of(text: &str) -> Result<[u8; 3], String> {
    let parts: Vec<&str> = text.split(',').collect();
    let [p, d, f] = parts.as_slice() else {
        return Err(format!("varone_levels '{text}' is not three levels P,D,F"));
    };
    let level = |v: &str| {
        v.parse::<u8>()
            .ok()
            .filter(|l| *l <= super::varone::MAX_LEVEL)
            .ok_or_else(|| format!("varone_levels '{text}': '{v}' is not a level 0..=10"))
    };
    Ok([level(p)?, level(d)?, level(f)?])
}

fn session_from_row(r: &Row<'_>) -> rusqlite::Result<Result<Session, StoreError>> {
    super::read_row("sessions", r, "id", session_fields)
}

fn session_fields(r: &Row<'_>) -> rusqlite::Result<Session> {
    Ok(Session {
        id: r.get("id")?,
        patient_id: r.get("patient_id")?,
        exercise: r.get("exercise")?,
        started_at: r.get("started_at")?,
        ended_at: r.get("ended_at")?,
        stopped: r.get("stopped")?,
        reason: r.get("reason")?,
        log_path: r.get("log_path")?,
        rms_error_mm: r.get("rms_error_mm")?,
        max_error_mm: r.get("max_error_mm")?,
        varone: None,
        hand: hand_fields(r)?,
    })
}

fn hand_fields(r: &Row<'_>) -> rusqlite::Result<Option<HandFigures>> {
    let mean: Option<f64> = r.get("hand_mean_speed_mm_s")?;
    let peak: Option<f64> = r.get("hand_peak_speed_mm_s")?;
    let sparc: Option<f64> = r.get("hand_sparc")?;
    Ok(mean.zip(peak).map(|(mean, peak)| HandFigures {
        mean_speed_mm_s: mean,
        peak_speed_mm_s: peak,
        sparc,
    }))
}

/// The session with its VARONE columns read: a session that names a wrist motion has its
/// levels, and levels that are not three of 0..=10 make the row damaged.
fn with_varone(r: &Row<'_>) -> rusqlite::Result<Result<Session, StoreError>> {
    let session = match session_from_row(r)? {
        Ok(s) => s,
        Err(e) => return Ok(Err(e)),
    };
    let motion: Option<String> = r.get("varone_motion")?;
    let levels: Option<String> = r.get("varone_levels")?;
    let rms_error_deg: Option<f64> = r.get("varone_rms_error_deg")?;
    let range: [Option<f64>; 3] = [
        r.get("varone_rom_pronosupination_deg")?,
        r.get("varone_rom_deviation_deg")?,
        r.get("varone_rom_flexion_deg")?,
    ];
    let sparc: Option<f64> = r.get("varone_sparc")?;
    let Some(motion) = motion else {
        return Ok(Ok(session));
    };
    let corrupt = |reason: String| StoreError::Corrupt {
        table: "sessions",
        id: session.id.to_string(),
        reason,
    };
    let levels = match levels.as_deref().map(levels_of) {
        Some(Ok(l)) => l,
        Some(Err(reason)) => return Ok(Err(corrupt(reason))),
        None => return Ok(Err(corrupt("varone_motion without varone_levels".into()))),
    };
    Ok(Ok(Session {
        varone: Some(VaroneFigures {
            motion,
            levels,
            rms_error_deg,
            range_of_motion_deg: match range {
                [Some(p), Some(d), Some(f)] => Some([p, d, f]),
                _ => None,
            },
            sparc,
        }),
        ..session
    }))
}

const SESSION_COLUMNS: &str = "id, patient_id, exercise, started_at, ended_at, stopped, reason, \
                               log_path, rms_error_mm, max_error_mm, varone_motion, \
                               varone_levels, varone_rms_error_deg, \
                               varone_rom_pronosupination_deg, varone_rom_deviation_deg, \
                               varone_rom_flexion_deg, varone_sparc, hand_mean_speed_mm_s, \
                               hand_peak_speed_mm_s, hand_sparc";

impl Store {
    /// Records the start of a run and returns its session id.
    ///
    /// # Errors
    /// [`StoreError::NotFound`] for an unknown patient.
    pub fn begin_session(&self, start: &SessionStart) -> Result<i64, StoreError> {
        if let Some(id) = &start.patient_id {
            self.patient(id)?;
        }
        self.conn.execute(
            "INSERT INTO sessions (patient_id, exercise, log_path) VALUES (?1, ?2, ?3)",
            params![start.patient_id, start.exercise, start.log_path],
        )?;
        Ok(self.conn.last_insert_rowid())
    }

    /// Records how session `id` ended.
    ///
    /// # Errors
    /// [`StoreError::NotFound`] for an unknown session.
    pub fn end_session(&self, id: i64, end: &SessionEnd) -> Result<(), StoreError> {
        // One transaction: the session's end, its repetitions and its place in the outbox.
        let tx = self.conn.unchecked_transaction()?;
        let changed = tx.execute(
            "UPDATE sessions SET ended_at = strftime('%Y-%m-%dT%H:%M:%SZ', 'now'), stopped = ?2,
                 reason = ?3, rms_error_mm = ?4, max_error_mm = ?5, summary_json = ?6
             WHERE id = ?1",
            params![
                id,
                end.stopped,
                end.reason,
                end.rms_error_mm,
                end.max_error_mm,
                end.summary_json
            ],
        )?;
        if changed == 0 {
            return Err(StoreError::NotFound {
                what: "session",
                key: id.to_string(),
            });
        }
        for rep in &end.repetitions {
            tx.execute(
                "INSERT INTO session_repetitions
                     (session_id, repetition, uuid, duration_s, rms_error_mm, max_error_mm)
                 VALUES (?1, ?2, ?3, ?4, ?5, ?6)",
                params![
                    id,
                    rep.repetition,
                    uuid::Uuid::new_v4().to_string(),
                    rep.duration_s,
                    rep.rms_error_mm,
                    rep.max_error_mm
                ],
            )?;
        }
        tx.commit()?;
        Ok(())
    }

    /// Session `id`.
    ///
    /// # Errors
    /// [`StoreError::NotFound`] if there is none.
    pub fn session(&self, id: i64) -> Result<Session, StoreError> {
        self.conn
            .query_row(
                &format!("SELECT {SESSION_COLUMNS} FROM sessions WHERE id = ?1"),
                [id],
                with_varone,
            )
            .optional()?
            .transpose()?
            .ok_or_else(|| StoreError::NotFound {
                what: "session",
                key: id.to_string(),
            })
    }

    /// The full JSON result stored when session `id` ended (`None` while it runs).
    ///
    /// # Errors
    /// [`StoreError::NotFound`] if there is no session `id`.
    pub fn session_summary(&self, id: i64) -> Result<Option<String>, StoreError> {
        self.conn
            .query_row(
                "SELECT summary_json FROM sessions WHERE id = ?1",
                [id],
                |r| r.get(0),
            )
            .optional()?
            .ok_or_else(|| StoreError::NotFound {
                what: "session",
                key: id.to_string(),
            })
    }

    /// Sessions in the order they started, all of them or one patient's.
    ///
    /// # Errors
    /// A database error.
    pub fn sessions(&self, patient_id: Option<&str>) -> Result<Vec<Session>, StoreError> {
        let mut stmt = self.conn.prepare(&format!(
            "SELECT {SESSION_COLUMNS} FROM sessions
             WHERE ?1 IS NULL OR patient_id = ?1 ORDER BY started_at, id"
        ))?;
        let rows = stmt.query_map([patient_id], with_varone)?;
        rows.map(|r| r?).collect()
    }

    /// Records VARONE's figures on session `id`.
    ///
    /// # Errors
    /// [`StoreError::NotFound`] for an unknown session.
    pub fn record_varone(&self, id: i64, figures: &VaroneFigures) -> Result<(), StoreError> {
        let [p, d, f] = figures.levels;
        let range = figures.range_of_motion_deg;
        let changed = self.conn.execute(
            "UPDATE sessions SET varone_motion = ?2, varone_levels = ?3, varone_rms_error_deg = ?4,
                 varone_rom_pronosupination_deg = ?5, varone_rom_deviation_deg = ?6,
                 varone_rom_flexion_deg = ?7, varone_sparc = ?8
             WHERE id = ?1",
            params![
                id,
                figures.motion,
                format!("{p},{d},{f}"),
                figures.rms_error_deg,
                range.map(|r| r[0]),
                range.map(|r| r[1]),
                range.map(|r| r[2]),
                figures.sparc,
            ],
        )?;
        found(changed, id)
    }

    /// Records the hand's speed and smoothness over session `id`'s exercise.
    ///
    /// # Errors
    /// [`StoreError::NotFound`] for an unknown session.
    pub fn record_hand(&self, id: i64, figures: &HandFigures) -> Result<(), StoreError> {
        let changed = self.conn.execute(
            "UPDATE sessions SET hand_mean_speed_mm_s = ?2, hand_peak_speed_mm_s = ?3,
                 hand_sparc = ?4
             WHERE id = ?1",
            params![
                id,
                figures.mean_speed_mm_s,
                figures.peak_speed_mm_s,
                figures.sparc
            ],
        )?;
        found(changed, id)
    }
}

/// `Ok` if an update of session `id` changed a row, else [`StoreError::NotFound`].
fn found(changed: usize, id: i64) -> Result<(), StoreError> {
    if changed == 0 {
        return Err(StoreError::NotFound {
            what: "session",
            key: id.to_string(),
        });
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_session_is_written_at_start_and_completed_at_end() {
        let store = crate::fixtures::store_with_patient();
        let start = SessionStart {
            patient_id: Some("P1".into()),
            exercise: "figure-eight".into(),
            log_path: Some("run.mcap".into()),
        };
        let id = store.begin_session(&start).unwrap();
        let running = store.session(id).unwrap();
        assert_eq!(
            (running.stopped.as_str(), running.ended_at.as_deref()),
            ("running", None)
        );
        store
            .end_session(
                id,
                &SessionEnd {
                    stopped: "completed",
                    reason: None,
                    rms_error_mm: Some(0.4),
                    max_error_mm: Some(1.1),
                    summary_json: Some("{}".into()),
                    repetitions: Vec::new(),
                },
            )
            .unwrap();
        let done = store.session(id).unwrap();
        assert_eq!(done.stopped, "completed");
        assert_eq!(done.rms_error_mm, Some(0.4));
        assert!(done.ended_at.is_some());
        store
            .begin_session(&SessionStart {
                patient_id: None,
                ..start.clone()
            })
            .unwrap();
        assert_eq!(store.sessions(Some("P1")).unwrap().len(), 1);
        assert_eq!(store.sessions(None).unwrap().len(), 2);
        assert!(
            store
                .begin_session(&SessionStart {
                    patient_id: Some("P9".into()),
                    ..start
                })
                .is_err()
        );
    }

    #[test]
    fn a_session_carries_the_hands_speed_and_smoothness() {
        let store = crate::fixtures::store_with_patient();
        let id = store
            .begin_session(&SessionStart {
                patient_id: Some("P1".into()),
                exercise: "circle".into(),
                log_path: None,
            })
            .unwrap();
        // A session of a store before migration 5, or one not yet ended: none.
        assert_eq!(store.session(id).unwrap().hand, None);
        let hand = HandFigures {
            mean_speed_mm_s: 42.5,
            peak_speed_mm_s: 97.0,
            sparc: Some(-1.75),
        };
        store.record_hand(id, &hand).unwrap();
        assert_eq!(store.session(id).unwrap().hand, Some(hand));
        assert!(matches!(
            store.record_hand(id + 1, &hand),
            Err(StoreError::NotFound { .. })
        ));
    }

    #[test]
    fn an_unknown_stop_word_is_refused_by_the_schema() {
        let store = Store::in_memory().unwrap();
        let id = store
            .begin_session(&SessionStart {
                patient_id: None,
                exercise: "x".into(),
                log_path: None,
            })
            .unwrap();
        let end = SessionEnd {
            stopped: "exploded",
            reason: None,
            rms_error_mm: None,
            max_error_mm: None,
            summary_json: None,
            repetitions: Vec::new(),
        };
        assert!(store.end_session(id, &end).is_err());
    }
}
