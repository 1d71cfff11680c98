//! The device's half of the clinic's sync in the store (`docs/clinic.md`): the outbox of
//! patients and sessions to be pushed, the records read for a push, their acknowledgement,
//! and the prescriptions pulled from the clinic.
//!
//! The outbox is filled by the schema's triggers (migration 2), not by the code that writes a
//! patient or a session: whatever writes one (a run, `patient add`, the interface), a new or
//! changed record is queued in the same transaction. An entry carries a `version`, raised at
//! each change; an acknowledgement removes the entry only if it still has the version that was
//! pushed, so a session that ends while its running copy is on the wire stays queued.

use rusqlite::{OptionalExtension as _, params};

use super::{HandFigures, Prescription, Store, StoreError, VaroneFigures, read_row};

/// What an outbox entry is for.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum OutboxItem {
    /// A patient, by its id on the device.
    Patient(String),
    /// A session, by its id on the device.
    Session(i64),
}

/// One entry of the outbox.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct OutboxEntry {
    /// The entry's row.
    pub id: i64,
    /// The version of the record queued (raised at each change).
    pub version: i64,
    /// The record.
    pub item: OutboxItem,
}

/// A patient as the clinic gets it: the pseudonym and the arm's figures, nothing else.
#[derive(Debug, Clone, PartialEq)]
pub struct PatientToSync {
    /// Stable id.
    pub uuid: String,
    /// The id the device knows the patient by (the clinic's pseudonym).
    pub id: String,
    /// `left` or `right`.
    pub arm: String,
    /// Shoulder to elbow, mm.
    pub upper_arm_mm: f64,
    /// Elbow to the middle of the hand, mm.
    pub forearm_mm: f64,
}

/// The figures of one repetition of a session.
#[derive(Debug, Clone, PartialEq)]
pub struct RepetitionFigures {
    /// 1 for the first.
    pub repetition: u32,
    /// How long it took, s.
    pub duration_s: f64,
    /// RMS tracking error at F, mm.
    pub rms_error_mm: f64,
    /// Largest tracking error at F, mm.
    pub max_error_mm: f64,
}

/// A session as the clinic gets it.
#[derive(Debug, Clone, PartialEq)]
pub struct SessionToSync {
    /// The session's id on the device.
    pub id: i64,
    /// Stable id.
    pub uuid: String,
    /// The number the clinic gave it at its first push (`None` before).
    pub device_seq: Option<i64>,
    /// The patient's stable id, if the run was for one.
    pub patient_uuid: Option<String>,
    /// Exercise (or mode) name.
    pub exercise: String,
    /// Start (UTC, RFC 3339, the device's clock).
    pub started_at: String,
    /// End; `None` while running.
    pub ended_at: Option<String>,
    /// `running`, `completed`, `estop` or `fault`.
    pub stopped: String,
    /// The reason of a stop.
    pub reason: Option<String>,
    /// The MCAP log's path.
    pub log_path: Option<String>,
    /// RMS tracking error at F, mm.
    pub rms_error_mm: Option<f64>,
    /// Largest tracking error at F, mm.
    pub max_error_mm: Option<f64>,
    /// The run's whole result, JSON.
    pub summary_json: Option<String>,
    /// VARONE's figures, for a session in which the wrist worked too.
    pub varone: Option<VaroneFigures>,
    /// The hand's speed and smoothness over the exercise.
    pub hand: Option<HandFigures>,
    /// Each repetition's figures with its stable id.
    pub repetitions: Vec<(String, RepetitionFigures)>,
}

/// A prescription as the clinic set it.
#[derive(Debug, Clone, PartialEq)]
pub struct PulledPrescription {
    /// The clinic's id of it.
    pub uuid: String,
    /// The patient's stable id.
    pub patient_uuid: String,
    /// The exercise and its dose, checked where the clinic's record entered the device.
    pub dose: nurse_controller::exercise::dose::Dose,
}

/// What storing the pulled prescriptions did.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, serde::Serialize)]
pub struct Pulled {
    /// New or changed on the device.
    pub written: usize,
    /// Withdrawn by the clinic and removed from the device.
    pub removed: usize,
    /// Refused: for a patient the device does not have, or with figures the device would not
    /// play (kept out of the store).
    pub refused: usize,
}

