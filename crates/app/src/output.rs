//! Printing a command's result: one JSON document with `--json`, readable lines otherwise.

use std::fs::File;
use std::path::Path;

use serde::Serialize;

use crate::failure::Refusal;

/// Creates the output file `path` that the user named with `option` (`--log`, `--csv`), new,
/// readable by its owner only: a result of a run is health data. A path that exists, whatever
/// it is (the patient database, a device, an earlier result), is refused and left as it is.
/// The folder is created if it is missing.
///
/// # Errors
/// A [`Refusal`] naming the option and the path.
pub fn create_new_file(path: &Path, option: &str) -> Result<File, Refusal> {
    if path.is_dir() {
        return Err(Refusal::new(format!(
            "{option} {} is a folder: name a new file in it",
            path.display()
        )));
    }
    if std::fs::symlink_metadata(path).is_ok() {
        return Err(Refusal::new(format!(
            "{option} {} exists already: nurse-ctl never writes over a file; name a new one",
            path.display()
        )));
    }
    if let Some(folder) = path.parent().filter(|p| !p.as_os_str().is_empty()) {
        std::fs::create_dir_all(folder).map_err(|e| {
            Refusal::new(format!(
                "{option} {}: cannot create its folder {}: {e}; choose another {option}",
                path.display(),
                folder.display()
            ))
        })?;
    }
    nurse_store::folder::create_private(path).map_err(|e| {
        Refusal::new(format!(
            "{option} {}: cannot create it: {e}; choose another {option}",
            path.display()
        ))
    })
}

/// Prints `value` as JSON if `json`, else the text that `human` writes. A reader that has
/// gone (`nurse-ctl ... | head`) is not an error: the result has been produced, and the run
/// behind it already ended the way it ended.
///
/// The text's lines (and tabs) are its own; any other control character in it (an escape sequence in a
/// stored name, a carriage return) is shown escaped, never sent to the terminal. The fields a
/// user typed are escaped whole, newlines included, where `human` puts them in
/// ([`field`]), so that a newline in a name cannot start a row.
pub fn emit<T: Serialize>(
    json: bool,
    value: &T,
    human: impl FnOnce(&T) -> String,
) -> anyhow::Result<()> {
    use std::io::Write as _;
    let text = if json {
        serde_json::to_string_pretty(value)?
    } else {
        human(value)
            .split('\n')
            .map(|line| {
                line.split('\t')
                    .map(crate::failure::escape_controls)
                    .collect::<Vec<_>>()
                    .join("\t")
            })
            .collect::<Vec<_>>()
            .join("\n")
    };
    match writeln!(std::io::stdout().lock(), "{text}") {
        Err(e) if e.kind() == std::io::ErrorKind::BrokenPipe => Ok(()),
        other => Ok(other?),
    }
}

/// A value a user gave (a name, notes, a path), as one field of a human-readable line: its
/// control characters, newlines included, escaped (`failure::escape_controls`).
#[must_use]
pub fn field(value: impl std::fmt::Display) -> String {
    crate::failure::escape_controls(&value.to_string())
}

/// A progress bar on stderr for long work, when stderr is a terminal; hidden otherwise (in
/// scripts and CI), so stdout stays one JSON document either way.
#[must_use]
pub fn progress(total: u64, what: &str) -> indicatif::ProgressBar {
    use std::io::IsTerminal as _;
    if !std::io::stderr().is_terminal() {
        return indicatif::ProgressBar::hidden();
    }
    let bar = indicatif::ProgressBar::new(total);
    if let Ok(style) =
        indicatif::ProgressStyle::with_template("{msg} [{bar:40}] {pos}/{len} ({eta} left)")
    {
        bar.set_style(style.progress_chars("=> "));
    }
    bar.set_message(what.to_owned());
    bar
}
