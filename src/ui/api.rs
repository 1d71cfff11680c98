//! The JSON API under the pages (`docs/ui.md` lists every endpoint). Each handler calls the
//! library functions the command line calls: the same checks, the same store, the same
//! refusals (a 400 with the one line and the limit, nothing moved or written).

use axum::Json;
use axum::body::Bytes;
use axum::extract::{Path, Query, State};
use axum::http::{StatusCode, header};
use axum::response::{IntoResponse, Response};
use nurse_controller::exercise::{ExerciseKind, ExerciseParams};
use nurse_kinematics::WorkspaceGrid;
use serde::de::DeserializeOwned;
use serde::{Deserialize, Serialize};
use serde_json::{Value, json};

use super::AppState;
use super::error::{ApiError, ApiResult};
use super::history;
use super::runs::StartError;
use crate::commands::patient::{AddArgs, ArmArg, PrescribeArgs};
use crate::data::{open_store, refuse_user_errors};
use crate::run::exercise::{ExerciseRequest, prepare};
use crate::run::live::path_points;

/// Grid step of the workspace map the exercise preview is drawn over, mm.
pub const WORKSPACE_STEP_MM: f64 = 10.0;

/// Runs `f` (store or device work) off the server's workers.
async fn blocking<T: Send + 'static>(
    f: impl FnOnce() -> anyhow::Result<T> + Send + 'static,
) -> ApiResult<T> {
    tokio::task::spawn_blocking(f)
        .await
        .map_err(|e| ApiError::status(StatusCode::INTERNAL_SERVER_ERROR, e.to_string()))?
        .map_err(ApiError::from)
}

/// The body as `T`, or a 400 naming what is wrong with it.
fn body<T: DeserializeOwned>(bytes: &Bytes) -> ApiResult<T> {
    serde_json::from_slice(bytes).map_err(|e| {
        ApiError::bad_request(format!(
            "the request body is not the JSON this endpoint takes: {e}"
        ))
    })
}

/// An exercise and its customisation, as a preview, a prescription or a run takes it; what is
/// left out comes from the patient's prescription, else from the exercise's defaults.
#[derive(Debug, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct Customisation {
    /// Exercise name in the library.
    pub exercise: String,
    /// The patient: arm side and lengths, prescription, history.
    #[serde(default)]
    pub patient: Option<String>,
    /// Size factor.
    #[serde(default)]
    pub scale: Option<f64>,
    /// Centre, mm.
    #[serde(default)]
    pub center_mm: Option<[f64; 2]>,
    /// Duration of one repetition, s.
    #[serde(default)]
    pub duration_s: Option<f64>,
    /// Repetitions.
    #[serde(default)]
    pub repeat: Option<u32>,
}

impl Customisation {
    fn request(&self) -> ExerciseRequest {
        ExerciseRequest {
            name: self.exercise.clone(),
            repeat: self.repeat,
            scale: self.scale,
            center_mm: self.center_mm,
            duration_s: self.duration_s,
            patient: self.patient.clone(),
        }
    }
}

/// `GET /api/exercises`: the library, with each exercise's defaults.
pub async fn exercises() -> Json<Value> {
    let list: Vec<Value> = ExerciseKind::ALL
        .iter()
        .map(|&k| {
            let d = ExerciseParams::defaults(k);
            json!({
                "name": k.name(),
                "description": k.description(),
                "defaults": {
                    "scale": d.scale,
                    "center_mm": [d.centre.x_mm, d.centre.y_mm],
                    "duration_s": d.period_s,
                    "repeat": d.repetitions,
                },
            })
        })
        .collect();
    Json(Value::Array(list))
}

/// `POST /api/preview`: the customised path, checked as `exercise run` checks it.
pub async fn preview(State(state): State<AppState>, bytes: Bytes) -> ApiResult<Json<Value>> {
    let custom: Customisation = body(&bytes)?;
    let (config, global) = (state.config.clone(), state.global.clone());
    blocking(move || {
        let (play, params) = prepare(&custom.request(), &config, &global)?;
        Ok(Json(json!({
            "exercise": play.exercise().name(),
            "duration_s": play.duration_s(),
            "repetitions": params.repetitions,
            "scale": params.scale,
            "center_mm": [params.centre.x_mm, params.centre.y_mm],
            "period_s": params.period_s,
            "path_mm": path_points(&play),
        })))
    })
    .await
}

