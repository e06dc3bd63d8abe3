//! The IMU log `imu.csv` (input of `--imu`): body rates, attitude and
//! vertical acceleration at the IMU's own rate, on the frames' clock.
//!
//! Columns (header row; order free; extra columns ignored):
//!
//! | column | unit | meaning |
//! | --- | --- | --- |
//! | `t` | s | time on the frames' clock, strictly increasing |
//! | `gyro_x`, `gyro_y`, `gyro_z` | rad/s | body rates in camera axes (optional group) |
//! | `roll`, `pitch` | rad | camera attitude (optional group) |
//! | `accel` | m/s² | vertical acceleration, up positive, gravity removed |
//!
//! Camera axes: x to the image's right, y to the image's bottom, z along the
//! optical axis (right-handed). `R = Ry(pitch)·Rx(roll)` takes camera axes
//! into a level frame whose z points straight down: a level camera has
//! roll = pitch = 0, and a positive roll tilts the optical axis towards the
//! level frame's −y. A gyro group or an attitude group is all its columns or
//! none; every cell of a present column is a finite number.
//!
//! What the log gives per frame interval is in [`motion`].

pub mod motion;

use std::path::Path;

use anyhow::{Result, bail};
use looming_vision::Rotation3;

use crate::io::csv_table::CsvTable;

/// Columns of the gyro group, in axis order.
const GYRO_COLUMNS: [&str; 3] = ["gyro_x", "gyro_y", "gyro_z"];
/// Columns of the attitude group: roll, pitch.
const ATTITUDE_COLUMNS: [&str; 2] = ["roll", "pitch"];

/// A camera attitude: `R = Ry(pitch)·Rx(roll)` takes camera axes into the
/// level frame (z down).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Attitude {
    /// Roll, rotation about the camera's x axis (rad).
    pub roll_rad: f64,
    /// Pitch, rotation about the level frame's y axis (rad).
    pub pitch_rad: f64,
}

impl Attitude {
    /// `R_level_camera = Ry(pitch)·Rx(roll)`.
    pub fn level_from_camera(&self) -> Rotation3 {
        Rotation3::from_roll_pitch(self.roll_rad, self.pitch_rad)
    }
}

/// One row of the log. Groups the log does not have are zero.
#[derive(Debug, Clone, Copy, PartialEq)]
struct ImuSample {
    t_s: f64,
    gyro_radps: [f64; 3],
    attitude: Attitude,
    accel_mps2: f64,
}

/// A whole IMU log, read and checked.
#[derive(Debug, Clone, PartialEq)]
pub struct ImuLog {
    name: String,
    samples: Vec<ImuSample>,
    has_gyro: bool,
    has_attitude: bool,
}

impl ImuLog {
    /// Reads and checks `imu.csv` at `path` (see the module docs): every
    /// error names the file and, for a cell, the line.
    pub fn read(path: &Path) -> Result<Self> {
        let table = CsvTable::read(path, &["t", "accel"])?;
        let gyro_columns = group_columns(&table, GYRO_COLUMNS)?;
        let attitude_columns = group_columns(&table, ATTITUDE_COLUMNS)?;
        let (t_column, accel_column) =
            (table.required_column("t")?, table.required_column("accel")?);

        let mut samples: Vec<ImuSample> = Vec::with_capacity(table.rows().len());
        for row in table.rows() {
            let t_s = table.required_number(row, t_column, "t")?;
            table.check_increasing(row, samples.last().map(|previous| previous.t_s), t_s)?;
            let mut gyro_radps = [0.0; 3];
            if let Some(columns) = gyro_columns {
                for (rate, (index, name)) in gyro_radps.iter_mut().zip(columns) {
                    *rate = table.required_number(row, index, name)?;
                }
            }
            let mut angles = [0.0; 2];
            if let Some(columns) = attitude_columns {
                for (angle, (index, name)) in angles.iter_mut().zip(columns) {
                    *angle = table.required_number(row, index, name)?;
                }
            }
            samples.push(ImuSample {
                t_s,
                gyro_radps,
                attitude: Attitude {
                    roll_rad: angles[0],
                    pitch_rad: angles[1],
                },
                accel_mps2: table.required_number(row, accel_column, "accel")?,
            });
        }
        if samples.len() < 2 {
            bail!(
                "{}: needs at least two rows to span the frames, found {}",
                table.name(),
                samples.len()
            );
        }
        Ok(Self {
            name: table.name().to_owned(),
            samples,
            has_gyro: gyro_columns.is_some(),
            has_attitude: attitude_columns.is_some(),
        })
    }

    /// The file's name as given.
    pub fn name(&self) -> &str {
        &self.name
    }

    /// Whether the log has the gyro columns.
    pub fn has_gyro(&self) -> bool {
        self.has_gyro
    }

    /// Whether the log has the roll and pitch columns.
    pub fn has_attitude(&self) -> bool {
        self.has_attitude
    }

