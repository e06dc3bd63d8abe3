//! Writes the benchmark frames as binary PGM files, with what the default
//! pipeline measures on them, so that other implementations (see
//! `scripts/opencv_compare.py`) run on identical pixels.
//!
//! `cargo run --release -p looming-vision --example dump_frames -- OUT_DIR [WIDTH HEIGHT]`
//!
//! Writes `OUT_DIR/frame_0000.pgm …` (30 frames, 30 fps) and
//! `OUT_DIR/frames.csv` with columns `file,t,divergence_truth,
//! divergence,corners,tracked,fast_threshold`.

use std::error::Error;
use std::fmt::Write as _;
use std::fs;
use std::path::PathBuf;

use looming_vision::synthetic::{APPROACH_FPS, Texture, approach_sequence};
use looming_vision::{Pipeline, PipelineConfig};

fn main() -> Result<(), Box<dyn Error>> {
    let mut args = std::env::args().skip(1);
    let out = PathBuf::from(
        args.next()
            .ok_or("usage: dump_frames OUT_DIR [WIDTH HEIGHT]")?,
    );
    let width: usize = args.next().map_or(Ok(320), |s| s.parse())?;
    let height: usize = args.next().map_or(Ok(240), |s| s.parse())?;
    fs::create_dir_all(&out)?;
    let frames = approach_sequence(&Texture::new(1), width, height, 30);
    let mut pipeline = Pipeline::new(PipelineConfig::default())?;
    let mut csv =
        String::from("file,t,divergence_truth,divergence,corners,tracked,fast_threshold\n");
    for (index, frame) in frames.iter().enumerate() {
        let name = format!("frame_{index:04}.pgm");
        let mut bytes = format!("P5\n{} {}\n255\n", frame.width(), frame.height()).into_bytes();
        bytes.extend_from_slice(frame.as_slice());
        fs::write(out.join(&name), bytes)?;
        let t = index as f64 / APPROACH_FPS;
        let threshold = pipeline.fast_threshold();
        let m = pipeline.process(frame.view(), t)?;
        let divergence = m
            .divergence_per_s
            .map(|d| d.to_string())
            .unwrap_or_default();
        writeln!(
            csv,
            "{name},{t},{},{divergence},{},{},{threshold}",
            -1.0 / (5.0 - t),
            m.corners,
            m.tracked
        )?;
    }
    fs::write(out.join("frames.csv"), csv)?;
    println!("wrote {} frames to {}", frames.len(), out.display());
    Ok(())
}
