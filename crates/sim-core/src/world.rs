//! The world: a model, its state, the per-step inputs, and the step itself (semi-implicit
//! Euler on the joint manifold).

use glam::DVec3;

use crate::aba;
use crate::com;
use crate::contact::{self, Contact};
use crate::crba;
use crate::health::{HealthIssue, HealthLimits};
use crate::kinematics;
use crate::model::{BodyId, Model};
use crate::momentum;
use crate::pd::{self, DofStability, EXPLICIT_PD_OMEGA_DT_LIMIT, PdTargets};
use crate::ray::{self, RayHit};
use crate::spatial::{Force, Motion, SpatialInertia, Transform};
use crate::state::State;
use crate::workspace::Workspace;

/// Errors from setting world inputs.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum WorldError {
    /// A body (joint) index is out of range.
    #[error("body {0} does not exist")]
    UnknownBody(usize),
    /// A slice has the wrong length.
    #[error("{what}: expected {expected} values, got {got}")]
    BadLength {
        /// Which input.
        what: &'static str,
        /// Expected length.
        expected: usize,
        /// Given length.
        got: usize,
    },
    /// A value is not finite.
    #[error("{0}: values must be finite")]
    NotFinite(&'static str),
}

/// A simulated world: one [`Model`] (possibly several free-floating trees), its [`State`],
/// derived data, and the inputs of the next step.
#[derive(Clone, Debug)]
pub struct World {
    model: Model,
    state: State,
    ws: Workspace,
    tau: Vec<f64>,
    applied: Vec<Force>,
    pd: PdTargets,
    kinematic: Vec<bool>,
    kinematic_qacc: Vec<f64>,
    momentum_projection: bool,
}

impl World {
    /// A world at the model's neutral state, with kinematics computed.
    pub fn new(model: Model) -> Self {
        let state = State::new(&model);
        let ws = Workspace::new(&model);
        let (nb, nv) = (model.body_count(), model.nv());
        let mut w = Self {
            tau: vec![0.0; nv],
            applied: vec![Force::ZERO; nb],
            pd: PdTargets::new(&model),
            kinematic: vec![false; nb],
            kinematic_qacc: vec![0.0; nv],
            momentum_projection: false,
            model,
            state,
            ws,
        };
        w.update_kinematics();
        w
    }

    /// The model.
    pub fn model(&self) -> &Model {
        &self.model
    }

    /// The integrated state (q, v, t, contact anchors).
    pub fn state(&self) -> &State {
        &self.state
    }

    /// Mutable state. The derived data is marked stale: the next [`World::step`] recomputes
    /// it, and queries (poses, velocities, energy, …) see the change after
    /// [`World::update_kinematics`]. Keep the vectors' lengths (`nq`, `nv`).
    pub fn state_mut(&mut self) -> &mut State {
        self.ws.kinematics_valid = false;
        &mut self.state
    }

    /// Replaces the state (scrubbing, loading a save) and recomputes the kinematics. The last
    /// step's contacts are forgotten ([`World::forget_contacts`]): they were of another state.
    pub fn set_state(&mut self, state: State) -> Result<(), WorldError> {
        if state.q.len() != self.model.nq() {
            return Err(WorldError::BadLength {
                what: "state.q",
                expected: self.model.nq(),
                got: state.q.len(),
            });
        }
        if state.v.len() != self.model.nv() {
            return Err(WorldError::BadLength {
                what: "state.v",
                expected: self.model.nv(),
                got: state.v.len(),
            });
        }
        self.state = state;
        self.forget_contacts();
        self.update_kinematics();
        Ok(())
    }

    /// Derived data of the last kinematics / step.
    pub fn workspace(&self) -> &Workspace {
        &self.ws
    }

