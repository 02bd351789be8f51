//! `puppetry convert`: BVH, ASF/AMC or glTF in; BVH or glTF (`.gltf`, `.glb`) out.

use std::path::Path;

use anyhow::{Context, bail};
use mocap::BvhWriteOptions;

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
    if !matches!(ext.as_str(), "bvh" | "gltf" | "glb") {
        bail!(
            "{}: unknown output format '{ext}': expected .bvh, .gltf or .glb",
            output.display()
        );
    }
    let inputs: Vec<&Path> = std::iter::once(input).chain(skeleton).collect();
    crate::files::check_output(output, &inputs)?;
    let loaded = mocap::load_any(input, skeleton)?;
    let a = &loaded.animation;
    if ext == "bvh" {
        let text = mocap::write_bvh(&a.skeleton, &a.clip, &BvhWriteOptions { decimals })
            .with_context(|| format!("{}", output.display()))?;
        mocap::write_atomically(output, text.as_bytes())?;
    } else {
        mocap::gltf::save(output, &a.skeleton, &a.clip)
            .with_context(|| format!("{}", output.display()))?;
    }
    println!(
        "wrote {} ({} joints, {} frames, {})",
        output.display(),
        a.skeleton.len(),
        a.clip.num_frames(),
        mocap::units::unit_name(a.skeleton.source_unit_m)
    );
    Ok(())
}
