//! `restore FILE`: the patient database replaced by a backup, whole or not at all.

use std::path::PathBuf;

use clap::Args;

use nurse_app::Context;
use nurse_app::data::restore_store;
use nurse_app::output::emit;

/// Options of `restore`.
#[derive(Debug, Args)]
pub struct RestoreArgs {
    /// A file written by `nurse-ctl backup`.
    pub file: PathBuf,
}

/// Runs `restore`.
///
/// # Errors
/// A refusal for a file that is not a backup of this store's schema, a run under way, or a
/// store in use.
pub fn run(args: &RestoreArgs, global: &Context) -> anyhow::Result<()> {
    let restored = restore_store(global, &args.file)?;
    emit(global.json, &restored, |r| {
        let mut text = format!(
            "restored {} (schema version {})",
            r.from.display(),
            r.schema_version
        );
        if let Some(kept) = &r.previous_kept_as {
            text.push_str(&format!(
                "\nthe store it replaced is kept as {}",
                kept.display()
            ));
        }
        text
    })
}
