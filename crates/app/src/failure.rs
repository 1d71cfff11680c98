//! How `nurse-ctl` ends when something goes wrong: one line on stderr and the exit status of
//! `docs/cli.md` (1 a fault after a safe stop, 2 input refused before anything moved).

use std::process::ExitCode;

/// Input that cannot be carried out. Nothing has moved; the exit status is 2.
#[derive(Debug)]
pub struct Refusal {
    /// The one line shown to the user.
    pub message: String,
    /// For a point out of reach, the name of the limit it breaks (see
    /// `nurse_kinematics::Unreachable::limit_name`).
    pub limit: Option<&'static str>,
}

impl Refusal {
    /// A refusal with no particular limit.
    pub fn new(message: impl Into<String>) -> Self {
        Self {
            message: message.into(),
            limit: None,
        }
    }

    /// A refusal of a target that breaks `limit`.
    pub fn limit(message: impl Into<String>, limit: &'static str) -> Self {
        Self {
            message: message.into(),
            limit: Some(limit),
        }
    }
}

impl std::fmt::Display for Refusal {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.message)
    }
}

impl std::error::Error for Refusal {}

/// A run that stopped on a fault, emergency stop or safety trip, after the motors were
/// brought to a safe stop. The exit status is 1.
#[derive(Debug)]
pub struct Fault(pub String);

impl std::fmt::Display for Fault {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "stopped: {}", self.0)
    }
}

impl std::error::Error for Fault {}

/// A clinic error as the exit statuses see it: a refusal (exit 2) for what was refused with
/// nothing written, a fault (exit 1) otherwise (`clinic ...`, the interface's clinic view).
#[cfg(feature = "clinic")]
pub fn from_clinic(err: nurse_clinic::ClinicError) -> anyhow::Error {
    if err.is_refusal() {
        Refusal::new(err.to_string()).into()
    } else {
        err.into()
    }
}

/// The exit status of input refused before anything moved.
pub const REFUSED: u8 = 2;
/// The exit status of a run stopped on a fault.
pub const FAULT: u8 = 1;

/// Prints `err` as one line and picks the exit status. With `--json` a refusal is also printed
/// on stdout as `{"error": ..., "limit": ...}` for scripts.
pub fn report(err: &anyhow::Error, json: bool) -> ExitCode {
    let line = one_line(&format!("{err:#}"));
    eprintln!("error: {line}");
    if let Some(refusal) = err.downcast_ref::<Refusal>() {
        if json {
            let doc = serde_json::json!({ "error": line, "limit": refusal.limit });
            println!("{doc}");
        }
        ExitCode::from(REFUSED)
    } else {
        ExitCode::from(FAULT)
    }
}

/// Joins a possibly multi-line message into one line. Other control characters (a name typed
/// with an escape sequence or a NUL in it) are shown escaped ([`escape_controls`]), so that
/// the line stays one line on the terminal and in a log, and names the value as it was given.
pub fn one_line(message: &str) -> String {
    escape_controls(&message.split_whitespace().collect::<Vec<_>>().join(" "))
}

/// `text` with every control character (a newline, a tab, an escape sequence's ESC, a NUL)
/// and every bidirectional-text control (which reorders what a terminal shows) written as
/// its Rust escape (`\n`, `\u{1b}`, `\u{202e}`): what a user typed (a patient's name, a
/// path) shown as one field, unable to start a row or to reach the terminal as a command.
#[must_use]
pub fn escape_controls(text: &str) -> String {
    let mut out = String::with_capacity(text.len());
    for c in text.chars() {
        if c.is_control() || is_bidi_control(c) {
            out.extend(c.escape_default());
        } else {
            out.push(c);
        }
    }
    out
}

/// The Unicode bidirectional formatting characters (marks, embeddings, overrides, isolates).
const fn is_bidi_control(c: char) -> bool {
    matches!(c, '\u{061c}' | '\u{200e}' | '\u{200f}' | '\u{202a}'..='\u{202e}' | '\u{2066}'..='\u{2069}')
}
