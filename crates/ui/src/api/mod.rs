//! The JSON API under the pages (`docs/ui.md` lists every endpoint). Each handler calls the
//! library functions the command line calls: the same checks, the same store, the same
//! refusals (a 400 with the one line and the limit, nothing moved or written).
//!
//! Here the exercise library, the preview, runs and the device; [`patients`] for profiles,
//! prescriptions and progress, [`sessions`] for the history and its logs.

pub mod homing;
pub mod patients;
pub mod sessions;

use axum::Json;
use axum::body::Bytes;
use axum::extract::State;
use axum::http::StatusCode;
use axum::response::{IntoResponse, Response};
use nurse_controller::exercise::dose::DoseChanges;
use nurse_controller::exercise::{ExerciseKind, ExerciseParams};
use nurse_kinematics::WorkspaceGrid;
use serde::de::DeserializeOwned;
use serde::{Deserialize, Serialize};
use serde_json::{Value, json};

use super::AppState;
use super::error::{ApiError, ApiResult};
use super::runs::StartError;
use nurse_app::data::{CommandStore, open_store, refuse_user_errors};
use nurse_app::run::exercise::{ExerciseRequest, prepare};
use nurse_app::run::live::path_points;
use nurse_app::run::ride_request::{RideRequest, motion_named};

/// Grid step of the workspace map the exercise preview is drawn over, mm.
pub const WORKSPACE_STEP_MM: f64 = 10.0;

/// Runs `f` (store or device work) off the server's workers.
pub(super) async fn blocking<T: Send + 'static>(
    f: impl FnOnce() -> anyhow::Result<T> + Send + 'static,
) -> ApiResult<T> {
    tokio::task::spawn_blocking(f)
        .await
        .map_err(|e| ApiError::status(StatusCode::INTERNAL_SERVER_ERROR, e.to_string()))?
        .map_err(ApiError::from)
}

/// The body as `T`, or a 400 naming what is wrong with it.
pub(super) fn body<T: DeserializeOwned>(bytes: &Bytes) -> ApiResult<T> {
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
    /// Repetitions (any integer: one outside `1..=MAX_REPETITIONS` is refused naming it).
    #[serde(default, alias = "repetitions")]
    pub repeat: Option<i64>,
    /// The assist level (-100 to 100, `docs/assist.md`); left out, the patient's stored
    /// level, else 100 (passive guidance).
    #[serde(default)]
    pub assist: Option<i32>,
    /// A run only: VARONE mounted on F, the 5-DoF session (a preview leaves it aside: the
    /// path is the same).
    #[serde(default)]
    pub varone: Option<VaroneChoice>,
}

/// VARONE on F for a run: `exercise run --varone-levels P,D,F --varone-motion M`. What is left
/// out is the command line's: the patient's stored levels, else the configuration's; flexion.
#[derive(Debug, Default, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct VaroneChoice {
    /// `[pronosupination, deviation, flexion]`, 0..=10 each.
    #[serde(default)]
    pub levels: Option<[u8; 3]>,
    /// `pronosupination`, `deviation` or `flexion`.
    #[serde(default)]
    pub motion: Option<String>,
}

impl VaroneChoice {
    /// The application's request, or a 400 naming a motion that is not one of the three (the
    /// levels are checked with the patient's, where the command line checks them).
    fn request(&self) -> ApiResult<RideRequest> {
        let motion = self
            .motion
            .as_deref()
            .map(motion_named)
            .transpose()
            .map_err(ApiError::from)?;
        Ok(RideRequest {
            levels: self.levels,
            motion,
        })
    }
}

