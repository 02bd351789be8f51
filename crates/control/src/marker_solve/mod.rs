//! Optical markers → skeletal motion with a physical model — after Zordan & Horst (2003),
//! "Mapping optical motion capture data to skeletal motion using a physical model", SCA 2003.
//!
//! Each marker pulls its landmark on a fixed-limb-length skeleton (a [`Character`]) with a spring
//! `f = k (m − x)`; every joint resists motion with a damping torque `τ = −b q̇`. With damping
//! this strong the limbs' inertia is negligible, so the skeleton is overdamped:
//! `B q̇ = Σ Jᵢᵀ fᵢ`. One frame of motion is one backward-Euler step of that flow over the frame
//! time `h`, `B Δq / h = Σ Jᵢᵀ k (mᵢ − xᵢ(q + Δq))`, solved by Gauss–Newton (each iteration
//! linearises `xᵢ` with the point Jacobians of sim-core) and warm-started from the previous frame;
//! [`SolveOptions::steps_per_frame`] such steps run per frame, so the skeleton settles at the
//! equilibrium of the springs. Gravity is off: there is no controller holding the character up,
//! and gravity would only sag limbs whose markers are missing.
//!
//! A gap drops that marker's spring; the damping then holds what no marker sees. Optional foot
//! plants: while a foot marker is at rest near the ground, its landmark is also pulled, more
//! stiffly, to where it was when the plant began (horizontally) and to the marker's height above
//! the ground, so a character of other proportions keeps its feet planted.

use glam::DVec3;
use mocap::{Clip, MarkerData, Skeleton};
use sim_core::{BodyId, JointKind, Model, World, jacobian, kinematics};

use crate::anatomy::Part;
use crate::character::{Character, CharacterError, CharacterParams};
use crate::joint_map::BodyPose;
use crate::marker_set::MarkerSet;

mod calibrate;
pub(crate) mod linalg;

use linalg::{cholesky_solve, rigid_fit};

/// Parameters of the marker solve. Only ratios matter: stiffness against damping per frame time.
#[derive(Clone, Debug, PartialEq)]
pub struct SolveOptions {
    /// Marker spring stiffness, N/m.
    pub marker_stiffness: f64,
    /// Resistive damping of every rotational degree of freedom, N·m·s/rad.
    pub joint_damping: f64,
    /// Resistive damping of the root's translation, N·s/m.
    pub root_damping: f64,
    /// A spring of every joint (not the root) toward its rest rotation, N·m/rad. Off by
    /// default: it pulls large joint rotations toward the rest pose and spreads them over
    /// neighbouring joints.
    pub rest_stiffness: f64,
    /// A spring of the clavicle joints toward their rest rotation, N·m/rad. Common marker sets
    /// put one marker on the shoulder girdle, close to the clavicle's long axis, so its twist is
    /// all but unseen and trades off against the upper arm's; the shoulder girdle moves little,
    /// so a stiff clavicle picks the anatomical split.
    pub clavicle_stiffness: f64,
    /// Backward-Euler steps of the frame time per frame.
    pub steps_per_frame: usize,
    /// Warm-start each frame from the previous frame moved on at its velocity (a constant-
    /// velocity prediction), so the damping resists changes of joint velocity rather than
    /// motion itself: it filters marker noise without making the skeleton lag.
    pub predict: bool,
    /// Low-pass the marker trajectories before solving (zero-lag Gaussian, this −3 dB
    /// frequency in Hz; see [`MarkerData::smoothed`]); `None` solves the raw samples. Errors are
    /// always reported against the raw samples.
    pub marker_cutoff_hz: Option<f64>,
    /// Retargeting: marker positions are scaled by this factor about the world origin on the
    /// ground (`y` about [`SolveOptions::ground_y_m`]) before solving, so an actor's motion fits
    /// a character this many times the actor's size (the ratio of their heights), the way a root
    /// trajectory is scaled; 1 solves the data as it is. Errors are measured against the scaled
    /// markers.
    pub marker_scale: f64,
    /// Largest joint speed, rad/s: within one frame no rotational coordinate moves more than
    /// this times the frame time. A limb that drifted while its markers were hidden then swings
    /// back over a few frames when they reappear, instead of flipping in one. `None`: no limit.
    pub max_joint_speed_rad_s: Option<f64>,
    /// Gauss–Newton iterations per step at most.
    pub iterations_per_step: usize,
    /// A step ends when no coordinate moves more than this in an iteration (rad or m).
    pub tolerance: f64,
    /// Pull planted feet to the ground (see the module docs).
    pub foot_plants: bool,
    /// Height of the ground, m (world Y).
    pub ground_y_m: f64,
    /// A foot marker is at rest below this speed, m/s.
    pub plant_speed_mps: f64,
    /// … and near the ground when less than this above it, m.
    pub plant_height_m: f64,
    /// Stiffness of a plant spring, N/m.
    pub plant_stiffness: f64,
}

