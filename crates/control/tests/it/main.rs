//! Integration tests of control (one binary; see STYLE.md).

mod actions;
mod alloc;
mod boxing;
mod clips;
mod continuous_play;
mod dance;
mod punch_target;
