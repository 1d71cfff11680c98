//! What the driver tests against emulated boards share: gains for the ideal plant and a bus
//! brought up and enabled the way the run loop does it.

use nurse_picservo::codec::{Gains, SetGain};
use nurse_picservo::driver::{Network, NetworkConfig, Timing, Transport};

/// Gains that hold the ideal plant (200,000 counts/s at full PWM, 20 ms lag) stiffly.
/// (The datasheet's example gains without the integrator.)
pub(crate) const GAINS: SetGain = SetGain {
    gains: Gains {
        ki: 0,
        integration_limit: 0,
        ..Gains::EXAMPLE
    },
    step_multiplier: Some(1),
};

/// Initialises the bus at `baud` and enables both axes with [`GAINS`].
pub(crate) fn ready<T: Transport>(transport: T, baud: u32) -> Network<T> {
    let config = NetworkConfig {
        bits_per_second: baud,
        ..NetworkConfig::NURSE
    };
    let mut network = Network::init(transport, &config, Timing::default()).expect("bus comes up");
    for axis in 0..2 {
        let mut a = network.axis(axis).unwrap();
        a.set_gains(GAINS).unwrap();
        a.enable().unwrap();
    }
    network
}
