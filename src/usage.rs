//! A bad command line: clap's errors as one line and exit status 2, as `nurse-ctl`'s other
//! refusals (`nurse_app::failure`).

use std::process::ExitCode;

use nurse_app::failure::{REFUSED, one_line};

/// A bad command line: clap's message squeezed to one line, exit status 2. Help and version
/// requests print as clap renders them and succeed.
pub fn report_usage_error(err: &clap::Error) -> ExitCode {
    use clap::error::ErrorKind;
    if matches!(
        err.kind(),
        ErrorKind::DisplayHelp | ErrorKind::DisplayVersion
    ) {
        let _ = err.print();
        return ExitCode::SUCCESS;
    }
    if err.kind() == ErrorKind::DisplayHelpOnMissingArgumentOrSubcommand {
        let _ = err.print();
        return ExitCode::from(REFUSED);
    }
    let rendered = err.render().to_string();
    let first = rendered
        .lines()
        .find(|l| !l.trim().is_empty())
        .unwrap_or("invalid command line");
    let first = first.strip_prefix("error: ").unwrap_or(first);
    let first = whole_argument(first, err, std::env::args_os().skip(1));
    eprintln!("error: {} (see --help)", one_line(&first));
    ExitCode::from(REFUSED)
}

/// clap reads `-inf` or `-10mm` where a value belongs as the short flags `-i`, `-n`, `-f`
/// and names only the first of them ("unexpected argument '-i'"); this names the argument as
/// it was typed instead, so that the line says which value was refused.
fn whole_argument(
    line: &str,
    err: &clap::Error,
    args: impl Iterator<Item = std::ffi::OsString>,
) -> String {
    use clap::error::{ContextKind, ContextValue};
    let Some(ContextValue::String(flag)) = err.get(ContextKind::InvalidArg) else {
        return line.to_owned();
    };
    if flag.len() != 2 || !flag.starts_with('-') || flag.starts_with("--") {
        return line.to_owned();
    }
    let typed = args
        .filter_map(|a| a.into_string().ok())
        .find(|a| a.len() > 2 && a.starts_with(flag.as_str()) && !a.starts_with("--"));
    match typed {
        Some(t) => line.replacen(&format!("'{flag}'"), &format!("'{t}'"), 1),
        None => line.to_owned(),
    }
}
