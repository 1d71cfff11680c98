//! Bring-up that keeps what the boards hold ([`Network::find`]): the boards are looked for as
//! a previous process (or a power cut) left them, and brought to the configured rate, addresses
//! and status items without a Hard Reset and without a Reset Position, so that their position
//! counters, the one memory of where the arm is, survive from one process to the next.
//!
//! Also the two steps of the address chain that cannot be repeated blindly, shared with
//! [`Network::init`]: a Set Address whose reply is lost is confirmed by reading the new address
//! back, never by sending it again on the chance.

use std::time::Duration;

use crate::codec::{
    Address, BaudRate, DefineStatus, DeviceId, GroupAddress, ReadStatus, Request, SetAddress,
    SetBaud, StatusItems, StatusReply,
};
use nurse_controller::firmware::AuxStatus;

use super::error::DriverError;
use super::link::Link;
use super::network::{BoardInfo, Network, NetworkConfig};
use super::timing::Timing;
use super::transport::Transport;

/// What a board is asked before anything is changed on it. Read Status answers with exactly
/// the items it asks for, whatever Define Status the board holds (datasheet, Read Status), so
/// the length of the reply is known even for a board a previous host configured: the module
/// type (to check it is an SC), the auxiliary status (whether a servo is on) and the position
/// counter as found.
const PROBE_ITEMS: StatusItems = StatusItems::DEVICE_ID
    .union(StatusItems::AUX_STATUS)
    .union(StatusItems::POSITION);

/// How long the motors a previous host left servoing get to come to a smooth stop.
const STOP_TIMEOUT: Duration = Duration::from_secs(2);

/// One board as [`Network::find`] found it.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct FoundBoard {
    /// The address it has now (axis `i` is address `i + 1`).
    pub address: Address,
    /// Module type and firmware version it reported.
    pub device: DeviceId,
    /// The bit rate it answered at, before it was moved to the configured one.
    pub rate_found_bps: u32,
    /// It answered at the power-up address 0, unaddressed: it has restarted (power-up,
    /// brown-out, Hard Reset) since a host last addressed it, so its position counter restarted
    /// at 0 wherever the motor stood and says nothing about the arm.
    pub fresh: bool,
    /// Its position counter when found, counts, before anything was sent that could change it
    /// (nothing in [`Network::find`] does).
    pub position_counts: i32,
    /// Its position servo was on when found (a host that died without switching it off);
    /// [`Network::find`] stopped it smoothly and switched the motor off.
    pub servo_was_on: bool,
}

/// What [`Network::find`] found on the bus.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct BusFound {
    /// The bit rate the first board (axis 0) answered at.
    pub rate_found_bps: u32,
    /// How many boards answered.
    pub boards_found: usize,
    /// Some board answered as at power-up (see [`FoundBoard::fresh`]): the counters do not
    /// tell where the arm is, and a host must not move it until it is homed.
    pub fresh: bool,
    /// Each board, axis 0 first.
    pub boards: Vec<FoundBoard>,
}

impl BusFound {
    /// The position counters as found, axis 0 first.
    #[must_use]
    pub fn positions_counts(&self) -> Vec<i32> {
        self.boards.iter().map(|b| b.position_counts).collect()
    }
}

/// The rates to look for the boards at, in order: `configured` first (a host killed mid-run
/// left them there), then the power-up rate (a host that closed the bus, or a power cut), then
/// the others.
fn rate_order(configured: BaudRate) -> Vec<BaudRate> {
    let mut order = vec![configured];
    for rate in core::iter::once(BaudRate::POWER_UP).chain(BaudRate::ALL) {
        if !order.contains(&rate) {
            order.push(rate);
        }
    }
    order
}

