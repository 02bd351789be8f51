//! `puppetry convert`: BVH or ASF/AMC in, BVH out.

use std::path::{Path, PathBuf};

use anyhow::{Context, bail};
use mocap::BvhWriteOptions;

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

/// The `convert` command: refuses to write over an input, writes atomically.
pub fn run(
    input: &Path,
    skeleton: Option<&Path>,
    output: &Path,
    decimals: Option<u8>,
) -> anyhow::Result<()> {
    let ext = output
        .extension()
        .and_then(|e| e.to_str())
        .unwrap_or("")
        .to_ascii_lowercase();
    match ext.as_str() {
        "bvh" => {}
        "gltf" | "glb" => bail!("{}: glTF output is not supported yet", output.display()),
        _ => bail!(
            "{}: unknown output format '{ext}': expected .bvh",
            output.display()
        ),
    }
    let out = resolved(output)
        .with_context(|| format!("{}: the output folder does not exist", output.display()))?;
    for source in std::iter::once(input).chain(skeleton) {
        if resolved(source).is_some_and(|p| p == out) || same_file(source, output) {
            bail!(
                "{}: refusing to overwrite the input {}",
                output.display(),
                source.display()
            );
        }
    }
    let loaded = mocap::load_any(input, skeleton)?;
    let a = &loaded.animation;
    let text = mocap::write_bvh(&a.skeleton, &a.clip, &BvhWriteOptions { decimals })
        .with_context(|| format!("{}", output.display()))?;
    mocap::write_atomically(output, text.as_bytes())?;
    println!(
        "wrote {} ({} joints, {} frames, {})",
        output.display(),
        a.skeleton.len(),
        a.clip.num_frames(),
        mocap::units::unit_name(a.skeleton.source_unit_m)
    );
    Ok(())
}
