//! Whole-or-nothing output.
//!
//! Every file looming writes goes through [`write_atomically`]: the content
//! is written to a temporary file in the destination folder and renamed over
//! the destination only when complete, so a failure never leaves a partial
//! file behind. `-` means standard output, written in one piece at the end.

use std::io::Write;
use std::path::Path;

use anyhow::{Context, Result};

/// Writes `bytes` to `path` (or to stdout when `path` is `-`), whole or not
/// at all.
pub fn write_atomically(path: &Path, bytes: &[u8]) -> Result<()> {
    if path.as_os_str() == "-" {
        let mut stdout = std::io::stdout().lock();
        stdout
            .write_all(bytes)
            .and_then(|()| stdout.flush())
            .context("cannot write to standard output")?;
        return Ok(());
    }
    let folder = match path.parent() {
        Some(parent) if !parent.as_os_str().is_empty() => parent,
        _ => Path::new("."),
    };
    let mut temporary = tempfile::NamedTempFile::new_in(folder)
        .with_context(|| format!("cannot create a file in {}", folder.display()))?;
    temporary
        .write_all(bytes)
        .and_then(|()| temporary.flush())
        .with_context(|| format!("cannot write {}", path.display()))?;
    temporary
        .persist(path)
        .with_context(|| format!("cannot write {}", path.display()))?;
    Ok(())
}
