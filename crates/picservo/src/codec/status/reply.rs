//! The status reply: a checked view over received bytes, and the typed reply.

use super::{DeviceId, DeviceType, StatusItem, StatusItems};
use crate::codec::bytes::Writer;
use crate::codec::frame::checksum;
use crate::codec::{AdcReading, AuxStatus, Counts, Error, ShortCounts, StatusFlags, TickVelocity};

/// Offset of the status byte.
pub const STATUS_OFFSET: usize = 0;
/// Offset of the first optional item.
pub const ITEMS_OFFSET: usize = 1;
/// The longest reply: every item selected.
pub const MAX_REPLY_LEN: usize = StatusItems::all().reply_len();

/// A read view of a status packet carrying a known set of items.
///
/// The bytes alone cannot say which items they hold, so the view is built with the set the
/// host asked for. [`StatusPacket::new_checked`] verifies the length once; afterwards no
/// accessor can panic. Bytes after [`StatusPacket::total_len`] are ignored.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct StatusPacket<T: AsRef<[u8]>> {
    buffer: T,
    items: StatusItems,
}

impl<T: AsRef<[u8]>> StatusPacket<T> {
    /// Wraps `buffer` without checking its length.
    pub const fn new_unchecked(buffer: T, items: StatusItems) -> Self {
        Self { buffer, items }
    }

    /// Wraps `buffer` after checking that it holds a whole reply with `items`. The checksum
    /// is not verified: see [`StatusPacket::verify_checksum`].
    pub fn new_checked(buffer: T, items: StatusItems) -> Result<Self, Error> {
        let needed = items.reply_len();
        let got = buffer.as_ref().len();
        if got < needed {
            return Err(Error::ShortBuffer { needed, got });
        }
        Ok(Self::new_unchecked(buffer, items))
    }

    /// The wrapped buffer.
    pub fn into_inner(self) -> T {
        self.buffer
    }

    /// The items this reply carries.
    pub const fn items(&self) -> StatusItems {
        self.items
    }

    /// The length of the reply, checksum included.
    pub const fn total_len(&self) -> usize {
        self.items.reply_len()
    }

    /// The bytes of `item`, if the reply carries it.
    fn item<const N: usize>(&self, item: StatusItem) -> Option<[u8; N]> {
        let offset = self.items.offset_of(item)?;
        let bytes = self.buffer.as_ref().get(offset..offset + N)?;
        bytes.try_into().ok()
    }

    /// The status byte.
    pub fn status(&self) -> StatusFlags {
        let byte = self.buffer.as_ref().get(STATUS_OFFSET).copied();
        StatusFlags::from_bits_truncate(byte.unwrap_or(0))
    }

    /// The position item.
    pub fn position(&self) -> Option<Counts> {
        self.item(StatusItem::Position)
            .map(|bytes| Counts::new(i32::from_le_bytes(bytes)))
    }

    /// The CUR_SENSE item.
    pub fn current_sense(&self) -> Option<AdcReading> {
        self.item(StatusItem::CurrentSense)
            .map(|[raw]| AdcReading::new(raw))
    }

    /// The actual-velocity item.
    pub fn velocity(&self) -> Option<TickVelocity> {
        self.item(StatusItem::Velocity)
            .map(|bytes| TickVelocity::from_counts_per_tick(i16::from_le_bytes(bytes)))
    }

    /// The auxiliary status item.
    pub fn aux(&self) -> Option<AuxStatus> {
        self.item(StatusItem::AuxStatus)
            .map(|[bits]| AuxStatus::from_bits_truncate(bits))
    }

    /// The home-position item.
    pub fn home(&self) -> Option<Counts> {
        self.item(StatusItem::Home)
            .map(|bytes| Counts::new(i32::from_le_bytes(bytes)))
    }

    /// The device type and version item.
    pub fn device(&self) -> Option<DeviceId> {
        self.item(StatusItem::DeviceId)
            .map(|[device_type, version]| DeviceId {
                device_type: DeviceType::new(device_type),
                version,
            })
    }

    /// The position-error item.
    pub fn position_error(&self) -> Option<ShortCounts> {
        self.item(StatusItem::PositionError)
            .map(|bytes| ShortCounts::new(i16::from_le_bytes(bytes)))
    }

    /// The path-points-left item.
    pub fn path_points_left(&self) -> Option<u8> {
        self.item(StatusItem::PathPointsLeft).map(|[count]| count)
    }

