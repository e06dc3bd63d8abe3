//! Tests of the tracker on rendered frames with known motion, and of its
//! sampling.
#![allow(clippy::unwrap_used)]

use proptest::prelude::*;

use super::sampling::{clamped_row, fixed_position, grid_position};
use super::sums;
use super::vector::{self, Grid};
use super::*;
use crate::GrayImage;
use crate::synthetic::{Texture, map_point, render};
use crate::{FastConfig, FastDetector};

const W: usize = 160;
const H: usize = 120;

/// Three-level pyramids of two frames.
fn pyramids(a: GrayImage<'_>, b: GrayImage<'_>) -> (Pyramid, Pyramid) {
    let (mut pa, mut pb) = (Pyramid::new(), Pyramid::new());
    pa.build(a, 3);
    pb.build(b, 3);
    (pa, pb)
}

/// The corners `config` finds in `frame`, as track start points.
fn corners(frame: GrayImage<'_>, config: FastConfig) -> Vec<[f32; 2]> {
    FastDetector::new(config)
        .unwrap()
        .detect(frame)
        .iter()
        .map(|c| [c.x as f32, c.y as f32])
        .collect()
}

/// Tracks FAST corners of frame (1, 0) into frame (scale, t) and returns
/// the errors of the tracked ones and the number of points.
fn track_errors(seed: u64, scale: f64, translation: [f64; 2]) -> (Vec<f32>, usize) {
    let texture = Texture::new(seed);
    let a = render(&texture, W, H, 1.0, [0.0, 0.0]);
    let b = render(&texture, W, H, scale, translation);
    let (pa, pb) = pyramids(a.view(), b.view());
    let points = corners(
        a.view(),
        FastConfig {
            adaptive: None,
            threshold: 12,
            ..FastConfig::default()
        },
    );
    let mut tracker = LkTracker::new(LkConfig::default()).unwrap();
    let mut tracks = Vec::new();
    tracker.track(&pa, &pb, points.iter().copied(), &mut tracks);
    let errors = tracked_errors(&tracks, (W, H), (scale, translation));
    (errors, points.len())
}

/// Distances (px) of the tracked tracks' ends from where a `w × h` frame's
/// points go under `motion` (scale, translation), the frame itself at
/// (1, 0).
fn tracked_errors(tracks: &[Track], (w, h): (usize, usize), motion: (f64, [f64; 2])) -> Vec<f32> {
    tracks
        .iter()
        .filter(|t| t.is_tracked())
        .map(|t| {
            let from = [f64::from(t.from[0]), f64::from(t.from[1])];
            let truth = map_point(from, w, h, (1.0, [0.0, 0.0]), motion);
            let dx = f64::from(t.to[0]) - truth[0];
            let dy = f64::from(t.to[1]) - truth[1];
            (dx * dx + dy * dy).sqrt() as f32
        })
        .collect()
}

fn summary(errors: &mut [f32]) -> (f32, f32) {
    errors.sort_by(f32::total_cmp);
    let median = errors[errors.len() / 2];
    let p90 = errors[errors.len() * 9 / 10];
    (median, p90)
}

#[test]
fn recovers_subpixel_and_large_translations() {
    for (seed, t) in [
        (1, [0.3, -0.2]),
        (2, [1.37, 0.61]),
        (3, [-2.8, 3.45]),
        (4, [6.2, -4.7]),
    ] {
        let (mut errors, points) = track_errors(seed, 1.0, t);
        assert!(
            errors.len() * 10 >= points * 9,
            "{} of {points}",
            errors.len()
        );
        let (median, p90) = summary(&mut errors);
        eprintln!("translation {t:?}: median {median}, p90 {p90}");
        assert!(
            median < 0.05 && p90 < 0.05,
            "t {t:?}: median {median}, p90 {p90}"
        );
    }
}

#[test]
fn recovers_scalings() {
    for (seed, s) in [(5, 1.01), (6, 1.02), (7, 0.98), (8, 1.03)] {
        let (mut errors, points) = track_errors(seed, s, [0.0, 0.0]);
        assert!(
            errors.len() * 10 >= points * 9,
            "{} of {points}",
            errors.len()
        );
        let (median, p90) = summary(&mut errors);
        eprintln!("scale {s}: median {median}, p90 {p90}");
        // At 3 % per frame the window itself is distorted by ±0.15 px.
        let p90_bound = if (s - 1.0f64).abs() > 0.025 {
            0.1
        } else {
            0.05
        };
        assert!(
            median < 0.05 && p90 < p90_bound,
            "s {s}: median {median}, p90 {p90}"
        );
    }
}

#[test]
fn tracks_windows_that_leave_the_image() {
    let texture = Texture::new(9);
    let t = [0.6, -0.4];
    let a = render(&texture, W, H, 1.0, [0.0, 0.0]);
    let b = render(&texture, W, H, 1.0, t);
    let (pa, pb) = pyramids(a.view(), b.view());
    let mut tracker = LkTracker::new(LkConfig::default()).unwrap();
    let mut tracks = Vec::new();
    // Points 2–4 px from the edges: their 11×11 windows stick out.
    let points = [[3.0, 60.0], [80.0, 2.0], [156.0, 40.0], [100.0, 116.0]];
    tracker.track(&pa, &pb, points, &mut tracks);
    let mut ok = 0;
    for track in &tracks {
        if track.is_tracked() {
            ok += 1;
            let dx = track.to[0] - track.from[0] - t[0] as f32;
            let dy = track.to[1] - track.from[1] - t[1] as f32;
            assert!(dx.hypot(dy) < 0.15, "{track:?}");
        }
    }
    assert!(ok >= 3, "{tracks:?}");
}