impl Default for SolveOptions {
    fn default() -> SolveOptions {
        SolveOptions {
            marker_stiffness: 1000.0,
            joint_damping: 0.005,
            root_damping: 0.05,
            rest_stiffness: 0.0,
            clavicle_stiffness: 2.0,
            steps_per_frame: 3,
            predict: false,
            marker_cutoff_hz: Some(10.0),
            marker_scale: 1.0,
            max_joint_speed_rad_s: Some(40.0),
            iterations_per_step: 6,
            tolerance: 1e-5,
            foot_plants: false,
            ground_y_m: 0.0,
            plant_speed_mps: 0.3,
            plant_height_m: 0.1,
            plant_stiffness: 50_000.0,
        }
    }
}

/// Character parameters for marker solving: the body plan merges spine and neck bones shorter
/// than 13 cm, so the trunk is pelvis, chest and head, the segments common marker sets observe.
pub fn solver_character_params() -> CharacterParams {
    let mut p = CharacterParams::default();
    p.plan.merge_below_m = 0.13;
    p
}

/// A marker bound to a landmark of the character.
#[derive(Clone, Debug, PartialEq)]
pub struct Landmark {
    /// Marker name as in the marker set.
    pub name: String,
    /// Index of the marker in the [`MarkerData`].
    pub marker: usize,
    /// Plan index of the body it rides on.
    pub body: usize,
    /// The landmark in the body's frame, m.
    pub offset: DVec3,
}

/// Why a solve could not start.
#[derive(Debug, thiserror::Error)]
pub enum SolveError {
    /// The skeleton does not make a character.
    #[error(transparent)]
    Character(#[from] CharacterError),
    /// Too few markers of the set are in the data (or on bodies the character has).
    #[error(
        "only {bound} markers of the marker set are in the data and on a body of the character \
         (need at least 6){hint}"
    )]
    TooFewMarkers {
        /// Markers bound.
        bound: usize,
        /// A word on what was missing.
        hint: String,
    },
    /// The data has no frames.
    #[error("the marker data has no frames")]
    NoFrames,
}

/// Figures of a solve.
#[derive(Clone, Debug, PartialEq)]
pub struct SolveReport {
    /// Frames solved.
    pub frames: usize,
    /// Markers bound to landmarks.
    pub markers: usize,
    /// Mean distance from a present marker to its landmark after the solve, m.
    pub mean_marker_error_m: f64,
    /// Largest such distance, m.
    pub max_marker_error_m: f64,
    /// Missing samples of bound markers (their landmarks are where the solve put them).
    pub gaps_filled: usize,
    /// Largest frame-to-frame rotation of any joint (root included), degrees.
    pub max_joint_step_deg: f64,
    /// Where that largest step happened: (frame, plan index of the body; 0 is the root).
    pub max_joint_step_at: (usize, usize),
    /// Foot-marker samples that were planted.
    pub planted_samples: usize,
}

/// The result of a solve: the motion on the character's skeleton, the body poses, the figures.
#[derive(Clone, Debug, PartialEq)]
pub struct Solution {
    /// Motion on the solver's skeleton, one frame per marker frame.
    pub clip: Clip,
    /// The solved body pose of every frame.
    pub poses: Vec<BodyPose>,
    /// Per frame, per landmark: the landmark's world position after the solve, m.
    pub landmarks: Vec<Vec<DVec3>>,
    /// Per frame, per landmark: true when that landmark was planted.
    pub planted: Vec<Vec<bool>>,
    /// Figures.
    pub report: SolveReport,
}

