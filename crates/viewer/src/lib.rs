//! The Puppetry viewer: an eframe app over the Puppetry libraries. `main.rs` only parses the
//! command line and starts [`App`]; everything here is testable without a window.
//!
//! The simulation runs on a fixed step decoupled from rendering: each frame adds the frame's
//! (scaled) wall time to an accumulator and takes whole steps of `dt` from it, so the physics
//! never sees the frame time. Drawing reads body poses from the library: [`render`] draws the
//! collision shapes (or a glTF clip's skinned mesh), the ghost, the ground and the shadows with
//! wgpu in an egui paint callback, and [`overlays`] adds lines and arrows with egui's painter
//! over them; without a wgpu device the shapes are drawn flat with the painter. [`scenes`] opens
//! the library's scenarios (push, boxing, table tennis, the volley) as scenes.
//!
//! Poking: a click casts a ray from the camera through the cursor against the collision shapes
//! ([`sim_core::World::ray_cast`]) and selects the body hit; dragging it pulls the point grabbed
//! toward the cursor (kept at its depth) with the capped, damped spring of [`control::grab`],
//! given to the run as a one-step push each step, so the reactions see it as any push. Dragging
//! the background orbits the camera, the right button pans it. [`plots`] draws the run's
//! history live.

#![forbid(unsafe_code)]
#![warn(missing_docs)]

mod camera;
mod draw;
pub mod file_dialog;
pub mod overlays;
mod panels;
pub mod plots;
mod poke;
pub mod record;
pub mod render;
pub mod scenes;
mod view;

use control::balance::BalanceParams;
use control::glue::GlueParams;
use control::grab::{Grab, GrabParams};
use control::hand_of_god::HandOfGodParams;
use control::marker_springs::MarkerParams;
use control::reactions::SchedulerParams;
use control::track::{Mode, TrackOptions, TrackRun};
use control::tuning;
use eframe::egui;
use glam::DVec3;
use image::ImageEncoder;
use sim_core::BodyId;

pub use camera::Camera;
pub use plots::History;

/// Window title.
pub const TITLE: &str = "Puppetry";

/// The project's idle clip, built into the binary so the default scene needs no files.
pub const IDLE_BVH: &str = include_str!("../../../assets/idle.bvh");

/// The clips built into the viewer (name, BVH text), listed on the panel: the project's idle
/// and dance phrase, and the boxing guard.
pub const BUILTIN_CLIPS: [(&str, &str); 3] = [
    ("idle", IDLE_BVH),
    ("dance", include_str!("../../../assets/dance.bvh")),
    ("guard", include_str!("../../../assets/clips/guard.bvh")),
];

/// Most simulated time taken per rendered frame, s (a slow frame slows the simulation down
/// instead of making it catch up in a burst).
const MAX_SIM_PER_FRAME_S: f64 = 1.0 / 20.0;

/// The viewer application state.
pub struct App {
    /// The running scene.
    pub run: TrackRun,
    /// The 3D camera.
    pub camera: Camera,
    /// The camera follows the character (its COM over the ground); panning stops it.
    pub follow: bool,
    /// The run as it started, for "Reset".
    initial: Option<Box<TrackRun>>,
    /// Simulation paused.
    pub paused: bool,
    /// Simulated seconds per wall-clock second.
    pub time_scale: f64,
    /// Draw the reference pose as a ghost.
    pub show_ghost: bool,
    /// The overlays drawn over the 3D view.
    pub overlays: overlays::Overlays,
    /// Wall time per frame to use instead of the measured one (screenshots: a fixed number of
    /// frames then shows a fixed amount of simulated time), s.
    pub fixed_frame_dt: Option<f64>,
    /// The hand of God's cap while it is switched off, to restore it, N.
    hog_cap: f64,
    /// The built-in clip the run tracks ([`BUILTIN_CLIPS`]; empty for a clip from a file).
    pub clip_name: String,
    /// The session being recorded, if any ([`record`]).
    pub recording: Option<record::Recording>,
    /// The recording being replayed, if any (the panels' edits then do not reach the run).
    pub replay: Option<record::Replay>,
    /// What was done to the run since the last step, for the recording.
    inputs: Vec<record::Input>,
    /// The ball thrown (an index of [`BALL_MASSES_KG`], the run's prop).
    pub ball: usize,
    /// Speed of a thrown ball, m/s.
    pub ball_speed: f64,
    /// The last few events, as shown.
    events: Vec<String>,
    accumulator: f64,
    step_once: bool,
    /// The body last clicked in the view.
    pub selected: Option<BodyId>,
    /// The body being dragged, and where to.
    pub grab: Option<Grab>,
    /// The drag spring.
    pub grab_params: GrabParams,
    /// The drag force of the last step, N (zero when nothing is dragged).
    grab_force: DVec3,
    /// Depth of the grabbed point along the view axis when the drag began, m.
    grab_depth: f64,
    /// The 3D view's rectangle in the last frame, points.
    view_rect: egui::Rect,
    /// The run's recent history, plotted.
    pub history: History,
    /// Show the plot panel.
    pub show_plots: bool,
    /// CPU time per frame, smoothed.
    pub frame_time: FrameTime,
    /// The skinned mesh of the glTF clip the run tracks, if it has one.
    pub skin: Option<Skin>,
    /// Draw the skinned mesh instead of the collision shapes (when there is one).
    pub show_skin: bool,
    /// Where the "Screenshot" button saves `puppetry-N.png` (the first free N).
    pub screenshot_dir: std::path::PathBuf,
    /// What the screenshot callbacks have to say (saved, or why not), for the events.
    shot_messages: std::sync::Arc<std::sync::Mutex<Vec<String>>>,
    /// The "Open…" dialog ([`file_dialog`]).
    pub file_dialog: file_dialog::FileDialog,
    /// The scene opened ([`scenes`]).
    pub scene: scenes::SceneKind,
    /// The show being played instead of [`App::run`] (boxing), if any.
    pub show: Option<scenes::Show>,
    /// The 3D view is drawn by the wgpu renderer ([`render`]), installed in egui's paint
    /// callback resources by [`App::install_renderer`]; without it (headless UI tests) the
    /// shapes are drawn flat with egui's painter.
    pub gpu: bool,
}