#[test]
fn forward_backward_rejects_occluded_points() {
    let texture = Texture::new(11);
    let other = Texture::new(12);
    let a = render(&texture, W, H, 1.0, [0.0, 0.0]);
    let mut b = render(&texture, W, H, 1.0, [0.5, 0.5]);
    let occluder = render(&other, W, H, 1.0, [0.0, 0.0]);
    for y in 0..H {
        b.row_mut(y)[..W / 2].copy_from_slice(&occluder.view().row(y)[..W / 2]);
    }
    let (pa, pb) = pyramids(a.view(), b.view());
    let points = corners(a.view(), FastConfig::default());
    let mut tracker = LkTracker::new(LkConfig::default()).unwrap();
    let mut tracks = Vec::new();
    tracker.track(&pa, &pb, points.iter().copied(), &mut tracks);
    let mut rejected = 0;
    for track in &tracks {
        if track.from[0] < (W / 2 - 8) as f32 {
            if track.is_tracked() {
                let dx = track.to[0] - track.from[0] - 0.5;
                let dy = track.to[1] - track.from[1] - 0.5;
                // A track accepted in the occluded half must still be right
                // by chance (texture matches are possible but rare).
                assert!(dx.hypot(dy) > 1.0 || dx.hypot(dy) < 0.5);
            } else {
                rejected += 1;
            }
        }
    }
    assert!(rejected >= 10, "only {rejected} rejected: {tracks:?}");
    // The full pyramidal backward track rejects them as well.
    let mut full = LkTracker::new(LkConfig {
        backward_from_start: false,
        ..LkConfig::default()
    })
    .unwrap();
    let mut full_tracks = Vec::new();
    full.track(&pa, &pb, points.iter().copied(), &mut full_tracks);
    let occluded_rejected = |ts: &[Track]| {
        ts.iter()
            .filter(|t| t.from[0] < (W / 2 - 8) as f32 && !t.is_tracked())
            .count()
    };
    assert!(occluded_rejected(&full_tracks) >= 10);
    // The check itself: without it, more occluded points are accepted.
    let mut loose = LkTracker::new(LkConfig {
        forward_backward_threshold_px: None,
        ..LkConfig::default()
    })
    .unwrap();
    let mut loose_tracks = Vec::new();
    loose.track(&pa, &pb, points.iter().copied(), &mut loose_tracks);
    let accepted = |ts: &[Track]| ts.iter().filter(|t| t.is_tracked()).count();
    assert!(accepted(&loose_tracks) > accepted(&tracks));
    assert!(
        tracks
            .iter()
            .any(|t| t.status == TrackStatus::ForwardBackwardFailed)
    );
}

#[test]
fn flat_window_is_lost_and_far_points_leave_the_image() {
    let flat = crate::GrayBuffer::new(64, 48).unwrap();
    let (pa, pb) = pyramids(flat.view(), flat.view());
    let mut tracker = LkTracker::new(LkConfig::default()).unwrap();
    let mut tracks = Vec::new();
    tracker.track(&pa, &pb, [[30.0, 20.0], [f32::NAN, 1.0]], &mut tracks);
    assert_eq!(tracks[0].status, TrackStatus::Lost);
    assert!(!tracks[1].is_tracked());

    let texture = Texture::new(3);
    let a = render(&texture, 64, 48, 1.0, [0.0, 0.0]);
    let b = render(&texture, 64, 48, 1.0, [-3.0, 0.0]);
    let (pa, pb) = pyramids(a.view(), b.view());
    tracker.track(&pa, &pb, [[1.0, 20.0], [1e9, 1e9]], &mut tracks);
    assert_eq!(tracks[0].status, TrackStatus::OutOfImage);
    assert!(!tracks[1].is_tracked());
}

#[test]
fn clamped_rows_repeat_the_edges() {
    let row: Vec<u8> = (10..20).collect();
    for x0 in [-30isize, -12, -3, 0, 4, 8, 9, 10, 25] {
        let mut out = [0u8; 12];
        clamped_row(&row, x0, &mut out);
        for (i, &value) in out.iter().enumerate() {
            let expected = row[(x0 + i as isize).clamp(0, 9) as usize];
            assert_eq!(value, expected, "x0 {x0}, i {i}");
        }
    }
}

/// Golden digest of the tracks of FAST corners (offset to subpixel start
/// points) over three frame pairs of an approach, for windows 7, 11 (the
/// narrow kernel), 25 (16-cell blocks, two per row), 31 and 63 (rows of
/// more than two blocks: two passes), as computed by the scalar tracker
/// before the vector kernels (commit `81412fb`). Every bit of every
/// position and residual, and every status, must be unchanged.
#[test]
fn tracks_match_the_golden_digest_of_the_scalar_tracker() {
    assert_eq!(track_digest([0.3, -0.2], &[]), (750, 0x8b13_8328_6ad6_57c3));
}

/// The same on the integer FAST corners themselves (whose templates and
/// backward iterations fall on source pixels, the copy paths), and on
/// integer points at the border and outside it (staged windows): the
/// digest of the tracker of `7b9c4bc`, before the copy paths.
#[test]
fn tracks_of_integer_corners_match_the_golden_digest() {
    let edges = [
        [0.0, 0.0],
        [1.0, 60.0],
        [158.0, 2.0],
        [80.0, 119.0],
        [-3.0, 50.0],
        [161.0, 70.0],
    ];
    assert_eq!(
        track_digest([0.0, 0.0], &edges),
        (GOLDEN_INTEGER.0, GOLDEN_INTEGER.1)
    );
}

/// Count and digest of [`track_digest`] on integer corners at `7b9c4bc`.
const GOLDEN_INTEGER: (usize, u64) = (840, 0x9a7e_927f_f18e_6a30);

