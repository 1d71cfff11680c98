//! Who may use the interface's API.
//!
//! On a loopback address only programs on this computer reach the server, but a web page
//! from elsewhere open in the same browser could still send it requests: every API request
//! must name a loopback host (`Host`, against DNS rebinding) and, when the browser says where
//! it comes from (`Origin`), come from the interface's own pages.
//!
//! On any other address a token, printed when the server starts, is required on every API
//! request, so that no one else on the network can read patient data or move the arm. It is
//! taken from a header, `Authorization: Bearer TOKEN`, or from the cookie
//! `nurse_token_PORT=TOKEN` (what a browser sends on its own with the live channel's WebSocket
//! and a log's download link, where a page cannot set a header), never from the URL: an
//! address's query ends up in proxies' and servers' logs and in the browser's history. The
//! printed address carries the token in its fragment (`#token=`), which browsers do not send;
//! the page moves it into the header and the cookie (`SameSite=Strict`: never sent with a
//! request another site makes) and drops it from the address. The emergency stop needs no
//! token: anyone who can reach the server may stop the arm.

use std::net::SocketAddr;

use axum::extract::{Request, State};
use axum::http::{HeaderMap, StatusCode, header};
use axum::middleware::Next;
use axum::response::Response;

use super::AppState;
use super::error::ApiError;

/// Bytes of randomness in a token (printed as twice as many hex digits).
const TOKEN_BYTES: usize = 16;

/// The access rule of one server.
#[derive(Debug, Clone)]
pub struct Access {
    /// The token every API request must carry, on a non-loopback address.
    pub token: Option<String>,
    /// Whether the server listens on a loopback address.
    pub loopback: bool,
    /// The cookie that may carry the token: `nurse_token_PORT` (cookies are per host, not per
    /// port, so two servers on one computer keep theirs apart).
    pub cookie: String,
}

impl Access {
    /// The rule for a server listening on `addr`: a fresh token unless it is loopback.
    ///
    /// # Errors
    /// The system's random source cannot be read.
    pub fn for_address(addr: SocketAddr) -> std::io::Result<Self> {
        let loopback = addr.ip().is_loopback();
        let token = if loopback {
            None
        } else {
            Some(random_token()?)
        };
        Ok(Self {
            token,
            loopback,
            cookie: format!("nurse_token_{}", addr.port()),
        })
    }

    /// Whether `headers` carry this server's token, in `Authorization` or in the cookie
    /// (always, without one).
    #[must_use]
    pub fn admits(&self, headers: &HeaderMap) -> bool {
        let Some(token) = &self.token else {
            return true;
        };
        let from_header = headers
            .get(header::AUTHORIZATION)
            .and_then(|v| v.to_str().ok())
            .and_then(|v| v.strip_prefix("Bearer "));
        let from_cookie = headers
            .get_all(header::COOKIE)
            .iter()
            .filter_map(|v| v.to_str().ok())
            .flat_map(|v| v.split(';'))
            .filter_map(|pair| pair.trim().split_once('='))
            .filter(|(name, _)| *name == self.cookie)
            .map(|(_, value)| value);
        from_header
            .into_iter()
            .chain(from_cookie)
            .any(|given| constant_time_eq(given.as_bytes(), token.as_bytes()))
    }
}

/// A token from the system's random source, as hex.
fn random_token() -> std::io::Result<String> {
    use std::io::Read as _;
    let mut bytes = [0u8; TOKEN_BYTES];
    std::fs::File::open("/dev/urandom")?.read_exact(&mut bytes)?;
    Ok(bytes.iter().map(|b| format!("{b:02x}")).collect())
}

/// Equality that takes as long for every wrong token of the right length.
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

/// The middleware in front of `/api`: the rule above, or a 401/403 with the reason.
pub async fn guard(State(state): State<AppState>, request: Request, next: Next) -> Response {
    match check(&state.access, &request) {
        Ok(()) => next.run(request).await,
        Err(e) => axum::response::IntoResponse::into_response(e),
    }
}

fn check(access: &Access, request: &Request) -> Result<(), ApiError> {
    let headers = request.headers();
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
    // The guard sits on the router nested under `/api`, which sees the path without it.
    let is_stop = request.uri().path() == "/stop";
    if !is_stop && !access.admits(headers) {
        return Err(ApiError::status(
            StatusCode::UNAUTHORIZED,
            format!(
                "this request needs the token printed when `nurse-ctl ui` started (Authorization: Bearer TOKEN, or the cookie {}=TOKEN; never in the URL)",
                access.cookie
            ),
        ));
    }
    Ok(())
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

    #[test]
    fn the_token_is_needed_off_loopback_only() {
        let open = Access::for_address("127.0.0.1:0".parse().unwrap()).unwrap();
        assert!(open.token.is_none() && open.admits(&HeaderMap::new()));
        let closed = Access::for_address("0.0.0.0:8080".parse().unwrap()).unwrap();
        let token = closed.token.clone().unwrap();
        assert_eq!(token.len(), 2 * TOKEN_BYTES);
        assert_eq!(closed.cookie, "nurse_token_8080");
        assert!(!closed.admits(&HeaderMap::new()));
        let with = |name: header::HeaderName, value: String| {
            let mut headers = HeaderMap::new();
            headers.insert(name, value.parse().unwrap());
            headers
        };
        assert!(closed.admits(&with(header::AUTHORIZATION, format!("Bearer {token}"))));
        assert!(!closed.admits(&with(header::AUTHORIZATION, "Bearer wrong".into())));
        assert!(closed.admits(&with(
            header::COOKIE,
            format!("a=1; nurse_token_8080={token}")
        )));
        // Another server's cookie, or the right value under another name, is no token here.
        assert!(!closed.admits(&with(header::COOKIE, format!("nurse_token_9090={token}"))));
        assert!(!closed.admits(&with(header::COOKIE, format!("token={token}"))));
    }
}
