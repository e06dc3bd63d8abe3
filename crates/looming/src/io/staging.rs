//! Multi-file outputs (`simulate`, `demo`) written whole or not at all.
//!
//! A run's files are written into a hidden temporary folder beside the
//! destination (`.looming-staging-*`, removed on error, on drop and on
//! Ctrl-C, see [`crate::io::cleanup`]). [`StagedFolder::commit`] then
//! swaps them in once every file is complete: a destination that does not
//! exist is the staged folder renamed (one atomic step); into an existing
//! folder each file is renamed over its old version, so the folder never
//! holds new files beside old ones of a run that failed, and files of
//! other names in it are left alone. Folders created for the destination
//! (`out/` of `out/fig3`) are removed again when the run fails.

use std::path::{Path, PathBuf};

use anyhow::{Result, anyhow, bail};

use crate::io::atomic::{new_folder_permissions, parent_folder, plain};
use crate::io::cleanup::Registration;

/// A destination folder being written.
#[derive(Debug)]
pub struct StagedFolder {
    destination: PathBuf,
    staging: tempfile::TempDir,
    files: Vec<String>,
    /// Ancestors created for the destination, outermost first.
    created: Vec<PathBuf>,
    committed: bool,
    _registration: Registration,
}

impl StagedFolder {
    /// Prepares to write the folder `destination` (which may exist; it must
    /// not be a file).
    pub fn new(destination: &Path) -> Result<Self> {
        let name = destination.display();
        if std::fs::metadata(destination).is_ok_and(|metadata| !metadata.is_dir()) {
            bail!("cannot write {name}: it exists and is not a folder");
        }
        let parent = parent_folder(destination);
        let created = create_missing_folders(parent)
            .map_err(|error| anyhow!("cannot create {}: {}", parent.display(), plain(&error)))?;
        let mut builder = tempfile::Builder::new();
        builder.prefix(".looming-staging-");
        if let Some(permissions) = new_folder_permissions() {
            builder.permissions(permissions);
        }
        let staging = match builder.tempdir_in(parent) {
            Ok(staging) => staging,
            Err(error) => {
                remove_empty_folders(&created);
                bail!("cannot write {name}: {}", plain(&error));
            }
        };
        let registration = Registration::new(staging.path());
        Ok(Self {
            destination: destination.to_path_buf(),
            staging,
            files: Vec::new(),
            created,
            committed: false,
            _registration: registration,
        })
    }

    /// Where file `name` of the output is to be written now (in the
    /// temporary folder); it is swapped in by [`Self::commit`].
    pub fn file(&mut self, name: &str) -> PathBuf {
        if !self.files.iter().any(|file| file == name) {
            self.files.push(name.to_owned());
        }
        self.staging.path().join(name)
    }

    /// The final path of file `name`.
    pub fn final_path(&self, name: &str) -> PathBuf {
        self.destination.join(name)
    }

    /// Swaps the written files in.
    pub fn commit(mut self) -> Result<()> {
        let name = self.destination.display().to_string();
        if std::fs::symlink_metadata(&self.destination).is_err() {
            std::fs::rename(self.staging.path(), &self.destination)
                .map_err(|error| anyhow!("cannot write {name}: {}", plain(&error)))?;
            self.committed = true;
            return Ok(());
        }
        for file in &self.files {
            std::fs::rename(self.staging.path().join(file), self.destination.join(file))
                .map_err(|error| anyhow!("cannot write {name}/{file}: {}", plain(&error)))?;
        }
        self.committed = true;
        Ok(())
    }
}

impl Drop for StagedFolder {
    fn drop(&mut self) {
        if !self.committed {
            // The staging folder goes with `self.staging`; the folders made
            // for the destination go too, unless something else is in them.
            let _ = std::fs::remove_dir_all(self.staging.path());
            remove_empty_folders(&self.created);
        }
    }
}

/// Creates `folder` and its missing ancestors; returns those it created,
/// outermost first.
fn create_missing_folders(folder: &Path) -> std::io::Result<Vec<PathBuf>> {
    let mut missing = Vec::new();
    let mut current = Some(folder);
    while let Some(path) = current {
        if path.as_os_str().is_empty() || std::fs::symlink_metadata(path).is_ok() {
            break;
        }
        missing.push(path.to_path_buf());
        current = path.parent();
    }
    missing.reverse();
    for path in &missing {
        std::fs::create_dir(path)?;
    }
    Ok(missing)
}

/// Removes the folders `created` (outermost first) that are empty.
fn remove_empty_folders(created: &[PathBuf]) {
    for path in created.iter().rev() {
        let _ = std::fs::remove_dir(path);
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;

    #[test]
    fn nothing_appears_until_commit() {
        let dir = tempfile::tempdir().unwrap();
        let destination = dir.path().join("out").join("run");
        {
            let mut folder = StagedFolder::new(&destination).unwrap();
            std::fs::write(folder.file("trace.csv"), b"new").unwrap();
            // Dropped: no `out/`, no staging folder.
        }
        assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 0);
        let mut folder = StagedFolder::new(&destination).unwrap();
        std::fs::write(folder.file("trace.csv"), b"first").unwrap();
        folder.commit().unwrap();
        std::fs::write(destination.join("notes.txt"), b"mine").unwrap();
        let mut folder = StagedFolder::new(&destination).unwrap();
        std::fs::write(folder.file("trace.csv"), b"second").unwrap();
        folder.commit().unwrap();
        assert_eq!(
            std::fs::read(destination.join("trace.csv")).unwrap(),
            b"second"
        );
        assert_eq!(
            std::fs::read(destination.join("notes.txt")).unwrap(),
            b"mine"
        );
        assert_eq!(
            std::fs::read_dir(dir.path().join("out")).unwrap().count(),
            1
        );
    }
}
