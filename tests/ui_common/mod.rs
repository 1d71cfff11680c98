//! What the interface's tests share: `nurse-ctl ui` started in a scratch data folder on a
//! free port, an HTTP client for its API and a client for its live channel.

#![allow(dead_code)] // each test file uses its own part of this

use std::io::{BufRead as _, BufReader};
use std::path::PathBuf;
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

use axum::body::Bytes;
use axum::http::Request;
use futures_util::{SinkExt as _, StreamExt as _};
use http_body_util::{BodyExt as _, Full};
use hyper_util::client::legacy::Client;
use hyper_util::client::legacy::connect::HttpConnector;
use hyper_util::rt::TokioExecutor;
use serde_json::Value;
use tokio_tungstenite::tungstenite::Message;

/// A running `nurse-ctl ui`, stopped (SIGTERM, as Ctrl-C) and its folder removed on drop.
pub(crate) struct UiServer {
    child: Child,
    /// `http://127.0.0.1:PORT`.
    pub(crate) base: String,
    /// The printed token (every server prints one).
    pub(crate) token: Option<String>,
    /// The therapist's address as printed (with its one-time code).
    pub(crate) printed: String,
    /// The patient's address as printed (with a code of its own), on a device's server.
    pub(crate) printed_patient: Option<String>,
    /// The data folder.
    pub(crate) data: PathBuf,
    client: Client<HttpConnector, Full<Bytes>>,
}

impl UiServer {
    /// `nurse-ctl ui --listen LISTEN` in a fresh data folder named after `name`.
    pub(crate) fn start(name: &str, listen: &str) -> Self {
        Self::start_with(name, listen, &[])
    }

    /// As [`start`](Self::start), with more environment (`NURSE_UI_CLINIC` for the clinic's
    /// view).
    pub(crate) fn start_with(name: &str, listen: &str, env: &[(&str, &str)]) -> Self {
        Self::start_args(name, listen, env, &[])
    }

    /// As [`start_with`](Self::start_with), with global options before `ui` (`--config FILE`).
    pub(crate) fn start_args(
        name: &str,
        listen: &str,
        env: &[(&str, &str)],
        global: &[&std::ffi::OsStr],
    ) -> Self {
        Self::start_wrapped(name, listen, env, global, &[])
    }

    /// As [`start_args`](Self::start_args), started through `wrapper` (a command that ends in
    /// `exec` of the rest, such as `prlimit --nofile=256`), so that its pid is the server's.
    pub(crate) fn start_wrapped(
        name: &str,
        listen: &str,
        env: &[(&str, &str)],
        global: &[&std::ffi::OsStr],
        wrapper: &[&str],
    ) -> Self {
        Self::start_full(name, listen, env, global, wrapper, &[])
    }

    /// As [`start`](Self::start), with options of `ui` after `--listen` (`--imu-port PATH`).
    pub(crate) fn start_ui(name: &str, listen: &str, ui: &[&str]) -> Self {
        Self::start_full(name, listen, &[], &[], &[], ui)
    }

