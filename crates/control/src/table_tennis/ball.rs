//! The ball: a regulation table-tennis ball (40 mm, 2.7 g) as a prop with its own contact
//! material ([`sim_core::material`]), its serve from the far side, and the prediction of its
//! flight.
//!
//! The model's default contact (50 kN/m, 200 N·s/m) suits 70 kg characters and would blow a
//! 2.7 g ball up at 1 ms; the ball's spring is [`STIFFNESS_N_M`] (`√(k/m)·dt ≈ 0.6`) and its
//! damper is set for [`RESTITUTION`] (the ITTF drop test: from 30.5 cm back to about 23 cm,
//! e ≈ 0.87). The ball's material governs every pair it is in: table, net, paddle, floor and
//! the character's bodies. There is no air drag and no Magnus force.
//!
//! A serve is designed backward from a point where the ball should be met (seeded, within
//! the swings' reach): a straight horizontal path from the launch point over the far end,
//! through a bounce on the near half, to that point, at a seeded horizontal speed; the
//! vertical speeds follow from the heights, gravity and the restitution (not the bounce's
//! friction, which slows the ball: it comes up to some 0.2 m lower). The flight is then
//! predicted by stepping a world of its own (the floor, the table, the ball) with the same
//! step and material, which the real ball follows exactly until it touches the player.

use glam::DVec3;
use sim_core::{BodyDef, BodyId, ContactMaterial, ModelBuilder, ShapeDef, ShapeKind, World};

use crate::reactions::PropDef;
use crate::rng::SplitMix64;
use crate::scenery::{PropSurface, StaticShape};
use crate::table_tennis::table::{NET_HEIGHT_M, TOP_M, Table};

/// Ball radius, m.
pub const RADIUS_M: f64 = 0.02;
/// Ball mass, kg.
pub const MASS_KG: f64 = 0.0027;
/// Speed ratio of a bounce off a static surface (the material's target; the measured value
/// is within a few hundredths).
pub const RESTITUTION: f64 = 0.88;
/// The ball's contact spring, N/m.
pub const STIFFNESS_N_M: f64 = 1000.0;
/// The ball's Coulomb friction coefficient.
pub const FRICTION: f64 = 0.2;
/// The share of the tangential speed between ball and paddle that the contact's friction
/// takes away when it does not slide ([`crate::table_tennis::rebound::Rebound::grip`]),
/// measured: the ball's tangential spring does not stick it in the 3–4 ms of a hit.
pub const GRIP: f64 = 0.65;
/// Implicit damping of the ball's free joint (N·s/m, N·m·s/rad): negligible drag on its
/// speed (0.04 /s) but a strong one on its spin (some 230 /s on its 0.43 g·cm² inertia), so
/// the ball leaves the table and the paddle with little spin: without it the spin picked up
/// from the table threw returns backward off the paddle's face.
pub const DAMPING: f64 = 1e-4;

/// The ball as a prop.
pub fn prop() -> PropDef {
    PropDef {
        mass_kg: MASS_KG,
        radius_m: RADIUS_M,
    }
}

/// The ball's contact material.
pub fn material() -> ContactMaterial {
    // The constants are in range, so this is never the fallback.
    ContactMaterial::bouncy(MASS_KG, STIFFNESS_N_M, RESTITUTION, FRICTION).unwrap_or(
        ContactMaterial {
            stiffness: STIFFNESS_N_M,
            damping: 0.0,
            friction: FRICTION,
            tangential_stiffness: 0.0,
            tangential_damping: 0.0,
        },
    )
}

/// The props' surface of a table-tennis world.
pub fn surface() -> PropSurface {
    PropSurface {
        material: material(),
        damping: DAMPING,
    }
}

/// A serve: where and how fast the ball leaves the far side, and the point it was designed to
/// pass through after its bounce.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Serve {
    /// Launch point, world, m.
    pub from: DVec3,
    /// Launch velocity, world, m/s.
    pub velocity: DVec3,
    /// The design's bounce point on the near half (the ball's centre at contact), m.
    pub bounce: DVec3,
    /// The design's meeting point, m.
    pub meet: DVec3,
}

/// Where serves may be aimed: boxes of meeting points (world, m) and the speeds.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ServeRange {
    /// Corners of the box of meeting points to the player's right (forehand).
    pub forehand: (DVec3, DVec3),
    /// Corners of the box of meeting points to the player's left (backhand).
    pub backhand: (DVec3, DVec3),
    /// Horizontal speed, m/s (lowest, highest).
    pub speed_m_s: (f64, f64),
    /// Bounce point's distance past the near end line, m (nearest, farthest).
    pub bounce_m: (f64, f64),
    /// Launch point's distance behind the far end line, m, and its height range, m.
    pub launch_behind_m: f64,
    /// Launch heights allowed, m.
    pub launch_height_m: (f64, f64),
}

