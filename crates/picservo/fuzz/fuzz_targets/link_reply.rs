//! Any bytes as the boards' answers to the host driver's exchanges.
//!
//! The first input byte picks the status items the driver asks for and how many bytes each
//! read delivers; the rest is cut into one answer per write (a length byte, then that many
//! bytes). Whatever comes back, [`Link::exchange`] must not panic, must stop after the timing's
//! attempts, and a reply it accepts must carry exactly the asked-for items, no checksum error,
//! and re-encode to the bytes it was read from.
#![no_main]

use libfuzzer_sys::fuzz_target;
use nurse_picservo::codec::status::MAX_REPLY_LEN;
use nurse_picservo::codec::{
    Address, Command, ReadStatus, Request, StatusFlags, StatusItems, StatusReply,
};
use nurse_picservo::driver::{Link, ScriptedTransport, Timing};

fuzz_target!(|data: &[u8]| {
    let Some((&selector, rest)) = data.split_first() else {
        return;
    };
    let items = StatusItems::from_bits_truncate(selector);
    let chunk = usize::from(selector >> 5) + 1;
    let mut answers = rest;
    let transport = ScriptedTransport::new(|_written: &[u8]| {
        let Some((&len, tail)) = answers.split_first() else {
            return Vec::new();
        };
        let n = usize::from(len).min(tail.len());
        let (answer, after) = tail.split_at(n);
        answers = after;
        answer.to_vec()
    })
    .in_chunks_of(chunk);
    let timing = Timing::default();
    let mut link = Link::new(transport, 19_200, timing);
    let request = Request::new(Address::new(1), Command::ReadStatus(ReadStatus { items }));
    let result = link.exchange(&request, items);
    let writes = link.transport().written().len();
    // Each attempt writes the command, each retry also the resynchronising nulls.
    assert!(writes <= 2 * timing.attempts as usize, "{writes} writes");
    if let Ok(reply) = result {
        assert_eq!(reply.items(), items);
        assert!(!reply.status.contains(StatusFlags::CKSUM_ERROR));
        let mut buf = [0u8; MAX_REPLY_LEN];
        let len = reply
            .encode(&mut buf)
            .expect("a decoded reply fits the largest");
        assert_eq!(len, items.reply_len());
        assert_eq!(StatusReply::decode(&buf[..len], items), Ok(reply));
    }
});