impl Store {
    /// The outbox: patients first, then sessions in the order the device made them.
    ///
    /// # Errors
    /// A database error.
    pub fn outbox(&self) -> Result<Vec<OutboxEntry>, StoreError> {
        let mut stmt = self.conn.prepare(
            "SELECT id, version, patient_id, session_id FROM outbox
             ORDER BY patient_id IS NULL, patient_id, session_id",
        )?;
        let rows = stmt.query_map([], |r| {
            let (patient, session): (Option<String>, Option<i64>) = (r.get(2)?, r.get(3)?);
            Ok(OutboxEntry {
                id: r.get(0)?,
                version: r.get(1)?,
                item: match (patient, session) {
                    (Some(p), _) => OutboxItem::Patient(p),
                    (None, Some(s)) => OutboxItem::Session(s),
                    (None, None) => OutboxItem::Session(0),
                },
            })
        })?;
        Ok(rows.collect::<Result<_, _>>()?)
    }

    /// Patient `id` as the clinic gets it.
    ///
    /// # Errors
    /// [`StoreError::NotFound`], or [`StoreError::Corrupt`] for a row without its UUID.
    pub fn patient_to_sync(&self, id: &str) -> Result<PatientToSync, StoreError> {
        let patient = self.patient(id)?;
        let uuid: Option<String> =
            self.conn
                .query_row("SELECT uuid FROM patients WHERE id = ?1", [id], |r| {
                    r.get(0)
                })?;
        Ok(PatientToSync {
            uuid: uuid.ok_or_else(|| missing_uuid("patients", id))?,
            id: patient.id,
            arm: patient.arm.as_str().to_owned(),
            upper_arm_mm: patient.upper_arm_mm,
            forearm_mm: patient.forearm_mm,
        })
    }

    /// Gives patient `id` the stable id `uuid` the clinic knows it by (a store made again
    /// finds its patients at the clinic under their first ids).
    ///
    /// # Errors
    /// A database error, [`StoreError::NotFound`].
    pub fn adopt_patient_uuid(&self, id: &str, uuid: &str) -> Result<(), StoreError> {
        let changed = self
            .conn
            .execute("UPDATE patients SET uuid = ?2 WHERE id = ?1", [id, uuid])?;
        if changed == 0 {
            return Err(StoreError::NotFound {
                what: "patient",
                key: id.to_owned(),
            });
        }
        Ok(())
    }

    /// Session `id` as the clinic gets it.
    ///
    /// # Errors
    /// [`StoreError::NotFound`], or [`StoreError::Corrupt`] for a damaged row.
    pub fn session_to_sync(&self, id: i64) -> Result<SessionToSync, StoreError> {
        let mut session = self
            .conn
            .query_row(
                "SELECT s.id, s.uuid, s.device_seq, p.uuid AS patient_uuid, s.exercise,
                        s.started_at, s.ended_at, s.stopped, s.reason, s.log_path,
                        s.rms_error_mm, s.max_error_mm, s.summary_json
                 FROM sessions s LEFT JOIN patients p ON p.id = s.patient_id WHERE s.id = ?1",
                [id],
                |r| {
                    read_row("sessions", r, "id", |r| {
                        let uuid: Option<String> = r.get("uuid")?;
                        Ok((
                            uuid,
                            SessionToSync {
                                id: r.get("id")?,
                                uuid: String::new(),
                                device_seq: r.get("device_seq")?,
                                patient_uuid: r.get("patient_uuid")?,
                                exercise: r.get("exercise")?,
                                started_at: r.get("started_at")?,
                                ended_at: r.get("ended_at")?,
                                stopped: r.get("stopped")?,
                                reason: r.get("reason")?,
                                log_path: r.get("log_path")?,
                                rms_error_mm: r.get("rms_error_mm")?,
                                max_error_mm: r.get("max_error_mm")?,
                                summary_json: r.get("summary_json")?,
                                varone: None,
                                hand: None,
                                repetitions: Vec::new(),
                            },
                        ))
                    })
                },
            )
            .optional()?
            .transpose()?
            .ok_or_else(|| StoreError::NotFound {
                what: "session",
                key: id.to_string(),
            })
            .and_then(|(uuid, mut s)| {
                s.uuid = uuid.ok_or_else(|| missing_uuid("sessions", id))?;
                Ok(s)
            })?;
        let mut stmt = self.conn.prepare(
            "SELECT uuid, repetition, duration_s, rms_error_mm, max_error_mm
             FROM session_repetitions WHERE session_id = ?1 ORDER BY repetition",
        )?;
        let rows = stmt.query_map([id], |r| {
            read_row("session_repetitions", r, "uuid", |r| {
                Ok((
                    r.get(0)?,
                    RepetitionFigures {
                        repetition: r.get(1)?,
                        duration_s: r.get(2)?,
                        rms_error_mm: r.get(3)?,
                        max_error_mm: r.get(4)?,
                    },
                ))
            })
        })?;
        session.repetitions = rows.map(|r| r?).collect::<Result<_, _>>()?;
        // The wrist's and the hand's figures as the session history reads them. A row whose
        // VARONE columns are damaged (hand-edited levels) goes without them rather than
        // holding up every sync; `session show` names the damage.
        match self.session(id) {
            Ok(stored) => (session.varone, session.hand) = (stored.varone, stored.hand),
            Err(StoreError::Corrupt { .. }) => {}
            Err(e) => return Err(e),
        }
        Ok(session)
    }

