//! Output files: never an input, always in an existing folder.

use std::path::{Path, PathBuf};

use anyhow::{Context, bail};

/// The absolute, symlink-free form of `path`, for files that may not exist yet (their folder
/// must).
fn resolved(path: &Path) -> Option<PathBuf> {
    if let Ok(p) = path.canonicalize() {
        return Some(p);
    }
    let parent = match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p.canonicalize().ok()?,
        _ => std::env::current_dir().ok()?,
    };
    Some(parent.join(path.file_name()?))
}

/// True when both paths exist and are the same file (hard links included).
#[cfg(unix)]
fn same_file(a: &Path, b: &Path) -> bool {
    use std::os::unix::fs::MetadataExt;
    match (std::fs::metadata(a), std::fs::metadata(b)) {
        (Ok(x), Ok(y)) => (x.dev(), x.ino()) == (y.dev(), y.ino()),
        _ => false,
    }
}

/// Without inode numbers, [`resolved`] paths are the only test.
#[cfg(not(unix))]
fn same_file(_: &Path, _: &Path) -> bool {
    false
}

/// Checks that `output` can be written: its folder exists and it is none of `inputs`.
pub fn check_output(output: &Path, inputs: &[&Path]) -> anyhow::Result<()> {
    let out = resolved(output)
        .with_context(|| format!("{}: the output folder does not exist", output.display()))?;
    for source in inputs {
        if resolved(source).is_some_and(|p| p == out) || same_file(source, output) {
            bail!(
                "{}: refusing to overwrite the input {}",
                output.display(),
                source.display()
            );
        }
    }
    Ok(())
}
