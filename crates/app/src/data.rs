//! The data folder: the patient database and one MCAP log per run.

use std::path::{Path, PathBuf};

use crate::Context;
use crate::context::env_is_blank;
use crate::failure::Refusal;
use nurse_store::folder::{self, FolderError};
use serde::Serialize;

use nurse_store::{BackupCopy, Erased, Exported, Restored, Store, StoreError, backup};

/// File name of the database inside the data folder.
pub const DATABASE_FILE: &str = "nurse.sqlite3";

/// The data folder: `--data-dir` (or `NURSE_DATA_DIR`), else `$XDG_DATA_HOME/nurse`, else
/// `~/.local/share/nurse`, else `./nurse-data` when there is no home at all. A relative
/// `XDG_DATA_HOME` is ignored, as the XDG Base Directory specification says: it would put the
/// patients' data under whatever folder the command happened to be started in.
#[must_use]
pub fn data_dir(global: &Context) -> PathBuf {
    if let Some(dir) = &global.data_dir {
        return dir.clone();
    }
    let from_env = |name| {
        std::env::var_os(name)
            .filter(|v| !v.is_empty())
            .map(PathBuf::from)
    };
    from_env("XDG_DATA_HOME")
        .filter(|d| d.is_absolute())
        .map(|d| d.join("nurse"))
        .or_else(|| from_env("HOME").map(|h| h.join(".local/share/nurse")))
        .unwrap_or_else(|| PathBuf::from("nurse-data"))
}

/// The environment variable that names the data folder when `--data-dir` is not given.
pub const DATA_DIR_ENV: &str = "NURSE_DATA_DIR";

/// The refusal of a [`DATA_DIR_ENV`] that is set but empty (or only white space), when no
/// `--data-dir` overrides it, and of a `--data-dir` of only white space. Falling back to the
/// default folder would put the patients' data where the user did not ask, and taking it as
/// given would make a folder named " "; the command line parser would call an empty variable
/// a missing `--data-dir` value, which the user did not type.
#[must_use]
pub fn empty_data_dir_env(global: &Context) -> Option<Refusal> {
    match &global.data_dir {
        Some(dir) if dir.as_os_str().to_string_lossy().trim().is_empty() => {
            Some(Refusal::new(format!(
                "--data-dir '{}' is only white space; name a data folder",
                dir.display()
            )))
        }
        Some(_) => None,
        None => env_is_blank(DATA_DIR_ENV).then(|| {
            Refusal::new(format!(
                "{DATA_DIR_ENV} is set but empty; name a data folder in it (or with \
                 --data-dir), or unset it to use the default folder"
            ))
        }),
    }
}

/// Opens (creating the folder and the file if needed) the database in the data folder.
///
/// Every command opens the store before it moves anything, so a folder or a file that is
/// wrong (not a folder, another account's, not writable, not a database, another program's,
/// damaged, written by a newer nurse-ctl) is refused input, exit status 2, with what to do
/// about it; the file itself is left as found. A folder or database open to other accounts is
/// made the owner's alone, said in one line on stderr.
///
/// # Errors
/// A [`Refusal`]: the folder cannot be created or the database cannot be opened.
pub fn open_store(global: &Context) -> anyhow::Result<Store> {
    let dir = data_dir(global);
    let mut tightened = prepare_folder(&dir)?;
    let path = dir.join(DATABASE_FILE);
    let store = Store::open(&path).map_err(|e| refuse_store(&dir, &path, &e))?;
    tightened.extend_from_slice(store.tightened());
    if let Some(line) = folder::notice(&tightened) {
        eprintln!("notice: {line}");
    }
    Ok(store)
}

/// The store of one command, opened (and checked) at its first use and kept from then on: a
/// command whose steps each read or write it (`exercise run --patient` with VARONE and a
/// clinic: the patient's levels, the prescription, the session, the sync after it) opens it
/// once, and each step opens it where it did before, so a store that is wrong is refused at
/// the same point as ever.
pub struct CommandStore<'a> {
    ctx: &'a Context,
    store: std::cell::OnceCell<Store>,
}

impl<'a> CommandStore<'a> {
    /// The store of `ctx`'s data folder, not opened yet.
    #[must_use]
    pub fn new(ctx: &'a Context) -> Self {
        Self {
            ctx,
            store: std::cell::OnceCell::new(),
        }
    }

