//! `nurse-ctl ui --clinic URL`: the interface pointed at the clinic's database instead of a
//! device. The therapist's page shows every patient across devices (sessions per week, the
//! trends, the arm's and VARONE's, the latest session and its log) and prescribes for the next
//! session at home (the exercise, and VARONE's levels); the queries are
//! [`nurse_clinic::view`]'s, run as the therapist's login under row-level security.
//!
//! A clinic server has no robot: no run, no emergency stop, no device panel, no patient view
//! and no local store. Those endpoints answer 403 with [`NO_DEVICE`], and nothing of the device's
//! pages is served. The access rule (loopback or the token, the `Host` and `Origin` checks) is
//! the device interface's.
//!
//! The database is reached through a few pooled connections. One that fails is dropped and the
//! next request connects again, so a restarted server is picked up by itself; while it cannot
//! be reached every request answers 503 with the reason, within [`ANSWER_WITHIN`] at the most.
//! So does a request that waits on a lock another session holds (after
//! [`view::LOCK_TIMEOUT_MS`]) or runs over [`view::STATEMENT_TIMEOUT_MS`], and every request
//! while the database's row-level security is not the schema's (checked once before each
//! one, [`nurse_clinic::security::check`]: not cached).

use std::collections::HashMap;
use std::path::PathBuf;
use std::sync::{Arc, Mutex, PoisonError};
use std::time::Duration;

use axum::Json;
use axum::body::Bytes;
use axum::extract::{Path, Query, State};
use axum::http::StatusCode;
use axum::response::{IntoResponse, Response};
use nurse_controller::exercise::{ArmModel, ArmSide};
use postgres::Client;
use serde_json::{Value, json};
use uuid::Uuid;

use super::AppState;
use super::api::body;
use super::api::patients::PrescriptionBody;
use super::error::{ApiError, ApiResult};
use nurse_app::config::Config;
use nurse_clinic::view::{self, NewPrescription, Therapist};
use nurse_clinic::{ClinicError, describe};

mod varone;

pub use varone::{prescribe_varone, session_log, varone_prescriptions};

/// What the endpoints of the device answer on a clinic server.
pub const NO_DEVICE: &str = "this is the clinic's interface (nurse-ctl ui --clinic): it has no \
                             device, so nothing here can start, stop or move an arm; runs are \
                             started on the device at the patient's home";

/// The longest a request waits for the clinic database before it answers 503.
pub const ANSWER_WITHIN: Duration = Duration::from_secs(15);

/// Idle connections kept for the next requests.
const IDLE_CONNECTIONS: usize = 4;

/// The clinic database of a clinic server.
pub struct ClinicDb {
    url: String,
    /// The clinic's own authority (`[clinic] ca_file`), for each new connection.
    ca_file: Option<PathBuf>,
    idle: Mutex<Vec<Client>>,
    /// The role the view runs as, checked at start.
    pub therapist: Therapist,
}

impl ClinicDb {
    /// Connects to `url` (given as `--clinic`) and checks that it is a therapist's login on a
    /// schema of this build's version.
    ///
    /// # Errors
    /// [`ClinicError`]: a malformed URL, no server, a failed login, a schema of another
    /// version, a role that is not a therapist's.
    pub fn open(url: &str, ca_file: Option<PathBuf>) -> Result<Self, ClinicError> {
        let (client, therapist) = Self::connect(url, ca_file.as_deref())?;
        Ok(Self {
            url: url.to_owned(),
            ca_file,
            idle: Mutex::new(vec![client]),
            therapist,
        })
    }

    fn connect(
        url: &str,
        ca_file: Option<&std::path::Path>,
    ) -> Result<(Client, Therapist), ClinicError> {
        let mut client = nurse_clinic::connect("--clinic", url, ca_file)?;
        view::set_up(&mut client)?;
        let therapist = view::require_therapist(&mut client)?;
        Ok((client, therapist))
    }

    /// Runs `f` on a connection (an idle one, or a new one), blocking: call it off the
    /// server's workers.
    fn run<T>(&self, f: impl FnOnce(&mut Client) -> Result<T, ClinicError>) -> ApiResult<T> {
        let pooled = self
            .idle
            .lock()
            .unwrap_or_else(PoisonError::into_inner)
            .pop();
        // The security check once per request: a new connection had it in `connect`
        // (`require_therapist`), a pooled one has it now.
        let (mut client, checked) = match pooled {
            Some(client) if !client.is_closed() => (client, false),
            _ => (
                Self::connect(&self.url, self.ca_file.as_deref())
                    .map_err(unreachable)?
                    .0,
                true,
            ),
        };
        let result = if checked {
            f(&mut client)
        } else {
            nurse_clinic::security::check(&mut client).and_then(|()| f(&mut client))
        };
        if client.is_closed() {
            // Lost under the query: the next request connects again.
            return Err(match result {
                Err(e) => ApiError::status(
                    StatusCode::SERVICE_UNAVAILABLE,
                    format!("the clinic database connection was lost: {e}; try again"),
                ),
                Ok(_) => ApiError::status(
                    StatusCode::SERVICE_UNAVAILABLE,
                    "the clinic database connection was lost; try again",
                ),
            });
        }
        let mut idle = self.idle.lock().unwrap_or_else(PoisonError::into_inner);
        if idle.len() < IDLE_CONNECTIONS {
            idle.push(client);
        }
        drop(idle);
        result.map_err(refused_or_failed)
    }
}