/// `GET /api/workspace`: the reachable grid points and their transmission index.
pub async fn workspace(State(state): State<AppState>) -> ApiResult<Json<Value>> {
    if let Some(map) = state.workspace.get() {
        return Ok(Json(map.clone()));
    }
    let geometry = state.config.geometry;
    let map = blocking(move || {
        let window = geometry.reach_window();
        let grid = WorkspaceGrid::new(&geometry, window, WORKSPACE_STEP_MM)
            .map_err(|e| anyhow::anyhow!("workspace grid: {e}"))?;
        let points: Vec<[f64; 3]> = grid
            .filter_map(|s| s.reach.ok().map(|r| [s.f.x_mm, s.f.y_mm, r.ti]))
            .collect();
        Ok(json!({
            "step_mm": WORKSPACE_STEP_MM,
            "window_mm": {
                "x_min": window.x_min_mm, "x_max": window.x_max_mm,
                "y_min": window.y_min_mm, "y_max": window.y_max_mm,
            },
            "points": points,
        }))
    })
    .await?;
    let _ = state.workspace.set(map.clone());
    Ok(Json(map))
}

/// A patient profile as the API takes it: `POST /api/patients` (with `id`) and
/// `PUT /api/patients/{id}`; what is left out takes `patient add`'s default.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ProfileBody {
    #[serde(default)]
    id: Option<String>,
    #[serde(default)]
    name: String,
    #[serde(default)]
    arm: Option<String>,
    #[serde(default)]
    upper_arm_mm: Option<f64>,
    #[serde(default)]
    forearm_mm: Option<f64>,
    #[serde(default)]
    notes: String,
}

impl ProfileBody {
    fn args(self, id: String) -> ApiResult<AddArgs> {
        let defaults = nurse_controller::exercise::ArmModel::MEAN_ADULT;
        let arm = match self.arm.as_deref() {
            None | Some("right") => ArmArg::Right,
            Some("left") => ArmArg::Left,
            Some(other) => {
                return Err(ApiError::bad_request(format!(
                    "arm '{other}' is neither left nor right"
                )));
            }
        };
        Ok(AddArgs {
            id,
            name: self.name,
            arm,
            upper_arm_mm: self.upper_arm_mm.unwrap_or(defaults.upper_arm_mm),
            forearm_mm: self.forearm_mm.unwrap_or(defaults.forearm_mm),
            notes: self.notes,
        })
    }
}

/// `GET /api/patients`.
pub async fn patients(State(state): State<AppState>) -> ApiResult<Json<Value>> {
    let global = state.global.clone();
    blocking(move || {
        let list = open_store(&global)?
            .patients()
            .map_err(refuse_user_errors)?;
        Ok(Json(serde_json::to_value(list)?))
    })
    .await
}

/// `POST /api/patients`: `patient add`.
pub async fn add_patient(State(state): State<AppState>, bytes: Bytes) -> ApiResult<Response> {
    let mut profile: ProfileBody = body(&bytes)?;
    let id = profile
        .id
        .take()
        .ok_or_else(|| ApiError::bad_request("a new patient needs an id"))?;
    let args = profile.args(id)?;
    let global = state.global.clone();
    let patient = blocking(move || crate::commands::patient::add(&args, &global)).await?;
    Ok((StatusCode::CREATED, Json(patient)).into_response())
}

/// `PUT /api/patients/{id}`: a changed profile (arm, segment lengths, name, notes).
pub async fn edit_patient(
    State(state): State<AppState>,
    Path(id): Path<String>,
    bytes: Bytes,
) -> ApiResult<Json<Value>> {
    let profile: ProfileBody = body(&bytes)?;
    if profile.id.as_ref().is_some_and(|given| *given != id) {
        return Err(ApiError::bad_request(format!(
            "the id of patient '{id}' cannot be changed"
        )));
    }
    let args = profile.args(id)?;
    let global = state.global.clone();
    blocking(move || {
        let patient = crate::commands::patient::edit(&args, &global)?;
        Ok(Json(serde_json::to_value(patient)?))
    })
    .await
}

