//! Temporary files and folders removed on error and on Ctrl-C.
//!
//! Every output is first written to a temporary file or folder beside its
//! destination (see [`crate::io::atomic`] and [`crate::io::staging`]). The
//! owner of such a path registers it here for as long as it exists
//! ([`Registration`], unregistered on drop); on an error the owner's drop
//! removes it. [`install_interrupt_handler`] makes Ctrl-C (SIGINT, and
//! SIGTERM) remove every registered path, then exit with status 130 (the
//! shell's convention for a process stopped by SIGINT), so an interrupted
//! `render` or `simulate` leaves neither a hidden folder nor a `.tmp` file.
//! A SIGKILL cannot be caught: that one leaves its temporary behind.

use std::path::{Path, PathBuf};
use std::sync::Mutex;
use std::sync::atomic::{AtomicBool, Ordering};

/// Exit status after an interrupt: 128 + SIGINT.
pub const EXIT_INTERRUPTED: i32 = 130;

/// The paths to remove on an interrupt, by registration id.
static REGISTERED: Mutex<Vec<(u64, PathBuf)>> = Mutex::new(Vec::new());

/// Set by the interrupt handler before it removes anything.
static INTERRUPTED: AtomicBool = AtomicBool::new(false);

/// Held by the interrupt handler from the start of its cleanup until it
/// exits the process.
static CLEANING: Mutex<()> = Mutex::new(());

/// The next registration id.
static NEXT_ID: Mutex<u64> = Mutex::new(0);

/// A temporary path that an interrupt removes while this value lives.
#[derive(Debug)]
pub struct Registration {
    id: u64,
}

impl Registration {
    /// Registers `path` (a file or a folder) for removal on an interrupt.
    pub fn new(path: &Path) -> Self {
        let id = {
            let mut next = NEXT_ID
                .lock()
                .unwrap_or_else(std::sync::PoisonError::into_inner);
            *next += 1;
            *next
        };
        REGISTERED
            .lock()
            .unwrap_or_else(std::sync::PoisonError::into_inner)
            .push((id, path.to_path_buf()));
        Self { id }
    }
}

impl Drop for Registration {
    fn drop(&mut self) {
        REGISTERED
            .lock()
            .unwrap_or_else(std::sync::PoisonError::into_inner)
            .retain(|(id, _)| *id != self.id);
    }
}

/// Removes every registered path (files and folders, best effort).
pub fn remove_registered() {
    let paths: Vec<PathBuf> = REGISTERED
        .lock()
        .unwrap_or_else(std::sync::PoisonError::into_inner)
        .drain(..)
        .map(|(_, path)| path)
        .collect();
    remove_paths(&paths);
}

/// The registered paths, oldest first.
pub fn registered_paths() -> Vec<PathBuf> {
    REGISTERED
        .lock()
        .unwrap_or_else(std::sync::PoisonError::into_inner)
        .iter()
        .map(|(_, path)| path.clone())
        .collect()
}

/// Removes files and folders (best effort; a missing one is fine).
fn remove_paths(paths: &[PathBuf]) {
    for path in paths {
        let removed = match std::fs::symlink_metadata(path) {
            Ok(metadata) if metadata.is_dir() => remove_folder_being_written(path),
            Ok(_) => std::fs::remove_file(path),
            Err(_) => Ok(()),
        };
        if let Err(error) = removed {
            eprintln!("warning: cannot remove {}: {error}", path.display());
        }
    }
}

/// Attempts at removing a folder that other threads may still write into.
const REMOVE_ATTEMPTS: usize = 50;

