//! Devices of the clinic: each logs in as a database role of its own, member of the group role
//! `nurse_device` whose policies let it see only its own rows. The role's name is
//! [`ROLE_PREFIX`] and random hex digits, never the device's name: every role of a cluster can
//! list every role's name (`pg_roles`), and a device's name may say whose home it is in. The
//! name is kept in `clinic.devices`, whose `name` column devices cannot read (migration V4);
//! `add-device` and `revoke-device` take it.
//!
//! The password is made here from the operating system's random source and shown once; the
//! server is sent only its SCRAM-SHA-256 verifier, so it never appears in the server's
//! statement log.

use postgres::Client;
use serde::Serialize;
use uuid::Uuid;

use super::{ClinicError, quote_ident, quote_literal, schema};

/// The longest device name (the schema's `devices.name` check).
pub const MAX_NAME_LEN: usize = 32;

/// Every device's role is named this followed by 16 random hex digits (8 random bytes).
pub const ROLE_PREFIX: &str = "nurse_device_";

/// Random bytes in a device's role name (hex-encoded: 16 digits, as migration V4 gives the
/// roles it renames).
const ROLE_RANDOM_BYTES: usize = 8;

/// The defaults every device's role logs in with (migration V4 sets the same on the roles it
/// renames): a device's session cannot wait on a lock, run a statement or sit in an open
/// transaction for longer. A misbehaving client may lower or raise them for itself; it still
/// holds no lock another device or the view waits on, since a device writes through the
/// schema's functions only. nurse-ctl's own sync sets the idle one off for its session (a
/// slow log upload counts as idle: [`super::sync::sync`]).
pub const ROLE_SETTINGS: [(&str, &str); 3] = [
    ("lock_timeout", "5s"),
    ("statement_timeout", "60s"),
    ("idle_in_transaction_session_timeout", "60s"),
];

/// The group role of every device (made by migration V2).
pub const DEVICE_GROUP: &str = "nurse_device";

/// The group role a clinic grants to its therapists' logins (made by migration V2).
pub const THERAPIST_GROUP: &str = "nurse_therapist";

/// How many connections one device's role may hold at once: a sync needs one; the limit bounds
/// what a leaked credential can take from the server.
pub const CONNECTION_LIMIT: i32 = 4;

/// Random bytes in a device's password (hex-encoded, so twice as many characters).
const PASSWORD_BYTES: usize = 24;

/// A device just registered: what its configuration needs to reach the clinic.
#[derive(Debug, Clone, Serialize)]
pub struct DeviceCredential {
    /// The device's name.
    pub device: String,
    /// The device's record id.
    pub device_id: Uuid,
    /// The database role it logs in as.
    pub role: String,
    /// Its password: shown this once, stored nowhere at the clinic but as a SCRAM verifier.
    pub password: String,
}

/// A device just revoked.
#[derive(Debug, Clone, Serialize)]
pub struct Revocation {
    /// The device's name.
    pub device: String,
    /// The database role that can no longer log in.
    pub role: String,
    /// When it was first revoked (UTC, RFC 3339).
    pub revoked_at: String,
    /// Connections of the role that were open and have been ended.
    pub connections_ended: i64,
}

/// A new role name for a device: [`ROLE_PREFIX`] and random hex digits.
fn new_role_name() -> Result<String, ClinicError> {
    Ok(format!(
        "{ROLE_PREFIX}{}",
        random_hex::<ROLE_RANDOM_BYTES>("role name")?
    ))
}

/// Refuses a device name unless it is 1 to [`MAX_NAME_LEN`] lower-case letters, digits, `-` or
/// `_` (the same rule as the `devices.name` check of the schema).
///
/// # Errors
/// [`ClinicError::Refused`] naming the value and the rule.
pub fn check_name(name: &str) -> Result<(), ClinicError> {
    let ok = !name.is_empty()
        && name.len() <= MAX_NAME_LEN
        && name
            .bytes()
            .all(|c| c.is_ascii_lowercase() || c.is_ascii_digit() || c == b'-' || c == b'_');
    if ok {
        Ok(())
    } else {
        Err(ClinicError::Refused(format!(
            "device name '{name}' must be 1 to {MAX_NAME_LEN} lower-case letters, digits, '-' or '_'"
        )))
    }
}

/// Registers device `name`: its role (a random name, LOGIN, a new random password, member of
/// [`DEVICE_GROUP`], [`ROLE_SETTINGS`]) and its row, in one transaction. The connected role needs `CREATEROLE`
/// and is made a member of the device's role, which lets it end the role's connections when
/// the device is revoked.
///
/// # Errors
/// [`ClinicError::Refused`] for a bad name, a name or role already taken, a schema not at
/// this build's version, or a role that may not create roles.
pub fn add(client: &mut Client, name: &str) -> Result<DeviceCredential, ClinicError> {
    check_name(name)?;
    schema::require_current(client)?;
    let password = new_password()?;
    let verifier = postgres_protocol::password::scram_sha_256(password.as_bytes());
    let fail = |e: postgres::Error| ClinicError::database("registering the device", &e);
    let mut tx = client.transaction().map_err(fail)?;
    wait_at_most(&mut tx).map_err(fail)?;
    let taken = tx
        .query_opt(
            "SELECT revoked_at IS NOT NULL FROM clinic.devices WHERE name = $1",
            &[&name],
        )
        .map_err(fail)?;
    if let Some(row) = taken {
        let revoked: bool = row.get(0);
        let state = if revoked {
            "registered and revoked"
        } else {
            "registered"
        };
        return Err(ClinicError::Refused(format!(
            "device '{name}' is already {state}: choose another name"
        )));
    }
    let role = loop {
        let candidate = new_role_name()?;
        let taken: bool = tx
            .query_one(
                "SELECT EXISTS (SELECT 1 FROM pg_roles WHERE rolname = $1)",
                &[&candidate],
            )
            .map_err(fail)?
            .get(0);
        if !taken {
            break candidate;
        }
    };
    let quoted = quote_ident(&role);
    let settings: String = ROLE_SETTINGS
        .iter()
        .map(|(key, value)| {
            format!(
                "ALTER ROLE {quoted} SET {key} = {};\n",
                quote_literal(value)
            )
        })
        .collect();
    tx.batch_execute(&format!(
        "CREATE ROLE {quoted} LOGIN CONNECTION LIMIT {CONNECTION_LIMIT} PASSWORD {} \
         IN ROLE {DEVICE_GROUP};
         GRANT {quoted} TO CURRENT_USER;
         {settings}",
        quote_literal(&verifier)
    ))
    .map_err(fail)?;
    let device_id: Uuid = tx
        .query_one(
            "INSERT INTO clinic.devices (name, role_name) VALUES ($1, $2) RETURNING id",
            &[&name, &role],
        )
        .map_err(fail)?
        .get(0);
    tx.commit().map_err(fail)?;
    Ok(DeviceCredential {
        device: name.to_owned(),
        device_id,
        role,
        password,
    })
}

