//! The 3D view of the app: camera input (orbit, pan, zoom, follow), picking and dragging,
//! drawing a world with the wgpu renderer (or egui's painter without one), the skinned mesh,
//! the ghosts and the overlays, for a single run or a show.

use eframe::egui;
use glam::DVec3;
use sim_core::BodyId;

use control::track::TrackRun;

use crate::draw::{draw_grid, draw_world};
use crate::{App, overlays, render};

impl App {
    /// Where each character is drawn in the last frame's 3D view: the screen box (points) of
    /// its shapes' bounding spheres, clipped to the view (screenshot checks).
    pub fn character_boxes(&self) -> Vec<egui::Rect> {
        let (world, runs) = match &self.show {
            Some(show) => (show.world(), show.runs()),
            None => (&self.run.world, vec![&self.run]),
        };
        let rect = self.view_rect;
        runs.iter()
            .map(|run| {
                let first = run.character.first_body.0 as usize;
                let bodies = first..first + run.character.body_count();
                let mut b = egui::Rect::NOTHING;
                for s in world.model().shapes() {
                    if !bodies.contains(&(s.body.0 as usize)) {
                        continue;
                    }
                    let at = (world.world_from_body(s.body) * s.body_from_shape).translation;
                    if let Some((p, scale)) = self.camera.project(at, rect) {
                        let r = (s.kind.bounding_radius() * scale) as f32;
                        b = b.union(egui::Rect::from_center_size(
                            p,
                            egui::vec2(2.0 * r, 2.0 * r),
                        ));
                    }
                }
                b.intersect(rect)
            })
            .collect()
    }

    /// Draws `world` into `rect`, with the ghosts of `runs` when they are shown: with the wgpu
    /// renderer, or flat with egui's painter when there is none.
    fn paint_worlds(
        &self,
        ui: &egui::Ui,
        painter: &egui::Painter,
        rect: egui::Rect,
        world: &sim_core::World,
        runs: &[&TrackRun],
        selected: Option<BodyId>,
        skin: Option<render::SkinDraw>,
    ) {
        if self.gpu {
            let ppp = ui.ctx().pixels_per_point();
            let size = [
                (rect.width() * ppp).round() as u32,
                (rect.height() * ppp).round() as u32,
            ];
            let mut scene = render::Scene3d::new(&self.camera, rect.width() / rect.height());
            match skin {
                Some(skin) => {
                    // The mesh instead of the character's shapes; props and scenery stay.
                    let c = &runs[0].character;
                    let first = c.first_body.0 as usize;
                    scene.add_world_except(world, selected, first..first + c.body_count());
                    scene.skin = Some(skin);
                }
                None => scene.add_world(world, selected),
            }
            if self.show_ghost {
                for run in runs {
                    let first = run.character.first_body.0 as usize;
                    scene.add_ghost(run.ghost(), first..first + run.character.body_count());
                }
            }
            painter.add(eframe::egui_wgpu::Callback::new_paint_callback(
                rect,
                render::ViewCallback { scene, size },
            ));
        } else {
            painter.rect_filled(rect, 0.0, egui::Color32::from_rgb(32, 34, 38));
            draw_grid(painter, &self.camera, rect);
            if self.show_ghost {
                for run in runs {
                    draw_world(painter, &self.camera, rect, run.ghost(), true, None);
                }
            }
            draw_world(painter, &self.camera, rect, world, false, selected);
        }
    }

    /// The skinned mesh posed by the run's simulated pose, when there is one to draw.
    fn skin_draw(&mut self) -> Option<render::SkinDraw> {
        let skin = self.skin.as_ref().filter(|_| self.show_skin && self.gpu)?;
        let (mut rotations, mut translations) = (Vec::new(), Vec::new());
        self.run.simulated_frame(&mut rotations, &mut translations);
        if rotations.len() != skin.skeleton.len() {
            return None;
        }
        // Forward kinematics of the mocap frame: the root's translation is where the physics
        // put it, in the world.
        let (mut p, mut o) = (
            Vec::with_capacity(rotations.len()),
            Vec::with_capacity(rotations.len()),
        );
        for (j, joint) in skin.skeleton.joints.iter().enumerate() {
            let (pj, oj) = match joint.parent {
                Some(parent) => (
                    p[parent] + o[parent] * translations[j],
                    o[parent] * rotations[j],
                ),
                None => (translations[j], rotations[j]),
            };
            p.push(pj);
            o.push(oj);
        }
        let joint_world: Vec<glam::Mat4> = p
            .iter()
            .zip(&o)
            .map(|(p, o)| glam::DMat4::from_rotation_translation(*o, *p).as_mat4())
            .collect();
        let mut matrices = Vec::new();
        skin.mesh.skin_matrices(&joint_world, &mut matrices);
        Some(render::SkinDraw {
            mesh: skin.mesh.clone(),
            matrices,
            color: render::scene::SKIN_COLOR,
        })
    }

