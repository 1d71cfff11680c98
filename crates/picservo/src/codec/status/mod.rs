//! The status packet: `STATUS | optional items… | CK`, the only thing a module ever sends.
//!
//! There is no header and no address: the host knows which module answers, and which items to
//! expect, because it has just sent the command (see
//! [`Command::reply_items`](super::Command::reply_items)). The checksum is the 8-bit sum of
//! every byte before it, so a reply with no items is the status byte twice.

mod device;
mod items;
mod reply;

pub use device::{DeviceId, DeviceType};
pub use items::{StatusItem, StatusItems};
pub use reply::{ITEMS_OFFSET, MAX_REPLY_LEN, STATUS_OFFSET, StatusPacket, StatusReply};
