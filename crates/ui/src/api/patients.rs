//! Patients: profiles (`patient add`, edited), prescriptions (`patient prescribe`, after the
//! checks `exercise run` makes) and the progress figures of their sessions.

use axum::Json;
use axum::body::Bytes;
use axum::extract::{Path, State};
use axum::http::StatusCode;
use axum::response::{IntoResponse, Response};
use serde::Deserialize;
use serde_json::{Value, json};

use super::{blocking, body};
use crate::AppState;
use crate::error::{ApiError, ApiResult};
use crate::history;
use nurse_app::data::{open_store, refuse_user_errors};
use nurse_app::failure::Refusal;
use nurse_app::patients::{self, PrescribeRequest, Profile};
use nurse_store::{Arm, Patient};

/// A patient profile as the API takes it: `POST /api/patients` (with `id`), where what is
/// left out takes `patient add`'s default, and `PUT /api/patients/{id}`, where what is left
/// out keeps its stored value.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ProfileBody {
    #[serde(default)]
    id: Option<String>,
    #[serde(default)]
    name: Option<String>,
    #[serde(default)]
    arm: Option<String>,
    #[serde(default)]
    upper_arm_mm: Option<f64>,
    #[serde(default)]
    forearm_mm: Option<f64>,
    #[serde(default)]
    notes: Option<String>,
}

impl ProfileBody {
    /// The profile for `id`, what is left out taken from `stored` (an edit) or from
    /// `patient add`'s defaults (a new patient).
    fn profile(self, id: String, stored: Option<&Patient>) -> Result<Profile, Refusal> {
        let arm = match self.arm.as_deref() {
            None => stored.map_or(patients::DEFAULT_ARM, |p| p.arm),
            Some("right") => Arm::Right,
            Some("left") => Arm::Left,
            Some(other) => {
                return Err(Refusal::new(format!(
                    "arm '{other}' is neither left nor right"
                )));
            }
        };
        Ok(Profile {
            id,
            name: self
                .name
                .or_else(|| stored.map(|p| p.name.clone()))
                .unwrap_or_default(),
            arm,
            upper_arm_mm: self
                .upper_arm_mm
                .or(stored.map(|p| p.upper_arm_mm))
                .unwrap_or(patients::DEFAULT_UPPER_ARM_MM),
            forearm_mm: self
                .forearm_mm
                .or(stored.map(|p| p.forearm_mm))
                .unwrap_or(patients::DEFAULT_FOREARM_MM),
            notes: self
                .notes
                .or_else(|| stored.map(|p| p.notes.clone()))
                .unwrap_or_default(),
        })
    }
}

/// `GET /api/patients`.
pub async fn patients(State(state): State<AppState>) -> ApiResult<Json<Value>> {
    let global = state.global.clone();
    blocking(move || Ok(Json(serde_json::to_value(patients::list(&global)?)?))).await
}

/// `POST /api/patients`: `patient add`.
pub async fn add_patient(State(state): State<AppState>, bytes: Bytes) -> ApiResult<Response> {
    let mut profile: ProfileBody = body(&bytes)?;
    let id = profile
        .id
        .take()
        .ok_or_else(|| ApiError::bad_request("a new patient needs an id"))?;
    let profile = profile
        .profile(id, None)
        .map_err(|r| ApiError::bad_request(r.message))?;
    let global = state.global.clone();
    let patient = blocking(move || patients::add(&profile, &global)).await?;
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
    let global = state.global.clone();
    blocking(move || {
        let stored = open_store(&global)?
            .patient(&id)
            .map_err(refuse_user_errors)?;
        let profile = profile.profile(id, Some(&stored))?;
        let patient = patients::edit(&profile, &global)?;
        Ok(Json(serde_json::to_value(patient)?))
    })
    .await
}

/// `GET /api/patients/{id}`: `patient show`'s details (profile, prescriptions, VARONE
/// levels, assist level, number of sessions).
pub async fn patient(
    State(state): State<AppState>,
    Path(id): Path<String>,
) -> ApiResult<Json<Value>> {
    let global = state.global.clone();
    blocking(move || {
        Ok(Json(serde_json::to_value(patients::details(
            &id, &global,
        )?)?))
    })
    .await
}

/// The body of `POST /api/patients/{id}/prescriptions`, and of the clinic's
/// `POST /api/clinic/patients/{id}/prescriptions`.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PrescriptionBody {
    pub(crate) exercise: String,
    #[serde(default)]
    pub(crate) scale: Option<f64>,
    #[serde(default)]
    pub(crate) center_mm: Option<[f64; 2]>,
    #[serde(default)]
    pub(crate) duration_s: Option<f64>,
    /// Repetitions (any integer: one outside `1..=MAX_REPETITIONS` is refused naming it).
    #[serde(default, alias = "repetitions")]
    pub(crate) repeat: Option<i64>,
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
        let request = PrescribeRequest {
            id: id.clone(),
            exercise: rx.exercise.clone(),
            scale: rx.scale.unwrap_or(1.0),
            center: rx.center_mm,
            duration: rx.duration_s,
            repeat: rx.repeat.unwrap_or(1),
            varone_levels: None,
            assist: None,
        };
        patients::prescribe(&request, &config, &global)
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