/// CPU time per frame (exponential moving averages over about [`FrameTime::SMOOTHING`]
/// frames), s. Measured with the wall clock on the UI thread: the simulation steps, and the
/// whole frame's UI (steps, controls, plots and the 3D view's shapes), not the GPU's drawing.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct FrameTime {
    /// Simulation steps of a frame, s.
    pub sim_s: f64,
    /// The whole [`App::show`], s.
    pub frame_s: f64,
    /// Steps taken in the last frame.
    pub steps: usize,
    /// Frames measured.
    pub frames: u64,
    /// The last frame's simulation steps, s (not smoothed).
    pub last_sim_s: f64,
    /// The last frame's whole [`App::show`], s (not smoothed).
    pub last_frame_s: f64,
}

impl FrameTime {
    /// Frames the averages run over.
    pub const SMOOTHING: f64 = 30.0;

    fn add(&mut self, sim_s: f64, frame_s: f64, steps: usize) {
        let w = if self.frames == 0 {
            1.0
        } else {
            1.0 / Self::SMOOTHING
        };
        self.sim_s += w * (sim_s - self.sim_s);
        self.frame_s += w * (frame_s - self.frame_s);
        self.steps = steps;
        self.frames += 1;
        self.last_sim_s = sim_s;
        self.last_frame_s = frame_s;
    }
}

/// The default scene: a character tracking the project's idle clip, whole body simulated,
/// standing on its own legs with the virtual-actuator balance.
pub fn default_scene() -> anyhow::Result<TrackRun> {
    builtin_scene("idle", Mode::Full)
}

/// A scene tracking the built-in clip `name` ([`BUILTIN_CLIPS`]) in `mode`.
pub fn builtin_scene(name: &str, mode: Mode) -> anyhow::Result<TrackRun> {
    let (_, text) = BUILTIN_CLIPS
        .iter()
        .find(|(n, _)| *n == name)
        .ok_or_else(|| anyhow::anyhow!("no built-in clip named {name}"))?;
    let anim = mocap::parse_bvh(text, &mocap::BvhOptions::default())
        .map_err(|e| anyhow::anyhow!("built-in clip {name}:{e}"))?;
    Ok(TrackRun::new(
        &anim.skeleton,
        &anim.clip,
        scene_options(mode),
    )?)
}

/// A scene tracking the clip at `path` (BVH, ASF/AMC with `skeleton` or its CMU-named ASF,
/// glTF), in `mode`, with balance in full mode.
pub fn clip_scene(
    path: &std::path::Path,
    skeleton: Option<&std::path::Path>,
    mode: Mode,
) -> anyhow::Result<TrackRun> {
    let anim = mocap::load_any(path, skeleton)?.animation;
    if anim.clip.num_frames() == 0 {
        anyhow::bail!("{}: the clip has no frames to play", path.display());
    }
    TrackRun::new(&anim.skeleton, &anim.clip, scene_options(mode))
        .map_err(|e| anyhow::anyhow!("{}: {e}", path.display()))
}

/// A glTF clip's skinned mesh and the skeleton its joints index, drawn deformed by the
/// simulated pose.
#[derive(Clone, Debug)]
pub struct Skin {
    /// The mesh.
    pub mesh: std::sync::Arc<mocap::gltf::SkinnedMesh>,
    /// The skeleton (the run's, joint for joint).
    pub skeleton: mocap::Skeleton,
}

/// The skinned mesh of the glTF file at `path`, if it is one and has a skinned mesh.
pub fn load_skin(path: &std::path::Path) -> Option<Skin> {
    let ext = path.extension()?.to_str()?.to_ascii_lowercase();
    if ext != "gltf" && ext != "glb" {
        return None;
    }
    let anim = mocap::gltf::load_with(path, &mocap::gltf::ReadOptions::default()).ok()?;
    Some(Skin {
        mesh: std::sync::Arc::new(anim.mesh?),
        skeleton: anim.skeleton,
    })
}

/// The balls a scene holds to throw, kg (radius [`BALL_RADIUS_M`] each; the panel picks one).
pub const BALL_MASSES_KG: [f64; 3] = [0.25, 1.0, 4.0];
/// Radius of the scene's balls, m.
pub const BALL_RADIUS_M: f64 = 0.06;

/// The viewer's options for a scene in `mode`: balance on in full mode, the balance watch on,
/// and the balls to throw ([`BALL_MASSES_KG`]).
fn scene_options(mode: Mode) -> TrackOptions {
    let mut options = TrackOptions {
        mode,
        balance: (mode == Mode::Full).then(BalanceParams::default),
        props: BALL_MASSES_KG
            .iter()
            .map(|&mass_kg| control::reactions::PropDef {
                mass_kg,
                radius_m: BALL_RADIUS_M,
            })
            .collect(),
        ..TrackOptions::default()
    };
    options.reactions.lose_balance = Some(control::reactions::LoseBalanceParams::default());
    options
}