/// FNV-1a digest of every position, residual and status of the tracks of
/// the FAST corners (shifted by `offset`) and of `extra` points, over
/// three frame pairs and windows 7, 11, 25, 31 and 63; and the track count.
fn track_digest(offset: [f32; 2], extra: &[[f32; 2]]) -> (usize, u64) {
    let frames = crate::synthetic::approach_sequence(&Texture::new(2), 160, 120, 4);
    let (mut digest, mut count) = (0xcbf2_9ce4_8422_2325_u64, 0usize);
    for window_size in [7, 11, 25, 31, 63] {
        let mut detector = FastDetector::new(FastConfig::default()).unwrap();
        // The kernels' arithmetic: the interpolation correction, which
        // moves the positions on purpose, is tested on its own.
        let mut tracker = LkTracker::new(LkConfig {
            window_size,
            interpolation_correction: false,
            ..LkConfig::default()
        })
        .unwrap();
        let mut tracks = Vec::new();
        for pair in frames.windows(2) {
            let (a, b) = pyramids(pair[0].view(), pair[1].view());
            let points: Vec<[f32; 2]> = detector
                .detect(pair[0].view())
                .iter()
                .map(|c| [c.x as f32 + offset[0], c.y as f32 + offset[1]])
                .chain(extra.iter().copied())
                .collect();
            tracker.track(&a, &b, points, &mut tracks);
            for t in &tracks {
                let status = format!("{:?}", t.status);
                let bits = [t.to[0], t.to[1], t.residual].map(|v| u64::from(v.to_bits()));
                for value in bits.into_iter().chain(status.bytes().map(u64::from)) {
                    digest = (digest ^ value).wrapping_mul(0x0100_0000_01b3);
                }
                count += 1;
            }
        }
    }
    (count, digest)
}

#[test]
fn specialised_strides_match_the_run_time_stride() {
    // The code compiled for a fixed stride and the same code with the
    // stride read at run time give identical tracks, for each window
    // size that has a specialisation and one that has not.
    let texture = Texture::new(4);
    let a = render(&texture, W, H, 1.0, [0.0, 0.0]);
    let b = render(&texture, W, H, 1.03, [1.7, -2.2]);
    let (pa, pb) = pyramids(a.view(), b.view());
    let points: Vec<[f32; 2]> = (0..40)
        .map(|k| [(k * 37 % 150) as f32 + 2.5, (k * 23 % 110) as f32 + 4.0])
        .collect();
    for window_size in [7, 9, 11, 13, 15, 21] {
        let mut tracker = LkTracker::new(LkConfig {
            window_size,
            ..LkConfig::default()
        })
        .unwrap();
        let (mut specialised, mut run_time) = (Vec::new(), Vec::new());
        tracker.track(&pa, &pb, points.iter().copied(), &mut specialised);
        tracker.track_points::<0, _>(&pa, &pb, points.iter().copied(), &mut run_time);
        // Bitwise, so that the NaN residual of a lost track compares.
        let bits = |t: &Track| {
            (
                t.from.map(f32::to_bits),
                t.to.map(f32::to_bits),
                t.status,
                t.residual.to_bits(),
            )
        };
        let (s, r): (Vec<_>, Vec<_>) = (
            specialised.iter().map(bits).collect(),
            run_time.iter().map(bits).collect(),
        );
        assert_eq!(s, r, "window {window_size}");
        let tracked = specialised.iter().filter(|t| t.is_tracked()).count();
        assert!(tracked >= 20, "window {window_size}: {tracked} tracked");
    }
}

#[test]
fn fixed_position_matches_floor_and_round() {
    let halves = [0.5f32 / 256.0, 1.5 / 256.0, 255.5 / 256.0, 0.0, 1.0 - 1e-7];
    // Pseudo-random coordinates in ±350 px (a 64-bit LCG's top bits).
    let mut state = 0x9e37_79b9_7f4a_7c15u64;
    let mut values: Vec<f32> = (0..20_000)
        .map(|_| {
            state = state
                .wrapping_mul(6_364_136_223_846_793_005)
                .wrapping_add(1_442_695_040_888_963_407);
            ((state >> 40) as f32 / (1u64 << 24) as f32 - 0.5) * 700.0
        })
        .collect();
    values.extend(halves.iter().flat_map(|&h| [h, 17.0 + h, -3.0 + h, -h]));
    for v in values {
        let floor = v.floor();
        let mut fraction = ((v - floor) * 256.0).round() as i32;
        let mut integer = floor as isize;
        if fraction >= 256 {
            fraction = 0;
            integer += 1;
        }
        assert_eq!(fixed_position(v), (integer, fraction), "{v}");
    }
}

#[test]
fn fixed_point_sampling_matches_bilinear() {
    let texture = Texture::new(2);
    let frame = render(&texture, 40, 30, 1.0, [0.0, 0.0]);
    // 8 × 8 samples stored 9 apart (one padding column).
    // Room for the vector sampler's whole blocks past the 72 cells.
    let mut fixed = [0i16; 8 * 9 + BLOCK];
    let mut float = [0f32; 8 * 8];
    let mut source = vec![0u8; staging_len(9, 8)];
    for (x, y) in [(3.3f32, 4.7f32), (-2.5, 1.25), (35.9, 26.1), (10.0, 10.0)] {
        assert!(sample_fixed::<0>(
            frame.view(),
            (x, y),
            (9, 8 * 9),
            &mut fixed,
            &mut source
        ));
        sample_patch(frame.view(), x, y, 8, &mut float);
        let real = fixed[..8 * 9].chunks_exact(9).flat_map(|row| &row[..8]);
        for (f, g) in real.zip(&float) {
            let value = f64::from(*f) / VALUE_SCALE;
            assert!(
                (value - f64::from(*g)).abs() < 1.1,
                "{value} vs {g} at {x},{y}"
            );
        }
    }
}

