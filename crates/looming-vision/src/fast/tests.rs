//! Tests of the detector against brute-force references.
#![allow(clippy::unwrap_used)]

use super::*;
use crate::GrayBuffer;
use crate::synthetic::{Texture, render};
use proptest::prelude::*;

/// Obviously correct segment test: some start with 9 pixels all
/// brighter or all darker.
fn reference_is_corner(image: GrayImage<'_>, x: usize, y: usize, t: i16) -> bool {
    let p = i16::from(image.get(x, y).unwrap());
    let values: Vec<i16> = CIRCLE
        .iter()
        .map(|(dx, dy)| {
            i16::from(
                image
                    .get((x as isize + dx) as usize, (y as isize + dy) as usize)
                    .unwrap(),
            )
        })
        .collect();
    (0..16).any(|start| {
        (0..9).all(|k| values[(start + k) % 16] > p + t)
            || (0..9).all(|k| values[(start + k) % 16] < p - t)
    })
}

/// Reference score: largest t that still passes.
fn reference_score(image: GrayImage<'_>, x: usize, y: usize) -> u8 {
    (0..=255i16)
        .rev()
        .find(|&t| reference_is_corner(image, x, y, t))
        .map_or(0, |t| t as u8)
}

fn reference_candidates(
    image: GrayImage<'_>,
    threshold: u8,
    border: usize,
    nms: bool,
) -> Vec<Corner> {
    let (w, h) = (image.width(), image.height());
    let border = border.max(3);
    let mut map = vec![0u8; w * h];
    for y in border..h.saturating_sub(border) {
        for x in border..w.saturating_sub(border) {
            if reference_is_corner(image, x, y, i16::from(threshold.max(1))) {
                map[y * w + x] = reference_score(image, x, y);
            }
        }
    }
    let mut out = Vec::new();
    for y in 0..h {
        for x in 0..w {
            let s = map[y * w + x];
            if s == 0 {
                continue;
            }
            if nms {
                let mut keep = true;
                for dy in -1isize..=1 {
                    for dx in -1isize..=1 {
                        if dx == 0 && dy == 0 {
                            continue;
                        }
                        let n = map[((y as isize + dy) as usize) * w + (x as isize + dx) as usize];
                        let earlier = dy < 0 || (dy == 0 && dx < 0);
                        if (earlier && n >= s) || n > s {
                            keep = false;
                        }
                    }
                }
                if !keep {
                    continue;
                }
            }
            out.push(Corner {
                x: x as u32,
                y: y as u32,
                score: s,
            });
        }
    }
    out
}

#[test]
fn isolated_dark_pixel_score() {
    let mut pixels = [200u8; 49];
    pixels[24] = 100;
    let image = GrayImage::from_slice(&pixels, 7, 7).unwrap();
    assert_eq!(corner_score(image, 3, 3), 99);
    assert_eq!(reference_score(image, 3, 3), 99);
    assert_eq!(corner_score(image, 2, 3), 0);
}

#[test]
fn arc_of_eight_is_not_a_corner_but_nine_is() {
    for arc in [8usize, 9, 12] {
        let mut buffer = GrayBuffer::new(7, 7).unwrap();
        buffer.as_mut_slice().fill(100);
        for (dx, dy) in CIRCLE.iter().take(arc) {
            buffer.row_mut((3 + dy) as usize)[(3 + dx) as usize] = 160;
        }
        let score = corner_score(buffer.view(), 3, 3);
        assert_eq!(score > 0, arc >= 9, "arc {arc}");
        if arc >= 9 {
            assert_eq!(score, 59);
        }
    }
}

#[test]
fn textured_frame_matches_reference() {
    let frame = render(&Texture::new(3), 64, 48, 1.0, [0.0, 0.0]);
    let mut detector = FastDetector::new(FastConfig::default()).unwrap();
    for nms in [false, true] {
        detector.config.nonmax_suppression = nms;
        let fast = detector.detect_candidates(frame.view(), 10).to_vec();
        let reference = reference_candidates(frame.view(), 10, 4, nms);
        assert!(!reference.is_empty());
        assert_eq!(fast, reference, "nms {nms}");
    }
}

