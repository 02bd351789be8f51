//! Acclaim ASF (skeleton) and AMC (motion), as in the CMU motion capture database.
//!
//! Both readers take bytes: CMU files carry Windows-1252 text in comments, which is skipped
//! without decoding. [`Asf::to_animation`] turns the pair into the common [`Skeleton`] and
//! [`Clip`] with world-aligned rest frames.

mod amc;
mod asf;
mod convert;

use std::path::Path;

use glam::DVec3;

pub use amc::parse_amc;
pub use asf::parse_asf;

use crate::euler::EulerOrder;
use crate::{Animation, LoadError};

/// How to interpret ASF/AMC data.
#[derive(Clone, Debug, PartialEq)]
pub struct AcclaimOptions {
    /// Seconds between AMC frames (AMC files do not store a rate). Default 1/120 s, the CMU rate.
    pub frame_time_s: f64,
    /// Metres per length unit before the ASF `:units length` multiplier: file values divided by
    /// `length` are in this unit. Default one inch (0.0254 m), which makes CMU's `length 0.45`
    /// mean 1/0.45 inch per file unit.
    pub length_base_m: f64,
}

impl Default for AcclaimOptions {
    fn default() -> Self {
        AcclaimOptions {
            frame_time_s: 1.0 / 120.0,
            length_base_m: crate::units::INCH_M,
        }
    }
}

/// An angle unit.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum AngleUnit {
    /// Degrees.
    Degrees,
    /// Radians.
    Radians,
}

impl AngleUnit {
    /// `value` in this unit, in radians.
    pub fn to_radians(self, value: f64) -> f64 {
        match self {
            AngleUnit::Degrees => value.to_radians(),
            AngleUnit::Radians => value,
        }
    }
}

/// The ASF `:units` section.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AsfUnits {
    /// Mass multiplier (not used by the conversion).
    pub mass: f64,
    /// Length multiplier: file lengths divided by it are in [`AcclaimOptions::length_base_m`].
    pub length: f64,
    /// Unit of the angles in the ASF (and of the AMC unless it says `:DEGREES` or `:RADIANS`).
    pub angle: AngleUnit,
}

impl Default for AsfUnits {
    fn default() -> Self {
        AsfUnits {
            mass: 1.0,
            length: 1.0,
            angle: AngleUnit::Degrees,
        }
    }
}

/// One degree of freedom of an Acclaim bone or root.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Dof {
    /// Translation along X (root only here).
    Tx,
    /// Translation along Y.
    Ty,
    /// Translation along Z.
    Tz,
    /// Rotation about the bone's X axis.
    Rx,
    /// Rotation about the bone's Y axis.
    Ry,
    /// Rotation about the bone's Z axis.
    Rz,
}

impl Dof {
    /// Parses `rx`, `TX`, ... (case-insensitive).
    pub fn from_name(name: &[u8]) -> Option<Dof> {
        Some(match name.to_ascii_lowercase().as_slice() {
            b"tx" => Dof::Tx,
            b"ty" => Dof::Ty,
            b"tz" => Dof::Tz,
            b"rx" => Dof::Rx,
            b"ry" => Dof::Ry,
            b"rz" => Dof::Rz,
            _ => return None,
        })
    }

    /// The axis index (0 X, 1 Y, 2 Z).
    pub fn axis_index(self) -> usize {
        match self {
            Dof::Tx | Dof::Rx => 0,
            Dof::Ty | Dof::Ry => 1,
            Dof::Tz | Dof::Rz => 2,
        }
    }

    /// True for the rotations.
    pub fn is_rotation(self) -> bool {
        matches!(self, Dof::Rx | Dof::Ry | Dof::Rz)
    }
}

/// The ASF `:root` section.
#[derive(Clone, Debug, PartialEq)]
pub struct AsfRoot {
    /// Order of the root's values on an AMC line (`TX TY TZ RX RY RZ` in CMU files).
    pub order: Vec<Dof>,
    /// Order in which the root rotations are applied, as written (`XYZ`: X first, in fixed axes,
    /// so `R = Rz · Ry · Rx`).
    pub axis: EulerOrder,
    /// Rest position, file length units.
    pub position: DVec3,
    /// Rest orientation, angles about X, Y, Z in the ASF angle unit, applied in `axis` order.
    pub orientation: DVec3,
}

