//! TLS to the clinic database: rustls with the `ring` provider (no OpenSSL to build against or
//! to cross-compile), trusting the system's store (`rustls-native-certs`: Debian's
//! `/etc/ssl/certs`, or `SSL_CERT_FILE` / `SSL_CERT_DIR` where set) and, where the `[clinic]`
//! section names one, the clinic's own authority (`ca_file`, PEM).
//!
//! The server's certificate and name are always verified (rustls has no way to skip either
//! without code that says so, and there is none here); a certificate that fails is a refused
//! connection, never a fallback to plain text.

use std::path::Path;
use std::sync::Arc;

use rustls::pki_types::CertificateDer;
use rustls::pki_types::pem::PemObject as _;
use rustls::{ClientConfig, RootCertStore};
use tokio_postgres_rustls::MakeRustlsConnect;

use super::ClinicError;

/// The words a refused certificate is reported with, whatever the TLS library says (the
/// deployment notes and the tests look for them).
pub const VERIFY_FAILED: &str = "certificate verify failed";

/// The connector for `postgres::Config::connect`: the system's trust store plus `ca_file`.
///
/// # Errors
/// [`ClinicError::Refused`] when `ca_file` cannot be read or holds no PEM certificate, or when
/// no certificate is trusted at all (no system store and no `ca_file`): one line naming the
/// file or the store and what to do.
pub fn connector(ca_file: Option<&Path>) -> Result<MakeRustlsConnect, ClinicError> {
    let mut roots = RootCertStore::empty();
    // Unreadable entries of the system's store are skipped, as OpenSSL skips them.
    let system = rustls_native_certs::load_native_certs();
    roots.add_parsable_certificates(system.certs);
    if let Some(path) = ca_file {
        let certs = clinic_authority(path)?;
        let (added, _) = roots.add_parsable_certificates(certs);
        if added == 0 {
            return Err(ClinicError::Refused(format!(
                "[clinic] ca_file = {}: no certificate rustls can use in it; give the clinic \
                 authority's certificate in PEM",
                path.display()
            )));
        }
    }
    if roots.is_empty() {
        return Err(ClinicError::Refused(
            "no trusted certificate: the system's store is empty (install Debian's \
             ca-certificates) and [clinic] ca_file names none"
                .to_owned(),
        ));
    }
    // rustls deprecates ring's provider for its lack of post-quantum key exchange; aws-lc-rs,
    // which has it, needs cmake and NASM to build and to cross-build. The clinic link keeps
    // ring's classical X25519 and P-256 until ring gains it.
    #[expect(deprecated, reason = "ring: no cmake or NASM for the ARM cross-build")]
    let provider = Arc::new(rustls::crypto::ring::default_provider());
    let config = ClientConfig::builder_with_provider(provider)
        .with_safe_default_protocol_versions()
        .map_err(|e| ClinicError::Connect(format!("cannot set up TLS: {e}")))?
        .with_root_certificates(roots)
        .with_no_client_auth();
    Ok(MakeRustlsConnect::new(config))
}

/// The certificates of the PEM file `path` (the clinic's own authority).
fn clinic_authority(path: &Path) -> Result<Vec<CertificateDer<'static>>, ClinicError> {
    let refused = |reason: String| {
        ClinicError::Refused(format!(
            "[clinic] ca_file = {}: {reason}; give the clinic authority's certificate in PEM",
            path.display()
        ))
    };
    let certs: Vec<_> = CertificateDer::pem_file_iter(path)
        .map_err(|e| refused(e.to_string()))?
        .collect::<Result<_, _>>()
        .map_err(|e| refused(e.to_string()))?;
    if certs.is_empty() {
        return Err(refused("no certificate in it".to_owned()));
    }
    Ok(certs)
}

/// `reason` (a connection error's text) with [`VERIFY_FAILED`] in front when it is rustls
/// refusing the server's certificate or name.
#[must_use]
pub fn name_verify_failure(reason: String) -> String {
    if reason.contains("invalid peer certificate") {
        format!("{VERIFY_FAILED}: {reason}")
    } else {
        reason
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_ca_file_without_a_certificate_is_refused_naming_it() {
        let dir = std::env::temp_dir().join(format!("nurse-tls-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("not-a-ca.pem");
        std::fs::write(&path, "hello\n").unwrap();
        let text = connector(Some(&path)).err().unwrap().to_string();
        assert!(text.contains("not-a-ca.pem"), "{text}");
        assert!(text.contains("no certificate"), "{text}");
        let missing = dir.join("missing.pem");
        let text = connector(Some(&missing)).err().unwrap().to_string();
        assert!(text.contains("missing.pem"), "{text}");
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn a_refused_certificate_is_named_as_such() {
        let text = name_verify_failure(
            "error performing TLS handshake: invalid peer certificate: UnknownIssuer".into(),
        );
        assert!(text.starts_with(VERIFY_FAILED), "{text}");
        let other = name_verify_failure("connection refused".into());
        assert_eq!(other, "connection refused");
    }
}