impl App {
    /// The viewer on `run`.
    pub fn new(run: TrackRun) -> App {
        App {
            camera: Camera::default(),
            follow: true,
            initial: Some(Box::new(run.clone())),
            paused: false,
            time_scale: 1.0,
            show_ghost: true,
            overlays: overlays::Overlays::default(),
            fixed_frame_dt: None,
            hog_cap: HandOfGodParams::default().cap_n,
            ball: 1,
            ball_speed: 8.0,
            clip_name: String::new(),
            recording: None,
            replay: None,
            inputs: Vec::new(),
            events: Vec::new(),
            accumulator: 0.0,
            step_once: false,
            selected: None,
            grab: None,
            grab_params: GrabParams::default(),
            grab_force: DVec3::ZERO,
            grab_depth: 0.0,
            view_rect: egui::Rect::NOTHING,
            history: History::new(&run),
            show_plots: true,
            frame_time: FrameTime::default(),
            gpu: false,
            scene: scenes::SceneKind::Default,
            show: None,
            skin: None,
            show_skin: true,
            screenshot_dir: std::path::PathBuf::from("."),
            shot_messages: Default::default(),
            file_dialog: file_dialog::FileDialog::new(
                std::env::current_dir().unwrap_or_else(|_| std::path::PathBuf::from(".")),
            ),
            run,
        }
    }

    /// Puts the wgpu renderer of the 3D view into egui's paint callback resources of `gpu`
    /// (eframe's render state) and draws the view with it from now on.
    pub fn install_renderer(&mut self, gpu: &eframe::egui_wgpu::RenderState) {
        let renderer = render::Renderer3d::new(&gpu.device, gpu.target_format);
        gpu.renderer.write().callback_resources.insert(renderer);
        self.gpu = true;
    }

    /// Advances the simulation by `frame_dt` seconds of wall time (scaled, capped, in whole
    /// steps). Returns the number of steps taken.
    pub fn advance(&mut self, frame_dt: f64) -> usize {
        let dt = self
            .show
            .as_ref()
            .map_or(self.run.options.dt, scenes::Show::dt);
        if self.paused {
            self.accumulator = 0.0;
            if std::mem::take(&mut self.step_once) {
                self.step();
                return 1;
            }
            return 0;
        }
        self.accumulator += (frame_dt * self.time_scale).min(MAX_SIM_PER_FRAME_S);
        let mut steps = 0;
        while self.accumulator >= dt {
            self.step();
            self.accumulator -= dt;
            steps += 1;
        }
        steps
    }

    /// One step of the run, with the drag's pull, keeping its events for the panel and its
    /// history for the plots.
    fn step(&mut self) {
        if let Some(show) = self.show.as_mut() {
            if let Err(e) = show.step() {
                self.events.push(format!("the show stopped: {e}"));
                self.paused = true;
            }
            let events: Vec<String> = show
                .runs()
                .iter()
                .enumerate()
                .flat_map(|(i, r)| {
                    r.events()
                        .iter()
                        .map(move |e| format!("{} {} at {:.2} s", i + 1, e.name(), e.time()))
                })
                .collect();
            self.events.extend(events);
            let skip = self.events.len().saturating_sub(4);
            self.events.drain(..skip);
            return;
        }
        if let Some(replay) = self.replay.as_mut() {
            self.inputs.clear();
            if !replay.step(&mut self.run) {
                self.paused = true;
                return;
            }
        } else {
            self.grab_force = match self.grab {
                Some(grab) => self.pull(&grab),
                None => DVec3::ZERO,
            };
            let inputs = std::mem::take(&mut self.inputs);
            if let Some(r) = self.recording.as_mut() {
                r.before_step(&self.run, inputs);
            }
            self.run.step();
            if let Some(r) = self.recording.as_mut() {
                r.after_step(&self.run);
            }
        }
        self.history.record(&self.run);
        for e in self.run.events() {
            self.events
                .push(format!("{} at {:.2} s", e.name(), e.time()));
        }
        let skip = self.events.len().saturating_sub(4);
        self.events.drain(..skip);
    }

    /// The last few events, newest last.
    pub fn recent_events(&self) -> &[String] {
        &self.events
    }

    /// The 3D view's rectangle in the last frame, points.
    pub fn view_rect(&self) -> egui::Rect {
        self.view_rect
    }

    /// Draws one frame of the UI into `ui` (the window's root) and advances the simulation.
    pub fn show(&mut self, ui: &mut egui::Ui) {
        let dropped: Vec<std::path::PathBuf> = ui.input(|i| {
            i.raw
                .dropped_files
                .iter()
                .map(|f| f.path().to_path_buf())
                .collect()
        });
        if !dropped.is_empty() {
            self.open_dropped(&dropped);
        }
        if let Some(files) = self.file_dialog.ui(ui.ctx()) {
            self.open_dropped(&files);
        }
        if let Ok(mut m) = self.shot_messages.lock() {
            self.events.append(&mut m);
        }
        let start = std::time::Instant::now();
        let frame_dt = self
            .fixed_frame_dt
            .unwrap_or_else(|| ui.input(|i| f64::from(i.stable_dt)));
        let steps = self.advance(frame_dt);
        let sim_s = start.elapsed().as_secs_f64();
        egui::Panel::right("controls").show(ui, |ui| {
            egui::ScrollArea::vertical().show(ui, |ui| self.controls(ui));
        });
        // A show's characters have no plots: the history follows a single run.
        if self.show.is_none() {
            let weight_n = self.run.metrics().body_weight_n;
            egui::Panel::bottom("plots")
                .resizable(true)
                .default_size(220.0)
                .show_collapsible(ui, &mut self.show_plots, |ui| {
                    self.history.show(ui, 170.0, weight_n);
                });
        }
        egui::CentralPanel::default().show(ui, |ui| self.view(ui));
        ui.ctx().request_repaint();
        self.frame_time
            .add(sim_s, start.elapsed().as_secs_f64(), steps);
    }