/// A character with markers bound to its landmarks, and the scratch of the solve.
pub struct MarkerSolver {
    /// The character (its skeleton is the output skeleton).
    pub character: Character,
    /// The bound markers.
    pub landmarks: Vec<Landmark>,
    /// Parameters.
    pub options: SolveOptions,
    world: World,
    /// Per body: the velocity columns that move it (its ancestors' degrees of freedom).
    columns: Vec<Vec<usize>>,
    jac: Vec<f64>,
    hess: Vec<f64>,
    grad: Vec<f64>,
}

impl MarkerSolver {
    /// Builds the character for `skeleton` (gravity off) and binds the markers of `set` found in
    /// `data` to the first body of each marker's part.
    pub fn new(
        skeleton: &Skeleton,
        params: &CharacterParams,
        set: &MarkerSet,
        data: &MarkerData,
        options: SolveOptions,
    ) -> Result<MarkerSolver, SolveError> {
        let mut builder = sim_core::ModelBuilder::new();
        builder.gravity(DVec3::ZERO);
        let character = Character::add_to(&mut builder, skeleton, params)?;
        let model = builder.build().map_err(CharacterError::from)?;
        let mut landmarks = Vec::new();
        let mut missing_parts: Vec<String> = Vec::new();
        for def in &set.markers {
            let Some(marker) = data.find(&def.name) else {
                continue;
            };
            match character.body_with_part(def.part) {
                Some(body) => landmarks.push(Landmark {
                    name: def.name.clone(),
                    marker,
                    body,
                    offset: def.offset,
                }),
                None => missing_parts.push(crate::marker_set::part_label(def.part)),
            }
        }
        if landmarks.len() < 6 {
            missing_parts.dedup();
            let hint = if missing_parts.is_empty() {
                "; is it the right marker set for these labels?".to_string()
            } else {
                format!("; the character has no {}", missing_parts.join(", "))
            };
            return Err(SolveError::TooFewMarkers {
                bound: landmarks.len(),
                hint,
            });
        }
        let mut columns = Vec::with_capacity(character.body_count());
        for b in 0..character.body_count() {
            let mut cols = Vec::new();
            let mut id = character.body_id(b);
            while id != BodyId::WORLD {
                let body = model.body(id);
                cols.extend(body.v_offset..body.v_offset + body.joint.nv());
                id = body.parent;
            }
            cols.sort_unstable();
            columns.push(cols);
        }
        let nv = model.nv();
        Ok(MarkerSolver {
            character,
            landmarks,
            options,
            world: World::new(model),
            columns,
            jac: vec![0.0; 3 * nv],
            hess: vec![0.0; nv * nv],
            grad: vec![0.0; nv],
        })
    }

    /// The marker set as bound and (after [`MarkerSolver::calibrate`]) calibrated: each
    /// landmark's part and current offset. Scaled, it carries an actor's calibration over to a
    /// character of other proportions (see [`crate::marker_fit::scaled_set`]).
    pub fn marker_set(&self) -> MarkerSet {
        MarkerSet {
            markers: self
                .landmarks
                .iter()
                .map(|lm| crate::marker_set::MarkerDef {
                    name: lm.name.clone(),
                    part: self.character.plan.bodies[lm.body].part,
                    offset: lm.offset,
                })
                .collect(),
        }
    }

    /// The sim-core model of the character (gravity off).
    pub fn model(&self) -> &Model {
        self.world.model()
    }

    /// The world the solve poses (its `q` is the last solved frame).
    pub fn world(&self) -> &World {
        &self.world
    }

    /// World position of landmark `l` in the current pose, m.
    pub fn landmark_position(&self, l: usize) -> DVec3 {
        let lm = &self.landmarks[l];
        self.world.world_from_body(self.character.body_id(lm.body)) * lm.offset
    }

    /// Places the character at rest, rotated and moved to best fit (Kabsch, least squares) the
    /// markers present in `frame`.
    pub fn initialise(&mut self, frame: &[Option<DVec3>]) {
        self.reset_velocity();
        let n = self.character.body_count();
        let mut pose = BodyPose::identity(n);
        let mut q = self.world.model().neutral_q();
        self.character.write_q(self.world.model(), &pose, &mut q);
        let _ = self.world.set_q(&q);
        let pairs: Vec<(DVec3, DVec3)> = (0..self.landmarks.len())
            .filter_map(|l| frame[self.landmarks[l].marker].map(|m| (self.landmark_position(l), m)))
            .collect();
        let Some((r, t)) = rigid_fit(&pairs) else {
            return;
        };
        pose.root_rotation = r;
        pose.root_position = t;
        self.character.write_q(self.world.model(), &pose, &mut q);
        let _ = self.world.set_q(&q);
    }