/// A connection that could not be made: 503, with the reason (a server down, a login refused).
fn unreachable(err: ClinicError) -> ApiError {
    let status = match err {
        ClinicError::Refused(_) | ClinicError::Rejected(_) | ClinicError::BadUrl { .. } => {
            StatusCode::FORBIDDEN
        }
        ClinicError::Connect(_)
        | ClinicError::Unsafe(_)
        | ClinicError::Busy { .. }
        | ClinicError::Database { .. } => StatusCode::SERVICE_UNAVAILABLE,
    };
    ApiError::status(status, format!("the clinic database: {err}"))
}

/// A refusal is a 400 (nothing written); a database that is busy or not safe to use a 503
/// (the request may be tried again later); any other database failure a 500.
fn refused_or_failed(err: ClinicError) -> ApiError {
    match err {
        ClinicError::Busy { .. } | ClinicError::Unsafe(_) => {
            ApiError::status(StatusCode::SERVICE_UNAVAILABLE, err.to_string())
        }
        _ if err.is_refusal() => ApiError::bad_request(err.to_string()),
        _ => ApiError::status(StatusCode::INTERNAL_SERVER_ERROR, err.to_string()),
    }
}

fn db(state: &AppState) -> ApiResult<Arc<ClinicDb>> {
    state
        .clinic
        .clone()
        .ok_or_else(|| ApiError::status(StatusCode::NOT_FOUND, "not a clinic server"))
}

/// Runs `f` on the clinic database off the server's workers, answering 503 if the database
/// has not answered within [`ANSWER_WITHIN`].
async fn query<T: Send + 'static>(
    state: &AppState,
    f: impl FnOnce(&mut Client) -> Result<T, ClinicError> + Send + 'static,
) -> ApiResult<T> {
    let db = db(state)?;
    let task = tokio::task::spawn_blocking(move || db.run(f));
    match tokio::time::timeout(ANSWER_WITHIN, task).await {
        Ok(Ok(answer)) => answer,
        Ok(Err(e)) => Err(ApiError::status(
            StatusCode::INTERNAL_SERVER_ERROR,
            e.to_string(),
        )),
        Err(_) => Err(ApiError::status(
            StatusCode::SERVICE_UNAVAILABLE,
            format!(
                "the clinic database did not answer within {} s: check that it runs and that the network reaches it",
                ANSWER_WITHIN.as_secs()
            ),
        )),
    }
}

/// A patient's id in a path, or a 400 naming it.
fn patient_id(text: &str) -> ApiResult<Uuid> {
    Uuid::parse_str(text).map_err(|_| {
        ApiError::bad_request(format!(
            "patient '{text}' is not a record id (a UUID, as GET /api/clinic/patients lists them)"
        ))
    })
}

/// Any endpoint of the device, on a clinic server: 403 with [`NO_DEVICE`].
pub async fn no_device() -> ApiError {
    ApiError::status(StatusCode::FORBIDDEN, NO_DEVICE)
}

/// `GET /api/clinic/status`: whether the clinic database answers now, as whom, at which
/// schema version (503 with the reason when it does not).
pub async fn status(State(state): State<AppState>) -> ApiResult<Json<Value>> {
    let db = db(&state)?;
    let therapist = db.therapist.clone();
    let server: String = query(&state, |c| {
        c.query_one("SELECT current_setting('server_version')", &[])
            .map(|r| r.get(0))
            .map_err(|e| ClinicError::Connect(describe(&e)))
    })
    .await?;
    Ok(Json(json!({
        "mode": "clinic",
        "reachable": true,
        "role": therapist.role,
        "schema_version": therapist.schema_version,
        "server_version": server,
    })))
}

/// `GET /api/clinic/patients?weeks=N`: the dashboard (every patient across devices, its
/// latest session, sessions per week over the last N weeks, 8 unless given).
pub async fn patients(
    State(state): State<AppState>,
    Query(params): Query<HashMap<String, String>>,
) -> ApiResult<Json<Value>> {
    let weeks = match params.get("weeks") {
        None => view::DEFAULT_WEEKS,
        Some(text) => text.parse::<u32>().map_err(|_| {
            ApiError::bad_request(format!(
                "weeks '{text}' is not a whole number of weeks (1 to {})",
                view::MAX_WEEKS
            ))
        })?,
    };
    view::check_weeks(weeks).map_err(refused_or_failed)?;
    let board = query(&state, move |c| view::dashboard(c, weeks)).await?;
    Ok(Json(serde_json::to_value(board).map_err(internal)?))
}

