//! `puppetry-viewer`: opens the viewer on the built-in default scene, or on a clip.

use std::path::PathBuf;
use std::sync::{Arc, Mutex};

use clap::Parser;
use eframe::egui;

/// Physically simulated characters following motion capture, with live controls.
#[derive(Parser, Debug)]
#[command(version, about)]
struct Args {
    /// A clip to track instead of the default scene: BVH, AMC (with --skeleton, or its
    /// CMU-named ASF beside it) or glTF.
    #[arg(long)]
    clip: Option<PathBuf>,
    /// The scene to open (ignored with --clip).
    #[arg(long, value_enum, default_value = "default")]
    scene: puppetry_viewer::scenes::SceneKind,
    /// ASF skeleton for an AMC clip.
    #[arg(long)]
    skeleton: Option<PathBuf>,
    /// Which joints the physics drives (with --clip; the default scene is full-body).
    #[arg(long, value_enum, default_value = "full")]
    mode: ModeArg,
    /// Render --frames frames (1/60 s of simulation each), save the window as PNG here, exit.
    #[arg(long)]
    screenshot: Option<PathBuf>,
    /// Frames to render before the screenshot.
    #[arg(long, default_value_t = 60)]
    frames: u32,
}

/// `--mode` values.
#[derive(clap::ValueEnum, Clone, Copy, Debug)]
enum ModeArg {
    /// Root and legs follow the mocap; the rest is simulated.
    UpperBody,
    /// Everything is simulated.
    Full,
}

fn main() {
    if let Err(e) = run(Args::parse()) {
        eprintln!("error: {e:#}");
        std::process::exit(2);
    }
}

fn run(args: Args) -> anyhow::Result<()> {
    let mode = match args.mode {
        ModeArg::UpperBody => control::track::Mode::UpperBody,
        ModeArg::Full => control::track::Mode::Full,
    };
    let scene = match &args.clip {
        Some(clip) => puppetry_viewer::clip_scene(clip, args.skeleton.as_deref(), mode)?,
        None => puppetry_viewer::default_scene()?,
    };
    if let Some(png) = &args.screenshot {
        puppetry_viewer::check_screenshot_path(png)?;
    }
    let mut app = puppetry_viewer::App::new(scene);
    app.skin = args.clip.as_deref().and_then(puppetry_viewer::load_skin);
    if args.clip.is_none() {
        app.clip_name = "idle".into();
        if args.scene != puppetry_viewer::scenes::SceneKind::Default {
            app.load_scene(args.scene);
            if let Some(e) = app.recent_events().last() {
                anyhow::bail!("{e}");
            }
        }
    }
    let shot = args.screenshot.map(|path| Screenshot {
        path,
        frames: args.frames.max(1),
        frame: 0,
        result: Arc::new(Mutex::new(None)),
    });
    if shot.is_some() {
        app.fixed_frame_dt = Some(1.0 / 60.0);
    }
    let result = shot.as_ref().map(|s| s.result.clone());
    let options = eframe::NativeOptions {
        renderer: eframe::Renderer::Wgpu,
        viewport: egui::ViewportBuilder::default().with_inner_size([1200.0, 800.0]),
        ..Default::default()
    };
    eframe::run_native(
        puppetry_viewer::TITLE,
        options,
        Box::new(|cc| {
            let mut app = app;
            if let Some(gpu) = &cc.wgpu_render_state {
                app.install_renderer(gpu);
            }
            Ok(Box::new(Shell { app, shot }))
        }),
    )
    .map_err(|e| anyhow::anyhow!("cannot open the viewer window: {e}"))?;
    match result.map(|r| r.lock().map(|mut g| g.take()).ok().flatten()) {
        None => Ok(()),
        Some(Some(Ok(path))) => {
            eprintln!("wrote {}", path.display());
            Ok(())
        }
        Some(Some(Err(e))) => Err(e),
        Some(None) => anyhow::bail!("the window closed before the screenshot was taken"),
    }
}

/// A pending `--screenshot`.
struct Screenshot {
    path: PathBuf,
    frames: u32,
    frame: u32,
    /// Set by the screenshot callback: the file written, or why not.
    result: Arc<Mutex<Option<anyhow::Result<PathBuf>>>>,
}

/// The app plus the screenshot driver.
struct Shell {
    app: puppetry_viewer::App,
    shot: Option<Screenshot>,
}

impl eframe::App for Shell {
    fn ui(&mut self, ui: &mut egui::Ui, _frame: &mut eframe::Frame) {
        self.app.show(ui);
        let Some(shot) = self.shot.as_mut() else {
            return;
        };
        let done = shot.result.lock().map(|r| r.is_some()).unwrap_or(true);
        if done {
            ui.ctx().send_viewport_cmd(egui::ViewportCommand::Close);
            return;
        }
        shot.frame += 1;
        if shot.frame == shot.frames {
            // What the picture shows, for scripts: the view and each character's box, pixels.
            let ppp = ui.ctx().pixels_per_point();
            let px = |r: egui::Rect| {
                let r = r * ppp;
                format!(
                    "[{:.0},{:.0},{:.0},{:.0}]",
                    r.min.x, r.min.y, r.max.x, r.max.y
                )
            };
            let boxes: Vec<String> = self.app.character_boxes().into_iter().map(px).collect();
            println!(
                "{{\"view\":{},\"characters\":[{}]}}",
                px(self.app.view_rect()),
                boxes.join(",")
            );
            let (path, result) = (shot.path.clone(), shot.result.clone());
            ui.ctx().request_screenshot(move |image| {
                let saved = puppetry_viewer::save_png(&path, &image).map(|()| path);
                if let Ok(mut r) = result.lock() {
                    *r = Some(saved);
                }
            });
        }
    }
}
