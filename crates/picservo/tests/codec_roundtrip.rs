//! Round trips of the wire codec: decoding an encoding gives the value back, for every command
//! and for status replies with every item set; and no input makes a decoder panic.

use nurse_picservo::codec::GroupAddress;
use nurse_picservo::codec::frame::MAX_PACKET_LEN;
use nurse_picservo::codec::status::MAX_REPLY_LEN;
use nurse_picservo::codec::{
    Acceleration, AdcReading, AddPathPoints, Address, AuxStatus, BaudRate, ClearBits, Command,
    ConfigurationReset, Counts, DefineStatus, DeviceId, DeviceType, EepromFlags, Gains, HardReset,
    HomingFlags, IoControl, IoFlags, LoadTrajectory, NoOp, Packet, PathPoints, PathWord, Pwm,
    ReadStatus, Request, ResetPosition, SaveAsHome, SetAddress, SetBaud, SetGain, SetHoming,
    ShortCounts, StartMotion, StartPath, StatusFlags, StatusItems, StatusReply, StopFlags,
    StopMotor, TickVelocity, TrajectoryFlags, Velocity,
};
use proptest::option;
use proptest::prelude::*;

fn counts() -> impl Strategy<Value = Counts> {
    any::<i32>().prop_map(Counts::new)
}

fn status_items() -> impl Strategy<Value = StatusItems> {
    any::<u8>().prop_map(StatusItems::from_bits_truncate)
}

fn reset_position() -> impl Strategy<Value = ResetPosition> {
    prop_oneof![
        Just(ResetPosition::ToZero),
        Just(ResetPosition::RelativeToHome),
        counts().prop_map(ResetPosition::To),
    ]
}

fn set_address() -> impl Strategy<Value = SetAddress> {
    (any::<u8>(), 0x80u8..=0xFF, any::<bool>()).prop_map(|(address, group, leader)| SetAddress {
        address: Address::new(address),
        group: GroupAddress::new(group).expect("0x80..=0xFF is a group"),
        leader,
    })
}

fn load_trajectory() -> impl Strategy<Value = LoadTrajectory> {
    (
        any::<u8>().prop_map(TrajectoryFlags::from_bits_truncate),
        option::of(counts()),
        option::of(any::<u32>().prop_map(Velocity::from_raw)),
        option::of(any::<u32>().prop_map(Acceleration::from_raw)),
        option::of(any::<u8>().prop_map(Pwm::new)),
    )
        .prop_map(
            |(flags, position, velocity, acceleration, pwm)| LoadTrajectory {
                flags,
                position,
                velocity,
                acceleration,
                pwm,
            },
        )
}

fn set_gain() -> impl Strategy<Value = SetGain> {
    (
        (any::<u16>(), any::<u16>(), any::<u16>(), any::<u16>()),
        (any::<u8>(), any::<u8>(), any::<u16>()),
        (any::<u8>(), any::<u8>(), option::of(any::<u8>())),
    )
        .prop_map(
            |((kp, kd, ki, il), (ol, cl, el), (sr, db, step_multiplier))| SetGain {
                gains: Gains {
                    kp,
                    kd,
                    ki,
                    integration_limit: il,
                    output_limit: ol,
                    current_limit: cl,
                    position_error_limit_counts: el,
                    derivative_lookback_ticks: sr,
                    deadband: db,
                },
                step_multiplier,
            },
        )
}

fn stop_motor() -> impl Strategy<Value = StopMotor> {
    (
        any::<u8>().prop_map(StopFlags::from_bits_truncate),
        option::of(counts()),
    )
        .prop_map(|(flags, here)| StopMotor { flags, here })
}

fn add_path_points() -> impl Strategy<Value = AddPathPoints> {
    proptest::collection::vec(
        any::<u16>().prop_map(PathWord::from_word),
        1..=PathPoints::MAX,
    )
    .prop_map(|points| AddPathPoints {
        points: PathPoints::new(&points).expect("1 to 7 points"),
    })
}

fn command() -> impl Strategy<Value = Command> {
    prop_oneof![
        reset_position().prop_map(Command::from),
        set_address().prop_map(Command::from),
        status_items().prop_map(|items| Command::from(DefineStatus { items })),
        status_items().prop_map(|items| Command::from(ReadStatus { items })),
        load_trajectory().prop_map(Command::from),
        Just(Command::from(StartMotion)),
        set_gain().prop_map(Command::from),
        stop_motor().prop_map(Command::from),
        any::<u8>().prop_map(|b| Command::from(IoControl {
            flags: IoFlags::from_bits_truncate(b)
        })),
        any::<u8>().prop_map(|b| Command::from(SetHoming {
            flags: HomingFlags::from_bits_truncate(b)
        })),
        proptest::sample::select(BaudRate::ALL.to_vec())
            .prop_map(|rate| Command::from(SetBaud { rate })),
        Just(Command::from(ClearBits)),
        Just(Command::from(SaveAsHome)),
        add_path_points().prop_map(Command::from),
        Just(Command::from(StartPath)),
        Just(Command::from(NoOp)),
        Just(Command::from(HardReset)),
        any::<u8>().prop_map(|b| Command::from(ConfigurationReset {
            flags: EepromFlags::from_bits_truncate(b)
        })),
    ]
}