    /// Integrates one frame to equilibrium from the current pose: `steps` backward-Euler steps
    /// of `h` seconds with the springs of the present markers and of `plants` (landmark, target).
    pub fn solve_frame(
        &mut self,
        frame: &[Option<DVec3>],
        plants: &[(usize, DVec3)],
        h: f64,
        steps: usize,
    ) {
        self.solve_frame_limited(frame, plants, h, steps, None);
    }

    /// [`MarkerSolver::solve_frame`] with each rotational coordinate's motion over the frame
    /// limited to `±limit` (rad).
    fn solve_frame_limited(
        &mut self,
        frame: &[Option<DVec3>],
        plants: &[(usize, DVec3)],
        h: f64,
        steps: usize,
        limit: Option<f64>,
    ) {
        let model = self.world.model().clone();
        let nv = model.nv();
        let start = self.world.state().q.clone();
        let mut q = start.clone();
        if self.options.predict {
            let v = self.world.state().v.clone();
            kinematics::integrate_positions(&model, &mut q, &v, h);
            let _ = self.world.set_q(&q);
            q.copy_from_slice(&self.world.state().q);
        }
        let mut total = vec![0.0; nv];
        let mut acc = vec![0.0; nv];
        let mut delta = vec![0.0; nv];
        let root = model.body(self.character.first_body);
        let is_linear: Vec<bool> = (0..nv)
            .map(|i| {
                root.joint == JointKind::Free && i >= root.v_offset + 3 && i < root.v_offset + 6
            })
            .collect();
        let damping: Vec<f64> = (0..nv)
            .map(|i| {
                if is_linear[i] {
                    self.options.root_damping / h
                } else {
                    self.options.joint_damping / h
                }
            })
            .collect();
        for _ in 0..steps {
            acc.iter_mut().for_each(|a| *a = 0.0);
            for _ in 0..self.options.iterations_per_step {
                self.hess.iter_mut().for_each(|x| *x = 0.0);
                self.grad.iter_mut().for_each(|x| *x = 0.0);
                let springs = (0..self.landmarks.len())
                    .filter_map(|l| {
                        frame[self.landmarks[l].marker]
                            .map(|m| (l, m, self.options.marker_stiffness))
                    })
                    .chain(
                        plants
                            .iter()
                            .map(|&(l, t)| (l, t, self.options.plant_stiffness)),
                    )
                    .collect::<Vec<_>>();
                for (l, target, k) in springs {
                    let lm = &self.landmarks[l];
                    let id = self.character.body_id(lm.body);
                    let p = self.world.world_from_body(id) * lm.offset;
                    let e = target - p;
                    jacobian::point_jacobian(&model, self.world.workspace(), id, p, &mut self.jac);
                    let cols = &self.columns[lm.body];
                    for &a in cols {
                        let ja = [self.jac[a], self.jac[nv + a], self.jac[2 * nv + a]];
                        self.grad[a] += k * (ja[0] * e.x + ja[1] * e.y + ja[2] * e.z);
                        for &b in cols {
                            let jb = [self.jac[b], self.jac[nv + b], self.jac[2 * nv + b]];
                            self.hess[a * nv + b] +=
                                k * (ja[0] * jb[0] + ja[1] * jb[1] + ja[2] * jb[2]);
                        }
                    }
                }
                if self.options.rest_stiffness > 0.0 || self.options.clavicle_stiffness > 0.0 {
                    self.add_rest_springs(&model, &q, nv);
                }
                for i in 0..nv {
                    self.hess[i * nv + i] += damping[i] + 1e-9;
                    self.grad[i] -= damping[i] * acc[i];
                }
                if !cholesky_solve(&mut self.hess, &self.grad, &mut delta, nv) {
                    return;
                }
                if let Some(limit) = limit {
                    for i in 0..nv {
                        if !is_linear[i] {
                            let moved = total[i] + acc[i];
                            delta[i] = (moved + delta[i]).clamp(-limit, limit) - moved;
                        }
                    }
                }
                kinematics::integrate_positions(&model, &mut q, &delta, 1.0);
                let _ = self.world.set_q(&q);
                q.copy_from_slice(&self.world.state().q);
                let mut largest = 0.0f64;
                for i in 0..nv {
                    acc[i] += delta[i];
                    largest = largest.max(delta[i].abs());
                }
                if largest < self.options.tolerance {
                    break;
                }
            }
            for i in 0..nv {
                total[i] += acc[i];
            }
        }
        // The frame's velocity, for the next prediction: the predicted motion plus what the
        // steps added (v-space displacements add to first order).
        if self.options.predict {
            let mut v = self.world.state().v.clone();
            for i in 0..nv {
                v[i] += total[i] / h;
            }
            let _ = self.world.set_v(&v);
        }
        let _ = start;
    }

