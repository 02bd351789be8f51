//! What a reader returns, and loading any supported file by its extension.

use std::path::{Path, PathBuf};

use crate::{Clip, LoadError, ParseError, Skeleton};

/// A skeleton and its motion, as read from a file.
#[derive(Clone, Debug, PartialEq)]
pub struct Animation {
    /// The joint tree, in metres, with [`Skeleton::source_unit_m`] recording the file's unit.
    pub skeleton: Skeleton,
    /// The motion on `skeleton`.
    pub clip: Clip,
    /// Problems a lenient reader accepted (positions as in errors).
    pub warnings: Vec<ParseError>,
}

/// A file format the loaders know.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Format {
    /// Biovision hierarchy (`.bvh`).
    Bvh,
    /// Acclaim skeleton and motion (`.asf` + `.amc`).
    AsfAmc,
    /// An Acclaim skeleton alone (`.asf`), read as a clip of no frames.
    Asf,
    /// glTF 2.0 skinned animation (`.gltf` or `.glb`).
    Gltf,
}

impl Format {
    /// A short lower-case name: `"bvh"`, `"asf/amc"`, `"asf"`, `"gltf"`.
    pub fn name(self) -> &'static str {
        match self {
            Format::Bvh => "bvh",
            Format::AsfAmc => "asf/amc",
            Format::Asf => "asf",
            Format::Gltf => "gltf",
        }
    }
}

/// What [`load_any`] read.
#[derive(Clone, Debug, PartialEq)]
pub struct Loaded {
    /// The format, from the file extension.
    pub format: Format,
    /// The skeleton and motion.
    pub animation: Animation,
}

/// Loads a BVH (`.bvh`), ASF/AMC (`.amc`, with its skeleton), ASF (`.asf`) or glTF (`.gltf`,
/// `.glb`) file, telling the format from the extension, with default options.
///
/// An AMC file needs its ASF: `skeleton`, or failing that the CMU naming convention
/// (`05_02.amc` → `05.asf` in the same folder).
pub fn load_any(path: &Path, skeleton: Option<&Path>) -> Result<Loaded, LoadError> {
    let ext = path
        .extension()
        .and_then(|e| e.to_str())
        .unwrap_or("")
        .to_ascii_lowercase();
    let format_error = |message: String| LoadError::Format {
        path: path.to_path_buf(),
        message,
    };
    match ext.as_str() {
        "bvh" => Ok(Loaded {
            format: Format::Bvh,
            animation: crate::load_bvh(path, &crate::BvhOptions::default())?,
        }),
        "amc" => {
            let asf = match skeleton {
                Some(s) => s.to_path_buf(),
                None => cmu_skeleton_for(path).ok_or_else(|| {
                    format_error("an AMC file needs its ASF skeleton (--skeleton FILE.asf)".into())
                })?,
            };
            let animation = crate::load_asf_amc(&asf, path, &crate::AcclaimOptions::default())?;
            Ok(Loaded {
                format: Format::AsfAmc,
                animation,
            })
        }
        "asf" => {
            let options = crate::AcclaimOptions::default();
            let asf = crate::load_asf(path)?;
            let (skeleton, clip) = asf.to_rest_clip(&options);
            Ok(Loaded {
                format: Format::Asf,
                animation: Animation {
                    skeleton,
                    clip,
                    warnings: Vec::new(),
                },
            })
        }
        "gltf" | "glb" => {
            let (skeleton, clip) = crate::gltf::load(path)?;
            Ok(Loaded {
                format: Format::Gltf,
                animation: Animation {
                    skeleton,
                    clip,
                    warnings: Vec::new(),
                },
            })
        }
        _ => Err(format_error(format!(
            "unknown extension '{ext}': expected .bvh, .amc, .asf, .gltf or .glb"
        ))),
    }
}

/// `SS_TT.amc` → `SS.asf` beside it, when that file exists.
fn cmu_skeleton_for(amc: &Path) -> Option<PathBuf> {
    let stem = amc.file_stem()?.to_str()?;
    let subject = stem.split('_').next()?;
    let asf = amc.with_file_name(format!("{subject}.asf"));
    asf.is_file().then_some(asf)
}

/// Reads a whole file, naming it in the error.
pub(crate) fn read(path: &Path) -> Result<Vec<u8>, LoadError> {
    std::fs::read(path).map_err(|source| LoadError::Io {
        path: path.to_path_buf(),
        source,
    })
}

/// An error of a `save` function.
#[derive(Debug, thiserror::Error)]
pub enum SaveError {
    /// The data cannot be written in this format.
    #[error("{}: {message}", path.display())]
    Write {
        /// The file.
        path: PathBuf,
        /// Why, in one sentence.
        message: String,
    },
    /// Writing or renaming the file failed.
    #[error("{}: {source}", path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// The I/O error.
        source: std::io::Error,
    },
}

/// Writes `bytes` to `path` through a temporary file in the same folder and a rename, so that
/// `path` holds either its old content or the complete new content, never a partial file.
pub fn write_atomically(path: &Path, bytes: &[u8]) -> Result<(), SaveError> {
    use std::io::Write;
    let io = |source| SaveError::Io {
        path: path.to_path_buf(),
        source,
    };
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    let tmp = path.with_file_name(format!(".{name}.tmp-{}", std::process::id()));
    let result = (|| {
        let mut f = std::fs::File::create(&tmp)?;
        f.write_all(bytes)?;
        f.sync_all()?;
        std::fs::rename(&tmp, path)
    })();
    if result.is_err() {
        let _ = std::fs::remove_file(&tmp);
    }
    result.map_err(io)
}