#[test]
fn selection_respects_cap_distance_and_order() {
    let frame = render(&Texture::new(5), 160, 120, 1.0, [0.0, 0.0]);
    let config = FastConfig {
        adaptive: None,
        threshold: 8,
        ..FastConfig::default()
    };
    let mut detector = FastDetector::new(config).unwrap();
    let corners = detector.detect(frame.view()).to_vec();
    assert_eq!(corners.len(), config.max_corners);
    for (i, a) in corners.iter().enumerate() {
        for b in &corners[i + 1..] {
            let d2 = (a.x as f32 - b.x as f32).powi(2) + (a.y as f32 - b.y as f32).powi(2);
            assert!(d2 >= 25.0);
            assert!(a.score >= b.score);
        }
    }
    // Spread: every grid cell has some corner.
    for cell in 0..12 {
        let (cx, cy) = (cell % 4, cell / 4);
        assert!(
            corners
                .iter()
                .any(|c| (c.x as usize * 4 / 160) == cx && (c.y as usize * 3 / 120) == cy)
        );
    }
}

#[test]
fn adaptive_threshold_moves_towards_band() {
    let frame = render(&Texture::new(1), 160, 120, 1.0, [0.0, 0.0]);
    let mut detector = FastDetector::new(FastConfig {
        threshold: 60,
        ..FastConfig::default()
    })
    .unwrap();
    for _ in 0..30 {
        detector.detect(frame.view());
    }
    let count = detector.candidates().len();
    let a = AdaptiveThreshold::default();
    assert!(
        (a.target_min..=a.target_max).contains(&count) || detector.threshold() == a.min_threshold,
        "{count} candidates at threshold {}",
        detector.threshold()
    );
}

#[test]
fn tiny_and_blank_images_give_nothing() {
    let mut detector = FastDetector::new(FastConfig::default()).unwrap();
    let blank = GrayBuffer::new(5, 5).unwrap();
    assert!(detector.detect(blank.view()).is_empty());
    let blank = GrayBuffer::new(50, 40).unwrap();
    assert!(detector.detect(blank.view()).is_empty());
}

/// Random image with few gray levels (ties and corners are common).
fn random_image(seed: u64, width: usize, height: usize, levels: u32) -> Vec<u8> {
    let mut rng = crate::rng::SeededRng::new(seed);
    let step = 255 / (levels - 1);
    (0..width * height)
        .map(|_| (rng.next_below(levels) * step) as u8)
        .collect()
}

/// The selection as first written (comparison sort, restore by
/// search): returns the sorted candidates and the kept corners.
fn reference_select(
    config: &FastConfig,
    mut candidates: Vec<Corner>,
    width: usize,
    height: usize,
) -> (Vec<Corner>, Vec<Corner>) {
    let mut selected: Vec<Corner> = Vec::new();
    let max = config.max_corners;
    if max == 0 || candidates.is_empty() {
        return (candidates, selected);
    }
    candidates.sort_by(|a, b| {
        b.score
            .cmp(&a.score)
            .then(a.y.cmp(&b.y))
            .then(a.x.cmp(&b.x))
    });
    let cols = config.grid_cols.clamp(1, MAX_GRID_CELLS_PER_SIDE);
    let rows = config.grid_rows.clamp(1, MAX_GRID_CELLS_PER_SIDE);
    let mut cell_counts = vec![0usize; cols * rows];
    let quota = max.div_ceil(cols * rows);
    let min_distance = config.min_distance_px.max(0.0);
    let min_distance_sq = min_distance * min_distance;
    let far_enough = |selected: &[Corner], c: &Corner| {
        min_distance_sq <= 0.0
            || selected.iter().all(|s| {
                let dx = s.x as f32 - c.x as f32;
                let dy = s.y as f32 - c.y as f32;
                dx * dx + dy * dy >= min_distance_sq
            })
    };
    for candidate in candidates.iter_mut() {
        if selected.len() >= max {
            break;
        }
        let cell_x = (candidate.x as usize * cols / width.max(1)).min(cols - 1);
        let cell_y = (candidate.y as usize * rows / height.max(1)).min(rows - 1);
        let cell = cell_y * cols + cell_x;
        if cell_counts[cell] >= quota || !far_enough(&selected, candidate) {
            continue;
        }
        cell_counts[cell] += 1;
        selected.push(*candidate);
        candidate.score = 0;
    }
    for candidate in candidates.iter() {
        if selected.len() >= max {
            break;
        }
        if candidate.score == 0 || !far_enough(&selected, candidate) {
            continue;
        }
        selected.push(*candidate);
    }
    for kept in &selected {
        if let Some(c) = candidates
            .iter_mut()
            .find(|c| c.score == 0 && c.x == kept.x && c.y == kept.y)
        {
            c.score = kept.score;
        }
    }
    selected.sort_by(|a, b| {
        b.score
            .cmp(&a.score)
            .then(a.y.cmp(&b.y))
            .then(a.x.cmp(&b.x))
    });
    (candidates, selected)
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(48))]
    #[test]
    fn selection_equals_reference(
        seed in any::<u64>(),
        texture in 1u64..6,
        threshold in 1u8..40,
        max_corners in 1usize..80,
        min_distance_px in 0.0f32..12.0,
        grid_cols in 1usize..6,
        grid_rows in 1usize..5,
        nms in any::<bool>(),
    ) {
        let shift = [(seed % 7) as f64 * 0.7, (seed / 7 % 5) as f64 * 1.3];
        let frame = render(&Texture::new(texture), 96, 72, 1.0, shift);
        let config = FastConfig {
            threshold,
            nonmax_suppression: nms,
            min_distance_px,
            max_corners,
            grid_cols,
            grid_rows,
            adaptive: None,
            ..FastConfig::default()
        };
        let mut detector = FastDetector::new(config).unwrap();
        let raw = detector.detect_candidates(frame.view(), threshold).to_vec();
        let (sorted, kept) = reference_select(&config, raw, 96, 72);
        let corners = detector.detect(frame.view()).to_vec();
        prop_assert_eq!(corners, kept);
        prop_assert_eq!(detector.candidates(), &sorted[..]);
    }
}

