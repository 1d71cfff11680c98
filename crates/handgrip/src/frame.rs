//! The handgrip's IMU frame: one sample of the MPU-9250's fused orientation and gyro rate, as
//! the handgrip sends it through its wireless serial module (`docs/handgrip.md`, "The
//! stream").
//!
//! A frame is 37 bytes, little-endian:
//!
//! | offset | bytes | field |
//! |---|---|---|
//! | 0 | 1 | kind: `0x01`, an IMU sample |
//! | 1 | 2 | sequence number, u16, +1 per sample, wrapping |
//! | 3 | 4 | the sensor's time stamp, u32 microseconds, wrapping (every 71.6 min) |
//! | 7 | 16 | orientation, f32 w, x, y, z: the handgrip frame in VARONE's base frame |
//! | 23 | 12 | gyro rate, f32 x, y, z, rad/s, in the handgrip's frame |
//! | 35 | 2 | CRC-16/CCITT-FALSE (poly 0x1021, init 0xFFFF) of bytes 0 to 34 |
//!
//! On the wire each frame is COBS-encoded (38 bytes, no zero among them) and followed by one
//! zero byte, the delimiter: 39 bytes a sample, 3900 bytes/s at 100 Hz (34 % of 115200 baud).
//! A receiver that starts mid-stream, or loses a byte, is back in step at the next zero. The
//! CRC detects every error of up to 16 bits in a row, so any one corrupted byte; the sequence
//! number tells gaps and reordering apart.
//!
//! Host to handgrip: one zero byte asks it to start streaming from sequence 0 (`varone live`
//! sends it on opening the port; the emulated handgrip waits for it).

use nurse_controller::varone::ImuSample;
use nurse_kinematics::varone::{Vec3, quaternion};

/// The kind byte of an IMU sample.
pub const KIND_IMU: u8 = 0x01;
/// Bytes of a frame before encoding.
pub const FRAME_LEN: usize = 37;
/// Bytes of a frame on the wire: the COBS code byte, the frame, the delimiter.
pub const WIRE_LEN: usize = FRAME_LEN + 2;
/// The delimiter between frames on the wire.
pub const DELIMITER: u8 = 0;
/// What the host sends to start the stream.
pub const START: u8 = 0;

/// One IMU sample as framed.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ImuFrame {
    /// Sequence number.
    pub seq: u16,
    /// The sensor's time stamp, us.
    pub t_us: u32,
    /// Orientation, w, x, y, z.
    pub orientation_wxyz: [f32; 4],
    /// Gyro rate, rad/s.
    pub rate_rad_s: [f32; 3],
}

/// Why a piece of the stream between two delimiters is not a frame.
#[derive(Debug, Clone, Copy, PartialEq, Eq, thiserror::Error)]
pub enum FrameError {
    /// Not the length of an encoded frame.
    #[error("{len} bytes between delimiters, a frame has {}", WIRE_LEN - 1)]
    Length {
        /// Bytes found.
        len: usize,
    },
    /// The COBS code bytes do not add up.
    #[error("broken COBS encoding")]
    Encoding,
    /// The CRC does not match.
    #[error("CRC {found:#06x}, the bytes give {computed:#06x}")]
    Checksum {
        /// The CRC in the frame.
        found: u16,
        /// The CRC of its bytes.
        computed: u16,
    },
    /// A kind byte this host does not know.
    #[error("unknown frame kind {0:#04x}")]
    Kind(u8),
}

/// CRC-16/CCITT-FALSE of `bytes`.
#[must_use]
pub fn crc16(bytes: &[u8]) -> u16 {
    let mut crc: u16 = 0xFFFF;
    for &byte in bytes {
        crc ^= u16::from(byte) << 8;
        for _ in 0..8 {
            crc = if crc & 0x8000 != 0 {
                (crc << 1) ^ 0x1021
            } else {
                crc << 1
            };
        }
    }
    crc
}

impl ImuFrame {
    /// The frame of `sample`, numbered `seq`, stamped `t_us`.
    #[must_use]
    #[allow(clippy::cast_possible_truncation)] // f32 is the wire's precision.
    pub fn of_sample(seq: u16, t_us: u32, sample: &ImuSample) -> Self {
        let r = sample.rate_rad_s;
        Self {
            seq,
            t_us,
            orientation_wxyz: quaternion::wxyz(&sample.orientation).map(|v| v as f32),
            rate_rad_s: [r.x as f32, r.y as f32, r.z as f32],
        }
    }

