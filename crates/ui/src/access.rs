//! Who may use the interface's API: its owner only, on every address, loopback included.
//!
//! Any account on this computer reaches a loopback port, so being on loopback proves nothing
//! (the data folder, 0700, refuses other accounts; the server must too). Every server draws a
//! random token when it starts and prints it on its owner's terminal; every API request must
//! carry it, else 401:
//! - a script sends it as `Authorization: Bearer TOKEN`;
//! - a browser never holds it. The printed addresses carry a one-time code instead
//!   (`/login?code=CODE`), which the server exchanges once for a session cookie
//!   (`nurse_session_PORT`: `HttpOnly`, so no script on any page reads it; `SameSite=Strict`,
//!   so no request another site makes carries it; for [`SESSION_LIFETIME`]) and answers with a
//!   redirect to the page, so the address that held the code is never a page the browser keeps,
//!   and the code is spent if it stays in the history anyway. A browser without the cookie
//!   (expired, another computer) signs in with the token once: `POST /api/login`.
//!
//! The token and the cookie are never taken from a URL's query, which ends up in proxies' and
//! servers' logs and in the browser's history. Every API request must also name this server's
//! host (`Host`: a loopback name on loopback, against DNS rebinding) and, when the browser says
//! where it comes from (`Origin`), come from the interface's own pages. The emergency stop
//! needs no token: anyone who can reach the server may stop the arm.

use std::collections::{HashMap, HashSet};
use std::net::SocketAddr;
use std::sync::{Mutex, PoisonError};
use std::time::{Duration, Instant};

use axum::extract::{Query, Request, State};
use axum::http::{HeaderMap, HeaderValue, StatusCode, header};
use axum::middleware::Next;
use axum::response::{IntoResponse, Redirect, Response};
use serde::Deserialize;

use super::AppState;
use super::error::ApiError;

/// Bytes of randomness in a token, a code and a session (printed as twice as many hex digits).
const SECRET_BYTES: usize = 16;

/// How long a browser's session lasts once its code or the token was exchanged: a working day.
pub const SESSION_LIFETIME: Duration = Duration::from_secs(12 * 3600);

/// The pages a one-time code may open (`page=` of `/login`): nothing else, so a sign-in
/// address can never send the browser elsewhere.
const LOGIN_PAGES: &[(&str, &str)] = &[("therapist", "/"), ("patient", "/patient.html")];

/// The access rule of one server.
#[derive(Debug)]
pub struct Access {
    /// The token every API request must carry (or the session it was exchanged for).
    pub token: String,
    /// Whether the server listens on a loopback address.
    pub loopback: bool,
    /// The session cookie's name: `nurse_session_PORT` (cookies are per host, not per port, so
    /// two servers on one computer keep theirs apart).
    pub cookie: String,
    /// The one-time codes of the printed addresses, each spent by its first use.
    codes: Mutex<HashSet<String>>,
    /// The browsers' sessions and when each ends.
    sessions: Mutex<HashMap<String, Instant>>,
}

fn lock<T>(m: &Mutex<T>) -> std::sync::MutexGuard<'_, T> {
    m.lock().unwrap_or_else(PoisonError::into_inner)
}

impl Access {
    /// The rule for a server listening on `addr`: a fresh token.
    ///
    /// # Errors
    /// The system's random source cannot be read.
    pub fn for_address(addr: SocketAddr) -> std::io::Result<Self> {
        Ok(Self {
            token: random_secret()?,
            loopback: addr.ip().is_loopback(),
            cookie: format!("nurse_session_{}", addr.port()),
            codes: Mutex::new(HashSet::new()),
            sessions: Mutex::new(HashMap::new()),
        })
    }

    /// A new one-time code for a printed address.
    ///
    /// # Errors
    /// The system's random source cannot be read.
    pub fn new_code(&self) -> std::io::Result<String> {
        let code = random_secret()?;
        lock(&self.codes).insert(code.clone());
        Ok(code)
    }

