//! End-to-end tests of `looming render`: the sequence directory it writes,
//! reproducibility, and bad input (exit status 2, one line, nothing left
//! behind).
#![allow(clippy::unwrap_used, clippy::expect_used, missing_docs)]

mod common;

use std::path::Path;
use std::process::Output;

use common::{assert_fails, looming, read_csv};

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
            ".looming-render",
            "frame_00000.png",
            "frame_00001.png",
            "frame_00002.png",
            "frame_00003.png",
            "frames.csv"
        ]
    );
    let csv = std::fs::read_to_string(out.join("frames.csv")).unwrap();
    let mut lines = csv.lines();
    assert_eq!(
        lines.next(),
        Some("file,t,height,velocity,divergence,x,y,roll,pitch,yaw")
    );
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
    // A level flight without --imu has no imu.csv.
    assert!(!out.join("imu.csv").exists());
}

/// A CSV file as its header and numeric rows.
fn read_table(path: &Path) -> (Vec<String>, Vec<Vec<f64>>) {
    let (header, rows) = read_csv(path);
    let numbers = rows
        .iter()
        .map(|row| {
            row.iter()
                .map(|cell| cell.parse::<f64>().unwrap_or(f64::NAN))
                .collect()
        })
        .collect();
    (header, numbers)
}

/// The gyro's rotation from `t_a` to `t_b`: the product of `exp([ω]× dt)`
/// over the samples' intervals, rates interpolated linearly between
/// samples (midpoint rule). It maps camera axes at `t_b` into those at `t_a`.
fn integrate_gyro(imu: &[Vec<f64>], t_a: f64, t_b: f64) -> nalgebra::Rotation3<f64> {
    let mut rotation = nalgebra::Rotation3::identity();
    for pair in imu.windows(2) {
        let (t0, t1) = (pair[0][0], pair[1][0]);
        let (start, end) = (t0.max(t_a), t1.min(t_b));
        if end <= start {
            continue;
        }
        let middle = 0.5 * (start + end);
        let weight = (middle - t0) / (t1 - t0);
        let rate = nalgebra::Vector3::from_fn(|axis, _| {
            pair[0][1 + axis] + weight * (pair[1][1 + axis] - pair[0][1 + axis])
        });
        rotation *= nalgebra::Rotation3::new(rate * (end - start));
    }
    rotation
}

#[test]
fn wobble_and_drift_write_consistent_frames_and_imu() {
    let parent = tempfile::tempdir().unwrap();
    let out = parent.path().join("seq");
    let flight = [
        "--height0",
        "3",
        "--divergence",
        "-0.3",
        "--drift-mps",
        "0.3",
        "--drift-direction-deg",
        "30",
        "--yaw-rate-dps",
        "10",
        "--fps",
        "20",
        "--frames",
        "21",
        "--accel-bias",
        "0.05",
        "--imu-offset-s",
        "0.0013",
    ];
    let mut wobbling = flight.to_vec();
    wobbling.extend(["--wobble-deg", "5"]);
    let output = render(&out, &wobbling);
    assert!(
        output.status.success(),
        "{}",
        String::from_utf8_lossy(&output.stderr)
    );
    let (header, frames) = read_table(&out.join("frames.csv"));
    assert_eq!(
        header,
        [
            "file",
            "t",
            "height",
            "velocity",
            "divergence",
            "x",
            "y",
            "roll",
            "pitch",
            "yaw"
        ]
    );
    let amplitude = 5f64.to_radians();
    let tau = std::f64::consts::TAU;
    for row in &frames {
        let t = row[1];
        assert!((row[2] - 3.0 * (-0.3 * t).exp()).abs() < 1e-12);
        assert!((row[4] + 0.3).abs() < 1e-12);
        assert!((row[5] - 0.3 * 30f64.to_radians().cos() * t).abs() < 1e-12);
        assert!((row[6] - 0.3 * 30f64.to_radians().sin() * t).abs() < 1e-12);
        assert!((row[7] - amplitude * (tau * 1.3 * t).sin()).abs() < 1e-12);
        assert!((row[8] - amplitude * (tau * 0.9 * t).cos()).abs() < 1e-12);
        assert!((row[9] - 10f64.to_radians() * t).abs() < 1e-12);
    }

    // imu.csv: the contract's columns, 200 Hz from the offset, covering the frames.
    let (header, imu) = read_table(&out.join("imu.csv"));
    assert_eq!(
        header,
        ["t", "gyro_x", "gyro_y", "gyro_z", "roll", "pitch", "accel"]
    );
    let (first, last) = (imu[0][0], imu[imu.len() - 1][0]);
    assert!(first <= 0.0 && first > -0.005, "{first}");
    assert!((1.0..1.005).contains(&last), "{last}");
    for pair in imu.windows(2) {
        assert!((pair[1][0] - pair[0][0] - 0.005).abs() < 1e-9);
    }
    for row in &imu {
        let t = row[0];
        let ticks = (t - 0.0013) * 200.0;
        assert!((ticks - ticks.round()).abs() < 1e-6, "{t}");
        assert!((row[4] - amplitude * (tau * 1.3 * t).sin()).abs() < 1e-12);
        assert!((row[5] - amplitude * (tau * 0.9 * t).cos()).abs() < 1e-12);
        // D² Z up, plus the bias.
        let accel = 0.09 * 3.0 * (-0.3 * t).exp() + 0.05;
        assert!((row[6] - accel).abs() < 1e-12, "{t}: {}", row[6]);
    }
    // The gyro integrated from each frame to the next, and over the whole
    // flight, turns the attitude of frames.csv into the next one's.
    let attitude = |row: &Vec<f64>| nalgebra::Rotation3::from_euler_angles(row[7], row[8], row[9]);
    let mut pairs: Vec<(&Vec<f64>, &Vec<f64>)> =
        frames.windows(2).map(|pair| (&pair[0], &pair[1])).collect();
    pairs.push((&frames[0], &frames[frames.len() - 1]));
    for (a, b) in pairs {
        let integrated = integrate_gyro(&imu, a[1], b[1]);
        let expected = attitude(a).inverse() * attitude(b);
        let error = (expected.inverse() * integrated).angle();
        assert!(error < 1e-4, "{} → {} s: {error:e} rad", a[1], b[1]);
    }

    // The frames are tilted: those without the wobble differ (the yaw
    // alone still moves the attitude, so imu.csv is still written).
    let level = parent.path().join("level");
    assert!(render(&level, &flight).status.success());
    assert!(level.join("imu.csv").exists());
    for name in ["frame_00000.png", "frame_00010.png"] {
        assert_ne!(
            std::fs::read(out.join(name)).unwrap(),
            std::fs::read(level.join(name)).unwrap()
        );
    }
}