    /// The sample this frame carries, at `t_s`, or `None` for an orientation that is not a
    /// unit quaternion (or a value that is not finite).
    #[must_use]
    pub fn sample(&self, t_s: f64) -> Option<ImuSample> {
        let [w, x, y, z] = self.orientation_wxyz.map(f64::from);
        let orientation = quaternion::from_wxyz(w, x, y, z).ok()?;
        let [rx, ry, rz] = self.rate_rad_s.map(f64::from);
        let rate_rad_s = Vec3::new(rx, ry, rz);
        (rate_rad_s.iter().all(|v| v.is_finite()) && t_s.is_finite()).then_some(ImuSample {
            t_s,
            orientation,
            rate_rad_s,
        })
    }

    /// The frame's bytes before encoding.
    #[must_use]
    pub fn to_bytes(&self) -> [u8; FRAME_LEN] {
        let mut out = [0u8; FRAME_LEN];
        out[0] = KIND_IMU;
        out[1..3].copy_from_slice(&self.seq.to_le_bytes());
        out[3..7].copy_from_slice(&self.t_us.to_le_bytes());
        for (i, v) in self.orientation_wxyz.iter().enumerate() {
            out[7 + 4 * i..11 + 4 * i].copy_from_slice(&v.to_le_bytes());
        }
        for (i, v) in self.rate_rad_s.iter().enumerate() {
            out[23 + 4 * i..27 + 4 * i].copy_from_slice(&v.to_le_bytes());
        }
        let crc = crc16(&out[..FRAME_LEN - 2]);
        out[FRAME_LEN - 2..].copy_from_slice(&crc.to_le_bytes());
        out
    }

    /// The frame from its bytes before encoding.
    ///
    /// # Errors
    /// A wrong CRC or an unknown kind.
    pub fn from_bytes(bytes: &[u8; FRAME_LEN]) -> Result<Self, FrameError> {
        let found = u16::from_le_bytes([bytes[FRAME_LEN - 2], bytes[FRAME_LEN - 1]]);
        let computed = crc16(&bytes[..FRAME_LEN - 2]);
        if found != computed {
            return Err(FrameError::Checksum { found, computed });
        }
        if bytes[0] != KIND_IMU {
            return Err(FrameError::Kind(bytes[0]));
        }
        let f32_at = |at: usize| {
            f32::from_le_bytes([bytes[at], bytes[at + 1], bytes[at + 2], bytes[at + 3]])
        };
        Ok(Self {
            seq: u16::from_le_bytes([bytes[1], bytes[2]]),
            t_us: u32::from_le_bytes([bytes[3], bytes[4], bytes[5], bytes[6]]),
            orientation_wxyz: core::array::from_fn(|i| f32_at(7 + 4 * i)),
            rate_rad_s: core::array::from_fn(|i| f32_at(23 + 4 * i)),
        })
    }

    /// The frame as it goes on the wire: COBS-encoded, then the delimiter.
    #[must_use]
    pub fn encode(&self) -> [u8; WIRE_LEN] {
        let raw = self.to_bytes();
        let mut out = [0u8; WIRE_LEN];
        // COBS: each code byte is the distance to the next zero (or to the end of the frame);
        // with fewer than 254 bytes there is no 0xFF block.
        let mut code_at = 0;
        let mut code = 1u8;
        for (at, &byte) in (1..).zip(raw.iter()) {
            if byte == 0 {
                out[code_at] = code;
                code_at = at;
                code = 1;
            } else {
                out[at] = byte;
                code += 1;
            }
        }
        out[code_at] = code;
        out[WIRE_LEN - 1] = DELIMITER;
        out
    }

    /// The frame of the bytes between two delimiters.
    ///
    /// # Errors
    /// A wrong length, a broken encoding, a wrong CRC or an unknown kind.
    pub fn decode(encoded: &[u8]) -> Result<Self, FrameError> {
        if encoded.len() != WIRE_LEN - 1 {
            return Err(FrameError::Length { len: encoded.len() });
        }
        let mut raw = [0u8; FRAME_LEN];
        let mut out = 0;
        let mut at = 0;
        while at < encoded.len() {
            let code = usize::from(encoded[at]);
            if code == 0 || at + code > encoded.len() {
                return Err(FrameError::Encoding);
            }
            for &byte in &encoded[at + 1..at + code] {
                if byte == 0 || out >= FRAME_LEN {
                    return Err(FrameError::Encoding);
                }
                raw[out] = byte;
                out += 1;
            }
            at += code;
            // A zero after every block but the last.
            if at < encoded.len() {
                if out >= FRAME_LEN {
                    return Err(FrameError::Encoding);
                }
                raw[out] = 0;
                out += 1;
            }
        }
        if out != FRAME_LEN {
            return Err(FrameError::Encoding);
        }
        Self::from_bytes(&raw)
    }
}

