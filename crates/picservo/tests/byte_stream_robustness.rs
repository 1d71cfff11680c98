//! The two byte paths that take outside bytes beyond the codec, in the normal test run: the
//! emulated board's receiver (any stream on the command pair) and the driver's reply path (any
//! answer to an exchange). `scripts/fuzz` runs the same properties as the `emulator_receive`
//! and `link_reply` fuzz targets for longer; these keep them checked in every `cargo test`.

use nurse_picservo::codec::frame::{CMD_OFFSET, HEADER, MAX_PACKET_LEN};
use nurse_picservo::codec::status::MAX_REPLY_LEN;
use nurse_picservo::codec::{
    Address, CmdByte, Command, ReadStatus, Request, StatusFlags, StatusItems, StatusReply,
};
use nurse_picservo::driver::{Link, ScriptedTransport, Timing};
use nurse_picservo::emulator::receiver::Receiver;
use nurse_picservo::emulator::{Board, BoardInputs, ReceivedCommand};
use proptest::prelude::*;

/// Streams biased towards packets: headers, and CMD bytes of every length, among noise.
fn stream() -> impl Strategy<Value = Vec<u8>> {
    proptest::collection::vec(
        prop_oneof![
            3 => any::<u8>(),
            1 => Just(HEADER),
            1 => Just(0x00),
        ],
        0..400,
    )
}

proptest! {
    /// Never a panic; every framed packet is as long as its CMD byte says; every executed one
    /// re-encodes to a packet of the same length, address and CMD byte that decodes the same.
    #[test]
    fn a_board_takes_any_byte_stream(bytes in stream()) {
        let mut board = Board::new();
        let mut shadow = Receiver::new();
        for byte in bytes {
            board.receive_byte(byte);
            let Some(packet) = shadow.push(byte) else { continue };
            let framed = packet.bytes();
            prop_assert_eq!(framed[0], HEADER);
            prop_assert_eq!(framed.len(), CmdByte::from_byte(framed[CMD_OFFSET]).packet_len());
            let report = board.tick(BoardInputs::default());
            if let Some(ReceivedCommand::Executed { request, .. }) = report.command {
                let mut buf = [0u8; MAX_PACKET_LEN];
                let len = request.encode(&mut buf).expect("fits the largest packet");
                prop_assert_eq!(len, framed.len());
                prop_assert_eq!(&buf[..=CMD_OFFSET], &framed[..=CMD_OFFSET]);
                prop_assert_eq!(Request::decode(&buf[..len]), Ok(request));
            }
        }
    }

    /// Whatever the boards answer, an exchange ends within its attempts, and a reply it
    /// accepts carries the asked-for items, no checksum error, and re-encodes the same.
    #[test]
    fn the_driver_takes_any_answer(
        selector in any::<u8>(),
        answers in proptest::collection::vec(proptest::collection::vec(any::<u8>(), 0..40), 0..6),
    ) {
        let items = StatusItems::from_bits_truncate(selector);
        let mut queue = answers.into_iter();
        let transport = ScriptedTransport::new(move |_: &[u8]| queue.next().unwrap_or_default())
            .in_chunks_of(usize::from(selector >> 5) + 1);
        let timing = Timing::default();
        let mut link = Link::new(transport, 19_200, timing);
        let request = Request::new(Address::new(1), Command::ReadStatus(ReadStatus { items }));
        let result = link.exchange(&request, items);
        prop_assert!(link.transport().written().len() <= 2 * timing.attempts as usize);
        if let Ok(reply) = result {
            prop_assert_eq!(reply.items(), items);
            prop_assert!(!reply.status.contains(StatusFlags::CKSUM_ERROR));
            let mut buf = [0u8; MAX_REPLY_LEN];
            let len = reply.encode(&mut buf).expect("fits the largest reply");
            prop_assert_eq!(StatusReply::decode(&buf[..len], items), Ok(reply));
        }
    }
}
