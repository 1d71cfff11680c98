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

use serde::Serialize;

use nurse_app::Context;
use nurse_app::data::data_dir;
use nurse_app::output::emit;
use nurse_app::stop::{ESTOP_FILE, press_file, signal_run_holder};

#[derive(Serialize)]
struct Pressed {
    file: String,
    /// A folder that stood in the file's place and was moved aside, if any.
    moved_aside: Option<String>,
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
