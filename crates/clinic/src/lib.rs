//! The clinic database: one PostgreSQL store that many devices feed and the clinic's
//! therapists read (`docs/clinic.md` is the reference: schema, roles, who owns what, deployment).
//!
//! - [`schema`]: the migrations kept in `src/migrations/` (refinery), applied by
//!   [`schema::init`] under an advisory lock; a schema newer than this build is refused untouched.
//! - [`devices`]: registering a device (a login role of its own, member of `nurse_device`) and
//!   revoking it.
//! - [`push`]: the clinic's half of a device's sync: patients and sessions (figures, repetitions,
//!   log) written as the device, idempotent by their UUIDs.
//! - [`pull`]: the prescriptions the clinic set for the device's patients (the exercises', and
//!   VARONE's levels, migration V5).
//! - [`sync`]: the device's half: the store's outbox pushed, acknowledged record by record,
//!   and the prescriptions pulled into the store.
//! - [`view`]: the therapist's view across devices (`nurse-ctl ui --clinic`): the dashboard,
//!   progress (the arm's, the hand's and VARONE's), the latest session and its log,
//!   prescriptions.
//!
//! - [`security`]: the check, before a sync and before the view serves, that the database
//!   still holds the row-level security and privileges its migrations made.
//!
//! Row-level security lives in the database (migration V2), not here: whatever client a device's
//! credential is used with, it reads only that device's rows, and it writes only through the
//! schema's functions (migration V4), which write only that device's rows.
//!
//! The client is the synchronous `postgres` crate (it runs its small runtime internally), with
//! TLS through rustls ([`tls`]: the system's trust store and the clinic's own authority). A
//! connection is described by a
//! libpq-style URL or key-value string; [`connect`] refuses a malformed one and a failed login
//! with one line that never repeats the password.

pub mod devices;
pub mod pull;
pub mod push;
pub mod schema;
pub mod security;
pub mod sync;
pub mod tls;
pub mod view;

use std::path::Path;
use std::str::FromStr as _;
use std::time::Duration;

use postgres::{Client, Config};

/// How long a connection attempt may take when the URL does not say (`connect_timeout`).
pub const CONNECT_TIMEOUT: Duration = Duration::from_secs(10);

/// The schema every clinic object lives in.
pub const SCHEMA: &str = "clinic";

/// What can go wrong with the clinic database.
#[derive(Debug, thiserror::Error)]
pub enum ClinicError {
    /// The URL does not parse; the message never repeats it (it may hold a password).
    #[error(
        "{what}: not a PostgreSQL connection URL ({reason}); expected \
         postgresql://USER:PASSWORD@HOST:PORT/DATABASE"
    )]
    BadUrl {
        /// The option or setting the URL came from.
        what: String,
        /// The parser's reason.
        reason: String,
    },
    /// The server could not be reached, or refused the login.
    #[error("cannot connect to the clinic database: {0}")]
    Connect(String),
    /// Input or a state of the database that the command refuses, with nothing written.
    #[error("{0}")]
    Refused(String),
    /// One record the clinic's rules refuse (a check, a bound, a key), named with the rule:
    /// nothing of it written, and a sync goes on with the other records.
    #[error("{0}")]
    Rejected(String),
    /// The clinic database's row-level security or privileges are not what its migrations
    /// made (row-level security switched off, a policy changed, a write privilege granted to
    /// the devices): nothing is read or written until the administrator restores them.
    #[error("{0}")]
    Unsafe(String),
    /// The database did not answer in time: a lock held by another session, or a statement
    /// over its time limit. Nothing of the statement was done; trying again later may work.
    #[error("clinic database: {context}: {message}")]
    Busy {
        /// What the command was doing.
        context: &'static str,
        /// The server's reason.
        message: String,
    },
    /// The database failed while the command ran (what was done so far is rolled back).
    #[error("clinic database: {context}: {message}")]
    Database {
        /// What the command was doing.
        context: &'static str,
        /// The server's or the client's reason.
        message: String,
    },
}

impl ClinicError {
    /// Whether this is input refused with nothing written (exit status 2), not a fault.
    #[must_use]
    pub fn is_refusal(&self) -> bool {
        !matches!(self, Self::Database { .. } | Self::Busy { .. })
    }

    /// A database error while doing `context`; a lack of privilege is a refusal that says which
    /// role to use.
    pub(crate) fn database(context: &'static str, err: &postgres::Error) -> Self {
        use postgres::error::SqlState;
        let message = describe(err);
        match err.code() {
            Some(&SqlState::INSUFFICIENT_PRIVILEGE) => Self::Refused(format!(
                "{context}: {message}; run it as the clinic's administrator (see docs/clinic.md)"
            )),
            Some(
                &SqlState::LOCK_NOT_AVAILABLE
                | &SqlState::QUERY_CANCELED
                | &SqlState::IDLE_IN_TRANSACTION_SESSION_TIMEOUT,
            ) => Self::Busy {
                context,
                message: format!(
                    "{message} (another session holds what this needs, or the server is \
                     overloaded: try again later)"
                ),
            },
            _ => Self::Database { context, message },
        }
    }

