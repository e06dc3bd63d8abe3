//! End-to-end tests of video input: `looming divergence` on videos encoded
//! with FFmpeg from rendered sequences gives the sequences' divergence and
//! frame times (also at a variable frame rate), and bad videos fail with one
//! line, exit status 2 and no output file.
//!
//! These tests need the `ffmpeg` and `ffprobe` programs. Without them they
//! fail under CI (`CI` set) and are skipped with a note otherwise.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic, missing_docs)]

mod common;

use std::path::{Path, PathBuf};

use common::{
    LOSSLESS_H264, assert_fails, assert_success, encode, ffmpeg_ready, looming, looming_with_env,
    read_csv, render_small,
};

fn text(path: &Path) -> &str {
    path.to_str().unwrap()
}

/// Renders a constant-divergence approach (D = −0.3 1/s from 1 m, lens blur
/// 1 px, 320×240) into `folder/name`.
fn render(folder: &Path, name: &str, texture: &str, frames: usize, fps: f64) -> PathBuf {
    let sequence = folder.join(name);
    let (frames, fps) = (frames.to_string(), fps.to_string());
    assert_success(&looming(&[
        "render",
        text(&sequence),
        "--height0",
        "1",
        "--divergence",
        "-0.3",
        "--frames",
        &frames,
        "--fps",
        &fps,
        "--texture",
        texture,
        "--texture-px",
        "1024",
        "--texture-size-m",
        "2",
        "--blur",
        "1",
    ]));
    sequence
}

/// `looming divergence INPUT`: the output's header and rows.
fn divergence(input: &Path) -> (Vec<String>, Vec<Vec<String>>) {
    let out = input.with_extension("divergence.csv");
    assert_success(&looming(&["divergence", text(input), "-o", text(&out)]));
    read_csv(&out)
}

/// The cell `column` of every row, as numbers (NaN when empty).
fn numbers(header: &[String], rows: &[Vec<String>], column: &str) -> Vec<f64> {
    let index = header.iter().position(|name| name == column).unwrap();
    rows.iter()
        .map(|row| row[index].parse().unwrap_or(f64::NAN))
        .collect()
}

/// The contract columns (all but the ground truth) of every row.
fn measured_columns(rows: &[Vec<String>]) -> Vec<Vec<String>> {
    rows.iter().map(|row| row[..7].to_vec()).collect()
}

fn rms(values: impl Iterator<Item = f64>) -> f64 {
    let (sum, count) = values.fold((0.0, 0), |(sum, count), value| {
        (sum + value * value, count + 1)
    });
    (sum / f64::from(count)).sqrt()
}

/// Lossless H.264 (`-qp 0`; FFmpeg stores the gray frames as full-range
/// 4:2:0, whose luma is the gray image): the decoded frames are the
/// rendered ones and the container's times (ticks of 1/15360 s) are k/30 s
/// to the last bit, so every column agrees exactly (measured: 0 difference
/// on the fine, coarse and grass textures).
#[test]
fn lossless_h264_gives_the_sequence_divergence_exactly() {
    if !ffmpeg_ready() {
        return;
    }
    let folder = tempfile::tempdir().unwrap();
    let sequence = render(folder.path(), "seq", "coarse", 31, 30.0);
    let video = folder.path().join("seq.mp4");
    encode(&sequence, "30", &LOSSLESS_H264, &video);
    let (sequence_header, sequence_rows) = divergence(&sequence);
    let (video_header, video_rows) = divergence(&video);
    assert_eq!(
        video_header[..],
        sequence_header[..7],
        "no truth in a video"
    );
    assert_eq!(video_rows.len(), 30);
    assert_eq!(
        measured_columns(&video_rows),
        measured_columns(&sequence_rows)
    );
}

