//! glTF 2.0 animation in and out.
//!
//! - [`read`] / [`load`]: a skin's joints become a [`Skeleton`](crate::Skeleton) and one
//!   animation's translation and rotation channels a [`Clip`](crate::Clip) resampled at a fixed
//!   rate, with the glTF rest rotations folded into the clip (see [`read`]), and the triangles
//!   bound to that skin a [`SkinnedMesh`] for linear blend skinning (see [`SkinnedMesh`]).
//! - [`to_gltf`] / [`to_glb`] / [`save`]: a skeleton and clip become a glTF 2.0 file with a node
//!   per joint, a skin (with inverse bind matrices and a line mesh of the bones, so importers
//!   build an armature) and one animation (LINEAR rotation channels for every joint, translation
//!   channels for the roots and every joint whose translation moves).
//!
//! glTF is metres, Y up and right-handed, as Puppetry, so nothing is converted.

mod buffer;
mod mesh;
mod nodes;
mod read;
mod sampler;
mod write;

pub use mesh::SkinnedMesh;
pub use read::{DEFAULT_FRAME_RATE_HZ, GltfAnimation, ReadOptions, load, load_with, read};
pub use write::{WriteError, save, to_glb, to_gltf};

use crate::{ParseError, ParseErrorKind};

/// An error at line 1, column 1 (glTF problems other than JSON syntax have no better position).
fn invalid(msg: impl Into<String>) -> ParseError {
    ParseError {
        line: 1,
        column: 1,
        kind: ParseErrorKind::Invalid(msg.into()),
    }
}
