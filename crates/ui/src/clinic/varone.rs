//! The clinic server's VARONE prescriptions and sessions' logs: `GET` and `POST
//! /api/clinic/patients/{id}/varone-prescriptions` (a patient's wrist levels, pulled by its
//! device at the next sync) and `GET /api/clinic/patients/{id}/sessions/{session}/log` (a
//! session's MCAP log as a download). Both through [`nurse_clinic::view`], as the therapist's
//! login under row-level security, as every other query of the page.

use axum::Json;
use axum::body::Bytes;
use axum::extract::{Path, State};
use axum::http::{StatusCode, header};
use axum::response::{IntoResponse, Response};
use serde::Deserialize;
use serde_json::Value;
use uuid::Uuid;

use super::super::AppState;
use super::super::api::body;
use super::super::error::{ApiError, ApiResult};
use super::{internal, patient_id, query};
use nurse_clinic::view;

/// The body of a VARONE prescription: `{"levels": [P, D, F]}`.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct VaroneBody {
    /// `[pronosupination, deviation, flexion]`, 0 to 10.
    levels: [i32; 3],
}

/// `GET /api/clinic/patients/{id}/varone-prescriptions`: newest first (the first is the one
/// the device plays).
pub async fn varone_prescriptions(
    State(state): State<AppState>,
    Path(id): Path<String>,
) -> ApiResult<Json<Value>> {
    let id = patient_id(&id)?;
    let list = query(&state, move |c| view::varone_prescriptions(c, id)).await?;
    Ok(Json(serde_json::to_value(list).map_err(internal)?))
}

/// `POST /api/clinic/patients/{id}/varone-prescriptions`: the patient's VARONE levels from
/// its next session at home on; a level off the scale is refused (400).
pub async fn prescribe_varone(
    State(state): State<AppState>,
    Path(id): Path<String>,
    bytes: Bytes,
) -> ApiResult<Response> {
    let id = patient_id(&id)?;
    let rx: VaroneBody = body(&bytes)?;
    let written = query(&state, move |c| view::prescribe_varone(c, id, rx.levels)).await?;
    Ok((StatusCode::CREATED, Json(written)).into_response())
}

/// `GET /api/clinic/patients/{id}/sessions/{session}/log`: the session's MCAP log as a
/// download (404 if its device sent none).
pub async fn session_log(
    State(state): State<AppState>,
    Path((id, session)): Path<(String, String)>,
) -> ApiResult<Response> {
    let id = patient_id(&id)?;
    let session = Uuid::parse_str(&session).map_err(|_| {
        ApiError::bad_request(format!(
            "session '{session}' is not a record id (a UUID, as the patient's latest session \
             gives it)"
        ))
    })?;
    let log = query(&state, move |c| view::session_log(c, id, session))
        .await?
        .ok_or_else(|| {
            ApiError::status(
                StatusCode::NOT_FOUND,
                format!("session {session} has no log at the clinic (its device sent none)"),
            )
        })?;
    let disposition = format!("attachment; filename=\"nurse-session-{session}.mcap\"");
    Ok((
        [
            (header::CONTENT_TYPE, "application/octet-stream".to_owned()),
            (header::CONTENT_DISPOSITION, disposition),
        ],
        log,
    )
        .into_response())
}