    /// The clinic has committed `entry`'s record: the entry leaves the outbox, unless the
    /// record changed since it was read (then it stays, to be pushed again). A session keeps
    /// the number the clinic gave it. Returns whether the entry left.
    ///
    /// # Errors
    /// A database error.
    pub fn acknowledge(
        &self,
        entry: &OutboxEntry,
        device_seq: Option<i64>,
    ) -> Result<bool, StoreError> {
        let tx = self.conn.unchecked_transaction()?;
        if let (OutboxItem::Session(id), Some(seq)) = (&entry.item, device_seq) {
            tx.execute(
                "UPDATE sessions SET device_seq = ?2 WHERE id = ?1 AND device_seq IS NOT ?2",
                params![id, seq],
            )?;
        }
        let left = tx.execute(
            "DELETE FROM outbox WHERE id = ?1 AND version = ?2",
            params![entry.id, entry.version],
        )?;
        tx.commit()?;
        Ok(left > 0)
    }

    /// Stores the prescriptions the clinic holds for this device's patients: new ones added,
    /// changed ones updated, those the clinic withdrew removed. The device's own prescriptions
    /// are left alone. One transaction.
    ///
    /// # Errors
    /// A database error.
    pub fn store_pulled_prescriptions(
        &self,
        pulled: &[PulledPrescription],
    ) -> Result<Pulled, StoreError> {
        self.store_pulled_prescriptions_if(pulled, &|_| true)
    }

    /// [`Self::store_pulled_prescriptions`], refusing (and counting as refused) a
    /// prescription `playable` says the device could not play: a dose the preflight would
    /// refuse is not kept to be refused at the session. One the device held before and can
    /// no longer play is removed with the withdrawn ones.
    ///
    /// # Errors
    /// A database error.
    pub fn store_pulled_prescriptions_if(
        &self,
        pulled: &[PulledPrescription],
        playable: &dyn Fn(&Prescription) -> bool,
    ) -> Result<Pulled, StoreError> {
        let tx = self.conn.unchecked_transaction()?;
        let mut report = Pulled::default();
        tx.execute_batch("CREATE TEMP TABLE IF NOT EXISTS pulled (uuid TEXT PRIMARY KEY)")?;
        tx.execute("DELETE FROM temp.pulled", [])?;
        for rx in pulled {
            let patient: Option<String> = tx
                .query_row(
                    "SELECT id FROM patients WHERE uuid = ?1",
                    [&rx.patient_uuid],
                    |r| r.get(0),
                )
                .optional()?;
            let Some(patient_id) = patient else {
                report.refused += 1;
                continue;
            };
            let checked = Prescription {
                id: 0,
                patient_id,
                dose: rx.dose,
            };
            if !playable(&checked) {
                report.refused += 1;
                continue;
            };
            tx.execute("INSERT INTO temp.pulled (uuid) VALUES (?1)", [&rx.uuid])?;
            report.written += tx.execute(
                "INSERT INTO prescriptions (uuid, from_clinic, patient_id, exercise, scale,
                     center_x_mm, center_y_mm, duration_s, repetitions)
                 VALUES (?1, 1, ?2, ?3, ?4, ?5, ?6, ?7, ?8)
                 ON CONFLICT (uuid) DO UPDATE SET patient_id = excluded.patient_id,
                     exercise = excluded.exercise, scale = excluded.scale,
                     center_x_mm = excluded.center_x_mm, center_y_mm = excluded.center_y_mm,
                     duration_s = excluded.duration_s, repetitions = excluded.repetitions
                 WHERE prescriptions.from_clinic = 1
                   AND (prescriptions.patient_id, prescriptions.exercise, prescriptions.scale,
                        prescriptions.center_x_mm, prescriptions.center_y_mm,
                        prescriptions.duration_s, prescriptions.repetitions)
                       IS NOT (excluded.patient_id, excluded.exercise, excluded.scale,
                        excluded.center_x_mm, excluded.center_y_mm, excluded.duration_s,
                        excluded.repetitions)",
                params![
                    rx.uuid,
                    checked.patient_id,
                    checked.dose.exercise().name(),
                    checked.dose.scale(),
                    checked.dose.centre_mm().map(|c| c[0]),
                    checked.dose.centre_mm().map(|c| c[1]),
                    checked.dose.period_s(),
                    checked.dose.repetitions(),
                ],
            )?;
        }
        report.removed = tx.execute(
            "DELETE FROM prescriptions WHERE from_clinic = 1
             AND uuid NOT IN (SELECT uuid FROM temp.pulled)",
            [],
        )?;
        tx.execute("DELETE FROM temp.pulled", [])?;
        tx.commit()?;
        Ok(report)
    }
}

