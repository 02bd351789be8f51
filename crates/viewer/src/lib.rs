//! The Puppetry viewer: an eframe app over the Puppetry libraries. `main.rs` only parses the
//! command line and starts [`App`]; everything here is testable without a window.

#![forbid(unsafe_code)]
#![warn(missing_docs)]

use eframe::egui;

/// Window title.
pub const TITLE: &str = "Puppetry";

/// The viewer application state.
#[derive(Default)]
pub struct App {}

impl App {
    /// Draws one frame of the UI into `ui` (the window's root).
    pub fn show(&mut self, ui: &mut egui::Ui) {
        egui::CentralPanel::default().show(ui, |ui| {
            ui.heading(TITLE);
            ui.label("Default scene");
        });
    }
}

impl eframe::App for App {
    fn ui(&mut self, ui: &mut egui::Ui, _frame: &mut eframe::Frame) {
        self.show(ui);
    }
}
