//! Add Path Points (0xD): feed the path buffer, or start the path.

use super::{CommandCode, CommandData};
use crate::codec::bytes::{Reader, Writer};
use crate::codec::{Error, PathPoints, PathWord};

/// Add Path Points with one to seven points (CMD `nD`, n = 2 × points).
///
/// The SC's buffer holds 128 points; read how many are left with the path-points status item.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct AddPathPoints {
    /// The points, in path order.
    pub points: PathPoints,
}

impl CommandData for AddPathPoints {
    const CODE: CommandCode = CommandCode::AddPathPoints;

    fn encode_data(&self, data: &mut [u8]) -> Result<usize, Error> {
        let mut writer = Writer::new(data);
        for &word in self.points.as_words() {
            writer.u16(word);
        }
        writer.finish()
    }

    fn decode_data(data: &[u8]) -> Result<Self, Error> {
        let bad_length = Error::BadLength {
            code: Self::CODE,
            data_len: data.len(),
        };
        if !data.len().is_multiple_of(2) {
            return Err(bad_length);
        }
        let mut words = [PathWord::default(); PathPoints::MAX];
        let count = data.len() / 2;
        let mut reader = Reader::new(data);
        for word in words.iter_mut().take(count) {
            *word = PathWord::from_word(reader.u16().ok_or(bad_length)?);
        }
        // Empty is Start Path; more than seven cannot fit in 15 data bytes.
        let points = PathPoints::new(words.get(..count).ok_or(bad_length)?).ok_or(bad_length)?;
        Ok(Self { points })
    }
}

no_data_command! {
    /// Add Path Points with no points (CMD `0D`): start executing the buffered path.
    ///
    /// Usually sent to a group, so that the axes stay coordinated. PATH_MODE stays set until the
    /// buffer runs out or a Stop Motor arrives.
    StartPath = AddPathPoints
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::codec::command::vector::{check, decode};
    use crate::codec::{PathPoint, PathRate};

    #[test]
    fn datasheet_four_points_at_60_hz() {
        let mut points = [PathWord::default(); 4];
        for (point, step) in points.iter_mut().zip(100..) {
            *point = PathWord::new(PathPoint::new(-step, PathRate::Hz60), false).expect("fits");
        }
        let command = AddPathPoints {
            points: PathPoints::new(&points).expect("four points"),
        };
        check(
            0x01,
            command,
            &[
                0xAA, 0x01, 0x8D, 0x21, 0x03, 0x29, 0x03, 0x31, 0x03, 0x39, 0x03, 0x4E,
            ],
        );
    }

    #[test]
    fn datasheet_start_path_for_group_0x81() {
        check(0x81, StartPath, &[0xAA, 0x81, 0x0D, 0x8E]);
    }

    #[test]
    fn odd_lengths_and_eight_points_are_refused() {
        let code = CommandCode::AddPathPoints;
        assert_eq!(
            decode(&[0xAA, 0x01, 0x3D, 0x21, 0x03, 0x00, 0x62]),
            Err(Error::BadLength { code, data_len: 3 })
        );
        assert_eq!(
            AddPathPoints::decode_data(&[0; 16]),
            Err(Error::BadLength { code, data_len: 16 })
        );
        assert_eq!(
            AddPathPoints::decode_data(&[]),
            Err(Error::BadLength { code, data_len: 0 })
        );
    }
}
