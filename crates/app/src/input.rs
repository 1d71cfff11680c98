//! Files the user names (`--config FILE`, `varone assess FILE`): read only when they are
//! regular files, and never beyond a bound.
//!
//! A path may name something that is not a file at all: `/dev/zero` never ends, a FIFO with no
//! writer blocks the `open` itself, a terminal waits for typing. So the file's metadata is
//! looked at before it is opened (following symbolic links, so a link to a regular file is
//! fine), anything but a regular file is refused, so is a file larger than the bound, and the
//! read itself stops one byte past the bound in case the file grows in between.

use std::fs::FileType;
use std::io::Read as _;
use std::path::Path;

use crate::failure::Refusal;

/// The contents of the regular file `path`, at most `limit_bytes` long. `what` names the file
/// in a refusal ("configuration", "IMU stream").
///
/// # Errors
/// A [`Refusal`] naming `what` and the path when the file does not exist or cannot be read, is
/// not a regular file (a folder, a FIFO, a device, a socket), or is longer than `limit_bytes`.
pub fn read_user_file(path: &Path, what: &str, limit_bytes: u64) -> Result<Vec<u8>, Refusal> {
    let shown = path.display();
    let cannot = |e: std::io::Error| Refusal::new(format!("cannot read {what} {shown}: {e}"));
    // `metadata` follows symbolic links and, unlike `open`, never blocks on a FIFO.
    let meta = std::fs::metadata(path).map_err(cannot)?;
    refuse_unless_regular(path, what, meta.file_type(), meta.len(), limit_bytes)?;
    let file = std::fs::File::open(path).map_err(cannot)?;
    // The path may have been swapped for something else between the two looks.
    let opened = file.metadata().map_err(cannot)?;
    refuse_unless_regular(path, what, opened.file_type(), opened.len(), limit_bytes)?;
    let mut bytes = Vec::new();
    file.take(limit_bytes.saturating_add(1))
        .read_to_end(&mut bytes)
        .map_err(cannot)?;
    if bytes.len() as u64 > limit_bytes {
        return Err(too_large(path, what, bytes.len() as u64, limit_bytes));
    }
    Ok(bytes)
}

/// Refuses what is not a regular file, or is one longer than `limit_bytes`.
fn refuse_unless_regular(
    path: &Path,
    what: &str,
    kind: FileType,
    len_bytes: u64,
    limit_bytes: u64,
) -> Result<(), Refusal> {
    if !kind.is_file() {
        return Err(Refusal::new(format!(
            "{what} {} is {}, not a regular file: name a file",
            path.display(),
            kind_name(kind)
        )));
    }
    if len_bytes > limit_bytes {
        return Err(too_large(path, what, len_bytes, limit_bytes));
    }
    Ok(())
}

fn too_large(path: &Path, what: &str, len_bytes: u64, limit_bytes: u64) -> Refusal {
    Refusal::new(format!(
        "{what} {} is {len_bytes} bytes, above the {limit_bytes} bytes such a file may hold: \
         name the right file",
        path.display()
    ))
}

/// What a non-regular file is, for the refusal.
fn kind_name(kind: FileType) -> &'static str {
    #[cfg(unix)]
    {
        use std::os::unix::fs::FileTypeExt as _;
        if kind.is_fifo() {
            return "a FIFO";
        }
        if kind.is_char_device() {
            return "a character device";
        }
        if kind.is_block_device() {
            return "a block device";
        }
        if kind.is_socket() {
            return "a socket";
        }
    }
    if kind.is_dir() {
        "a folder"
    } else {
        "not a file"
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nurse_store::folder::MIB;

    fn scratch(name: &str) -> std::path::PathBuf {
        let dir = std::env::temp_dir().join(format!("nurse-input-{name}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap();
        dir
    }

    /// A regular file within the bound is read whole, also through a symbolic link; one byte
    /// over the bound is refused, naming its size and the bound.
    #[test]
    fn a_regular_file_is_read_up_to_the_bound() {
        let dir = scratch("bound");
        let file = dir.join("f.txt");
        std::fs::write(&file, b"0123456789").unwrap();
        assert_eq!(
            read_user_file(&file, "test file", 10).unwrap(),
            b"0123456789"
        );
        #[cfg(unix)]
        {
            let link = dir.join("link.txt");
            std::os::unix::fs::symlink(&file, &link).unwrap();
            assert_eq!(
                read_user_file(&link, "test file", 10).unwrap(),
                b"0123456789"
            );
        }
        let err = read_user_file(&file, "test file", 9).unwrap_err().message;
        assert!(err.contains("is 10 bytes, above the 9 bytes"), "{err}");
        let _ = std::fs::remove_dir_all(&dir);
    }

    /// Before this helper `/dev/zero` was read until memory ran out; it is refused as a
    /// device without being read.
    #[cfg(unix)]
    #[test]
    fn a_device_is_refused_unread() {
        let err = read_user_file(Path::new("/dev/zero"), "test file", MIB)
            .unwrap_err()
            .message;
        assert!(
            err.contains("/dev/zero is a character device, not a regular file"),
            "{err}"
        );
    }

    /// A folder and a missing file are refused, naming what was asked for.
    #[test]
    fn a_folder_or_nothing_is_refused() {
        let dir = scratch("folder");
        let err = read_user_file(&dir, "test file", MIB).unwrap_err().message;
        assert!(err.contains("is a folder, not a regular file"), "{err}");
        let err = read_user_file(&dir.join("missing"), "test file", MIB)
            .unwrap_err()
            .message;
        assert!(err.starts_with("cannot read test file "), "{err}");
        let _ = std::fs::remove_dir_all(&dir);
    }
}