/// Clearance over the net's top asked of a designed serve (ball's bottom), m.
const NET_CLEARANCE_M: f64 = 0.03;
/// Designs tried before giving up on a draw.
const MAX_DRAWS: usize = 200;

fn in_box(rng: &mut SplitMix64, (a, b): (DVec3, DVec3)) -> DVec3 {
    DVec3::new(
        rng.range(a.x, b.x),
        rng.range(a.y, b.y),
        rng.range(a.z, b.z),
    )
}

/// Designs a serve at a seeded meeting point of `range` (forehand when `forehand`) over
/// `table`; `None` when no draw cleared the net with a launch height in range.
pub fn design(
    rng: &mut SplitMix64,
    table: &Table,
    range: &ServeRange,
    forehand: bool,
    gravity: f64,
) -> Option<Serve> {
    let y_contact = TOP_M + RADIUS_M;
    for _ in 0..MAX_DRAWS {
        let meet = in_box(
            rng,
            if forehand {
                range.forehand
            } else {
                range.backhand
            },
        );
        let speed = rng.range(range.speed_m_s.0, range.speed_m_s.1);
        let from_x = rng.range(-0.5, 0.5);
        let bounce_z = table.near_z_m + rng.range(range.bounce_m.0, range.bounce_m.1);
        let from_z = table.far_z() + range.launch_behind_m;
        // The horizontal path is the line from the launch point to the meeting point.
        let along = |z: f64| from_x + (meet.x - from_x) * (from_z - z) / (from_z - meet.z);
        let bounce = DVec3::new(along(bounce_z), y_contact, bounce_z);
        let horizontal = |a: DVec3, b: DVec3| ((a - b) * DVec3::new(1.0, 0.0, 1.0)).length();
        let from_xz = DVec3::new(from_x, 0.0, from_z);
        let t2 = horizontal(meet, bounce) / speed;
        let t1 = horizontal(bounce, from_xz) / speed;
        // After the bounce: from the table to the meeting height in t2.
        let vy_after = (meet.y - y_contact + 0.5 * gravity * t2 * t2) / t2;
        if vy_after <= 0.0 {
            continue;
        }
        let vy_before = -vy_after / RESTITUTION;
        // Back in time from the bounce to the launch.
        let from_y = y_contact - vy_before * t1 - 0.5 * gravity * t1 * t1;
        let vy0 = vy_before + gravity * t1;
        if !(range.launch_height_m.0..=range.launch_height_m.1).contains(&from_y) {
            continue;
        }
        let dir = ((bounce - from_xz) * DVec3::new(1.0, 0.0, 1.0)).normalize();
        // Height over the net, when the path crosses it.
        let t_net = (from_z - table.net_z()) / (from_z - bounce_z) * t1;
        let y_net = from_y + vy0 * t_net - 0.5 * gravity * t_net * t_net;
        if y_net - RADIUS_M < TOP_M + NET_HEIGHT_M + NET_CLEARANCE_M {
            continue;
        }
        let from = DVec3::new(from_x, from_y, from_z);
        return Some(Serve {
            from,
            velocity: DVec3::new(dir.x * speed, vy0, dir.z * speed),
            bounce,
            meet,
        });
    }
    None
}

/// One step of a predicted flight.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Sample {
    /// Time since the launch, s.
    pub t: f64,
    /// Ball centre, world, m.
    pub position: DVec3,
    /// Ball velocity, world, m/s.
    pub velocity: DVec3,
    /// Whether the ball touches the table top in this step.
    pub on_table: bool,
}

/// A world of the floor, the table's shapes and one ball, for predicting its flight.
#[derive(Clone)]
pub struct Predictor {
    world: World,
    ball: BodyId,
    top_shape: usize,
}

