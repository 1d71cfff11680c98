//! The clinic's view across devices: the queries the therapist's pages of
//! `nurse-ctl ui --clinic URL` read and write through (`docs/clinic.md`, "The view"). This is
//! the one place they live.
//!
//! Every query runs as the connected role, under the row-level security of the schema: the
//! view is meant for a therapist (a member of `nurse_therapist`), which reads every device's
//! rows and writes prescriptions under its own name only (migration V3). [`require_therapist`]
//! refuses any other role before the view serves anything: a device's credential (which would
//! see its own rows only), the schema's owner and a superuser (which row-level security does
//! not hold).
//!
//! A patient's history is in its device's order, `device_seq` (the session numbers of the
//! device), never in the order of the device's clock. Only the weekly counts read the clock
//! (`started_at`): a week is a span of time.

use nurse_store::{HandFigures, VaroneFigures};
use postgres::Client;
use serde::Serialize;
use serde_json::Value;
use uuid::Uuid;

use super::devices::{DEVICE_GROUP, THERAPIST_GROUP};
use super::{ClinicError, schema};

mod figures;
mod log;
mod varone_prescriptions;

pub use log::session_log;
pub use varone_prescriptions::{VaronePrescriptionRow, prescribe_varone, varone_prescriptions};

/// The most weeks the dashboard counts sessions over.
pub const MAX_WEEKS: u32 = 104;

/// The weeks the dashboard counts sessions over when the page does not say.
pub const DEFAULT_WEEKS: u32 = 8;

/// The most sessions a trend returns (the newest ones).
pub const MAX_TREND_SESSIONS: i64 = 500;

/// The most prescriptions of a patient the view returns (the newest ones).
pub const MAX_PRESCRIPTIONS: i64 = 100;

/// A timestamp column as UTC RFC 3339 text, to the second.
fn utc(column: &str) -> String {
    format!("to_char({column} AT TIME ZONE 'UTC', 'YYYY-MM-DD\"T\"HH24:MI:SS\"Z\"')")
}

/// The longest one of the view's statements may run on the server, ms.
pub const STATEMENT_TIMEOUT_MS: u32 = 10_000;

/// The longest one of the view's statements waits for a lock another session holds, ms: the
/// page then says the database is busy (503) instead of waiting out [`STATEMENT_TIMEOUT_MS`].
pub const LOCK_TIMEOUT_MS: u32 = 2_000;

/// The repetitions of a session one answer holds when the page does not say.
pub const DEFAULT_REPETITIONS_PAGE: u32 = 100;

/// The most repetitions of a session one answer holds.
pub const MAX_REPETITIONS_PAGE: u32 = 200;

/// Sets up a connection for the view: a statement that runs longer than
/// [`STATEMENT_TIMEOUT_MS`] or waits on a lock longer than [`LOCK_TIMEOUT_MS`] is cancelled by
/// the server (and answered 503), and no JIT compilation (the view's queries are short;
/// compiling them costs more than it saves, about 9 ms of the dashboard's 60 over 1,000
/// patients).
///
/// # Errors
/// A database error.
pub fn set_up(client: &mut Client) -> Result<(), ClinicError> {
    client
        .batch_execute(&format!(
            "SET statement_timeout = {STATEMENT_TIMEOUT_MS}; SET lock_timeout = {LOCK_TIMEOUT_MS};
             SET idle_in_transaction_session_timeout = {STATEMENT_TIMEOUT_MS}; SET jit = off;
             SET application_name = 'nurse-ctl ui --clinic'"
        ))
        .map_err(|e| ClinicError::database("setting up the connection", &e))
}

/// The role the view runs as, checked by [`require_therapist`].
#[derive(Debug, Clone, PartialEq, Eq, Serialize)]
pub struct Therapist {
    /// The connected role: the name every prescription written through the view carries.
    pub role: String,
    /// The clinic schema's version.
    pub schema_version: i32,
}