    fn controls(&mut self, ui: &mut egui::Ui) {
        ui.heading(TITLE);
        let t = self
            .show
            .as_ref()
            .map_or(self.run.time(), scenes::Show::time);
        ui.label(format!("t = {t:.2} s"));
        ui.horizontal(|ui| {
            ui.label("scene");
            for kind in scenes::SceneKind::ALL {
                if ui
                    .selectable_label(self.scene == kind, kind.name())
                    .clicked()
                {
                    self.load_scene(kind);
                }
            }
        });
        let f = &self.frame_time;
        ui.label(format!(
            "frame CPU {:.1} ms (simulation {:.1} ms, {} steps)",
            1e3 * f.frame_s,
            1e3 * f.sim_s,
            f.steps
        ));
        ui.horizontal(|ui| {
            if ui
                .button(if self.paused { "Run" } else { "Pause" })
                .clicked()
            {
                self.paused = !self.paused;
            }
            if ui.button("Step").clicked() {
                self.paused = true;
                self.step_once = true;
            }
            if ui.button("Reset").clicked() {
                self.reset();
            }
            if ui.button("Screenshot").clicked() {
                self.screenshot(ui.ctx());
            }
            ui.checkbox(&mut self.follow, "follow");
        });
        ui.add(log_slider(&mut self.time_scale, tuning::TIME_SCALE).text("time scale"));
        if let Some(show) = &self.show {
            ui.separator();
            for line in show.report() {
                ui.label(line);
            }
            for e in &self.events {
                ui.label(e);
            }
            ui.separator();
            ui.checkbox(&mut self.show_ghost, "reference ghost");
            self.overlays.ui(ui);
            return;
        }
        self.timeline(ui);
        ui.separator();
        ui.label("Tracking (k = k'·I, b = b'·I)");
        let t = &mut self.run.options.tracking;
        ui.add(log_slider(&mut t.stiffness, tuning::STIFFNESS).text("k' (1/s²)"));
        ui.add(log_slider(&mut t.damping, tuning::DAMPING).text("b' (1/s)"));
        ui.checkbox(&mut t.stable_pd, "stable PD");
        ui.checkbox(&mut t.arm_feedforward, "arm feedforward")
            .on_hover_text("add the reference motion's inverse dynamics to the arms' servos");
        let (omega_dt, flagged) = self.run.stability();
        let text = format!("ω·dt = {omega_dt:.3}");
        if flagged {
            ui.colored_label(
                egui::Color32::from_rgb(230, 80, 60),
                format!("{text}: too stiff for explicit PD, stable PD used"),
            );
        } else {
            ui.label(text);
        }
        ui.checkbox(&mut self.run.options.stance_gains, "stance-leg gains");
        self.tracking_extras(ui);
        ui.separator();
        self.assists(ui);
        ui.separator();
        self.pokes(ui);
        ui.separator();
        self.recorder(ui);
        ui.separator();
        ui.checkbox(&mut self.show_ghost, "reference ghost");
        if self.skin.is_some() {
            ui.checkbox(&mut self.show_skin, "skinned mesh (instead of the shapes)");
        }
        self.overlays.ui(ui);
        ui.checkbox(&mut self.show_plots, "plots");
        let m = self.run.metrics();
        ui.label(format!(
            "joint RMS {:.2}°  upper {:.2}°",
            m.joint_rms_deg, m.upper_joint_rms_deg
        ));
        ui.label(format!("fell: {}", m.fell));
    }

    /// Pokes: the SIMBICON push on the chest and a ball at the head; the scheduler switch; the
    /// last events.
    fn pokes(&mut self, ui: &mut egui::Ui) {
        ui.label("Pokes");
        ui.horizontal(|ui| {
            if ui.button("Push 350 N × 0.2 s").clicked() {
                self.push_chest(350.0, 0.2);
            }
            if ui.button("Throw ball").clicked()
                && let Some(head) = self
                    .run
                    .character
                    .body_with_part(control::anatomy::Part::Head)
            {
                let (fwd, _) = control::scenario::facing(&self.run);
                if control::scenario::throw_at(
                    &mut self.run,
                    self.ball,
                    head,
                    fwd,
                    1.5,
                    self.ball_speed,
                ) {
                    self.record_launch(self.ball);
                }
            }
        });
        ui.horizontal(|ui| {
            ui.label("ball");
            for (i, m) in BALL_MASSES_KG.iter().enumerate() {
                ui.radio_value(&mut self.ball, i, format!("{m} kg"));
            }
        });
        ui.add(
            egui::Slider::new(&mut self.ball_speed, tuning::BALL_SPEED_M_S.inclusive())
                .text("ball speed (m/s)"),
        );
        ui.label("B in the view throws the ball from the camera at the cursor");
        let r = &mut self.run.options.reactions;
        toggle(
            ui,
            &mut r.scheduler,
            "gain scheduler",
            SchedulerParams::default,
        );
        if let Some(s) = r.scheduler.as_mut() {
            let r = |x, range: tuning::Range| egui::Slider::new(x, range.inclusive());
            ui.add(r(&mut s.min_gain, tuning::SCHEDULER_MIN_GAIN).text("min gain"));
            ui.add(r(&mut s.falloff, tuning::SCHEDULER_FALLOFF).text("falloff"));
            ui.add(r(&mut s.recovery_s, tuning::SCHEDULER_RECOVERY_S).text("recovery (s)"));
        }
        self.scheduler_extras(ui);
        ui.label("Drag a body to pull it (drag the background to turn the view)");
        let g = &mut self.grab_params;
        ui.add(log_slider(&mut g.stiffness_n_m, tuning::GRAB_STIFFNESS_N_M).text("drag k (N/m)"));
        ui.add(
            egui::Slider::new(&mut g.cap_n, tuning::GRAB_CAP_N.inclusive()).text("drag cap (N)"),
        );
        match self.selected {
            Some(body) => {
                let name = &self.run.world.model().body(body).name;
                ui.label(format!(
                    "selected: {name}, pulled with {:.0} N",
                    self.grab_force.length()
                ));
            }
            None => {
                ui.label("selected: none");
            }
        }
        for e in &self.events {
            ui.label(e);
        }
    }

