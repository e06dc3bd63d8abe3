//! End-to-end tests of `looming render`: the sequence directory it writes,
//! reproducibility, and bad input (exit status 2, one line, nothing left
//! behind).
#![allow(clippy::unwrap_used, clippy::expect_used, missing_docs)]

mod common;

use std::path::Path;
use std::process::Output;

use common::{assert_fails, looming};

fn entries(folder: &Path) -> Vec<String> {
    let mut names: Vec<String> = std::fs::read_dir(folder)
        .unwrap()
        .map(|entry| entry.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    names.sort();
    names
}

/// Small, fast settings shared by the tests.
const SMALL: [&str; 6] = ["--texture-px", "256", "--width", "80", "--height-px", "60"];

fn render(out: &Path, extra: &[&str]) -> Output {
    let mut args = vec!["render", out.to_str().unwrap()];
    args.extend_from_slice(&SMALL);
    args.extend_from_slice(extra);
    looming(&args)
}

#[test]
fn writes_frames_and_ground_truth() {
    let parent = tempfile::tempdir().unwrap();
    let out = parent.path().join("seq");
    let output = render(
        &out,
        &[
            "--frames",
            "4",
            "--fps",
            "20",
            "--height0",
            "1.5",
            "--divergence",
            "-0.4",
        ],
    );
    assert!(
        output.status.success(),
        "{}",
        String::from_utf8_lossy(&output.stderr)
    );
    assert_eq!(
        entries(&out),
        [
            "frame_00000.png",
            "frame_00001.png",
            "frame_00002.png",
            "frame_00003.png",
            "frames.csv"
        ]
    );
    let csv = std::fs::read_to_string(out.join("frames.csv")).unwrap();
    let mut lines = csv.lines();
    assert_eq!(lines.next(), Some("file,t,height,velocity,divergence,x,y"));
    for (index, line) in lines.enumerate() {
        let cells: Vec<&str> = line.split(',').collect();
        assert_eq!(cells[0], format!("frame_{index:05}.png"));
        let number = |i: usize| cells[i].parse::<f64>().unwrap();
        let t = index as f64 / 20.0;
        assert!((number(1) - t).abs() < 1e-12);
        assert!((number(2) - 1.5 * (-0.4 * t).exp()).abs() < 1e-12);
        assert!((number(3) - -0.4 * number(2)).abs() < 1e-12);
        assert!((number(4) + 0.4).abs() < 1e-12);
        let image = image::open(out.join(cells[0])).unwrap();
        assert_eq!((image.width(), image.height()), (80, 60));
        assert!(matches!(image, image::DynamicImage::ImageLuma8(_)));
    }
    // Only the sequence: no temporary folder left next to it.
    assert_eq!(entries(parent.path()), ["seq"]);
}

#[test]
fn same_seed_same_frames() {
    let parent = tempfile::tempdir().unwrap();
    let noisy = [
        "--frames",
        "2",
        "--noise",
        "3",
        "--texture",
        "coarse",
        "--blur",
        "0.7",
    ];
    let read = |name: &str, seed: &str| {
        let out = parent.path().join(name);
        let mut args = noisy.to_vec();
        args.extend(["--seed", seed]);
        assert!(render(&out, &args).status.success());
        std::fs::read(out.join("frame_00001.png")).unwrap()
    };
    assert_eq!(read("a", "5"), read("b", "5"));
    assert_ne!(read("a2", "5"), read("c", "6"));
}

#[test]
fn every_trajectory_and_an_image_texture() {
    let parent = tempfile::tempdir().unwrap();
    let texture = parent.path().join("ground.png");
    image::RgbImage::from_fn(64, 48, |x, y| {
        image::Rgb([(x * 4) as u8, (y * 5) as u8, 90])
    })
    .save(&texture)
    .unwrap();
    let cases: [&[&str]; 3] = [
        &[
            "--trajectory",
            "constant-velocity",
            "--velocity",
            "-0.5",
            "--duration",
            "0.1",
        ],
        &[
            "--trajectory",
            "oscillation",
            "--amplitude",
            "0.3",
            "--period",
            "1",
            "--drift-x",
            "0.2",
        ],
        &[
            "--texture",
            texture.to_str().unwrap(),
            "--texture-size-m",
            "0.5",
            "--frames",
            "2",
        ],
    ];
    for (index, extra) in cases.iter().enumerate() {
        let out = parent.path().join(format!("seq{index}"));
        let output = render(&out, extra);
        assert!(
            output.status.success(),
            "{extra:?}: {}",
            String::from_utf8_lossy(&output.stderr)
        );
        assert!(out.join("frames.csv").exists());
    }
    let csv = std::fs::read_to_string(parent.path().join("seq0/frames.csv")).unwrap();
    assert_eq!(csv.lines().count(), 1 + 4, "0.1 s at 30 fps: t = 0 … 0.1");
}

#[test]
fn refuses_bad_input_and_leaves_nothing_behind() {
    let parent = tempfile::tempdir().unwrap();
    let out = parent.path().join("seq");
    let out_text = out.to_str().unwrap().to_owned();
    let cases: [(&[&str], &[&str]); 9] = [
        (
            &[
                "--trajectory",
                "constant-velocity",
                "--height0",
                "1",
                "--velocity",
                "-1",
                "--duration",
                "2",
            ],
            &["frame 30 (t = 1 s)", "not above the ground"],
        ),
        (
            &[
                "--trajectory",
                "oscillation",
                "--height0",
                "1",
                "--amplitude",
                "1",
            ],
            &["amplitude"],
        ),
        (&["--height0", "0"], &["height0"]),
        (&["--fps", "0"], &["--fps"]),
        (&["--frames", "0"], &["frames"]),
        (
            &["--texture", "no-such-file.png"],
            &[
                "no-such-file.png",
                "fine, coarse, low-contrast, checker, grass",
            ],
        ),
        (&["--texture-size-m", "-1"], &["texture"]),
        (&["--fov-deg", "180"], &["field of view"]),
        (&["--noise", "-2"], &["noise"]),
    ];
    for (extra, expected) in cases {
        let output = render(&out, extra);
        assert_fails(&output, expected);
        assert!(
            entries(parent.path()).is_empty(),
            "{extra:?} left {:?}",
            entries(parent.path())
        );
    }
    // A broken texture image.
    let broken = parent.path().join("broken.png");
    std::fs::write(&broken, b"\x89PNG\r\n\x1a\n nope").unwrap();
    assert_fails(
        &render(&out, &["--texture", broken.to_str().unwrap()]),
        &["broken.png"],
    );
    assert_eq!(entries(parent.path()), ["broken.png"]);
    std::fs::remove_file(&broken).unwrap();

    // An existing, non-empty destination is kept unless --force.
    std::fs::create_dir(&out).unwrap();
    std::fs::write(out.join("keep.txt"), "mine").unwrap();
    assert_fails(&render(&out, &["--frames", "1"]), &[&out_text, "--force"]);
    assert_eq!(entries(&out), ["keep.txt"]);
    assert!(render(&out, &["--frames", "1", "--force"]).status.success());
    assert_eq!(entries(&out), ["frame_00000.png", "frames.csv"]);
    assert_eq!(entries(parent.path()), ["seq"]);
}

#[test]
fn usage_errors_are_one_line_with_status_2() {
    let cases: [(&[&str], &[&str]); 4] = [
        (&["render"], &["OUT_DIR"]),
        (&["render", "x", "--fps", "abc"], &["'abc'", "--fps"]),
        (
            &["render", "x", "--trajectory", "spiral"],
            &["'spiral'", "constant-divergence"],
        ),
        (&["divergence"], &["SEQUENCE_DIR"]),
    ];
    for (args, expected) in cases {
        assert_fails(&looming(args), expected);
    }
    let help = looming(&["render", "--help"]);
    assert_eq!(help.status.code(), Some(0));
    assert!(String::from_utf8_lossy(&help.stdout).contains("--texture"));
}
