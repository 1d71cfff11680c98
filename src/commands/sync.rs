//! `sync`: the device's patients and sessions pushed to the clinic's database, and the
//! clinic's prescriptions pulled (`docs/clinic.md`, `nurse_app::sync`); also run after each
//! session when the configuration names a clinic (`nurse_app::sync::after_session`).

use clap::Args;

use nurse_app::Context;
use nurse_app::config::Config;
use nurse_app::data::CommandStore;
use nurse_app::failure::Refusal;
use nurse_app::output::emit;
use nurse_clinic::sync::SyncReport;

/// The environment variable that may hold `--clinic` (keeps the password out of the process
/// list).
pub const CLINIC_ENV: &str = "NURSE_CLINIC_URL";

/// Options of `sync`.
#[derive(Debug, Args)]
pub struct SyncArgs {
    /// The clinic database, with this device's credential:
    /// postgresql://ROLE:PASSWORD@HOST:PORT/DATABASE?sslmode=require (the role and password
    /// clinic add-device printed)
    /// [default: the configuration's [clinic] url]. Better given in NURSE_CLINIC_URL or the
    /// configuration file than on the command line.
    // The section name is `--help` text, not a link.
    #[allow(rustdoc::broken_intra_doc_links)]
    #[arg(long, value_name = "URL", env = CLINIC_ENV, hide_env_values = true)]
    pub clinic: Option<String>,
}

/// Runs `sync`.
///
/// # Errors
/// A refusal (exit 2) for a missing or malformed URL, a failed login (a wrong password or a
/// revoked credential), a clinic schema of another version or whose row-level security is not
/// the schema's, a record of another device's or one the clinic's rules reject; a
/// fault (exit 1) when the clinic fails during the sync (what was acknowledged stays so, the
/// rest stays queued for the next sync).
pub fn run(args: &SyncArgs, config: &Config, global: &Context) -> anyhow::Result<()> {
    let (what, url) = match (&args.clinic, &config.clinic.url) {
        (Some(url), _) => (
            crate::cli::url_source(url, "--clinic", CLINIC_ENV)?,
            url.as_str(),
        ),
        (None, Some(url)) => ("[clinic] url", url.as_str()),
        (None, None) => {
            return Err(Refusal::new(
                "no clinic to sync with: give --clinic URL (or NURSE_CLINIC_URL), or set url in \
                 the configuration's [clinic] section",
            )
            .into());
        }
    };
    let store = CommandStore::new(global);
    let report = nurse_app::sync::sync(what, url, config, &store, true)?;
    // A refusal is the one line (and with --json the one document) the command ends with.
    if let Some(first) = report.refused.first() {
        return Err(Refusal::new(format!(
            "{first}; {} record(s) refused and {} session(s) waiting behind them are kept in the \
             outbox, the rest was synced",
            report.refused.len(),
            report.waiting
        ))
        .into());
    }
    emit(global.json, &report, text)
}

fn text(r: &SyncReport) -> String {
    let mut line = format!(
        "synced: {} patient(s) and {} session(s) pushed, {} already at the clinic, {} log(s) \
         sent; prescriptions: {} pulled, {} withdrawn",
        r.pushed_patients,
        r.pushed_sessions,
        r.skipped,
        r.logs_sent,
        r.pulled.written,
        r.pulled.removed
    );
    if r.logs_over_limit > 0 {
        line.push_str(&format!(
            "; {} log(s) over the size limit left out",
            r.logs_over_limit
        ));
    }
    if r.pulled.refused > 0 {
        line.push_str(&format!(
            "; {} prescription(s) the device cannot play left out",
            r.pulled.refused
        ));
    }
    let varone = r.pulled_varone;
    if varone.written + varone.removed > 0 {
        line.push_str(&format!(
            "; VARONE levels: {} pulled, {} withdrawn",
            varone.written, varone.removed
        ));
    }
    if varone.refused > 0 {
        line.push_str(&format!(
            "; {} VARONE prescription(s) the device cannot play left out",
            varone.refused
        ));
    }
    if r.outbox_left > 0 {
        line.push_str(&format!("; {} left in the outbox", r.outbox_left));
    }
    line
}
