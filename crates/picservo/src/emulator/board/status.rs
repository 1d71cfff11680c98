//! The status the board reports: the status byte, the auxiliary byte and the optional items.

use super::{Board, Reply};
use crate::codec::{
    AdcReading, AuxStatus, Counts, MAX_REPLY_LEN, ShortCounts, StatusFlags, StatusItems,
    StatusReply, TickVelocity,
};

/// `value` saturated to the 16 bits of a status item.
fn saturate_i16(value: i32) -> i16 {
    value.clamp(i32::from(i16::MIN), i32::from(i16::MAX)) as i16
}

impl Board {
    /// The status byte: the firmware's flags with those the board owns.
    ///
    /// `POWER_ON` follows the motor supply ([`Board::set_motor_supply`]): connected, its sense
    /// voltage is within the 0.9–4.5 V window on VOLT_SENSE.
    pub fn status_flags(&self) -> StatusFlags {
        let pins = self.last_inputs.pins;
        let mut status = self.servo.status_flags();
        status.set(StatusFlags::POWER_ON, self.supply_on);
        status.set(StatusFlags::CKSUM_ERROR, self.checksum_error);
        status.set(StatusFlags::LIMIT1, pins.limit1);
        status.set(StatusFlags::LIMIT2, pins.limit2);
        status.set(StatusFlags::HOME_IN_PROGRESS, self.homing.in_progress());
        status
    }

    /// The auxiliary status byte. `SERVO_OVERRUN` is never set: the emulated cycle always
    /// fits its 0.512 ms.
    pub fn aux_status(&self) -> AuxStatus {
        let mut aux = self.servo.aux_status();
        aux.set(AuxStatus::INDEX, self.last_inputs.pins.index);
        aux.set(AuxStatus::POS_WRAP, self.position_wrapped);
        aux
    }

    /// The status reply with `items`, as it would be sent now.
    ///
    /// The velocity and position-error items are the firmware's values saturated to 16 bits.
    pub fn status_reply_value(&self, items: StatusItems) -> StatusReply {
        let has = |item| items.contains(item);
        StatusReply {
            status: self.status_flags(),
            position: has(StatusItems::POSITION).then(|| Counts::new(self.position_counts)),
            current_sense: has(StatusItems::CURRENT_SENSE)
                .then(|| AdcReading::new(self.last_inputs.current_sense)),
            velocity: has(StatusItems::VELOCITY).then(|| {
                TickVelocity::from_counts_per_tick(saturate_i16(
                    self.servo.actual_velocity_counts_per_tick(),
                ))
            }),
            aux: has(StatusItems::AUX_STATUS).then(|| self.aux_status()),
            home: has(StatusItems::HOME).then(|| Counts::new(self.home_counts)),
            device: has(StatusItems::DEVICE_ID).then_some(self.device),
            position_error: has(StatusItems::POSITION_ERROR)
                .then(|| ShortCounts::new(saturate_i16(self.servo.position_error_counts()))),
            path_points_left: has(StatusItems::PATH_POINTS_LEFT)
                .then(|| self.servo.path_points_buffered()),
        }
    }

    /// The encoded status reply with `items`.
    pub(super) fn status_reply(&self, items: StatusItems) -> Reply {
        let mut bytes = [0; MAX_REPLY_LEN];
        // MAX_REPLY_LEN holds every item, so encoding cannot fail; an empty reply would be
        // the harmless outcome if it ever did.
        let len = self
            .status_reply_value(items)
            .encode(&mut bytes)
            .unwrap_or(0);
        Reply { bytes, len }
    }
}
