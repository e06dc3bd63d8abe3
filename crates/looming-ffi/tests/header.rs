//! The checked-in header `include/looming.h` is the one cbindgen generates
//! from the current sources (build.rs writes it to `OUT_DIR`).

use std::path::Path;

const GENERATED: &str = include_str!(concat!(env!("OUT_DIR"), "/looming.h"));

#[test]
fn checked_in_header_is_up_to_date() -> Result<(), Box<dyn std::error::Error>> {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("include/looming.h");
    if std::env::var_os("LOOMING_BLESS").is_some_and(|v| v == "1") {
        std::fs::write(&path, GENERATED)?;
        return Ok(());
    }
    let checked_in = std::fs::read_to_string(&path).unwrap_or_default();
    assert!(
        checked_in == GENERATED,
        "{} is stale (or missing): it differs from what cbindgen generates from the \
         sources. Regenerate it with\n    LOOMING_BLESS=1 cargo test -p looming-ffi --test header\n\
         and commit the result.",
        path.display()
    );
    Ok(())
}