/// Read Status of `items` at `address`, past damage on the line: a damaged or rejected reply is
/// asked again after a resynchronisation, and only silence twice in a row counts as nobody
/// there (a corrupted header makes a present board silent once, never twice in a row but by a
/// second fault). Read Status changes nothing on the board, so it is safe to repeat.
///
/// # Errors
/// The link failed, or every attempt came back damaged.
pub(super) fn probe_board<T: Transport>(
    link: &mut Link<T>,
    address: Address,
    items: StatusItems,
) -> Result<Option<StatusReply>, DriverError> {
    let request = Request::new(address, ReadStatus { items });
    let code = request.command.code();
    let attempts = link.timing().attempts.max(1) + 1;
    let mut silences = 0;
    let mut last = None;
    for _ in 0..attempts {
        match link.probe(&request, items) {
            Ok(Some(reply)) => return Ok(Some(reply)),
            // Silence too is followed by a resynchronisation: its flush throws away a reply
            // that was only late (a loaded host, a USB adapter), which would otherwise be
            // taken for the answer to the next probe.
            Ok(None) => {
                silences += 1;
                if silences >= 2 {
                    return Ok(None);
                }
            }
            Err(e) if e.is_link_failure() => return Err(e),
            Err(e) => {
                silences = 0;
                last = Some(e);
            }
        }
        link.resync(code, address.get())?;
    }
    last.map_or(Ok(None), Err)
}

/// Sends Set Address from the power-up address 0 to `address` (group 0xFF, no leader) and
/// returns whether a board took it; its reply carries `items`.
///
/// Set Address cannot be repeated blindly: the board that takes it leaves address 0 and lowers
/// its ADDR_OUT, which enables the next board in the chain at address 0 (datasheet, 4.1
/// Addressing), so a second copy would give the next board the same address. After a damaged
/// or lost reply the new address is read back instead, in [`READ_BACK_ROUNDS`] rounds with
/// growing waits: a board answering there took it, and Set Address is never sent again; only
/// when none answers in every round is the board taken to be still at 0 and the command sent
/// again.
///
/// `silence_is_absence`: a first attempt met with silence means nobody listens at 0 (the end of
/// the chain, as [`Network::init`] probes it); otherwise the caller knows a board is there and
/// silence is a lost packet, read back like a damaged reply.
///
/// # Errors
/// The link failed, or no board answers at `address` after every attempt.
pub(super) fn assign_address<T: Transport>(
    link: &mut Link<T>,
    address: Address,
    items: StatusItems,
    silence_is_absence: bool,
) -> Result<bool, DriverError> {
    let request = Request::new(
        Address::POWER_UP,
        SetAddress {
            address,
            group: GroupAddress::ALL,
            leader: false,
        },
    );
    let code = request.command.code();
    let attempts = link.timing().attempts.max(1);
    for attempt in 1..=attempts {
        match link.probe(&request, items) {
            Ok(Some(_)) => return Ok(true),
            Ok(None) if attempt == 1 && silence_is_absence => return Ok(false),
            Ok(None) => {}
            Err(e) if e.is_link_failure() => return Err(e),
            Err(_) => {}
        }
        link.resync(code, Address::POWER_UP.get())?;
        if taken_at(link, address)? {
            return Ok(true);
        }
    }
    Err(DriverError::AddressNotTaken {
        address: address.get(),
        attempts,
    })
}

/// How many times [`assign_address`] looks for a board at the new address after a Set
/// Address whose reply was lost, before it concludes that none took it and sends Set Address
/// again: a resend that a board had taken gives the next board in the chain the same address,
/// so the read-back must be far more certain than one lost reply.
const READ_BACK_ROUNDS: u32 = 4;

/// The wait before each read-back round, times the round's number (20, 40, 60, 80 ms): a
/// board still busy, or a reply held up in a USB adapter, gets time to answer.
const READ_BACK_WAIT: Duration = Duration::from_millis(20);

/// Whether a board answers at `address`: [`READ_BACK_ROUNDS`] rounds of [`probe_board`] (each
/// up to two silences), with growing waits between them.
fn taken_at<T: Transport>(link: &mut Link<T>, address: Address) -> Result<bool, DriverError> {
    for round in 1..=READ_BACK_ROUNDS {
        link.transport_mut().delay(READ_BACK_WAIT * round);
        if probe_board(link, address, StatusItems::DEVICE_ID)?.is_some() {
            return Ok(true);
        }
    }
    Ok(false)
}