    fn start_full(
        name: &str,
        listen: &str,
        env: &[(&str, &str)],
        global: &[&std::ffi::OsStr],
        wrapper: &[&str],
        ui: &[&str],
    ) -> Self {
        let data = std::env::temp_dir().join(format!("nurse-ui-{name}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&data);
        std::fs::create_dir_all(&data).unwrap();
        let binary = env!("CARGO_BIN_EXE_nurse-ctl");
        let mut command = match wrapper.split_first() {
            Some((program, args)) => {
                let mut c = Command::new(program);
                c.args(args).arg(binary);
                c
            }
            None => Command::new(binary),
        };
        let mut child = command
            .args(global)
            .args(["ui", "--listen", listen])
            .args(ui)
            .env("NURSE_DATA_DIR", &data)
            .envs(env.iter().copied())
            .stdout(Stdio::piped())
            .stderr(if std::env::var_os("NURSE_UI_TEST_STDERR").is_some() {
                Stdio::inherit()
            } else {
                Stdio::null()
            })
            .spawn()
            .expect("nurse-ctl ui starts");
        let mut lines = BufReader::new(child.stdout.take().unwrap()).lines();
        let mut base = None;
        let mut token = None;
        let mut printed = String::new();
        let mut printed_patient = None;
        while base.is_none() || token.is_none() {
            let line = lines.next().expect("the addresses are printed").unwrap();
            if let Some(url) = line.strip_prefix("patient:") {
                printed_patient = Some(url.trim().to_owned());
            }
            if let Some(url) = line.strip_prefix("therapist: ") {
                url.clone_into(&mut printed);
                let port = url
                    .trim_start_matches("http://")
                    .split(['/', '?', '#'])
                    .next()
                    .unwrap()
                    .rsplit(':')
                    .next()
                    .unwrap()
                    .to_owned();
                base = Some(format!("http://127.0.0.1:{port}"));
            }
            if let Some(t) = line.strip_prefix("token:") {
                token = Some(t.trim().to_owned());
            }
        }
        // Nothing more is printed; keep the pipe open and drained.
        std::thread::spawn(move || lines.for_each(drop));
        Self {
            child,
            base: base.unwrap(),
            token,
            printed,
            printed_patient,
            data,
            client: Client::builder(TokioExecutor::new()).build_http(),
        }
    }

    /// The process id (to send it signals).
    pub(crate) fn pid(&self) -> u32 {
        self.child.id()
    }

    /// `METHOD path` with `body` (JSON) and extra `headers`; the status and the parsed body.
    pub(crate) async fn call_with(
        &self,
        method: &str,
        path: &str,
        body: Option<&Value>,
        headers: &[(&str, &str)],
    ) -> (u16, Value) {
        let (status, _, doc) = self.call_headers(method, path, body, headers).await;
        (status, doc)
    }

    /// As [`call_with`](Self::call_with), with the answer's headers.
    pub(crate) async fn call_headers(
        &self,
        method: &str,
        path: &str,
        body: Option<&Value>,
        headers: &[(&str, &str)],
    ) -> (u16, axum::http::HeaderMap, Value) {
        let mut request = Request::builder()
            .method(method)
            .uri(format!("{}{path}", self.base));
        for (name, value) in headers {
            request = request.header(*name, *value);
        }
        let bytes = body.map_or_else(Bytes::new, |b| Bytes::from(b.to_string()));
        let response = self
            .client
            .request(request.body(Full::new(bytes)).unwrap())
            .await
            .expect("the server answers");
        let status = response.status().as_u16();
        let answer_headers = response.headers().clone();
        let bytes = response.into_body().collect().await.unwrap().to_bytes();
        let doc = serde_json::from_slice(&bytes).unwrap_or(Value::Null);
        (status, answer_headers, doc)
    }

    /// As [`call_with`](Self::call_with), with the token if the server printed one.
    pub(crate) async fn call(
        &self,
        method: &str,
        path: &str,
        body: Option<&Value>,
    ) -> (u16, Value) {
        let bearer = self.token.as_ref().map(|t| format!("Bearer {t}"));
        let headers: Vec<(&str, &str)> = bearer
            .as_deref()
            .map(|b| vec![("authorization", b)])
            .unwrap_or_default();
        self.call_with(method, path, body, &headers).await
    }

    /// The row of `session` once it no longer says `running`, polled every 20 ms; panics if
    /// that takes more than `within`.
    pub(crate) async fn session_ended(&self, session: i64, within: Duration) -> Value {
        let since = Instant::now();
        loop {
            let (_, row) = self
                .call("GET", &format!("/api/sessions/{session}"), None)
                .await;
            if row["stopped"] != "running" {
                return row;
            }
            assert!(since.elapsed() < within, "still running: {row}");
            tokio::time::sleep(Duration::from_millis(20)).await;
        }
    }

    /// The raw bytes of `GET path` (with the token) and the status.
    pub(crate) async fn get_bytes(&self, path: &str) -> (u16, Vec<u8>) {
        let mut request = Request::builder().uri(format!("{}{path}", self.base));
        if let Some(token) = &self.token {
            request = request.header("authorization", format!("Bearer {token}"));
        }
        let response = self
            .client
            .request(request.body(Full::new(Bytes::new())).unwrap())
            .await
            .unwrap();
        let status = response.status().as_u16();
        let bytes = response.into_body().collect().await.unwrap().to_bytes();
        (status, bytes.to_vec())
    }

    /// The server's port.
    pub(crate) fn port(&self) -> &str {
        self.base.rsplit(':').next().unwrap()
    }

    /// `GET` of a printed address (`/login?code=...`) as a browser opens it: the status, the
    /// redirect's `Location` and its `Set-Cookie`, if any.
    pub(crate) async fn open_printed(&self, printed: &str) -> (u16, String, Option<String>) {
        let path = &printed[printed.find("/login").expect("a sign-in address")..];
        let response = self
            .client
            .request(
                Request::builder()
                    .uri(format!("{}{path}", self.base))
                    .body(Full::new(Bytes::new()))
                    .unwrap(),
            )
            .await
            .unwrap();
        let header = |name: &str| {
            response
                .headers()
                .get(name)
                .map(|v| v.to_str().unwrap().to_owned())
        };
        (
            response.status().as_u16(),
            header("location").unwrap_or_default(),
            header("set-cookie"),
        )
    }

    /// The request that opens the live channel, with `headers`.
    pub(crate) fn live_request(
        &self,
        headers: &[(&str, &str)],
    ) -> tokio_tungstenite::tungstenite::handshake::client::Request {
        use tokio_tungstenite::tungstenite::client::IntoClientRequest as _;
        let url = format!("{}/api/live", self.base.replacen("http", "ws", 1));
        let mut request = url.into_client_request().unwrap();
        for (name, value) in headers {
            request.headers_mut().insert(
                axum::http::HeaderName::from_bytes(name.as_bytes()).unwrap(),
                value.parse().unwrap(),
            );
        }
        request
    }

    /// Opens the live channel with the token, as a script does.
    pub(crate) async fn live(&self) -> Live {
        let bearer = format!("Bearer {}", self.token.as_ref().unwrap());
        let request = self.live_request(&[("authorization", &bearer)]);
        let (socket, _) = tokio_tungstenite::connect_async(request)
            .await
            .expect("the live channel opens");
        Live {
            socket,
            answered: None,
        }
    }
}

impl Drop for UiServer {
    fn drop(&mut self) {
        let _ = Command::new("kill")
            .args(["-TERM", &self.child.id().to_string()])
            .status();
        let deadline = Instant::now() + Duration::from_secs(10);
        while Instant::now() < deadline {
            if matches!(self.child.try_wait(), Ok(Some(_))) {
                break;
            }
            std::thread::sleep(Duration::from_millis(50));
        }
        let _ = self.child.kill();
        let _ = self.child.wait();
        let _ = std::fs::remove_dir_all(&self.data);
    }
}

/// One page's live channel. Like a page, it answers the events it reads (a few times a second),
/// which keeps the dead man off while a run is under way.
pub(crate) struct Live {
    socket: tokio_tungstenite::WebSocketStream<
        tokio_tungstenite::MaybeTlsStream<tokio::net::TcpStream>,
    >,
    answered: Option<Instant>,
}

impl Live {
    /// The next event, within `timeout`.
    pub(crate) async fn next(&mut self, timeout: Duration) -> Option<Value> {
        loop {
            let message = tokio::time::timeout(timeout, self.socket.next())
                .await
                .ok()??
                .ok()?;
            if let Message::Text(text) = message {
                if self
                    .answered
                    .is_none_or(|at| at.elapsed() >= Duration::from_millis(250))
                {
                    self.answered = Some(Instant::now());
                    let _ = self
                        .socket
                        .send(Message::Text(r#"{"type":"alive"}"#.into()))
                        .await;
                }
                return serde_json::from_str(&text).ok();
            }
        }
    }

    /// Events until one of type `kind` (which is returned with those before it), within
    /// `timeout` in all.
    pub(crate) async fn until(
        &mut self,
        kind: &str,
        timeout: Duration,
    ) -> (Vec<Value>, Option<Value>) {
        let deadline = Instant::now() + timeout;
        let mut before = Vec::new();
        while let Some(left) = deadline.checked_duration_since(Instant::now()) {
            match self.next(left).await {
                Some(e) if e["type"] == kind => return (before, Some(e)),
                Some(e) => before.push(e),
                None => break,
            }
        }
        (before, None)
    }

    /// Sends `text` as a page would, without reading anything.
    pub(crate) async fn say(&mut self, text: &str) {
        self.socket
            .send(Message::Text(text.into()))
            .await
            .expect("the live channel takes it");
    }

    /// The raw socket, for tests that send frames no page sends.
    pub(crate) fn socket(
        &mut self,
    ) -> &mut tokio_tungstenite::WebSocketStream<
        tokio_tungstenite::MaybeTlsStream<tokio::net::TcpStream>,
    > {
        &mut self.socket
    }

    /// Closes the channel, as a page that is closed.
    pub(crate) async fn close(mut self) {
        let _ = self.socket.send(Message::Close(None)).await;
        let _ = self.socket.close(None).await;
    }
}
