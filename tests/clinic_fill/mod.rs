//! A clinic database filled as the devices fill it: devices registered with
//! `nurse_clinic::devices::add`, their patients and sessions written with
//! `nurse_clinic::push` as the devices' own roles (what `nurse-ctl sync` calls), and therapists'
//! logins. Shared by the clinic view's tests, its browser test and its benchmark.

#![allow(dead_code)] // each user takes its own part of this

use nurse_clinic::push::{
    PatientRecord, RepetitionRecord, SessionRecord, push_patient, push_session,
};
use postgres::Client;
use serde_json::json;
use uuid::Uuid;

use super::cluster::Cluster;

/// The clinic's database `db` of `cluster`, at this build's schema.
pub(crate) fn init(cluster: &Cluster, db: &str) {
    nurse_clinic::schema::init(&mut cluster.admin(db)).expect("clinic init");
}

/// A device registered (`clinic add-device NAME`) and logged in as its role.
pub(crate) fn device(cluster: &Cluster, db: &str, name: &str) -> Client {
    let credential = nurse_clinic::devices::add(&mut cluster.admin(db), name).expect("add-device");
    cluster.connect(&credential.role, &credential.password, db)
}

/// The password of every therapist login made here.
pub(crate) const THERAPIST_PASSWORD: &str = "therapist-test";

/// A therapist's login `role` (a member of `nurse_therapist`), made by the administrator.
pub(crate) fn therapist(cluster: &Cluster, db: &str, role: &str) -> String {
    cluster
        .admin(db)
        .batch_execute(&format!(
            "CREATE ROLE {role} LOGIN PASSWORD '{THERAPIST_PASSWORD}' IN ROLE nurse_therapist"
        ))
        .expect("a therapist's role");
    cluster.url(role, THERAPIST_PASSWORD, db)
}

/// Pushes patient `pseudonym` as the connected device's.
pub(crate) fn patient(device: &mut Client, pseudonym: &str, arm: &str) -> Uuid {
    let id = Uuid::new_v4();
    push_patient(
        device,
        &PatientRecord {
            id,
            pseudonym: pseudonym.to_owned(),
            arm: arm.to_owned(),
            upper_arm_mm: 300.0,
            forearm_mm: 360.0,
        },
    )
    .expect("push a patient");
    id
}

/// What a session of the fill carries.
#[derive(Debug, Clone)]
pub(crate) struct Figures {
    /// Its number on the device.
    pub(crate) seq: i64,
    /// When it started, days before now (the device's clock).
    pub(crate) days_ago: f64,
    /// `completed`, `estop` or `fault`.
    pub(crate) stopped: &'static str,
    /// RMS tracking error, mm.
    pub(crate) rms_mm: f64,
    /// The range of M1 and M2, deg (the summary's `max_deg - min_deg`).
    pub(crate) range_deg: [f64; 2],
    /// Repetitions played.
    pub(crate) repetitions: i32,
    /// The assist level played (`exercise run --assist`), if below 100, with the patient's
    /// share of the work.
    pub(crate) assist: Option<(i64, f64)>,
    /// VARONE's figures, for a session with the wrist on F.
    pub(crate) varone: Option<nurse_store::VaroneFigures>,
    /// The hand's speed and smoothness.
    pub(crate) hand: Option<nurse_store::HandFigures>,
}