fn missing_uuid(table: &'static str, id: impl ToString) -> StoreError {
    StoreError::Corrupt {
        table,
        id: id.to_string(),
        reason: "it has no uuid".to_owned(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{Arm, Patient, SessionEnd, SessionStart};
    use nurse_controller::exercise::dose::Dose;

    fn patient(id: &str) -> Patient {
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

    fn ended() -> SessionEnd {
        SessionEnd {
            stopped: "completed",
            reason: None,
            rms_error_mm: Some(0.5),
            max_error_mm: Some(1.5),
            summary_json: Some("{}".into()),
            repetitions: vec![RepetitionFigures {
                repetition: 1,
                duration_s: 10.0,
                rms_error_mm: 0.5,
                max_error_mm: 1.5,
            }],
        }
    }

    /// New and changed records are queued by the schema; a change while a push is on the wire
    /// keeps the entry; an acknowledgement of the version pushed removes it.
    #[test]
    fn records_are_queued_and_kept_until_their_version_is_acknowledged() {
        let store = Store::in_memory().unwrap();
        store.add_patient(&patient("P1")).unwrap();
        let id = store
            .begin_session(&SessionStart {
                patient_id: Some("P1".into()),
                exercise: "circle".into(),
                log_path: None,
            })
            .unwrap();
        let queued = store.outbox().unwrap();
        assert_eq!(queued.len(), 2);
        assert_eq!(queued[0].item, OutboxItem::Patient("P1".into()));
        assert_eq!(queued[1].item, OutboxItem::Session(id));
        let running = store.session_to_sync(id).unwrap();
        assert_eq!(running.uuid.len(), 36);
        assert_eq!(&running.uuid[14..15], "4");
        assert_eq!(
            running.patient_uuid,
            Some(store.patient_to_sync("P1").unwrap().uuid)
        );
        // The session ends while its running copy is pushed: the entry stays.
        store.end_session(id, &ended()).unwrap();
        assert!(!store.acknowledge(&queued[1], Some(1)).unwrap());
        assert!(store.acknowledge(&queued[0], None).unwrap());
        let left = store.outbox().unwrap();
        assert_eq!(left.len(), 1);
        assert!(left[0].version > queued[1].version);
        let done = store.session_to_sync(id).unwrap();
        assert_eq!(done.device_seq, Some(1));
        assert_eq!(done.repetitions.len(), 1);
        assert!(store.acknowledge(&left[0], Some(1)).unwrap());
        assert!(store.outbox().unwrap().is_empty());
        // A change of what the clinic gets queues the patient again; of the notes, not.
        let mut p = store.patient("P1").unwrap();
        p.notes = "private".into();
        store.update_patient(&p).unwrap();
        assert!(store.outbox().unwrap().is_empty());
        p.forearm_mm = 350.0;
        store.update_patient(&p).unwrap();
        assert_eq!(store.outbox().unwrap().len(), 1);
    }

    /// A session goes to the clinic with the wrist's and the hand's figures; one whose VARONE
    /// columns were damaged by hand goes without them instead of failing every sync.
    #[test]
    fn a_session_to_sync_carries_varone_and_the_hand_unless_damaged() {
        let store = Store::in_memory().unwrap();
        store.add_patient(&patient("P1")).unwrap();
        let id = store
            .begin_session(&SessionStart {
                patient_id: Some("P1".into()),
                exercise: "circle".into(),
                log_path: None,
            })
            .unwrap();
        let varone = VaroneFigures {
            motion: "flexion".into(),
            levels: [3, 2, 5],
            rms_error_deg: Some(1.5),
            range_of_motion_deg: None,
            sparc: None,
        };
        let hand = HandFigures {
            mean_speed_mm_s: 40.0,
            peak_speed_mm_s: 90.0,
            sparc: Some(-1.6),
        };
        store.record_varone(id, &varone).unwrap();
        store.record_hand(id, &hand).unwrap();
        store.end_session(id, &ended()).unwrap();
        let sent = store.session_to_sync(id).unwrap();
        assert_eq!((sent.varone, sent.hand), (Some(varone), Some(hand)));
        store
            .conn
            .execute(
                "UPDATE sessions SET varone_levels = '3,2' WHERE id = ?1",
                [id],
            )
            .unwrap();
        let sent = store.session_to_sync(id).unwrap();
        assert_eq!(
            (sent.varone, sent.hand, sent.rms_error_mm),
            (None, None, Some(0.5))
        );
    }

    #[test]
    fn pulled_prescriptions_are_mirrored_and_the_devices_own_kept() {
        let store = Store::in_memory().unwrap();
        store.add_patient(&patient("P1")).unwrap();
        let own = store
            .prescribe(&Prescription {
                id: 0,
                patient_id: "P1".into(),
                dose: Dose::new("circle", 1.0, None, None, 2).unwrap(),
            })
            .unwrap();
        let p1 = store.patient_to_sync("P1").unwrap().uuid;
        let rx = PulledPrescription {
            uuid: "6f1c1d3e-0000-4000-8000-000000000001".into(),
            patient_uuid: p1.clone(),
            dose: Dose::new("figure-eight", 0.8, Some([0.0, 420.0]), Some(12.0), 3).unwrap(),
        };
        // A prescription a device may not play is refused by its owner's check.
        let bad = PulledPrescription {
            uuid: "6f1c1d3e-0000-4000-8000-000000000002".into(),
            dose: Dose::new("circle", 1.0, None, None, 1).unwrap(),
            ..rx.clone()
        };
        let stranger = PulledPrescription {
            uuid: "6f1c1d3e-0000-4000-8000-000000000003".into(),
            patient_uuid: "6f1c1d3e-0000-4000-8000-0000000000ff".into(),
            ..rx.clone()
        };
        let pulled = [rx.clone(), bad, stranger];
        let playable = |rx: &Prescription| rx.dose.exercise().name() != "circle";
        let first = store
            .store_pulled_prescriptions_if(&pulled, &playable)
            .unwrap();
        assert_eq!((first.written, first.removed, first.refused), (1, 0, 2));
        let again = store
            .store_pulled_prescriptions_if(&pulled, &playable)
            .unwrap();
        assert_eq!((again.written, again.removed), (0, 0));
        let latest = store
            .latest_prescription("P1", "figure-eight")
            .unwrap()
            .unwrap();
        assert_eq!((latest.dose.scale(), latest.dose.repetitions()), (0.8, 3));
        // Changed at the clinic, then withdrawn: the device follows; its own stays.
        let changed = PulledPrescription {
            dose: Dose::new("figure-eight", 0.8, Some([0.0, 420.0]), Some(12.0), 5).unwrap(),
            ..rx.clone()
        };
        assert_eq!(
            store
                .store_pulled_prescriptions(&[changed])
                .unwrap()
                .written,
            1
        );
        // One the device can no longer play (the preflight's dose check): refused, and the
        // one it held removed.
        let unplayable = store
            .store_pulled_prescriptions_if(std::slice::from_ref(&rx), &|_| false)
            .unwrap();
        assert_eq!((unplayable.refused, unplayable.removed), (1, 1));
        assert!(
            store
                .latest_prescription("P1", "figure-eight")
                .unwrap()
                .is_none()
        );
        store
            .store_pulled_prescriptions(std::slice::from_ref(&rx))
            .unwrap();
        let withdrawn = store.store_pulled_prescriptions(&[]).unwrap();
        assert_eq!(withdrawn.removed, 1);
        let left = store.prescriptions("P1").unwrap();
        assert_eq!(left, vec![own]);
        // Nothing pulled is queued for the clinic.
        assert!(
            store
                .outbox()
                .unwrap()
                .iter()
                .all(|e| e.item == OutboxItem::Patient("P1".into()))
        );
    }
}