    /// Per limb: simulated, or played from the mocap ([`TrackRun::set_dynamic`] on the limb's
    /// subtree; a switch blends over the library's window).
    fn limbs(&mut self, ui: &mut egui::Ui) {
        ui.label("Simulated limbs (off: played from the mocap)");
        ui.horizontal_wrapped(|ui| {
            for (name, root) in limb_roots(&self.run.character) {
                let Some(b) = root else { continue };
                let mut on = self.run.dynamic[b];
                if ui.checkbox(&mut on, name).changed() {
                    let ok = self.run.set_dynamic(b, on);
                    debug_assert!(ok || self.run.is_asleep());
                    if ok {
                        self.inputs.push(record::Input::Dynamic { body: b, on });
                    }
                }
            }
        });
    }

    /// Pushes the chest from the front with `force_n` for `duration_s`.
    pub fn push_chest(&mut self, force_n: f64, duration_s: f64) {
        let c = &self.run.character;
        let chest = c.chest();
        let point = self.run.world.model().body(c.body_id(chest)).com;
        let (fwd, _) = control::scenario::facing(&self.run);
        let t = self.run.time();
        let push = control::reactions::Push {
            body: chest,
            point,
            force: -force_n * fwd,
            start_s: t,
            duration_s,
        };
        let ok = self.run.push(push);
        debug_assert!(ok.is_ok());
        if ok.is_ok() {
            self.inputs.push(record::Input::Push(push));
        }
    }

    /// Notes for the recording where prop `prop` was just launched.
    pub(crate) fn record_launch(&mut self, prop: usize) {
        let Some(body) = self.run.prop_body(prop) else {
            return;
        };
        let position = self.run.world.world_from_body(body).translation;
        let velocity = self.run.world.point_velocity(body, position);
        self.inputs.push(record::Input::Launch {
            prop,
            position,
            velocity,
        });
    }

    /// Starts recording from the run as it is now (a recording under way is dropped).
    pub fn start_recording(&mut self) {
        self.replay = None;
        self.inputs.clear();
        self.recording = Some(record::Recording::new(&self.run));
    }

    /// Replays the last recording from its start (the run is replaced by a copy of where the
    /// recording began); false without one.
    pub fn start_replay(&mut self) -> bool {
        let Some(recording) = self.recording.take() else {
            return false;
        };
        let (replay, run) = record::Replay::new(recording);
        self.run = run;
        self.history = History::new(&self.run);
        self.grab = None;
        self.replay = Some(replay);
        self.paused = false;
        true
    }

    /// The built-in clips and the timeline: picking a clip starts a new run of it (same mode);
    /// dragging the time puts the character on the reference at that time
    /// ([`TrackRun::seek`]). A replay's run is not scrubbed.
    fn timeline(&mut self, ui: &mut egui::Ui) {
        ui.horizontal(|ui| {
            ui.label("clip");
            for (name, _) in BUILTIN_CLIPS {
                if ui.selectable_label(self.clip_name == name, name).clicked()
                    && self.clip_name != name
                {
                    self.load_builtin(name);
                }
            }
            if ui.button("Open…").clicked() {
                self.file_dialog.show_window();
            }
        });
        let d = self.run.reference.duration_s();
        if d.is_finite() && self.replay.is_none() {
            let mut t = self.run.time().min(d);
            let r = ui.add(egui::Slider::new(&mut t, 0.0..=d).text("time (s)"));
            if r.changed() && self.run.seek(t) {
                self.grab = None;
                self.history = History::new(&self.run);
            }
        }
    }

    /// Asks for a screenshot of the window, saved as `puppetry-N.png` in
    /// [`App::screenshot_dir`] with the first N not taken (never over a file); the events say
    /// where it went.
    pub fn screenshot(&mut self, ctx: &egui::Context) {
        let dir = self.screenshot_dir.clone();
        let messages = self.shot_messages.clone();
        ctx.request_screenshot(move |image| {
            let path = (1..)
                .map(|n| dir.join(format!("puppetry-{n}.png")))
                .find(|p| !p.exists())
                .unwrap_or_else(|| dir.join("puppetry.png"));
            let line = match save_png(&path, &image) {
                Ok(()) => format!("saved {}", path.display()),
                Err(e) => format!("screenshot not saved: {e}"),
            };
            if let Ok(mut m) = messages.lock() {
                m.push(line);
            }
        });
    }