fn internal(e: impl std::fmt::Display) -> ApiError {
    ApiError::status(StatusCode::INTERNAL_SERVER_ERROR, e.to_string())
}

/// `GET /api/clinic/patients/{id}`: the patient, its prescriptions and its VARONE ones.
pub async fn patient(
    State(state): State<AppState>,
    Path(id): Path<String>,
) -> ApiResult<Json<Value>> {
    let id = patient_id(&id)?;
    let (patient, prescriptions, varone) = query(&state, move |c| {
        Ok((
            view::patient(c, id)?,
            view::prescriptions(c, id)?,
            view::varone_prescriptions(c, id)?,
        ))
    })
    .await?;
    let mut doc = serde_json::to_value(patient).map_err(internal)?;
    doc["prescriptions"] = serde_json::to_value(prescriptions).map_err(internal)?;
    doc["varone_prescriptions"] = serde_json::to_value(varone).map_err(internal)?;
    Ok(Json(doc))
}

/// `GET /api/clinic/patients/{id}/progress`: the figures of its completed sessions.
pub async fn progress(
    State(state): State<AppState>,
    Path(id): Path<String>,
) -> ApiResult<Json<Value>> {
    let id = patient_id(&id)?;
    let trend = query(&state, move |c| view::trend(c, id)).await?;
    Ok(Json(serde_json::to_value(trend).map_err(internal)?))
}

/// `GET /api/clinic/patients/{id}/latest?offset=N&limit=M`: its latest session in detail
/// (`null` if none), with M of its repetitions after the first N (0 and
/// [`view::DEFAULT_REPETITIONS_PAGE`] unless given).
pub async fn latest(
    State(state): State<AppState>,
    Path(id): Path<String>,
    Query(params): Query<HashMap<String, String>>,
) -> ApiResult<Json<Value>> {
    let id = patient_id(&id)?;
    let number = |key: &str, default: u32| match params.get(key) {
        None => Ok(default),
        Some(text) => text
            .parse::<u32>()
            .map_err(|_| ApiError::bad_request(format!("{key} '{text}' is not a whole number"))),
    };
    let page = view::Page::repetitions(
        number("offset", view::Page::REPETITIONS.offset)?,
        number("limit", view::Page::REPETITIONS.limit)?,
    )
    .map_err(refused_or_failed)?;
    let latest = query(&state, move |c| view::latest_session(c, id, page)).await?;
    Ok(Json(serde_json::to_value(latest).map_err(internal)?))
}

/// `GET /api/clinic/patients/{id}/prescriptions`: newest first.
pub async fn prescriptions(
    State(state): State<AppState>,
    Path(id): Path<String>,
) -> ApiResult<Json<Value>> {
    let id = patient_id(&id)?;
    let list = query(&state, move |c| view::prescriptions(c, id)).await?;
    Ok(Json(serde_json::to_value(list).map_err(internal)?))
}

/// `POST /api/clinic/patients/{id}/prescriptions`: the next session's exercise for a patient
/// at home, after the checks `exercise run` makes on the device (the dose, the workspace for
/// this patient's arm, the pace): one that could not be played is refused now (400).
pub async fn prescribe(
    State(state): State<AppState>,
    Path(id): Path<String>,
    bytes: Bytes,
) -> ApiResult<Response> {
    let id = patient_id(&id)?;
    let rx: PrescriptionBody = body(&bytes)?;
    let config = state.config.clone();
    let written = query(&state, move |c| {
        let patient = view::patient(c, id)?;
        let new = checked(&rx, &patient, &config)?;
        view::prescribe(c, id, &new)
    })
    .await?;
    Ok((StatusCode::CREATED, Json(written)).into_response())
}

/// `rx` for `patient`, refused as `patient prescribe` refuses it on the device.
fn checked(
    rx: &PrescriptionBody,
    patient: &view::PatientInfo,
    config: &Config,
) -> Result<NewPrescription, ClinicError> {
    let refuse =
        |e: anyhow::Error| ClinicError::Refused(nurse_app::failure::one_line(&format!("{e:#}")));
    let dose = nurse_app::preflight::checked_dose(
        &rx.exercise,
        rx.scale.unwrap_or(1.0),
        rx.center_mm,
        rx.duration_s,
        rx.repeat.unwrap_or(1),
    )
    .map_err(|e| refuse(e.into()))?;
    let side = if patient.arm == "left" {
        ArmSide::Left
    } else {
        ArmSide::Right
    };
    let arm = ArmModel {
        upper_arm_mm: patient.upper_arm_mm,
        forearm_mm: patient.forearm_mm,
        ..ArmModel::MEAN_ADULT
    };
    nurse_app::run::exercise::check_params(dose.exercise(), &dose.params(side, arm), config)
        .map_err(refuse)?;
    Ok(NewPrescription { dose })
}
