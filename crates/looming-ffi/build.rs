//! Generates the C header `looming.h` from this crate's extern functions
//! and `#[repr(C)]` types with cbindgen, into `OUT_DIR`. The test
//! `tests/header.rs` compares it with the checked-in
//! `include/looming.h` (regenerate that with `LOOMING_BLESS=1 cargo test
//! -p looming-ffi --test header`).

use std::error::Error;
use std::path::PathBuf;

fn main() -> Result<(), Box<dyn Error>> {
    let crate_dir = PathBuf::from(std::env::var("CARGO_MANIFEST_DIR")?);
    let out_dir = PathBuf::from(std::env::var("OUT_DIR")?);
    println!("cargo:rerun-if-changed=src");
    println!("cargo:rerun-if-changed=cbindgen.toml");
    let config = cbindgen::Config::from_file(crate_dir.join("cbindgen.toml"))?;
    let bindings = cbindgen::Builder::new()
        .with_crate(&crate_dir)
        .with_config(config)
        .generate()?;
    let mut header = Vec::new();
    bindings.write(&mut header);
    let header = parenthesise_negative_defines(&String::from_utf8(header)?);
    std::fs::write(out_dir.join("looming.h"), header)?;
    Ok(())
}

/// `#define NAME -1` → `#define NAME (-1)`, so that a macro use such as
/// `x-NAME` still parses as a subtraction (cbindgen writes the bare value).
fn parenthesise_negative_defines(header: &str) -> String {
    let mut out = String::with_capacity(header.len() + 64);
    for line in header.lines() {
        match line
            .strip_prefix("#define ")
            .and_then(|rest| rest.split_once(' '))
        {
            Some((name, value)) if value.starts_with('-') => {
                out.push_str(&format!("#define {name} ({value})"));
            }
            _ => out.push_str(line),
        }
        out.push('\n');
    }
    out
}
