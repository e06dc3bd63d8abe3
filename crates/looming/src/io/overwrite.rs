//! Refusing an output that would replace an input.
//!
//! Before a command computes anything it checks each output file against
//! every file it reads (the measurements log, an IMU log, a sequence's
//! `frames.csv` and images, a video, a scenario file). Two paths are the
//! same file when their canonical paths agree (symbolic links and `..`
//! resolved; for an output that does not exist yet, its folder's canonical
//! path and its name) or when both exist with the same file identity —
//! device and inode on Unix — which also catches hard links.

use std::path::{Path, PathBuf};

use anyhow::{Result, bail};

/// Refuses `output` when it is, or would replace, one of `inputs`. `-`
/// (standard output) and special files such as `/dev/null`, which are
/// written through and never replaced, are always fine.
pub fn refuse_overwriting_inputs(output: &Path, inputs: &[PathBuf]) -> Result<()> {
    if output.as_os_str() == "-" {
        return Ok(());
    }
    let output_metadata = std::fs::metadata(output).ok();
    if output_metadata
        .as_ref()
        .is_some_and(|metadata| !metadata.is_file() && !metadata.is_dir())
    {
        return Ok(());
    }
    let output_canonical = canonical(output);
    for input in inputs {
        let same_path = output_canonical
            .as_ref()
            .is_some_and(|output| canonical(input).as_ref() == Some(output));
        let same_file = match (&output_metadata, std::fs::metadata(input).ok()) {
            (Some(output), Some(input)) => same_identity(output, &input),
            _ => false,
        };
        if same_path || same_file {
            bail!(
                "output {} would overwrite the input {}: write it elsewhere",
                output.display(),
                input.display()
            );
        }
    }
    Ok(())
}

/// The canonical path of `path`, or for a path that does not exist yet
/// its folder's canonical path joined with its name.
fn canonical(path: &Path) -> Option<PathBuf> {
    if let Ok(resolved) = std::fs::canonicalize(path) {
        return Some(resolved);
    }
    let name = path.file_name()?;
    let folder = crate::io::atomic::parent_folder(path);
    std::fs::canonicalize(folder)
        .ok()
        .map(|folder| folder.join(name))
}

/// Same device and inode.
#[cfg(unix)]
fn same_identity(a: &std::fs::Metadata, b: &std::fs::Metadata) -> bool {
    use std::os::unix::fs::MetadataExt as _;
    a.dev() == b.dev() && a.ino() == b.ino()
}

/// Without inodes, the canonical path alone decides.
#[cfg(not(unix))]
fn same_identity(_: &std::fs::Metadata, _: &std::fs::Metadata) -> bool {
    false
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;

    #[test]
    fn refuses_the_same_file_by_any_name() {
        let dir = tempfile::tempdir().unwrap();
        let input = dir.path().join("log.csv");
        std::fs::write(&input, b"t\n").unwrap();
        let inputs = [input.clone()];
        let refused = |output: &Path| refuse_overwriting_inputs(output, &inputs).is_err();
        assert!(refused(&input));
        assert!(refused(&dir.path().join(".").join("log.csv")));
        let link = dir.path().join("hard-link.csv");
        std::fs::hard_link(&input, &link).unwrap();
        assert!(refused(&link));
        #[cfg(unix)]
        {
            let symlink = dir.path().join("symlink.csv");
            std::os::unix::fs::symlink(&input, &symlink).unwrap();
            assert!(refused(&symlink));
        }
        assert!(!refused(&dir.path().join("other.csv")));
        assert!(!refused(Path::new("-")));
        let error = format!(
            "{:#}",
            refuse_overwriting_inputs(&input, &inputs).unwrap_err()
        );
        assert!(error.contains("would overwrite the input"), "{error}");
    }
}