    /// Forgets the velocity used by the constant-velocity prediction (after a jump in time).
    pub fn reset_velocity(&mut self) {
        let nv = self.world.model().nv();
        let _ = self.world.set_v(&vec![0.0; nv]);
    }

    /// Adds the rest springs (see [`SolveOptions::rest_stiffness`] and
    /// [`SolveOptions::clavicle_stiffness`]) of the ball and hinge joints to the Gauss–Newton system: the energy
    /// `½ κ |φ|²` of the rotation vector `φ` of each joint, whose gradient in the joint's
    /// body-frame velocity coordinates is `κ φ` (to first order) and whose Hessian is `κ`.
    fn add_rest_springs(&mut self, model: &Model, q: &[f64], nv: usize) {
        for (b, planned) in self.character.plan.bodies.iter().enumerate() {
            let kappa = if matches!(planned.part, Part::Clavicle(_)) {
                self.options.rest_stiffness + self.options.clavicle_stiffness
            } else {
                self.options.rest_stiffness
            };
            if kappa == 0.0 {
                continue;
            }
            let body = model.body(self.character.body_id(b));
            let (iq, iv) = (body.q_offset, body.v_offset);
            match body.joint {
                JointKind::Ball => {
                    let r = kinematics::read_quat(q, iq);
                    let r = if r.w < 0.0 { -r } else { r };
                    let phi = r.to_scaled_axis();
                    for k in 0..3 {
                        self.grad[iv + k] -= kappa * phi[k];
                        self.hess[(iv + k) * nv + iv + k] += kappa;
                    }
                }
                JointKind::Hinge { .. } => {
                    self.grad[iv] -= kappa * q[iq];
                    self.hess[iv * nv + iv] += kappa;
                }
                JointKind::Free | JointKind::Fixed => {}
            }
        }
    }

