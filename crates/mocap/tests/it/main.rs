//! mocap integration tests.