/// Refuses a connection that is not a therapist's under row-level security (the schema's
/// owner, a superuser or a role that bypasses row-level security, a device's role, a role that
/// is not a member of `nurse_therapist`), a schema not at this build's version, and one whose
/// row-level security is not the schema's ([`super::security::check`]).
///
/// # Errors
/// [`ClinicError::Refused`] naming the role and what to log in as instead.
pub fn require_therapist(client: &mut Client) -> Result<Therapist, ClinicError> {
    // Only the catalogues, which every role reads: a role without the schema's privileges
    // is told what it is, not that a table is out of its reach.
    let row = client
        .query_one(
            "SELECT current_user::text,
                    CASE WHEN EXISTS (SELECT 1 FROM pg_roles WHERE rolname = $1)
                         THEN pg_has_role(current_user, $1, 'MEMBER') ELSE false END,
                    CASE WHEN EXISTS (SELECT 1 FROM pg_roles WHERE rolname = $2)
                         THEN pg_has_role(current_user, $2, 'MEMBER') ELSE false END,
                    r.rolsuper OR r.rolbypassrls,
                    EXISTS (SELECT 1 FROM pg_namespace n WHERE n.nspname = $3
                            AND pg_has_role(current_user, n.nspowner, 'MEMBER'))
             FROM pg_roles r WHERE r.rolname = current_user",
            &[&THERAPIST_GROUP, &DEVICE_GROUP, &super::SCHEMA],
        )
        .map_err(|e| ClinicError::database("checking the view's role", &e))?;
    let (role, therapist, device, bypasses, owner): (String, bool, bool, bool, bool) =
        (row.get(0), row.get(1), row.get(2), row.get(3), row.get(4));
    let refuse = |why: &str| {
        Err(ClinicError::Refused(format!(
            "role '{role}' {why}: the clinic's view runs as a therapist's login, a role granted \
             {THERAPIST_GROUP} (docs/clinic.md)"
        )))
    };
    // The owner first: the administrator is a member of every device's role (to end their
    // connections on revocation), so of the devices' group too.
    if owner {
        return refuse("owns the clinic schema (row-level security does not hold it)");
    }
    if bypasses {
        return refuse("is a superuser or bypasses row-level security");
    }
    if device {
        return refuse("is a device's (it would see its own rows only)");
    }
    if !therapist {
        return refuse(&format!("is not a member of {THERAPIST_GROUP}"));
    }
    schema::require_current(client)?;
    super::security::check(client)?;
    Ok(Therapist {
        role,
        schema_version: schema::version(),
    })
}

/// A patient as the view shows it.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct PatientInfo {
    /// The patient's record id (made on the device).
    pub id: Uuid,
    /// The device's name.
    pub device: String,
    /// The id the device knows the patient by.
    pub pseudonym: String,
    /// `left` or `right`.
    pub arm: String,
    /// Shoulder to elbow, mm.
    pub upper_arm_mm: f64,
    /// Elbow to the middle of the hand, mm.
    pub forearm_mm: f64,
}

/// The latest session of a patient, as the dashboard lists it.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct LastSession {
    /// The session's number on its device.
    pub device_seq: i64,
    /// Start (UTC, RFC 3339, the device's clock).
    pub started_at: String,
    /// Exercise name.
    pub exercise: String,
    /// `running`, `completed`, `estop` or `fault`.
    pub stopped: String,
    /// RMS tracking error at F, mm.
    pub rms_error_mm: Option<f64>,
    /// VARONE's RMS of the exercised joint against its prescription, deg, for a session in
    /// which the wrist worked too.
    pub varone_rms_error_deg: Option<f64>,
}

/// One line of the dashboard.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct DashboardRow {
    /// The patient.
    #[serde(flatten)]
    pub patient: PatientInfo,
    /// Sessions in all.
    pub sessions: i64,
    /// The latest session, by the device's session number.
    pub last_session: Option<LastSession>,
    /// Sessions started in each of the last weeks, oldest first: the last entry counts the last
    /// 7 days, the one before the 7 days before them, and so on.
    pub per_week: Vec<i64>,
}