#[test]
fn oscillating_hover_with_imu() {
    let parent = tempfile::tempdir().unwrap();
    let out = parent.path().join("hover");
    let output = render(
        &out,
        &[
            "--trajectory",
            "oscillate",
            "--height0",
            "2",
            "--amplitude",
            "0.25",
            "--period",
            "2",
            "--duration",
            "1",
            "--imu",
            "--imu-rate-hz",
            "150",
            "--accel-noise",
            "0.1",
            "--gyro-noise",
            "0.01",
            "--gyro-bias",
            "0.01,-0.02,0.003",
        ],
    );
    assert!(
        output.status.success(),
        "{}",
        String::from_utf8_lossy(&output.stderr)
    );
    let (_, frames) = read_table(&out.join("frames.csv"));
    assert_eq!(frames.len(), 31);
    let (_, imu) = read_table(&out.join("imu.csv"));
    assert_eq!(imu.len(), 151, "t = 0 … 1 s at 150 Hz");
    // Level: the gyro reads bias plus noise, the accelerometer −ω² A sin.
    let omega = std::f64::consts::PI;
    let count = imu.len() as f64;
    let mean = |column: usize| imu.iter().map(|row| row[column]).sum::<f64>() / count;
    for (axis, bias) in [0.01, -0.02, 0.003].into_iter().enumerate() {
        assert!(
            (mean(1 + axis) - bias).abs() < 0.003,
            "gyro {axis}: {}",
            mean(1 + axis)
        );
    }
    let residual: f64 = imu
        .iter()
        .map(|row| (row[6] + omega * omega * 0.25 * (omega * row[0]).sin()).powi(2))
        .sum::<f64>()
        / count;
    assert!(
        (residual.sqrt() - 0.1).abs() < 0.02,
        "accel noise {}",
        residual.sqrt()
    );
    assert!(imu.iter().all(|row| row[4] == 0.0 && row[5] == 0.0));
}

#[test]
fn refuses_bad_flight_and_imu_flags() {
    let parent = tempfile::tempdir().unwrap();
    let out = parent.path().join("seq");
    let cases: [(&[&str], &[&str]); 11] = [
        (
            &["--imu", "--imu-rate-hz", "-200"],
            &["--imu-rate-hz", "-200"],
        ),
        (&["--imu-rate-hz", "NaN"], &["--imu-rate-hz", "NaN"]),
        (&["--imu-offset-s", "inf"], &["--imu-offset-s"]),
        (&["--wobble-deg", "NaN"], &["--wobble-deg"]),
        (&["--wobble-deg", "-3"], &["--wobble-deg"]),
        (&["--wobble-deg", "5", "--roll-hz", "0"], &["--roll-hz"]),
        (&["--accel-bias", "nan"], &["--accel-bias"]),
        (&["--gyro-noise", "-0.1"], &["--gyro-noise"]),
        (&["--gyro-bias", "1,2"], &["--gyro-bias", "3 numbers"]),
        (&["--drift-direction-deg", "30"], &["--drift-mps"]),
        (&["--drift-mps", "0.3", "--drift-x", "0.1"], &["--drift-x"]),
    ];
    for (extra, expected) in cases {
        let mut args = vec!["--frames", "2"];
        args.extend_from_slice(extra);
        assert_fails(&render(&out, &args), expected);
        assert!(
            entries(parent.path()).is_empty(),
            "{extra:?} left {:?}",
            entries(parent.path())
        );
    }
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

    // An existing, non-empty destination is kept unless --force, and
    // --force only replaces what a previous render wrote.
    std::fs::create_dir(&out).unwrap();
    std::fs::write(out.join("keep.txt"), "mine").unwrap();
    assert_fails(&render(&out, &["--frames", "1"]), &[&out_text, "--force"]);
    assert_eq!(entries(&out), ["keep.txt"]);
    assert_fails(
        &render(&out, &["--frames", "1", "--force"]),
        &["not written by looming render"],
    );
    assert_eq!(entries(&out), ["keep.txt"]);
    std::fs::remove_file(out.join("keep.txt")).unwrap();
    assert!(render(&out, &["--frames", "2"]).status.success());
    assert!(render(&out, &["--frames", "1", "--force"]).status.success());
    assert_eq!(
        entries(&out),
        [".looming-render", "frame_00000.png", "frames.csv"]
    );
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
