//! Running the `looming` binary in the end-to-end tests, and checking how
//! it ended.
#![allow(dead_code, clippy::expect_used, clippy::panic)]

use std::path::Path;
use std::process::{Command, Output};

/// Runs the built `looming` binary with `args`.
pub fn looming(args: &[&str]) -> Output {
    looming_with_env(args, &[])
}

/// Runs the built `looming` binary with `args` and the environment
/// variables `env` (name, value) set.
pub fn looming_with_env(args: &[&str], env: &[(&str, &str)]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_looming"))
        .args(args)
        .envs(env.iter().copied())
        .output()
        .expect("run looming")
}

/// A CSV file's header and rows of cells (split on commas).
pub fn read_csv(path: &Path) -> (Vec<String>, Vec<Vec<String>>) {
    let text = std::fs::read_to_string(path).expect("read the CSV");
    let mut lines = text.lines();
    let header = lines
        .next()
        .expect("a header row")
        .split(',')
        .map(str::to_owned)
        .collect();
    let rows = lines
        .map(|line| line.split(',').map(str::to_owned).collect())
        .collect();
    (header, rows)
}

/// A successful run (the status and stderr in the message otherwise).
pub fn assert_success(output: &Output) {
    assert!(
        output.status.success(),
        "status {:?}: {}",
        output.status,
        String::from_utf8_lossy(&output.stderr)
    );
}

/// A failed run: status 2, one `error:` line on stderr containing each of
/// `expected`, no panic.
pub fn assert_fails(output: &Output, expected: &[&str]) {
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert_eq!(output.status.code(), Some(2), "stderr: {stderr}");
    assert_eq!(stderr.lines().count(), 1, "stderr: {stderr}");
    assert!(stderr.starts_with("error: "), "stderr: {stderr}");
    assert!(!stderr.contains("panicked"), "stderr: {stderr}");
    for text in expected {
        assert!(stderr.contains(text), "{text:?} not in: {stderr}");
    }
}

/// Whether FFmpeg is installed; under CI (`CI` set, and not `false` or
/// `0`) its absence is a failure.
pub fn ffmpeg_ready() -> bool {
    let installed = ["ffmpeg", "ffprobe"].iter().all(|program| {
        Command::new(program)
            .arg("-version")
            .output()
            .is_ok_and(|output| output.status.success())
    });
    let under_ci = std::env::var("CI")
        .is_ok_and(|value| !value.is_empty() && value != "false" && value != "0");
    if !installed {
        assert!(
            !under_ci,
            "ffmpeg and ffprobe are needed for the video tests (CI installs them: .ci/run)"
        );
        eprintln!("note: ffmpeg/ffprobe not installed, video test skipped");
    }
    installed
}

/// Runs `ffmpeg -v error -y ARGS`.
pub fn ffmpeg(args: &[&str]) {
    let output = Command::new("ffmpeg")
        .args(["-nostdin", "-v", "error", "-y"])
        .args(args)
        .output()
        .expect("run ffmpeg");
    assert!(
        output.status.success(),
        "ffmpeg {args:?}: {}",
        String::from_utf8_lossy(&output.stderr)
    );
}

/// FFmpeg's lossless H.264: decodes to exactly the gray frames encoded
/// (stored as full-range 4:2:0, whose luma is the gray image).
pub const LOSSLESS_H264: [&str; 6] = ["-c:v", "libx264", "-qp", "0", "-pix_fmt", "gray"];

/// Encodes the frames `frame_%05d.png` of `sequence` at `fps` with the
/// output options `options` into `video`.
pub fn encode(sequence: &Path, fps: &str, options: &[&str], video: &Path) {
    let pattern = sequence.join("frame_%05d.png");
    let mut args = vec![
        "-framerate",
        fps,
        "-i",
        pattern.to_str().expect("a UTF-8 path"),
    ];
    args.extend_from_slice(options);
    args.push(video.to_str().expect("a UTF-8 path"));
    ffmpeg(&args);
}

/// Renders a small quick sequence (`frames` frames of 80×60 pixels over a
/// 256-texel ground) into `sequence`.
pub fn render_small(sequence: &Path, frames: usize) {
    let frames = frames.to_string();
    assert_success(&looming(&[
        "render",
        sequence.to_str().expect("a UTF-8 path"),
        "--frames",
        &frames,
        "--texture-px",
        "256",
        "--width",
        "80",
        "--height-px",
        "60",
    ]));
}