/// Every patient across devices.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Dashboard {
    /// The weeks `per_week` counts.
    pub weeks: u32,
    /// When the weeks end (the database's clock, UTC, RFC 3339).
    pub as_of: String,
    /// By device name, then pseudonym.
    pub patients: Vec<DashboardRow>,
}

/// Refuses a week count outside 1 to [`MAX_WEEKS`].
///
/// # Errors
/// [`ClinicError::Refused`] naming the value and the range.
pub fn check_weeks(weeks: u32) -> Result<(), ClinicError> {
    if (1..=MAX_WEEKS).contains(&weeks) {
        Ok(())
    } else {
        Err(ClinicError::Refused(format!(
            "weeks {weeks} is outside 1 to {MAX_WEEKS}"
        )))
    }
}

/// The dashboard's patients, each with its device, its count of sessions and its latest one.
fn dashboard_sql() -> String {
    format!(
        "SELECT p.id, d.name, p.pseudonym, p.arm, p.upper_arm_mm, p.forearm_mm,
                coalesce(c.n, 0), l.device_seq, {}, l.exercise, l.stopped, l.rms_error_mm,
                l.varone_rms_error_deg
         FROM clinic.patients p
         JOIN clinic.devices d ON d.id = p.device_id
         LEFT JOIN (
             SELECT n.patient_id, count(*) AS n FROM clinic.sessions n
             WHERE n.patient_id IS NOT NULL GROUP BY n.patient_id
         ) c ON c.patient_id = p.id
         LEFT JOIN LATERAL (
             SELECT s.device_seq, s.started_at, s.exercise, s.stopped, s.rms_error_mm,
                    s.varone_rms_error_deg
             FROM clinic.sessions s WHERE s.patient_id = p.id
             ORDER BY s.device_seq DESC LIMIT 1
         ) l ON true
         ORDER BY d.name, p.pseudonym",
        utc("l.started_at")
    )
}

/// The dashboard's sessions per patient and week back from now (0: the last 7 days), over
/// the last `$1` weeks.
const WEEKLY_COUNTS_SQL: &str = "SELECT s.patient_id,
            floor(extract(epoch FROM now() - s.started_at) / 604800)::int AS week,
            count(*)
     FROM clinic.sessions s
     WHERE s.patient_id IS NOT NULL
       AND s.started_at > now() - make_interval(weeks => $1)
       AND s.started_at <= now()
     GROUP BY 1, 2";

/// The plans of the dashboard's two queries as the server runs them now (`EXPLAIN ANALYZE`),
/// for the benchmark's check: each line of the two plans, the second after a blank line.
///
/// # Errors
/// [`ClinicError::Refused`] for `weeks` outside 1 to [`MAX_WEEKS`]; a database error.
pub fn dashboard_plans(client: &mut Client, weeks: u32) -> Result<Vec<String>, ClinicError> {
    check_weeks(weeks)?;
    let fail = |e: postgres::Error| ClinicError::database("explaining the dashboard", &e);
    let mut lines: Vec<String> = client
        .query(
            &format!("EXPLAIN (ANALYZE, BUFFERS) {}", dashboard_sql()),
            &[],
        )
        .map_err(fail)?
        .iter()
        .map(|r| r.get(0))
        .collect();
    lines.push(String::new());
    lines.extend(
        client
            .query(
                &format!("EXPLAIN (ANALYZE, BUFFERS) {WEEKLY_COUNTS_SQL}"),
                &[&(weeks as i32)],
            )
            .map_err(fail)?
            .iter()
            .map(|r| r.get::<_, String>(0)),
    );
    Ok(lines)
}