    /// Advances the world by `dt` seconds (`dt > 0`). Allocates nothing.
    ///
    /// Order: contacts and their forces at the current state → joint forces (explicit `tau`,
    /// stable PD, implicit damping) → hybrid ABA → `v += dt·a` → `q ⊕= dt·v` → kinematics of
    /// the new state. One-step inputs (`tau`, applied forces, kinematic joints) are then cleared.
    pub fn step(&mut self, dt: f64) {
        debug_assert!(dt > 0.0 && dt.is_finite(), "step: dt must be positive");
        let (model, ws, state) = (&self.model, &mut self.ws, &mut self.state);
        if !ws.kinematics_valid {
            kinematics::update(model, &state.q, &state.v, ws);
        }
        // Cloning a `Vec` keeps its length, not its capacity: a cloned world or a state built
        // elsewhere gets its contact buffers back to full size here, once.
        let capacity = model.contact.capacity;
        for entries in [&mut state.anchors.entries, &mut ws.next_anchors.entries] {
            if entries.capacity() < capacity {
                entries.reserve(capacity - entries.len());
            }
        }
        if ws.contacts.capacity() < capacity {
            ws.contacts.reserve(capacity - ws.contacts.len());
        }
        ws.external_force.copy_from_slice(&self.applied);
        contact::update_contacts(model, ws, &state.anchors, dt);
        core::mem::swap(&mut state.anchors.entries, &mut ws.next_anchors.entries);

        ws.joint_force.copy_from_slice(&self.tau);
        ws.armature.iter_mut().for_each(|a| *a = 0.0);
        pd::add_servo_forces(
            model,
            &state.q,
            &state.v,
            &self.pd,
            dt,
            &mut ws.joint_force,
            &mut ws.armature,
        );
        aba::forward_dynamics(model, ws, &self.kinematic, &self.kinematic_qacc);

        for (v, a) in state.v.iter_mut().zip(&ws.qacc) {
            *v += dt * a;
        }
        if self.momentum_projection {
            momentum::record_targets(model, ws, &self.kinematic, dt);
        }
        kinematics::integrate_positions(model, &mut state.q, &state.v, dt);
        state.t += dt;

        kinematics::update(model, &state.q, &state.v, ws);
        if self.momentum_projection {
            momentum::project(model, ws, &self.kinematic, &mut state.v);
            kinematics::update_velocities(model, &state.v, ws);
        }
        self.tau.iter_mut().for_each(|x| *x = 0.0);
        self.applied.iter_mut().for_each(|f| *f = Force::ZERO);
        self.kinematic.iter_mut().for_each(|k| *k = false);
    }

    /// Turns the discrete momentum balance of free-floating trees on or off (off by default;
    /// see [`crate::momentum`]). It costs about one composite-inertia pass per step.
    pub fn set_momentum_projection(&mut self, on: bool) {
        self.momentum_projection = on;
    }

    /// Recomputes poses and velocities from the state (after editing `state` directly).
    pub fn update_kinematics(&mut self) {
        kinematics::update(&self.model, &self.state.q, &self.state.v, &mut self.ws);
    }

    /// Sets the configuration `q` (`nq`; quaternions are normalised) and recomputes the
    /// kinematics, without stepping. Velocities are kept; the last step's contacts are
    /// forgotten.
    pub fn set_q(&mut self, q: &[f64]) -> Result<(), WorldError> {
        check_len("q", self.model.nq(), q)?;
        self.forget_contacts();
        self.state.q.copy_from_slice(q);
        normalize_quaternions(&self.model, &mut self.state.q);
        self.update_kinematics();
        Ok(())
    }

