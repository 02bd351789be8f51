//! `puppetry-viewer`: opens the viewer on the built-in default scene.

fn main() -> anyhow::Result<()> {
    let run = puppetry_viewer::default_scene()?;
    let options = eframe::NativeOptions {
        renderer: eframe::Renderer::Wgpu,
        viewport: eframe::egui::ViewportBuilder::default().with_inner_size([1200.0, 800.0]),
        ..Default::default()
    };
    eframe::run_native(
        puppetry_viewer::TITLE,
        options,
        Box::new(|_cc| Ok(Box::new(puppetry_viewer::App::new(run)))),
    )
    .map_err(|e| anyhow::anyhow!("cannot open the viewer window: {e}"))
}