/// The dashboard: every patient the role sees, with its device, its latest session and its
/// sessions per week over the last `weeks`, in one snapshot (one read-only transaction).
///
/// # Errors
/// [`ClinicError::Refused`] for `weeks` outside 1 to [`MAX_WEEKS`]; a database error.
pub fn dashboard(client: &mut Client, weeks: u32) -> Result<Dashboard, ClinicError> {
    check_weeks(weeks)?;
    let fail = |e: postgres::Error| ClinicError::database("reading the dashboard", &e);
    let mut tx = client
        .build_transaction()
        .read_only(true)
        .isolation_level(postgres::IsolationLevel::RepeatableRead)
        .start()
        .map_err(fail)?;
    let as_of: String = tx
        .query_one(&format!("SELECT {}", utc("now()")), &[])
        .map_err(fail)?
        .get(0);
    let rows = tx.query(&dashboard_sql(), &[]).map_err(fail)?;
    let counts = tx
        .query(WEEKLY_COUNTS_SQL, &[&(weeks as i32)])
        .map_err(fail)?;
    tx.commit().map_err(fail)?;
    let mut per_patient: std::collections::HashMap<Uuid, Vec<i64>> =
        std::collections::HashMap::new();
    for row in &counts {
        let (patient, week, n): (Uuid, i32, i64) = (row.get(0), row.get(1), row.get(2));
        let Ok(week) = usize::try_from(week) else {
            continue;
        };
        if week < weeks as usize {
            let slots = per_patient
                .entry(patient)
                .or_insert_with(|| vec![0; weeks as usize]);
            slots[weeks as usize - 1 - week] += n;
        }
    }
    let patients = rows
        .iter()
        .map(|r| {
            let patient = PatientInfo {
                id: r.get(0),
                device: r.get(1),
                pseudonym: r.get(2),
                arm: r.get(3),
                upper_arm_mm: r.get(4),
                forearm_mm: r.get(5),
            };
            let last_session = r.get::<_, Option<i64>>(7).map(|device_seq| LastSession {
                device_seq,
                started_at: r.get(8),
                exercise: r.get(9),
                stopped: r.get(10),
                rms_error_mm: r.get(11),
                varone_rms_error_deg: r.get(12),
            });
            DashboardRow {
                per_week: per_patient
                    .remove(&patient.id)
                    .unwrap_or_else(|| vec![0; weeks as usize]),
                patient,
                sessions: r.get(6),
                last_session,
            }
        })
        .collect();
    Ok(Dashboard {
        weeks,
        as_of,
        patients,
    })
}

/// Patient `id`, or a refusal naming it.
///
/// # Errors
/// [`ClinicError::Refused`] for a patient the role does not see; a database error.
pub fn patient(client: &mut Client, id: Uuid) -> Result<PatientInfo, ClinicError> {
    let row = client
        .query_opt(
            "SELECT p.id, d.name, p.pseudonym, p.arm, p.upper_arm_mm, p.forearm_mm
             FROM clinic.patients p JOIN clinic.devices d ON d.id = p.device_id
             WHERE p.id = $1",
            &[&id],
        )
        .map_err(|e| ClinicError::database("reading a patient", &e))?
        .ok_or_else(|| ClinicError::Refused(format!("no patient {id} in the clinic database")))?;
    Ok(PatientInfo {
        id: row.get(0),
        device: row.get(1),
        pseudonym: row.get(2),
        arm: row.get(3),
        upper_arm_mm: row.get(4),
        forearm_mm: row.get(5),
    })
}

/// The figures of one motor in a session's summary (the run's `joints` entry).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct JointTrend {
    /// Range of motion: the highest angle reached minus the lowest, deg.
    pub range_deg: f64,
    /// Largest |rate|, deg/s.
    pub peak_speed_deg_s: f64,
    /// RMS of the measured minus the commanded acceleration, deg/s²: how much the arm was
    /// shaken beyond what the motion asked (lower is smoother).
    pub rms_acc_error_deg_s2: f64,
}