/// A board located during the search: where it answers now, and what it said.
#[derive(Debug, Clone, Copy)]
struct Located {
    rate: BaudRate,
    reply: StatusReply,
    fresh: bool,
}

impl<T: Transport> Network<T> {
    /// Finds the boards as they are and brings them to `config` without touching their
    /// position counters: no Hard Reset, no Reset Position, nothing that restarts a board.
    /// For every command but homing, which alone may reset the counters ([`Network::init`]).
    ///
    /// The steps, and the datasheet behaviour each relies on:
    /// 1. The boards are looked for at `config`'s rate (a host killed mid-run left them
    ///    there), then at the power-up 19200 (a host that closed the bus, a power cut), then
    ///    at the others: a board hears only bytes at its own rate. At each rate, Read Status
    ///    to addresses 1..n (boards a host addressed) and to address 0 (a board as at power-up:
    ///    only the first unaddressed board from the far end listens, its ADDR_IN being the
    ///    ADDR_OUT of an addressed board, datasheet 4.1 Addressing). Read Status answers with
    ///    the items asked for whatever Define Status a previous host left, and changes nothing.
    /// 2. A board at address 0 gets the lowest address still missing, once no board answers
    ///    at that address at any rate: Define Status first (so that the Set Address reply's
    ///    length is known), then Set Address, confirmed by reading the new address back when
    ///    its reply is lost (never sent again blindly). Its ADDR_OUT falls and the next board
    ///    starts to listen; the search goes on from its rate.
    /// 3. Every board, at its rate: Define Status to `config`'s items, and Set Address to its
    ///    own address with group 0xFF and no leader (both safe to repeat), so that a group
    ///    0x80 a previous host formed does not keep Set Baud from it.
    /// 4. Set Baud to group 0xFF (the datasheet's group command, unanswered) at each rate
    ///    boards were found at, the host port moved to `config`'s rate, then a No Op to each
    ///    board there. A board that does not answer (its Set Baud was damaged) is looked for
    ///    again from step 1.
    /// 5. The coordination group formed (Set Address with group and leader, repeatable), as
    ///    [`Network::init`] does.
    /// 6. A board whose servo was on (a host that died without switching it off) is stopped
    ///    smoothly at its programmed acceleration and its motor switched off: nobody commands
    ///    it any more.
    ///
    /// `transport` may be at any rate; it is left at `config`'s.
    ///
    /// # Errors
    /// A link failure; [`DriverError::BoardCount`] naming how many boards answered when that
    /// is not `config.axes`; a board that is not a PIC-SERVO SC; an unsupported rate.
    pub fn find(
        transport: T,
        config: &NetworkConfig,
        timing: Timing,
    ) -> Result<(Self, BusFound), DriverError> {
        let target = BaudRate::from_bits_per_second(config.bits_per_second).ok_or(
            DriverError::UnsupportedBaud {
                bits_per_second: config.bits_per_second,
            },
        )?;
        let mut link = Link::new(transport, target.bits_per_second(), timing);
        // The port may have been left at any rate, and a board inside a half-sent packet.
        let code = Request::new(Address::UNIVERSAL, ReadStatus { items: PROBE_ITEMS })
            .command
            .code();
        link.set_bits_per_second(target.bits_per_second(), code)?;
        link.resync(code, Address::UNIVERSAL.get())?;
        let axes = config.axes;
        // Slot `a - 1` is the board at address `a`.
        let mut located: Vec<Option<Located>> = vec![None; axes];
        // What each board said first, kept for the report.
        let mut first_seen: Vec<Option<Located>> = vec![None; axes];
        let mut start_rate = target;
        // Enough rounds for every board to be addressed once and its Set Baud repeated once.
        for _round in 0..2 * axes + 2 {
            let extra = Self::search(&mut link, config, &mut located, start_rate)?;
            for (first, now) in first_seen.iter_mut().zip(&located) {
                if first.is_none() {
                    *first = *now;
                }
            }
            let found = located.iter().flatten().count();
            if extra {
                return Err(DriverError::BoardCount {
                    expected: axes,
                    found: found + 1,
                });
            }
            if found < axes {
                return Err(DriverError::BoardCount {
                    expected: axes,
                    found,
                });
            }
            let lost = Self::to_configuration(&mut link, config, target, &mut located)?;
            if lost.is_empty() {
                return Self::finish(link, config, &first_seen);
            }
            for slot in lost {
                located[slot] = None;
            }
            start_rate = target;
        }
        Err(DriverError::BoardCount {
            expected: axes,
            found: located.iter().flatten().count(),
        })
    }

