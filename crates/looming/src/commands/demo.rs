//! `looming demo`: the main job — the paper's Fig. 8 landing with the
//! camera in the loop on a built-in texture: rendered frames through the
//! vision pipeline, the EKF on the divergence, a 1 s excitation doublet,
//! then the linear height controller along a −0.2 m/s ramp to touchdown.

use std::path::PathBuf;

use anyhow::{Result, bail};
use clap::Args;
use looming_sim::scenario::SensorConfig;

use super::simulate::{describe, load_scenario, run_scenario};

/// Arguments of `looming demo`.
#[derive(Debug, Args)]
pub struct DemoArgs {
    /// Output folder.
    #[arg(short = 'o', long = "output", default_value = "out/demo")]
    output: PathBuf,
    /// Built-in ground texture.
    #[arg(long, default_value = "fine", value_parser = crate::args::choices::texture_parser())]
    texture: String,
}

/// Runs `looming demo`.
pub fn run(args: &DemoArgs) -> Result<()> {
    let mut scenario = load_scenario("fig8")?;
    scenario.name = "demo".to_owned();
    let SensorConfig::Camera(camera) = &mut scenario.sensor else {
        bail!("the built-in fig8 scenario has no camera");
    };
    camera.texture.clone_from(&args.texture);
    scenario.validate()?;
    println!(
        "Landing from {:.1} m with the camera in the loop ({} texture): excitation, then a -0.2 m/s ramp on the EKF estimates…",
        scenario.vehicle.height_m, args.texture
    );
    let summaries = run_scenario(&scenario, &args.output)?;
    for run in &summaries {
        println!("{}", describe(run));
        if let Some(error) = run.velocity_rmse_mps {
            println!("velocity error (RMS) {error:.3} m/s");
        }
    }
    let output = args.output.display();
    println!("plot: {output}/plot.png  trace: {output}/trace.csv  summary: {output}/summary.json");
    Ok(())
}