    /// The store, opened with [`open_store`] the first time.
    ///
    /// # Errors
    /// As [`open_store`] (and again at the next call: a store that could not be opened is not
    /// kept).
    pub fn get(&self) -> anyhow::Result<&Store> {
        if let Some(store) = self.store.get() {
            return Ok(store);
        }
        let store = open_store(self.ctx)?;
        Ok(self.store.get_or_init(|| store))
    }
}

/// The refusal of a database that cannot be opened: why, and what to do. For a damaged one,
/// the newest backup it could be restored from.
fn refuse_store(dir: &Path, path: &Path, e: &StoreError) -> anyhow::Error {
    let message = match e {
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
        StoreError::Damaged(_) | StoreError::BadSchema(_) | StoreError::Corrupt { .. } => {
            let restore = match backup::newest_usable_backup(dir) {
                Some(b) => format!(
                    "restore the newest backup, taken {}: nurse-ctl restore '{}'",
                    b.taken_at,
                    b.file.display()
                ),
                None => "no backup of it is known: move it aside or choose another folder with \
                         --data-dir"
                    .to_owned(),
            };
            format!(
                "cannot open the database {}: {e}; it is left as it is: {restore}",
                path.display()
            )
        }
        _ => format!(
            "cannot open the database {}: {e}; it is left as it is: move it aside or choose \
             another folder with --data-dir",
            path.display()
        ),
    };
    Refusal::new(message).into()
}