    /// Camera input shared by the views: follow `centre` (the characters' COM) when
    /// following, pan on a right drag (which stops following), orbit on a left drag when
    /// `orbit`, zoom on the wheel.
    fn camera_input(
        &mut self,
        ui: &egui::Ui,
        response: &egui::Response,
        centre: DVec3,
        orbit: bool,
    ) {
        if self.follow {
            self.camera.target = centre * DVec3::new(1.0, 0.0, 1.0) + DVec3::Y * 0.9;
        }
        let d = response.drag_delta();
        if response.dragged_by(egui::PointerButton::Secondary) {
            let height = f64::from(response.rect.height());
            self.camera.pan(f64::from(d.x), f64::from(d.y), height);
            self.follow = false;
        } else if orbit && response.dragged_by(egui::PointerButton::Primary) {
            self.camera
                .orbit(f64::from(d.x) * 0.01, f64::from(d.y) * 0.01);
        }
        let scroll = ui.input(|i| i.smooth_scroll_delta.y);
        if response.hovered() && scroll != 0.0 {
            self.camera.zoom((-f64::from(scroll) * 0.002).exp());
        }
    }

    /// The 3D view of a show: its world and each character's ghost and overlays; drag turns
    /// the camera, the wheel zooms.
    fn view_show(&mut self, ui: &mut egui::Ui) {
        let (response, painter) =
            ui.allocate_painter(ui.available_size(), egui::Sense::click_and_drag());
        let rect = response.rect;
        self.view_rect = rect;
        let Some(show) = self.show.as_ref() else {
            return;
        };
        let runs = show.runs();
        let n = runs.len().max(1) as f64;
        let centre = runs
            .iter()
            .map(|r| r.character.bodies().com(show.world()))
            .sum::<DVec3>()
            / n;
        self.camera_input(ui, &response, centre, true);
        let Some(show) = self.show.as_ref() else {
            return;
        };
        let (world, runs) = (show.world(), show.runs());
        self.paint_worlds(ui, &painter, rect, world, &runs, None, None);
        for run in &runs {
            overlays::draw(&painter, &self.camera, rect, run, world, &self.overlays);
        }
    }

    /// The 3D view: a show's, or the run's with picking, dragging, throwing and the camera.
    pub(crate) fn view(&mut self, ui: &mut egui::Ui) {
        if self.show.is_some() {
            self.view_show(ui);
            return;
        }
        let (response, painter) =
            ui.allocate_painter(ui.available_size(), egui::Sense::click_and_drag());
        let rect = response.rect;
        self.view_rect = rect;
        if response.drag_started_by(egui::PointerButton::Primary) {
            let origin = ui
                .input(|i| i.pointer.press_origin())
                .or(response.interact_pointer_pos());
            if let Some(hit) = origin.and_then(|p| self.pick(p)) {
                self.begin_grab(&hit);
            }
        }
        let pointer = response.interact_pointer_pos();
        if let (Some(_), Some(p)) = (self.grab, pointer)
            && response.dragged_by(egui::PointerButton::Primary)
        {
            self.drag_to(p);
        }
        // Dragging the background (nothing grabbed) turns the camera.
        let centre = self.run.character.bodies().com(&self.run.world);
        self.camera_input(ui, &response, centre, self.grab.is_none());
        if response.drag_stopped() {
            self.end_grab();
        }
        if response.clicked() {
            self.selected = pointer.and_then(|p| self.pick(p)).map(|h| h.body);
        }
        if response.hovered()
            && ui.input(|i| i.key_pressed(egui::Key::B))
            && let Some(p) = response.hover_pos()
        {
            self.throw_from_camera(p);
        }
        let skin = self.skin_draw();
        let runs = [&self.run];
        self.paint_worlds(
            ui,
            &painter,
            rect,
            &self.run.world,
            &runs,
            self.selected,
            skin,
        );
        overlays::draw(
            &painter,
            &self.camera,
            rect,
            &self.run,
            &self.run.world,
            &self.overlays,
        );
        if let Some(grab) = &self.grab {
            self.draw_pull(&painter, rect, grab);
        }
    }
}

#[cfg(test)]
mod tests {
    use crate::{App, clip_scene, load_skin};
    use control::track::Mode;

    #[test]
    fn a_gltf_clip_s_mesh_is_skinned_by_the_simulated_pose() {
        // At t = 0 the character stands on its reference, the clip's first frame lifted by
        // the run's ground offset: the skin matrices must be the clip's own there.
        let Some(corpus) = puppetry_tests::corpus_or_skip("viewer skinning") else {
            return;
        };
        let path = corpus.join("gltf/SimpleSkin.gltf");
        let mut app = App::new(clip_scene(&path, None, Mode::Full).expect("loads"));
        app.skin = load_skin(&path);
        app.gpu = true;
        let skin = app.skin.clone().expect("SimpleSkin has a skinned mesh");
        let draw = app.skin_draw().expect("drawn");
        let anim =
            mocap::gltf::load_with(&path, &mocap::gltf::ReadOptions::default()).expect("loads");
        let mut joint_world = Vec::new();
        anim.clip
            .world_matrices_into(&anim.skeleton, 0, &mut joint_world);
        let lift = glam::Mat4::from_translation(glam::Vec3::Y * app.run.ground_offset() as f32);
        let joint_world: Vec<glam::Mat4> = joint_world.iter().map(|m| lift * *m).collect();
        let mut expected = Vec::new();
        skin.mesh.skin_matrices(&joint_world, &mut expected);
        assert_eq!(draw.matrices.len(), expected.len());
        for (a, b) in draw.matrices.iter().zip(&expected) {
            assert!(a.abs_diff_eq(*b, 1e-4), "{a} vs {b}");
        }
        // Without the GPU, or switched off, nothing is skinned.
        app.show_skin = false;
        assert!(app.skin_draw().is_none());
    }
}
