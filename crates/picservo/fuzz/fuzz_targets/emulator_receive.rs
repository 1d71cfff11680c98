//! Any byte stream into an emulated board, as it arrives on the command pair.
//!
//! The board must never panic, whatever the bytes do to its address, group, baud rate or
//! servo. A shadow [`Receiver`] fed the same bytes says where each packet ends: every packet
//! it frames must start with the header and be exactly as long as its CMD byte says, and every
//! packet the board *executes* must re-encode to a packet of the same length, address and CMD
//! byte that decodes to the same request. (Data bytes may differ only in flag bits the SC
//! ignores, which the decoder drops.)
#![no_main]

use libfuzzer_sys::fuzz_target;
use nurse_picservo::codec::frame::{CMD_OFFSET, HEADER, MAX_PACKET_LEN};
use nurse_picservo::codec::{CmdByte, Request};
use nurse_picservo::emulator::receiver::Receiver;
use nurse_picservo::emulator::{Board, BoardInputs, ReceivedCommand};

fuzz_target!(|data: &[u8]| {
    let mut board = Board::new();
    let mut shadow = Receiver::new();
    for &byte in data {
        board.receive_byte(byte);
        let Some(packet) = shadow.push(byte) else {
            continue;
        };
        let bytes = packet.bytes();
        assert_eq!(bytes[0], HEADER);
        assert_eq!(
            bytes.len(),
            CmdByte::from_byte(bytes[CMD_OFFSET]).packet_len()
        );
        // The board runs a complete packet at the end of the servo cycle: tick once.
        let report = board.tick(BoardInputs::default());
        if let Some(reply) = report.reply {
            assert!(!reply.bytes().is_empty());
        }
        if let Some(ReceivedCommand::Executed { request, .. }) = report.command {
            let mut buf = [0u8; MAX_PACKET_LEN];
            let len = request
                .encode(&mut buf)
                .expect("an executed request fits the largest packet");
            assert_eq!(len, bytes.len(), "{request:?} from {bytes:02X?}");
            assert_eq!(buf[..=CMD_OFFSET], bytes[..=CMD_OFFSET]);
            assert_eq!(Request::decode(&buf[..len]), Ok(request));
        }
    }
});
