//! The data folder: the patient database and one MCAP log per run.

use std::path::PathBuf;

use anyhow::Context as _;

use crate::cli::GlobalOptions;
use crate::failure::Refusal;
use crate::store::{Store, StoreError};

/// File name of the database inside the data folder.
pub const DATABASE_FILE: &str = "nurse.sqlite3";

/// The data folder: `--data-dir` (or `NURSE_DATA_DIR`), else `$XDG_DATA_HOME/nurse`, else
/// `~/.local/share/nurse`, else `./nurse-data` when there is no home at all.
#[must_use]
pub fn data_dir(global: &GlobalOptions) -> PathBuf {
    if let Some(dir) = &global.data_dir {
        return dir.clone();
    }
    let from_env = |name| {
        std::env::var_os(name)
            .filter(|v| !v.is_empty())
            .map(PathBuf::from)
    };
    from_env("XDG_DATA_HOME")
        .map(|d| d.join("nurse"))
        .or_else(|| from_env("HOME").map(|h| h.join(".local/share/nurse")))
        .unwrap_or_else(|| PathBuf::from("nurse-data"))
}

/// Opens (creating the folder and the file if needed) the database in the data folder.
///
/// Every command opens the store before it moves anything, so a folder or a file that is
/// wrong (not a folder, not a database, written by a newer nurse-ctl) is refused input, exit
/// status 2, with what to do about it; the file itself is left as found.
///
/// # Errors
/// A [`Refusal`]: the folder cannot be created or the database cannot be opened.
pub fn open_store(global: &GlobalOptions) -> anyhow::Result<Store> {
    let dir = data_dir(global);
    std::fs::create_dir_all(&dir)
        .with_context(|| format!("cannot create the data folder {}", dir.display()))
        .map_err(|e| Refusal::new(format!("{e:#}; choose another with --data-dir")))?;
    let path = dir.join(DATABASE_FILE);
    Store::open(&path).map_err(|e| {
        let advice = match e {
            StoreError::TooNew { .. } => "",
            _ => "; move it aside or choose another folder with --data-dir",
        };
        Refusal::new(format!(
            "cannot open the database {}: {e}{advice}",
            path.display()
        ))
        .into()
    })
}