/// Removes a folder while the command's worker threads may still be
/// writing into it (an interrupt does not stop them): the folder is first
/// renamed, so that files they create by its old path fail, then removed,
/// again while a file created just before the rename keeps it non-empty.
fn remove_folder_being_written(path: &Path) -> std::io::Result<()> {
    let mut doomed = path.as_os_str().to_owned();
    doomed.push(".removing");
    let doomed = PathBuf::from(doomed);
    let target = if std::fs::rename(path, &doomed).is_ok() {
        doomed
    } else {
        path.to_path_buf()
    };
    let mut attempt = 0;
    loop {
        match std::fs::remove_dir_all(&target) {
            Ok(()) => return Ok(()),
            // Gone (an entry vanishing under the walk is retried).
            Err(_) if std::fs::symlink_metadata(&target).is_err() => return Ok(()),
            Err(error) => {
                attempt += 1;
                if attempt >= REMOVE_ATTEMPTS {
                    return Err(error);
                }
                std::thread::sleep(std::time::Duration::from_millis(10));
            }
        }
    }
}

/// Set by a command that stops by itself on an interrupt
/// ([`finish_on_interrupt`]).
static GRACEFUL: AtomicBool = AtomicBool::new(false);

/// Set by the first interrupt in graceful mode.
static STOP_REQUESTED: AtomicBool = AtomicBool::new(false);

/// Makes the first Ctrl-C only request a stop ([`stop_requested`]), for a
/// command that then finishes its work in flight and writes what it has
/// (`looming sweep`); a second Ctrl-C removes the temporaries and exits as
/// usual.
pub fn finish_on_interrupt() {
    GRACEFUL.store(true, Ordering::SeqCst);
}

/// Whether an interrupt asked a graceful command to stop.
pub fn stop_requested() -> bool {
    STOP_REQUESTED.load(Ordering::SeqCst)
}

/// Installs the Ctrl-C (and SIGTERM) handler: remove what is registered,
/// then exit with [`EXIT_INTERRUPTED`] (in graceful mode, the first one
/// only requests a stop). Failing to install it is not an error (the
/// outputs stay whole; only temporaries could be left).
pub fn install_interrupt_handler() {
    let installed = ctrlc::set_handler(|| {
        if GRACEFUL.load(Ordering::SeqCst) && !STOP_REQUESTED.swap(true, Ordering::SeqCst) {
            eprintln!("interrupted: finishing the runs in flight (Ctrl-C again to quit now)");
            return;
        }
        let _cleaning = CLEANING
            .lock()
            .unwrap_or_else(std::sync::PoisonError::into_inner);
        INTERRUPTED.store(true, Ordering::SeqCst);
        remove_registered();
        eprintln!("interrupted: temporary files removed, no output written");
        std::process::exit(EXIT_INTERRUPTED);
    });
    if let Err(error) = installed {
        eprintln!("warning: cannot install the Ctrl-C handler: {error}");
    }
}

/// Called by the binary before it exits: after an interrupt the command
/// may have failed because its temporary folder was removed under it;
/// that error is not reported, and the handler's exit (status 130) is
/// waited for instead.
pub fn wait_if_interrupted() {
    if INTERRUPTED.load(Ordering::SeqCst) {
        // Blocks until the handler exits the process.
        let _cleaning = CLEANING
            .lock()
            .unwrap_or_else(std::sync::PoisonError::into_inner);
        std::process::exit(EXIT_INTERRUPTED);
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;

    // `remove_registered` itself is tested end to end (an interrupted
    // `render`, tests/safety.rs): called here it would remove the
    // temporaries of tests running in parallel.
    #[test]
    fn registers_while_alive_and_removes_files_and_folders() {
        let dir = tempfile::tempdir().unwrap();
        let (file, folder) = (dir.path().join("file"), dir.path().join("folder"));
        std::fs::write(&file, b"x").unwrap();
        std::fs::create_dir(&folder).unwrap();
        std::fs::write(folder.join("inside"), b"x").unwrap();
        let registration = Registration::new(&file);
        assert!(registered_paths().contains(&file));
        drop(registration);
        assert!(!registered_paths().contains(&file));
        remove_paths(&[file.clone(), folder.clone(), dir.path().join("missing")]);
        assert!(!file.exists() && !folder.exists());
    }
}