    /// Sets the configuration `q` (`nq`; quaternions are normalised) with every velocity zero
    /// and recomputes the kinematics, without stepping: the same as [`World::set_q`] then
    /// [`World::set_v`] with zeros, but only the pose pass runs (the velocity pass of a world
    /// at rest is all zeros). For worlds that only show a pose, such as a reference "ghost".
    pub fn set_q_at_rest(&mut self, q: &[f64]) -> Result<(), WorldError> {
        check_len("q", self.model.nq(), q)?;
        self.state.q.copy_from_slice(q);
        normalize_quaternions(&self.model, &mut self.state.q);
        self.state.v.iter_mut().for_each(|x| *x = 0.0);
        kinematics::update_poses(&self.model, &self.state.q, &mut self.ws);
        self.ws
            .body_velocity
            .iter_mut()
            .for_each(|m| *m = Motion::ZERO);
        self.ws
            .bias_acceleration
            .iter_mut()
            .for_each(|m| *m = Motion::ZERO);
        self.ws.kinematics_valid = true;
        Ok(())
    }

    /// Sets the velocities `v` (`nv`) and recomputes the kinematics.
    pub fn set_v(&mut self, v: &[f64]) -> Result<(), WorldError> {
        check_len("v", self.model.nv(), v)?;
        self.state.v.copy_from_slice(v);
        self.update_kinematics();
        Ok(())
    }

    /// Explicit joint forces for the next step (`nv`, N·m or N), cleared after it.
    pub fn tau_mut(&mut self) -> &mut [f64] {
        &mut self.tau
    }

    /// Applies `force` (N, world frame) at `point_in_world` (m) on `body` for the next step.
    pub fn apply_force(
        &mut self,
        body: BodyId,
        point_in_world: DVec3,
        force: DVec3,
    ) -> Result<(), WorldError> {
        self.check_body(body)?;
        if !(point_in_world.is_finite() && force.is_finite()) {
            return Err(WorldError::NotFinite("apply_force"));
        }
        self.applied[body.index()] += Force::at_point(force, point_in_world);
        Ok(())
    }

    /// Applies a pure torque (N·m, world frame) on `body` for the next step.
    pub fn apply_torque(&mut self, body: BodyId, torque: DVec3) -> Result<(), WorldError> {
        self.check_body(body)?;
        if !torque.is_finite() {
            return Err(WorldError::NotFinite("apply_torque"));
        }
        self.applied[body.index()] += Force::new(torque, DVec3::ZERO);
        Ok(())
    }

    /// PD targets and gains (persist between steps).
    pub fn pd(&self) -> &PdTargets {
        &self.pd
    }

    /// Mutable PD targets and gains (persist between steps).
    pub fn pd_mut(&mut self) -> &mut PdTargets {
        &mut self.pd
    }

    /// Sets the PD servo of one joint: target positions (its `nq`), target velocities (its
    /// `nv`), and the same `kp`, `kd` for each of its degrees of freedom.
    pub fn set_pd(
        &mut self,
        joint: BodyId,
        q_target: &[f64],
        v_target: &[f64],
        kp: f64,
        kd: f64,
    ) -> Result<(), WorldError> {
        self.check_body(joint)?;
        let b = self.model.body(joint);
        check_len("q_target", b.nq(), q_target)?;
        check_len("v_target", b.nv(), v_target)?;
        if !(kp.is_finite() && kd.is_finite()) {
            return Err(WorldError::NotFinite("set_pd gains"));
        }
        let (oq, ov, nv) = (b.q_offset, b.v_offset, b.nv());
        self.pd.q_target_mut()[oq..oq + b.nq()].copy_from_slice(q_target);
        self.pd.v_target_mut()[ov..ov + nv].copy_from_slice(v_target);
        self.pd.kp_mut()[ov..ov + nv]
            .iter_mut()
            .for_each(|x| *x = kp);
        self.pd.kd_mut()[ov..ov + nv]
            .iter_mut()
            .for_each(|x| *x = kd);
        Ok(())
    }

