//! End-to-end tests of data safety: no output replaces an input, outputs
//! get normal permissions, multi-file outputs appear whole or not at all
//! (also on Ctrl-C), `render --force` only replaces what `render` wrote,
//! and `frames.csv` stays inside its folder unless told otherwise.
#![allow(clippy::unwrap_used, clippy::expect_used, missing_docs)]

mod common;

use std::path::Path;

use common::{assert_fails, assert_success, looming, render_small};

fn path(path: &Path) -> &str {
    path.to_str().unwrap()
}

/// A short measurements log.
fn write_log(file: &Path) -> String {
    let text = "t,divergence,accel\n0,-0.1,0\n0.1,-0.1,0.1\n0.2,,0.1\n0.3,-0.11,0\n".to_owned();
    std::fs::write(file, &text).unwrap();
    text
}

/// Names in `dir`, sorted.
fn listing(dir: &Path) -> Vec<String> {
    let mut names: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .map(|item| item.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    names.sort();
    names
}

#[test]
fn estimate_refuses_to_overwrite_its_log_by_any_name() {
    let dir = tempfile::tempdir().unwrap();
    let log = dir.path().join("same.csv");
    let text = write_log(&log);
    let link = dir.path().join("link.csv");
    std::fs::hard_link(&log, &link).unwrap();
    let dotted = dir.path().join("sub").join("..").join("same.csv");
    std::fs::create_dir(dir.path().join("sub")).unwrap();
    for output in [&log, &link, &dotted] {
        let result = looming(&["estimate", path(&log), "-o", path(output)]);
        assert_fails(&result, &["would overwrite the input"]);
    }
    assert_eq!(std::fs::read_to_string(&log).unwrap(), text);
    // Elsewhere is fine.
    let out = dir.path().join("estimates.csv");
    assert_success(&looming(&["estimate", path(&log), "-o", path(&out)]));
}

#[test]
fn divergence_refuses_to_overwrite_its_sequence() {
    let dir = tempfile::tempdir().unwrap();
    let seq = dir.path().join("seq");
    render_small(&seq, 3);
    let index = std::fs::read(seq.join("frames.csv")).unwrap();
    let frame = std::fs::read(seq.join("frame_00001.png")).unwrap();
    for target in ["frames.csv", "frame_00001.png"] {
        let result = looming(&["divergence", path(&seq), "-o", path(&seq.join(target))]);
        assert_fails(&result, &["would overwrite the input", target]);
    }
    assert_eq!(std::fs::read(seq.join("frames.csv")).unwrap(), index);
    assert_eq!(std::fs::read(seq.join("frame_00001.png")).unwrap(), frame);
    // A new file in the folder is not an input.
    let out = seq.join("divergence.csv");
    assert_success(&looming(&["divergence", path(&seq), "-o", path(&out)]));
}

#[cfg(unix)]
#[test]
fn outputs_get_the_permissions_of_a_plain_create() {
    use std::os::unix::fs::PermissionsExt as _;
    let mode = |file: &Path| std::fs::metadata(file).unwrap().permissions().mode() & 0o777;
    let dir = tempfile::tempdir().unwrap();
    let log = dir.path().join("log.csv");
    write_log(&log);
    let reference = dir.path().join("reference");
    std::fs::File::create(&reference).unwrap();
    let out = dir.path().join("estimates.csv");
    assert_success(&looming(&["estimate", path(&log), "-o", path(&out)]));
    assert_eq!(mode(&out), mode(&reference));
    std::fs::set_permissions(&out, std::fs::Permissions::from_mode(0o640)).unwrap();
    assert_success(&looming(&["estimate", path(&log), "-o", path(&out)]));
    assert_eq!(mode(&out), 0o640, "a replaced file keeps its mode");

    let seq = dir.path().join("seq");
    render_small(&seq, 2);
    std::fs::create_dir(dir.path().join("reference-folder")).unwrap();
    assert_eq!(mode(&seq), mode(&dir.path().join("reference-folder")));
    assert_eq!(mode(&seq.join("frames.csv")), mode(&reference));
    assert_eq!(mode(&seq.join("frame_00000.png")), mode(&reference));
}

/// fig3 with the estimator's divergence noise so small that its covariance
/// collapses a few seconds in: a run that fails after it started.
fn failing_scenario(dir: &Path) -> std::path::PathBuf {
    let fig3 = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../scenarios/fig3.toml"
    ))
    .unwrap();
    let text = fig3
        .replace("accel_noise_var = 0.01", "accel_noise_var = 0.0")
        .replace(
            "divergence_noise_var = 1e-6",
            "divergence_noise_var = 1e-300",
        );
    let file = dir.join("failing.toml");
    std::fs::write(&file, text).unwrap();
    file
}

