//! The clinic schema's migrations: SQL files in `crates/clinic/src/migrations/`, `V<n>__<what>.sql`,
//! embedded at build time and applied by refinery, whose history table is
//! [`HISTORY_TABLE`]. Append new files; never edit one that has shipped (refinery refuses a
//! database whose applied migrations differ from the files).

use postgres::Client;
use serde::Serialize;

use super::{ClinicError, SCHEMA};

mod embedded {
    refinery::embed_migrations!("src/migrations");
}

/// The migrations' history table (refinery's), inside the clinic schema.
pub const HISTORY_TABLE: &str = "clinic.schema_history";

/// The advisory lock `init` holds while it looks at and migrates the schema, so that two
/// administrators (or two CI jobs) running it at once cannot both migrate: "NRSECLIN".
const MIGRATION_LOCK: i64 = 0x4E52_5345_434C_494E;

/// What [`init`] found and did.
#[derive(Debug, Clone, PartialEq, Eq, Serialize)]
pub struct InitReport {
    /// The schema version before, 0 for a database without it.
    pub from_version: i32,
    /// The schema version now: this build's [`version`] (or the target of [`init_up_to`]).
    pub version: i32,
    /// The migrations applied now, by name (none when it was up to date).
    pub applied: Vec<String>,
    /// Device roles renamed now (migration V4: a role name no longer says whose device it
    /// is), but for revoked devices'. Each device's URL must name its new role; its password
    /// is unchanged.
    pub renamed_roles: Vec<RenamedRole>,
}

/// A device's role renamed by a migration.
#[derive(Debug, Clone, PartialEq, Eq, Serialize)]
pub struct RenamedRole {
    /// The device's name.
    pub device: String,
    /// Its role before.
    pub from: String,
    /// Its role now: the user of the device's clinic URL.
    pub to: String,
}

/// How long `init` waits for a lock (the migration lock, a table a migration alters) before it
/// gives up with nothing changed: a session holding a table open must not make every other
/// session queue behind the migration's lock.
pub const INIT_LOCK_TIMEOUT_S: u32 = 10;

/// The schema version this build makes: its last migration's.
#[must_use]
pub fn version() -> i32 {
    embedded::migrations::runner()
        .get_migrations()
        .iter()
        .map(refinery::Migration::version)
        .max()
        .unwrap_or(0)
}

/// The SQL of this build's migrations, oldest first.
pub(crate) fn migrations_sql() -> Vec<String> {
    let mut migrations = embedded::migrations::runner().get_migrations().clone();
    migrations.sort_by_key(refinery::Migration::version);
    migrations
        .iter()
        .filter_map(|m| m.sql().map(str::to_owned))
        .collect()
}

/// The version of the clinic schema in the database, 0 if it has none.
///
/// # Errors
/// [`ClinicError::Refused`] for a schema `clinic` that `clinic init` did not make; a database
/// error otherwise.
pub fn installed_version(client: &mut Client) -> Result<i32, ClinicError> {
    let fail = |e: postgres::Error| ClinicError::database("reading the schema version", &e);
    let row = client
        .query_one(
            "SELECT to_regclass($1) IS NOT NULL,
                    EXISTS (SELECT 1 FROM pg_namespace WHERE nspname = $2)",
            &[&HISTORY_TABLE, &SCHEMA],
        )
        .map_err(fail)?;
    let (has_history, has_schema): (bool, bool) = (row.get(0), row.get(1));
    if has_history {
        let row = client
            .query_one(&format!("SELECT max(version) FROM {HISTORY_TABLE}"), &[])
            .map_err(fail)?;
        return Ok(row.get::<_, Option<i32>>(0).unwrap_or(0));
    }
    let objects: i64 = client
        .query_one(
            "SELECT count(*) FROM pg_class c JOIN pg_namespace n ON n.oid = c.relnamespace
             WHERE n.nspname = $1",
            &[&SCHEMA],
        )
        .map_err(fail)?
        .get(0);
    if has_schema && objects > 0 {
        return Err(ClinicError::Refused(format!(
            "the database has a schema '{SCHEMA}' that nurse-ctl clinic init did not make (no \
             {HISTORY_TABLE}); use another database"
        )));
    }
    Ok(0)
}