/// Creates the data folder if it is missing (0700), refuses one that cannot be made or is
/// another account's, and makes one open to other accounts the owner's alone; returns what
/// it tightened.
///
/// # Errors
/// A [`Refusal`] with the reason and what to do.
pub fn prepare_folder(dir: &Path) -> Result<Vec<folder::Tightened>, Refusal> {
    folder::prepare(dir).map_err(|e| {
        let advice = match &e {
            FolderError::NotAFolder(_) => "choose another data folder with --data-dir",
            FolderError::OwnedByAnother { .. } => {
                "use a folder of your own with --data-dir, or ask its owner to hand it over"
            }
            FolderError::Create { source, .. }
                if matches!(
                    source.kind(),
                    std::io::ErrorKind::PermissionDenied | std::io::ErrorKind::ReadOnlyFilesystem
                ) =>
            {
                "fix the permissions of the folder above it or choose another with --data-dir"
            }
            FolderError::Create { .. } => "choose another with --data-dir",
            FolderError::Tighten { .. } => {
                "fix its permissions (chmod go= on it) or choose another folder with --data-dir"
            }
        };
        Refusal::new(format!("{e}; {advice}"))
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

/// What `backup` did: the copy of the database, and the run logs beside it, which the copy
/// names (each session row holds its log's path) and, when asked, copied into a folder.
#[derive(Debug, Clone, Serialize)]
pub struct BackupReport {
    /// The copy.
    #[serde(flatten)]
    pub copy: BackupCopy,
    /// The folder of the run logs, to be backed up with it.
    pub logs_folder: PathBuf,
    /// Log files in it.
    pub logs: usize,
    /// Their size, bytes.
    pub logs_bytes: u64,
    /// The folder the logs were copied into (`FILE.logs`), if asked.
    pub logs_copied_to: Option<PathBuf>,
}

/// The folder `backup FILE --with-logs` copies the run logs into: `FILE.logs`.
#[must_use]
pub fn backup_logs_folder(dest: &Path) -> PathBuf {
    let mut name = dest.as_os_str().to_owned();
    name.push(".logs");
    PathBuf::from(name)
}

/// `path` as it would be reached: the nearest part of it that exists, with its symbolic links
/// followed, and the rest appended. Two paths that name one place resolve alike, whether it
/// exists yet or not.
fn resolved(path: &Path) -> PathBuf {
    let absolute = std::path::absolute(path).unwrap_or_else(|_| path.to_owned());
    let mut rest = Vec::new();
    let mut at = absolute.as_path();
    loop {
        if let Ok(real) = at.canonicalize() {
            return rest.iter().rev().fold(real, |p, part| p.join(part));
        }
        match (at.parent(), at.file_name()) {
            (Some(parent), Some(name)) => {
                rest.push(name.to_owned());
                at = parent;
            }
            _ => return absolute,
        }
    }
}

/// Whether `path` is inside the data folder `dir` (or is it), once both are resolved: the
/// nearest existing part of each, symbolic links followed.
#[must_use]
pub fn is_inside(dir: &Path, path: &Path) -> bool {
    resolved(path).starts_with(resolved(dir))
}

/// Refuses an output that `option` would write inside the data folder (`backup FILE` and its
/// `FILE.logs`, `patient export --out`): the folder's own files have meanings there (a file
/// named `nurse.sqlite3-journal` is deleted by the next command as SQLite's hot journal,
/// `ESTOP` and `run.reserve` are rewritten by every run), and a copy kept beside the
/// original is no backup.
///
/// # Errors
/// The [`Refusal`], naming the path and the folder.
pub fn refuse_output_in_data_folder(
    global: &Context,
    path: &Path,
    option: &str,
) -> Result<(), Refusal> {
    let dir = data_dir(global);
    if !is_inside(&dir, path) {
        return Ok(());
    }
    Err(Refusal::new(format!(
        "{option} {} is inside the data folder {}, whose files nurse-ctl itself writes and \
         removes: choose a place outside it",
        crate::output::field(path.display()),
        crate::output::field(dir.display())
    )))
}

/// The data folder's own files, by name: the database and SQLite's files beside it, the run
/// lock and reserve, the emergency stop, the backup journal.
fn own_file(name: &str) -> bool {
    let sqlite = ["", "-wal", "-shm", "-journal"]
        .iter()
        .any(|suffix| name == format!("{DATABASE_FILE}{suffix}"));
    sqlite
        || [
            crate::lock::RUN_LOCK_FILE,
            crate::lock::RESERVE_FILE,
            crate::stop::ESTOP_FILE,
            backup::JOURNAL_FILE,
        ]
        .contains(&name)
}

/// Refuses to restore from one of the data folder's own files or logs (the live database,
/// its journal, the run lock...): opening one as a backup could change it. A backup kept
/// inside the folder (`nurse.sqlite3.before-restore-SECONDS`, or one an older nurse-ctl
/// wrote there) may be restored.
///
/// # Errors
/// The [`Refusal`], naming the file.
fn refuse_restore_of_own_file(dir: &Path, from: &Path) -> Result<(), Refusal> {
    let (dir, from) = (resolved(dir), resolved(from));
    let Ok(inner) = from.strip_prefix(&dir) else {
        return Ok(());
    };
    let own = inner.starts_with(folder::LOGS_FOLDER)
        || inner.as_os_str().is_empty()
        || inner.to_str().is_some_and(own_file);
    if !own {
        return Ok(());
    }
    Err(Refusal::new(format!(
        "{} is the data folder's own, not a backup: name a file nurse-ctl backup wrote",
        crate::output::field(from.display())
    )))
}

/// Writes a consistent copy of the store to the new file `dest`, while a run may be writing
/// to it; with `with_logs`, also copies the run logs into the new folder
/// [`backup_logs_folder`] (a log still being written is copied as far as it is written).
///
/// # Errors
/// A [`Refusal`] for a `dest` (or logs folder) that exists or cannot be written; the store's
/// refusals.
pub fn backup_store(
    global: &Context,
    dest: &Path,
    with_logs: bool,
) -> anyhow::Result<BackupReport> {
    refuse_output_in_data_folder(global, dest, "backup")?;
    let logs_dest = backup_logs_folder(dest);
    if with_logs {
        refuse_output_in_data_folder(global, &logs_dest, "backup --with-logs")?;
    }
    let store = open_store(global)?;
    if dest.is_dir() {
        return Err(Refusal::new(format!(
            "{} is a folder: name a new file in it for the backup",
            dest.display()
        ))
        .into());
    }
    if with_logs && std::fs::symlink_metadata(&logs_dest).is_ok() {
        return Err(Refusal::new(format!(
            "{} exists already: nurse-ctl never writes over a file; name a new backup",
            logs_dest.display()
        ))
        .into());
    }
    let copy = store.backup_to(dest).map_err(|e| match e {
        StoreError::Exists { .. } => Refusal::new(format!(
            "{} exists already: nurse-ctl never writes over a file; name a new one",
            dest.display()
        )),
        other => Refusal::new(format!(
            "cannot write the backup {}: {other}; choose another place for it",
            dest.display()
        )),
    })?;
    let logs_folder = data_dir(global).join(folder::LOGS_FOLDER);
    let (mut logs, mut logs_bytes) = (0, 0);
    for entry in std::fs::read_dir(&logs_folder)
        .into_iter()
        .flatten()
        .flatten()
    {
        if let Some(meta) = entry.metadata().ok().filter(std::fs::Metadata::is_file) {
            logs += 1;
            logs_bytes += meta.len();
        }
    }
    let logs_copied_to = if with_logs {
        copy_logs(&logs_folder, &logs_dest).map_err(|e| {
            Refusal::new(format!(
                "the database was backed up to {}, but the logs could not be copied into {}: \
                 {e}; free some space and back up again with a new name",
                dest.display(),
                logs_dest.display()
            ))
        })?;
        Some(logs_dest)
    } else {
        None
    };
    Ok(BackupReport {
        copy,
        logs_folder,
        logs,
        logs_bytes,
        logs_copied_to,
    })
}

/// Copies every file of `from` into the new folder `to` (0700, files 0600), synced.
fn copy_logs(from: &Path, to: &Path) -> std::io::Result<()> {
    folder::create_private_folder(to)?;
    for entry in std::fs::read_dir(from).into_iter().flatten().flatten() {
        if !entry.file_type().is_ok_and(|t| t.is_file()) {
            continue;
        }
        let mut out = nurse_store::folder::create_private(&to.join(entry.file_name()))?;
        std::io::copy(&mut std::fs::File::open(entry.path())?, &mut out)?;
        out.sync_all()?;
    }
    std::fs::File::open(to)?.sync_all()
}

/// Replaces the store with the backup `from`, holding the run lock so that no run writes
/// meanwhile, and opens the result (which brings an older schema up to date).
///
/// # Errors
/// A [`Refusal`] for a file that is not a backup of this store's schema (or a newer one), a
/// store in use, a run under way; the old store is then left as it was.
pub fn restore_store(global: &Context, from: &Path) -> anyhow::Result<Restored> {
    let dir = data_dir(global);
    refuse_restore_of_own_file(&dir, from)?;
    prepare_folder(&dir)?;
    let _lock = crate::lock::RunLock::acquire(&dir)?;
    let path = dir.join(DATABASE_FILE);
    let restored = backup::restore(&path, from).map_err(|e| match e {
        StoreError::NotABackup { .. } | StoreError::InUse(_) => Refusal::new(e.to_string()),
        StoreError::TooNew { .. } => Refusal::new(format!("{}: {e}", from.display())),
        other => Refusal::new(format!(
            "cannot restore {}: {other}; the store is left as it was",
            from.display()
        )),
    })?;
    Store::open(&path).map_err(|e| refuse_store(&dir, &path, &e))?;
    Ok(restored)
}

/// Erases patient `id` (see [`Store::erase_patient`]), holding the run lock so that no run of
/// theirs is under way.
///
/// # Errors
/// A [`Refusal`] for an unknown patient or a run under way; the store's refusals.
pub fn erase_patient(global: &Context, id: &str) -> anyhow::Result<Erased> {
    let store = open_store(global)?;
    let _lock = crate::lock::RunLock::acquire(&data_dir(global))?;
    store.erase_patient(id).map_err(refuse_user_errors)
}

/// Exports patient `id` into the new folder `out` (see [`Store::export_patient`]).
///
/// # Errors
/// A [`Refusal`] for an unknown patient or an `out` that exists; the store's refusals.
pub fn export_patient(global: &Context, id: &str, out: &Path) -> anyhow::Result<Exported> {
    refuse_output_in_data_folder(global, out, "--out")?;
    let store = open_store(global)?;
    store.export_patient(id, out).map_err(|e| match e {
        StoreError::Exists { .. } => Refusal::new(format!(
            "--out {} exists already: name a new folder for the export",
            out.display()
        ))
        .into(),
        StoreError::Io(io) => Refusal::new(format!(
            "cannot write the export into {}: {io}; choose another --out",
            out.display()
        ))
        .into(),
        other => refuse_user_errors(other),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_command_store_opens_once_and_keeps_no_store_that_failed() {
        let dir = std::env::temp_dir().join(format!("nurse-command-store-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        // A file where the data folder should be: refused, and refused again at the next use.
        std::fs::write(&dir, "not a folder").unwrap();
        let ctx = Context::simulated(dir.clone(), None);
        let store = CommandStore::new(&ctx);
        assert!(store.get().is_err());
        std::fs::remove_file(&dir).unwrap();
        // Mended, the next use opens it; every use after that is the same connection.
        let first: *const Store = store.get().unwrap();
        let second: *const Store = store.get().unwrap();
        assert_eq!(first, second);
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
