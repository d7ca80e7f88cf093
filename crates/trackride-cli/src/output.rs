//! Output directories that appear whole or not at all: files are written into a
//! temporary sibling directory and moved into place only after the run succeeded.

use std::fs;
use std::path::{Path, PathBuf};

use anyhow::{Context, Result};

/// A temporary directory that becomes `target` on [`Staging::commit`], and is
/// removed if dropped uncommitted (a failed run leaves nothing behind).
pub struct Staging {
    dir: PathBuf,
    target: PathBuf,
    committed: bool,
}

impl Staging {
    /// Creates the temporary directory beside `target` (same file system, so renames are atomic).
    pub fn new(target: &Path) -> Result<Staging> {
        let name = target
            .file_name()
            .map(|n| n.to_string_lossy().into_owned())
            .unwrap_or_else(|| "trackride-out".into());
        let parent = match target.parent() {
            Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
            _ => PathBuf::from("."),
        };
        fs::create_dir_all(&parent).with_context(|| format!("cannot create {}", parent.display()))?;
        let dir = parent.join(format!(".{name}.tmp-{}", std::process::id()));
        if dir.exists() {
            fs::remove_dir_all(&dir).ok();
        }
        fs::create_dir(&dir).with_context(|| format!("cannot create {}", dir.display()))?;
        Ok(Staging {
            dir,
            target: target.to_path_buf(),
            committed: false,
        })
    }

    /// Path of a file inside the staging directory.
    pub fn path(&self, file: &str) -> PathBuf {
        self.dir.join(file)
    }

    /// Moves the results into place. A new target is one rename; into an existing
    /// directory each file is renamed over its old version, so other commands' files stay.
    pub fn commit(mut self) -> Result<PathBuf> {
        if !self.target.exists() {
            fs::rename(&self.dir, &self.target)
                .with_context(|| format!("cannot move results to {}", self.target.display()))?;
        } else {
            if !self.target.is_dir() {
                anyhow::bail!("{} exists and is not a directory", self.target.display());
            }
            for entry in fs::read_dir(&self.dir)? {
                let entry = entry?;
                let dest = self.target.join(entry.file_name());
                if dest.is_dir() {
                    fs::remove_dir_all(&dest).ok();
                }
                fs::rename(entry.path(), &dest)
                    .with_context(|| format!("cannot move results to {}", dest.display()))?;
            }
            fs::remove_dir(&self.dir).ok();
        }
        self.committed = true;
        Ok(self.target.clone())
    }
}

impl Drop for Staging {
    fn drop(&mut self) {
        if !self.committed {
            fs::remove_dir_all(&self.dir).ok();
        }
    }
}
