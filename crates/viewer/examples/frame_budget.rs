//! The viewer's frame budget on the default scene: CPU time per frame of the whole UI (the
//! simulation steps, the panel, the plots and the 3D view's shapes) and of the steps alone,
//! measured by the app itself while kittest drives it headless (no window, no GPU: the
//! renderer's own cost is not included). Twice: with the 3D view built for the wgpu renderer
//! (the instances of [`puppetry_viewer::render::Scene3d`] handed to a paint callback, as in
//! the app) and with the shapes drawn by egui's painter (the fallback without a GPU).
//!
//! `cargo run --release -p puppetry-viewer --example frame_budget -- [FRAMES]` (default 600,
//! 10 s of simulation at 60 frames per second).

use eframe::egui;
use egui_kittest::Harness;
use puppetry_viewer::{App, default_scene};

/// A 60 Hz display's frame, s.
const BUDGET_S: f64 = 1.0 / 60.0;

fn main() -> anyhow::Result<()> {
    let frames: usize = match std::env::args().nth(1) {
        Some(n) => n
            .parse()
            .map_err(|e| anyhow::anyhow!("FRAMES: expected a count, got {n:?}: {e}"))?,
        None => 600,
    };
    for gpu in [true, false] {
        measure(frames, gpu)?;
    }
    Ok(())
}

/// Runs `frames` frames with the 3D view built for the wgpu renderer (`gpu`) or the painter.
fn measure(frames: usize, gpu: bool) -> anyhow::Result<()> {
    let mut app = App::new(default_scene()?);
    app.gpu = gpu;
    app.fixed_frame_dt = Some(BUDGET_S);
    let mut h = Harness::builder()
        .with_size(egui::vec2(1200.0, 800.0))
        .build_ui_state(|ui, app: &mut App| app.show(ui), app);
    let (mut sim, mut frame) = (Vec::with_capacity(frames), Vec::with_capacity(frames));
    for _ in 0..frames {
        h.step();
        let f = h.state().frame_time;
        sim.push(f.last_sim_s);
        frame.push(f.last_frame_s);
    }
    let m = h.state().run.metrics();
    println!(
        "default scene, {} 3D view, {frames} frames of 1/60 s ({:.1} s simulated, fell: {})",
        if gpu { "wgpu" } else { "painter" },
        m.sim_seconds,
        m.fell
    );
    for (name, mut xs) in [("frame (UI + steps)", frame), ("simulation steps", sim)] {
        xs.sort_by(f64::total_cmp);
        let mean = xs.iter().sum::<f64>() / xs.len().max(1) as f64;
        let at = |q: f64| xs.get(((xs.len() as f64 - 1.0) * q) as usize).copied();
        println!(
            "{name:>20}: mean {:.2} ms, median {:.2} ms, p95 {:.2} ms, max {:.2} ms ({:.0} % of the {:.1} ms budget at the mean)",
            1e3 * mean,
            1e3 * at(0.5).unwrap_or(f64::NAN),
            1e3 * at(0.95).unwrap_or(f64::NAN),
            1e3 * at(1.0).unwrap_or(f64::NAN),
            100.0 * mean / BUDGET_S,
            1e3 * BUDGET_S
        );
    }
    Ok(())
}