    /// An error while writing record `what` (e.g. "session 0f3c..."): another device's record
    /// is [`Self::Refused`]; a value or a key the clinic's rules refuse is [`Self::Rejected`],
    /// naming the record and the rule; anything else as [`Self::database`].
    pub(crate) fn record(context: &'static str, what: &str, err: &postgres::Error) -> Self {
        use postgres::error::SqlState;
        let Some(db) = err.as_db_error() else {
            return Self::database(context, err);
        };
        let code = db.code().code();
        if db.code() == &SqlState::INSUFFICIENT_PRIVILEGE
            && db.message().contains("another device's record")
        {
            return Self::Refused(format!("{}: refused, nothing written", db.message()));
        }
        // Class 23, integrity constraints (a check, a key); class 22, data exceptions (a
        // timestamp or a JSON document that does not parse, a number out of range).
        if code.starts_with("23") || code.starts_with("22") {
            let rule = db
                .constraint()
                .map_or_else(String::new, |c| format!("rule {c}: "));
            return Self::Rejected(format!(
                "{what} refused by the clinic: {rule}{}",
                db.message()
            ));
        }
        Self::database(context, err)
    }
}

/// The one-line reason of a client error: the server's message for a database error, the
/// client's kind and cause otherwise.
#[must_use]
pub fn describe(err: &postgres::Error) -> String {
    if let Some(db) = err.as_db_error() {
        return db.message().to_owned();
    }
    match std::error::Error::source(err) {
        Some(cause) => format!("{err}: {cause}"),
        None => err.to_string(),
    }
}

/// Parses a connection URL (or libpq key-value string) given as `what` (e.g. `--db`).
///
/// # Errors
/// [`ClinicError::BadUrl`], naming `what` but not the URL.
pub fn parse_url(what: &str, url: &str) -> Result<Config, ClinicError> {
    let mut config = Config::from_str(url).map_err(|e| ClinicError::BadUrl {
        what: what.to_owned(),
        reason: std::error::Error::source(&e).map_or_else(|| e.to_string(), ToString::to_string),
    })?;
    if config.get_hosts().is_empty() {
        return Err(ClinicError::BadUrl {
            what: what.to_owned(),
            reason: "no host".to_owned(),
        });
    }
    if config.get_connect_timeout().is_none() {
        config.connect_timeout(CONNECT_TIMEOUT);
    }
    // Over the network TLS is required unless the URL says otherwise: with PostgreSQL's own
    // default (`prefer`) an attacker on the path could answer that the server has no TLS and
    // read or relay the session in plain text.
    let says_sslmode = url.to_ascii_lowercase().contains("sslmode");
    let over_tcp = config
        .get_hosts()
        .iter()
        .any(|h| matches!(h, postgres::config::Host::Tcp(_)));
    if over_tcp && !says_sslmode {
        config.ssl_mode(postgres::config::SslMode::Require);
    }
    Ok(config)
}

/// Connects to the database at `url` (given as `what`).
///
/// Over TCP the connection must be encrypted (`sslmode=require` unless the URL names another
/// mode); the server's certificate and name are always verified against the system's trust
/// store and `ca_file` (the `[clinic]` section's; stricter than libpq's `require`), and a
/// certificate that fails is a refused connection, never a fallback to plain text. A unix
/// socket has no TLS.
///
/// # Errors
/// [`ClinicError::BadUrl`] or [`ClinicError::Connect`] with the server's or the TLS layer's
/// reason (a wrong password, an unknown database, no server there, an untrusted
/// certificate).
pub fn connect(what: &str, url: &str, ca_file: Option<&Path>) -> Result<Client, ClinicError> {
    let config = parse_url(what, url)?;
    config
        .connect(tls::connector(ca_file)?)
        .map_err(|e| ClinicError::Connect(tls::name_verify_failure(describe(&e))))
}

/// `name` quoted as an SQL identifier.
#[must_use]
pub(crate) fn quote_ident(name: &str) -> String {
    format!("\"{}\"", name.replace('"', "\"\""))
}

/// `value` quoted as an SQL string literal (for the statements that take no parameters, such
/// as `CREATE ROLE`).
#[must_use]
pub(crate) fn quote_literal(value: &str) -> String {
    format!("'{}'", value.replace('\'', "''"))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_malformed_url_is_refused_without_repeating_it() {
        let err = parse_url("--db", "postgresql://nurse:s3cret@host:notaport/clinic").unwrap_err();
        let text = err.to_string();
        assert!(err.is_refusal());
        assert!(
            text.starts_with("--db: not a PostgreSQL connection URL"),
            "{text}"
        );
        assert!(!text.contains("s3cret"), "{text}");
        assert!(parse_url("--db", "postgresql:///clinic").is_err());
        let ok = parse_url("--db", "postgresql://nurse@db.example/clinic").unwrap();
        assert_eq!(ok.get_connect_timeout(), Some(&CONNECT_TIMEOUT));
    }

    #[test]
    fn identifiers_and_literals_are_quoted() {
        assert_eq!(quote_ident("nurse_device_a-1"), "\"nurse_device_a-1\"");
        assert_eq!(quote_ident("a\"b"), "\"a\"\"b\"");
        assert_eq!(quote_literal("it's"), "'it''s'");
    }
}
