//! `estop`: the digital emergency stop. Every run on this data folder (another terminal, a
//! script) sees it within a control cycle, stops smoothly, turns the motors off and exits with
//! status 1.
//!
//! Pressing it rewrites the data folder's emergency-stop file: a new file written beside it and
//! renamed over it, which replaces whatever was there (a link, a file of the wrong kind), so
//! the press cannot be swallowed by something in its way. A folder in its place is moved
//! aside first. Runs watch the file for any change at all, and also stop when it cannot be
//! looked at. If the file cannot be written, the run holding the data folder's run lock is sent
//! SIGTERM, which it takes as an emergency stop, and the command says so and exits 1.

use std::io::Write as _;
use std::path::Path;

use serde::Serialize;

use nurse_app::Context;
use nurse_app::data::data_dir;
use nurse_app::output::emit;
use nurse_app::stop::ESTOP_FILE;

#[derive(Serialize)]
struct Pressed {
    file: String,
    /// A folder that stood in the file's place and was moved aside, if any.
    moved_aside: Option<String>,
}

/// Writes the press into `dir/ESTOP`, replacing whatever is there (a folder is moved aside);
/// returns where a folder in the way went. `estop` and the interface's stop button press this.
///
/// # Errors
/// The file cannot be written.
pub fn press_file(dir: &Path) -> std::io::Result<Option<String>> {
    nurse_store::folder::create_private_folder(dir)?;
    let path = dir.join(ESTOP_FILE);
    let stamp = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0, |d| d.as_nanos());
    let fresh = dir.join(format!(".{ESTOP_FILE}.{}.{stamp}", std::process::id()));
    let mut file = nurse_store::folder::create_private(&fresh)?;
    let written = writeln!(file, "{stamp}").and_then(|()| file.sync_all());
    if let Err(e) = written {
        let _ = std::fs::remove_file(&fresh);
        return Err(e);
    }
    let mut moved_aside = None;
    if std::fs::symlink_metadata(&path).is_ok_and(|m| m.is_dir()) {
        let aside = dir.join(format!("{ESTOP_FILE}.moved-aside-{stamp}"));
        std::fs::rename(&path, &aside)?;
        moved_aside = Some(aside.display().to_string());
    }
    let renamed = std::fs::rename(&fresh, &path);
    if let Err(e) = renamed {
        let _ = std::fs::remove_file(&fresh);
        return Err(e);
    }
    Ok(moved_aside)
}

/// What [`signal_run_holder`] did.
#[derive(Debug)]
pub enum HolderSignal {
    /// The run holding the lock (this pid) was sent SIGTERM, which it takes as an emergency
    /// stop.
    Sent(u32),
    /// It could not be signalled.
    Failed(u32, nix::Error),
    /// This process holds the lock itself (the interface's own run): it was not signalled.
    Ours,
    /// No run holds the data folder's run lock.
    NoRun,
}

impl std::fmt::Display for HolderSignal {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Self::Sent(pid) => write!(
                f,
                "the run under way (pid {pid}) was sent SIGTERM and stops"
            ),
            Self::Failed(pid, e) => write!(
                f,
                "the run under way (pid {pid}) could not be signalled either ({e}): stop it with Ctrl-C or the hardware emergency stop"
            ),
            Self::Ours | Self::NoRun => {
                f.write_str("no other run is under way on this data folder")
            }
        }
    }
}

/// The fallback when the emergency-stop file cannot be written (a full disk, no inodes left):
/// the process holding the data folder's run lock is sent SIGTERM. `estop` and the
/// interface's stop both fall back to it.
#[must_use]
pub fn signal_run_holder(dir: &Path) -> HolderSignal {
    let Some(pid) = nurse_app::lock::run_under_way(dir) else {
        return HolderSignal::NoRun;
    };
    if pid == std::process::id() {
        return HolderSignal::Ours;
    }
    let sent = nix::sys::signal::kill(
        nix::unistd::Pid::from_raw(i32::try_from(pid).unwrap_or(0)),
        nix::sys::signal::Signal::SIGTERM,
    );
    match sent {
        Ok(()) => HolderSignal::Sent(pid),
        Err(e) => HolderSignal::Failed(pid, e),
    }
}

/// Runs `estop`.
pub fn run(global: &Context) -> anyhow::Result<()> {
    let dir = data_dir(global);
    let path = dir.join(ESTOP_FILE);
    match press_file(&dir) {
        Ok(moved_aside) => emit(
            global.json,
            &Pressed {
                file: path.display().to_string(),
                moved_aside,
            },
            |p| match &p.moved_aside {
                None => format!("emergency stop pressed ({})", p.file),
                Some(aside) => format!(
                    "emergency stop pressed ({}; the folder in its place was moved to {aside})",
                    p.file
                ),
            },
        ),
        Err(e) => Err(anyhow::anyhow!(
            "the emergency-stop file {} cannot be written ({e}); {}",
            path.display(),
            signal_run_holder(&dir)
        )),
    }
}