    /// Spends `code`: whether it was one of this server's, unused.
    fn spend(&self, code: &str) -> bool {
        let mut codes = lock(&self.codes);
        let found = codes
            .iter()
            .find(|c| constant_time_eq(c.as_bytes(), code.as_bytes()))
            .cloned();
        found.is_some_and(|c| codes.remove(&c))
    }

    /// A new session and its `Set-Cookie` value.
    fn open_session(&self) -> std::io::Result<HeaderValue> {
        let secret = random_secret()?;
        let now = Instant::now();
        let mut sessions = lock(&self.sessions);
        sessions.retain(|_, ends| *ends > now);
        sessions.insert(secret.clone(), now + SESSION_LIFETIME);
        let cookie = format!(
            "{}={secret}; HttpOnly; SameSite=Strict; Path=/; Max-Age={}",
            self.cookie,
            SESSION_LIFETIME.as_secs()
        );
        HeaderValue::from_str(&cookie).map_err(std::io::Error::other)
    }

    /// Whether `headers` carry this server's token in `Authorization`, or a live session in
    /// its cookie.
    #[must_use]
    pub fn admits(&self, headers: &HeaderMap) -> bool {
        let bearer = headers
            .get(header::AUTHORIZATION)
            .and_then(|v| v.to_str().ok())
            .and_then(|v| v.strip_prefix("Bearer "));
        if bearer.is_some_and(|given| constant_time_eq(given.as_bytes(), self.token.as_bytes())) {
            return true;
        }
        let now = Instant::now();
        let sessions = lock(&self.sessions);
        headers
            .get_all(header::COOKIE)
            .iter()
            .filter_map(|v| v.to_str().ok())
            .flat_map(|v| v.split(';'))
            .filter_map(|pair| pair.trim().split_once('='))
            .filter(|(name, _)| *name == self.cookie)
            .any(|(_, value)| sessions.get(value).is_some_and(|ends| *ends > now))
    }
}

/// A secret from the system's random source, as hex.
fn random_secret() -> std::io::Result<String> {
    let mut bytes = [0u8; SECRET_BYTES];
    getrandom::fill(&mut bytes).map_err(|e| std::io::Error::other(e.to_string()))?;
    Ok(bytes.iter().map(|b| format!("{b:02x}")).collect())
}

/// Equality that takes as long for every wrong secret of the right length.
fn constant_time_eq(a: &[u8], b: &[u8]) -> bool {
    a.len() == b.len() && a.iter().zip(b).fold(0u8, |acc, (x, y)| acc | (x ^ y)) == 0
}

/// Whether a `Host` header names this computer (`localhost`, `127.x.x.x`, `[::1]`).
fn loopback_host(host: &str) -> bool {
    let name = match host.rsplit_once(':') {
        Some((name, port)) if port.bytes().all(|b| b.is_ascii_digit()) => name,
        _ => host,
    };
    name.eq_ignore_ascii_case("localhost")
        || name
            .trim_start_matches('[')
            .trim_end_matches(']')
            .parse::<std::net::IpAddr>()
            .is_ok_and(|ip| ip.is_loopback())
}

/// The middleware in front of `/api`: the rule above, or a 401/403 with the reason. A request
/// that passes with credentials marks its connection as its owner's
/// ([`super::connections::Owner`]), which the cap on unproven connections never closes. Every
/// answer leaves with `Cache-Control: no-store` (patient data never in the browser's cache,
/// where a `patient delete` cannot reach) and every error as JSON (`{"error", "limit"}`), also
/// the router's and the extractors' own (405, a malformed path, a refused WebSocket upgrade).
pub async fn guard(State(state): State<AppState>, mut request: Request, next: Next) -> Response {
    let answer = match check(&state.access, &request) {
        Ok(admitted) => {
            let owner = request
                .extensions_mut()
                .remove::<super::connections::Owner>();
            if admitted && let Some(owner) = owner {
                owner.proven();
            }
            json_errors(next.run(request).await).await
        }
        Err(e) => e.into_response(),
    };
    no_store(answer)
}

/// `Cache-Control: no-store` on `answer`.
fn no_store(mut answer: Response) -> Response {
    answer
        .headers_mut()
        .insert(header::CACHE_CONTROL, HeaderValue::from_static("no-store"));
    answer
}

