//! Looking at a database file before anything writes to it: whose it is and which schema it
//! has. A file that is not nurse-ctl's, or that nurse-ctl cannot understand, is refused on a
//! read-only connection and left exactly as found, without even a `-wal` or `-shm` beside it.

use std::path::{Path, PathBuf};
use std::time::Duration;

use rusqlite::{Connection, OpenFlags};

use super::StoreError;
use super::migrations::{APPLICATION_ID, CURRENT_VERSION, schema_at};

/// How long a look waits for another nurse-ctl that holds the file locked.
pub(super) const BUSY_TIMEOUT: Duration = Duration::from_secs(10);

/// One object of a schema, as `sqlite_schema` lists it.
#[derive(Debug, Clone, PartialEq, Eq, PartialOrd, Ord)]
pub(super) struct SchemaObject {
    /// `table`, `index`, `view` or `trigger`.
    pub(super) kind: String,
    /// Its name.
    pub(super) name: String,
    /// The table it belongs to.
    pub(super) table: String,
    /// The statement that made it (none for an index SQLite makes itself).
    pub(super) sql: Option<String>,
}

/// The schema objects of the main database, in a fixed order. SQLite's own tables (those of
/// `ANALYZE`, `AUTOINCREMENT`) are left out: they say nothing about whose file it is.
///
/// # Errors
/// The file is not a database, or SQLite fails.
pub(super) fn schema_of(conn: &Connection) -> Result<Vec<SchemaObject>, StoreError> {
    let mut stmt = conn.prepare(
        "SELECT type, name, tbl_name, sql FROM main.sqlite_schema
         WHERE type != 'table' OR name NOT LIKE 'sqlite\\_%' ESCAPE '\\'
         ORDER BY type, name",
    )?;
    let rows = stmt.query_map([], |r| {
        Ok(SchemaObject {
            kind: r.get(0)?,
            name: r.get(1)?,
            table: r.get(2)?,
            sql: r.get(3)?,
        })
    })?;
    Ok(rows.collect::<Result<_, _>>()?)
}

/// What a file holds, when nurse-ctl may use it.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) enum Found {
    /// Nothing yet (no file, an empty one, or a database without tables): to be migrated.
    Fresh,
    /// A nurse-ctl database at schema `version`, which is this build's or an older one.
    Ours {
        /// Its `user_version`.
        version: usize,
    },
    /// A database of a nurse-ctl from before the application id: version 1, our schema
    /// exactly. It is stamped and used.
    Unmarked,
}

/// Whose the database behind `conn` is, by its header (`application_id`, `user_version`) and
/// its schema compared with what the migrations make. Only reads.
///
/// # Errors
/// [`StoreError::TooNew`], [`StoreError::Foreign`], [`StoreError::BadSchema`], or SQLite's
/// error for a file that is not a database.
pub(super) fn inspect(conn: &Connection) -> Result<Found, StoreError> {
    let app: i32 = conn.query_row("PRAGMA main.application_id", [], |r| r.get(0))?;
    let version: i64 = conn.query_row("PRAGMA main.user_version", [], |r| r.get(0))?;
    let schema = schema_of(conn)?;
    match app {
        APPLICATION_ID => {
            if version > CURRENT_VERSION {
                return Err(StoreError::TooNew {
                    found: version,
                    known: CURRENT_VERSION,
                });
            }
            let Ok(v) = usize::try_from(version) else {
                return Err(StoreError::BadSchema(format!(
                    "schema version {version} is not one nurse-ctl writes (0 to {CURRENT_VERSION})"
                )));
            };
            let expected = schema_at(v)?;
            if schema != expected {
                return Err(StoreError::BadSchema(format!(
                    "its tables are not those of nurse-ctl schema version {v} ({})",
                    difference(&schema, &expected)
                )));
            }
            Ok(Found::Ours { version: v })
        }
        0 if version == 0 && schema.is_empty() => Ok(Found::Fresh),
        0 if version == 1 && schema == schema_at(1)? => Ok(Found::Unmarked),
        0 => Err(StoreError::Foreign(unmarked(version, &schema))),
        other => Err(StoreError::Foreign(format!(
            "its header says it belongs to another program (application_id {other:#010x}; \
             nurse-ctl's is {APPLICATION_ID:#010x})"
        ))),
    }
}

/// Why a file without the nurse-ctl mark is not taken for an older nurse-ctl's.
fn unmarked(version: i64, schema: &[SchemaObject]) -> String {
    let tables: Vec<&str> = schema
        .iter()
        .filter(|o| o.kind == "table")
        .map(|o| o.name.as_str())
        .collect();
    let what = if tables.is_empty() {
        format!("schema version {version} and no tables")
    } else {
        format!(
            "schema version {version} and tables ({}) unlike those nurse-ctl makes",
            list(&tables)
        )
    };
    format!("it has no nurse-ctl mark (application_id 0), {what}")
}