    /// Makes `joint` kinematic for the next step: its acceleration is `qacc` (its `nv`) instead
    /// of following from forces (hybrid dynamics). The force it took is readable afterwards in
    /// `workspace().kinematic_force`.
    pub fn set_kinematic(&mut self, joint: BodyId, qacc: &[f64]) -> Result<(), WorldError> {
        self.check_body(joint)?;
        let b = self.model.body(joint);
        check_len("qacc", b.nv(), qacc)?;
        if qacc.iter().any(|x| !x.is_finite()) {
            return Err(WorldError::NotFinite("set_kinematic"));
        }
        self.kinematic_qacc[b.v_offset..b.v_offset + b.nv()].copy_from_slice(qacc);
        self.kinematic[joint.index()] = true;
        Ok(())
    }

    /// Contacts of the last step, with the forces they applied.
    pub fn contacts(&self) -> &[Contact] {
        &self.ws.contacts
    }

    /// Forgets the last step's contacts (until the next step finds them again): for a state
    /// set by hand, whose old contacts no longer hold ([`World::set_state`] and
    /// [`World::set_q`] do it; a state written through [`World::state_mut`] should too).
    pub fn forget_contacts(&mut self) {
        self.ws.contacts.clear();
    }

    /// The first shape hit by the ray from `origin` along `dir` (world frame, m; `dir` need not
    /// be unit), over every shape of the model, the ground included, at the current poses.
    /// `None` when it hits nothing or `dir` is zero or not finite.
    pub fn ray_cast(&self, origin: DVec3, dir: DVec3) -> Option<RayHit> {
        let dir = dir.try_normalize()?;
        if !origin.is_finite() {
            return None;
        }
        let mut best: Option<RayHit> = None;
        for (i, s) in self.model.shapes().iter().enumerate() {
            let world_from_shape = self.world_from_body(s.body) * s.body_from_shape;
            // Cheap reject: the ray's closest approach to the shape's bounding sphere.
            let r = s.kind.bounding_radius();
            let m = world_from_shape.translation - origin;
            let along = m.dot(dir);
            if r.is_finite() && (m - along * dir).length_squared() > r * r {
                continue;
            }
            let Some(distance) = ray::ray_shape_at(&s.kind, &world_from_shape, origin, dir) else {
                continue;
            };
            if best.is_none_or(|b| distance < b.distance) {
                best = Some(RayHit {
                    body: s.body,
                    shape: i,
                    point: origin + distance * dir,
                    distance,
                });
            }
        }
        best
    }

    /// Pose of body `i`.
    pub fn world_from_body(&self, i: BodyId) -> Transform {
        self.ws.world_from_body[i.index()]
    }

    /// Spatial velocity of body `i` in body coordinates (angular rad/s, linear m/s of the body
    /// origin).
    pub fn body_velocity(&self, i: BodyId) -> Motion {
        self.ws.body_velocity[i.index()]
    }

    /// World-frame velocity (m/s) of the point `point_in_world` moving with body `i`.
    pub fn point_velocity(&self, i: BodyId, point_in_world: DVec3) -> DVec3 {
        let k = i.index();
        self.ws.world_from_body_x[k]
            .apply_motion(self.ws.body_velocity[k])
            .point_velocity(point_in_world)
    }

    /// Joint accelerations of the last step, `nv`.
    pub fn qacc(&self) -> &[f64] {
        &self.ws.qacc
    }

    /// Centre of mass, world frame, m.
    pub fn com(&self) -> DVec3 {
        // Computed once per pose (see `Workspace::com`).
        *self
            .ws
            .com
            .get_or_init(|| com::center_of_mass(&self.model, &self.ws))
    }

    /// Velocity of the centre of mass, world frame, m/s.
    pub fn com_velocity(&self) -> DVec3 {
        com::center_of_mass_velocity(&self.model, &self.ws)
    }

    /// Kinetic plus gravitational potential energy, J (potential zero at the world origin).
    pub fn energy(&self) -> f64 {
        com::kinetic_energy(&self.model, &self.ws) + com::potential_energy(&self.model, &self.ws)
    }

    /// The health check: the first way the state (and the kinematics computed from it) breaks
    /// `limits`, or `Ok` (see [`crate::health`]). Allocation-free, O(bodies + dofs).
    pub fn health(&self, limits: &HealthLimits) -> Result<(), HealthIssue> {
        self.health_of(1..self.model.body_count(), limits)
    }

