//! The session history: rows, stored results, tracking from the logs, and the logs themselves.

use axum::Json;
use axum::extract::{Path, Query, State};
use axum::http::header;
use axum::response::{IntoResponse, Response};
use serde::Deserialize;
use serde_json::Value;

use super::blocking;
use crate::AppState;
use crate::error::ApiResult;
use crate::history;
use nurse_app::data::{open_store, refuse_user_errors};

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
fn log_of(global: &nurse_app::Context, id: i64) -> anyhow::Result<std::path::PathBuf> {
    let session = open_store(global)?
        .session(id)
        .map_err(refuse_user_errors)?;
    let path = session
        .log_path
        .filter(|p| !p.is_empty())
        .map(std::path::PathBuf::from)
        .ok_or_else(|| nurse_app::failure::Refusal::new(format!("session {id} has no log")))?;
    // Only an MCAP log inside the data folder is served: a session row (from a restored
    // backup, say) could name any file the user can read.
    nurse_store::folder::session_log(&nurse_app::data::data_dir(global), &path).map_err(|_| {
        nurse_app::failure::Refusal::new(format!(
            "the log of session {id} is not an MCAP file in the data folder: open it where it is"
        ))
        .into()
    })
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

/// `GET /api/sessions/{id}/varone`: a 5-DoF session's VARONE figures as the run stored them
/// (motion, levels, RMS against the prescription, range of motion per joint, SPARC).
pub async fn varone(State(state): State<AppState>, Path(id): Path<i64>) -> ApiResult<Json<Value>> {
    let global = state.global.clone();
    blocking(move || {
        let session = open_store(&global)?
            .session(id)
            .map_err(refuse_user_errors)?;
        Ok(Json(serde_json::to_value(history::wrist(&session)?)?))
    })
    .await
}

/// `GET /api/sessions/{id}/log`: the session's MCAP log, as a download.
pub async fn log(State(state): State<AppState>, Path(id): Path<i64>) -> ApiResult<Response> {
    let global = state.global.clone();
    let (name, bytes) = blocking(move || {
        let path = log_of(&global, id)?;
        let bytes = std::fs::read(&path).map_err(|e| {
            nurse_app::failure::Refusal::new(format!(
                "the log {} of session {id}: {e}",
                path.display()
            ))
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
