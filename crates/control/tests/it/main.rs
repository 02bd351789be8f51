//! Integration tests of control (one binary; see STYLE.md).

mod alloc;
mod clips;
mod continuous_play;