    /// Steps 1 and 2: fills `located` with every board that answers, at any rate, addressing
    /// those found at 0. Returns whether a board answered at 0 with every address taken (more
    /// boards than configured).
    fn search(
        link: &mut Link<T>,
        config: &NetworkConfig,
        located: &mut [Option<Located>],
        first_rate: BaudRate,
    ) -> Result<bool, DriverError> {
        let mut order = rate_order(first_rate);
        loop {
            let mut unaddressed_at = None;
            for (i, &rate) in order.iter().enumerate() {
                Self::listen_at(link, rate)?;
                for (slot, entry) in located.iter_mut().enumerate() {
                    if entry.is_some() {
                        continue;
                    }
                    if let Some(reply) = probe_board(link, board_address(slot), PROBE_ITEMS)? {
                        check_module(board_address(slot), &reply)?;
                        *entry = Some(Located {
                            rate,
                            reply,
                            fresh: false,
                        });
                    }
                }
                if unaddressed_at.is_none()
                    && let Some(reply) = probe_board(link, Address::POWER_UP, PROBE_ITEMS)?
                {
                    check_module(Address::POWER_UP, &reply)?;
                    unaddressed_at = Some((i, rate, reply));
                }
                if located.iter().all(Option::is_some) && unaddressed_at.is_none() {
                    // Everyone is here: no need to hear the other rates.
                    break;
                }
            }
            let Some((heard_at, rate, reply)) = unaddressed_at else {
                return Ok(false);
            };
            let Some(slot) = located.iter().position(Option::is_none) else {
                return Ok(true);
            };
            let address = board_address(slot);
            // The address must be free at the rates the loop did not reach after the board at
            // 0 was heard (it stops listening once everyone is found).
            for &other in &order[heard_at + 1..] {
                Self::listen_at(link, other)?;
                if let Some(reply) = probe_board(link, address, PROBE_ITEMS)? {
                    check_module(address, &reply)?;
                    located[slot] = Some(Located {
                        rate: other,
                        reply,
                        fresh: false,
                    });
                }
            }
            if located[slot].is_some() {
                // The search goes on for the board still at 0.
                order = rate_order(rate);
                continue;
            }
            Self::listen_at(link, rate)?;
            link.exchange(
                &Request::new(
                    Address::POWER_UP,
                    DefineStatus {
                        items: config.status_items,
                    },
                ),
                config.status_items,
            )?;
            assign_address(link, address, config.status_items, false)?;
            located[slot] = Some(Located {
                rate,
                reply,
                fresh: true,
            });
            // Its ADDR_OUT is low now: the next board listens, most likely at the same rate.
            order = rate_order(rate);
        }
    }

    /// Moves the host port to `rate`, if it is not there, and resynchronises the boards that
    /// listen at it: bytes at another rate may have left one of them inside a packet.
    fn listen_at(link: &mut Link<T>, rate: BaudRate) -> Result<(), DriverError> {
        if link.bits_per_second() == rate.bits_per_second() {
            return Ok(());
        }
        let code = Request::new(Address::UNIVERSAL, ReadStatus { items: PROBE_ITEMS })
            .command
            .code();
        link.set_bits_per_second(rate.bits_per_second(), code)?;
        link.resync(code, Address::UNIVERSAL.get())
    }

