//! Derotation and tilt correction of tracked points, per vector.
//!
//! **Model.** Each tracked pair (previous pixel, current pixel) is
//! undistorted to bearings `b = (x_u, y_u, 1)` in camera axes (see
//! [`crate::camera`]). The previous bearing is rotated into the current
//! frame's camera axes, `v_curr = R_prev_currᵀ v_prev` (see
//! [`crate::motion`]). With the current attitude `R` known, both bearings
//! are then rotated into the level frame (`R v`), that is onto a virtual
//! LEVEL camera; without it they stay in the current camera's axes. Each
//! rotated bearing `(X, Y, Z)` is projected back onto a virtual pinhole
//! image with the same focal length and principal point `c`:
//! `p = c + f (X/Z, Y/Z)`; the divergence estimator then runs on these
//! points, centred on `c`.
//!
//! Why it works: between two frames a pure rotation moves image points by a
//! homography that depends on the rotation only, which the first step
//! removes; a level camera over a plane sees the ground change by a pure
//! similarity (scale `Z_prev / Z_curr` and a shift from the sideways
//! motion), so Eq. 14 on the level points measures `Vz / Z` of the vertical
//! height even while drifting sideways — a tilted camera instead sees the
//! drift as a perspective change that mimics divergence.
//!
//! A bearing that ends up at or above the virtual camera's horizon
//! (`Z ≤` [`MIN_BEARING_Z`]) cannot be projected: its track is dropped
//! ([`TrackStatus::OutOfImage`]). No allocation once the output holds as
//! many tracks as the input.

use alloc::vec::Vec;

use crate::{CameraModel, FrameRotation, Rotation3, Track, TrackStatus};

/// Smallest `z` of a unit-depth bearing after rotation that is projected
/// (about 84° off the virtual optical axis).
pub const MIN_BEARING_Z: f64 = 0.1;

/// The rotations applied to the two ends of every track of one frame pair.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct PairRotation {
    /// Previous frame's camera axes → output axes.
    previous_to_output: Rotation3,
    /// Current frame's camera axes → output axes.
    current_to_output: Rotation3,
}

impl PairRotation {
    /// The rotations for `rotation` at the current frame, with
    /// `previous_attitude` the attitude given with the previous frame. The
    /// rotation between the frames is `rotation.since_previous`, else the
    /// attitude difference, else none.
    pub(crate) fn new(rotation: &FrameRotation, previous_attitude: Option<&Rotation3>) -> Self {
        let relative = rotation.since_previous.or_else(|| {
            let (previous, current) = (previous_attitude?, rotation.attitude.as_ref()?);
            Some(previous.transpose().mul(current))
        });
        // v_curr = R_prev_currᵀ v_prev.
        let previous_to_current = relative.map_or(Rotation3::IDENTITY, |r| r.transpose());
        match rotation.attitude {
            Some(attitude) => Self {
                previous_to_output: attitude.mul(&previous_to_current),
                current_to_output: attitude,
            },
            None => Self {
                previous_to_output: previous_to_current,
                current_to_output: Rotation3::IDENTITY,
            },
        }
    }
}

/// Replaces `output` with `tracks` moved onto the virtual camera (see the
/// module docs); untracked entries are copied unchanged.
pub(crate) fn correct_tracks(
    camera: &CameraModel,
    pair: &PairRotation,
    tracks: &[Track],
    output: &mut Vec<Track>,
) {
    output.clear();
    output.extend(tracks.iter().map(|track| {
        if !track.is_tracked() {
            return *track;
        }
        let from = virtual_pixel(camera, &pair.previous_to_output, track.from);
        let to = virtual_pixel(camera, &pair.current_to_output, track.to);
        match (from, to) {
            (Some(from), Some(to)) => Track { from, to, ..*track },
            _ => Track {
                status: TrackStatus::OutOfImage,
                ..*track
            },
        }
    }));
}

