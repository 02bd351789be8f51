//! mocap integration tests.

mod curve;
mod gltf;