#[test]
fn simulate_writes_all_its_files_or_none() {
    let dir = tempfile::tempdir().unwrap();
    let scenario = failing_scenario(dir.path());
    // A failed run into a folder that does not exist leaves no folder.
    let out = dir.path().join("out").join("run");
    let result = looming(&["simulate", path(&scenario), "-o", path(&out)]);
    assert_fails(&result, &["scenario fig3", "estimator"]);
    assert_eq!(listing(dir.path()), ["failing.toml"]);

    // A failed run over a previous one leaves the previous files as they
    // were; a successful one replaces all three and keeps other files.
    assert_success(&looming(&["simulate", "fig3", "-o", path(&out)]));
    std::fs::write(out.join("notes.txt"), "mine").unwrap();
    let before: Vec<Vec<u8>> = ["trace.csv", "summary.json", "plot.png"]
        .iter()
        .map(|file| std::fs::read(out.join(file)).unwrap())
        .collect();
    let result = looming(&["simulate", path(&scenario), "-o", path(&out)]);
    assert_eq!(result.status.code(), Some(2));
    for (file, old) in ["trace.csv", "summary.json", "plot.png"]
        .iter()
        .zip(&before)
    {
        assert_eq!(&std::fs::read(out.join(file)).unwrap(), old, "{file}");
    }
    assert_eq!(listing(dir.path().join("out").as_path()), ["run"]);
    assert_eq!(
        listing(&out),
        ["notes.txt", "plot.png", "summary.json", "trace.csv"]
    );
}

#[test]
fn simulate_refuses_to_overwrite_its_scenario_file() {
    let dir = tempfile::tempdir().unwrap();
    let scenario = dir.path().join("trace.csv");
    std::fs::copy(
        concat!(env!("CARGO_MANIFEST_DIR"), "/../../scenarios/fig3.toml"),
        &scenario,
    )
    .unwrap();
    let result = looming(&["simulate", path(&scenario), "-o", path(dir.path())]);
    assert_fails(&result, &["would overwrite the input"]);
}

/// Ctrl-C during `render` removes its hidden temporary folder and exits
/// with 130.
#[cfg(unix)]
#[test]
fn interrupted_render_leaves_nothing_behind() {
    let dir = tempfile::tempdir().unwrap();
    let seq = dir.path().join("seq");
    let mut child = std::process::Command::new(env!("CARGO_BIN_EXE_looming"))
        .args([
            "render",
            path(&seq),
            "--trajectory",
            "oscillate",
            "--frames",
            "100000",
            "--texture-px",
            "256",
        ])
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    // Wait until the temporary folder holds a frame.
    let started = std::time::Instant::now();
    loop {
        let staged = listing(dir.path()).iter().any(|name| {
            name.starts_with(".looming-sequence-")
                && std::fs::read_dir(dir.path().join(name)).is_ok_and(|mut l| l.next().is_some())
        });
        if staged {
            break;
        }
        assert!(
            child.try_wait().unwrap().is_none(),
            "render stopped before it was interrupted"
        );
        assert!(
            started.elapsed().as_secs() < 60,
            "render never started writing"
        );
        std::thread::sleep(std::time::Duration::from_millis(20));
    }
    let sent = std::process::Command::new("kill")
        .args(["-INT", &child.id().to_string()])
        .status()
        .unwrap();
    assert!(sent.success());
    let status = child.wait().unwrap();
    assert_eq!(status.code(), Some(130));
    assert_eq!(listing(dir.path()), Vec::<String>::new());
}

#[test]
fn render_force_replaces_only_what_render_wrote() {
    let dir = tempfile::tempdir().unwrap();
    let seq = dir.path().join("seq");
    render_small(&seq, 2);
    let force = |extra: &[&str]| {
        let mut args = vec![
            "render",
            path(&seq),
            "--frames",
            "3",
            "--texture-px",
            "256",
            "--width",
            "80",
            "--height-px",
            "60",
        ];
        args.extend_from_slice(extra);
        looming(&args)
    };
    assert_fails(&force(&[]), &["not empty", "--force"]);
    assert_success(&force(&["--force"]));
    assert!(seq.join("frame_00002.png").exists());

    // A file render did not write: refused, and the file is kept.
    std::fs::write(seq.join("notes.txt"), "mine").unwrap();
    assert_fails(&force(&["--force"]), &["notes.txt", "did not write"]);
    assert_eq!(
        std::fs::read_to_string(seq.join("notes.txt")).unwrap(),
        "mine"
    );

    // A folder without render's manifest: refused whole.
    let photos = dir.path().join("photos");
    std::fs::create_dir(&photos).unwrap();
    std::fs::write(photos.join("holiday.png"), "not really").unwrap();
    let result = looming(&["render", path(&photos), "--frames", "2", "--force"]);
    assert_fails(&result, &["not written by looming render"]);
    assert_eq!(listing(&photos), ["holiday.png"]);
}

#[test]
fn frames_csv_stays_inside_its_folder_unless_allowed() {
    let dir = tempfile::tempdir().unwrap();
    let seq = dir.path().join("seq");
    render_small(&seq, 3);
    let outside = dir.path().join("outside.png");
    std::fs::copy(seq.join("frame_00002.png"), &outside).unwrap();
    for entry in ["../outside.png".to_owned(), path(&outside).to_owned()] {
        std::fs::write(
            seq.join("frames.csv"),
            format!("file,t\nframe_00000.png,0\nframe_00001.png,0.033\n{entry},0.067\n"),
        )
        .unwrap();
        let result = looming(&["divergence", path(&seq)]);
        assert_fails(
            &result,
            &["line 4", "outside the sequence folder", "--allow-outside"],
        );
        let result = looming(&["divergence", path(&seq), "--allow-outside"]);
        assert_success(&result);
        assert_eq!(String::from_utf8_lossy(&result.stdout).lines().count(), 3);
    }
}