    /// [`World::health`] of the bodies with indices in `bodies` only (one character among
    /// props, say): their coordinates, speeds and their kinetic energy over their mass.
    pub fn health_of(
        &self,
        bodies: std::ops::Range<usize>,
        limits: &HealthLimits,
    ) -> Result<(), HealthIssue> {
        let bodies = bodies.start.max(1)..bodies.end.min(self.model.body_count());
        let (max_v2, max_w2) = (
            limits.max_speed_m_s * limits.max_speed_m_s,
            limits.max_angular_speed_rad_s * limits.max_angular_speed_rad_s,
        );
        let (mut energy, mut mass) = (0.0, 0.0);
        if bodies.is_empty() {
            return Ok(());
        }
        // The bodies' coordinates are contiguous (the builder lays them out in body order): one
        // pass over each slice, and the per-body search only to name a culprit.
        let (first, last) = (
            &self.model.bodies()[bodies.start],
            &self.model.bodies()[bodies.end - 1],
        );
        let (q, v) = (&self.state.q, &self.state.v);
        let finite = q[first.q_offset..last.q_offset + last.nq()]
            .iter()
            .chain(&v[first.v_offset..last.v_offset + last.nv()])
            .all(|x| x.is_finite());
        if !finite {
            for i in bodies.clone() {
                let b = &self.model.bodies()[i];
                let (nq, nv) = (b.nq(), b.nv());
                for (velocity, values, at) in [(false, q, b.q_offset), (true, v, b.v_offset)] {
                    let n = if velocity { nv } else { nq };
                    if let Some(k) = values[at..at + n].iter().position(|x| !x.is_finite()) {
                        return Err(HealthIssue::NonFinite {
                            velocity,
                            index: at + k,
                        });
                    }
                }
            }
        }
        for i in bodies {
            let b = &self.model.bodies()[i];
            let v = self.ws.body_velocity[i];
            let w2 = v.angular.length_squared();
            if w2 > max_w2 {
                let rad_s = w2.sqrt();
                return Err(HealthIssue::Spin {
                    body: BodyId(i as u32),
                    rad_s,
                });
            }
            let c2 = (v.linear + v.angular.cross(b.com)).length_squared();
            if c2 > max_v2 {
                let m_s = c2.sqrt();
                return Err(HealthIssue::Speed {
                    body: BodyId(i as u32),
                    m_s,
                });
            }
            energy += 0.5 * v.dot(self.model.inertias()[i].mul_motion(v));
            mass += b.mass;
        }
        if mass > 0.0 {
            let j_per_kg = energy / mass;
            if j_per_kg.is_nan() || j_per_kg > limits.max_kinetic_energy_j_per_kg {
                return Err(HealthIssue::Energy { j_per_kg });
            }
        }
        Ok(())
    }

    /// Total spatial momentum, world frame about the world origin.
    pub fn momentum(&self) -> Force {
        com::momentum(&self.model, &self.ws)
    }

    /// FNV-1a hash of the state (see [`State::hash`]).
    pub fn state_hash(&self) -> u64 {
        self.state.hash()
    }

    /// Diagonal of the joint-space inertia matrix at the current pose (`nv` entries written into
    /// `out`): each degree of freedom's subtree inertia about its axis. Allocation-free, O(n).
    pub fn joint_inertia_diagonal(&mut self, out: &mut [f64]) {
        crba::mass_matrix_diagonal(&self.model, &mut self.ws, out);
    }

    /// Joint forces `tau` (`nv`) that give the joint accelerations `qacc` (`nv`) at the
    /// current state, under gravity, without contact or external forces (RNEA). Panics-free:
    /// slices shorter than `nv` leave `tau` untouched.
    pub fn inverse_dynamics(&mut self, qacc: &[f64], tau: &mut [f64]) {
        let nv = self.model.nv();
        if qacc.len() < nv || tau.len() < nv {
            return;
        }
        self.update_kinematics();
        crate::rnea::inverse_dynamics(&self.model, &mut self.ws, qacc, tau);
    }

