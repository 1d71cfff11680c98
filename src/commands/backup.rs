//! `backup FILE`: a consistent copy of the patient database, taken while a run may be writing.

use std::path::PathBuf;

use clap::Args;

use nurse_app::Context;
use nurse_app::data::{BackupReport, backup_store};
use nurse_app::output::emit;

/// Options of `backup`.
#[derive(Debug, Args)]
pub struct BackupArgs {
    /// The new file to write the copy to (never written over); keep it off this computer.
    pub file: PathBuf,
    /// Also copy the run logs, into the new folder FILE.logs (by default they are named, to be
    /// copied with the file).
    #[arg(long)]
    pub with_logs: bool,
}

/// Runs `backup`.
///
/// # Errors
/// A refusal for a file that exists or cannot be written, or a store that cannot be opened.
pub fn run(args: &BackupArgs, global: &Context) -> anyhow::Result<()> {
    let report = backup_store(global, &args.file, args.with_logs)?;
    if !report.copy.owner_only {
        eprintln!(
            "warning: {} holds patient data, and its file system keeps no permissions (FAT or \
             exFAT?): anyone who can read the medium can read it; keep the medium locked away, \
             or back up to a file system with permissions (or an encrypted one)",
            report.copy.file.display()
        );
    }
    emit(global.json, &report, human)
}

fn human(r: &BackupReport) -> String {
    let head = format!(
        "backed up {} patients and {} sessions (schema version {}, {} bytes) to {}",
        r.copy.patients,
        r.copy.sessions,
        r.copy.schema_version,
        r.copy.bytes,
        r.copy.file.display(),
    );
    match &r.logs_copied_to {
        Some(folder) => format!(
            "{head}\nand the {} run logs ({} bytes) to {}",
            r.logs,
            r.logs_bytes,
            folder.display()
        ),
        None => format!(
            "{head}\nthe {} run logs ({} bytes) stay in {}: copy that folder with it, or back up \
             with --with-logs",
            r.logs,
            r.logs_bytes,
            r.logs_folder.display()
        ),
    }
}
