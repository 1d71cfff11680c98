//! The optional status items and their sizes.

use bitflags::bitflags;

bitflags! {
    /// A set of optional status items, as selected by Define Status or Read Status.
    ///
    /// Selected items follow the status byte in bit order.
    #[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
    pub struct StatusItems: u8 {
        /// Position, i32 counts.
        const POSITION = 0x01;
        /// CUR_SENSE A/D reading, u8.
        const CURRENT_SENSE = 0x02;
        /// Actual velocity, i16 counts per tick.
        const VELOCITY = 0x04;
        /// Auxiliary status byte.
        const AUX_STATUS = 0x08;
        /// Home position, i32 counts.
        const HOME = 0x10;
        /// Device type, then version: two bytes.
        const DEVICE_ID = 0x20;
        /// Position error, i16 counts.
        const POSITION_ERROR = 0x40;
        /// Path points left in the buffer, u8.
        const PATH_POINTS_LEFT = 0x80;
    }
}

/// One optional status item.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum StatusItem {
    /// Position, i32 counts.
    Position,
    /// CUR_SENSE A/D reading, u8.
    CurrentSense,
    /// Actual velocity, i16 counts per tick.
    Velocity,
    /// Auxiliary status byte.
    AuxStatus,
    /// Home position, i32 counts.
    Home,
    /// Device type and version.
    DeviceId,
    /// Position error, i16 counts.
    PositionError,
    /// Path points left in the buffer.
    PathPointsLeft,
}

impl StatusItem {
    /// Every item, in the order they are sent.
    pub const ALL: [Self; 8] = [
        Self::Position,
        Self::CurrentSense,
        Self::Velocity,
        Self::AuxStatus,
        Self::Home,
        Self::DeviceId,
        Self::PositionError,
        Self::PathPointsLeft,
    ];

    /// The item's size on the wire, in bytes.
    pub const fn size(self) -> usize {
        match self {
            Self::Position | Self::Home => 4,
            Self::Velocity | Self::DeviceId | Self::PositionError => 2,
            Self::CurrentSense | Self::AuxStatus | Self::PathPointsLeft => 1,
        }
    }

    /// The one-item set.
    pub const fn flag(self) -> StatusItems {
        StatusItems::from_bits_truncate(1 << self as u8)
    }
}

impl StatusItems {
    /// The total size of the selected items, in bytes.
    pub const fn items_len(self) -> usize {
        let mut len = 0;
        let mut index = 0;
        while index < StatusItem::ALL.len() {
            let item = StatusItem::ALL[index];
            if self.contains(item.flag()) {
                len += item.size();
            }
            index += 1;
        }
        len
    }

    /// The length of a reply carrying these items: status byte, items, checksum.
    pub const fn reply_len(self) -> usize {
        2 + self.items_len()
    }

    /// Where `item` starts in a reply carrying these items, if it is one of them.
    pub fn offset_of(self, item: StatusItem) -> Option<usize> {
        if !self.contains(item.flag()) {
            return None;
        }
        let before = StatusItems::from_bits_truncate(item.flag().bits() - 1);
        Some(super::ITEMS_OFFSET + self.intersection(before).items_len())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_item_selected_gives_nineteen_bytes() {
        assert_eq!(StatusItems::all().reply_len(), 19);
        assert_eq!(StatusItems::empty().reply_len(), 2);
        assert_eq!(StatusItems::DEVICE_ID.reply_len(), 4);
    }

    #[test]
    fn items_are_laid_out_in_bit_order() {
        let items = StatusItems::POSITION | StatusItems::POSITION_ERROR;
        assert_eq!(items.offset_of(StatusItem::Position), Some(1));
        assert_eq!(items.offset_of(StatusItem::PositionError), Some(5));
        assert_eq!(items.offset_of(StatusItem::Home), None);
        let all = StatusItems::all();
        let offsets = StatusItem::ALL.map(|item| all.offset_of(item));
        assert_eq!(offsets, [1, 5, 6, 8, 9, 13, 15, 17].map(Some),);
    }

    #[test]
    fn flags_match_items() {
        for (bit, item) in (0..).zip(StatusItem::ALL) {
            assert_eq!(item.flag().bits(), 1 << bit);
        }
    }
}