/// `GET /api/patients/{id}`: the profile, prescriptions and number of sessions.
pub async fn patient(
    State(state): State<AppState>,
    Path(id): Path<String>,
) -> ApiResult<Json<Value>> {
    let global = state.global.clone();
    blocking(move || {
        let store = open_store(&global)?;
        let patient = store.patient(&id).map_err(refuse_user_errors)?;
        let prescriptions = store.prescriptions(&id).map_err(refuse_user_errors)?;
        let sessions = store.sessions(Some(&id)).map_err(refuse_user_errors)?.len();
        let mut doc = serde_json::to_value(patient)?;
        doc["prescriptions"] = serde_json::to_value(prescriptions)?;
        doc["sessions"] = json!(sessions);
        Ok(Json(doc))
    })
    .await
}

/// The body of `POST /api/patients/{id}/prescriptions`.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PrescriptionBody {
    exercise: String,
    #[serde(default)]
    scale: Option<f64>,
    #[serde(default)]
    center_mm: Option<[f64; 2]>,
    #[serde(default)]
    duration_s: Option<f64>,
    #[serde(default)]
    repeat: Option<u32>,
}

/// `POST /api/patients/{id}/prescriptions`: `patient prescribe`, after the exercise's
/// workspace and pace checks for this patient (a prescription that could not be played is
/// refused now, with the reason `exercise run` would give).
pub async fn prescribe(
    State(state): State<AppState>,
    Path(id): Path<String>,
    bytes: Bytes,
) -> ApiResult<Response> {
    let rx: PrescriptionBody = body(&bytes)?;
    let (config, global) = (state.config.clone(), state.global.clone());
    let rx = blocking(move || {
        let args = PrescribeArgs {
            id: id.clone(),
            exercise: rx.exercise.clone(),
            scale: rx.scale.unwrap_or(1.0),
            center: rx.center_mm,
            duration: rx.duration_s,
            repeat: rx.repeat.unwrap_or(1),
        };
        let request = ExerciseRequest {
            name: args.exercise.clone(),
            repeat: Some(args.repeat),
            scale: Some(args.scale),
            center_mm: args.center,
            duration_s: args.duration,
            patient: Some(id),
        };
        prepare(&request, &config, &global)?;
        crate::commands::patient::prescribe(&args, &global)
    })
    .await?;
    Ok((StatusCode::CREATED, Json(rx)).into_response())
}

/// `GET /api/patients/{id}/progress`: the figures of every completed session.
pub async fn progress(
    State(state): State<AppState>,
    Path(id): Path<String>,
) -> ApiResult<Json<Value>> {
    let global = state.global.clone();
    let rate_hz = 1.0 / state.config.run.cycle.as_secs_f64();
    blocking(move || {
        let store = open_store(&global)?;
        store.patient(&id).map_err(refuse_user_errors)?;
        let figures: Vec<history::SessionFigures> = store
            .sessions(Some(&id))
            .map_err(refuse_user_errors)?
            .iter()
            .filter(|s| s.stopped == "completed")
            .map(|s| history::figures(s, rate_hz))
            .collect();
        Ok(Json(json!({ "patient": id, "sessions": figures })))
    })
    .await
}

/// The query of `GET /api/sessions`.
#[derive(Debug, Deserialize)]
pub struct SessionQuery {
    patient: Option<String>,
    #[allow(dead_code)] // the access guard reads it
    token: Option<String>,
}

/// `GET /api/sessions[?patient=ID]`: `session list`.
pub async fn sessions(
    State(state): State<AppState>,
    Query(query): Query<SessionQuery>,
) -> ApiResult<Json<Value>> {
    let global = state.global.clone();
    blocking(move || {
        let store = open_store(&global)?;
        if let Some(id) = &query.patient {
            store.patient(id).map_err(refuse_user_errors)?;
        }
        let list = store
            .sessions(query.patient.as_deref())
            .map_err(refuse_user_errors)?;
        Ok(Json(serde_json::to_value(list)?))
    })
    .await
}

/// `GET /api/sessions/{id}`: the session row and its stored result.
pub async fn session(State(state): State<AppState>, Path(id): Path<i64>) -> ApiResult<Json<Value>> {
    let global = state.global.clone();
    blocking(move || {
        let store = open_store(&global)?;
        let session = store.session(id).map_err(refuse_user_errors)?;
        let summary = store
            .session_summary(id)
            .map_err(refuse_user_errors)?
            .and_then(|s| serde_json::from_str::<Value>(&s).ok());
        let mut doc = serde_json::to_value(session)?;
        doc["summary"] = summary.unwrap_or(Value::Null);
        Ok(Json(doc))
    })
    .await
}

