//! Output folders as transactions: a command checks and locks its `--out` folder before it
//! solves, writes every file into a sibling staging folder, and swaps that folder in at the
//! end. A reader sees the earlier run's folder or the new one, never a mix of two runs; a
//! second command on the same folder is refused while the first holds the lock.
//!
//! Layout next to `DIR` (same parent, so that the renames stay on one file system):
//! `.DIR.lock` (the lock, an advisory `flock` released when the process ends),
//! `.DIR.tmp-PID` (the staging folder), `.DIR.old-PID` (the replaced folder, removed after
//! the swap). Leftovers of a killed process are removed by the next run, under the lock.

use std::fs::{File, OpenOptions, TryLockError};
use std::path::{Path, PathBuf};

use anyhow::{bail, Context, Result};

/// A locked output folder with its staging folder.
#[derive(Debug)]
pub struct OutputFolder {
    target: PathBuf,
    staging: PathBuf,
    parent: PathBuf,
    name: String,
    /// Held for the life of the value (the lock is released on drop or at exit).
    _lock: File,
    committed: bool,
}

impl OutputFolder {
    /// Checks `target` (a folder or nothing, its parent creatable and writable), takes its
    /// lock, clears leftovers of killed runs and creates the empty staging folder.
    ///
    /// # Errors
    /// `target` is a file, the parent cannot be created or written, or another run holds
    /// the lock.
    pub fn prepare(target: &Path) -> Result<Self> {
        if target.exists() && !target.is_dir() {
            bail!("--out {}: is a file, not a folder (the results are a folder of files)", target.display());
        }
        let name = target
            .file_name()
            .and_then(|n| n.to_str())
            .filter(|n| !n.is_empty() && *n != "." && *n != "..")
            .with_context(|| format!("--out {}: needs a folder name (e.g. out/run)", target.display()))?
            .to_owned();
        let parent = match target.parent() {
            Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
            _ => PathBuf::from("."),
        };
        std::fs::create_dir_all(&parent).with_context(|| format!("cannot create {}", parent.display()))?;
        let lock_path = parent.join(format!(".{name}.lock"));
        let lock = OpenOptions::new()
            .create(true)
            .truncate(false)
            .write(true)
            .open(&lock_path)
            .with_context(|| format!("cannot write in {} (lock file {})", parent.display(), lock_path.display()))?;
        match lock.try_lock() {
            Ok(()) => {}
            Err(TryLockError::WouldBlock) => bail!(
                "--out {}: another pontryagin run is writing this folder (lock {}); wait for it or choose another --out",
                target.display(),
                lock_path.display()
            ),
            Err(TryLockError::Error(e)) => {
                return Err(e).with_context(|| format!("cannot lock {}", lock_path.display()));
            }
        }
        remove_leftovers(&parent, &name);
        let staging = parent.join(format!(".{name}.tmp-{}", std::process::id()));
        std::fs::create_dir(&staging).with_context(|| format!("cannot write in {}", parent.display()))?;
        Ok(OutputFolder {
            target: target.to_path_buf(),
            staging,
            parent,
            name,
            _lock: lock,
            committed: false,
        })
    }

    /// Where the command writes its files.
    pub fn staging(&self) -> &Path {
        &self.staging
    }

    /// `path` (inside the staging folder) as it will be named after [`Self::commit`].
    pub fn final_path(&self, path: &Path) -> PathBuf {
        path.strip_prefix(&self.staging).map_or_else(|_| path.to_path_buf(), |rel| self.target.join(rel))
    }

    /// Swaps the staging folder in place of the target: the old folder is renamed aside,
    /// the staging folder renamed to the target, the old one removed.
    ///
    /// # Errors
    /// A rename fails (the staging folder is then kept and named in the message).
    pub fn commit(mut self) -> Result<()> {
        let old = self.parent.join(format!(".{}.old-{}", self.name, std::process::id()));
        let had_old = self.target.exists();
        if had_old {
            std::fs::rename(&self.target, &old)
                .with_context(|| format!("cannot replace {} (results kept in {})", self.target.display(), self.staging.display()))?;
        }
        if let Err(e) = std::fs::rename(&self.staging, &self.target) {
            if had_old {
                let _ = std::fs::rename(&old, &self.target);
            }
            self.committed = true; // keep the staged results for the user
            return Err(e).with_context(|| {
                format!("cannot move the results into {} (kept in {})", self.target.display(), self.staging.display())
            });
        }
        self.committed = true;
        if had_old {
            let _ = std::fs::remove_dir_all(&old);
        }
        Ok(())
    }
}

