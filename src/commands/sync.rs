//! `sync`: the device's patients and sessions pushed to the clinic's database, and the
//! clinic's prescriptions pulled (`docs/clinic.md`); also run after each session when the
//! configuration names a clinic ([`after_session`]).

use clap::Args;

use nurse_app::Context;
use nurse_app::config::Config;
use nurse_app::failure::Refusal;
use nurse_app::output::emit;
use nurse_clinic::sync::{SyncError, SyncOptions, SyncReport, sync_checked};
use nurse_clinic::{self as clinic, ClinicError};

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
    let report = run_sync(what, url, config, global, true)?;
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

/// After a session: syncs when the configuration names a clinic and `auto_sync` is on. A sync
/// that fails never fails the session: it says so in one `notice:` line on stderr, and the
/// session waits in the outbox for the next sync.
pub fn after_session(config: &Config, global: &Context) {
    let Some(url) = config
        .clinic
        .url
        .as_deref()
        .filter(|_| config.clinic.auto_sync)
    else {
        return;
    };
    let outcome = run_sync("[clinic] url", url, config, global, false);
    let line = match outcome {
        Ok(report) if report.refused.is_empty() => return,
        // An older record the clinic refuses (it stays refused until mended) says so, not
        // that this session's sync did not complete.
        Ok(report) if session_synced(global) => {
            eprintln!(
                "notice: the session was synced with the clinic; {} older record(s) are refused                  by the clinic and kept on the device ({}): see nurse-ctl sync",
                report.refused.len(),
                report.refused[0]
            );
            return;
        }
        Ok(report) => format!(
            "{} record(s) refused by the clinic ({})",
            report.refused.len(),
            report.refused[0]
        ),
        Err(e) => nurse_app::failure::one_line(&format!("{e:#}")),
    };
    eprintln!(
        "notice: the session is kept for the clinic, its sync did not complete: {line}; run \
         nurse-ctl sync later"
    );
}

/// Whether the device's newest session (the one just ended) has left the outbox.
fn session_synced(global: &Context) -> bool {
    let Ok(store) = nurse_app::data::open_store(global) else {
        return false;
    };
    let newest = store
        .sessions(None)
        .ok()
        .and_then(|all| all.iter().map(|s| s.id).max());
    match (newest, store.outbox()) {
        (Some(id), Ok(outbox)) => !outbox
            .iter()
            .any(|e| e.item == nurse_store::OutboxItem::Session(id)),
        _ => false,
    }
}

fn run_sync(
    what: &str,
    url: &str,
    config: &Config,
    global: &Context,
    progress: bool,
) -> anyhow::Result<SyncReport> {
    // The URL, the login and the schema are checked before the store is opened: bad input
    // writes nothing, here or at the clinic.
    let mut client =
        clinic::connect(what, url, config.clinic.ca_file.as_deref()).map_err(|e| match e {
            ClinicError::Connect(reason) => refusal(&connect_hint(&reason)),
            other => into_anyhow(other),
        })?;
    let checked = clinic::sync::check(&mut client).map_err(into_anyhow)?;
    let store = nurse_app::data::open_store(global)?;
    let options = SyncOptions {
        log_limit_bytes: u64::from(config.clinic.log_limit_mib) * nurse_store::folder::MIB,
        progress: progress.then_some(nurse_app::output::progress as fn(u64, &str) -> _),
    };
    // A prescription the device could not play is refused as it is pulled, with the checks
    // of `patient prescribe` (the dose's workspace, pace and current for that patient).
    let playable = |rx: &nurse_store::Prescription| {
        nurse_app::run::exercise::check_prescription(rx, config, global).is_ok()
    };
    sync_checked(&store, &mut client, checked, &options, &playable).map_err(|e| match e {
        SyncError::Clinic(e) => into_anyhow(e),
        SyncError::Store(e) => anyhow::Error::new(e).context("the device's store"),
    })
}

/// A failed login says what to check: the server's "password authentication failed" is also
/// what a revoked credential gets.
fn connect_hint(reason: &str) -> String {
    if reason.contains("password authentication failed") {
        format!(
            "cannot connect to the clinic database: {reason} (a wrong password, or a credential \
             the clinic revoked: ask the clinic for this device's credential)"
        )
    } else {
        format!("cannot connect to the clinic database: {reason}")
    }
}

fn refusal(line: &str) -> anyhow::Error {
    Refusal::new(line.to_owned()).into()
}

/// A refusal (exit 2) for what was refused with nothing written, a fault (exit 1) otherwise:
/// the sync stopped part way, the rest stays queued.
fn into_anyhow(err: ClinicError) -> anyhow::Error {
    if err.is_refusal() {
        Refusal::new(err.to_string()).into()
    } else {
        anyhow::Error::new(err).context(
            "the sync stopped; what was not acknowledged stays in the outbox: run nurse-ctl sync \
             again",
        )
    }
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
    if r.outbox_left > 0 {
        line.push_str(&format!("; {} left in the outbox", r.outbox_left));
    }
    line
}