impl JointTrend {
    /// The figures of motors M1 and M2 in a session's summary JSON, if it holds them.
    #[must_use]
    pub fn from_summary(joints: &Value) -> Option<[Self; 2]> {
        let one = |j: &Value| -> Option<Self> {
            let f = |key: &str| j.get(key).and_then(Value::as_f64);
            Some(Self {
                range_deg: f("max_deg")? - f("min_deg")?,
                peak_speed_deg_s: f("max_abs_vel_deg_s")?,
                rms_acc_error_deg_s2: f("rms_acc_error_deg_s2")?,
            })
        };
        let list = joints.as_array()?;
        match list.as_slice() {
            [m1, m2] => Some([one(m1)?, one(m2)?]),
            _ => None,
        }
    }
}

/// One completed session of a trend.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct TrendPoint {
    /// The session's record id.
    pub session: Uuid,
    /// Its number on the device.
    pub device_seq: i64,
    /// Start (UTC, RFC 3339, the device's clock).
    pub started_at: String,
    /// Exercise name.
    pub exercise: String,
    /// Time played, s.
    pub duration_s: Option<f64>,
    /// RMS tracking error at F, mm.
    pub rms_error_mm: Option<f64>,
    /// Largest tracking error at F, mm.
    pub max_error_mm: Option<f64>,
    /// Motors M1 and M2, from the session's summary (none when it holds no figures).
    pub joints: Option<[JointTrend; 2]>,
    /// Assist as needed, from the session's summary: none for passive guidance.
    pub assist: Option<AssistTrend>,
    /// VARONE's figures (RMS, range of motion per joint, SPARC), for a session in which the
    /// wrist worked too.
    pub varone: Option<VaroneFigures>,
    /// The hand's speed and smoothness over the exercise (none from an older device).
    pub hand: Option<HandFigures>,
}

/// An assisted session's figures in a trend (the run's `assist` block, `docs/assist.md`).
#[derive(Debug, Clone, PartialEq, Serialize, serde::Deserialize)]
pub struct AssistTrend {
    /// The level played, percent.
    pub level: i64,
    /// The patient's share of the work, 0 to 1.
    pub patient_work_share: f64,
    /// The largest force the robot put on the patient, N.
    pub peak_robot_force_n: f64,
    /// The level the progression rule set for the next session, if it set one.
    #[serde(default)]
    pub next_level: Option<i64>,
}

/// A patient's progress over its completed sessions.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Trend {
    /// The patient.
    pub patient: PatientInfo,
    /// The newest [`MAX_TREND_SESSIONS`] completed sessions, in the device's order (oldest
    /// first).
    pub sessions: Vec<TrendPoint>,
}

/// The progress of patient `id`: the figures of its completed sessions.
///
/// # Errors
/// [`ClinicError::Refused`] for a patient the role does not see; a database error.
pub fn trend(client: &mut Client, id: Uuid) -> Result<Trend, ClinicError> {
    let patient = patient(client, id)?;
    let rows = client
        .query(
            &format!(
                "SELECT s.id, s.device_seq, {}, s.exercise, s.duration_s, s.rms_error_mm,
                        s.max_error_mm, (s.summary -> 'joints')::text,
                        (s.summary -> 'assist')::text, {}
                 FROM clinic.sessions s
                 WHERE s.patient_id = $1 AND s.stopped = 'completed'
                 ORDER BY s.device_seq DESC LIMIT $2",
                utc("s.started_at"),
                figures::COLUMNS
            ),
            &[&id, &MAX_TREND_SESSIONS],
        )
        .map_err(|e| ClinicError::database("reading a patient's progress", &e))?;
    let mut sessions: Vec<TrendPoint> = rows
        .iter()
        .map(|r| {
            let (varone, hand) = figures::read(r, 9);
            TrendPoint {
                session: r.get(0),
                device_seq: r.get(1),
                started_at: r.get(2),
                exercise: r.get(3),
                duration_s: r.get(4),
                rms_error_mm: r.get(5),
                max_error_mm: r.get(6),
                joints: joints_of(r.get(7)),
                assist: r
                    .get::<_, Option<String>>(8)
                    .and_then(|text| serde_json::from_str(&text).ok()),
                varone,
                hand,
            }
        })
        .collect();
    sessions.reverse();
    Ok(Trend { patient, sessions })
}

