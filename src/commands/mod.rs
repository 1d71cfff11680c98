//! One module per subcommand, each with a `run()`.

pub mod backup;
pub mod clinic;
pub mod estop;
pub mod exercise;
pub mod goto;
pub mod handgrip;
pub mod home;
pub mod joint;
pub mod kin;
pub mod learn;
pub mod patient;
pub mod repeatability;
pub mod restore;
pub mod session;
pub mod sim;
pub mod status;
pub mod sync;
pub mod ui;
pub mod varone;
pub mod workspace;