#[test]
fn sampling_is_exact_on_integer_positions_and_clamps() {
    let data: Vec<u8> = (0..20).collect();
    let image = GrayImage::from_slice(&data, 5, 4).unwrap();
    let mut out = [0.0f32; 4];
    sample_patch(image, 1.0, 1.0, 2, &mut out);
    assert_eq!(out, [6.0, 7.0, 11.0, 12.0]);
    sample_patch(image, 0.5, 0.0, 2, &mut out);
    assert_eq!(out, [0.5, 1.5, 5.5, 6.5]);
    sample_patch(image, -2.0, -2.0, 2, &mut out);
    assert_eq!(out, [0.0, 0.0, 0.0, 0.0]);
    sample_patch(image, 3.5, 3.0, 2, &mut out);
    assert_eq!(out, [18.5, 19.0, 18.5, 19.0]);
}

/// The portable interpolation, cell by cell: `out[i] = (w00·top[i] + w01·top[i+1] + w10·bottom[i] + w11·bottom[i+1])
/// >> (WEIGHT_BITS − VALUE_FRACTION_BITS)` in `u16` (the weights sum to
/// 256, so the sum is at most 255 · 256); `top` and `bottom` are one longer
/// than `out` (`bottom` is `top` one grid row further on).
fn interpolate(top: &[u8], bottom: &[u8], weights: [u16; 4], out: &mut [i16]) {
    let [w00, w01, w10, w11] = weights;
    let len = out.len();
    let (Some(a), Some(b), Some(c), Some(d)) = (
        top.get(..len),
        top.get(1..len + 1),
        bottom.get(..len),
        bottom.get(1..len + 1),
    ) else {
        return;
    };
    for ((((value, &a), &b), &c), &d) in out.iter_mut().zip(a).zip(b).zip(c).zip(d) {
        let sum = u16::from(a)
            .wrapping_mul(w00)
            .wrapping_add(u16::from(b).wrapping_mul(w01))
            .wrapping_add(u16::from(c).wrapping_mul(w10))
            .wrapping_add(u16::from(d).wrapping_mul(w11));
        *value = (sum >> (WEIGHT_BITS - VALUE_FRACTION_BITS)) as i16;
    }
}

/// The portable sampling (clamped source copy, then one flat
/// interpolation) of `cells` cells of the grid at `(x, y)`, rows `stride`
/// apart: the reference of the vector sampler.
fn portable_samples(
    image: GrayImage<'_>,
    (x, y): (f32, f32),
    stride: usize,
    cells: usize,
) -> Vec<i16> {
    let rows = cells.div_ceil(stride);
    let ((x0, y0), weights) = grid_position(x, y);
    let mut source = vec![0u8; (rows + 1) * stride + 1];
    for (row, destination) in source.chunks_exact_mut(stride).take(rows + 1).enumerate() {
        let yy = (y0 + row as isize).clamp(0, image.height() as isize - 1) as usize;
        clamped_row(image.row(yy), x0, destination);
    }
    let mut out = vec![0i16; cells];
    interpolate(
        &source[..cells + 1],
        &source[stride..stride + cells + 1],
        weights,
        &mut out,
    );
    out
}

/// The exact cells (the first `stride − 1` of each row) of a sampling.
fn exact_cells(samples: &[i16], stride: usize, cells: usize) -> Vec<i16> {
    samples[..cells]
        .chunks(stride)
        .flat_map(|row| &row[..row.len().min(stride - 1)])
        .copied()
        .collect()
}

#[test]
fn vector_sampling_matches_the_portable_sampling() {
    let frame = render(&Texture::new(5), 61, 47, 1.0, [0.0, 0.0]);
    let image = frame.view();
    let mut source = vec![0u8; staging_len(40, 7)];
    for stride in [4, 10, 14, 17, 18, 24, 33, 40] {
        let cells = 7 * stride;
        let mut out = vec![0i16; cells + BLOCK];
        let mut rng = crate::rng::SeededRng::new(stride as u64);
        let mut coordinate =
            |low: f32, high: f32| low + (high - low) * (rng.next_u64() % 10_000) as f32 / 10_000.0;
        for step in 0..600 {
            // Inside, at every border and beyond it, at many fractions;
            // every 4th grid ends on the image's last row or column (where
            // a vector block would read past the image).
            let (x, y) = match step % 4 {
                0 => (
                    coordinate(-8.0, 62.0),
                    (47 - 8) as f32 + coordinate(-0.2, 0.99),
                ),
                1 => (
                    (61 - stride) as f32 + coordinate(-2.0, 0.99),
                    coordinate(-8.0, 48.0),
                ),
                _ => (coordinate(-8.0, 62.0), coordinate(-8.0, 48.0)),
            };
            // Every 5th grid on source pixels (the copy path), inside the
            // image and across its borders.
            let (x, y) = if step % 5 == 4 {
                (x.round(), y.round())
            } else {
                (x, y)
            };
            assert!(sample_fixed::<0>(
                image,
                (x, y),
                (stride, cells),
                &mut out,
                &mut source
            ));
            assert_eq!(
                exact_cells(&out, stride, cells),
                exact_cells(
                    &portable_samples(image, (x, y), stride, cells),
                    stride,
                    cells
                ),
                "stride {stride} at ({x}, {y})"
            );
        }
    }
}

