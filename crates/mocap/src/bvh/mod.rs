//! BVH (Biovision hierarchy): reader, writer and file loading.

mod parse;
mod write;

use std::path::Path;

pub use parse::{BvhChannels, parse_bvh, parse_bvh_bytes, parse_bvh_channels};
pub use write::{BvhWriteOptions, WriteError, write_bvh};

use crate::{Animation, LoadError};

/// How to read a BVH file.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct BvhOptions {
    /// Metres per file unit. `None` (the default) detects it from the rest pose: the candidate
    /// among metres, centimetres, millimetres, inches and CMU units (1/0.45 inch) that gives a
    /// plausible human size (see [`crate::units::detect_unit_m`]).
    pub unit_m: Option<f64>,
    /// Accept content after the last declared frame, and fewer frames than declared, keeping the
    /// frames read and reporting the problem in [`Animation::warnings`] instead of failing.
    pub lenient: bool,
}

/// Reads and parses the BVH file at `path`.
pub fn load_bvh(path: impl AsRef<Path>, options: &BvhOptions) -> Result<Animation, LoadError> {
    let path = path.as_ref();
    let bytes = crate::animation::read(path)?;
    parse_bvh_bytes(&bytes, options).map_err(|source| LoadError::Parse {
        path: path.to_path_buf(),
        source,
    })
}

/// Writes `animation` as a BVH file at `path`, atomically (a temporary file in the same folder,
/// then a rename), with the default [`BvhWriteOptions`].
pub fn save_bvh(path: impl AsRef<Path>, animation: &Animation) -> Result<(), crate::SaveError> {
    let path = path.as_ref();
    let text = write_bvh(
        &animation.skeleton,
        &animation.clip,
        &BvhWriteOptions::default(),
    )
    .map_err(|e| crate::SaveError::Write {
        path: path.to_path_buf(),
        message: e.to_string(),
    })?;
    crate::animation::write_atomically(path, text.as_bytes())
}
