//! Motion capture in and out: BVH, ASF/AMC and glTF readers and writers, C3D and TRC marker
//! readers ([`markers`]), one [`Skeleton`] and
//! [`Clip`] model for all of them, and spline fitting into continuous motion curves.
//!
//! Conventions (shared with the rest of Puppetry): SI units (file units are converted to metres
//! on load), right-handed world with **Y up**, rotations as unit `DQuat`s, `f64` throughout.
//! Readers take `&str` and return `Result<_, ParseError>` with a 1-based line and column; the
//! `load` functions add the file name.

#![forbid(unsafe_code)]
#![warn(missing_docs)]

mod clip;
mod curve;
mod error;
pub mod gltf;
pub mod markers;
mod skeleton;
mod spline;

mod acclaim;
mod animation;
mod bvh;
pub mod euler;
mod number;
pub mod repair;
mod text;
pub mod units;

pub use clip::Clip;
pub use curve::{CurveError, CurveOptions, MotionCurve, Pose};
pub use error::{LoadError, ParseError, ParseErrorKind};
pub use skeleton::{Channel, Joint, Skeleton, SkeletonError};

pub use acclaim::{
    AcclaimOptions, Amc, AngleUnit, Asf, AsfBone, AsfRoot, AsfUnits, Dof, load_asf, load_asf_amc,
    parse_amc, parse_asf,
};
pub use animation::{Animation, Format, Loaded, SaveError, load_any, write_atomically};
pub use bvh::{
    BvhChannels, BvhOptions, BvhWriteOptions, WriteError, load_bvh, parse_bvh, parse_bvh_bytes,
    parse_bvh_channels, save_bvh, write_bvh,
};
pub use euler::{Axis, EulerOrder, rotation_angle_between};
pub use markers::{MarkerData, load_markers};
pub use number::MAX_MAGNITUDE;