impl Drop for OutputFolder {
    fn drop(&mut self) {
        if !self.committed {
            let _ = std::fs::remove_dir_all(&self.staging);
        }
    }
}

/// Removes `.NAME.tmp-*` and `.NAME.old-*` in `parent` (left by a killed run; the caller
/// holds the lock, so no live run owns them).
fn remove_leftovers(parent: &Path, name: &str) {
    let prefixes = [format!(".{name}.tmp-"), format!(".{name}.old-")];
    let Ok(entries) = std::fs::read_dir(parent) else { return };
    for e in entries.flatten() {
        let file_name = e.file_name();
        let Some(n) = file_name.to_str() else { continue };
        if prefixes.iter().any(|p| n.strip_prefix(p.as_str()).is_some_and(|pid| pid.chars().all(|c| c.is_ascii_digit()))) {
            let _ = std::fs::remove_dir_all(e.path());
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn scratch(tag: &str) -> PathBuf {
        let d = std::env::temp_dir().join(format!("pontryagin-outdir-{tag}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&d);
        std::fs::create_dir_all(&d).unwrap();
        d
    }

    #[test]
    fn commit_replaces_the_whole_folder() {
        let d = scratch("commit");
        let target = d.join("run");
        std::fs::create_dir_all(&target).unwrap();
        std::fs::write(target.join("stale.svg"), "old").unwrap();
        let f = OutputFolder::prepare(&target).unwrap();
        std::fs::write(f.staging().join("summary.json"), "{}").unwrap();
        assert_eq!(f.final_path(&f.staging().join("summary.json")), target.join("summary.json"));
        f.commit().unwrap();
        assert!(target.join("summary.json").exists());
        assert!(!target.join("stale.svg").exists(), "a file of the earlier run survived");
        let left: Vec<_> = std::fs::read_dir(&d).unwrap().flatten().map(|e| e.file_name()).collect();
        assert_eq!(left.len(), 2, "{left:?}"); // run and .run.lock
    }

    #[test]
    fn a_dropped_transaction_leaves_the_old_folder() {
        let d = scratch("drop");
        let target = d.join("run");
        std::fs::create_dir_all(&target).unwrap();
        std::fs::write(target.join("summary.json"), "old").unwrap();
        {
            let f = OutputFolder::prepare(&target).unwrap();
            std::fs::write(f.staging().join("summary.json"), "new").unwrap();
        }
        assert_eq!(std::fs::read_to_string(target.join("summary.json")).unwrap(), "old");
        assert_eq!(std::fs::read_dir(&d).unwrap().count(), 2);
    }

    #[test]
    fn a_file_as_out_is_refused_before_any_work() {
        let d = scratch("file");
        let target = d.join("run");
        std::fs::write(&target, "x").unwrap();
        let e = OutputFolder::prepare(&target).unwrap_err().to_string();
        assert!(e.contains("is a file"), "{e}");
    }

    #[test]
    fn a_second_run_on_the_same_folder_is_refused() {
        let d = scratch("lock");
        let target = d.join("run");
        let first = OutputFolder::prepare(&target).unwrap();
        let e = OutputFolder::prepare(&target).unwrap_err().to_string();
        assert!(e.contains("another pontryagin run"), "{e}");
        drop(first);
        OutputFolder::prepare(&target).unwrap();
    }

    #[test]
    fn leftovers_of_a_killed_run_are_removed() {
        let d = scratch("left");
        std::fs::create_dir_all(d.join(".run.tmp-12345")).unwrap();
        std::fs::create_dir_all(d.join(".run.old-777")).unwrap();
        std::fs::create_dir_all(d.join(".run.tmp-keep")).unwrap();
        let f = OutputFolder::prepare(&d.join("run")).unwrap();
        assert!(!d.join(".run.tmp-12345").exists() && !d.join(".run.old-777").exists());
        assert!(d.join(".run.tmp-keep").exists());
        f.commit().unwrap();
    }
}