#[test]
fn vector_sampling_declines_a_short_output() {
    let frame = render(&Texture::new(5), 64, 48, 1.0, [0.0, 0.0]);
    let image = frame.view();
    let at = |x: usize, y: usize| &image.data()[y * image.stride() + x..];
    let grid = Grid::new(at(3, 3), image.stride(), [64, 64, 64, 64]);
    // Three rows of 14 need 2 · 14 + 16 cells.
    assert!(!vector::sample_rows(&grid, 3, 14, &mut [0i16; 2 * 14 + 15]));
    assert!(vector::sample_rows(&grid, 3, 14, &mut [0i16; 2 * 14 + 16]));
    // The same for a grid on source pixels (copied, not interpolated).
    let on_pixels = Grid::new(at(3, 3), image.stride(), [256, 0, 0, 0]);
    assert!(!vector::sample_rows(
        &on_pixels,
        3,
        14,
        &mut [0i16; 2 * 14 + 15]
    ));
    let mut copied = [0i16; 2 * 14 + 16];
    assert!(vector::sample_rows(&on_pixels, 3, 14, &mut copied));
    assert_eq!(copied[14], i16::from(at(3, 4)[0]) << 3);
    // A grid reaching the last image row cannot read the row below it.
    let bottom = Grid::new(at(3, 45), image.stride(), [64, 64, 64, 64]);
    assert!(!vector::sample_rows(&bottom, 3, 14, &mut [0i16; 64]));
}

/// Slow reference sums in `i64`, one cell at a time.
fn reference_moments(grad_x: &[i16], grad_y: &[i16]) -> [i64; 3] {
    let mut sums = [0i64; 3];
    for (&gx, &gy) in grad_x.iter().zip(grad_y) {
        let (gx, gy) = (i64::from(gx), i64::from(gy));
        sums[0] += gx * gx;
        sums[1] += gx * gy;
        sums[2] += gy * gy;
    }
    sums
}

fn reference_mismatch(t: &[i16], p: &[i16], grad_x: &[i16], grad_y: &[i16]) -> (i64, i64) {
    let (mut sx, mut sy) = (0i64, 0i64);
    for (((&t, &p), &gx), &gy) in t.iter().zip(p).zip(grad_x).zip(grad_y) {
        let difference = i64::from(t) - i64::from(p);
        sx += difference * i64::from(gx);
        sy += difference * i64::from(gy);
    }
    (sx, sy)
}

fn reference_stats_sums(t: &[i16], p: &[i16], mask: &[i16]) -> [i64; 6] {
    let mut sums = [0i64; 6];
    for ((&t, &p), &m) in t.iter().zip(p).zip(mask) {
        let (t, p) = (i64::from(t & m), i64::from(p & m));
        for (sum, term) in sums
            .iter_mut()
            .zip([(t - p).abs(), t, p, t * t, p * p, t * p])
        {
            *sum += term;
        }
    }
    sums
}

/// Window-like arrays: `len` cells (a multiple of 8) in `±limit`.
fn cells(len: usize, limit: i16) -> impl Strategy<Value = Vec<i16>> {
    prop::collection::vec(-limit..=limit, len)
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    /// The vector sums equal the slow `i64` sums, up to the extreme values
    /// the tracker can produce (samples 0..=2040, gradients ±2040) and over
    /// arrays longer than one exact chunk (the largest window, 63 × 66).
    #[test]
    fn vector_sums_match_the_slow_sums(
        len in (1usize..600).prop_map(|k| 8 * k),
        extreme in any::<bool>(),
        seed in any::<u64>(),
    ) {
        let mut rng = crate::rng::SeededRng::new(seed);
        let mut draw = |low: i16, high: i16| -> Vec<i16> {
            (0..len)
                .map(|_| {
                    let r = rng.next_u64();
                    match extreme {
                        true if r & 1 == 0 => low,
                        true => high,
                        false => low + (r % (high - low + 1) as u64) as i16,
                    }
                })
                .collect()
        };
        let (gx, gy) = (draw(-2040, 2040), draw(-2040, 2040));
        let (t, p) = (draw(0, 2040), draw(0, 2040));
        let mask = draw(-1, 0);
        prop_assert_eq!(sums::mismatch(&t, &p, &gx, &gy), reference_mismatch(&t, &p, &gx, &gy));
        prop_assert_eq!(sums::stats_sums(&t, &p, &mask), reference_stats_sums(&t, &p, &mask));
    }

    /// Sampling and summing in one pass, inside the image or across its
    /// border, at any position or on source pixels, gives the slow sums
    /// over the portably sampled window, and stores that window when asked.
    #[test]
    fn fused_mismatch_matches_sampling_then_summing(
        n in (1usize..=31).prop_map(|k| 2 * k + 1),
        x in -20.0f32..70.0,
        y in -20.0f32..60.0,
        t in cells(2 * 4200, 2040),
        g in cells(2 * 4200, 2040),
        on_pixels in any::<bool>(),
    ) {
        // Half the grids on source pixels (the narrow kernel's copy path).
        let (x, y) = if on_pixels { (x.round(), y.round()) } else { (x, y) };
        let frame = render(&Texture::new(9), 64, 52, 1.0, [0.0, 0.0]);
        let stride = n + 3;
        let len = window_len(n, stride);
        let real = |k: usize| k / stride < n && k % stride < n;
        // Arrays as the tracker keeps them: slack after the window.
        let padded = len + vector::MAX_BLOCKS * BLOCK;
        let keep = |values: &[i16], offset: usize| -> Vec<i16> {
            (0..padded).map(|k| if real(k) { values[k + offset] } else { 0 }).collect()
        };
        let (gx, gy) = (keep(&g, 0), keep(&g, padded));
        let template = t[..padded].to_vec();
        let mut source = vec![0u8; staging_len(stride, n)];
        let grid = super::sampling::grid(frame.view(), (x, y), (stride, n), &mut source).unwrap();
        let mut patch = vec![0i16; len + BLOCK];
        let fused = vector::sample_mismatch(
            &grid, (n, stride), &vector::RowMask::new(n), &template, (&gx, &gy), Some(&mut patch),
        );
        // The independent reference: portable sampling, slow sums.
        let sampled = portable_samples(frame.view(), (x, y), stride, len);
        let expected = reference_mismatch(&template[..len], &sampled, &gx, &gy);
        if stride <= vector::MAX_BLOCKS * BLOCK {
            prop_assert_eq!(fused, Some(expected));
            let real_cells = |v: &[i16]| -> Vec<i16> { (0..len).filter(|&k| real(k)).map(|k| v[k]).collect() };
            prop_assert_eq!(real_cells(&patch), real_cells(&sampled));
        } else {
            prop_assert_eq!(fused, None);
        }
        // The narrow kernel (head and paired tails) for the sides it takes.
        let mut narrow_patch = vec![0i16; len + BLOCK];
        let narrow = super::narrow::sample_mismatch(
            &grid, (n, stride), &template, (&gx, &gy), Some(&mut narrow_patch),
        );
        if super::narrow::SIDES.contains(&n) {
            prop_assert_eq!(narrow, Some(expected));
            let real_cells = |v: &[i16]| -> Vec<i16> { (0..len).filter(|&k| real(k)).map(|k| v[k]).collect() };
            prop_assert_eq!(real_cells(&narrow_patch), real_cells(&sampled));
        } else {
            prop_assert_eq!(narrow, None);
        }
    }
}