/// Splits a byte stream at the delimiters and decodes what lies between, keeping at most one
/// frame's worth of bytes (a longer run without a delimiter is one bad piece).
#[derive(Debug, Clone, Default)]
pub struct FrameReader {
    piece: Vec<u8>,
    /// Bytes dropped from a piece that grew too long.
    overflow: bool,
    /// A delimiter has been seen: the piece being read began at a frame boundary.
    in_step: bool,
}

/// What one delimiter closed.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Piece {
    /// A frame.
    Frame(ImuFrame),
    /// Bytes that are not a frame.
    Bad(FrameError),
    /// Bytes before the first delimiter that are not a frame: the stream was joined mid-frame.
    Joined,
}

impl FrameReader {
    /// A reader that has seen nothing yet.
    #[must_use]
    pub fn new() -> Self {
        Self::default()
    }

    /// Takes the next byte; a delimiter closes the piece before it (empty pieces, from
    /// repeated delimiters, close nothing).
    pub fn push(&mut self, byte: u8) -> Option<Piece> {
        if byte != DELIMITER {
            if self.piece.len() < WIRE_LEN {
                self.piece.push(byte);
            } else {
                self.overflow = true;
            }
            return None;
        }
        let first = !self.in_step;
        self.in_step = true;
        if self.piece.is_empty() && !self.overflow {
            return None;
        }
        let decoded = if self.overflow {
            Err(FrameError::Length {
                len: self.piece.len() + 1,
            })
        } else {
            ImuFrame::decode(&self.piece)
        };
        self.piece.clear();
        self.overflow = false;
        Some(match decoded {
            Ok(frame) => Piece::Frame(frame),
            Err(_) if first => Piece::Joined,
            Err(e) => Piece::Bad(e),
        })
    }
}

#[cfg(test)]
mod tests {
    use proptest::prelude::*;

    use super::*;

    fn frame(seq: u16, t_us: u32, q: [f32; 4], r: [f32; 3]) -> ImuFrame {
        ImuFrame {
            seq,
            t_us,
            orientation_wxyz: q,
            rate_rad_s: r,
        }
    }

    fn read_all(bytes: &[u8]) -> Vec<Piece> {
        let mut reader = FrameReader::new();
        bytes.iter().filter_map(|&b| reader.push(b)).collect()
    }

    #[test]
    fn the_crc_is_ccitt_false() {
        // The catalogue's check value of CRC-16/CCITT-FALSE.
        assert_eq!(crc16(b"123456789"), 0x29B1);
    }

    #[test]
    fn a_frame_of_zeros_encodes_without_a_zero_and_decodes() {
        let f = frame(0, 0, [1.0, 0.0, 0.0, 0.0], [0.0; 3]);
        let wire = f.encode();
        assert_eq!(wire.len(), 39);
        assert!(wire[..WIRE_LEN - 1].iter().all(|&b| b != 0));
        assert_eq!(wire[WIRE_LEN - 1], 0);
        assert_eq!(ImuFrame::decode(&wire[..WIRE_LEN - 1]), Ok(f));
    }

    #[test]
    fn a_stream_joined_mid_frame_is_in_step_at_the_next_delimiter() {
        let a = frame(7, 70_000, [1.0, 0.0, 0.0, 0.0], [0.1, 0.2, 0.3]);
        let b = frame(8, 80_000, [0.0, 1.0, 0.0, 0.0], [0.0; 3]);
        let mut bytes = a.encode()[10..].to_vec();
        bytes.extend(b.encode());
        assert_eq!(read_all(&bytes), vec![Piece::Joined, Piece::Frame(b)]);
        // A stream that begins on a frame loses nothing.
        assert_eq!(read_all(&b.encode()), vec![Piece::Frame(b)]);
    }

    #[test]
    fn a_run_without_delimiters_is_one_bad_piece_and_bounded() {
        let b = frame(1, 2, [1.0, 0.0, 0.0, 0.0], [0.0; 3]);
        let mut bytes = vec![0u8];
        bytes.extend(std::iter::repeat_n(0x55, 10_000));
        bytes.push(0);
        bytes.extend(b.encode());
        let pieces = read_all(&bytes);
        assert!(matches!(pieces[0], Piece::Bad(FrameError::Length { .. })));
        assert_eq!(pieces[1], Piece::Frame(b));
        assert_eq!(pieces.len(), 2);
    }

