//! The viewer's integration tests, one binary: the headless UI driven through kittest, and the
//! binary's screenshot and command line.

mod render;
mod screenshot;
mod ui;