    /// The checksum byte received.
    pub fn checksum(&self) -> u8 {
        let offset = self.total_len() - 1;
        self.buffer.as_ref().get(offset).copied().unwrap_or(0)
    }

    /// The checksum computed over the status byte and the items.
    pub fn compute_checksum(&self) -> u8 {
        let covered = self.buffer.as_ref().get(..self.total_len() - 1);
        checksum(covered.unwrap_or(&[]))
    }

    /// `Ok` if the received checksum matches the computed one.
    pub fn verify_checksum(&self) -> Result<(), Error> {
        let (expected, got) = (self.compute_checksum(), self.checksum());
        if expected == got {
            Ok(())
        } else {
            Err(Error::BadChecksum { expected, got })
        }
    }
}

/// A status reply: the status byte and whichever optional items were sent.
///
/// `Some` fields are exactly the items on the wire, so [`StatusReply::items`] is derived from
/// them and the encoding always agrees with it.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub struct StatusReply {
    /// The status byte.
    pub status: StatusFlags,
    /// Position, counts.
    pub position: Option<Counts>,
    /// CUR_SENSE A/D reading.
    pub current_sense: Option<AdcReading>,
    /// Actual velocity, counts per tick.
    pub velocity: Option<TickVelocity>,
    /// Auxiliary status byte.
    pub aux: Option<AuxStatus>,
    /// Home position, counts.
    pub home: Option<Counts>,
    /// Device type and version.
    pub device: Option<DeviceId>,
    /// Position error (command − actual), counts.
    pub position_error: Option<ShortCounts>,
    /// Path points left in the buffer.
    pub path_points_left: Option<u8>,
}

impl StatusReply {
    /// A reply with `status` and no optional item.
    pub const fn new(status: StatusFlags) -> Self {
        Self {
            status,
            position: None,
            current_sense: None,
            velocity: None,
            aux: None,
            home: None,
            device: None,
            position_error: None,
            path_points_left: None,
        }
    }

    /// The items present.
    pub fn items(&self) -> StatusItems {
        let mut items = StatusItems::empty();
        for (present, item) in [
            (self.position.is_some(), StatusItems::POSITION),
            (self.current_sense.is_some(), StatusItems::CURRENT_SENSE),
            (self.velocity.is_some(), StatusItems::VELOCITY),
            (self.aux.is_some(), StatusItems::AUX_STATUS),
            (self.home.is_some(), StatusItems::HOME),
            (self.device.is_some(), StatusItems::DEVICE_ID),
            (self.position_error.is_some(), StatusItems::POSITION_ERROR),
            (
                self.path_points_left.is_some(),
                StatusItems::PATH_POINTS_LEFT,
            ),
        ] {
            items.set(item, present);
        }
        items
    }

    /// The length of the encoded reply.
    pub fn encoded_len(&self) -> usize {
        self.items().reply_len()
    }

    /// Writes the reply, checksum included, to the front of `buf` and returns its length, or
    /// [`Error::ShortBuffer`] if it does not fit. [`MAX_REPLY_LEN`] always suffices.
    pub fn encode(&self, buf: &mut [u8]) -> Result<usize, Error> {
        let mut writer = Writer::new(buf);
        writer.u8(self.status.bits());
        if let Some(position) = self.position {
            writer.i32(position.get());
        }
        if let Some(current_sense) = self.current_sense {
            writer.u8(current_sense.get());
        }
        if let Some(velocity) = self.velocity {
            writer.i16(velocity.counts_per_tick());
        }
        if let Some(aux) = self.aux {
            writer.u8(aux.bits());
        }
        if let Some(home) = self.home {
            writer.i32(home.get());
        }
        if let Some(device) = self.device {
            writer.u8(device.device_type.get());
            writer.u8(device.version);
        }
        if let Some(position_error) = self.position_error {
            writer.i16(position_error.get());
        }
        if let Some(count) = self.path_points_left {
            writer.u8(count);
        }
        // The checksum goes last, over what the writer has put so far.
        writer.u8(0);
        let len = writer.finish()?;
        let (covered, sum) = buf.split_at_mut(len - 1);
        if let Some(sum) = sum.first_mut() {
            *sum = checksum(covered);
        }
        Ok(len)
    }

    /// Reads a reply carrying `items` from `bytes`, which must hold exactly that reply.
    pub fn decode(bytes: &[u8], items: StatusItems) -> Result<Self, Error> {
        let packet = StatusPacket::new_checked(bytes, items)?;
        if bytes.len() != packet.total_len() {
            return Err(Error::TrailingBytes {
                expected: packet.total_len(),
                got: bytes.len(),
            });
        }
        Self::decode_packet(&packet)
    }