impl Customisation {
    /// The request, or a 400 naming an assist level out of range.
    fn request(&self) -> ApiResult<ExerciseRequest> {
        let assist = self
            .assist
            .map(nurse_controller::assist::AssistLevel::new)
            .transpose()
            .map_err(|e| ApiError::bad_request(e.to_string()))?;
        Ok(ExerciseRequest {
            name: self.exercise.clone(),
            changes: DoseChanges {
                scale: self.scale,
                centre_mm: self.center_mm,
                period_s: self.duration_s,
                repetitions: self.repeat,
            },
            patient: self.patient.clone(),
            assist,
        })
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

/// `GET /api/defaults`: what every form offers before the therapist changes it, from the
/// constants the command line takes when an option is left out: a new patient's arm and
/// lengths (`patient add`), a run's assist level (`exercise run --assist`) and VARONE's levels
/// and motion (`--varone-levels`, `--varone-motion`: the configuration's `[varone]` levels for
/// a patient who has none stored). Each exercise's own defaults are `GET /api/exercises`'.
pub async fn defaults(State(state): State<AppState>) -> Json<Value> {
    use nurse_app::patients::{DEFAULT_ARM, DEFAULT_FOREARM_MM, DEFAULT_UPPER_ARM_MM};
    Json(json!({
        "patient": {
            "arm": DEFAULT_ARM.as_str(),
            "upper_arm_mm": DEFAULT_UPPER_ARM_MM,
            "forearm_mm": DEFAULT_FOREARM_MM,
        },
        "run": {
            "assist": nurse_controller::assist::AssistLevel::default().percent(),
            "varone": {
                "levels": state.config.varone.levels.levels,
                "motion": nurse_app::run::ride_request::DEFAULT_MOTION.name(),
            },
        },
    }))
}

/// `POST /api/preview`: the customised path, checked as `exercise run` checks it.
pub async fn preview(State(state): State<AppState>, bytes: Bytes) -> ApiResult<Json<Value>> {
    let custom: Customisation = body(&bytes)?;
    let request = custom.request()?;
    let (config, global) = (state.config.clone(), state.global.clone());
    blocking(move || {
        let (play, params, _) = prepare(&request, &config, &CommandStore::new(&global))?;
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

/// `POST /api/runs`: starts an exercise on the device; answers once it moves (202, the
/// session) or with why it did not (400 refused, 409 a run under way).
pub async fn start_run(State(state): State<AppState>, bytes: Bytes) -> ApiResult<Response> {
    let custom: Customisation = body(&bytes)?;
    let ride = custom
        .varone
        .as_ref()
        .map(VaroneChoice::request)
        .transpose()?;
    match state.runs.start(custom.request()?, ride).await {
        Ok(started) => Ok((StatusCode::ACCEPTED, Json(started)).into_response()),
        Err(StartError::Busy(why)) => Err(ApiError::status(StatusCode::CONFLICT, why)),
        Err(StartError::Failed(e)) => Err(e.into()),
    }
}

/// `GET /api/run`: the run under way and the last one's result.
pub async fn run_state(State(state): State<AppState>) -> Json<Value> {
    Json(state.runs.state())
}

/// The emergency stop, pressed from a page (`POST /api/stop`, or a stop message on the live
/// channel): `pressed`, `run_under_way`, and `signalled` (the pid of a run from the command line
/// that was sent SIGTERM because the emergency-stop file could not be written).
///
/// # Errors
/// Nothing could stop the run (a 500 that says to use the hardware emergency stop).
pub(crate) async fn press_stop(
    runs: &std::sync::Arc<super::runs::Runs>,
    by: &'static str,
) -> ApiResult<Value> {
    let runs = runs.clone();
    let under_way = runs.under_way();
    let pressed = blocking(move || {
        runs.press_stop(by).map_err(|e| {
            anyhow::anyhow!(
                "the emergency stop cannot be pressed: {e}; use the hardware emergency stop"
            )
        })
    })
    .await?;
    Ok(json!({
        "pressed": true,
        "run_under_way": under_way || pressed.signalled.is_some(),
        "signalled": pressed.signalled,
    }))
}

/// `POST /api/stop`: the emergency stop, as `nurse-ctl estop`.
pub async fn stop(State(state): State<AppState>) -> ApiResult<Json<Value>> {
    press_stop(&state.runs, "button").await.map(Json)
}

/// `GET /api/device`: what is known without the bus: the last boards' read (`status`, with
/// `read_at`), the run's last sample while one holds the device, and the last fault in the
/// history. A GET never touches the device: any page can make a browser send one (an image
/// sends no `Origin`), so reading the boards is `POST /api/device/read`.
pub async fn device(State(state): State<AppState>) -> ApiResult<Json<Value>> {
    let global = state.global.clone();
    let runs = state.runs.clone();
    blocking(move || {
        let last_fault = open_store(&global)?
            .sessions(None)
            .map_err(refuse_user_errors)?
            .into_iter()
            .rev()
            .find(|s| s.stopped == "fault");
        let (status, read_at) = runs.last_read().unzip();
        Ok(Json(json!({
            "device": global.port.clone().unwrap_or_else(|| "simulated".into()),
            "homing": homing::panel_state(&global),
            "run_under_way": runs.under_way(),
            "status": status,
            "read_at": read_at,
            "sample": runs.last_sample(),
            "last_fault": last_fault.map(|s| json!({
                "session": s.id, "stopped": s.stopped, "reason": s.reason, "at": s.ended_at,
            })),
        })))
    })
    .await
}

/// `POST /api/device/read`: brings the bus up and reads each board (as `status --json`),
/// without moving anything; 409 while a run holds the device. Then answers as `GET
/// /api/device`.
pub async fn read_device(State(state): State<AppState>) -> ApiResult<Json<Value>> {
    let (config, global) = (state.config.clone(), state.global.clone());
    let Some(guard) = state.runs.reading() else {
        return Err(ApiError::status(
            StatusCode::CONFLICT,
            "a run holds the device: its panel shows the run's last position; read the boards after it ends",
        ));
    };
    blocking(move || {
        let status = nurse_app::status::read(&config, &global)?;
        guard.read(serde_json::to_value(status)?);
        Ok(())
    })
    .await?;
    device(State(state)).await
}