/// The longest error text of the router or an extractor turned into JSON.
const ERROR_TEXT_MAX_BYTES: usize = 4096;

/// An error answer that is not JSON (axum's own: plain text, or an empty 405) as the API's
/// `{"error", "limit"}`, with its status.
async fn json_errors(answer: Response) -> Response {
    let status = answer.status();
    let is_json = answer
        .headers()
        .get(header::CONTENT_TYPE)
        .is_some_and(|t| t.as_bytes().starts_with(b"application/json"));
    if !(status.is_client_error() || status.is_server_error()) || is_json {
        return answer;
    }
    let text = axum::body::to_bytes(answer.into_body(), ERROR_TEXT_MAX_BYTES)
        .await
        .map(|b| String::from_utf8_lossy(&b).trim().to_owned())
        .unwrap_or_default();
    let line = match (status, text.is_empty()) {
        (StatusCode::METHOD_NOT_ALLOWED, _) => {
            "this endpoint does not take that method: docs/ui.md lists them".to_owned()
        }
        (_, true) => status
            .canonical_reason()
            .unwrap_or("refused")
            .to_lowercase(),
        (_, false) => nurse_app::failure::one_line(&text),
    };
    ApiError::status(status, line).into_response()
}

/// The `Host` and `Origin` rules: whether `headers` come from this server's own pages.
fn same_site(access: &Access, headers: &HeaderMap) -> Result<(), ApiError> {
    let host = headers
        .get(header::HOST)
        .and_then(|h| h.to_str().ok())
        .unwrap_or("");
    if access.loopback && !loopback_host(host) {
        return Err(ApiError::status(
            StatusCode::FORBIDDEN,
            format!("host '{host}' refused: this interface answers only at a loopback address"),
        ));
    }
    if let Some(origin) = headers.get(header::ORIGIN).and_then(|o| o.to_str().ok())
        && origin != format!("http://{host}")
    {
        return Err(ApiError::status(
            StatusCode::FORBIDDEN,
            format!("a page from {origin} may not use this interface"),
        ));
    }
    Ok(())
}

/// The rule for one request: whether it carries credentials (the stop and the sign-in need
/// none), or why it is refused.
fn check(access: &Access, request: &Request) -> Result<bool, ApiError> {
    let headers = request.headers();
    same_site(access, headers)?;
    let admitted = access.admits(headers);
    // The guard sits on the router nested under `/api`, which sees the path without it.
    let open = matches!(request.uri().path(), "/stop" | "/login");
    if !open && !admitted {
        return Err(ApiError::status(
            StatusCode::UNAUTHORIZED,
            "this request needs the interface's token: open an address `nurse-ctl ui` printed, or send Authorization: Bearer TOKEN (never in the URL)",
        ));
    }
    Ok(admitted)
}

/// The query of `GET /login`.
#[derive(Debug, Deserialize)]
pub struct LoginQuery {
    code: Option<String>,
    page: Option<String>,
}

/// `GET /login?code=CODE[&page=patient]`: spends a printed one-time code for a session cookie
/// and redirects to the page (a spent or unknown code redirects without one: the page then
/// asks for the token). Nothing in the redirect's answer is kept by the browser as a page.
pub async fn login(
    State(state): State<AppState>,
    headers: HeaderMap,
    Query(query): Query<LoginQuery>,
) -> Response {
    if let Err(e) = same_site(&state.access, &headers) {
        return e.into_response();
    }
    let to = LOGIN_PAGES
        .iter()
        .find(|(name, _)| Some(*name) == query.page.as_deref())
        .map_or("/", |(_, path)| path);
    let mut answer = Redirect::to(to).into_response();
    let fresh = query.code.as_deref().is_some_and(|c| state.access.spend(c));
    if fresh {
        match state.access.open_session() {
            Ok(cookie) => {
                answer.headers_mut().insert(header::SET_COOKIE, cookie);
            }
            Err(e) => {
                return ApiError::status(
                    StatusCode::INTERNAL_SERVER_ERROR,
                    format!("cannot open a session: {e}"),
                )
                .into_response();
            }
        }
    }
    let h = answer.headers_mut();
    h.insert(header::CACHE_CONTROL, HeaderValue::from_static("no-store"));
    h.insert(
        header::REFERRER_POLICY,
        HeaderValue::from_static("no-referrer"),
    );
    answer
}

