//! `looming divergence SEQ -o OUT.csv` on a sequence whose two frames are
//! the bytes as one image file (PNG, JPEG or anything else: the format is
//! guessed from the bytes): image decoding with its size limits, the
//! conversion to 8-bit gray, the frame-size checks and the vision pipeline
//! on whatever decodes.

use clap::Parser;
use looming::commands::divergence::{self, DivergenceArgs};

#[derive(Debug, Parser)]
struct Cli {
    #[command(flatten)]
    args: DivergenceArgs,
}

/// Runs one input (see the module doc).
pub fn run(data: &[u8]) {
    let Ok(dir) = tempfile::tempdir() else { return };
    let seq = dir.path().join("seq");
    let out = dir.path().join("out.csv");
    let written = std::fs::create_dir(&seq)
        .and_then(|()| std::fs::write(seq.join("a.img"), data))
        .and_then(|()| std::fs::write(seq.join("frames.csv"), "file,t\na.img,0\na.img,0.04\n"));
    if written.is_err() {
        return;
    }
    let (Some(seq), Some(out)) = (seq.to_str(), out.to_str()) else {
        return;
    };
    if let Ok(cli) = Cli::try_parse_from(["divergence", seq, "-o", out]) {
        let _ = divergence::run(&cli.args);
    }
}
