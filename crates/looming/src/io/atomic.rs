//! Whole-or-nothing output.
//!
//! Every file looming writes goes through [`write_atomically`]: the content
//! is written to a temporary file in the destination folder and renamed over
//! the destination only when complete, so a failure never leaves a partial
//! file behind, and Ctrl-C removes the temporary ([`crate::io::cleanup`]).
//! `-` means standard output, written in one piece at the end.
//! A destination that exists and is not a regular file (`/dev/null`, a
//! named pipe, a terminal) is written in place: renaming over it would
//! replace the device or pipe itself.
//!
//! Permissions are those a plain `File::create` would give: a new file gets
//! 0666 less the umask, a replaced file keeps its mode. Errors name the
//! destination, never the temporary file.

use std::io::Write;
use std::path::Path;

use anyhow::{Result, anyhow, bail};

use crate::io::cleanup::Registration;

/// Writes `bytes` to `path` (or to stdout when `path` is `-`), whole or not
/// at all.
pub fn write_atomically(path: &Path, bytes: &[u8]) -> Result<()> {
    let name = path.display();
    if path.as_os_str() == "-" {
        let mut stdout = std::io::stdout().lock();
        stdout
            .write_all(bytes)
            .and_then(|()| stdout.flush())
            .map_err(|error| anyhow!("cannot write to standard output: {}", plain(&error)))?;
        return Ok(());
    }
    let existing = std::fs::metadata(path).ok();
    if let Some(metadata) = &existing {
        if metadata.is_dir() {
            bail!("cannot write {name}: it is a folder (give a file name)");
        }
        if !metadata.is_file() {
            return std::fs::OpenOptions::new()
                .write(true)
                .open(path)
                .and_then(|mut file| file.write_all(bytes).and_then(|()| file.flush()))
                .map_err(|error| anyhow!("cannot write {name}: {}", plain(&error)));
        }
    }
    let folder = parent_folder(path);
    match std::fs::metadata(folder) {
        Ok(metadata) if metadata.is_dir() => {}
        Ok(_) => bail!("cannot write {name}: {} is not a folder", folder.display()),
        Err(_) => bail!(
            "cannot write {name}: the folder {} does not exist",
            folder.display()
        ),
    }
    let mut builder = tempfile::Builder::new();
    builder.prefix(".looming-").suffix(".tmp");
    if let Some(permissions) = new_file_permissions() {
        builder.permissions(permissions);
    }
    let mut temporary = builder
        .tempfile_in(folder)
        .map_err(|error| anyhow!("cannot write {name}: {}", plain(&error)))?;
    let _registration = Registration::new(temporary.path());
    temporary
        .write_all(bytes)
        .and_then(|()| temporary.flush())
        .map_err(|error| anyhow!("cannot write {name}: {}", plain(&error)))?;
    if let Some(metadata) = &existing {
        // A replaced file keeps its permissions.
        std::fs::set_permissions(temporary.path(), metadata.permissions())
            .map_err(|error| anyhow!("cannot write {name}: {}", plain(&error)))?;
    }
    temporary
        .persist(path)
        .map_err(|error| anyhow!("cannot write {name}: {}", plain(&error.error)))?;
    Ok(())
}

/// The folder a file `path` goes into (`.` for a bare file name).
pub fn parent_folder(path: &Path) -> &Path {
    match path.parent() {
        Some(parent) if !parent.as_os_str().is_empty() => parent,
        _ => Path::new("."),
    }
}

/// The mode a new file gets from `File::create` (0666, less the umask
/// when the file is created).
#[cfg(unix)]
pub fn new_file_permissions() -> Option<std::fs::Permissions> {
    use std::os::unix::fs::PermissionsExt as _;
    Some(std::fs::Permissions::from_mode(0o666))
}

/// Elsewhere the platform's default.
#[cfg(not(unix))]
pub fn new_file_permissions() -> Option<std::fs::Permissions> {
    None
}

/// The mode a new folder gets from `create_dir` (0777, less the umask).
#[cfg(unix)]
pub fn new_folder_permissions() -> Option<std::fs::Permissions> {
    use std::os::unix::fs::PermissionsExt as _;
    Some(std::fs::Permissions::from_mode(0o777))
}

/// Elsewhere the platform's default.
#[cfg(not(unix))]
pub fn new_folder_permissions() -> Option<std::fs::Permissions> {
    None
}

/// An I/O error's cause without the path a library may have added to it
/// (a temporary file's name means nothing to the user).
pub fn plain(error: &std::io::Error) -> String {
    match error.raw_os_error() {
        Some(code) => std::io::Error::from_raw_os_error(code).to_string(),
        None => error.kind().to_string(),
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;

    #[test]
    fn replaces_a_file_whole() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("out.csv");
        std::fs::write(&path, "old, longer content").unwrap();
        write_atomically(&path, b"new").unwrap();
        assert_eq!(std::fs::read(&path).unwrap(), b"new");
        assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 1);
    }

    /// A new file gets what `File::create` gives; a replaced file keeps
    /// its mode.
    #[cfg(unix)]
    #[test]
    fn permissions_are_those_of_a_plain_create() {
        use std::os::unix::fs::PermissionsExt as _;
        let dir = tempfile::tempdir().unwrap();
        let reference = dir.path().join("reference");
        std::fs::File::create(&reference).unwrap();
        let mode = |path: &Path| std::fs::metadata(path).unwrap().permissions().mode() & 0o777;
        let new = dir.path().join("new.csv");
        write_atomically(&new, b"x").unwrap();
        assert_eq!(mode(&new), mode(&reference));
        let kept = dir.path().join("kept.csv");
        std::fs::write(&kept, b"old").unwrap();
        std::fs::set_permissions(&kept, std::fs::Permissions::from_mode(0o640)).unwrap();
        write_atomically(&kept, b"new").unwrap();
        assert_eq!(mode(&kept), 0o640);
    }

    #[test]
    fn errors_name_the_destination_not_a_temporary() {
        let dir = tempfile::tempdir().unwrap();
        let missing = dir.path().join("no-such-folder").join("out.csv");
        let error = format!("{:#}", write_atomically(&missing, b"x").unwrap_err());
        assert!(
            error.contains("no-such-folder") && error.contains("does not exist"),
            "{error}"
        );
        assert!(!error.contains(".looming-"), "{error}");
        let error = format!("{:#}", write_atomically(dir.path(), b"x").unwrap_err());
        assert!(error.contains("is a folder"), "{error}");
    }

    /// A named pipe (like `/dev/null`, not a regular file) is written
    /// through, not renamed over.
    #[cfg(unix)]
    #[test]
    fn writes_through_special_files() {
        use std::os::unix::fs::FileTypeExt as _;
        let dir = tempfile::tempdir().unwrap();
        let fifo = dir.path().join("pipe");
        let made = std::process::Command::new("mkfifo")
            .arg(&fifo)
            .status()
            .unwrap();
        assert!(made.success());
        let reader = {
            let fifo = fifo.clone();
            std::thread::spawn(move || std::fs::read(fifo).unwrap())
        };
        write_atomically(&fifo, b"through the pipe").unwrap();
        // Checked before joining: had the pipe been renamed over, the
        // reader would wait forever.
        assert!(std::fs::metadata(&fifo).unwrap().file_type().is_fifo());
        assert_eq!(reader.join().unwrap(), b"through the pipe");
    }
}
