//! `nurse-golden SNAPSHOT NOW [--only KEY,..] [--skip KEY,..]`: compares two JSON files with the
//! golden snapshots' one rule ([`Tolerance::SNAPSHOT`]) and prints each mismatch; exit status 1
//! if there is any, 2 for bad arguments or unreadable files. For scripts that compare two
//! runs of the product (scripts/test-arm64: the arm64 build against the native one).
//!
//! `--only` keeps just those top-level keys of both; `--skip` leaves out those keys at every
//! depth (where a file or a time went, which differ between any two runs).

use std::process::ExitCode;

use nurse_golden::{Tolerance, mismatches};
use serde_json::Value;

fn read(path: &str) -> Result<Value, String> {
    let text = std::fs::read_to_string(path).map_err(|e| format!("{path}: {e}"))?;
    serde_json::from_str(&text).map_err(|e| format!("{path} is not JSON: {e}"))
}

fn only(value: Value, keys: &[String]) -> Value {
    match value {
        Value::Object(map) if !keys.is_empty() => {
            Value::Object(map.into_iter().filter(|(k, _)| keys.contains(k)).collect())
        }
        other => other,
    }
}

fn skip(value: Value, keys: &[String]) -> Value {
    match value {
        Value::Object(map) => Value::Object(
            map.into_iter()
                .filter(|(k, _)| !keys.contains(k))
                .map(|(k, v)| (k, skip(v, keys)))
                .collect(),
        ),
        Value::Array(items) => Value::Array(items.into_iter().map(|v| skip(v, keys)).collect()),
        other => other,
    }
}

fn run(args: &[String]) -> Result<Vec<String>, String> {
    let mut files = Vec::new();
    let (mut keep, mut leave) = (Vec::new(), Vec::new());
    let mut args = args.iter();
    while let Some(arg) = args.next() {
        let list = |v: Option<&String>| -> Result<Vec<String>, String> {
            let v = v.ok_or_else(|| format!("{arg} needs a list of keys, KEY,KEY"))?;
            Ok(v.split(',').map(str::to_owned).collect())
        };
        match arg.as_str() {
            "--only" => keep = list(args.next())?,
            "--skip" => leave = list(args.next())?,
            _ if arg.starts_with("--") => return Err(format!("unknown option {arg}")),
            _ => files.push(arg.clone()),
        }
    }
    let [snapshot, now] = files.as_slice() else {
        return Err("usage: nurse-golden SNAPSHOT NOW [--only KEY,..] [--skip KEY,..]".into());
    };
    let prepare = |v: Value| skip(only(v, &keep), &leave);
    let (snapshot, now) = (prepare(read(snapshot)?), prepare(read(now)?));
    Ok(mismatches(&snapshot, &now, Tolerance::SNAPSHOT))
}

fn main() -> ExitCode {
    let args: Vec<String> = std::env::args().skip(1).collect();
    match run(&args) {
        Ok(found) if found.is_empty() => ExitCode::SUCCESS,
        Ok(found) => {
            for line in found {
                println!("{line}");
            }
            ExitCode::from(1)
        }
        Err(e) => {
            eprintln!("nurse-golden: {e}");
            ExitCode::from(2)
        }
    }
}