    /// Starts the scene over: a show or the push scene from its start, a run from its first
    /// state with the tracking gains set on the panel kept.
    pub fn reset(&mut self) {
        if self.show.is_some() || self.scene != scenes::SceneKind::Default {
            self.load_scene(self.scene);
            return;
        }
        if let Some(initial) = self.initial.take() {
            let mut run = *initial;
            run.options.tracking = self.run.options.tracking;
            let (name, skin) = (self.clip_name.clone(), self.skin.take());
            self.replace_run(Ok(run), &name);
            self.skin = skin;
        }
    }

    /// Opens scene `kind` ([`scenes`]) from its start; on an error the current scene stays and
    /// the error is listed with the events.
    pub fn load_scene(&mut self, kind: scenes::SceneKind) {
        use scenes::SceneKind;
        let opened = match kind {
            SceneKind::Default => default_scene().map(|run| (Some(run), None)),
            SceneKind::Push => {
                scenes::push_scene(scene_options(Mode::Full).props).map(|run| (Some(run), None))
            }
            SceneKind::Boxing | SceneKind::TableTennis | SceneKind::Volley => {
                scenes::Show::new(kind).map(|show| (None, show))
            }
        };
        match opened {
            Ok((run, show)) => {
                if let Some(run) = run {
                    self.replace_run(
                        Ok(run),
                        if kind == SceneKind::Default {
                            "idle"
                        } else {
                            ""
                        },
                    );
                }
                self.show = show;
                self.scene = kind;
                // The boxers face each other along Z: look from the side.
                self.camera = match kind {
                    SceneKind::Boxing => Camera {
                        yaw: 1.35,
                        pitch: 0.2,
                        distance: 4.5,
                        ..Camera::default()
                    },
                    // From behind the player's side, high: the player, the table and the
                    // ball's flight.
                    SceneKind::TableTennis => Camera {
                        yaw: -2.0,
                        pitch: 0.45,
                        distance: 4.8,
                        ..Camera::default()
                    },
                    // The table from its side, a player at each end.
                    SceneKind::Volley => Camera {
                        yaw: -1.35,
                        pitch: 0.4,
                        distance: 6.5,
                        ..Camera::default()
                    },
                    _ => Camera::default(),
                };
                self.accumulator = 0.0;
            }
            Err(e) => self.events.push(format!("scene {}: {e}", kind.name())),
        }
    }

    /// Starts a new run of the built-in clip `name` in the current mode (the recording, the
    /// replay and the drag are dropped); on an error the run stays and the error is listed
    /// with the events.
    pub fn load_builtin(&mut self, name: &str) {
        let run = builtin_scene(name, self.run.options.mode);
        self.replace_run(run, name);
    }

    /// Opens files dropped on the window: the clip among them (BVH, AMC, glTF), with the ASF
    /// among them as the skeleton of an AMC (else its CMU-named ASF beside it), tracked in the
    /// current mode. On an error (an ASF alone, a file that does not load) the run stays and
    /// the error is listed with the events.
    pub fn open_dropped(&mut self, paths: &[std::path::PathBuf]) {
        let is_asf = |p: &std::path::PathBuf| {
            p.extension()
                .and_then(|e| e.to_str())
                .is_some_and(|e| e.eq_ignore_ascii_case("asf"))
        };
        let skeleton = paths.iter().find(|p| is_asf(p));
        let clip = paths.iter().find(|p| !is_asf(p));
        let run = match clip {
            Some(clip) => clip_scene(clip, skeleton.map(|p| p.as_path()), self.run.options.mode),
            None => Err(anyhow::anyhow!(
                "{}: an ASF skeleton alone has no motion: drop its AMC with it",
                skeleton.map_or_else(String::new, |p| p.display().to_string())
            )),
        };
        let ok = run.is_ok();
        self.replace_run(run, "");
        if ok {
            self.skin = clip.and_then(|c| load_skin(c));
        }
    }

    /// Makes `run` the viewer's run (the recording, the replay and the drag are dropped),
    /// naming it `clip_name`; an error is listed with the events instead.
    fn replace_run(&mut self, run: anyhow::Result<TrackRun>, clip_name: &str) {
        match run {
            Ok(run) => {
                self.initial = Some(Box::new(run.clone()));
                self.run = run;
                self.show = None;
                self.skin = None;
                self.scene = scenes::SceneKind::Default;
                self.clip_name = clip_name.to_string();
                self.history = History::new(&self.run);
                self.grab = None;
                self.selected = None;
                self.recording = None;
                self.replay = None;
                self.inputs.clear();
            }
            Err(e) => self.events.push(e.to_string()),
        }
    }

    /// The recording panel: record, stop, replay, and where a replay is.
    fn recorder(&mut self, ui: &mut egui::Ui) {
        ui.label("Session");
        ui.horizontal(|ui| {
            let recording = self.recording.is_some() && self.replay.is_none();
            if ui
                .add_enabled(!recording, egui::Button::new("Record"))
                .clicked()
            {
                self.start_recording();
            }
            let can_replay = self.recording.as_ref().is_some_and(|r| !r.is_empty());
            if ui
                .add_enabled(can_replay, egui::Button::new("Replay"))
                .clicked()
            {
                self.start_replay();
            }
        });
        match (&self.recording, &self.replay) {
            (_, Some(r)) => {
                ui.label(format!(
                    "replay: step {} of {}, {}",
                    r.next,
                    r.recording.len(),
                    if r.exact { "exact" } else { "diverged" }
                ));
            }
            (Some(r), None) => {
                ui.label(format!("recording: {} steps", r.len()));
            }
            (None, None) => {}
        }
    }

