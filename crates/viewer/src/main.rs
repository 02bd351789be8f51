//! `puppetry-viewer`: opens the viewer on the built-in default scene.

fn main() -> anyhow::Result<()> {
    let options = eframe::NativeOptions {
        renderer: eframe::Renderer::Wgpu,
        ..Default::default()
    };
    eframe::run_native(
        puppetry_viewer::TITLE,
        options,
        Box::new(|_cc| Ok(Box::new(puppetry_viewer::App::default()))),
    )
    .map_err(|e| anyhow::anyhow!("cannot open the viewer window: {e}"))
}
