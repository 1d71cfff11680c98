//! `ui`: the therapist's and the patient's interface in the browser (`docs/ui.md`).

use std::net::SocketAddr;

use clap::Args;

use crate::cli::GlobalOptions;
use crate::config::Config;

/// The address `ui` listens on by default: this computer only.
pub const DEFAULT_LISTEN: &str = "127.0.0.1:8080";

/// Options of `ui`.
#[derive(Debug, Args)]
pub struct UiArgs {
    /// Address and port to serve on. Loopback (the default) reaches this computer only; any
    /// other address (0.0.0.0 for every network) prints a token that every request must carry.
    /// Port 0 picks a free one.
    #[arg(long, value_name = "ADDR:PORT", default_value = DEFAULT_LISTEN)]
    pub listen: SocketAddr,
}

/// Runs `ui` until Ctrl-C.
///
/// # Errors
/// The address cannot be listened on, or the server fails.
pub fn run(args: &UiArgs, config: &Config, global: &GlobalOptions) -> anyhow::Result<()> {
    // One file cannot hold the logs of every run the interface starts.
    if let Some(log) = &global.log {
        return Err(crate::failure::Refusal::new(format!(
            "--log {}: the interface writes a new log for each run under the data folder's logs/; leave out --log",
            log.display()
        ))
        .into());
    }
    crate::ui::serve(args.listen, config, global)
}