fn joints_of(text: Option<String>) -> Option<[JointTrend; 2]> {
    let value: Value = serde_json::from_str(&text?).ok()?;
    JointTrend::from_summary(&value)
}

/// The figures of one repetition.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct RepetitionFigures {
    /// 1 for the first.
    pub repetition: i32,
    /// How long it took, s.
    pub duration_s: Option<f64>,
    /// RMS tracking error at F, mm.
    pub rms_error_mm: Option<f64>,
    /// Largest tracking error at F, mm.
    pub max_error_mm: Option<f64>,
}

/// A session in detail.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SessionDetail {
    /// The session's record id.
    pub id: Uuid,
    /// Its number on the device.
    pub device_seq: i64,
    /// Exercise name.
    pub exercise: String,
    /// Start (UTC, RFC 3339, the device's clock).
    pub started_at: String,
    /// End, if it ended.
    pub ended_at: Option<String>,
    /// `running`, `completed`, `estop` or `fault`.
    pub stopped: String,
    /// The reason of a stop.
    pub reason: Option<String>,
    /// Time played, s.
    pub duration_s: Option<f64>,
    /// Time planned, s.
    pub planned_s: Option<f64>,
    /// Control cycles recorded.
    pub samples: Option<i64>,
    /// RMS tracking error at F, mm.
    pub rms_error_mm: Option<f64>,
    /// Largest tracking error at F, mm.
    pub max_error_mm: Option<f64>,
    /// Motors M1 and M2, from the summary.
    pub joints: Option<[JointTrend; 2]>,
    /// The figures of the repetitions of the page asked for, in order.
    pub repetitions: Vec<RepetitionFigures>,
    /// How many repetitions the session has in all.
    pub repetitions_total: i64,
    /// How many repetitions come before the page's first.
    pub repetitions_offset: i64,
    /// VARONE's figures, for a session in which the wrist worked too.
    pub varone: Option<VaroneFigures>,
    /// The hand's speed and smoothness over the exercise.
    pub hand: Option<HandFigures>,
    /// The size of the MCAP log the device sent, bytes (none if it sent none): [`session_log`]
    /// reads it.
    pub log_bytes: Option<i64>,
    /// When the clinic received the latest copy (UTC, RFC 3339).
    pub received_at: String,
}

/// A page of a list: `limit` items after the first `offset`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Page {
    /// Items skipped.
    pub offset: u32,
    /// Items at most.
    pub limit: u32,
}

impl Page {
    /// The first page of the repetitions of a session.
    pub const REPETITIONS: Self = Self {
        offset: 0,
        limit: DEFAULT_REPETITIONS_PAGE,
    };

    /// A page of repetitions, refused if it asks for more than [`MAX_REPETITIONS_PAGE`] or for
    /// none.
    ///
    /// # Errors
    /// [`ClinicError::Refused`] naming the value and the range.
    pub fn repetitions(offset: u32, limit: u32) -> Result<Self, ClinicError> {
        if (1..=MAX_REPETITIONS_PAGE).contains(&limit) {
            Ok(Self { offset, limit })
        } else {
            Err(ClinicError::Refused(format!(
                "limit {limit} is outside 1 to {MAX_REPETITIONS_PAGE} repetitions per answer"
            )))
        }
    }
}