/// Lossy high-quality H.264 as cameras record it (`-crf 10`, limited-range
/// 4:2:0). Measured over the fine, coarse and grass textures (31 frames,
/// D = −0.3 1/s from 1 m): per-pair differences from the frames' divergence
/// up to 0.0049 1/s, RMS 0.0019–0.0023 1/s; RMS error against the truth
/// 0.0026–0.0030 1/s for the video and 0.0016–0.0026 for the frames. The
/// bounds: RMS difference ≤ 0.004 1/s (about twice the measured), and the
/// video as accurate as the rendered-sequence tests demand of frames
/// (2 % of |D| or 0.005 1/s, whichever is larger: 0.006 1/s).
#[test]
fn high_quality_h264_agrees_with_the_frames_within_compression_noise() {
    if !ffmpeg_ready() {
        return;
    }
    let folder = tempfile::tempdir().unwrap();
    let sequence = render(folder.path(), "seq", "fine", 31, 30.0);
    // MP4: its ticks (1/15360 s) time 30 fps exactly; MKV would round the
    // times to 1 ms (see docs/formats.md).
    let video = folder.path().join("seq.mp4");
    let options = ["-c:v", "libx264", "-crf", "10", "-pix_fmt", "yuv420p"];
    encode(&sequence, "30", &options, &video);
    let (sequence_header, sequence_rows) = divergence(&sequence);
    let (video_header, video_rows) = divergence(&video);
    let from_frames = numbers(&sequence_header, &sequence_rows, "divergence");
    let truth = numbers(&sequence_header, &sequence_rows, "divergence_true");
    let from_video = numbers(&video_header, &video_rows, "divergence");
    assert_eq!(
        numbers(&video_header, &video_rows, "t"),
        numbers(&sequence_header, &sequence_rows, "t")
    );
    assert!(
        from_video.iter().all(|d| d.is_finite()),
        "every pair measured"
    );
    let difference = rms(from_video.iter().zip(&from_frames).map(|(v, f)| v - f));
    let error = rms(from_video.iter().zip(&truth).map(|(v, t)| v - t));
    eprintln!("video vs frames RMS {difference:.4} 1/s, video vs truth RMS {error:.4} 1/s");
    assert!(difference <= 0.004, "RMS difference {difference}");
    assert!(error <= 0.006, "RMS error {error}");
}

/// A variable-frame-rate video: frames k = 0, 3, 4, 7, 8, … of a 100 fps
/// rendering, i.e. gaps of 30 and 10 ms alternating, timed with
/// `setpts` and stored with the container's own clock (MKV: 1 ms ticks,
/// MP4: 1/12800 s, AVI: 1/100 s). The output must have exactly the
/// sequence's times (`frames.csv` of the same frames); with lossless H.264
/// every column is the sequence's, and MJPEG in AVI gives the same times.
#[test]
fn variable_frame_rate_times_come_from_the_container() {
    if !ffmpeg_ready() {
        return;
    }
    let folder = tempfile::tempdir().unwrap();
    let rendered = render(folder.path(), "rendered", "grass", 20, 100.0);
    // The subset as its own sequence: files renumbered for FFmpeg, the
    // rendered rows (times and truth) kept in frames.csv.
    let subset = folder.path().join("subset");
    std::fs::create_dir(&subset).unwrap();
    let index = std::fs::read_to_string(rendered.join("frames.csv")).unwrap();
    let mut lines = index.lines();
    let mut frames_csv = format!("{}\n", lines.next().unwrap());
    let kept: Vec<usize> = (0..10).map(|n| 2 * n + n % 2).collect();
    for (new_index, line) in lines.enumerate().filter_map(|(k, line)| {
        kept.iter()
            .position(|&wanted| wanted == k)
            .map(|position| (position, line))
    }) {
        let (file, rest) = line.split_once(',').unwrap();
        let new_file = format!("frame_{new_index:05}.png");
        std::fs::copy(rendered.join(file), subset.join(&new_file)).unwrap();
        frames_csv.push_str(&format!("{new_file},{rest}\n"));
    }
    std::fs::write(subset.join("frames.csv"), frames_csv).unwrap();
    let (sequence_header, sequence_rows) = divergence(&subset);
    let times = numbers(&sequence_header, &sequence_rows, "t");
    let steps = numbers(&sequence_header, &sequence_rows, "dt");
    assert_eq!(times.len(), 9);
    assert!(
        steps.iter().any(|&dt| (dt - 0.03).abs() < 1e-9)
            && steps.iter().any(|&dt| (dt - 0.01).abs() < 1e-9),
        "the sequence itself is variable-rate: {steps:?}"
    );

    let encodings: [(&str, &[&str]); 3] = [
        ("mkv", &LOSSLESS_H264),
        ("mp4", &LOSSLESS_H264),
        (
            "avi",
            &["-c:v", "mjpeg", "-q:v", "2", "-pix_fmt", "yuvj420p"],
        ),
    ];
    for (container, codec) in encodings {
        let video = folder.path().join(format!("vfr.{container}"));
        let mut options = vec![
            "-vf",
            "setpts=(2*N+mod(N\\,2))/100/TB",
            "-fps_mode",
            "passthrough",
        ];
        options.extend_from_slice(codec);
        encode(&subset, "100", &options, &video);
        let (video_header, video_rows) = divergence(&video);
        assert_eq!(
            numbers(&video_header, &video_rows, "t"),
            times,
            "{container}: the container's frame times"
        );
        if container != "avi" {
            assert_eq!(
                measured_columns(&video_rows),
                measured_columns(&sequence_rows),
                "{container}"
            );
        }
    }
}