    /// Composite inertia of each body with its subtree at the current pose, body coordinates
    /// (`nb` entries, the world's unused), kg·m² / kg·m / kg. Computed once per pose and shared
    /// with [`World::joint_inertia_diagonal`]; allocation-free.
    pub fn composite_inertias(&mut self) -> &[SpatialInertia] {
        crba::composite_inertias(&self.model, &mut self.ws);
        &self.ws.composite_inertia
    }

    /// Joint-space inertia matrix at the current pose, row-major `nv × nv` (allocates).
    pub fn mass_matrix(&mut self) -> Vec<f64> {
        let nv = self.model.nv();
        let mut m = vec![0.0; nv * nv];
        self.mass_matrix_into(&mut m);
        m
    }

    /// [`World::mass_matrix`] into `out` (row-major, at least `nv × nv`); allocation-free.
    pub fn mass_matrix_into(&mut self, out: &mut [f64]) {
        let nv = self.model.nv();
        crba::mass_matrix(&self.model, &mut self.ws, &mut out[..nv * nv]);
    }

    /// ω·dt of every servoed degree of freedom at the current pose for step `dt`, with
    /// `ω = sqrt(kp / M_kk)` (the joint-space inertia diagonal) and the current PD gains.
    /// Allocates; meant for tools, not the step loop.
    pub fn stability_report(&mut self, dt: f64) -> Vec<DofStability> {
        let kp = self.pd.kp().to_vec();
        self.stability_report_for(&kp, dt)
    }

    /// As [`World::stability_report`], for the stiffnesses `kp` (`nv`, N·m/rad or N/m) instead
    /// of the current gains. Degrees of freedom with `kp == 0` are left out.
    pub fn stability_report_for(&mut self, kp: &[f64], dt: f64) -> Vec<DofStability> {
        let nv = self.model.nv();
        let m = self.mass_matrix();
        let mut out = Vec::new();
        for (i, b) in self.model.bodies().iter().enumerate().skip(1) {
            for dof in b.v_offset..(b.v_offset + b.nv()).min(kp.len()) {
                if kp[dof] == 0.0 {
                    continue;
                }
                let inertia = m[dof * nv + dof];
                let omega = (kp[dof] / inertia).sqrt();
                let omega_dt = omega * dt;
                out.push(DofStability {
                    joint: BodyId(i as u32),
                    dof,
                    inertia,
                    omega,
                    omega_dt,
                    flagged: omega_dt > EXPLICIT_PD_OMEGA_DT_LIMIT,
                });
            }
        }
        out
    }

    fn check_body(&self, b: BodyId) -> Result<(), WorldError> {
        if b.index() >= self.model.body_count() {
            return Err(WorldError::UnknownBody(b.index()));
        }
        Ok(())
    }
}

fn check_len(what: &'static str, expected: usize, x: &[f64]) -> Result<(), WorldError> {
    if x.len() != expected {
        return Err(WorldError::BadLength {
            what,
            expected,
            got: x.len(),
        });
    }
    if x.iter().any(|v| !v.is_finite()) {
        return Err(WorldError::NotFinite(what));
    }
    Ok(())
}

/// Normalises every joint quaternion in `q`.
pub fn normalize_quaternions(model: &Model, q: &mut [f64]) {
    use crate::model::JointKind;
    for b in &model.bodies()[1..] {
        let at = match b.joint {
            JointKind::Free => b.q_offset + 3,
            JointKind::Ball => b.q_offset,
            _ => continue,
        };
        let r = kinematics::read_quat(q, at);
        kinematics::write_quat(q, at, r);
    }
}

#[cfg(test)]
mod tests {
    use crate::scenes;