    /// Steps 3 and 4: every board at `target` with `config`'s items, group 0xFF. Returns the
    /// slots of the boards that no longer answer at `target` (to look for again).
    fn to_configuration(
        link: &mut Link<T>,
        config: &NetworkConfig,
        target: BaudRate,
        located: &mut [Option<Located>],
    ) -> Result<Vec<usize>, DriverError> {
        let items = config.status_items;
        let mut rates: Vec<BaudRate> = Vec::new();
        for (slot, entry) in located.iter().enumerate() {
            let Some(entry) = entry else { continue };
            if !rates.contains(&entry.rate) {
                rates.push(entry.rate);
            }
            Self::listen_at(link, entry.rate)?;
            let address = board_address(slot);
            link.exchange(&Request::new(address, DefineStatus { items }), items)?;
            let ungroup = SetAddress {
                address,
                group: GroupAddress::ALL,
                leader: false,
            };
            link.exchange(&Request::new(address, ungroup), items)?;
        }
        let set_baud = SetBaud { rate: target };
        let everyone = Address::from(GroupAddress::ALL);
        for rate in rates.iter().filter(|&&r| r != target) {
            Self::listen_at(link, *rate)?;
            link.send_unanswered(&Request::new(everyone, set_baud))?;
        }
        Self::listen_at(link, target)?;
        let mut lost = Vec::new();
        for (slot, entry) in located.iter_mut().enumerate() {
            let address = board_address(slot);
            let answered = probe_board(link, address, items)?.is_some();
            match entry {
                Some(e) if answered => e.rate = target,
                _ => lost.push(slot),
            }
        }
        Ok(lost)
    }

    /// Steps 5 and 6: the network, in its group, with the motors a dead host left running
    /// stopped.
    fn finish(
        link: Link<T>,
        config: &NetworkConfig,
        first_seen: &[Option<Located>],
    ) -> Result<(Self, BusFound), DriverError> {
        let boards: Vec<FoundBoard> = first_seen
            .iter()
            .enumerate()
            .map(|(slot, seen)| {
                let seen = seen.expect("every board was located");
                FoundBoard {
                    address: board_address(slot),
                    device: seen.reply.device.expect("the probe asks for the device id"),
                    rate_found_bps: seen.rate.bits_per_second(),
                    fresh: seen.fresh,
                    position_counts: seen.reply.position.map_or(0, |p| p.get()),
                    servo_was_on: seen
                        .reply
                        .aux
                        .is_some_and(|aux| aux.contains(AuxStatus::SERVO_ON)),
                }
            })
            .collect();
        let infos = boards
            .iter()
            .map(|b| BoardInfo {
                address: b.address,
                device: b.device,
            })
            .collect();
        let mut network = Network::from_found(link, infos, config);
        network.form_group()?;
        if boards.iter().any(|b| b.servo_was_on) {
            network.stop_smoothly(STOP_TIMEOUT)?;
        }
        let found = BusFound {
            rate_found_bps: boards.first().map_or(0, |b| b.rate_found_bps),
            boards_found: boards.len(),
            fresh: boards.iter().any(|b| b.fresh),
            boards,
        };
        Ok((network, found))
    }
}

/// The address of slot `slot`: axis `slot`, address `slot + 1`.
fn board_address(slot: usize) -> Address {
    Address::new(u8::try_from(slot + 1).unwrap_or(u8::MAX))
}

/// A board that is not a PIC-SERVO SC is refused before anything is sent to it.
fn check_module(address: Address, reply: &StatusReply) -> Result<(), DriverError> {
    match reply.device {
        Some(device) if device.is_picservo_sc() => Ok(()),
        Some(device) => Err(DriverError::WrongModule {
            address: address.get(),
            device,
        }),
        None => Ok(()),
    }
}