/// Why a predictor could not be built (a bug: the shapes are the scenario's own).
#[derive(Debug, thiserror::Error)]
#[error("ball predictor: {0}")]
pub struct PredictorError(#[from] sim_core::ModelError);

impl Predictor {
    /// The predictor of a ball among `statics` (world shapes; `top` is the index of the table
    /// top among them).
    pub fn new(statics: &[StaticShape], top: usize) -> Result<Predictor, PredictorError> {
        let mut b = ModelBuilder::new();
        b.add_shape(ShapeDef::new(BodyId::WORLD, ShapeKind::Plane))?;
        let mut top_shape = 0;
        for (i, s) in statics.iter().enumerate() {
            let mut def = ShapeDef::new(BodyId::WORLD, s.kind).at(s.world_from_shape);
            def.material = s.material;
            let index = b.add_shape(def)?;
            if i == top {
                top_shape = index;
            }
        }
        let ball = b.add_body(BodyDef {
            name: "ball".into(),
            mass: MASS_KG,
            inertia: glam::DMat3::from_diagonal(DVec3::splat(0.4 * MASS_KG * RADIUS_M * RADIUS_M)),
            damping: DAMPING,
            ..BodyDef::default()
        })?;
        b.add_shape(
            ShapeDef::new(ball, ShapeKind::Sphere { radius: RADIUS_M }).with_material(material()),
        )?;
        Ok(Predictor {
            world: World::new(b.build()?),
            ball,
            top_shape,
        })
    }

    /// The flight from `from` at `velocity` (world, m and m/s) stepped at `dt` for `seconds`
    /// into `out` (cleared first), one sample per step.
    pub fn predict(
        &mut self,
        from: DVec3,
        velocity: DVec3,
        dt: f64,
        seconds: f64,
        out: &mut Vec<Sample>,
    ) {
        out.clear();
        let nq = self.world.model().nq();
        let mut q = vec![0.0; nq];
        q[..7].copy_from_slice(&[from.x, from.y, from.z, 1.0, 0.0, 0.0, 0.0]);
        let mut v = vec![0.0; self.world.model().nv()];
        v[3..6].copy_from_slice(&velocity.to_array());
        self.world.state_mut().t = 0.0;
        self.world.state_mut().anchors.clear();
        // Sizes are the model's and the values finite (checked by the caller's launch).
        if self.world.set_q(&q).is_err() || self.world.set_v(&v).is_err() {
            return;
        }
        let steps = (seconds / dt).ceil() as usize;
        for _ in 0..steps {
            self.world.step(dt);
            let position = self.world.world_from_body(self.ball).translation;
            let model = self.world.model();
            let on_table = self.world.contacts().iter().any(|c| {
                let pair = model.pairs()[c.key.pair as usize];
                pair.a as usize == self.top_shape || pair.b as usize == self.top_shape
            });
            out.push(Sample {
                t: self.world.state().t,
                position,
                velocity: self.world.point_velocity(self.ball, position),
                on_table,
            });
        }
    }
}

/// The sample of `flight` where the ball, after its first touch of the table, comes back
/// toward the player through the plane `z = z_m` (linearly interpolated between steps); `None`
/// when it never does.
pub fn crossing(flight: &[Sample], z_m: f64) -> Option<Sample> {
    let first_touch = flight.iter().position(|s| s.on_table)?;
    let after = &flight[first_touch..];
    after.windows(2).find_map(|w| {
        let (a, b) = (w[0], w[1]);
        if a.on_table || b.on_table || !(a.position.z >= z_m && b.position.z < z_m) {
            return None;
        }
        let u = (a.position.z - z_m) / (a.position.z - b.position.z);
        Some(Sample {
            t: a.t + u * (b.t - a.t),
            position: a.position.lerp(b.position, u),
            velocity: a.velocity.lerp(b.velocity, u),
            on_table: false,
        })
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::table_tennis::TableTennisOptions;
    use crate::table_tennis::table::TOP_SHAPE;

    #[test]
    fn designed_serves_clear_the_net_bounce_on_the_near_half_and_pass_their_meeting_point() {
        let options = TableTennisOptions::default();
        let table = Table {
            near_z_m: options.table_near_z_m,
        };
        let mut predictor = Predictor::new(&table.shapes(), TOP_SHAPE).expect("builds");
        let mut rng = SplitMix64::new(7);
        let mut flight = Vec::new();
        for k in 0..10 {
            let serve = design(&mut rng, &table, &options.serves, k % 2 == 0, 9.81)
                .expect("a serve clears the net");
            predictor.predict(serve.from, serve.velocity, 1e-3, 1.5, &mut flight);
            let bounce = flight.iter().find(|s| s.on_table).expect("it bounces");
            assert!(table.on_near_half(bounce.position), "{:?}", bounce.position);
            let meet = crossing(&flight, serve.meet.z).expect("it comes back to the player");
            // The design ignores the friction of the bounce, which slows the ball so it comes
            // later and lower (measured: up to 0.18 m): the prediction is what the swing aims
            // at, the design only where serves go.
            assert!(
                (meet.position - serve.meet).length() < 0.25,
                "designed {} predicted {}",
                serve.meet,
                meet.position
            );
        }
    }
}
