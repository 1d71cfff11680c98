//! The data folder: the patient database and one MCAP log per run.

use std::path::{Path, PathBuf};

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

/// The environment variable that names the data folder when `--data-dir` is not given.
pub const DATA_DIR_ENV: &str = "NURSE_DATA_DIR";

/// The refusal of a [`DATA_DIR_ENV`] that is set but empty, when no `--data-dir` overrides it.
/// Falling back to the default folder would put the patients' data where the user did not
/// ask; the command line parser would call it a missing `--data-dir` value, which the user did
/// not type.
#[must_use]
pub fn empty_data_dir_env(global: &GlobalOptions) -> Option<Refusal> {
    let empty = std::env::var_os(DATA_DIR_ENV).is_some_and(|v| v.is_empty());
    (empty && global.data_dir.is_none()).then(|| {
        Refusal::new(format!(
            "{DATA_DIR_ENV} is set but empty; name a data folder in it (or with --data-dir), \
             or unset it to use the default folder"
        ))
    })
}

/// Opens (creating the folder and the file if needed) the database in the data folder.
///
/// Every command opens the store before it moves anything, so a folder or a file that is
/// wrong (not a folder, not writable, not a database, another program's, written by a newer
/// nurse-ctl) is refused input, exit status 2, with what to do about it; the file itself is
/// left as found.
///
/// # Errors
/// A [`Refusal`]: the folder cannot be created or the database cannot be opened.
pub fn open_store(global: &GlobalOptions) -> anyhow::Result<Store> {
    let dir = data_dir(global);
    make_folder(&dir)?;
    let path = dir.join(DATABASE_FILE);
    Store::open(&path).map_err(|e| {
        let message = match &e {
            StoreError::FolderNotWritable { .. } => {
                format!("{e}; fix its permissions or choose another folder with --data-dir")
            }
            StoreError::FileNotUsable { .. } => format!(
                "cannot open the database {}: {e}; fix its permissions or choose another folder \
                 with --data-dir",
                path.display()
            ),
            StoreError::TooNew { .. } => {
                format!("cannot open the database {}: {e}", path.display())
            }
            StoreError::Foreign(_) => format!(
                "cannot open the database {}: {e}; it is left as it is: choose another folder \
                 with --data-dir, or move the file aside",
                path.display()
            ),
            _ => format!(
                "cannot open the database {}: {e}; it is left as it is: move it aside or choose \
                 another folder with --data-dir",
                path.display()
            ),
        };
        Refusal::new(message).into()
    })
}

/// Creates the data folder if it is missing, refusing one that cannot be made with the reason
/// and what to do.
fn make_folder(dir: &Path) -> Result<(), Refusal> {
    if let Ok(meta) = std::fs::metadata(dir) {
        if !meta.is_dir() {
            return Err(Refusal::new(format!(
                "{} is not a folder; choose another data folder with --data-dir",
                dir.display()
            )));
        }
        return Ok(());
    }
    std::fs::create_dir_all(dir).map_err(|e| {
        let advice = match e.kind() {
            std::io::ErrorKind::PermissionDenied | std::io::ErrorKind::ReadOnlyFilesystem => {
                "fix the permissions of the folder above it or choose another with --data-dir"
            }
            _ => "choose another with --data-dir",
        };
        Refusal::new(format!(
            "cannot create the data folder {}: {e}; {advice}",
            dir.display()
        ))
    })
}

/// Store errors that are the user's input (unknown or duplicate ids) or a stored row that
/// cannot be used (damaged or hand-edited) become refusals: either way nothing has moved, and
/// the message names the row.
pub fn refuse_user_errors(e: StoreError) -> anyhow::Error {
    match e {
        StoreError::NotFound { .. } | StoreError::Exists { .. } | StoreError::Corrupt { .. } => {
            Refusal::new(e.to_string()).into()
        }
        other => other.into(),
    }
}