    /// Reads a reply from a checked view, verifying its checksum first.
    pub fn decode_packet<T: AsRef<[u8]>>(packet: &StatusPacket<T>) -> Result<Self, Error> {
        packet.verify_checksum()?;
        Ok(Self {
            status: packet.status(),
            position: packet.position(),
            current_sense: packet.current_sense(),
            velocity: packet.velocity(),
            aux: packet.aux(),
            home: packet.home(),
            device: packet.device(),
            position_error: packet.position_error(),
            path_points_left: packet.path_points_left(),
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn check(reply: StatusReply, bytes: &[u8]) {
        let mut buf = [0u8; MAX_REPLY_LEN];
        let len = reply.encode(&mut buf).expect("fits");
        assert_eq!(&buf[..len], bytes, "encoding of {reply:?}");
        assert_eq!(StatusReply::decode(bytes, reply.items()), Ok(reply));
    }

    /// With no item, the checksum equals the status byte (Kerr's `NmcInit` relies on it).
    #[test]
    fn status_byte_alone() {
        let reply = StatusReply::new(StatusFlags::MOVE_DONE | StatusFlags::POWER_ON);
        check(reply, &[0x09, 0x09]);
    }

    #[test]
    fn status_with_position_2000() {
        let reply = StatusReply {
            position: Some(Counts::new(2000)),
            ..StatusReply::new(StatusFlags::MOVE_DONE | StatusFlags::POWER_ON)
        };
        check(reply, &[0x09, 0xD0, 0x07, 0x00, 0x00, 0xE0]);
    }

    /// The answer to the datasheet's Read Status `13 20`: a PIC-SERVO, version 10.
    #[test]
    fn type_and_version() {
        let reply = StatusReply {
            device: Some(DeviceId {
                device_type: DeviceType::PIC_SERVO,
                version: 10,
            }),
            ..StatusReply::new(StatusFlags::MOVE_DONE | StatusFlags::POS_ERROR)
        };
        check(reply, &[0x11, 0x00, 0x0A, 0x1B]);
    }

    #[test]
    fn every_item() {
        let reply = StatusReply {
            status: StatusFlags::all(),
            position: Some(Counts::new(-2)),
            current_sense: Some(AdcReading::new(0x35)),
            velocity: Some(TickVelocity::from_counts_per_tick(-1)),
            aux: Some(AuxStatus::SERVO_ON | AuxStatus::SLEW),
            home: Some(Counts::new(0x0102_0304)),
            device: Some(DeviceId {
                device_type: DeviceType::PIC_SERVO,
                version: 11,
            }),
            position_error: Some(ShortCounts::new(300)),
            path_points_left: Some(128),
        };
        let bytes = [
            0xFF, 0xFE, 0xFF, 0xFF, 0xFF, 0x35, 0xFF, 0xFF, 0x14, 0x04, 0x03, 0x02, 0x01, 0x00,
            0x0B, 0x2C, 0x01, 0x80, 0x03,
        ];
        check(reply, &bytes);
        let packet = StatusPacket::new_checked(&bytes[..], StatusItems::all()).expect("whole");
        assert_eq!(packet.position_error(), Some(ShortCounts::new(300)));
        assert_eq!(packet.path_points_left(), Some(128));
    }

    #[test]
    fn decode_checks_length_and_checksum() {
        let items = StatusItems::POSITION;
        assert_eq!(
            StatusReply::decode(&[0x09, 0xD0, 0x07], items),
            Err(Error::ShortBuffer { needed: 6, got: 3 })
        );
        assert_eq!(
            StatusReply::decode(&[0x09, 0x09, 0x00], StatusItems::empty()),
            Err(Error::TrailingBytes {
                expected: 2,
                got: 3
            })
        );
        assert_eq!(
            StatusReply::decode(&[0x09, 0xD0, 0x07, 0x00, 0x00, 0xE1], items),
            Err(Error::BadChecksum {
                expected: 0xE0,
                got: 0xE1
            })
        );
    }

    #[test]
    fn encode_refuses_a_short_buffer() {
        let reply = StatusReply {
            home: Some(Counts::new(1)),
            ..StatusReply::default()
        };
        assert_eq!(
            reply.encode(&mut [0u8; 5]),
            Err(Error::ShortBuffer { needed: 6, got: 5 })
        );
    }
}
