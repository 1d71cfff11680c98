//! `session ...`: the history of runs and a patient's progress.

use clap::Subcommand;
use serde::Serialize;

use nurse_app::Context;
use nurse_app::data::open_store;
use nurse_app::data::refuse_user_errors;
use nurse_app::output::{emit, field};
use nurse_store::Session;

/// `session` subcommands.
#[derive(Debug, Subcommand)]
pub enum SessionCommand {
    /// Lists sessions, all or one patient's, oldest first.
    List {
        /// Only this patient's sessions.
        #[arg(long)]
        patient: Option<String>,
    },
    /// Shows one session.
    Show {
        /// The session number (from `session list`).
        #[arg(allow_negative_numbers = true)]
        id: i64,
    },
    /// A patient's progress: tracking error over their completed sessions.
    Progress {
        /// The patient's id.
        patient: String,
    },
}

#[derive(Serialize)]
struct Progress {
    patient: String,
    /// Completed sessions with a tracking error, oldest first.
    sessions: Vec<Session>,
    first_rms_error_mm: Option<f64>,
    last_rms_error_mm: Option<f64>,
    /// Least-squares slope of the RMS error against the session's index, mm per session:
    /// negative means the patient follows the exercises more closely over time.
    rms_error_trend_mm_per_session: Option<f64>,
}

/// Least-squares slope of `ys` against their index; `None` below two points.
fn trend(ys: &[f64]) -> Option<f64> {
    if ys.len() < 2 {
        return None;
    }
    let n = ys.len() as f64;
    let mean_x = (n - 1.0) / 2.0;
    let mean_y = ys.iter().sum::<f64>() / n;
    let (mut sxy, mut sxx) = (0.0, 0.0);
    for (i, y) in ys.iter().enumerate() {
        let dx = i as f64 - mean_x;
        sxy += dx * (y - mean_y);
        sxx += dx * dx;
    }
    Some(sxy / sxx)
}

fn describe(s: &Session) -> String {
    let mut text = format!(
        "{:>4}  {}  {:<14} {:<10} {:<9} {}",
        s.id,
        field(&s.started_at),
        field(&s.exercise),
        field(s.patient_id.as_deref().unwrap_or("-")),
        field(&s.stopped),
        s.rms_error_mm
            .map_or("-".to_owned(), |e| format!("rms {e:.2} mm"))
    );
    // VARONE's figures beside NURSE's, for a session in which the wrist worked.
    if let Some(v) = &s.varone {
        let [p, d, f] = v.levels;
        text.push_str(&format!(
            "  varone {} at levels {p},{d},{f}: {}",
            field(&v.motion),
            v.rms_error_deg
                .map_or("-".to_owned(), |e| format!("rms {e:.2} deg"))
        ));
    }
    text
}

/// Runs a `session` subcommand.
pub fn run(cmd: &SessionCommand, global: &Context) -> anyhow::Result<()> {
    let store = open_store(global)?;
    match cmd {
        SessionCommand::List { patient } => {
            if let Some(id) = patient {
                store.patient(id).map_err(refuse_user_errors)?;
            }
            let sessions = store
                .sessions(patient.as_deref())
                .map_err(refuse_user_errors)?;
            emit(global.json, &sessions, |list| {
                if list.is_empty() {
                    "no sessions yet".to_owned()
                } else {
                    list.iter().map(describe).collect::<Vec<_>>().join("\n")
                }
            })
        }
        SessionCommand::Show { id } => {
            let session = store.session(*id).map_err(refuse_user_errors)?;
            emit(global.json, &session, |s| {
                let mut text = describe(s);
                if let Some(reason) = &s.reason {
                    text.push_str(&format!("\n  stopped: {}", field(reason)));
                }
                if let Some(log) = &s.log_path {
                    text.push_str(&format!("\n  log: {}", field(log)));
                }
                text
            })
        }
        SessionCommand::Progress { patient } => {
            store.patient(patient).map_err(refuse_user_errors)?;
            let sessions: Vec<Session> = store
                .sessions(Some(patient))
                .map_err(refuse_user_errors)?
                .into_iter()
                .filter(|s| s.stopped == "completed" && s.rms_error_mm.is_some())
                .collect();
            let rms: Vec<f64> = sessions.iter().filter_map(|s| s.rms_error_mm).collect();
            let progress = Progress {
                patient: patient.clone(),
                first_rms_error_mm: rms.first().copied(),
                last_rms_error_mm: rms.last().copied(),
                rms_error_trend_mm_per_session: trend(&rms),
                sessions,
            };
            emit(global.json, &progress, |p| {
                let mut text = format!(
                    "{}: {} completed session(s)",
                    field(&p.patient),
                    p.sessions.len()
                );
                for s in &p.sessions {
                    text.push('\n');
                    text.push_str(&describe(s));
                }
                if let Some(slope) = p.rms_error_trend_mm_per_session {
                    text.push_str(&format!("\ntrend: {slope:+.3} mm per session"));
                }
                text
            })
        }
    }
}

#[cfg(test)]
mod tests {
    use super::trend;

    #[test]
    fn trend_is_the_least_squares_slope() {
        assert_eq!(trend(&[1.0]), None);
        assert!((trend(&[3.0, 2.0, 1.0]).unwrap() + 1.0).abs() < 1e-12);
        // By hand: deviations from the means give sxy = 2.3 and sxx = 5.
        assert!((trend(&[0.1, 0.4, 1.1, 1.4]).unwrap() - 0.46).abs() < 1e-12);
    }
}