#[test]
fn reused_detector_matches_reference_across_frames_and_sizes() {
    // The score ring is cleared lazily: frames of several sizes and
    // thresholds through one detector must each match the reference.
    let mut detector = FastDetector::new(FastConfig::default()).unwrap();
    let frames = [
        (render(&Texture::new(2), 80, 60, 1.0, [0.0, 0.0]), 12),
        (render(&Texture::new(4), 80, 60, 1.3, [2.5, 1.0]), 6),
        (render(&Texture::new(4), 80, 60, 1.3, [2.5, 1.0]), 30),
        (render(&Texture::new(3), 45, 70, 0.8, [0.0, 3.0]), 9),
        (render(&Texture::new(2), 80, 60, 1.0, [0.0, 0.0]), 12),
    ];
    for nms in [true, false] {
        detector.config.nonmax_suppression = nms;
        for (frame, threshold) in &frames {
            let fast = detector
                .detect_candidates(frame.view(), *threshold)
                .to_vec();
            let reference = reference_candidates(frame.view(), *threshold, 4, nms);
            assert!(!reference.is_empty());
            assert_eq!(fast, reference, "nms {nms}, threshold {threshold}");
        }
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(48))]
    /// Wider images than `fast_equals_reference`: several vector blocks
    /// per row, an overlapping last block, borders above 3.
    #[test]
    fn wide_fast_equals_reference(
        seed in any::<u64>(),
        width in 20usize..90,
        height in 7usize..30,
        threshold in 0u8..80,
        nms in any::<bool>(),
        levels in 2u32..6,
        border in 3usize..7,
    ) {
        let data = random_image(seed, width, height, levels);
        let image = GrayImage::from_slice(&data, width, height).unwrap();
        let mut detector = FastDetector::new(FastConfig {
            nonmax_suppression: nms,
            border_px: border,
            ..FastConfig::default()
        }).unwrap();
        // Twice through the same detector: buffers from the first call
        // must not leak into the second.
        for t in [threshold, threshold / 2] {
            let fast = detector.detect_candidates(image, t).to_vec();
            let reference = reference_candidates(image, t, border, nms);
            prop_assert_eq!(fast, reference);
        }
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]
    #[test]
    fn fast_equals_reference(
        seed in any::<u64>(),
        width in 7usize..40,
        height in 7usize..40,
        threshold in 0u8..80,
        nms in any::<bool>(),
        levels in 2u32..6,
    ) {
        // Random images with few gray levels make ties and corners common.
        let mut rng = crate::rng::SeededRng::new(seed);
        let step = 255 / (levels - 1);
        let data: Vec<u8> = (0..width * height)
            .map(|_| (rng.next_below(levels) * step) as u8)
            .collect();
        let image = GrayImage::from_slice(&data, width, height).unwrap();
        let mut detector = FastDetector::new(FastConfig {
            nonmax_suppression: nms,
            border_px: 3,
            ..FastConfig::default()
        }).unwrap();
        let fast = detector.detect_candidates(image, threshold).to_vec();
        let reference = reference_candidates(image, threshold, 3, nms);
        prop_assert_eq!(fast, reference);
    }
}