/// `pixel` undistorted, rotated by `rotation` and projected onto the
/// virtual pinhole image; `None` at or beyond its horizon.
#[inline]
fn virtual_pixel(camera: &CameraModel, rotation: &Rotation3, pixel: [f32; 2]) -> Option<[f32; 2]> {
    let [x, y] = camera.undistort([f64::from(pixel[0]), f64::from(pixel[1])]);
    let [bx, by, bz] = rotation.apply([x, y, 1.0]);
    // The bearing's own z is 1: compare the rotated z with its length.
    let length = libm::sqrt(x * x + y * y + 1.0);
    let below_horizon = bz > MIN_BEARING_Z * length; // false for NaN
    if !below_horizon {
        return None;
    }
    let scale = camera.focal_px / bz;
    let [cx, cy] = camera.principal_point_px;
    Some([(cx + scale * bx) as f32, (cy + scale * by) as f32])
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;

    fn camera() -> CameraModel {
        CameraModel::from_hfov(320, 240, 60f64.to_radians()).unwrap()
    }

    /// `tracks` through [`correct_tracks`] with the test camera, without a
    /// previous attitude.
    fn corrected(rotation: &FrameRotation, tracks: &[Track]) -> Vec<Track> {
        let mut output = Vec::new();
        let pair = PairRotation::new(rotation, None);
        correct_tracks(&camera(), &pair, tracks, &mut output);
        output
    }

    fn track(from: [f32; 2], to: [f32; 2]) -> Track {
        Track {
            from,
            to,
            status: TrackStatus::Converged,
            residual: 0.0,
        }
    }

    /// A pure rotation between the frames, known from the gyro: after
    /// derotation the previous points land on the current ones (the
    /// current frame's camera is the virtual one).
    #[test]
    fn a_pure_rotation_is_removed() {
        let camera = camera();
        let relative = Rotation3::from_rotation_vector([0.02, -0.03, 0.05]);
        let mut tracks = Vec::new();
        for &(x, y) in &[(20.0, 30.0), (160.0, 120.0), (300.0, 200.0), (90.0, 210.0)] {
            let from = [x, y];
            // The same world direction seen after the rotation: v_curr = Rᵀ v_prev.
            let [ux, uy] = camera.undistort(from);
            let [bx, by, bz] = relative.transpose().apply([ux, uy, 1.0]);
            let to = camera.project([bx / bz, by / bz]);
            tracks.push(track(
                [from[0] as f32, from[1] as f32],
                [to[0] as f32, to[1] as f32],
            ));
        }
        let rotation = FrameRotation {
            attitude: None,
            since_previous: Some(relative),
        };
        let corrected = corrected(&rotation, &tracks);
        for (c, t) in corrected.iter().zip(&tracks) {
            assert!((c.to[0] - t.to[0]).abs() < 1e-3, "{c:?}");
            assert!((c.to[1] - t.to[1]).abs() < 1e-3, "{c:?}");
            assert!((c.from[0] - c.to[0]).abs() < 2e-3, "{c:?}");
            assert!((c.from[1] - c.to[1]).abs() < 2e-3, "{c:?}");
            // The rotation moved the points by pixels, not thousandths.
            assert!((t.from[0] - t.to[0]).abs() + (t.from[1] - t.to[1]).abs() > 5.0);
        }
    }

    /// Without any rotation and without distortion the points do not move.
    #[test]
    fn no_rotation_leaves_pinhole_points_unchanged() {
        let tracks = [track([10.25, 200.5], [11.0, 201.75])];
        let corrected = corrected(&FrameRotation::default(), &tracks);
        assert!((corrected[0].from[0] - 10.25).abs() < 1e-4);
        assert!((corrected[0].to[1] - 201.75).abs() < 1e-4);
    }

    /// The attitude difference stands in for the gyro: both ends land in
    /// the level frame.
    #[test]
    fn attitudes_alone_give_the_level_view() {
        let previous = Rotation3::from_roll_pitch(0.05, -0.04);
        let current = Rotation3::from_roll_pitch(-0.03, 0.06);
        let from_attitudes = PairRotation::new(
            &FrameRotation {
                attitude: Some(current),
                since_previous: None,
            },
            Some(&previous),
        );
        assert_eq!(from_attitudes.current_to_output, current);
        let level_prev = from_attitudes.previous_to_output;
        for (a, b) in level_prev.0.iter().zip(&previous.0) {
            for (x, y) in a.iter().zip(b) {
                assert!((x - y).abs() < 1e-15);
            }
        }
    }

    /// With an attitude, the current end of each track moves too: onto
    /// the level view of the current frame.
    #[test]
    fn both_ends_move_onto_the_virtual_camera() {
        let camera = camera();
        let attitude = Rotation3::from_roll_pitch(0.1, 0.0);
        let tracks = [track([160.0, 120.0], [170.0, 125.0])];
        let rotation = FrameRotation {
            attitude: Some(attitude),
            since_previous: None,
        };
        let corrected = corrected(&rotation, &tracks);
        let level = virtual_pixel(&camera, &attitude, tracks[0].to).unwrap();
        assert_eq!(corrected[0].to, level);
        let moved = (level[0] - 170.0).abs() + (level[1] - 125.0).abs();
        assert!(moved > 10.0, "{level:?}");
    }

    #[test]
    fn points_beyond_the_horizon_are_dropped() {
        let tracks = [track([160.0, 120.0], [160.0, 120.0])];
        let rotation = FrameRotation {
            attitude: Some(Rotation3::from_roll_pitch(1.6, 0.0)),
            since_previous: None,
        };
        let corrected = corrected(&rotation, &tracks);
        assert_eq!(corrected[0].status, TrackStatus::OutOfImage);
    }
}