/// The narrow kernel on grids on source pixels (its copy path), for every
/// side it takes and integer positions inside the image, at its edges and
/// past them (staged windows), with and without storing the window: the
/// slow sums over the portably sampled window.
#[test]
fn narrow_kernel_on_pixels_matches_the_slow_sums() {
    let frame = render(&Texture::new(9), 64, 52, 1.0, [0.0, 0.0]);
    let mut rng = crate::rng::SeededRng::new(11);
    for n in super::narrow::SIDES.filter(|n| n % 2 == 1) {
        let stride = n + 3;
        let len = window_len(n, stride);
        let padded = len + vector::MAX_BLOCKS * BLOCK;
        let real = |k: usize| k / stride < n && k % stride < n;
        let mut draw = |low: i16, high: i16| -> Vec<i16> {
            (0..padded)
                .map(|k| {
                    let value = low + (rng.next_u64() % (high - low + 1) as u64) as i16;
                    if real(k) || low >= 0 { value } else { 0 }
                })
                .collect()
        };
        let (template, gx, gy) = (draw(0, 2040), draw(-2040, 2040), draw(-2040, 2040));
        for (x, y) in [
            (20, 17),
            (0, 0),
            (-4, 30),
            (64 - n as i32, 52 - n as i32),
            (60, -3),
        ] {
            let (x, y) = (x as f32, y as f32);
            let mut source = vec![0u8; staging_len(stride, n)];
            let grid = super::sampling::grid(frame.view(), (x, y), (stride, n), &mut source);
            let grid = grid.unwrap();
            let sampled = portable_samples(frame.view(), (x, y), stride, len);
            let expected = reference_mismatch(&template[..len], &sampled, &gx, &gy);
            let kernel = |patch| {
                super::narrow::sample_mismatch(&grid, (n, stride), &template, (&gx, &gy), patch)
            };
            assert_eq!(kernel(None), Some(expected), "n {n} at ({x}, {y})");
            let mut patch = vec![0i16; len + BLOCK];
            assert_eq!(
                kernel(Some(&mut patch)),
                Some(expected),
                "n {n} at ({x}, {y})"
            );
            for k in (0..len).filter(|&k| real(k)) {
                assert_eq!(patch[k], sampled[k], "n {n} at ({x}, {y}), cell {k}");
            }
        }
    }
}

/// The flat sums at their largest, all products of one sign (`2040 · 2040`
/// each), over chunks either side of the 512 cells whose lanes are totalled
/// in `i32`: exact.
#[test]
fn flat_sums_stay_exact_at_the_extreme_products() {
    for len in [8, 504, 512, 520, 1024, 2056] {
        let (t, p, g) = (vec![2040i16; len], vec![0i16; len], vec![2040i16; len]);
        let expected = len as i64 * 2040 * 2040;
        assert_eq!(
            sums::mismatch(&t, &p, &g, &g),
            (expected, expected),
            "{len} cells"
        );
        let negative = vec![-2040i16; len];
        assert_eq!(
            sums::mismatch(&t, &p, &negative, &g),
            (-expected, expected),
            "{len} cells"
        );
        let mask = vec![-1i16; len];
        assert_eq!(
            sums::stats_sums(&t, &p, &mask),
            reference_stats_sums(&t, &p, &mask),
            "{len} cells"
        );
    }
}

/// Reference of the template gradient, cell by cell: the central
/// differences (not halved) and its interior, all
/// in window layout: cell `k` of the window is template cell
/// `k + stride + 1`. Padding cells get zero gradient (`mask`), so they drop
/// out of every sum; their interior value is left unmasked.
fn reference_template_gradient(
    template: &[i16],
    stride: usize,
    mask: &[i16],
    (grad_x, grad_y): (&mut [i16], &mut [i16]),
    inner: &mut [i16],
) {
    let len = mask.len();
    let (Some(left), Some(right), Some(up), Some(down), Some(centre)) = (
        template.get(stride..stride + len),
        template.get(stride + 2..stride + 2 + len),
        template.get(1..1 + len),
        template.get(2 * stride + 1..2 * stride + 1 + len),
        template.get(stride + 1..stride + 1 + len),
    ) else {
        return;
    };
    for (((gx, &r), &l), &m) in grad_x.iter_mut().zip(right).zip(left).zip(mask) {
        *gx = r.wrapping_sub(l) & m;
    }
    for (((gy, &d), &u), &m) in grad_y.iter_mut().zip(down).zip(up).zip(mask) {
        *gy = d.wrapping_sub(u) & m;
    }
    if let Some(inner) = inner.get_mut(..len) {
        inner.copy_from_slice(centre);
    }
}