/// Refuses a database whose clinic schema is not exactly this build's (`clinic init` brings
/// an older one up to date).
///
/// # Errors
/// [`ClinicError::Refused`] naming both versions.
pub fn require_current(client: &mut Client) -> Result<(), ClinicError> {
    let found = installed_version(client)?;
    let ours = version();
    match found.cmp(&ours) {
        std::cmp::Ordering::Equal => Ok(()),
        std::cmp::Ordering::Less => Err(ClinicError::Refused(format!(
            "the clinic schema is at version {found}, this nurse-ctl needs {ours}: run \
             nurse-ctl clinic init first"
        ))),
        std::cmp::Ordering::Greater => Err(too_new(found, ours)),
    }
}

fn too_new(found: i32, ours: i32) -> ClinicError {
    ClinicError::Refused(format!(
        "the clinic schema is at version {found}, newer than this nurse-ctl's {ours}: use a \
         nurse-ctl of that version or later (nothing was changed)"
    ))
}

/// Creates the clinic schema or upgrades it to this build's version; running it again does
/// nothing. The connected role must be able to create schemas in the database (own it) and to
/// create roles (`CREATEROLE`); it becomes the owner of every clinic object. Every migration is
/// applied in one transaction: on a failure nothing of it stays.
///
/// # Errors
/// [`ClinicError::Refused`] for a schema newer than this build's, one whose applied migrations
/// differ from this build's files, or a foreign schema `clinic`; a database error otherwise.
pub fn init(client: &mut Client) -> Result<InitReport, ClinicError> {
    init_up_to(client, version())
}

/// [`init`] up to migration `target` only (at most this build's [`version`]): a staged upgrade,
/// and how the tests make a database of an older nurse-ctl.
///
/// # Errors
/// As [`init`].
pub fn init_up_to(client: &mut Client, target: i32) -> Result<InitReport, ClinicError> {
    client
        .batch_execute(&format!("SET lock_timeout = '{INIT_LOCK_TIMEOUT_S}s'"))
        .map_err(|e| ClinicError::database("setting up the migration", &e))?;
    client
        .execute("SELECT pg_advisory_lock($1)", &[&MIGRATION_LOCK])
        .map_err(|e| ClinicError::database("taking the migration lock", &e))?;
    let result = migrate(client, target.min(version()));
    // The lock also ends with the session; an unlock that fails leaves it to that.
    let _ = client.execute("SELECT pg_advisory_unlock($1)", &[&MIGRATION_LOCK]);
    let _ = client.batch_execute("RESET lock_timeout");
    result
}

/// Refuses a migration history refinery could not read (it panics on a checksum that is not a
/// number, a date that is not RFC 3339, a missing name): such a history was written by hand.
fn check_history(client: &mut Client) -> Result<(), ClinicError> {
    let rows = client
        .query(
            &format!("SELECT version, name, applied_on, checksum FROM {HISTORY_TABLE} ORDER BY 1"),
            &[],
        )
        .map_err(|e| ClinicError::database("reading the migration history", &e))?;
    for row in &rows {
        let version: i32 = row.get(0);
        let (name, applied_on, checksum): (Option<String>, Option<String>, Option<String>) =
            (row.get(1), row.get(2), row.get(3));
        let bad = if name.is_none() {
            Some("no name".to_owned())
        } else if checksum
            .as_deref()
            .and_then(|c| c.parse::<u64>().ok())
            .is_none()
        {
            Some(format!(
                "checksum {:?} is not a number",
                checksum.unwrap_or_default()
            ))
        } else if applied_on.as_deref().is_none_or(|d| {
            time::OffsetDateTime::parse(d, &time::format_description::well_known::Rfc3339).is_err()
        }) {
            Some(format!(
                "applied_on {:?} is not an RFC 3339 date",
                applied_on.unwrap_or_default()
            ))
        } else {
            None
        };
        if let Some(reason) = bad {
            return Err(ClinicError::Refused(format!(
                "the clinic schema's migration history ({HISTORY_TABLE}) is damaged: version \
                 {version}: {reason}; it was not written by nurse-ctl clinic init: restore it \
                 from a backup; nothing was changed"
            )));
        }
    }
    Ok(())
}