/// The log file of session `id`, refused if it has none.
fn log_of(global: &crate::cli::GlobalOptions, id: i64) -> anyhow::Result<std::path::PathBuf> {
    let session = open_store(global)?
        .session(id)
        .map_err(refuse_user_errors)?;
    session
        .log_path
        .filter(|p| !p.is_empty())
        .map(std::path::PathBuf::from)
        .ok_or_else(|| crate::failure::Refusal::new(format!("session {id} has no log")).into())
}

/// `GET /api/sessions/{id}/tracking`: commanded and measured F over time, from the log.
pub async fn tracking(
    State(state): State<AppState>,
    Path(id): Path<i64>,
) -> ApiResult<Json<Value>> {
    let global = state.global.clone();
    blocking(move || {
        let path = log_of(&global, id)?;
        Ok(Json(serde_json::to_value(history::tracking(&path)?)?))
    })
    .await
}

/// `GET /api/sessions/{id}/log`: the session's MCAP log, as a download.
pub async fn log(State(state): State<AppState>, Path(id): Path<i64>) -> ApiResult<Response> {
    let global = state.global.clone();
    let (name, bytes) = blocking(move || {
        let path = log_of(&global, id)?;
        let bytes = std::fs::read(&path).map_err(|e| {
            crate::failure::Refusal::new(format!("the log {} of session {id}: {e}", path.display()))
        })?;
        Ok((format!("session-{id}.mcap"), bytes))
    })
    .await?;
    Ok((
        [
            (header::CONTENT_TYPE, "application/octet-stream".to_owned()),
            (
                header::CONTENT_DISPOSITION,
                format!("attachment; filename=\"{name}\""),
            ),
        ],
        bytes,
    )
        .into_response())
}

/// `POST /api/runs`: starts an exercise on the device; answers once it moves (202, the
/// session) or with why it did not (400 refused, 409 a run under way).
pub async fn start_run(State(state): State<AppState>, bytes: Bytes) -> ApiResult<Response> {
    let custom: Customisation = body(&bytes)?;
    match state.runs.start(custom.request()).await {
        Ok(started) => Ok((StatusCode::ACCEPTED, Json(started)).into_response()),
        Err(StartError::Busy(why)) => Err(ApiError::status(StatusCode::CONFLICT, why)),
        Err(StartError::Failed(e)) => Err(e.into()),
    }
}

/// `GET /api/run`: the run under way and the last one's result.
pub async fn run_state(State(state): State<AppState>) -> Json<Value> {
    Json(state.runs.state())
}

/// `POST /api/stop`: the emergency stop, as `nurse-ctl estop`.
pub async fn stop(State(state): State<AppState>) -> ApiResult<Json<Value>> {
    let runs = state.runs.clone();
    let under_way = runs.under_way();
    blocking(move || {
        runs.press_stop("button").map_err(|e| {
            anyhow::anyhow!(
                "the emergency stop cannot be pressed: {e}; use the hardware emergency stop"
            )
        })
    })
    .await?;
    Ok(Json(json!({ "pressed": true, "run_under_way": under_way })))
}

/// `GET /api/device`: the boards (read now when no run holds the device, else the run's last
/// sample), and the last fault in the history.
pub async fn device(State(state): State<AppState>) -> ApiResult<Json<Value>> {
    let (config, global) = (state.config.clone(), state.global.clone());
    let guard = state.runs.reading();
    let live = state.runs.last_sample();
    blocking(move || {
        let status = match &guard {
            Some(_) => Some(crate::commands::status::read(&config, &global)?),
            None => None,
        };
        drop(guard);
        let last_fault = open_store(&global)?
            .sessions(None)
            .map_err(refuse_user_errors)?
            .into_iter()
            .rev()
            .find(|s| s.stopped == "fault");
        Ok(Json(json!({
            "device": global.port.clone().unwrap_or_else(|| "simulated".into()),
            "run_under_way": status.is_none(),
            "status": status,
            "sample": live,
            "last_fault": last_fault.map(|s| json!({
                "session": s.id, "stopped": s.stopped, "reason": s.reason, "at": s.ended_at,
            })),
        })))
    })
    .await
}