impl Default for AsfRoot {
    fn default() -> Self {
        AsfRoot {
            order: vec![Dof::Tx, Dof::Ty, Dof::Tz, Dof::Rx, Dof::Ry, Dof::Rz],
            axis: EulerOrder::XYZ,
            position: DVec3::ZERO,
            orientation: DVec3::ZERO,
        }
    }
}

/// One `begin … end` block of the ASF `:bonedata` section.
#[derive(Clone, Debug, PartialEq)]
pub struct AsfBone {
    /// The `id` field, when present.
    pub id: Option<u32>,
    /// Name (unique in the file).
    pub name: String,
    /// Unit direction of the bone from its start to its end, world axes at rest.
    pub direction: DVec3,
    /// Bone length, file length units.
    pub length: f64,
    /// Orientation of the bone's local frame: angles about X, Y, Z in the ASF angle unit.
    pub axis: DVec3,
    /// Order in which the `axis` angles are applied, as written (`XYZ`: X first, fixed axes).
    pub axis_order: EulerOrder,
    /// Degrees of freedom, in the order of the AMC values and of their application (first
    /// listed applied first, about the bone's local axes).
    pub dof: Vec<Dof>,
    /// Limits per dof `(min, max)`, in the file's units; may be infinite.
    pub limits: Vec<(f64, f64)>,
    /// Index of the parent bone in [`Asf::bones`]; `None` when the parent is the root.
    pub parent: Option<usize>,
}

/// A parsed ASF skeleton.
#[derive(Clone, Debug, PartialEq)]
pub struct Asf {
    /// The `:name` field.
    pub name: String,
    /// The `:units` section.
    pub units: AsfUnits,
    /// The `:root` section.
    pub root: AsfRoot,
    /// Bones in file order, with parents from `:hierarchy`.
    pub bones: Vec<AsfBone>,
    /// Children of the root (indices into `bones`) in hierarchy order.
    pub root_children: Vec<usize>,
    /// Children of each bone in hierarchy order.
    pub children: Vec<Vec<usize>>,
}

impl Asf {
    /// Index of the bone named `name`.
    pub fn find(&self, name: &str) -> Option<usize> {
        self.bones.iter().position(|b| b.name == name)
    }
}

/// AMC motion for one ASF: every frame's values, with bones missing from a frame holding their
/// previous values (zero before their first appearance).
#[derive(Clone, Debug, PartialEq)]
pub struct Amc {
    /// Number of the first frame (usually 1).
    pub first_frame: usize,
    /// Number of frames.
    pub num_frames: usize,
    /// Unit of the rotation values (from `:DEGREES` / `:RADIANS`, else the ASF's).
    pub angle: AngleUnit,
    /// Values per frame: [`Amc::width`] numbers, the root's in `order`, then each bone's dofs in
    /// ASF bone order. File units.
    pub values: Vec<f64>,
    /// Values per frame.
    pub width: usize,
}

/// Reads and parses the ASF file at `path`.
pub fn load_asf(path: impl AsRef<Path>) -> Result<Asf, LoadError> {
    let path = path.as_ref();
    let bytes = crate::animation::read(path)?;
    parse_asf(&bytes).map_err(|source| LoadError::Parse {
        path: path.to_path_buf(),
        source,
    })
}

/// Reads an ASF skeleton and an AMC motion and converts them to a skeleton and clip.
pub fn load_asf_amc(
    asf_path: impl AsRef<Path>,
    amc_path: impl AsRef<Path>,
    options: &AcclaimOptions,
) -> Result<Animation, LoadError> {
    let asf = load_asf(asf_path)?;
    let amc_path = amc_path.as_ref();
    let bytes = crate::animation::read(amc_path)?;
    let amc = parse_amc(&bytes, &asf).map_err(|source| LoadError::Parse {
        path: amc_path.to_path_buf(),
        source,
    })?;
    Ok(asf.to_animation(&amc, options))
}
