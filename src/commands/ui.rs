//! `ui`: the therapist's and the patient's interface in the browser (`docs/ui.md`).

use std::net::SocketAddr;

use clap::Args;

use nurse_app::Context;
use nurse_app::config::Config;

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
    /// Serve the clinic's view instead of a device: every patient across the devices that sync
    /// to this clinic database, their progress, and prescriptions for the next session at home.
    /// A therapist's login (a role granted nurse_therapist):
    /// postgresql://USER:PASSWORD@HOST:PORT/DATABASE?sslmode=require. Better given in
    /// NURSE_UI_CLINIC. There is no device then: no run, no emergency stop, no patient view.
    #[arg(long, value_name = "URL", env = CLINIC_ENV, hide_env_values = true, conflicts_with = "imu_port")]
    pub clinic: Option<String>,
    /// The real VARONE handgrip's serial port (its wireless module, e.g. /dev/rfcomm0, or `sim
    /// handgrip`'s link): every session started from the page is then a 5-DoF one whose wrist
    /// is read from this stream, as `exercise run --imu-port` (the run's VARONE levels and
    /// motion, else the patient's stored levels, say what was prescribed).
    #[arg(long, value_name = "PATH")]
    pub imu_port: Option<String>,
}

/// Where `ui --clinic` may be given instead, so that the password is not on the command line.
pub const CLINIC_ENV: &str = "NURSE_UI_CLINIC";

/// Runs `ui` until Ctrl-C.
///
/// # Errors
/// The address cannot be listened on, or the server fails.
pub fn run(args: &UiArgs, config: &Config, global: &Context) -> anyhow::Result<()> {
    // One file cannot hold the logs of every run the interface starts.
    if let Some(log) = &global.log {
        return Err(nurse_app::failure::Refusal::new(format!(
            "--log {}: the interface writes a new log for each run under the data folder's logs/; leave out --log",
            log.display()
        ))
        .into());
    }
    if let Some(url) = &args.clinic {
        crate::cli::url_source(url, "--clinic", CLINIC_ENV)?;
    }
    let global = &Context {
        imu_port: args.imu_port.clone(),
        ..global.clone()
    };
    nurse_ui::serve(args.listen, config, global, args.clinic.as_deref())
}