/// The latest session of patient `id` (by its device's session number), whatever its end,
/// with the repetitions of `page`.
///
/// # Errors
/// [`ClinicError::Refused`] for a patient the role does not see; a database error.
pub fn latest_session(
    client: &mut Client,
    id: Uuid,
    page: Page,
) -> Result<Option<SessionDetail>, ClinicError> {
    patient(client, id)?;
    let fail = |e: postgres::Error| ClinicError::database("reading the latest session", &e);
    let Some(r) = client
        .query_opt(
            &format!(
                "SELECT s.id, s.device_seq, s.exercise, {}, {}, s.stopped, s.reason,
                        s.duration_s, s.planned_s, s.samples, s.rms_error_mm, s.max_error_mm,
                        (s.summary -> 'joints')::text,
                        (SELECT octet_length(l.mcap)::bigint FROM clinic.session_logs l
                         WHERE l.session_id = s.id),
                        {}, {}
                 FROM clinic.sessions s WHERE s.patient_id = $1
                 ORDER BY s.device_seq DESC LIMIT 1",
                utc("s.started_at"),
                utc("s.ended_at"),
                utc("s.received_at"),
                figures::COLUMNS
            ),
            &[&id],
        )
        .map_err(fail)?
    else {
        return Ok(None);
    };
    let session: Uuid = r.get(0);
    let (varone, hand) = figures::read(&r, 15);
    let repetitions_total: i64 = client
        .query_one(
            "SELECT count(*) FROM clinic.session_repetitions WHERE session_id = $1",
            &[&session],
        )
        .map_err(fail)?
        .get(0);
    let repetitions = client
        .query(
            "SELECT repetition, duration_s, rms_error_mm, max_error_mm
             FROM clinic.session_repetitions WHERE session_id = $1 ORDER BY repetition
             OFFSET $2 LIMIT $3",
            &[&session, &i64::from(page.offset), &i64::from(page.limit)],
        )
        .map_err(fail)?
        .iter()
        .map(|r| RepetitionFigures {
            repetition: r.get(0),
            duration_s: r.get(1),
            rms_error_mm: r.get(2),
            max_error_mm: r.get(3),
        })
        .collect();
    Ok(Some(SessionDetail {
        id: session,
        device_seq: r.get(1),
        exercise: r.get(2),
        started_at: r.get(3),
        ended_at: r.get(4),
        stopped: r.get(5),
        reason: r.get(6),
        duration_s: r.get(7),
        planned_s: r.get(8),
        samples: r.get(9),
        rms_error_mm: r.get(10),
        max_error_mm: r.get(11),
        joints: joints_of(r.get(12)),
        repetitions,
        repetitions_total,
        repetitions_offset: i64::from(page.offset),
        varone,
        hand,
        log_bytes: r.get(13),
        received_at: r.get(14),
    }))
}

/// A prescription as the view shows it.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct PrescriptionRow {
    /// Its record id.
    pub id: Uuid,
    /// The patient's record id.
    pub patient_id: Uuid,
    /// Exercise name.
    pub exercise: String,
    /// Size factor.
    pub scale: f64,
    /// Centre, mm (none: the exercise's).
    pub center_mm: Option<[f64; 2]>,
    /// One repetition, s (none: the exercise's).
    pub duration_s: Option<f64>,
    /// Repetitions.
    pub repetitions: i32,
    /// The therapist's role that wrote it.
    pub prescribed_by: String,
    /// When (UTC, RFC 3339).
    pub created_at: String,
}

/// A prescription to write: the exercise and its dose, checked by the caller against the
/// patient's arm and the device (`run::exercise::check_params`).
#[derive(Debug, Clone, PartialEq)]
pub struct NewPrescription {
    /// The exercise and its dose.
    pub dose: nurse_controller::exercise::dose::Dose,
}

fn prescription_query(filter: &str) -> String {
    format!(
        "SELECT id, patient_id, exercise, scale, center_x_mm, center_y_mm, duration_s,
                repetitions, prescribed_by::text, {}
         FROM clinic.prescriptions WHERE {filter}",
        utc("created_at")
    )
}

fn prescription_row(r: &postgres::Row) -> PrescriptionRow {
    let (x, y): (Option<f64>, Option<f64>) = (r.get(4), r.get(5));
    PrescriptionRow {
        id: r.get(0),
        patient_id: r.get(1),
        exercise: r.get(2),
        scale: r.get(3),
        center_mm: x.zip(y).map(|(x, y)| [x, y]),
        duration_s: r.get(6),
        repetitions: r.get(7),
        prescribed_by: r.get(8),
        created_at: r.get(9),
    }
}

