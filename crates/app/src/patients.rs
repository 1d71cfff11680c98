//! Patients' profiles and prescriptions, as `patient add`/`prescribe` and the interface store
//! them: each checked before the store is written (the id as a key, plausible segment lengths;
//! a prescription as `exercise run` would check it, on this patient's arm).

use nurse_controller::assist::AssistLevel;
use nurse_store::{Arm, Patient, Prescription};
use serde::Serialize;

use crate::Context;
use crate::config::Config;
use crate::data::{CommandStore, open_store, refuse_user_errors};
use crate::failure::Refusal;

/// Human arm segments outside this range are almost certainly typing errors (cm for mm).
const PLAUSIBLE_SEGMENT_MM: std::ops::RangeInclusive<f64> = 150.0..=600.0;

/// The arm of a new patient whose arm is left out (`patient add`, the interface's form).
pub const DEFAULT_ARM: Arm = Arm::Right;
/// The upper arm of a new patient whose lengths are left out, mm: the design paper's mean
/// adult's shoulder-to-mid-hand length (667.5 mm) split into upper arm and forearm.
pub const DEFAULT_UPPER_ARM_MM: f64 = nurse_controller::exercise::ArmModel::MEAN_ADULT.upper_arm_mm;
/// The forearm (elbow to the middle of the hand) of such a patient, mm.
pub const DEFAULT_FOREARM_MM: f64 = nurse_controller::exercise::ArmModel::MEAN_ADULT.forearm_mm;

/// A patient's profile as a front end gives it: a new patient, or the whole of an edited one.
#[derive(Debug, Clone, PartialEq)]
pub struct Profile {
    /// A short id: letters, digits, '-' and '_' (at most 32).
    pub id: String,
    /// Display name (may be empty for pseudonymised studies).
    pub name: String,
    /// The arm being trained.
    pub arm: Arm,
    /// Shoulder to elbow, mm.
    pub upper_arm_mm: f64,
    /// Elbow to the middle of the hand, mm.
    pub forearm_mm: f64,
    /// Free text.
    pub notes: String,
}

/// A new prescription as a front end gives it.
#[derive(Debug, Clone, PartialEq)]
pub struct PrescribeRequest {
    /// The patient's id.
    pub id: String,
    /// Exercise name (`ExerciseKind::from_name`).
    pub exercise: String,
    /// Size factor.
    pub scale: f64,
    /// Centre of the exercise, mm.
    pub center: Option<[f64; 2]>,
    /// Duration of one repetition, s.
    pub duration: Option<f64>,
    /// Repetitions per session (any integer: one out of `1..=MAX_REPETITIONS` is refused
    /// naming it).
    pub repeat: i64,
    /// The patient's VARONE resistance levels to set with it, pronosupination, deviation,
    /// flexion (0..10 each).
    pub varone_levels: Option<[u8; 3]>,
    /// The patient's assist level to store with it (`exercise run --patient` plays it), the
    /// prescription checked at that level.
    pub assist: Option<nurse_controller::assist::AssistLevel>,
}

/// Refuses a segment length outside [`PLAUSIBLE_SEGMENT_MM`], naming the option.
fn refuse_implausible_segments(upper_arm_mm: f64, forearm_mm: f64) -> Result<(), Refusal> {
    for (name, value) in [
        ("--upper-arm-mm", upper_arm_mm),
        ("--forearm-mm", forearm_mm),
    ] {
        if !PLAUSIBLE_SEGMENT_MM.contains(&value) {
            return Err(Refusal::new(format!(
                "{name} {value} is outside the plausible {}..{} mm of an adult arm segment",
                PLAUSIBLE_SEGMENT_MM.start(),
                PLAUSIBLE_SEGMENT_MM.end()
            )));
        }
    }
    Ok(())
}

impl Profile {
    /// The patient record this profile describes, checked (the id as a key, plausible segment
    /// lengths).
    ///
    /// # Errors
    /// A [`Refusal`] naming the value at fault.
    pub fn patient(&self) -> Result<Patient, Refusal> {
        crate::preflight::check_key("patient id", &self.id, 32)?;
        refuse_implausible_segments(self.upper_arm_mm, self.forearm_mm)?;
        Ok(Patient {
            id: self.id.clone(),
            name: self.name.clone(),
            arm: self.arm,
            upper_arm_mm: self.upper_arm_mm,
            forearm_mm: self.forearm_mm,
            notes: self.notes.clone(),
            created_at: String::new(),
        })
    }
}

