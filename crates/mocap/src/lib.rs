//! Motion capture in and out: BVH, ASF/AMC and glTF readers and writers, one [`Skeleton`] and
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
mod skeleton;
mod spline;

pub use clip::Clip;
pub use curve::{CurveError, CurveOptions, MotionCurve, Pose};
pub use error::{LoadError, ParseError, ParseErrorKind};
pub use skeleton::{Channel, Joint, Skeleton, SkeletonError};