    /// Solves every frame of `data` (starting from a fit of the first frame) and returns the
    /// motion on the character's skeleton.
    pub fn solve(&mut self, data: &MarkerData) -> Result<Solution, SolveError> {
        let frames = data.num_frames();
        if frames == 0 {
            return Err(SolveError::NoFrames);
        }
        let h = 1.0 / data.frame_rate_hz;
        let scaled = (self.options.marker_scale != 1.0)
            .then(|| scale_markers(data, self.options.marker_scale, self.options.ground_y_m));
        let raw = scaled.as_ref().unwrap_or(data);
        let smoothed = self.options.marker_cutoff_hz.map(|c| raw.smoothed(c));
        let data = smoothed.as_ref().unwrap_or(raw);
        let plant_flags = self.plant_flags(data);
        self.initialise(&data.frames[0]);
        self.solve_frame(&data.frames[0], &[], h, 60);
        self.reset_velocity();

        let skeleton = self.character.skeleton.clone();
        let mut clip = Clip::rest(&skeleton, frames, h);
        let n = skeleton.len();
        let mut poses = Vec::with_capacity(frames);
        let mut landmarks = Vec::with_capacity(frames);
        let mut anchors: Vec<Option<DVec3>> = vec![None; self.landmarks.len()];
        let (mut sum, mut count, mut max) = (0.0, 0usize, 0.0f64);
        let mut gaps = 0;
        let mut planted_samples = 0;
        let mut pose = BodyPose::identity(self.character.body_count());
        for f in 0..frames {
            let frame = &data.frames[f];
            let mut plants = Vec::new();
            for l in 0..self.landmarks.len() {
                if !plant_flags[f][l] {
                    anchors[l] = None;
                    continue;
                }
                let m = frame[self.landmarks[l].marker];
                let anchor = *anchors[l].get_or_insert_with(|| self.landmark_position(l));
                if let Some(m) = m {
                    plants.push((l, DVec3::new(anchor.x, m.y, anchor.z)));
                    planted_samples += 1;
                }
            }
            if f > 0 {
                let limit = self.options.max_joint_speed_rad_s.map(|w| w * h);
                self.solve_frame_limited(frame, &plants, h, self.options.steps_per_frame, limit);
            }
            let mut row = Vec::with_capacity(self.landmarks.len());
            for (l, lm) in self.landmarks.iter().enumerate() {
                let x = self.world.world_from_body(self.character.body_id(lm.body)) * lm.offset;
                row.push(x);
                match raw.frames[f][lm.marker] {
                    Some(m) => {
                        let e = (m - x).length();
                        sum += e;
                        count += 1;
                        max = max.max(e);
                    }
                    None => gaps += 1,
                }
                let _ = l;
            }
            landmarks.push(row);
            self.character
                .read_q(self.world.model(), &self.world.state().q, &mut pose);
            let (r, t) = (
                &mut clip.rotations[f * n..(f + 1) * n],
                &mut clip.translations[f * n..(f + 1) * n],
            );
            self.character.map.to_mocap(&pose, r, t);
            poses.push(pose.clone());
        }
        let (max_step, step_frame, step_body) = max_joint_step(&poses);
        Ok(Solution {
            clip,
            poses,
            landmarks,
            planted: plant_flags,
            report: SolveReport {
                frames,
                markers: self.landmarks.len(),
                mean_marker_error_m: if count > 0 { sum / count as f64 } else { 0.0 },
                max_marker_error_m: max,
                gaps_filled: gaps,
                max_joint_step_deg: max_step,
                max_joint_step_at: (step_frame, step_body),
                planted_samples,
            },
        })
    }

    /// Per frame, per landmark: planted (a foot landmark whose marker is present, slower than
    /// the plant speed by central differences, and within the plant height of the ground).
    fn plant_flags(&self, data: &MarkerData) -> Vec<Vec<bool>> {
        let n = data.num_frames();
        let mut out = vec![vec![false; self.landmarks.len()]; n];
        if !self.options.foot_plants {
            return out;
        }
        let h = 1.0 / data.frame_rate_hz;
        for (l, lm) in self.landmarks.iter().enumerate() {
            if !matches!(self.character.plan.bodies[lm.body].part, Part::Foot(_)) {
                continue;
            }
            for f in 0..n {
                let at = |g: usize| data.frames.get(g).and_then(|r| r[lm.marker]);
                let (Some(m), Some(a), Some(b)) =
                    (at(f), at(f.saturating_sub(1)), at((f + 1).min(n - 1)))
                else {
                    continue;
                };
                let span = ((f + 1).min(n - 1) - f.saturating_sub(1)).max(1) as f64 * h;
                let speed = (b - a).length() / span;
                out[f][l] = speed < self.options.plant_speed_mps
                    && m.y - self.options.ground_y_m < self.options.plant_height_m;
            }
        }
        out
    }
}

/// Marker positions scaled by `s` about the origin on the ground at height `ground_y`.
pub fn scale_markers(data: &MarkerData, s: f64, ground_y: f64) -> MarkerData {
    let mut out = data.clone();
    let origin = DVec3::new(0.0, ground_y, 0.0);
    for p in out.frames.iter_mut().flatten().flatten() {
        *p = origin + (*p - origin) * s;
    }
    out
}