#[test]
fn gradient_and_moments_in_one_pass_match_the_reference() {
    let mut rng = crate::rng::SeededRng::new(11);
    for n in [3usize, 7, 11, 15, 21, 31, 63] {
        let stride = n + 3;
        let len = window_len(n, stride);
        let mask = window_mask(n, stride);
        let template: Vec<i16> = (0..len + 2 * stride + 2)
            .map(|_| (rng.next_u64() % 2041) as i16)
            .collect();
        let (mut gx, mut gy) = (vec![0; len], vec![0; len]);
        let sums = sums::gradient_moments(&template, stride, &mask, (&mut gx, &mut gy));
        let (mut rx, mut ry, mut r_inner) = (vec![0; len], vec![0; len], vec![0; len]);
        reference_template_gradient(&template, stride, &mask, (&mut rx, &mut ry), &mut r_inner);
        assert_eq!((&gx, &gy), (&rx, &ry), "window {n}");
        assert_eq!(sums, reference_moments(&rx, &ry), "window {n}");
    }
}

#[test]
fn gradient_moments_stay_exact_at_the_extreme_gradients() {
    // Columns (then rows) 0, 0, 2040, 2040, …: every central difference is
    // ±2040, the largest the tracker can produce, over windows whose totals
    // are added in i32 (up to 21: 504 cells, the largest such sum) or in
    // i64 (23 and up), and over the largest window (more cells than one
    // exact chunk).
    for n in [11, 21, 23, MAX_WINDOW_SIZE] {
        let stride = n + 3;
        let len = window_len(n, stride);
        let mask = window_mask(n, stride);
        for along_x in [true, false] {
            let template: Vec<i16> = (0..len + 2 * stride + 2)
                .map(|k| {
                    let phase = if along_x { k % stride } else { k / stride };
                    if phase % 4 >= 2 { 2040 } else { 0 }
                })
                .collect();
            let (mut gx, mut gy) = (vec![0; len], vec![0; len]);
            let sums = sums::gradient_moments(&template, stride, &mask, (&mut gx, &mut gy));
            let (mut rx, mut ry, mut r_inner) = (vec![0; len], vec![0; len], vec![0; len]);
            reference_template_gradient(&template, stride, &mask, (&mut rx, &mut ry), &mut r_inner);
            let big = if along_x { &rx } else { &ry };
            assert!(
                big.iter()
                    .zip(&mask)
                    .all(|(&g, &m)| m == 0 || g.abs() == 2040)
            );
            assert_eq!(sums, reference_moments(&rx, &ry));
            let expected = (n * n) as i64 * 2040 * 2040;
            assert_eq!(if along_x { sums[0] } else { sums[2] }, expected, "n = {n}");
        }
    }
}

#[test]
fn large_windows_track_a_known_translation() {
    // Windows of more than two 16-cell blocks per row take the two-pass
    // path (sample, then sum).
    let texture = Texture::new(6);
    let (w, h) = (200, 160);
    let a = render(&texture, w, h, 1.0, [0.0, 0.0]);
    let b = render(&texture, w, h, 1.0, [1.3, -0.6]);
    let (pa, pb) = pyramids(a.view(), b.view());
    for window_size in [31, 45, 63] {
        let mut tracker = LkTracker::new(LkConfig {
            window_size,
            levels: 2,
            ..LkConfig::default()
        })
        .unwrap();
        let points: Vec<[f32; 2]> = (0..12)
            .map(|k| [60.0 + (k % 4) as f32 * 27.5, 55.0 + (k / 4) as f32 * 25.0])
            .collect();
        let mut tracks = Vec::new();
        tracker.track(&pa, &pb, points.iter().copied(), &mut tracks);
        let mut errors = tracked_errors(&tracks, (w, h), (1.0, [1.3, -0.6]));
        assert!(
            errors.len() >= 10,
            "window {window_size}: {} tracked",
            errors.len()
        );
        let (median, _) = summary(&mut errors);
        assert!(
            median < 0.05,
            "window {window_size}: median error {median} px"
        );
    }
}

/// The texture test is on the mean per pixel, `G / N`: a window of
/// `128 + A·(sin(2πx/8) + sin(2πy/8))` has gradients of about
/// `A·sin(π/4)·cos(…)` per axis, an isotropic `G / N` near `A²/4` = 16
/// gray levels² per pixel² at A = 8. Tracked with bounds of 4, lost with
/// bounds of 64.
#[test]
fn the_texture_test_is_on_the_mean_per_pixel() {
    let (w, h) = (64, 48);
    let amplitude = 8.0;
    let pixels: Vec<u8> = (0..w * h)
        .map(|i| {
            let (x, y) = ((i % w) as f64, (i / w) as f64);
            let phase = core::f64::consts::TAU / 8.0;
            (128.0 + amplitude * ((phase * x).sin() + (phase * y).sin())).round() as u8
        })
        .collect();
    let frame = GrayImage::from_slice(&pixels, w, h).unwrap();
    let mut pyramid = Pyramid::new();
    pyramid.build(frame, 1);
    let status = |bound: f32| {
        let mut tracker = LkTracker::new(LkConfig {
            levels: 1,
            min_eigenvalue: bound,
            min_eigenvalue_isotropic: bound,
            ..LkConfig::default()
        })
        .unwrap();
        let mut tracks = Vec::new();
        tracker.track(&pyramid, &pyramid, [[30.0, 22.0]], &mut tracks);
        tracks[0].status
    };
    assert_eq!(status(4.0), TrackStatus::Converged);
    assert_eq!(status(64.0), TrackStatus::Lost);
}