/// What differs between a file's schema and the expected one, by object name.
fn difference(found: &[SchemaObject], expected: &[SchemaObject]) -> String {
    // SQLite's own indexes follow their tables; naming them would only add noise.
    let names = |s: &[SchemaObject]| -> Vec<String> {
        s.iter()
            .filter(|o| !o.name.starts_with("sqlite_"))
            .map(|o| o.name.clone())
            .collect()
    };
    let (have, want) = (names(found), names(expected));
    let missing: Vec<&str> = want
        .iter()
        .filter(|n| !have.contains(n))
        .map(String::as_str)
        .collect();
    let extra: Vec<&str> = have
        .iter()
        .filter(|n| !want.contains(n))
        .map(String::as_str)
        .collect();
    let changed: Vec<&str> = found
        .iter()
        .filter(|o| !o.name.starts_with("sqlite_"))
        .filter(|o| expected.iter().any(|e| e.name == o.name && e != *o))
        .map(|o| o.name.as_str())
        .collect();
    [("missing", missing), ("extra", extra), ("changed", changed)]
        .into_iter()
        .filter(|(_, names)| !names.is_empty())
        .map(|(label, names)| format!("{label}: {}", list(&names)))
        .collect::<Vec<_>>()
        .join("; ")
}

/// Up to five names, then how many more.
fn list(names: &[&str]) -> String {
    const SHOWN: usize = 5;
    let mut s = names
        .iter()
        .take(SHOWN)
        .copied()
        .collect::<Vec<_>>()
        .join(", ");
    if names.len() > SHOWN {
        s.push_str(&format!(" and {} more", names.len() - SHOWN));
    }
    s
}

/// Looks at the file at `path` on a read-only connection, before any connection that could
/// write opens it: a file nurse-ctl must not use is refused here, unchanged. No file or an
/// empty one is [`Found::Fresh`] (it is created and migrated next). A file that is nurse-ctl's
/// is also checked whole (`PRAGMA quick_check`): a damaged one is refused rather than written
/// to, which could spread the damage.
///
/// A database in WAL mode without its `-wal` file is read with SQLite's `immutable` flag: a
/// plain read-only connection would leave a `-wal` and a `-shm` beside it. With no `-wal` the
/// main file holds everything; should it change during the look (another nurse-ctl starting
/// on it), a refusal is confirmed by a second, ordinary read-only look.
///
/// # Errors
/// As [`inspect`], [`StoreError::Damaged`] for a file SQLite cannot read or that fails the
/// check, and [`StoreError::NotAFile`] for a folder or a device in its place.
pub(super) fn look(path: &Path) -> Result<Found, StoreError> {
    let meta = match std::fs::metadata(path) {
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(Found::Fresh),
        Err(e) => return Err(StoreError::Io(e)),
        Ok(meta) => meta,
    };
    if !meta.is_file() {
        return Err(StoreError::NotAFile);
    }
    if meta.len() == 0 {
        return Ok(Found::Fresh);
    }
    let stamp = |m: &std::fs::Metadata| (m.len(), m.modified().ok());
    let before = stamp(&meta);
    let immutable = in_wal_mode(path) && !sidecar(path, "-wal").exists();
    let verdict = examine(path, immutable);
    if verdict.is_ok() || !immutable {
        return verdict;
    }
    let unchanged = std::fs::metadata(path).is_ok_and(|m| stamp(&m) == before)
        && !sidecar(path, "-wal").exists();
    if unchanged {
        verdict
    } else {
        examine(path, false)
    }
}

/// [`inspect`] and [`intact`] on a read-only connection, SQLite's own "malformed" and "not a
/// database" as [`StoreError::Damaged`].
fn examine(path: &Path, immutable: bool) -> Result<Found, StoreError> {
    let verdict = read_only(path, immutable).and_then(|conn| {
        let found = inspect(&conn)?;
        if found != Found::Fresh {
            intact(&conn)?;
        }
        Ok(found)
    });
    verdict.map_err(unreadable_is_damage)
}

/// SQLite's "database disk image is malformed" and "file is not a database" as
/// [`StoreError::Damaged`]: the file is there, but not as a database can be.
pub(super) fn unreadable_is_damage(e: StoreError) -> StoreError {
    use rusqlite::ErrorCode::{DatabaseCorrupt, NotADatabase};
    match e {
        StoreError::Sql(e)
            if matches!(e.sqlite_error_code(), Some(DatabaseCorrupt | NotADatabase)) =>
        {
            StoreError::Damaged(format!("SQLite cannot read it ({e})"))
        }
        other => other,
    }
}