    #[test]
    fn set_q_at_rest_is_set_q_with_zero_velocities() {
        let scene = scenes::ragdoll(1.0).expect("ragdoll builds");
        let mut moving = scene.world();
        let mut q = moving.state().q.clone();
        for (i, x) in q.iter_mut().enumerate().skip(7) {
            *x += 0.3 * ((i as f64) * 1.7).sin();
        }
        let v: Vec<f64> = (0..moving.model().nv()).map(|k| 0.1 * k as f64).collect();
        moving.set_v(&v).expect("v fits");
        let mut rest = moving.clone();
        rest.set_q_at_rest(&q).expect("q fits");
        moving.set_q(&q).expect("q fits");
        moving.set_v(&vec![0.0; v.len()]).expect("v fits");
        assert_eq!(rest.state().q, moving.state().q);
        assert_eq!(rest.state().v, moving.state().v);
        let (a, b) = (rest.workspace(), moving.workspace());
        assert_eq!(a.world_from_body, b.world_from_body);
        assert_eq!(a.body_velocity, b.body_velocity);
        assert_eq!(a.bias_acceleration, b.bias_acceleration);
        assert_eq!(rest.com(), moving.com());
        assert!(rest.set_q_at_rest(&q[1..]).is_err());
    }

    #[test]
    fn a_ray_cast_returns_the_nearest_shape_at_the_current_pose() {
        use crate::BodyId;
        use glam::DVec3;
        let scene = scenes::ball_on_ground(1.0, 0.1, 0.5).expect("ball builds");
        let mut world = scene.world();
        let down = DVec3::new(0.0, -2.0, 0.0); // not unit: the distance is still in metres
        let hit = world
            .ray_cast(DVec3::new(0.0, 2.0, 0.0), down)
            .expect("hits the ball");
        assert_eq!(hit.body, BodyId(1));
        assert!((hit.distance - 1.4).abs() < 1e-9, "{hit:?}");
        assert!((hit.point - DVec3::new(0.0, 0.6, 0.0)).length() < 1e-9);
        // Beside the ball the ground is hit; going up nothing is.
        let ground = world
            .ray_cast(DVec3::new(0.5, 2.0, 0.0), down)
            .expect("hits the ground");
        assert_eq!((ground.body, ground.shape), (BodyId::WORLD, 0));
        assert!(
            world
                .ray_cast(DVec3::new(0.0, 2.0, 0.0), DVec3::Y)
                .is_none()
        );
        assert!(world.ray_cast(DVec3::ZERO, DVec3::ZERO).is_none());
        // The ball moved: the ray follows the pose.
        let mut q = world.state().q.clone();
        q[0] = 0.5;
        world.set_q(&q).expect("q fits");
        let moved = world
            .ray_cast(DVec3::new(0.5, 2.0, 0.0), down)
            .expect("hits the ball");
        assert_eq!(moved.body, BodyId(1));
    }

    #[test]
    fn the_cached_com_follows_every_pose_update() {
        let scene = scenes::ragdoll(1.0).expect("ragdoll builds");
        let mut world = scene.world();
        let direct = |w: &super::World| crate::com::center_of_mass(w.model(), w.workspace());
        let before = world.com();
        assert_eq!(before, direct(&world));
        let mut q = world.state().q.clone();
        q[1] += 0.5;
        world.set_q(&q).expect("q fits");
        assert_eq!(world.com(), direct(&world));
        assert!((world.com() - before).y > 0.4);
        world.step(1e-3);
        assert_eq!(world.com(), direct(&world));
        let moved = world.state().clone();
        world
            .set_state(scene.world().state().clone())
            .expect("same model");
        assert_eq!(world.com(), before);
        world.set_state(moved).expect("same model");
        assert_eq!(world.com(), direct(&world));
        world.set_q_at_rest(&q).expect("q fits");
        assert_eq!(world.com(), direct(&world));
    }
}
