//! Credentials out of what is echoed from a configuration file: the `[clinic] url` holds the
//! device's password, and an error on its line quotes the line.

/// What stands in for a password.
pub(super) const HIDDEN: &str = "***";

/// `line` with the password of every URL in it (`scheme://USER:PASSWORD@HOST`) and every
/// `password=VALUE` (libpq's key-value form, a URL's query) replaced by [`HIDDEN`].
///
/// A line with a TOML syntax error is what this must work on, so it assumes no quoting: a
/// URL's credential runs from its `://` to the last `@` on the line (a password may hold
/// quotes, spaces or an `@` of its own), and a `password=` value to the next `&`, space or
/// quote.
#[must_use]
pub(super) fn redact_credentials(line: &str) -> String {
    let mut out = String::with_capacity(line.len());
    let mut rest = line;
    while let Some(at) = rest.find("://") {
        let (head, tail) = rest.split_at(at + 3);
        out.push_str(head);
        let Some(end) = tail.rfind('@') else {
            rest = tail;
            break;
        };
        let userinfo = &tail[..end];
        match userinfo.find(':') {
            Some(colon) => {
                out.push_str(&userinfo[..=colon]);
                out.push_str(HIDDEN);
            }
            None => out.push_str(userinfo),
        }
        rest = &tail[end..];
    }
    out.push_str(rest);
    redact_password_keys(&out)
}

/// `password=VALUE` (any case, spaces around `=` allowed) with the value hidden.
fn redact_password_keys(text: &str) -> String {
    const KEY: &str = "password";
    let lower = text.to_ascii_lowercase();
    let mut out = String::with_capacity(text.len());
    let mut from = 0;
    while let Some(found) = lower[from..].find(KEY) {
        let key_end = from + found + KEY.len();
        let after = &text[key_end..];
        let spaces = after.len() - after.trim_start().len();
        if !after.trim_start().starts_with('=') {
            out.push_str(&text[from..key_end]);
            from = key_end;
            continue;
        }
        let value_start = key_end + spaces + 1;
        let value = &text[value_start..];
        let skip = value.len() - value.trim_start().len();
        let value_len = value[skip..]
            .find(|c: char| c == '&' || c == '"' || c == '\'' || c.is_whitespace())
            .unwrap_or(value.len() - skip);
        out.push_str(&text[from..value_start + skip]);
        if value_len > 0 {
            out.push_str(HIDDEN);
        }
        from = value_start + skip + value_len;
    }
    out.push_str(&text[from..]);
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_password_of_a_url_is_hidden_and_the_rest_kept() {
        let line = r#"url = "postgresql://nurse_device_home1:s3cr3t@clinic.example:5432/clinic"#;
        let shown = redact_credentials(line);
        assert_eq!(
            shown,
            r#"url = "postgresql://nurse_device_home1:***@clinic.example:5432/clinic"#
        );
    }

    #[test]
    fn a_password_with_quotes_spaces_and_at_signs_is_hidden_whole() {
        for password in ["pa\"ss", "p w", "a@b", "x'y", ":colon"] {
            let line = format!("url = \"postgresql://dev:{password}@host/db\"");
            let shown = redact_credentials(&line);
            assert!(!shown.contains(password), "{shown}");
            assert!(shown.contains("dev:***@host/db"), "{shown}");
        }
    }

    #[test]
    fn key_value_passwords_are_hidden() {
        let shown = redact_credentials("url = \"host=h password = s3cret dbname=c\"");
        assert_eq!(shown, "url = \"host=h password = *** dbname=c\"");
        let shown = redact_credentials("postgresql://h/db?user=u&PASSWORD=s3cret&sslmode=require");
        assert_eq!(
            shown,
            "postgresql://h/db?user=u&PASSWORD=***&sslmode=require"
        );
    }

    #[test]
    fn a_line_without_credentials_is_unchanged() {
        for line in [
            "h_mm = 180.0",
            "url = \"postgresql://host/db\"",
            "password",
            "a://b",
        ] {
            assert_eq!(redact_credentials(line), line);
        }
    }
}