/// A reply with every item present; tests drop the items a set does not select.
fn full_reply() -> impl Strategy<Value = StatusReply> {
    (
        (
            any::<u8>(),
            any::<i32>(),
            any::<u8>(),
            any::<i16>(),
            any::<u8>(),
        ),
        (
            any::<i32>(),
            any::<u8>(),
            any::<u8>(),
            any::<i16>(),
            any::<u8>(),
        ),
    )
        .prop_map(
            |((status, position, adc, velocity, aux), (home, kind, version, error, left))| {
                StatusReply {
                    status: StatusFlags::from_bits_truncate(status),
                    position: Some(Counts::new(position)),
                    current_sense: Some(AdcReading::new(adc)),
                    velocity: Some(TickVelocity::from_counts_per_tick(velocity)),
                    aux: Some(AuxStatus::from_bits_truncate(aux)),
                    home: Some(Counts::new(home)),
                    device: Some(DeviceId {
                        device_type: DeviceType::new(kind),
                        version,
                    }),
                    position_error: Some(ShortCounts::new(error)),
                    path_points_left: Some(left),
                }
            },
        )
}

/// `reply` with only the items of `items` left.
fn restrict(reply: StatusReply, items: StatusItems) -> StatusReply {
    let keep = |item: StatusItems| items.contains(item);
    StatusReply {
        status: reply.status,
        position: reply.position.filter(|_| keep(StatusItems::POSITION)),
        current_sense: reply
            .current_sense
            .filter(|_| keep(StatusItems::CURRENT_SENSE)),
        velocity: reply.velocity.filter(|_| keep(StatusItems::VELOCITY)),
        aux: reply.aux.filter(|_| keep(StatusItems::AUX_STATUS)),
        home: reply.home.filter(|_| keep(StatusItems::HOME)),
        device: reply.device.filter(|_| keep(StatusItems::DEVICE_ID)),
        position_error: reply
            .position_error
            .filter(|_| keep(StatusItems::POSITION_ERROR)),
        path_points_left: reply
            .path_points_left
            .filter(|_| keep(StatusItems::PATH_POINTS_LEFT)),
    }
}

proptest! {
    #[test]
    fn command_round_trips(address in any::<u8>(), command in command()) {
        let request = Request::new(Address::new(address), command);
        let mut buf = [0u8; MAX_PACKET_LEN];
        let len = request.encode(&mut buf).expect("every command fits the largest packet");
        prop_assert_eq!(len, request.encoded_len());
        let packet = Packet::new_checked(&buf[..len]).expect("a whole packet");
        prop_assert_eq!(packet.total_len(), len);
        prop_assert_eq!(packet.cmd().code(), command.code());
        prop_assert_eq!(Request::decode(&buf[..len]), Ok(request));
    }

    #[test]
    fn command_encoding_refuses_every_short_buffer(command in command()) {
        let request = Request::new(Address::new(1), command);
        let len = request.encoded_len();
        let mut buf = [0u8; MAX_PACKET_LEN];
        for short in 0..len {
            prop_assert!(request.encode(&mut buf[..short]).is_err());
        }
    }

    /// Every one of the 256 item sets, for each generated set of values.
    #[test]
    fn status_reply_round_trips_for_every_item_set(full in full_reply()) {
        for bits in 0..=u8::MAX {
            let items = StatusItems::from_bits_truncate(bits);
            let reply = restrict(full, items);
            prop_assert_eq!(reply.items(), items);
            let mut buf = [0u8; MAX_REPLY_LEN];
            let len = reply.encode(&mut buf).expect("every reply fits the largest");
            prop_assert_eq!(len, items.reply_len());
            prop_assert_eq!(StatusReply::decode(&buf[..len], items), Ok(reply));
        }
    }

    #[test]
    fn decoders_never_panic(
        bytes in proptest::collection::vec(any::<u8>(), 0..32),
        items in status_items(),
    ) {
        let _ = Request::decode(&bytes);
        let _ = StatusReply::decode(&bytes, items);
    }

    /// Packets that pass the checksum but are otherwise arbitrary: the decoder must either
    /// refuse them or give a request that re-encodes to a packet it reads back the same.
    #[test]
    fn valid_frames_decode_or_are_refused(
        address in any::<u8>(),
        cmd in any::<u8>(),
        data in proptest::collection::vec(any::<u8>(), 15),
    ) {
        let len = usize::from(cmd >> 4);
        let mut packet = vec![0xAA, address, cmd];
        packet.extend_from_slice(&data[..len]);
        let sum = packet[1..].iter().fold(0u8, |s, &b| s.wrapping_add(b));
        packet.push(sum);
        if let Ok(request) = Request::decode(&packet) {
            let mut buf = [0u8; MAX_PACKET_LEN];
            let n = request.encode(&mut buf).expect("fits");
            prop_assert_eq!(Request::decode(&buf[..n]), Ok(request));
        }
    }
}
