//! `looming calibrate-oscillation INPUT… [--through-origin] [-o CALIBRATION.toml]`:
//! fits the height-from-onset relation `Z = slope_s · K + offset_m` of a vehicle
//! from hover tests, each a gain at a detected oscillation onset and the
//! true height there.
//!
//! Each INPUT is either
//!
//! - a hover-test log, a CSV file with columns `gain,height` (m/s, m; one
//!   row per test, extra columns ignored): the gain a real vehicle's
//!   detector reported at the onset and the height measured by other means;
//! - a scenario (a built-in name or a TOML file) flying a gain strategy
//!   with an onset (`exponential-gain`, `fixed-gain`): it is simulated,
//!   and each run gives its first onset's gain and the true height then.
//!
//! The fit is printed with every test's residual, and beside the loop
//! model's `Z = K/g_c` for the scenarios; `-o` writes the
//! `[strategy.calibration]` table to paste into a scenario.
//! `--through-origin` fits `Z = slope_s · K` alone (`offset_m = 0`), the
//! loop model's form: with few tests the free offset mostly fits their
//! noise ([`OnsetCalibration::fit_through_origin`]).

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use anyhow::{Context, Result, bail};
use clap::Args;
use looming_core::oscillation::{CalibrationPoint, OnsetCalibration};
use looming_sim::metrics::RunSummary;

use super::simulate::{load_scenario, progress_bar};
use crate::io::atomic::write_atomically;
use crate::io::csv_table::CsvTable;

/// Arguments of `looming calibrate-oscillation`.
#[derive(Debug, Args)]
pub struct CalibrateOscillationArgs {
    /// Hover-test logs (CSV with columns gain,height) or scenarios
    /// (built-in names or TOML files) whose runs each fly to an onset.
    #[arg(required = true)]
    inputs: Vec<String>,
    /// Write the `[strategy.calibration]` table to this TOML file.
    #[arg(short = 'o', long = "output")]
    output: Option<PathBuf>,
    /// Fit `Z = slope_s · K` through the origin (the loop model's form;
    /// `offset_m = 0`) instead of a line with an offset.
    #[arg(long)]
    through_origin: bool,
}

/// One hover test and where it came from.
struct Test {
    source: String,
    point: CalibrationPoint,
}

/// The tests of a hover-test log.
fn read_log(path: &Path) -> Result<Vec<Test>> {
    let table = CsvTable::read(path, &["gain", "height"])?;
    let gain_column = table.required_column("gain")?;
    let height_column = table.required_column("height")?;
    let mut tests = Vec::new();
    for row in table.rows() {
        let gain = table.required_number(row, gain_column, "gain")?;
        let height_m = table.required_number(row, height_column, "height")?;
        if gain <= 0.0 {
            bail!("{}: column `gain`: {gain} is not above 0", table.at(row));
        }
        if height_m <= 0.0 {
            bail!(
                "{}: column `height`: {height_m} is not above 0",
                table.at(row)
            );
        }
        tests.push(Test {
            source: table.at(row),
            point: CalibrationPoint { gain, height_m },
        });
    }
    if tests.is_empty() {
        bail!(
            "{}: no hover tests (the file has no data rows)",
            table.name()
        );
    }
    Ok(tests)
}

/// The tests of a simulated scenario, and its loop model's slope (s).
fn simulate_tests(name_or_path: &str) -> Result<(Vec<Test>, f64)> {
    let scenario = load_scenario(name_or_path)?;
    let model_slope_s = 1.0
        / scenario
            .loop_model()
            .and_then(|model| model.critical_gain_per_m())
            .with_context(|| format!("scenario {}: loop model", scenario.name))?;
    let bar = progress_bar(
        looming_sim::run::total_sample_count(&scenario) as u64,
        &scenario.name,
    );
    let runs = looming_sim::run::simulate(&scenario, &|done| bar.inc(done))
        .with_context(|| format!("scenario {}", scenario.name))?;
    bar.finish_and_clear();
    let mut tests = Vec::new();
    for run in &runs {
        let summary = RunSummary::of(run);
        let Some(onset) = summary.first_height_observation else {
            bail!(
                "scenario {} run {}: no oscillation onset (its strategy must reach one: \
                 exponential-gain or fixed-gain, and the run long enough)",
                scenario.name,
                run.name
            );
        };
        let Some(gain) = onset.gain else {
            bail!(
                "scenario {} run {}: the onset has no gain",
                scenario.name,
                run.name
            );
        };
        tests.push(Test {
            source: format!("{} {}", scenario.name, run.name),
            point: CalibrationPoint {
                gain,
                height_m: onset.height_true_m,
            },
        });
    }
    Ok((tests, model_slope_s))
}

/// Runs `looming calibrate-oscillation`.
pub fn run(args: &CalibrateOscillationArgs) -> Result<()> {
    let mut tests = Vec::new();
    let mut model_slopes_s = Vec::new();
    for input in &args.inputs {
        let path = Path::new(input);
        let is_log = path.is_file()
            && path
                .extension()
                .is_some_and(|extension| extension.eq_ignore_ascii_case("csv"));
        if is_log {
            tests.extend(read_log(path)?);
        } else {
            let (simulated, slope_s) = simulate_tests(input)?;
            tests.extend(simulated);
            model_slopes_s.push(slope_s);
        }
    }
    let points: Vec<CalibrationPoint> = tests.iter().map(|test| test.point).collect();
    let fit = if args.through_origin {
        OnsetCalibration::fit_through_origin(&points)
    } else {
        OnsetCalibration::fit(&points)
    }
    .context("cannot fit the onset calibration")?;
    for test in &tests {
        let CalibrationPoint { gain, height_m } = test.point;
        let fitted_m = fit.height_m(gain);
        println!(
            "{}: onset gain {gain:.3} m/s, height {height_m:.3} m, fit {fitted_m:.3} m ({:+.1} %)",
            test.source,
            100.0 * (fitted_m - height_m) / height_m
        );
    }
    println!(
        "fit over {} tests: Z = {:.5} s * K {:+.4} m, relative std {:.2} %",
        tests.len(),
        fit.slope_s,
        fit.offset_m,
        100.0 * fit.relative_std
    );
    for slope_s in &model_slopes_s {
        println!("loop model: Z = {slope_s:.5} s * K (the critical gain, before detection)");
    }
    if let Some(output) = &args.output {
        let mut text = String::new();
        let _ = writeln!(
            text,
            "# looming calibrate-oscillation {}{}: {} hover tests",
            args.inputs.join(" "),
            if args.through_origin {
                " --through-origin"
            } else {
                ""
            },
            tests.len()
        );
        let _ = writeln!(text, "[strategy.calibration]");
        // `{:?}` keeps a decimal point (`0.0`, not `0`): TOML floats.
        let _ = writeln!(text, "slope_s = {:?}", fit.slope_s);
        let _ = writeln!(text, "offset_m = {:?}", fit.offset_m);
        let _ = writeln!(text, "relative_std = {:?}", fit.relative_std);
        write_atomically(output, text.as_bytes())?;
        println!("wrote {}", output.display());
    }
    Ok(())
}
