//! `nurse-ctl ui`: the therapist's and the patient's interface, a local web application served
//! from the binary (pages embedded, nothing fetched from elsewhere, usable offline).
//!
//! - [`access`]: who may use the API: loopback only, or a token printed at start.
//! - [`api`]: the JSON API; each handler calls the library functions the command line calls.
//! - [`runs`]: one run at a time on a thread of its own, the live channel, the emergency stop
//!   and the dead man.
//! - [`history`]: a session's tracking and the progress figures, from the logs.
//! - [`assets`]: the pages (`src/ui/assets/`), compiled in.
//!
//! The pages: `/` the therapist's (patients, prescriptions, the exercise library with its
//! preview over the workspace, the device, runs and the emergency stop, history) and
//! `/patient.html` the patient's (full screen: the target, the hand and its trail, the
//! repetition and the score). Both hold the WebSocket `/api/live` open and answer its samples,
//! which is what the dead man listens for. `docs/ui.md` describes the pages and the API.

pub mod access;
pub mod api;
pub mod assets;
pub mod error;
pub mod history;
pub mod runs;

use std::net::SocketAddr;
use std::sync::{Arc, OnceLock};
use std::time::Duration;

use axum::Router;
use axum::extract::State;
use axum::extract::ws::{Message, WebSocket, WebSocketUpgrade};
use axum::response::Response;
use axum::routing::{get, post};
use serde_json::Value;
use tokio::sync::broadcast::error::RecvError;

use crate::cli::GlobalOptions;
use crate::config::Config;

/// Everything a handler reaches.
pub struct Ui {
    /// The device configuration.
    pub config: Config,
    /// The global options the server was started with (`--port`, `--data-dir`, ...).
    pub global: GlobalOptions,
    /// The access rule.
    pub access: access::Access,
    /// The runs and the live channel.
    pub runs: Arc<runs::Runs>,
    /// The workspace map, computed at the first request.
    pub workspace: OnceLock<Value>,
}

/// The handlers' state.
pub type AppState = Arc<Ui>;

/// How often the server looks whether a stop signal asks it to end.
const SIGNAL_POLL: Duration = Duration::from_millis(100);

/// The application: pages and API.
pub fn router(state: AppState) -> Router {
    let api = Router::new()
        .route("/exercises", get(api::exercises))
        .route("/preview", post(api::preview))
        .route("/workspace", get(api::workspace))
        .route(
            "/patients",
            get(api::patients::patients).post(api::patients::add_patient),
        )
        .route(
            "/patients/{id}",
            get(api::patients::patient).put(api::patients::edit_patient),
        )
        .route(
            "/patients/{id}/prescriptions",
            post(api::patients::prescribe),
        )
        .route("/patients/{id}/progress", get(api::patients::progress))
        .route("/sessions", get(api::sessions::sessions))
        .route("/sessions/{id}", get(api::sessions::session))
        .route("/sessions/{id}/tracking", get(api::sessions::tracking))
        .route("/sessions/{id}/log", get(api::sessions::log))
        .route("/runs", post(api::start_run))
        .route("/run", get(api::run_state))
        .route("/stop", post(api::stop))
        .route("/device", get(api::device))
        .route("/live", get(live))
        .fallback(|| async {
            error::ApiError::status(
                axum::http::StatusCode::NOT_FOUND,
                "no such endpoint: docs/ui.md lists them",
            )
        })
        .layer(axum::middleware::from_fn_with_state(
            state.clone(),
            access::guard,
        ));
    Router::new()
        .nest("/api", api)
        .fallback(assets::page)
        .with_state(state)
}

/// `GET /api/live`: the WebSocket every page keeps open: the state when it connects, then
/// `started`, `sample` (one per control cycle), `stop_pressed` and `ended` events as JSON text.
/// Pages answer with `{"type": "alive"}` (any text message counts) a few times a second while
/// samples come: the dead man's proof that someone is watching.
async fn live(State(state): State<AppState>, upgrade: WebSocketUpgrade) -> Response {
    upgrade.on_upgrade(move |socket| follow(state, socket))
}

