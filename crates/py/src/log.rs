//! Reading a run log (`nurse-ctl`'s MCAP file) into numpy arrays, channel by channel.
//!
//! Each message is a JSON object; its fields become columns (nested objects flattened with
//! dotted names, e.g. `translation.x`, and lists of plain values by position, e.g.
//! `resistance_nmm.0` of `/varone/joints`). Numbers and booleans give float64 arrays, with
//! NaN where a message lacks the field or has `null` (a status item the board did not send);
//! strings give lists. Lists of objects inside a message (the `/tf` channel's `transforms`)
//! are left out: the forward kinematics of `/joints/measured` gives the same joint points.

use std::collections::BTreeMap;

use numpy::PyArray1;
use pyo3::prelude::*;
use pyo3::types::PyDict;
use serde_json::Value;

use crate::errors;

/// One channel's messages as columns.
#[derive(Default)]
struct Channel {
    log_time_ns: Vec<u64>,
    /// Field name -> one value per message (None where the message lacks it).
    fields: Vec<(String, Vec<Option<Value>>)>,
}

impl Channel {
    fn push(&mut self, log_time_ns: u64, message: &Value) {
        let row = self.log_time_ns.len();
        self.log_time_ns.push(log_time_ns);
        let mut flat = Vec::new();
        flatten("", message, &mut flat);
        for (name, value) in flat {
            let column = match self.fields.iter().position(|(n, _)| *n == name) {
                Some(i) => &mut self.fields[i].1,
                None => {
                    self.fields.push((name, Vec::new()));
                    &mut self.fields.last_mut().expect("just pushed").1
                }
            };
            column.resize(row, None);
            column.push(Some(value));
        }
    }
}

/// The scalar leaves of `value`, with dotted names below `prefix` (a list of scalars by
/// position; a list of objects is left out).
fn flatten(prefix: &str, value: &Value, out: &mut Vec<(String, Value)>) {
    match value {
        Value::Object(map) => {
            for (k, v) in map {
                let name = if prefix.is_empty() {
                    k.clone()
                } else {
                    format!("{prefix}.{k}")
                };
                flatten(&name, v, out);
            }
        }
        Value::Array(items) if items.iter().all(|v| !(v.is_object() || v.is_array())) => {
            for (i, v) in items.iter().enumerate() {
                out.push((format!("{prefix}.{i}"), v.clone()));
            }
        }
        Value::Array(_) => {}
        scalar => out.push((prefix.to_owned(), scalar.clone())),
    }
}

/// What a log holds: its channels and its metadata records.
struct Log {
    channels: BTreeMap<String, Channel>,
    metadata: BTreeMap<String, BTreeMap<String, String>>,
}

fn read(bytes: &[u8]) -> Result<Log, String> {
    let mut channels: BTreeMap<String, Channel> = BTreeMap::new();
    // A log cut off by a killed process keeps what its closed chunks hold: read up to the
    // first damaged record, as `nurse-ctl`'s own tests do.
    let stream = mcap::MessageStream::new(bytes).map_err(|e| e.to_string())?;
    let mut read_any = false;
    for message in stream {
        let Ok(message) = message else {
            if read_any {
                break;
            }
            return Err("no readable message".into());
        };
        read_any = true;
        let value: Value = serde_json::from_slice(&message.data)
            .map_err(|e| format!("a message on {} is not JSON: {e}", message.channel.topic))?;
        channels
            .entry(message.channel.topic.clone())
            .or_default()
            .push(message.log_time, &value);
    }
    let mut metadata = BTreeMap::new();
    if let Ok(reader) = mcap::read::LinearReader::new(bytes) {
        for record in reader {
            match record {
                Ok(mcap::records::Record::Metadata(m)) => {
                    metadata.insert(m.name, m.metadata);
                }
                Ok(_) => {}
                Err(_) => break,
            }
        }
    }
    Ok(Log { channels, metadata })
}

fn column_to_python<'py>(py: Python<'py>, values: &[Option<Value>]) -> PyResult<Bound<'py, PyAny>> {
    let all_numbers = values
        .iter()
        .flatten()
        .all(|v| matches!(v, Value::Number(_) | Value::Bool(_) | Value::Null));
    if all_numbers {
        let data: Vec<f64> = values
            .iter()
            .map(|v| match v {
                Some(Value::Number(n)) => n.as_f64().unwrap_or(f64::NAN),
                Some(Value::Bool(b)) => f64::from(u8::from(*b)),
                _ => f64::NAN,
            })
            .collect();
        Ok(PyArray1::from_vec(py, data).into_any())
    } else {
        let data: Vec<Option<String>> = values
            .iter()
            .map(|v| match v {
                Some(Value::String(s)) => Some(s.clone()),
                Some(Value::Null) | None => None,
                Some(other) => Some(other.to_string()),
            })
            .collect();
        data.into_pyobject(py).map(Bound::into_any)
    }
}

/// Reads the MCAP log at `path`: a dict with `channels` (topic -> dict of field -> array, each
/// with `log_time_ns`, the record time in ns since the Unix epoch) and `metadata` (record
/// name -> dict of str; `configuration` holds every setting of the run, e.g.
/// `device.torque_nmm_per_a`). Raises `LogError` for a file that cannot be read.
#[pyfunction]
pub(crate) fn read_log(py: Python<'_>, path: std::path::PathBuf) -> PyResult<Bound<'_, PyDict>> {
    let shown = path.display().to_string();
    let bytes = std::fs::read(&path).map_err(|e| errors::log(&shown, e))?;
    let mut log = py
        .detach(|| read(&bytes))
        .map_err(|e| errors::log(&shown, e))?;
    let channels = PyDict::new(py);
    for (topic, channel) in &mut log.channels {
        let n = channel.log_time_ns.len();
        let columns = PyDict::new(py);
        columns.set_item(
            "log_time_ns",
            PyArray1::from_vec(py, std::mem::take(&mut channel.log_time_ns)),
        )?;
        for (name, values) in &mut channel.fields {
            values.resize(n, None);
            columns.set_item(name.as_str(), column_to_python(py, values)?)?;
        }
        channels.set_item(topic, columns)?;
    }
    let d = PyDict::new(py);
    d.set_item("channels", channels)?;
    d.set_item("metadata", log.metadata)?;
    Ok(d)
}