/// A lossless 10-frame H.264 video of `folder/seq`, in `container`.
fn small_video(folder: &Path, container: &str) -> PathBuf {
    let sequence = folder.join("seq");
    if !sequence.exists() {
        render_small(&sequence, 10);
    }
    let video = folder.join(format!("seq.{container}"));
    let codec: &[&str] = if container == "avi" {
        &["-c:v", "mpeg4", "-q:v", "2"]
    } else {
        &LOSSLESS_H264
    };
    encode(&sequence, "30", codec, &video);
    video
}

/// The first half of `path`'s bytes, written to `name`.
fn truncated(path: &Path, name: &str) -> PathBuf {
    let bytes = std::fs::read(path).unwrap();
    let out = path.with_file_name(name);
    std::fs::write(&out, &bytes[..bytes.len() / 2]).unwrap();
    out
}

/// Checks that `looming divergence input` fails with one line containing
/// `expected` and leaves no output file.
fn refused(input: &Path, extra: &[&str], expected: &[&str]) {
    let out = input.with_extension("out.csv");
    let mut args = vec!["divergence", text(input), "-o", text(&out)];
    args.extend_from_slice(extra);
    assert_fails(&looming(&args), expected);
    assert!(!out.exists(), "no output for {}", input.display());
}

#[test]
fn bad_videos_fail_with_one_line_and_no_output() {
    if !ffmpeg_ready() {
        return;
    }
    let folder = tempfile::tempdir().unwrap();
    let folder = folder.path();

    // Not a video: bytes from a fixed-seed generator, text.
    let garbage = folder.join("garbage.mp4");
    let mut state: u32 = 12345;
    let bytes: Vec<u8> = (0..50_000)
        .map(|_| {
            state = state.wrapping_mul(1_664_525).wrapping_add(1_013_904_223);
            (state >> 24) as u8
        })
        .collect();
    std::fs::write(&garbage, bytes).unwrap();
    refused(&garbage, &[], &["garbage.mp4", "not a video"]);
    let notes = folder.join("notes.txt");
    std::fs::write(&notes, "t,divergence\n0,1\n").unwrap();
    refused(&notes, &[], &["notes.txt", "not a video"]);

    // An AVI whose codec tag FFmpeg does not know.
    let avi = small_video(folder, "avi");
    let bytes = std::fs::read(&avi).unwrap();
    let tag = b"FMP4";
    let mut patched = bytes.clone();
    let mut replaced = 0;
    for start in 0..bytes.len() - tag.len() {
        if &bytes[start..start + tag.len()] == tag {
            patched[start..start + tag.len()].copy_from_slice(b"ZZZZ");
            replaced += 1;
        }
    }
    assert!(replaced > 0, "the AVI names its codec");
    let unknown = folder.join("unknown.avi");
    std::fs::write(&unknown, patched).unwrap();
    refused(
        &unknown,
        &[],
        &["unknown.avi", "unknown video codec", "ZZZZ"],
    );

    // Truncated: MKV (read until the cut), MP4 (index at the end: unreadable),
    // MP4 with the index first (frames cut short).
    let mkv = small_video(folder, "mkv");
    refused(&truncated(&mkv, "cut.mkv"), &[], &["cut.mkv", "truncated"]);
    let mp4 = small_video(folder, "mp4");
    refused(&truncated(&mp4, "cut.mp4"), &[], &["cut.mp4"]);
    let sequence = folder.join("seq");
    let faststart = folder.join("faststart.mp4");
    let options = ["-c:v", "libx264", "-qp", "0", "-movflags", "+faststart"];
    encode(&sequence, "30", &options, &faststart);
    refused(
        &truncated(&faststart, "cut_faststart.mp4"),
        &[],
        &["cut_faststart.mp4", "truncated"],
    );

    // --fps means nothing for a video; the intact videos still work.
    refused(&mp4, &["--fps", "30"], &["--fps", "container"]);
    for video in [&mkv, &mp4, &avi] {
        let (_, rows) = divergence(video);
        assert_eq!(rows.len(), 9, "{}", video.display());
    }
}

/// Without FFmpeg on the PATH, a video is refused with what to install
/// (runs without FFmpeg: the file is never decoded).
#[test]
fn missing_ffmpeg_says_what_to_install() {
    let folder = tempfile::tempdir().unwrap();
    let video = folder.path().join("flight.mp4");
    std::fs::write(&video, b"not decoded").unwrap();
    let out = folder.path().join("out.csv");
    let output = looming_with_env(
        &["divergence", text(&video), "-o", text(&out)],
        &[("PATH", "")],
    );
    assert_fails(&output, &["ffprobe not found", "install FFmpeg"]);
    assert!(!out.exists());
}