    /// First and last time of the log (s).
    pub fn span_s(&self) -> (f64, f64) {
        let first = self.samples.first().map_or(0.0, |sample| sample.t_s);
        let last = self.samples.last().map_or(0.0, |sample| sample.t_s);
        (first, last)
    }
}

/// The (column index, name) of each of a group's columns when all are
/// there, `None` when none is; an error if only some are.
fn group_columns<const N: usize>(
    table: &CsvTable,
    group: [&'static str; N],
) -> Result<Option<[(usize, &'static str); N]>> {
    let indices = group.map(|name| table.column(name));
    let present: Vec<&str> = group
        .iter()
        .zip(&indices)
        .filter_map(|(name, index)| index.map(|_| *name))
        .collect();
    if present.is_empty() {
        return Ok(None);
    }
    let mut columns = [(0, ""); N];
    for ((column, name), index) in columns.iter_mut().zip(group).zip(indices) {
        let Some(index) = index else {
            let missing: Vec<&str> = group
                .iter()
                .filter(|name| !present.contains(name))
                .copied()
                .collect();
            bail!(
                "{}: has {} but not {}: give all of {} or none",
                table.name(),
                present.join(", "),
                missing.join(", "),
                group.join(", ")
            );
        };
        *column = (index, name);
    }
    Ok(Some(columns))
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;

    fn read(content: &str) -> Result<ImuLog> {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("imu.csv");
        std::fs::write(&path, content).unwrap();
        ImuLog::read(&path)
    }

    fn error_of(content: &str) -> String {
        format!("{:#}", read(content).unwrap_err())
    }

    #[test]
    fn reads_the_groups_in_any_order_and_ignores_extra_columns() {
        let log = read(
            "accel,note,pitch,t,roll,gyro_z,gyro_y,gyro_x\n\
             0.5,a,0.02,0,0.01,3,2,1\n\
             -0.5,b,0.04,0.01,0.03,6,5,4\n",
        )
        .unwrap();
        assert!(log.has_gyro() && log.has_attitude());
        assert_eq!(log.span_s(), (0.0, 0.01));
        let second = log.samples[1];
        assert_eq!(second.gyro_radps, [4.0, 5.0, 6.0]);
        assert_eq!(
            second.attitude,
            Attitude {
                roll_rad: 0.03,
                pitch_rad: 0.04
            }
        );
        assert_eq!(second.accel_mps2, -0.5);

        let accel_only = read("t,accel\n0,0\n1,0\n").unwrap();
        assert!(!accel_only.has_gyro() && !accel_only.has_attitude());
    }

    #[test]
    fn bad_logs_are_refused_naming_the_file_and_line() {
        let cases: [(&str, &[&str]); 9] = [
            ("time,accel\n0,0\n1,0\n", &["imu.csv", "missing column `t`"]),
            (
                "t,gyro_x\n0,0\n1,0\n",
                &["imu.csv", "missing column `accel`"],
            ),
            (
                "t,accel,gyro_x,gyro_y\n0,0,0,0\n1,0,0,0\n",
                &["has gyro_x, gyro_y but not gyro_z"],
            ),
            ("t,accel,pitch\n0,0,0\n1,0,0\n", &["has pitch but not roll"]),
            (
                "t,accel,roll,pitch\n0,0,0,0\n1,0,NaN,0\n",
                &["imu.csv line 3", "`roll`", "not a finite number"],
            ),
            (
                "t,accel\n0,0\n1,inf\n",
                &["imu.csv line 3", "`accel`", "not a finite number"],
            ),
            (
                "t,accel\n0,0\n0.5,0\n0.5,0\n",
                &["imu.csv line 4", "does not increase"],
            ),
            ("t,accel\n0,0\n,0\n", &["imu.csv line 3", "`t` is empty"]),
            ("t,accel\n0,0\n", &["imu.csv", "at least two rows"]),
        ];
        for (content, expected) in cases {
            let error = error_of(content);
            for text in expected {
                assert!(error.contains(text), "{text:?} not in {error:?}");
            }
        }
    }

    #[test]
    fn attitude_matrix_is_pitch_after_roll() {
        let attitude = Attitude {
            roll_rad: 0.2,
            pitch_rad: -0.1,
        };
        // The optical axis (camera z) of a rolled camera leans towards the
        // level frame's −y: R·(0, 0, 1) = (cos r sin p, −sin r, cos r cos p).
        let (roll, pitch) = (0.2_f64, -0.1_f64);
        let axis = attitude.level_from_camera().apply([0.0, 0.0, 1.0]);
        let expected = [
            roll.cos() * pitch.sin(),
            -roll.sin(),
            roll.cos() * pitch.cos(),
        ];
        for (got, want) in axis.iter().zip(expected) {
            assert!((got - want).abs() < 1e-15);
        }
    }
}