/// The prescriptions of patient `id`, newest first: the newest [`MAX_PRESCRIPTIONS`].
///
/// # Errors
/// [`ClinicError::Refused`] for a patient the role does not see; a database error.
pub fn prescriptions(client: &mut Client, id: Uuid) -> Result<Vec<PrescriptionRow>, ClinicError> {
    patient(client, id)?;
    Ok(client
        .query(
            &format!(
                "{} ORDER BY created_at DESC, id LIMIT $2",
                prescription_query("patient_id = $1")
            ),
            &[&id, &MAX_PRESCRIPTIONS],
        )
        .map_err(|e| ClinicError::database("reading prescriptions", &e))?
        .iter()
        .map(prescription_row)
        .collect())
}

/// Writes `rx` for patient `id`, under the connected role's name (the database refuses any
/// other: migration V3). The device that treats the patient reads it at its next sync.
///
/// # Errors
/// [`ClinicError::Refused`] for a patient the role does not see or a role that may not
/// prescribe; a database error.
pub fn prescribe(
    client: &mut Client,
    id: Uuid,
    rx: &NewPrescription,
) -> Result<PrescriptionRow, ClinicError> {
    patient(client, id)?;
    let centre = rx.dose.centre_mm();
    let (x, y) = (centre.map(|c| c[0]), centre.map(|c| c[1]));
    // At most MAX_REPETITIONS by the dose's check, so it fits the column's integer.
    let repetitions = i32::try_from(rx.dose.repetitions()).map_err(|_| {
        ClinicError::Refused(format!(
            "{} repetitions do not fit the clinic's integer",
            rx.dose.repetitions()
        ))
    })?;
    let row = client
        .query_one(
            "INSERT INTO clinic.prescriptions
                 (patient_id, exercise, scale, center_x_mm, center_y_mm, duration_s, repetitions)
             VALUES ($1, $2, $3, $4, $5, $6, $7) RETURNING id",
            &[
                &id,
                &rx.dose.exercise().name(),
                &rx.dose.scale(),
                &x,
                &y,
                &rx.dose.period_s(),
                &repetitions,
            ],
        )
        .map_err(|e| ClinicError::database("writing a prescription", &e))?;
    let written: Uuid = row.get(0);
    let row = client
        .query_one(&prescription_query("id = $1"), &[&written])
        .map_err(|e| ClinicError::database("reading the prescription back", &e))?;
    Ok(prescription_row(&row))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn joint_figures_are_read_from_a_summary_or_not_at_all() {
        let joints = serde_json::json!([
            { "min_deg": 10.0, "max_deg": 55.5, "max_abs_vel_deg_s": 40.0,
              "rms_acc_error_deg_s2": 3.0, "peak_torque_nmm": 1.0 },
            { "min_deg": -20.0, "max_deg": 5.0, "max_abs_vel_deg_s": 30.0,
              "rms_acc_error_deg_s2": 2.5 }
        ]);
        let [m1, m2] = JointTrend::from_summary(&joints).unwrap();
        assert!((m1.range_deg - 45.5).abs() < 1e-12);
        assert!((m2.range_deg - 25.0).abs() < 1e-12);
        assert_eq!(m2.peak_speed_deg_s, 30.0);
        assert!(JointTrend::from_summary(&serde_json::json!([joints[0]])).is_none());
        assert!(JointTrend::from_summary(&serde_json::json!({ "min_deg": 1 })).is_none());
        let partial = serde_json::json!([{ "min_deg": 1.0 }, joints[1]]);
        assert!(JointTrend::from_summary(&partial).is_none());
    }

    #[test]
    fn weeks_are_bounded() {
        assert!(check_weeks(1).is_ok() && check_weeks(MAX_WEEKS).is_ok());
        assert!(check_weeks(0).is_err() && check_weeks(MAX_WEEKS + 1).is_err());
    }
}