    /// Balance and assist switches; each applies on the next step.
    fn assists(&mut self, ui: &mut egui::Ui) {
        let full = self.run.options.mode == Mode::Full;
        ui.label(format!(
            "Balance and assists ({} mode)",
            self.run.options.mode.name()
        ));
        let o = &mut self.run.options;
        toggle(
            ui,
            &mut o.balance,
            "virtual balance",
            BalanceParams::default,
        );
        if let Some(b) = o.balance.as_mut() {
            toggle(
                ui,
                &mut b.stabilizer,
                "stabilizer",
                control::stabilizer::StabilizerParams::default,
            );
        }
        toggle(ui, &mut o.hand_of_god, "hand of God", || HandOfGodParams {
            cap_n: self.hog_cap,
            ..HandOfGodParams::default()
        });
        if let Some(h) = o.hand_of_god.as_mut() {
            ui.add(
                egui::Slider::new(&mut h.cap_n, tuning::HAND_OF_GOD_CAP_N.inclusive())
                    .text("cap (N)"),
            );
            self.hog_cap = h.cap_n;
            ui.checkbox(&mut h.upright, "upright torque");
            toggle(ui, &mut h.gate, "hand of God only while needed", || {
                control::hand_of_god::GATE
            });
        }
        toggle(ui, &mut o.glue, "foot glue", GlueParams::default);
        if let Some(g) = o.glue.as_mut() {
            toggle(ui, &mut g.gate, "glue only while needed", || {
                control::glue::GATE
            });
        }
        toggle(
            ui,
            &mut o.clearance,
            "swing-foot clearance",
            control::clearance::ClearanceParams::default,
        );
        if let Some(c) = o.clearance.as_mut() {
            ui.add(
                egui::Slider::new(&mut c.height_m, tuning::CLEARANCE_M.inclusive())
                    .text("clearance (m)"),
            );
        }
        toggle(
            ui,
            &mut o.stepping,
            "capture steps",
            control::stepping::StepParams::default,
        );
        toggle(ui, &mut o.markers, "marker springs", MarkerParams::default);
        ui.checkbox(&mut o.joint_tracking, "joint tracking");
        self.assist_extras(ui);
        self.limbs(ui);
        if !full {
            ui.label("(balance and glue act on stance feet: full mode)");
        }
        let m = self.run.metrics();
        let step = *self.run.last_step();
        ui.label(format!(
            "assist now {:.0} N, mean {:.1} N ({:.1} % of weight)",
            step.assist_n,
            m.assist_mean_n,
            100.0 * m.assist_mean_n / m.body_weight_n.max(1e-9)
        ));
        ui.label(format!(
            "of which hand of God {:.1} N, glue {:.1} N",
            m.hand_of_god_mean_n, m.glue_mean_n
        ));
        ui.label(format!("balance torque {:.0} N·m", step.balance_nm));
        if let (Some(b), Some(_)) = (&self.run.balance, &self.run.options.balance) {
            ui.label(stabilizer_label(&b.stabilizer));
        }
        if self.run.options.clearance.is_some() && full {
            ui.label(clearance_label(self.run.clearance()));
        }
        if let Some(s) = self
            .run
            .stepper()
            .filter(|_| self.run.options.stepping.is_some())
        {
            ui.label(stepping_label(s));
        }
        let shares = [
            self.run
                .hand_of_god
                .as_ref()
                .filter(|_| {
                    self.run
                        .options
                        .hand_of_god
                        .is_some_and(|h| h.gate.is_some())
                })
                .map(|h| h.share),
            self.run
                .glue
                .as_ref()
                .filter(|_| self.run.options.glue.is_some_and(|g| g.gate.is_some()))
                .map(|g| g.share),
        ];
        if let Some(label) = gate_label(shares) {
            ui.label(label);
        }
        if step.support_margin.is_finite() {
            ui.label(format!(
                "support margin {:.1} cm",
                100.0 * step.support_margin
            ));
        }
    }
}

/// The capture steps' state as the balance panel shows it.
pub fn stepping_label(s: &control::stepping::Stepper) -> String {
    let now = match (s.swinging(0), s.swinging(1)) {
        (true, _) => "left foot stepping",
        (_, true) => "right foot stepping",
        _ if s.weight_over().is_some() => "moving the weight around a return step",
        _ if s.active() => "feet held where they stepped",
        _ => "standing on the mocap's feet",
    };
    format!(
        "capture steps: {} taken ({} closing), {} return steps, {now}",
        s.steps(),
        s.closing_steps(),
        s.return_steps()
    )
}

/// The stabilizer's state as the balance panel shows it: the stance feet's pitch relative to
/// the pelvis and the legs' length difference.
pub fn stabilizer_label(s: &control::stabilizer::Stabilizer) -> String {
    format!(
        "stabilizer: ankles {:.1}°, legs {:.1} cm apart",
        s.ankle.length().to_degrees(),
        100.0 * s.length.abs()
    )
}

/// How much of each gated assist (hand of God, glue) acted in the last step, as the balance
/// panel shows it; `None` when neither is on and gated.
pub fn gate_label(shares: [Option<f64>; 2]) -> Option<String> {
    let part = |name: &str, share: Option<f64>| share.map(|s| format!("{name} {:.0} %", 100.0 * s));
    let parts: Vec<String> = [part("hand of God", shares[0]), part("glue", shares[1])]
        .into_iter()
        .flatten()
        .collect();
    (!parts.is_empty()).then(|| format!("needed now: {}", parts.join(", ")))
}