async fn follow(state: AppState, mut socket: WebSocket) {
    let runs = state.runs.clone();
    // Subscribed before the state is read, so that nothing between the two is lost.
    let mut events = runs.subscribe();
    runs.connected();
    let hello = runs.state().to_string();
    if socket.send(Message::Text(hello.into())).await.is_ok() {
        loop {
            tokio::select! {
                event = events.recv() => match event {
                    Ok(text) => {
                        if socket.send(Message::Text(text.as_ref().into())).await.is_err() {
                            break;
                        }
                    }
                    // A slow page loses the oldest frames, not the connection.
                    Err(RecvError::Lagged(_)) => {}
                    Err(RecvError::Closed) => break,
                },
                incoming = socket.recv() => match incoming {
                    Some(Ok(Message::Close(_)) | Err(_)) | None => break,
                    // The page's answers to the samples: what keeps the dead man off.
                    Some(Ok(Message::Text(_))) => runs.heard(),
                    Some(Ok(_)) => {}
                },
            }
        }
    }
    runs.disconnected();
}

/// Serves the interface on `listen` until a stop signal (Ctrl-C, SIGTERM, SIGHUP), which also
/// stops a run under way; then waits for that run's smooth stop.
///
/// # Errors
/// The address cannot be listened on, or the server fails.
pub fn serve(listen: SocketAddr, config: &Config, global: &GlobalOptions) -> anyhow::Result<()> {
    let runtime = tokio::runtime::Builder::new_multi_thread()
        .worker_threads(2)
        .enable_all()
        .build()?;
    // A person watches these runs: the simulated device keeps to the wall clock.
    let global = &GlobalOptions {
        sim_wall_clock: true,
        ..global.clone()
    };
    runtime.block_on(async {
        let listener = tokio::net::TcpListener::bind(listen).await.map_err(|e| {
            crate::failure::Refusal::new(format!(
                "cannot listen on {listen}: {e}; choose another address with --listen"
            ))
        })?;
        let bound = listener.local_addr()?;
        let access = access::Access::for_address(bound)?;
        let state = Arc::new(Ui {
            config: config.clone(),
            global: global.clone(),
            runs: runs::Runs::new(config.clone(), global.clone()),
            access,
            workspace: OnceLock::new(),
        });
        announce(bound, &state.access);
        tokio::spawn(state.runs.clone().watch_dead_man());
        let runs = state.runs.clone();
        axum::serve(listener, router(state))
            .with_graceful_shutdown(async {
                while !crate::stop::signalled() {
                    tokio::time::sleep(SIGNAL_POLL).await;
                }
            })
            .await?;
        // The signal pressed the run's stop too; wait for its smooth stop and its session row.
        while runs.under_way() {
            tokio::time::sleep(SIGNAL_POLL).await;
        }
        anyhow::Ok(())
    })
}

/// Prints where to open the pages (on stdout, one line each, so a script can read them).
fn announce(bound: SocketAddr, access: &access::Access) {
    let host = if bound.ip().is_unspecified() {
        "THIS-COMPUTER".to_owned()
    } else {
        match bound {
            SocketAddr::V4(a) => a.ip().to_string(),
            SocketAddr::V6(a) => format!("[{}]", a.ip()),
        }
    };
    let base = format!("http://{host}:{}", bound.port());
    let query = access
        .token
        .as_ref()
        .map_or(String::new(), |t| format!("?token={t}"));
    println!("therapist: {base}/{query}");
    println!("patient:   {base}/patient.html{query}");
    if let Some(token) = &access.token {
        println!("token:     {token}");
    }
    eprintln!("nurse-ctl ui: serving; Ctrl-C ends it (and stops a run under way smoothly)");
}