/// The names and role names of the devices not revoked (whose URLs a rename changes), when
/// the schema has its `devices` table.
fn device_roles(client: &mut Client) -> Result<Vec<(String, String)>, ClinicError> {
    let exists: bool = client
        .query_one("SELECT to_regclass('clinic.devices') IS NOT NULL", &[])
        .map_err(|e| ClinicError::database("reading the devices", &e))?
        .get(0);
    if !exists {
        return Ok(Vec::new());
    }
    Ok(client
        .query(
            "SELECT name, role_name::text FROM clinic.devices WHERE revoked_at IS NULL
             ORDER BY name",
            &[],
        )
        .map_err(|e| ClinicError::database("reading the devices", &e))?
        .iter()
        .map(|r| (r.get(0), r.get(1)))
        .collect())
}

fn migrate(client: &mut Client, target: i32) -> Result<InitReport, ClinicError> {
    let from_version = installed_version(client)?;
    let ours = version();
    if from_version > ours {
        return Err(too_new(from_version, ours));
    }
    if from_version == 0 {
        client
            .batch_execute(&format!("CREATE SCHEMA IF NOT EXISTS {SCHEMA}"))
            .map_err(|e| ClinicError::database("creating the schema", &e))?;
    } else {
        check_history(client)?;
    }
    let roles_before = device_roles(client)?;
    let mut runner = embedded::migrations::runner()
        .set_grouped(true)
        .set_target(refinery::Target::Version(target));
    runner.set_migration_table_name(HISTORY_TABLE);
    let report = runner.run(client).map_err(|e| migration_error(&e))?;
    let roles_after = device_roles(client)?;
    let renamed_roles = roles_before
        .into_iter()
        .filter_map(|(device, from)| {
            let (_, to) = roles_after.iter().find(|(d, _)| *d == device)?;
            (*to != from).then(|| RenamedRole {
                device,
                from,
                to: to.clone(),
            })
        })
        .collect();
    Ok(InitReport {
        from_version,
        version: from_version.max(target),
        applied: report
            .applied_migrations()
            .iter()
            .map(ToString::to_string)
            .collect(),
        renamed_roles,
    })
}

fn migration_error(err: &refinery::Error) -> ClinicError {
    use refinery::error::Kind;
    match err.kind() {
        Kind::DivergentVersion(applied, ours) => ClinicError::Refused(format!(
            "the clinic schema's migration {applied} differs from this nurse-ctl's {ours}: the \
             database was migrated by another build; nothing was changed"
        )),
        Kind::MissingVersion(migration) => ClinicError::Refused(format!(
            "the clinic schema has migration {migration}, which this nurse-ctl does not know; \
             nothing was changed"
        )),
        Kind::Connection(context, cause) => match cause.downcast_ref::<postgres::Error>() {
            Some(e) => match ClinicError::database("applying the migrations", e) {
                ClinicError::Database {
                    context: c,
                    message,
                } => ClinicError::Database {
                    context: c,
                    message: format!("{context}: {message}"),
                },
                other => other,
            },
            None => ClinicError::Database {
                context: "applying the migrations",
                message: format!("{context}: {cause}"),
            },
        },
        other => ClinicError::Database {
            context: "applying the migrations",
            message: other.to_string(),
        },
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The migrations are numbered 1, 2, ... without a gap, so that `version` is their count.
    #[test]
    fn migrations_are_numbered_without_gaps() {
        let runner = embedded::migrations::runner();
        let mut versions: Vec<i32> = runner
            .get_migrations()
            .iter()
            .map(|m| m.version())
            .collect();
        versions.sort_unstable();
        let expected: Vec<i32> = (1..=versions.len() as i32).collect();
        assert_eq!(versions, expected);
        assert_eq!(version(), versions.len() as i32);
    }

    /// The clinic holds a session's repetitions to the device's own bound (migration V4).
    #[test]
    fn the_clinics_repetition_bound_is_the_devices() {
        let bound = format!(
            "repetition <= {}",
            nurse_controller::exercise::dose::MAX_REPETITIONS
        );
        assert!(
            migrations_sql().iter().any(|sql| sql.contains(&bound)),
            "{bound}"
        );
        let rx = format!(
            "repetitions BETWEEN 1 AND {}",
            nurse_controller::exercise::dose::MAX_REPETITIONS
        );
        assert!(migrations_sql().iter().any(|sql| sql.contains(&rx)), "{rx}");
    }
}
