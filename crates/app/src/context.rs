//! What a command needs besides its own arguments: where its data lives, which configuration,
//! which device, which simulated faults, and how it reports. The command line fills it from its
//! global options; the interface and the Python bindings fill it themselves.

use std::path::PathBuf;

/// The context of one command: the data folder, the configuration file, the port (none for the
/// simulated device), the simulated faults and the output mode.
#[derive(Debug, Clone)]
pub struct Context {
    /// Serial port of the RS-485 adapter; without it, the simulated device.
    pub port: Option<String>,
    /// Serial port of VARONE's handgrip (its wireless module): with it, a 5-DoF session reads
    /// the real handgrip's stream there in place of the simulated wrist
    /// (`exercise run --imu-port`, `nurse_app::handgrip::ride`).
    pub imu_port: Option<String>,
    /// Bus speed after initialisation (the boards start at 19200).
    pub baud: u32,
    /// Where the run's log goes; without it, a new file under the data folder's `logs/`.
    pub log: Option<PathBuf>,
    /// The result as one JSON document on stdout (progress and errors go to stderr).
    pub json: bool,
    /// The device configuration file; without it, the prototype's settings.
    pub config: Option<PathBuf>,
    /// The folder of the patient database and the run logs; without it, the default one.
    pub data_dir: Option<PathBuf>,
    /// What goes wrong with the simulated device (`--sim-fault`, `sim_faults`).
    pub sim_fault: Vec<String>,
    /// A simulated patient who tries (`--sim-patient`): their hand on F follows the target the
    /// run shows them (`nurse_sim::TryingPatient`); on the simulated device only.
    pub sim_patient: Option<nurse_sim::PatientSpec>,
    /// Whether the simulated device keeps to the wall clock (the interface's runs, which a
    /// person watches); commands run it as fast as it computes.
    pub sim_wall_clock: bool,
}

impl Context {
    /// The options of a run on the simulated device at 115200 baud, with a new log under
    /// `data_dir` and `config` (or the prototype's settings): what a caller of the library (the
    /// Python bindings, the interface) gives where the command line would give flags.
    #[must_use]
    pub fn simulated(data_dir: PathBuf, config: Option<PathBuf>) -> Self {
        Self {
            port: None,
            imu_port: None,
            baud: 115_200,
            log: None,
            json: true,
            config,
            data_dir: Some(data_dir),
            sim_fault: Vec::new(),
            sim_patient: None,
            sim_wall_clock: false,
        }
    }
}

/// Whether the environment variable `name` is set but holds nothing but white space: a value
/// no one means (a folder named " ", a URL of one space), refused by the commands that read it
/// rather than taken as given or as unset.
#[must_use]
pub fn env_is_blank(name: &str) -> bool {
    std::env::var_os(name).is_some_and(|v| v.to_string_lossy().trim().is_empty())
}