    fn any_frame() -> impl Strategy<Value = ImuFrame> {
        (
            any::<u16>(),
            any::<u32>(),
            prop::array::uniform4(any::<f32>()),
            prop::array::uniform3(any::<f32>()),
        )
            .prop_map(|(seq, t, q, r)| frame(seq, t, q, r))
    }

    /// Frames equal bit for bit (a NaN is not equal to itself).
    fn same(a: &ImuFrame, b: &ImuFrame) -> bool {
        a.to_bytes() == b.to_bytes()
    }

    proptest! {
        #[test]
        fn any_frame_round_trips_through_the_wire(f in any_frame()) {
            let wire = f.encode();
            prop_assert!(wire[..WIRE_LEN - 1].iter().all(|&b| b != 0));
            let back = ImuFrame::decode(&wire[..WIRE_LEN - 1]).unwrap();
            prop_assert!(same(&back, &f));
            let pieces = read_all(&wire);
            prop_assert_eq!(pieces.len(), 1);
            prop_assert!(matches!(pieces[0], Piece::Frame(g) if same(&g, &f)));
        }

        /// Any one byte of a frame changed, to any other value, is never
        /// read as a frame: the pieces it leaves are bad (one, or two if it became a zero),
        /// and the next frame is read whole.
        #[test]
        fn any_single_byte_corruption_is_detected(
            f in any_frame(),
            next in any_frame(),
            at in 0..WIRE_LEN - 1,
            flip in 1u8..=255,
        ) {
            let mut bytes = vec![0u8];
            let mut wire = f.encode();
            wire[at] ^= flip;
            bytes.extend(wire);
            bytes.extend(next.encode());
            let pieces = read_all(&bytes);
            let (last, bad) = pieces.split_last().unwrap();
            prop_assert!(matches!(last, Piece::Frame(g) if same(g, &next)));
            prop_assert!(!bad.is_empty() && bad.len() <= 2, "{:?}", pieces);
            prop_assert!(bad.iter().all(|p| matches!(p, Piece::Bad(_))), "{:?}", pieces);
        }
    }

    /// The property above, every position and every value, on frames with zeros in many
    /// places (so many COBS code bytes) and on frames with none.
    #[test]
    fn every_single_byte_corruption_of_these_frames_is_detected() {
        let frames = [
            frame(0, 0, [1.0, 0.0, 0.0, 0.0], [0.0; 3]),
            frame(0x0100, 0x0001_0000, [0.0, 0.0, 0.0, 1.0], [0.0, 1.0, 0.0]),
            frame(65_535, u32::MAX, [0.5, -0.5, 0.5, -0.5], [1.5, -2.25, 3.0]),
            frame(
                4_242,
                123_456_789,
                [0.9, 0.1, -0.3, 0.3],
                [0.01, 0.02, -0.03],
            ),
        ];
        for f in frames {
            for at in 0..WIRE_LEN - 1 {
                for flip in 1u8..=255 {
                    let mut wire = f.encode();
                    wire[at] ^= flip;
                    let mut bytes = vec![0u8];
                    bytes.extend(wire);
                    let pieces = read_all(&bytes);
                    assert!(
                        !pieces.is_empty() && pieces.iter().all(|p| matches!(p, Piece::Bad(_))),
                        "{f:?}, byte {at} ^ {flip:#04x}: {pieces:?}"
                    );
                }
            }
        }
    }

    #[test]
    fn a_sample_survives_the_frame_to_f32_precision() {
        // Norm 1: 0.81 + 0.01 + 0.09 + 0.09.
        let q = quaternion::from_wxyz(0.9, 0.1, -0.3, 0.3).unwrap();
        let s = ImuSample {
            t_s: 0.0,
            orientation: q,
            rate_rad_s: Vec3::new(0.5, -1.25, 2.0),
        };
        let f = ImuFrame::of_sample(3, 30_000, &s);
        let back = ImuFrame::decode(&f.encode()[..WIRE_LEN - 1])
            .unwrap()
            .sample(0.03)
            .unwrap();
        assert!(back.orientation.angle_to(&s.orientation) < 1e-6);
        assert!((back.rate_rad_s - s.rate_rad_s).norm() < 1e-6);
        assert_eq!(back.t_s, 0.03);
        // Not a unit quaternion: no sample.
        let mut g = f;
        g.orientation_wxyz = [2.0, 0.0, 0.0, 0.0];
        assert_eq!(g.sample(0.0), None);
    }
}