/// The swing-foot clearance's state as the balance panel shows it: each foot's lift.
pub fn clearance_label(c: &control::clearance::Clearance) -> String {
    format!(
        "clearance: left foot {:.1} cm, right {:.1} cm",
        100.0 * c.lift[0],
        100.0 * c.lift[1]
    )
}

/// The limbs the panel switches and the plan body each starts at (the clavicle where the
/// skeleton has one), `None` where the character lacks it.
pub fn limb_roots(character: &control::Character) -> [(&'static str, Option<usize>); 5] {
    use control::anatomy::{Part, Side};
    let first = |parts: &[Part]| parts.iter().find_map(|&p| character.body_with_part(p));
    let arm = |s| first(&[Part::Clavicle(s), Part::UpperArm(s)]);
    [
        ("left arm", arm(Side::Left)),
        ("right arm", arm(Side::Right)),
        ("left leg", first(&[Part::Thigh(Side::Left)])),
        ("right leg", first(&[Part::Thigh(Side::Right)])),
        ("head", first(&[Part::Neck, Part::Head])),
    ]
}

/// Refuses a screenshot path that would go into a missing folder or replace something that is
/// not a PNG file (checked before the window opens).
pub fn check_screenshot_path(path: &std::path::Path) -> anyhow::Result<()> {
    let png = path
        .extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("png"));
    if !png {
        anyhow::bail!("{}: the screenshot must be a .png file", path.display());
    }
    if path.is_dir() {
        anyhow::bail!("{}: is a directory", path.display());
    }
    let parent = path
        .parent()
        .filter(|p| !p.as_os_str().is_empty())
        .unwrap_or(std::path::Path::new("."));
    if !parent.is_dir() {
        anyhow::bail!("{}: no such folder for the screenshot", parent.display());
    }
    Ok(())
}

/// Writes `image` (egui's RGBA pixels) to `path` as PNG, atomically (a temporary file beside
/// it, then a rename).
pub fn save_png(path: &std::path::Path, image: &egui::ColorImage) -> anyhow::Result<()> {
    let [w, h] = image.size;
    let rgba: Vec<u8> = image.pixels.iter().flat_map(|c| c.to_array()).collect();
    let mut bytes = Vec::new();
    image::codecs::png::PngEncoder::new(&mut bytes)
        .write_image(&rgba, w as u32, h as u32, image::ExtendedColorType::Rgba8)
        .map_err(|e| anyhow::anyhow!("{}: cannot encode the screenshot: {e}", path.display()))?;
    mocap::write_atomically(path, &bytes)?;
    Ok(())
}

/// A logarithmic slider over a range of [`tuning`].
fn log_slider(value: &mut f64, range: tuning::Range) -> egui::Slider<'_> {
    let slider = egui::Slider::new(value, range.inclusive()).logarithmic(true);
    match range.smallest_positive {
        Some(lo) => slider.smallest_positive(lo),
        None => slider,
    }
}

/// A checkbox that switches an optional term on (with `make`) or off.
fn toggle<T>(ui: &mut egui::Ui, value: &mut Option<T>, label: &str, make: impl FnOnce() -> T) {
    let mut on = value.is_some();
    if ui.checkbox(&mut on, label).changed() {
        *value = on.then(make);
    }
}

impl eframe::App for App {
    fn ui(&mut self, ui: &mut egui::Ui, _frame: &mut eframe::Frame) {
        self.show(ui);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn default_scene_builds_and_steps_on_a_fixed_step() {
        let mut app = App::new(default_scene().expect("the idle clip loads"));
        let dt = app.run.options.dt;
        // A 16.7 ms frame takes 16 whole steps of 1 ms and keeps the rest for the next frame.
        let steps = app.advance(1.0 / 60.0);
        assert_eq!(steps, 16);
        assert!((app.run.time() - 16.0 * dt).abs() < 1e-12);
        app.paused = true;
        assert_eq!(app.advance(0.5), 0, "paused: time stops");
        app.step_once = true;
        assert_eq!(app.advance(0.5), 1, "single step while paused");
    }

    #[test]
    fn the_default_scene_stands_on_its_own_legs_with_balance() {
        let mut app = App::new(default_scene().expect("the idle clip loads"));
        assert_eq!(app.run.options.mode, Mode::Full);
        assert!(app.run.options.balance.is_some());
        for _ in 0..180 {
            app.advance(1.0 / 60.0);
        }
        let m = app.run.metrics();
        assert!(m.sim_seconds > 2.8 && !m.fell && !m.non_finite, "{m:?}");
    }

    #[test]
    fn the_push_button_pushes_the_chest_in_the_library() {
        let mut app = App::new(default_scene().expect("the idle clip loads"));
        for _ in 0..30 {
            app.advance(1.0 / 60.0);
        }
        let before = app.run.character.bodies().com_velocity(&app.run.world);
        app.push_chest(350.0, 0.2);
        for _ in 0..6 {
            app.advance(1.0 / 60.0);
        }
        let after = app.run.character.bodies().com_velocity(&app.run.world);
        let (fwd, _) = control::scenario::facing(&app.run);
        assert!(
            (after - before).dot(-fwd) > 0.1,
            "pushed backward: {before} -> {after}"
        );
        assert!(
            app.recent_events().iter().any(|e| e.starts_with("impact")),
            "{:?}",
            app.recent_events()
        );
        assert!(!app.run.metrics().non_finite);
    }
}