#[test]
fn every_row_length_matches_reference() {
    // Tested row lengths (width − 2·border) from below one vector block to
    // over three: the pixel-by-pixel path, whole blocks only (multiples of
    // 16) and whole blocks plus an overlapping last block; high thresholds
    // saturate `c + t`.
    let mut detector = FastDetector::new(FastConfig::default()).unwrap();
    for border in [3usize, 4, 6] {
        for n in 1usize..=50 {
            let (width, height) = (n + 2 * border, 2 * border + 5);
            let data = random_image(n as u64 * 31 + border as u64, width, height, 3);
            let image = GrayImage::from_slice(&data, width, height).unwrap();
            detector.config.border_px = border;
            for nms in [true, false] {
                detector.config.nonmax_suppression = nms;
                for threshold in [1u8, 40, 200, 255] {
                    let fast = detector.detect_candidates(image, threshold).to_vec();
                    let reference = reference_candidates(image, threshold, border, nms);
                    assert_eq!(
                        fast, reference,
                        "border {border}, n {n}, nms {nms}, threshold {threshold}"
                    );
                }
            }
        }
    }
}

#[test]
fn rows_longer_than_one_bitmap_word_match_reference() {
    // The blocks of a row are marked 64 at a time (1024 pixels): rows of
    // just under, exactly, and over one and two words.
    let mut detector = FastDetector::new(FastConfig {
        border_px: 3,
        ..FastConfig::default()
    })
    .unwrap();
    for n in [1023usize, 1024, 1025, 1040, 2048, 2061] {
        let (width, height) = (n + 6, 12);
        let data = random_image(n as u64, width, height, 3);
        let image = GrayImage::from_slice(&data, width, height).unwrap();
        for nms in [true, false] {
            detector.config.nonmax_suppression = nms;
            let fast = detector.detect_candidates(image, 30).to_vec();
            let reference = reference_candidates(image, 30, 3, nms);
            assert!(!reference.is_empty());
            assert_eq!(fast, reference, "n {n}, nms {nms}");
        }
    }
}

/// A frame with far too few candidates at the current threshold is
/// detected again, in the same call, at a lower one.
#[test]
fn too_few_candidates_are_retried_at_a_lower_threshold_in_the_same_frame() {
    let frame = render(&Texture::new(1), 160, 120, 1.0, [0.0, 0.0]);
    let start = 60;
    let mut probe = FastDetector::new(FastConfig::default()).unwrap();
    let at_start = probe.detect_candidates(frame.view(), start).len();
    let a = AdaptiveThreshold::default();
    assert!(
        at_start < a.target_min / 2,
        "{at_start} candidates at {start}"
    );
    let mut detector = FastDetector::new(FastConfig {
        threshold: start,
        ..FastConfig::default()
    })
    .unwrap();
    detector.detect(frame.view());
    assert!(
        detector.candidates().len() >= a.target_min / 2,
        "{} candidates after the retries",
        detector.candidates().len()
    );
    assert!(!detector.at_min_threshold());
}

#[test]
fn a_fixed_threshold_is_always_at_its_minimum() {
    let detector = FastDetector::new(FastConfig {
        adaptive: None,
        ..FastConfig::default()
    })
    .unwrap();
    assert!(detector.at_min_threshold());
}

/// Pixels whose circle leaves the image have no score (and are not
/// read outside it).
#[test]
fn pixels_near_the_border_score_zero() {
    // A bright pixel on black: a corner wherever its whole circle fits.
    let bright_at = |x: usize, y: usize| {
        let mut pixels = vec![0u8; 20 * 20];
        pixels[y * 20 + x] = 200;
        pixels
    };
    let inside = bright_at(10, 10);
    assert!(corner_score(GrayImage::new(&inside, 20, 20, 20).unwrap(), 10, 10) > 0);
    for (x, y) in [(2, 10), (10, 2), (17, 10), (10, 17), (0, 0), (19, 19)] {
        let pixels = bright_at(x, y);
        let image = GrayImage::new(&pixels, 20, 20, 20).unwrap();
        assert_eq!(corner_score(image, x, y), 0, "({x}, {y})");
    }
}
