//! The device's sync with the clinic's database (`docs/clinic.md`): the patients and sessions
//! pushed, the clinic's prescriptions pulled. `nurse-ctl sync` runs it on demand, and every
//! session ends with [`after_session`] when the configuration names a clinic (the command line's
//! runs and the interface's).

use nurse_clinic::sync::{SyncError, SyncOptions, SyncReport, sync_checked};
use nurse_clinic::{self as clinic, ClinicError};

use crate::config::Config;
use crate::data::CommandStore;
use crate::failure::Refusal;

/// After a session: syncs when the configuration names a clinic and `auto_sync` is on. A sync
/// that fails never fails the session: it says so in one `notice:` line on stderr, and the
/// session waits in the outbox for the next sync.
pub fn after_session(config: &Config, store: &CommandStore<'_>) {
    let Some(url) = config
        .clinic
        .url
        .as_deref()
        .filter(|_| config.clinic.auto_sync)
    else {
        return;
    };
    let outcome = sync("[clinic] url", url, config, store, false);
    let line = match outcome {
        Ok(report) if report.refused.is_empty() => return,
        // An older record the clinic refuses (it stays refused until mended) says so, not
        // that this session's sync did not complete.
        Ok(report) if session_synced(store) => {
            eprintln!(
                "notice: the session was synced with the clinic; {} older record(s) are refused by the clinic and kept on the device ({}): see nurse-ctl sync",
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
        Err(e) => crate::failure::one_line(&format!("{e:#}")),
    };
    eprintln!(
        "notice: the session is kept for the clinic, its sync did not complete: {line}; run \
         nurse-ctl sync later"
    );
}

/// Whether the device's newest session (the one just ended) has left the outbox.
fn session_synced(store: &CommandStore<'_>) -> bool {
    let Ok(store) = store.get() else {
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

/// Syncs the command's `store` with the clinic at `url` (`what` names where the URL
/// came from, for the messages), with a progress bar on stderr if `progress`: `nurse-ctl sync`,
/// and [`after_session`] without the bar. A prescription pulled that the device could not play
/// for its patient is refused, with the checks of `patient prescribe`.
///
/// # Errors
/// A refusal for a bad URL, a failed login or a clinic schema the device cannot use (nothing
/// written); a fault when the clinic fails during the sync (what was acknowledged stays so).
pub fn sync(
    what: &str,
    url: &str,
    config: &Config,
    store: &CommandStore<'_>,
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
    let opened = store.get()?;
    let options = SyncOptions {
        log_limit_bytes: u64::from(config.clinic.log_limit_mib) * nurse_store::folder::MIB,
        progress: progress.then_some(crate::output::progress as fn(u64, &str) -> _),
    };
    // A prescription the device could not play is refused as it is pulled, with the checks
    // of `patient prescribe` (the dose's workspace, pace and current for that patient).
    let playable = |rx: &nurse_store::Prescription| {
        crate::run::exercise::check_prescription(rx, config, store).is_ok()
    };
    sync_checked(opened, &mut client, checked, &options, &playable).map_err(|e| match e {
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
