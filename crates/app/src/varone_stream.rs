//! Recorded VARONE IMU streams on disk: the CSV a script or a logger writes, and the
//! `/varone/imu` channel of an MCAP log. Both read into the controller's `ImuSample`s; every
//! refusal names the file and the line (CSV) or message (MCAP) at fault.
//!
//! CSV: a header line `t_s,qw,qx,qy,qz,wx_rad_s,wy_rad_s,wz_rad_s`, then one sample per
//! line: time in s, the orientation as a unit quaternion (w first; the handgrip frame in
//! VARONE's base frame), the gyro rate in the handgrip frame in rad/s.

use std::fs::File;
use std::io::BufWriter;
use std::path::Path;

use anyhow::Context as _;
use nurse_controller::varone::ImuSample;
use nurse_kinematics::varone::{Vec3, quaternion};

use crate::failure::Refusal;
use crate::runlog::messages::{Quaternion, VaroneImu};

/// The CSV header, column by column.
pub const CSV_COLUMNS: [&str; 8] = [
    "t_s", "qw", "qx", "qy", "qz", "wx_rad_s", "wy_rad_s", "wz_rad_s",
];

/// Writes `samples` as CSV into `file`, created new at `path` (see
/// [`crate::output::create_new_file`]).
///
/// # Errors
/// The file cannot be written.
pub fn write_csv(file: File, path: &Path, samples: &[ImuSample]) -> anyhow::Result<()> {
    let cannot = || format!("cannot write {}", path.display());
    let mut out = csv::Writer::from_writer(BufWriter::new(file));
    out.write_record(CSV_COLUMNS).with_context(cannot)?;
    for s in samples {
        let [w, x, y, z] = quaternion::wxyz(&s.orientation);
        let r = s.rate_rad_s;
        // Shortest round-trip formatting: reading the file back gives the same numbers.
        out.write_record([s.t_s, w, x, y, z, r.x, r.y, r.z].map(|v| v.to_string()))
            .with_context(cannot)?;
    }
    out.flush().with_context(cannot)
}

/// Parses a CSV IMU stream; `name` is how refusals call the file.
///
/// # Errors
/// A [`Refusal`] naming the line (and column) of the first bad record: a wrong header, a
/// wrong number of columns, a value that is not a finite number, a quaternion that is not a
/// unit one, or a time not later than the one before.
pub fn parse_csv(name: &str, text: &str) -> Result<Vec<ImuSample>, Refusal> {
    let mut reader = csv::ReaderBuilder::new()
        .trim(csv::Trim::All)
        // A row of the wrong width is refused below, naming its line.
        .flexible(true)
        .from_reader(text.as_bytes());
    let unreadable =
        |line: u64, e: &csv::Error| Refusal::new(format!("{name} line {line}: not CSV: {e}"));
    let header = reader.headers().map_err(|e| unreadable(1, &e))?.clone();
    if header.is_empty() {
        return Err(Refusal::new(format!(
            "{name}: empty file, expected a CSV header"
        )));
    }
    if header.iter().ne(CSV_COLUMNS) {
        return Err(Refusal::new(format!(
            "{name} line 1: header is '{}', expected '{}'",
            header.iter().collect::<Vec<_>>().join(","),
            CSV_COLUMNS.join(",")
        )));
    }
    let mut samples: Vec<ImuSample> = Vec::new();
    let mut record = csv::StringRecord::new();
    loop {
        let line_no = reader.position().line();
        match reader.read_record(&mut record) {
            Ok(false) => break,
            Ok(true) => {}
            Err(e) => return Err(unreadable(line_no, &e)),
        }
        // The line the record started on (blank lines before it are skipped).
        let line_no = record.position().map_or(line_no, csv::Position::line);
        if record.len() != CSV_COLUMNS.len() {
            return Err(Refusal::new(format!(
                "{name} line {line_no}: {} columns, expected {}",
                record.len(),
                CSV_COLUMNS.len()
            )));
        }
        let mut v = [0.0; 8];
        for (c, (field, slot)) in record.iter().zip(&mut v).enumerate() {
            let column = CSV_COLUMNS[c];
            let value: f64 = field.parse().map_err(|_| {
                Refusal::new(format!(
                    "{name} line {line_no} column {} ({column}): '{field}' is not a number",
                    c + 1
                ))
            })?;
            if !value.is_finite() {
                return Err(Refusal::new(format!(
                    "{name} line {line_no} column {} ({column}): '{field}' is not a finite number",
                    c + 1
                )));
            }
            *slot = value;
        }
        let sample = sample(v, || format!("{name} line {line_no}"))?;
        if let Some(prev) = samples.last()
            && sample.t_s <= prev.t_s
        {
            return Err(Refusal::new(format!(
                "{name} line {line_no} column 1 (t_s): {} s is not later than the previous sample's {} s",
                sample.t_s, prev.t_s
            )));
        }
        samples.push(sample);
    }
    Ok(samples)
}

/// A sample from `[t, qw, qx, qy, qz, wx, wy, wz]`, refusing a non-unit quaternion.
fn sample(v: [f64; 8], place: impl Fn() -> String) -> Result<ImuSample, Refusal> {
    let orientation = quaternion::from_wxyz(v[1], v[2], v[3], v[4])
        .map_err(|e| Refusal::new(format!("{}: {e}", place())))?;
    Ok(ImuSample {
        t_s: v[0],
        orientation,
        rate_rad_s: Vec3::new(v[5], v[6], v[7]),
    })
}