/// A window may hang over the image by up to half its side: a point
/// a quarter pixel beyond the right edge's limit is out of the image.
#[test]
fn the_window_may_hang_over_the_edge_by_half_its_side() {
    let texture = Texture::new(3);
    let frame = render(&texture, 64, 48, 1.0, [0.0, 0.0]);
    let mut pyramid = Pyramid::new();
    pyramid.build(frame.view(), 1);
    let mut tracker = LkTracker::new(LkConfig {
        levels: 1,
        ..LkConfig::default()
    })
    .unwrap();
    let half = (LkConfig::default().window_size / 2) as f32;
    let mut tracks = Vec::new();
    tracker.track(
        &pyramid,
        &pyramid,
        [[63.0 + half + 0.25, 20.0]],
        &mut tracks,
    );
    assert_eq!(tracks[0].status, TrackStatus::OutOfImage, "{:?}", tracks[0]);
}

/// Mean error along x (pixels) of the tracks of the FAST corners of a
/// frame into the same frame shifted right by `shift_px`, with `config`.
fn mean_shift_error(config: LkConfig, shift_px: f64) -> f64 {
    let texture = Texture::new(3);
    let a = render(&texture, W, H, 1.0, [0.0, 0.0]);
    let b = render(&texture, W, H, 1.0, [shift_px, 0.0]);
    let (pa, pb) = pyramids(a.view(), b.view());
    let points = corners(a.view(), FastConfig::default());
    let mut tracker = LkTracker::new(config).unwrap();
    let mut tracks = Vec::new();
    tracker.track(&pa, &pb, points.iter().copied(), &mut tracks);
    let errors: Vec<f64> = tracks
        .iter()
        .filter(|t| t.is_tracked())
        .map(|t| f64::from(t.to[0] - t.from[0]) - shift_px)
        .collect();
    assert!(errors.len() >= 20, "{} tracked", errors.len());
    errors.iter().sum::<f64>() / errors.len() as f64
}

/// Bilinear interpolation lags at a fractional position, so plain LK
/// over-shoots sub-pixel shifts towards the half pixel (about
/// `+k·sin 2πδ`, k ≈ 0.01 px on this texture): the correction removes
/// most of it, at every fraction.
#[test]
fn interpolation_correction_removes_the_bilinear_lag() {
    let plain = LkConfig {
        interpolation_correction: false,
        ..LkConfig::default()
    };
    let (mut worst_plain, mut worst_corrected) = (0.0f64, 0.0f64);
    for shift_px in [0.1, 0.2, 0.3, 0.7, 0.8, 0.9, 1.2, 2.8] {
        let before = mean_shift_error(plain, shift_px);
        let after = mean_shift_error(LkConfig::default(), shift_px);
        // The lag's sign: too far towards the half pixel.
        let towards_half = if shift_px.fract() < 0.5 { 1.0 } else { -1.0 };
        assert!(before * towards_half > 0.003, "{shift_px}: {before}");
        assert!(
            after.abs() < 0.4 * before.abs(),
            "{shift_px}: {after} vs {before}"
        );
        worst_plain = worst_plain.max(before.abs());
        worst_corrected = worst_corrected.max(after.abs());
    }
    assert!(
        worst_corrected < 0.003,
        "{worst_corrected} (plain {worst_plain})"
    );
}

/// What a small expansion with a slow drift (a slow descent seen at a high
/// frame rate) looks like: the tracks' scale, fitted against the truth, is
/// over-estimated by about 6 % without the correction, within 2 % (1.2 %)
/// with it.
#[test]
fn interpolation_correction_keeps_small_expansions_to_scale() {
    let texture = Texture::new(5);
    let (scale, drift) = (1.002, [0.12, 0.05]);
    let a = render(&texture, W, H, 1.0, [0.0, 0.0]);
    let b = render(&texture, W, H, scale, drift);
    let (pa, pb) = pyramids(a.view(), b.view());
    let points = corners(a.view(), FastConfig::default());
    let centre = [(W as f64 - 1.0) / 2.0, (H as f64 - 1.0) / 2.0];
    let fitted_scale = |config: LkConfig| {
        let mut tracker = LkTracker::new(config).unwrap();
        let mut tracks = Vec::new();
        tracker.track(&pa, &pb, points.iter().copied(), &mut tracks);
        // Least squares of (to − truth's translation) = s · (from − c).
        let (mut num, mut den) = (0.0, 0.0);
        for t in tracks.iter().filter(|t| t.is_tracked()) {
            for axis in 0..2 {
                let r = f64::from(t.from[axis]) - centre[axis];
                num += r * (f64::from(t.to[axis]) - centre[axis] - drift[axis]);
                den += r * r;
            }
        }
        num / den
    };
    let relative_error = |s: f64| ((s - 1.0) - (scale - 1.0)) / (scale - 1.0);
    let plain = relative_error(fitted_scale(LkConfig {
        interpolation_correction: false,
        ..LkConfig::default()
    }));
    let corrected = relative_error(fitted_scale(LkConfig::default()));
    assert!(plain > 0.03, "{plain}");
    assert!(corrected.abs() < 0.02, "{corrected} (plain {plain})");
}

/// Without motion the corrected track stays on its start (within 0.001
/// px): the backward track half a pixel off lands back on its own start.
/// (The sign of the correction is tested on moving frames above.)
#[test]
fn interpolation_correction_leaves_still_points_in_place() {
    let texture = Texture::new(6);
    let a = render(&texture, W, H, 1.0, [0.0, 0.0]);
    let (pa, pb) = pyramids(a.view(), a.view());
    let points = corners(a.view(), FastConfig::default());
    let mut tracker = LkTracker::new(LkConfig::default()).unwrap();
    let mut tracks = Vec::new();
    tracker.track(&pa, &pb, points.iter().copied(), &mut tracks);
    for t in tracks.iter().filter(|t| t.is_tracked()) {
        assert!((t.to[0] - t.from[0]).abs() < 1e-3, "{t:?}");
        assert!((t.to[1] - t.from[1]).abs() < 1e-3, "{t:?}");
    }
    assert!(tracks.iter().filter(|t| t.is_tracked()).count() >= 20);
}