/// `PRAGMA quick_check`: every page, every record's format, every index's order; what it
/// leaves out (that index entries match their rows) needs a full `integrity_check`, which
/// reads the file several times over.
///
/// # Errors
/// [`StoreError::Damaged`] with the first problem found and how many more there are.
pub(super) fn intact(conn: &Connection) -> Result<(), StoreError> {
    let mut stmt = conn.prepare("PRAGMA main.quick_check")?;
    let problems: Vec<String> = stmt
        .query_map([], |r| r.get(0))?
        .collect::<Result<_, _>>()?;
    match problems.as_slice() {
        [ok] if ok == "ok" => Ok(()),
        [] => Err(StoreError::Damaged(
            "quick_check gave no verdict".to_owned(),
        )),
        [first, rest @ ..] => Err(StoreError::Damaged(format!(
            "quick_check found {first}{}",
            if rest.is_empty() {
                String::new()
            } else {
                format!(" and {} more problems", rest.len())
            }
        ))),
    }
}

/// A read-only connection to `path`, immutable if asked (see [`look`]).
pub(super) fn read_only(path: &Path, immutable: bool) -> Result<Connection, StoreError> {
    let flags = OpenFlags::SQLITE_OPEN_READ_ONLY | OpenFlags::SQLITE_OPEN_NO_MUTEX;
    let conn = if immutable {
        Connection::open_with_flags(
            format!("file:{}?mode=ro&immutable=1", uri_path(path)),
            flags | OpenFlags::SQLITE_OPEN_URI,
        )?
    } else {
        Connection::open_with_flags(path, flags)?
    };
    conn.busy_timeout(BUSY_TIMEOUT)?;
    Ok(conn)
}

/// Whether the header says WAL mode (file format versions 2 at bytes 18 and 19).
fn in_wal_mode(path: &Path) -> bool {
    use std::io::Read as _;
    let mut header = [0u8; 20];
    std::fs::File::open(path)
        .and_then(|mut f| f.read_exact(&mut header))
        .is_ok_and(|()| header.starts_with(b"SQLite format 3\0") && header[18] == 2)
}

/// `path` with `suffix` appended to its file name, as SQLite names its `-wal` and `-shm`.
pub(super) fn sidecar(path: &Path, suffix: &str) -> PathBuf {
    let mut name = path.as_os_str().to_owned();
    name.push(suffix);
    PathBuf::from(name)
}

/// `path` escaped for a `file:` URI: every byte but letters, digits and `/-._~` as `%HH`.
fn uri_path(path: &Path) -> String {
    let mut out = String::new();
    for &b in path.as_os_str().as_encoded_bytes() {
        if b.is_ascii_alphanumeric() || b"/-._~".contains(&b) {
            out.push(char::from(b));
        } else {
            out.push_str(&format!("%{b:02X}"));
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn uri_paths_escape_what_a_uri_would_read() {
        assert_eq!(
            uri_path(Path::new("/tmp/a b/x?y#z%")),
            "/tmp/a%20b/x%3Fy%23z%25"
        );
    }

    /// A file with our mark whose version is negative, or whose tables differ from what its
    /// version has, is refused saying which (before, `-1` was taken for a new file and
    /// migrated over whatever it held).
    #[test]
    fn a_marked_file_with_an_odd_version_or_schema_is_refused() {
        let conn = Connection::open_in_memory().unwrap();
        conn.pragma_update(None, "application_id", APPLICATION_ID)
            .unwrap();
        conn.pragma_update(None, "user_version", -1).unwrap();
        let err = inspect(&conn).unwrap_err().to_string();
        assert!(err.contains("schema version -1"), "{err}");
        conn.pragma_update(None, "user_version", 1).unwrap();
        conn.execute_batch("CREATE TABLE patients (id TEXT)")
            .unwrap();
        let err = inspect(&conn).unwrap_err().to_string();
        assert!(
            err.contains("missing: ") && err.contains("changed: patients"),
            "{err}"
        );
    }

    #[test]
    fn an_empty_unmarked_database_is_fresh_and_one_with_tables_is_foreign() {
        let conn = Connection::open_in_memory().unwrap();
        assert_eq!(inspect(&conn).unwrap(), Found::Fresh);
        conn.execute_batch("CREATE TABLE photos (id INTEGER)")
            .unwrap();
        let err = inspect(&conn).unwrap_err().to_string();
        assert!(err.contains("tables (photos)"), "{err}");
    }
}