/// The session record `f` of `patient`, as the device's store would make it: the summary a run
/// gives (`ExerciseResult`'s fields), one figure per repetition.
pub(crate) fn session_record(patient: Uuid, f: &Figures) -> SessionRecord {
    let started =
        std::time::SystemTime::now() - std::time::Duration::from_secs_f64(f.days_ago * 86_400.0);
    let started_s = started
        .duration_since(std::time::UNIX_EPOCH)
        .unwrap()
        .as_secs_f64();
    let joint = |k: usize| {
        json!({
            "min_deg": 10.0 * k as f64,
            "max_deg": 10.0 * k as f64 + f.range_deg[k],
            "max_abs_vel_deg_s": 20.0 + f.range_deg[k],
            "max_abs_acc_deg_s2": 100.0,
            "peak_torque_nmm": 500.0,
            "rms_acc_error_deg_s2": 1.0 + k as f64,
        })
    };
    let planned = 12.0 * f64::from(f.repetitions);
    let mut summary = json!({
        "exercise": "figure-eight",
        "duration_s": planned,
        "planned_s": planned,
        "samples": 600 * f.repetitions,
        "rms_error_mm": f.rms_mm,
        "max_error_mm": 3.0 * f.rms_mm,
        "joints": [joint(0), joint(1)],
        "stopped": f.stopped,
        "reason": null,
        "session": f.seq,
    });
    if let Some((level, share)) = f.assist {
        summary["assist"] = json!({
            "level": level,
            "outcome": "completed",
            "stop_reason": null,
            "patient_work_share": share,
            "patient_work_j": share,
            "robot_work_j": 1.0 - share,
            "peak_robot_force_n": 2.3,
            "assist_force_n": 2.3,
            "next_level": level - 10,
            "repetitions": [],
        });
    }
    SessionRecord {
        id: Uuid::new_v4(),
        device_seq: Some(f.seq),
        patient_id: Some(patient),
        exercise: "figure-eight".to_owned(),
        started_at: timestamp(started_s),
        ended_at: Some(timestamp(started_s + planned + 5.0)),
        stopped: f.stopped.to_owned(),
        reason: (f.stopped != "completed").then(|| "button".to_owned()),
        duration_s: Some(planned),
        planned_s: Some(planned),
        samples: Some(600 * i64::from(f.repetitions)),
        rms_error_mm: Some(f.rms_mm),
        max_error_mm: Some(3.0 * f.rms_mm),
        summary_json: Some(summary.to_string()),
        varone: f.varone.clone(),
        hand: f.hand,
        repetitions: (1..=f.repetitions)
            .map(|r| RepetitionRecord {
                id: Uuid::new_v4(),
                repetition: r,
                duration_s: Some(12.0),
                rms_error_mm: Some(f.rms_mm + 0.01 * f64::from(r)),
                max_error_mm: Some(3.0 * f.rms_mm),
            })
            .collect(),
        log: None,
    }
}

/// Pushes session `f` of `patient` as the connected device's.
pub(crate) fn session(device: &mut Client, patient: Uuid, f: &Figures) -> SessionRecord {
    let record = session_record(patient, f);
    push_session(device, &record, 1 << 20).expect("push a session");
    record
}

/// Seconds since the epoch as UTC RFC 3339 (what a device's store holds).
pub(crate) fn timestamp(epoch_s: f64) -> String {
    let secs = epoch_s.floor() as i64;
    let millis = ((epoch_s - epoch_s.floor()) * 1000.0).round() as i64;
    let days = secs.div_euclid(86_400);
    let rem = secs.rem_euclid(86_400);
    let (y, m, d) = civil_from_days(days);
    format!(
        "{y:04}-{m:02}-{d:02}T{:02}:{:02}:{:02}.{millis:03}Z",
        rem / 3600,
        rem / 60 % 60,
        rem % 60
    )
}

/// The proleptic Gregorian date of a day count since 1970-01-01 (Howard Hinnant's algorithm).
fn civil_from_days(z: i64) -> (i64, i64, i64) {
    let z = z + 719_468;
    let era = z.div_euclid(146_097);
    let doe = z.rem_euclid(146_097);
    let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365;
    let y = yoe + era * 400;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let d = doy - (153 * mp + 2) / 5 + 1;
    let m = if mp < 10 { mp + 3 } else { mp - 9 };
    (if m <= 2 { y + 1 } else { y }, m, d)
}

/// A sync client held by an async test: dropped off the test's runtime (the `postgres` client
/// runs a runtime of its own, which may not end on a runtime's thread), also when the test
/// fails. Needs the multi-thread runtime.
pub(crate) struct OffRuntime<T>(pub(crate) Option<T>);

impl<T> OffRuntime<T> {
    /// The value.
    pub(crate) fn get(&mut self) -> &mut T {
        self.0.as_mut().expect("held until dropped")
    }
}

impl<T> Drop for OffRuntime<T> {
    fn drop(&mut self) {
        if let Some(value) = self.0.take() {
            tokio::task::block_in_place(|| drop(value));
        }
    }
}