/// Largest frame-to-frame rotation of the root or any joint over `poses`, degrees, with the
/// frame it ends at and the body (plan index; 0 is the root's world rotation).
pub fn max_joint_step(poses: &[BodyPose]) -> (f64, usize, usize) {
    let mut max = (0.0f64, 0, 0);
    for (f, w) in poses.windows(2).enumerate() {
        let root = w[0].root_rotation.angle_between(w[1].root_rotation);
        if root > max.0 {
            max = (root, f + 1, 0);
        }
        for (b, (a, c)) in w[0]
            .rotations
            .iter()
            .zip(&w[1].rotations)
            .enumerate()
            .skip(1)
        {
            let step = a.angle_between(*c);
            if step > max.0 {
                max = (step, f + 1, b);
            }
        }
    }
    (max.0.to_degrees(), max.1, max.2)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::marker_fit::{GROUPS, template_skeleton};

    /// Virtual CMU markers on the template humanoid swinging its left arm and walking forward;
    /// the left hand's markers are hidden for frames 20..35.
    fn take() -> (Skeleton, MarkerData, Vec<DQuatFrame>) {
        let skeleton = template_skeleton([1.0; GROUPS]);
        let (model, ch) =
            Character::standalone(&skeleton, &solver_character_params()).expect("character");
        let mut world = World::new(model);
        let set = MarkerSet::cmu();
        let n = skeleton.len();
        let frames = 60;
        let mut clip = Clip::rest(&skeleton, frames, 1.0 / 60.0);
        let arm = skeleton.find("LeftArm").expect("arm");
        let fore = skeleton.find("LeftForeArm").expect("forearm");
        let mut rows = Vec::new();
        let mut truth = Vec::new();
        for f in 0..frames {
            let t = f as f64 / 60.0;
            clip.translations[f * n] += DVec3::new(0.0, 0.0, 0.5 * t);
            clip.rotations[f * n + arm] =
                glam::DQuat::from_rotation_z(-1.0 + 0.8 * (3.0 * t).sin());
            clip.rotations[f * n + fore] = glam::DQuat::from_rotation_y(0.6 * t);
            ch.set_frame(
                &mut world,
                clip.frame_rotations(f),
                clip.frame_translations(f),
            );
            let mut pose = BodyPose::identity(ch.body_count());
            ch.read_q(world.model(), &world.state().q, &mut pose);
            truth.push(pose.rotations.clone());
            rows.push(
                set.markers
                    .iter()
                    .map(|m| {
                        let hidden = m.part == Part::Hand(crate::anatomy::Side::Left)
                            && (20..35).contains(&f);
                        let b = ch.body_with_part(m.part).expect("part");
                        (!hidden).then(|| world.world_from_body(ch.body_id(b)) * m.offset)
                    })
                    .collect(),
            );
        }
        let data = MarkerData {
            names: set.markers.iter().map(|m| m.name.clone()).collect(),
            frame_rate_hz: 60.0,
            source_unit_m: 1.0,
            frames: rows,
        };
        (skeleton, data, truth)
    }
    type DQuatFrame = Vec<glam::DQuat>;

    #[test]
    fn exact_markers_with_a_gap_solve_back_and_count_the_gap() {
        let (skeleton, data, truth) = take();
        let options = SolveOptions {
            marker_cutoff_hz: None,
            ..SolveOptions::default()
        };
        let mut solver = MarkerSolver::new(
            &skeleton,
            &solver_character_params(),
            &MarkerSet::cmu(),
            &data,
            options,
        )
        .expect("solver");
        let s = solver.solve(&data).expect("solves");
        let r = &s.report;
        assert_eq!(r.frames, 60);
        assert_eq!(r.markers, 41);
        assert_eq!(r.gaps_filled, 3 * 15, "three hand markers for 15 frames");
        assert!(r.mean_marker_error_m < 0.001, "{r:?}");
        // Joint angles back, hand included (it keeps its pose through the gap).
        let mut worst = 0.0f64;
        for (pose, want) in s.poses.iter().zip(&truth) {
            for b in 1..want.len() {
                worst = worst.max(pose.rotations[b].angle_between(want[b]));
            }
        }
        assert!(
            worst.to_degrees() < 5.0,
            "worst joint error {}°",
            worst.to_degrees()
        );
        assert!(r.max_joint_step_deg < 10.0, "{r:?}");
    }

    #[test]
    fn too_few_markers_is_an_error_that_says_why() {
        let (skeleton, mut data, _) = take();
        data.names = (0..data.names.len()).map(|i| format!("X{i}")).collect();
        let e = MarkerSolver::new(
            &skeleton,
            &solver_character_params(),
            &MarkerSet::cmu(),
            &data,
            SolveOptions::default(),
        )
        .err()
        .expect("no marker of the set is in the data");
        assert!(
            e.to_string()
                .starts_with("only 0 markers of the marker set"),
            "{e}"
        );
    }
}