/// Revokes device `name`: its role can no longer log in (no password, NOLOGIN, out of
/// [`DEVICE_GROUP`]), the device is marked revoked (every policy then hides every row from
/// it), and its open connections are ended. Its rows stay. Revoking twice keeps the first
/// time.
///
/// # Errors
/// [`ClinicError::Refused`] for a device that is not registered, or a role that may not
/// alter roles.
pub fn revoke(client: &mut Client, name: &str) -> Result<Revocation, ClinicError> {
    check_name(name)?;
    schema::require_current(client)?;
    let fail = |e: postgres::Error| ClinicError::database("revoking the device", &e);
    let mut tx = client.transaction().map_err(fail)?;
    wait_at_most(&mut tx).map_err(fail)?;
    let row = tx
        .query_opt(
            "UPDATE clinic.devices SET revoked_at = coalesce(revoked_at, now())
             WHERE name = $1
             RETURNING role_name::text,
                       to_char(revoked_at AT TIME ZONE 'UTC', 'YYYY-MM-DD\"T\"HH24:MI:SS\"Z\"')",
            &[&name],
        )
        .map_err(fail)?
        .ok_or_else(|| ClinicError::Refused(format!("no device '{name}' is registered")))?;
    let (role, revoked_at): (String, String) = (row.get(0), row.get(1));
    let quoted = quote_ident(&role);
    tx.batch_execute(&format!(
        "ALTER ROLE {quoted} NOLOGIN PASSWORD NULL;
         REVOKE {DEVICE_GROUP} FROM {quoted};"
    ))
    .map_err(fail)?;
    tx.commit().map_err(fail)?;
    // After the commit, so that an ended connection cannot log in again in between.
    let connections_ended: i64 = client
        .query_one(
            "SELECT count(*) FILTER (WHERE pg_terminate_backend(pid))
             FROM pg_stat_activity WHERE usename = $1",
            &[&role],
        )
        .map_err(|e| ClinicError::database("ending the device's connections", &e))?
        .get(0);
    Ok(Revocation {
        device: name.to_owned(),
        role,
        revoked_at,
        connections_ended,
    })
}

/// A registration or revocation waits at most [`schema::INIT_LOCK_TIMEOUT_S`] for a lock
/// another session holds on `clinic.devices`, then fails with nothing changed.
fn wait_at_most(tx: &mut postgres::Transaction<'_>) -> Result<(), postgres::Error> {
    tx.batch_execute(&format!(
        "SET LOCAL lock_timeout = '{}s'",
        schema::INIT_LOCK_TIMEOUT_S
    ))
}

/// A new password: [`PASSWORD_BYTES`] from the operating system's random source, hex-encoded.
fn new_password() -> Result<String, ClinicError> {
    random_hex::<PASSWORD_BYTES>("password")
}

/// `N` bytes from the operating system's random source, hex-encoded, for the device's `what`.
fn random_hex<const N: usize>(what: &str) -> Result<String, ClinicError> {
    let mut bytes = [0u8; N];
    getrandom::fill(&mut bytes).map_err(|e| ClinicError::Database {
        context: "making a device's credential",
        message: format!("{what}: {e}"),
    })?;
    Ok(bytes.iter().map(|b| format!("{b:02x}")).collect())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn device_names_are_checked() {
        assert!(check_name("home-017_a").is_ok());
        for bad in ["", "Home", "a b", "a;drop", &"x".repeat(MAX_NAME_LEN + 1)] {
            assert!(check_name(bad).is_err(), "{bad:?}");
        }
    }

    #[test]
    fn role_names_say_nothing_of_the_device() {
        let (a, b) = (new_role_name().unwrap(), new_role_name().unwrap());
        let digits = a.strip_prefix(ROLE_PREFIX).unwrap();
        assert_eq!(digits.len(), 2 * ROLE_RANDOM_BYTES);
        assert!(digits.bytes().all(|c| c.is_ascii_hexdigit()));
        assert_ne!(a, b);
    }

    #[test]
    fn passwords_are_new_each_time() {
        let (a, b) = (new_password().unwrap(), new_password().unwrap());
        assert_eq!(a.len(), 2 * PASSWORD_BYTES);
        assert!(a.bytes().all(|c| c.is_ascii_hexdigit()));
        assert_ne!(a, b);
    }
}
