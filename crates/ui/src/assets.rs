//! The pages, compiled into the binary from `crates/ui/assets/` (plain HTML, CSS and JavaScript,
//! no build step, nothing fetched from elsewhere).

use axum::http::{StatusCode, Uri, header};
use axum::response::{IntoResponse, Response};
use rust_embed::Embed;

/// The files under `crates/ui/assets/` (rust-embed reads the folder relative to this crate's
/// manifest).
#[derive(Embed)]
#[folder = "assets/"]
struct Assets;

/// The content type of a file, by its extension.
fn content_type(path: &str) -> &'static str {
    match path.rsplit_once('.').map(|(_, ext)| ext) {
        Some("html") => "text/html; charset=utf-8",
        Some("css") => "text/css; charset=utf-8",
        Some("js") => "text/javascript; charset=utf-8",
        Some("svg") => "image/svg+xml",
        Some("png") => "image/png",
        _ => "application/octet-stream",
    }
}

/// A page or file (`/` is `index.html`), or a 404.
pub async fn page(uri: Uri) -> Response {
    let path = match uri.path().trim_start_matches('/') {
        "" => "index.html",
        other => other,
    };
    if CLINIC_ONLY.contains(&path) {
        return not_here();
    }
    file(path)
}

/// The files of the clinic's page only.
const CLINIC_ONLY: &[&str] = &["clinic.html", "clinic.js"];

/// The files a clinic server serves (`/` is `clinic.html`): the device's pages are not there.
const CLINIC_FILES: &[&str] = &["clinic.html", "clinic.js", "common.js", "style.css"];

/// A page or file of the clinic's (`/` is `clinic.html`), or a 404.
pub async fn clinic_page(uri: Uri) -> Response {
    let path = match uri.path().trim_start_matches('/') {
        "" => "clinic.html",
        other => other,
    };
    if CLINIC_FILES.contains(&path) {
        file(path)
    } else {
        not_here()
    }
}

fn not_here() -> Response {
    (StatusCode::NOT_FOUND, "no such page").into_response()
}

fn file(path: &str) -> Response {
    match Assets::get(path) {
        Some(file) => (
            [
                (header::CONTENT_TYPE, content_type(path)),
                // Nothing from elsewhere: scripts, styles and connections to this server only.
                (
                    header::CONTENT_SECURITY_POLICY,
                    "default-src 'self'; connect-src 'self'; img-src 'self' data:; frame-ancestors 'none'",
                ),
                (header::CACHE_CONTROL, "no-cache"),
                // The pages' addresses never leave for another site.
                (header::REFERRER_POLICY, "no-referrer"),
            ],
            file.data,
        )
            .into_response(),
        None => not_here(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_page_is_embedded_with_its_type() {
        for (path, kind) in [
            ("index.html", "text/html; charset=utf-8"),
            ("patient.html", "text/html; charset=utf-8"),
            ("app.js", "text/javascript; charset=utf-8"),
            ("patient.js", "text/javascript; charset=utf-8"),
            ("common.js", "text/javascript; charset=utf-8"),
            ("clinic.html", "text/html; charset=utf-8"),
            ("clinic.js", "text/javascript; charset=utf-8"),
            ("style.css", "text/css; charset=utf-8"),
        ] {
            assert!(Assets::get(path).is_some(), "{path} is embedded");
            assert_eq!(content_type(path), kind);
        }
    }
}
