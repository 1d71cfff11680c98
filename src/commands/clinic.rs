//! `clinic ...`: the clinic's PostgreSQL database, run by the clinic's administrator (a role
//! that owns the database and may create roles): create or upgrade the schema, register and
//! revoke devices. See `docs/clinic.md`.

use std::path::Path;

use clap::{Args, Subcommand};

use nurse_app::Context;
use nurse_app::config::Config;
use nurse_app::failure::from_clinic as into_anyhow;
use nurse_app::output::emit;
use nurse_clinic::{self as clinic, devices, schema};

/// The environment variable that may hold `--db` (keeps the password out of the process list).
pub const DB_ENV: &str = "NURSE_CLINIC_DB";

/// `clinic` subcommands.
#[derive(Debug, Subcommand)]
pub enum ClinicCommand {
    /// Creates the clinic schema, its roles and row-level security in a PostgreSQL database, or
    /// upgrades it; running it again changes nothing. A schema newer than this nurse-ctl is
    /// refused untouched (exit 2).
    ///
    /// The role of --db must own the database and may create roles (CREATEROLE); it need not
    /// be a superuser, and should not be.
    Init(DbArgs),
    /// Registers a device and prints its credential: a database role of its own with a new
    /// password, shown this once (--json for the device's configuration tooling).
    AddDevice {
        /// The device's name: 1 to 32 lower-case letters, digits, '-' or '_'.
        name: String,
        /// The administrator's connection.
        #[command(flatten)]
        db: DbArgs,
    },
    /// Revokes a device: its role can no longer log in, its open connections are ended, its
    /// patients and sessions stay.
    RevokeDevice {
        /// The device's name.
        name: String,
        /// The administrator's connection.
        #[command(flatten)]
        db: DbArgs,
    },
}

/// The administrator's connection.
#[derive(Debug, Args)]
pub struct DbArgs {
    /// The clinic database, as its administrator:
    /// postgresql://USER:PASSWORD@HOST:PORT/DATABASE?sslmode=require (a unix socket:
    /// postgresql://USER@/DATABASE?host=/run/postgresql). Better given in NURSE_CLINIC_DB.
    #[arg(long, value_name = "URL", env = DB_ENV, hide_env_values = true)]
    pub db: String,
}

/// Runs a `clinic` subcommand.
pub fn run(cmd: &ClinicCommand, config: &Config, global: &Context) -> anyhow::Result<()> {
    let ca_file = config.clinic.ca_file.as_deref();
    match cmd {
        ClinicCommand::Init(db) => {
            let mut client = connect(db, ca_file)?;
            let report = schema::init(&mut client).map_err(into_anyhow)?;
            emit(global.json, &report, |r| {
                let mut text = if r.applied.is_empty() {
                    format!("clinic schema at version {}: up to date", r.version)
                } else {
                    format!(
                        "clinic schema from version {} to {}: applied {}",
                        r.from_version,
                        r.version,
                        r.applied.join(", ")
                    )
                };
                for renamed in &r.renamed_roles {
                    text.push_str(&format!(
                        "\n  device {}: its role {} is now {}: put it in the device's clinic URL \
                         (the password is unchanged)",
                        renamed.device, renamed.from, renamed.to
                    ));
                }
                text
            })
        }
        ClinicCommand::AddDevice { name, db } => {
            devices::check_name(name).map_err(into_anyhow)?;
            let mut client = connect(db, ca_file)?;
            let credential = devices::add(&mut client, name).map_err(into_anyhow)?;
            emit(global.json, &credential, |c| {
                format!(
                    "device {} registered ({})\n  role:     {}\n  password: {}\n\
                     The password is shown this once: put it in the device's clinic URL now.",
                    c.device, c.device_id, c.role, c.password
                )
            })
        }
        ClinicCommand::RevokeDevice { name, db } => {
            devices::check_name(name).map_err(into_anyhow)?;
            let mut client = connect(db, ca_file)?;
            let revocation = devices::revoke(&mut client, name).map_err(into_anyhow)?;
            emit(global.json, &revocation, |r| {
                format!(
                    "device {} revoked at {}: role {} can no longer log in; {} open connection(s) ended",
                    r.device, r.revoked_at, r.role, r.connections_ended
                )
            })
        }
    }
}

fn connect(db: &DbArgs, ca_file: Option<&Path>) -> anyhow::Result<postgres::Client> {
    let what = crate::cli::url_source(&db.db, "--db", DB_ENV)?;
    clinic::connect(what, &db.db, ca_file).map_err(into_anyhow)
}