/// The log message of a sample.
#[must_use]
pub fn to_message(s: &ImuSample) -> VaroneImu {
    let [w, x, y, z] = quaternion::wxyz(&s.orientation);
    VaroneImu {
        t_s: s.t_s,
        orientation: Quaternion { x, y, z, w },
        rate_x_rad_s: s.rate_rad_s.x,
        rate_y_rad_s: s.rate_rad_s.y,
        rate_z_rad_s: s.rate_rad_s.z,
    }
}

/// What an MCAP log holds for the assessment: the IMU stream and the configuration
/// metadata (a simulated run records its motion there).
pub struct McapStream {
    /// The `/varone/imu` samples in log order.
    pub samples: Vec<ImuSample>,
    /// The `configuration` metadata record, if any.
    pub configuration: std::collections::BTreeMap<String, String>,
}

/// Reads the `/varone/imu` channel of an MCAP log.
///
/// # Errors
/// A [`Refusal`] for a file that is not MCAP, has no `/varone/imu` messages, or holds a
/// message that is not a valid IMU reading (named by its position on the channel).
pub fn read_mcap(name: &str, bytes: &[u8]) -> Result<McapStream, Refusal> {
    let not_mcap =
        |e: mcap::McapError| Refusal::new(format!("{name}: not a readable MCAP log: {e}"));
    let mut configuration = std::collections::BTreeMap::new();
    for record in mcap::read::LinearReader::new(bytes).map_err(not_mcap)? {
        if let mcap::records::Record::Metadata(m) = record.map_err(not_mcap)?
            && m.name == "configuration"
        {
            configuration = m.metadata;
        }
    }
    let mut samples: Vec<ImuSample> = Vec::new();
    for message in mcap::MessageStream::new(bytes).map_err(not_mcap)? {
        let message = message.map_err(not_mcap)?;
        if message.channel.topic != "/varone/imu" {
            continue;
        }
        let n = samples.len() + 1;
        let place = || format!("{name} /varone/imu message {n}");
        let m: VaroneImu = serde_json::from_slice(&message.data)
            .map_err(|e| Refusal::new(format!("{}: {e}", place())))?;
        let q = m.orientation;
        let v = [
            m.t_s,
            q.w,
            q.x,
            q.y,
            q.z,
            m.rate_x_rad_s,
            m.rate_y_rad_s,
            m.rate_z_rad_s,
        ];
        if v.iter().any(|x| !x.is_finite()) {
            return Err(Refusal::new(format!(
                "{}: a value is not a finite number",
                place()
            )));
        }
        let s = sample(v, place)?;
        if let Some(prev) = samples.last()
            && s.t_s <= prev.t_s
        {
            return Err(Refusal::new(format!(
                "{}: t_s = {} s is not later than the previous message's {} s",
                place(),
                s.t_s,
                prev.t_s
            )));
        }
        samples.push(s);
    }
    if samples.is_empty() {
        return Err(Refusal::new(format!(
            "{name}: no /varone/imu messages in this log"
        )));
    }
    Ok(McapStream {
        samples,
        configuration,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    proptest! {
        /// Any text as an IMU CSV: refused in one line, or samples that are finite, unit
        /// quaternions and strictly later one after the other.
        #[test]
        fn any_text_is_refused_in_one_line_or_a_clean_stream(
            body in proptest::collection::vec("[-0-9.eE,naifNI]{0,40}", 0..6),
        ) {
            let text = format!("t_s,qw,qx,qy,qz,wx_rad_s,wy_rad_s,wz_rad_s\n{}", body.join("\n"));
            match parse_csv("p.csv", &text) {
                Err(refusal) => prop_assert_eq!(refusal.message.lines().count(), 1),
                Ok(samples) => {
                    for pair in samples.windows(2) {
                        prop_assert!(pair[1].t_s > pair[0].t_s);
                    }
                    for s in &samples {
                        prop_assert!(s.t_s.is_finite());
                        prop_assert!(s.rate_rad_s.x.is_finite() && s.rate_rad_s.y.is_finite() && s.rate_rad_s.z.is_finite());
                    }
                }
            }
        }
    }

    const GOOD: &str =
        "t_s,qw,qx,qy,qz,wx_rad_s,wy_rad_s,wz_rad_s\n0,1,0,0,0,0,0,0\n0.01,1,0,0,0,0.1,0,0\n";

    #[test]
    fn parses_a_good_stream() {
        let s = parse_csv("a.csv", GOOD).unwrap();
        assert_eq!(s.len(), 2);
        assert_eq!(s[1].rate_rad_s.x, 0.1);
    }

    #[test]
    fn names_the_line_and_column_of_a_bad_value() {
        let bad = GOOD.replace("0.01,1,0,0,0,0.1", "0.01,1,0,x,0,0.1");
        let e = parse_csv("a.csv", &bad).unwrap_err();
        assert_eq!(e.message, "a.csv line 3 column 4 (qy): 'x' is not a number");
        let nan = GOOD.replace("0.01,1", "NaN,1");
        let e = parse_csv("a.csv", &nan).unwrap_err();
        assert!(e.message.contains("line 3 column 1 (t_s)"), "{}", e.message);
        let short = GOOD.replace("0.01,1,0,0,0,0.1,0,0", "0.01,1,0,0");
        assert!(
            parse_csv("a.csv", &short)
                .unwrap_err()
                .message
                .contains("4 columns")
        );
        let big = GOOD.replace("0.01,1,0,0,0", "0.01,2,0,0,0");
        assert!(
            parse_csv("a.csv", &big)
                .unwrap_err()
                .message
                .contains("norm")
        );
        let back = GOOD.replace("0.01,1", "0,1");
        assert!(
            parse_csv("a.csv", &back)
                .unwrap_err()
                .message
                .contains("not later")
        );
        assert!(
            parse_csv("a.csv", "t,q\n")
                .unwrap_err()
                .message
                .contains("line 1")
        );
    }
}
