//! `looming divergence SEQ -o OUT.csv` on a sequence whose two frames are
//! the same arbitrary bytes as an image file (PNG, JPEG or anything else:
//! the format is guessed from the bytes): image decoding, the size checks
//! and the vision pipeline on whatever decodes. An error or an output,
//! never a panic.
#![no_main]

use clap::Parser;
use libfuzzer_sys::fuzz_target;
use looming::commands::divergence::DivergenceArgs;

#[derive(Debug, Parser)]
struct Cli {
    #[command(flatten)]
    args: DivergenceArgs,
}

fuzz_target!(|data: &[u8]| {
    let Ok(dir) = tempfile::tempdir() else { return };
    let seq = dir.path().join("seq");
    let out = dir.path().join("out.csv");
    let written = std::fs::create_dir(&seq)
        .and_then(|()| std::fs::write(seq.join("a.img"), data))
        .and_then(|()| std::fs::write(seq.join("frames.csv"), "file,t\na.img,0\na.img,0.04\n"));
    if written.is_err() {
        return;
    }
    let argv = ["divergence", seq.to_str().unwrap_or(""), "-o", out.to_str().unwrap_or("")];
    if let Ok(cli) = Cli::try_parse_from(argv) {
        let _ = looming::commands::divergence::run(&cli.args);
    }
});
