//! Telling a folder or a file that cannot be written from a database that is broken: SQLite
//! says only "unable to open database file" or "attempt to write a readonly database".

use std::io::ErrorKind;
use std::path::Path;

use super::StoreError;

/// Whether an I/O error means "not allowed to write here" (permission bits, a read-only
/// mount).
fn denied(e: &std::io::Error) -> bool {
    matches!(
        e.kind(),
        ErrorKind::PermissionDenied | ErrorKind::ReadOnlyFilesystem
    )
}

/// Whether a SQLite error can be a folder or a file nurse-ctl may not write (or read).
pub(super) fn may_be_permissions(e: &StoreError) -> bool {
    use rusqlite::ErrorCode::{CannotOpen, PermissionDenied, ReadOnly, SystemIoFailure};
    match e {
        StoreError::Sql(e) => matches!(
            e.sqlite_error_code(),
            Some(CannotOpen | PermissionDenied | ReadOnly | SystemIoFailure)
        ),
        StoreError::Io(e) => denied(e),
        _ => false,
    }
}

/// Why the database at `file` cannot be used, if it is the folder or the file that may not be
/// written or read. Only called once SQLite has failed (or opened the file read-only): the
/// folder is tried by creating and removing a probe file in it, the file by opening it for
/// writing without changing it.
pub(super) fn diagnose(file: &Path) -> Option<StoreError> {
    let folder = file.parent().filter(|p| !p.as_os_str().is_empty())?;
    let probe = folder.join(format!(".nurse-write-probe-{}", std::process::id()));
    match std::fs::OpenOptions::new()
        .write(true)
        .create_new(true)
        .open(&probe)
    {
        Ok(_) => {
            let _ = std::fs::remove_file(&probe);
        }
        Err(e) if denied(&e) => {
            return Some(StoreError::FolderNotWritable {
                folder: folder.to_owned(),
                reason: e.to_string(),
            });
        }
        Err(_) => {}
    }
    let opened = match std::fs::metadata(file) {
        Ok(_) => std::fs::OpenOptions::new().write(true).open(file).map(drop),
        Err(_) => return None,
    };
    match opened.and_then(|()| std::fs::File::open(file).map(drop)) {
        Err(e) if denied(&e) => Some(StoreError::FileNotUsable {
            reason: e.to_string(),
        }),
        _ => None,
    }
}

/// `e`, or the folder or file permission behind it.
pub(super) fn explain(file: &Path, e: StoreError) -> StoreError {
    if may_be_permissions(&e) {
        diagnose(file).unwrap_or(e)
    } else {
        e
    }
}