/// The body of `POST /api/login`.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct SignIn {
    token: String,
}

/// `POST /api/login` `{"token": TOKEN}`: a session cookie for a browser that has none (204),
/// or 401.
pub async fn sign_in(State(state): State<AppState>, bytes: axum::body::Bytes) -> Response {
    let given: SignIn = match super::api::body(&bytes) {
        Ok(b) => b,
        Err(e) => return e.into_response(),
    };
    if !constant_time_eq(given.token.as_bytes(), state.access.token.as_bytes()) {
        return ApiError::status(
            StatusCode::UNAUTHORIZED,
            "that is not this interface's token: it is the `token:` line `nurse-ctl ui` printed",
        )
        .into_response();
    }
    match state.access.open_session() {
        Ok(cookie) => (StatusCode::NO_CONTENT, [(header::SET_COOKIE, cookie)]).into_response(),
        Err(e) => ApiError::status(
            StatusCode::INTERNAL_SERVER_ERROR,
            format!("cannot open a session: {e}"),
        )
        .into_response(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn loopback_hosts_are_told_apart_from_others() {
        for host in [
            "localhost:8080",
            "127.0.0.1:80",
            "[::1]:9",
            "127.3.2.1",
            "LOCALHOST",
        ] {
            assert!(loopback_host(host), "{host}");
        }
        for host in [
            "evil.example:8080",
            "192.168.1.4:8080",
            "",
            "localhost.evil:1",
        ] {
            assert!(!loopback_host(host), "{host}");
        }
    }

    fn with(name: header::HeaderName, value: String) -> HeaderMap {
        let mut headers = HeaderMap::new();
        headers.insert(name, value.parse().unwrap());
        headers
    }

    #[test]
    fn the_token_is_needed_on_loopback_too() {
        for addr in ["127.0.0.1:8080", "0.0.0.0:8080"] {
            let access = Access::for_address(addr.parse().unwrap()).unwrap();
            assert_eq!(access.token.len(), 2 * SECRET_BYTES);
            assert_eq!(access.cookie, "nurse_session_8080");
            assert!(!access.admits(&HeaderMap::new()), "{addr}");
            let token = access.token.clone();
            assert!(access.admits(&with(header::AUTHORIZATION, format!("Bearer {token}"))));
            assert!(!access.admits(&with(header::AUTHORIZATION, "Bearer wrong".into())));
            // The token itself is no session: a cookie holds only what a code was spent for.
            assert!(!access.admits(&with(header::COOKIE, format!("nurse_session_8080={token}"))));
        }
    }

    #[test]
    fn a_code_is_spent_once_for_a_session_that_ends() {
        let access = Access::for_address("127.0.0.1:8080".parse().unwrap()).unwrap();
        let code = access.new_code().unwrap();
        assert!(!access.spend("0123"));
        assert!(access.spend(&code));
        assert!(!access.spend(&code), "a second use of the same code");
        let cookie = access.open_session().unwrap();
        let cookie = cookie.to_str().unwrap();
        for attribute in ["HttpOnly", "SameSite=Strict", "Path=/", "Max-Age=43200"] {
            assert!(cookie.contains(attribute), "{attribute} in {cookie}");
        }
        let pair = cookie.split(';').next().unwrap().to_owned();
        assert!(access.admits(&with(header::COOKIE, format!("a=1; {pair}"))));
        // Another server's cookie name with the same value is no session here.
        let other = pair.replace("nurse_session_8080", "nurse_session_9090");
        assert!(!access.admits(&with(header::COOKIE, other)));
        // Past its lifetime, it is refused.
        let secret = pair.split_once('=').unwrap().1.to_owned();
        lock(&access.sessions).insert(secret, Instant::now());
        assert!(!access.admits(&with(header::COOKIE, pair)));
    }
}