/// One patient as `patient show` and the interface's patient page show them: the profile and
/// what is stored for their sessions.
#[derive(Debug, Clone, Serialize)]
pub struct Details {
    /// The profile.
    #[serde(flatten)]
    pub patient: Patient,
    /// Their prescriptions, the newest of each exercise giving its defaults.
    pub prescriptions: Vec<Prescription>,
    /// VARONE's resistance levels, `[pronosupination, deviation, flexion]`, if set.
    pub varone_levels: Option<[u8; 3]>,
    /// The assist level of their next session without `--assist`, if a prescription or an
    /// assisted session stored one (`docs/assist.md`, progression).
    pub assist_level: Option<i8>,
    /// How many sessions the store holds for them.
    pub sessions: usize,
}

/// `patient list`: every stored patient's profile.
///
/// # Errors
/// A damaged or unreadable store.
pub fn list(ctx: &Context) -> anyhow::Result<Vec<Patient>> {
    open_store(ctx)?.patients().map_err(refuse_user_errors)
}

/// `patient show`: patient `id`'s [`Details`].
///
/// # Errors
/// A [`Refusal`] for an unknown patient; a damaged or unreadable store.
pub fn details(id: &str, ctx: &Context) -> anyhow::Result<Details> {
    let store = open_store(ctx)?;
    Ok(Details {
        patient: store.patient(id).map_err(refuse_user_errors)?,
        prescriptions: store.prescriptions(id).map_err(refuse_user_errors)?,
        varone_levels: store
            .varone_levels(id)
            .map_err(refuse_user_errors)?
            .map(|r| r.levels),
        assist_level: store
            .assist_level(id)
            .map_err(refuse_user_errors)?
            .map(AssistLevel::percent),
        sessions: store.sessions(Some(id)).map_err(refuse_user_errors)?.len(),
    })
}

/// `patient add`: stores a new patient (the command line and the interface).
///
/// # Errors
/// A [`Refusal`] for a bad value or an id that is taken; a database failure.
pub fn add(profile: &Profile, ctx: &Context) -> anyhow::Result<Patient> {
    let patient = profile.patient()?;
    let store = open_store(ctx)?;
    store.add_patient(&patient).map_err(refuse_user_errors)
}

/// Changes a stored patient's profile (name, arm, segment lengths, notes) to `profile`, with
/// the checks of [`add`]; the id stays.
///
/// # Errors
/// A [`Refusal`] for a bad value or an unknown patient; a database failure.
pub fn edit(profile: &Profile, ctx: &Context) -> anyhow::Result<Patient> {
    let patient = profile.patient()?;
    let store = open_store(ctx)?;
    store.update_patient(&patient).map_err(refuse_user_errors)
}

/// `patient prescribe`: a new prescription, which from now on gives the exercise's defaults
/// for the patient (the command line and the interface). It is checked as `exercise run`
/// checks it, on this patient's arm (the workspace and the pace), so a prescription that is
/// stored can be played.
///
/// # Errors
/// A [`Refusal`] for an unknown exercise or patient, an odd dose or an exercise the device
/// cannot play; a database failure.
pub fn prescribe(
    request: &PrescribeRequest,
    config: &Config,
    ctx: &Context,
) -> anyhow::Result<Prescription> {
    // The dose's one check first: an exercise the library does not have, a dose out of range.
    let dose = crate::preflight::checked_dose(
        &request.exercise,
        request.scale,
        request.center,
        request.duration,
        request.repeat,
    )?;
    let rx = Prescription {
        id: 0,
        patient_id: request.id.clone(),
        dose,
    };
    let store = CommandStore::new(ctx);
    crate::run::exercise::check_prescription_at(
        &rx,
        request.assist.unwrap_or_default(),
        config,
        &store,
    )?;
    let store = store.get()?;
    store
        .prescribe(&rx)
        .and_then(|rx| {
            if let Some(levels) = request.varone_levels {
                store.set_varone_levels(
                    &request.id,
                    &nurse_controller::varone::PatientResistance {
                        scale: nurse_controller::varone::LevelScale::DEFAULT,
                        levels,
                    },
                )?;
            }
            if let Some(level) = request.assist {
                store.set_assist_level(&request.id, level)?;
            }
            Ok(rx)
        })
        .map_err(refuse_user_errors)
}
