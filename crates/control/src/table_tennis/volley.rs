//! Two players sharing a volley (the stretch of issue 7): the table between two characters in
//! one world ([`crate::duel::Duel`], the ball and the scenery shared), each with a paddle in
//! its right hand. A machine serve from behind player 1's end starts each rally toward player
//! 0, as in the one-player scenario; from then on, each time the ball leaves a paddle, its
//! flight is predicted and the other player's swing is built for it (as [`super::swing`] does,
//! in that player's own frame) and aimed at the middle third of the far half. A volley leaves
//! less time than a swing and its recovery take, so: a player's swing may cut into its last
//! one's way back to ready (two swing states command each other); its α is held fast enough
//! that its wind-up fits the time the ball gives ([`Swings::build`](crate::table_tennis::swing::Swings::build)'s `wind_up_s`); and the
//! player moves across (footwork, up to [`MAX_SHIFT_M`], [`crate::table_tennis::footwork`]) so the ball comes where the side's
//! examples meet it: the root slides in the clip, the legs follow kinematically, the feet
//! glide rather than step.
//!
//! A rally ends when the ball touches the floor, bounces twice on one half, is hit onto the
//! hitter's own half, or passes a player; the next serve comes
//! [`VolleyOptions::pause_s`] later. Counting: a **hit** is a contact of the ball with a
//! player's paddle shape (the first of each touch); a **return** is a hit whose ball next
//! touches the table on the opponent's half; a rally's length is its returns.

use glam::{DQuat, DVec3};
use sim_core::BodyId;

use crate::duel::{Corner, Duel, place_clip};
use crate::rng::SplitMix64;
use crate::state_machine::{MachineBuilder, Play, StateId, Trigger};
use crate::table_tennis::ball::{self, Predictor, Sample, ServeRange};
use crate::table_tennis::footwork::{MAX_SHIFT_M, SHIFT_DEAD_M, step_across};
use crate::table_tennis::rebound::Rebound;
use crate::table_tennis::swing::{Calibration, Swings};
use crate::table_tennis::table::{self, NET_SHAPE, TOP_SHAPE, Table, Third};
use crate::table_tennis::{TableTennisError, TableTennisOptions, paddle};

/// Settings of a volley session.
#[derive(Clone, Debug, PartialEq)]
pub struct VolleyOptions {
    /// Simulated time, s.
    pub seconds: f64,
    /// Seed of the serves.
    pub seed: u64,
    /// Simulation step, s.
    pub dt: f64,
    /// Time from a rally's end to the next serve, s.
    pub pause_s: f64,
    /// Where the serves go (as in [`TableTennisOptions::serves`], toward player 0).
    pub serves: ServeRange,
    /// Distance from each player to its end line, m.
    pub table_near_z_m: f64,
}

impl Default for VolleyOptions {
    /// 60 s at 1 ms, seed 1, 1.2 s between rallies, the one-player scenario's serves and table
    /// (the serves leave from just inside the far end line, clear of player 1).
    fn default() -> VolleyOptions {
        let single = TableTennisOptions::default();
        VolleyOptions {
            seconds: 60.0,
            seed: 1,
            dt: single.dt,
            pause_s: 1.2,
            serves: ServeRange {
                launch_behind_m: -0.05,
                ..single.serves
            },
            table_near_z_m: single.table_near_z_m,
        }
    }
}

/// What a volley session did.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct VolleyReport {
    /// Simulated time, s.
    pub seconds: f64,
    /// Rallies started (serves).
    pub rallies: u32,
    /// Hits per player.
    pub hits: [u32; 2],
    /// Returns per player.
    pub returns: [u32; 2],
    /// The longest rally, in returns.
    pub longest_rally: u32,
    /// Mean returns per rally (`None` without rallies).
    pub mean_rally: Option<f64>,
    /// Health resets, both players.
    pub health_resets: u32,
    /// Whether any state became NaN.
    pub non_finite: bool,
}

/// Per player: where it stands and its swing machinery.
#[derive(Clone, Debug)]
struct Player {
    /// Heading (rad about +Y) and position of its frame: its clips are placed so.
    yaw: f64,
    at: DVec3,
    swings: [StateId; 2],
    calibration: [Calibration; 2],
    /// A planned swing: its curve and start time, s.
    pending: Option<(mocap::MotionCurve, f64)>,
    paddle_shape: usize,
    on_paddle: bool,
    /// The planned swing's face normal and face-centre velocity at its hit, in the player's
    /// frame (for the calibration), and the side it was for.
    planned: Option<(DVec3, DVec3, usize)>,
}

impl Player {
    /// A world point or direction in this player's frame (its clips' authored frame).
    fn local(&self, p: DVec3) -> DVec3 {
        DQuat::from_rotation_y(-self.yaw) * (p - self.at)
    }

    fn local_dir(&self, v: DVec3) -> DVec3 {
        DQuat::from_rotation_y(-self.yaw) * v
    }
}

/// Where the ball is in a rally.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Rally {
    /// Who must hit next.
    receiver: usize,
    /// Who hit last (`None`: the serve).
    hitter: Option<usize>,
    /// Whether the ball has bounced on the receiver's half since the last hit (or serve).
    bounced: bool,
    /// Returns so far.
    returns: u32,
    /// Last hit or serve, s.
    since_s: f64,
}

/// A volley in progress.
#[derive(Clone)]
pub struct Volley {
    duel: Duel,
    options: VolleyOptions,
    table: Table,
    swings: Swings,
    predictor: Predictor,
    rng: SplitMix64,
    players: [Player; 2],
    flight: Vec<Sample>,
    rally: Option<Rally>,
    next_serve_s: f64,
    ball_body: BodyId,
    ball_shape: usize,
    top_shape: usize,
    net_shape: usize,
    report: VolleyReport,
    lengths: Vec<u32>,
    /// Whether the ball touched the table top in the last step.
    on_table: bool,
    /// When the ball last left a paddle, until the other player has planned for it, s.
    left_paddle_s: Option<f64>,
}

/// How long after the ball leaves a paddle its flight is predicted, s (its spin decays at some
/// 230 /s, [`ball::DAMPING`]).
const SPIN_SETTLE_S: f64 = 0.02;
/// A swing is planned to start at least this long after the plan, s.
const SWING_MARGIN_S: f64 = 0.01;
/// A rally with no hit for this long is over, s.
const RALLY_TIMEOUT_S: f64 = 2.5;
/// Returns are aimed this far into the far half (0 at the net, 1 at the end line).
const AIM_DEPTH: f64 = 0.55;
/// Each hit moves its side's calibration this share of the way to what it showed.
const LEARN_WEIGHT: f64 = 0.3;
/// Commands of the two swing states.
const SWING: [&str; 2] = ["swing_a", "swing_b"];

impl Volley {
    /// Sets the two players up at the two ends of the table.
    pub fn new(options: &VolleyOptions) -> Result<Volley, TableTennisError> {
        if !(options.seconds.is_finite() && options.seconds >= 0.0) {
            return Err(TableTennisError::Options(format!(
                "the session's length must be a non-negative number of seconds, got {}",
                options.seconds
            )));
        }
        if !(options.dt.is_finite() && options.dt > 0.0 && options.dt <= 2e-3) {
            return Err(TableTennisError::Options(format!(
                "the step must be positive and at most 2 ms, got {}",
                options.dt
            )));
        }
        let table = Table {
            near_z_m: options.table_near_z_m,
        };
        let track = super::player_options(&table, options.dt);
        let statics = track.scenery.statics.clone();
        let swings = Swings::new(&track.smoothing, None)?;
        let far = table.far_z() + options.table_near_z_m;
        let places = [
            (0.0, DVec3::ZERO),
            (std::f64::consts::PI, DVec3::new(0.0, 0.0, far)),
        ];
        let corner = |i: usize| {
            let (yaw, at) = places[i];
            Corner {
                skeleton: swings.skeleton.clone(),
                clip: place_clip(&swings.ready, &swings.skeleton, yaw, at),
                options: track.clone(),
            }
        };
        let mut duel = Duel::new(&corner(0), &corner(1)).map_err(|e| match e {
            crate::duel::DuelError::Track(t) => TableTennisError::Track(t),
            other => TableTennisError::Options(other.to_string()),
        })?;
        let mut players = Vec::with_capacity(2);
        for (i, (yaw, at)) in places.into_iter().enumerate() {
            let run = duel.run(i);
            let ready_clip = place_clip(&swings.ready, &swings.skeleton, yaw, at);
            let mut b = MachineBuilder::new();
            let ready = b.state("ready", run.fit_clip(&ready_clip)?, Play::Loop);
            let a = b.state(SWING[0], run.fit_clip(&ready_clip)?, Play::Once);
            let c = b.state(SWING[1], run.fit_clip(&ready_clip)?, Play::Once);
            for (s, name) in [(a, SWING[0]), (c, SWING[1])] {
                b.transition(ready, s, Trigger::Command(name.into()), 0.1);
                // A short blend back to ready: the next swing cannot start inside it.
                b.transition(s, ready, Trigger::EndOfClip, 0.05);
            }
            // A new swing may cut into the last one's way back.
            b.transition(a, c, Trigger::Command(SWING[1].into()), 0.15);
            b.transition(c, a, Trigger::Command(SWING[0].into()), 0.15);
            let paddle_shape = run.held_shape(0).unwrap_or(usize::MAX);
            duel.play(i, b.build(ready)?)?;
            players.push(Player {
                yaw,
                at,
                swings: [a, c],
                calibration: [Calibration::default(); 2],
                pending: None,
                paddle_shape,
                on_paddle: false,
                planned: None,
            });
        }
        let [p0, p1]: [Player; 2] = players
            .try_into()
            .map_err(|_| TableTennisError::Options("two players".into()))?;
        let model = duel.world().model();
        let ball_body = duel.run(0).prop_body(0).unwrap_or(BodyId::WORLD);
        let ball_shape = model
            .shapes()
            .iter()
            .position(|s| s.body == ball_body)
            .unwrap_or(usize::MAX);
        let predictor = Predictor::new(&statics, TOP_SHAPE)?;
        Ok(Volley {
            duel,
            options: options.clone(),
            table,
            swings,
            predictor,
            rng: SplitMix64::new(options.seed),
            players: [p0, p1],
            flight: Vec::new(),
            rally: None,
            next_serve_s: 1.0,
            ball_body,
            ball_shape,
            top_shape: 1 + TOP_SHAPE,
            net_shape: 1 + NET_SHAPE,
            report: VolleyReport::default(),
            lengths: Vec::new(),
            on_table: false,
            left_paddle_s: None,
        })
    }

    /// The two players and their world (every shape, the ball).
    pub fn duel(&self) -> &Duel {
        &self.duel
    }

    /// The ball's sim-core body.
    pub fn ball(&self) -> BodyId {
        self.ball_body
    }

    /// Simulated time, s.
    pub fn time(&self) -> f64 {
        self.duel.time()
    }

    /// Whether the session has run its length.
    pub fn finished(&self) -> bool {
        self.time() >= self.options.seconds - 0.5 * self.options.dt
    }

    /// One step: a serve when due, swings when due, the world stepped, the ball watched.
    pub fn step(&mut self) {
        let t = self.time();
        if self.rally.is_none() && t >= self.next_serve_s {
            self.serve(t);
        }
        for i in 0..2 {
            self.maybe_swing(i, t);
        }
        self.duel.step();
        self.watch_ball();
    }

    /// A machine serve toward player 0.
    fn serve(&mut self, t: f64) {
        let forehand = self.rng.unit() < 0.5;
        let g = -self.duel.world().model().gravity.y;
        let Some(serve) = ball::design(
            &mut self.rng,
            &self.table,
            &self.options.serves,
            forehand,
            g,
        ) else {
            self.next_serve_s = t + self.options.pause_s;
            return;
        };
        if self.duel.launch(0, serve.from, serve.velocity).is_err() {
            return;
        }
        self.report.rallies += 1;
        self.rally = Some(Rally {
            receiver: 0,
            hitter: None,
            bounced: false,
            returns: 0,
            since_s: t,
        });
        self.plan(0, serve.from, serve.velocity, t);
    }

    /// Plans player `i`'s swing for a ball at `from` with `velocity` (world) at time `t`.
    fn plan(&mut self, i: usize, from: DVec3, velocity: DVec3, t: f64) {
        let dt = self.options.dt;
        self.predictor
            .predict(from, velocity, dt, 1.5, &mut self.flight);
        let p = &self.players[i];
        // The flight in the player's frame.
        let local: Vec<Sample> = self
            .flight
            .iter()
            .map(|s| Sample {
                position: p.local(s.position),
                velocity: p.local_dir(s.velocity),
                ..*s
            })
            .collect();
        let [fh, fh_high] = self.swings.meets(true);
        let [bh, bh_high] = self.swings.meets(false);
        let Some(first) = ball::crossing(&local, 0.5 * (fh.z + bh.z)) else {
            return;
        };
        let run = self.duel.run(i);
        // Where the player stands now across its frame (earlier swings may have moved it).
        let root = run.reference.joint_pose().translations.first().copied();
        let stand = root.map_or(0.0, |r| p.local(r).x);
        let forehand = first.position.x - stand < 0.5 * (fh.x + bh.x);
        let plane = if forehand { fh.z } else { bh.z };
        let Some(meet) = ball::crossing(&local, plane) else {
            return;
        };
        // Footwork: the player moves across so the ball comes where the side's examples meet
        // it (up to `MAX_SHIFT_M`; within `SHIFT_DEAD_M` it stays).
        let nominal = if forehand {
            0.5 * (fh.x + fh_high.x)
        } else {
            0.5 * (bh.x + bh_high.x)
        };
        let want = meet.position.x - stand - nominal;
        let shift = if want.abs() > SHIFT_DEAD_M {
            want.clamp(-MAX_SHIFT_M, MAX_SHIFT_M)
        } else {
            0.0
        };
        // The swing's own frame: the player where it stands, shifted by the footwork.
        let across = DVec3::X * (stand + shift);
        let lift = DVec3::Y * run.ground_offset();
        // The far half in the player's frame is where it is for player 0 in the world.
        let aim = DVec3::new(
            Third::Centre.centre_x(),
            table::TOP_M + ball::RADIUS_M,
            self.table.net_z() + AIM_DEPTH * 0.5 * table::LENGTH_M,
        );
        let rebound = Rebound {
            restitution: ball::RESTITUTION,
            friction: ball::FRICTION,
            grip: ball::GRIP,
        };
        let g = -self.duel.world().model().gravity.y;
        let side = usize::from(!forehand);
        let Ok(mut swing) = self.swings.build(
            forehand,
            meet.position - lift - across,
            meet.velocity,
            aim - lift - across,
            &rebound,
            &p.calibration[side],
            g,
            meet.t - SWING_MARGIN_S,
        ) else {
            return;
        };
        step_across(&mut swing.clip, &self.swings.skeleton, shift, swing.keys[1]);
        let placed = place_clip(&swing.clip, &self.swings.skeleton, p.yaw, p.at);
        if let Ok(curve) = run.fit_clip(&placed) {
            self.players[i].pending = Some((curve, t + meet.t - swing.keys[1]));
            self.players[i].planned = Some((swing.face, swing.paddle_velocity, side));
        }
    }

    /// Starts player `i`'s planned swing when due: from ready, or cutting into its last swing.
    fn maybe_swing(&mut self, i: usize, t: f64) {
        let due = self.players[i]
            .pending
            .as_ref()
            .is_some_and(|(_, at)| t >= *at);
        let states = self.players[i].swings;
        // Inside a blend the command would wait for its end: the swing waits here instead (a
        // little late) and starts as soon as the blend is over.
        if !due
            || self
                .duel
                .run(i)
                .reference
                .machine()
                .is_none_or(|m| m.in_transition())
        {
            return;
        }
        let Some((curve, _)) = self.players[i].pending.take() else {
            return;
        };
        let Some(machine) = self.duel.machine_mut(i) else {
            return;
        };
        // The swing state not playing now (from ready, either).
        let k = usize::from(machine.current() == states[0]);
        if machine.set_curve(states[k], curve).is_ok() {
            machine.command(SWING[k]);
        }
    }

    /// Ends the rally in play.
    fn end_rally(&mut self, t: f64) {
        if let Some(r) = self.rally.take() {
            self.lengths.push(r.returns);
            self.report.longest_rally = self.report.longest_rally.max(r.returns);
        }
        for p in &mut self.players {
            p.pending = None;
        }
        self.left_paddle_s = None;
        self.next_serve_s = t + self.options.pause_s;
    }

    /// The ball's contacts of the last step: hits, bounces, the rally's end.
    fn watch_ball(&mut self) {
        let t = self.time();
        let Some(mut rally) = self.rally else {
            return;
        };
        let world = self.duel.world();
        let model = world.model();
        let ball = world.world_from_body(self.ball_body).translation;
        let velocity = world.point_velocity(self.ball_body, ball);
        let mut touching = [false; 2];
        let mut table_at: Option<DVec3> = None;
        let mut floor = false;
        for c in world.contacts() {
            let pair = model.pairs()[c.key.pair as usize];
            let (a, b) = (pair.a as usize, pair.b as usize);
            let other = if a == self.ball_shape {
                b
            } else if b == self.ball_shape {
                a
            } else {
                continue;
            };
            if let Some(i) = self.players.iter().position(|p| p.paddle_shape == other) {
                touching[i] = true;
            } else if other == self.top_shape {
                table_at = Some(c.point);
            } else if other != self.net_shape && model.shapes()[other].body == BodyId::WORLD {
                floor = true;
            }
        }
        // Each paddle's hitting-face normal and face-centre velocity, world.
        let faces = [0, 1].map(|i| {
            let shape = &model.shapes()[self.players[i].paddle_shape];
            let face = world.world_from_body(shape.body) * shape.body_from_shape;
            (
                face.rotation * paddle::FOREHAND_NORMAL,
                world.point_velocity(shape.body, face.translation),
            )
        });
        // The ball has been off the paddle long enough for its spin to die down: the other
        // player plans its swing (a fast-spinning ball's free joint, integrated in body axes,
        // drifts its heading for the first few milliseconds, which the spinless predictor
        // would not follow).
        if let (Some(left), Some(h)) = (self.left_paddle_s, rally.hitter)
            && t - left >= SPIN_SETTLE_S
        {
            self.left_paddle_s = None;
            self.plan(1 - h, ball, velocity, t);
        }
        let mut ended = floor || t - rally.since_s > RALLY_TIMEOUT_S;
        for i in 0..2 {
            let was = self.players[i].on_paddle;
            self.players[i].on_paddle = touching[i];
            if touching[i] && !was && rally.hitter != Some(i) {
                self.report.hits[i] += 1;
                let p = &mut self.players[i];
                let (n, v_p) = (p.local_dir(faces[i].0), p.local_dir(faces[i].1));
                let n = if n.z >= 0.0 { n } else { -n };
                if let Some((pn, pv, side)) = p.planned.take() {
                    p.calibration[side].learn((pn, pv), (n, v_p), LEARN_WEIGHT);
                }
                rally.hitter = Some(i);
                rally.receiver = 1 - i;
                rally.bounced = false;
                rally.since_s = t;
            }
            if was && !touching[i] && rally.hitter == Some(i) {
                self.left_paddle_s = Some(t);
            }
        }
        if let Some(p) = table_at
            && !self.on_table
        {
            let near = p.z < self.table.net_z();
            // Player 0's half is the near one.
            let half = usize::from(!near);
            if half == rally.receiver && !rally.bounced {
                rally.bounced = true;
                if let Some(h) = rally.hitter {
                    self.report.returns[h] += 1;
                    rally.returns += 1;
                }
            } else {
                ended = true;
            }
        }
        self.on_table = table_at.is_some();
        let d = self.table.far_z() + self.options.table_near_z_m;
        if ball.z < -0.5 || ball.z > d + 0.5 {
            ended = true;
        }
        self.rally = Some(rally);
        if ended {
            self.end_rally(t);
        }
    }

    /// The report so far.
    pub fn report(&self) -> VolleyReport {
        let mut r = self.report.clone();
        r.seconds = self.time();
        let mut lengths = self.lengths.clone();
        if let Some(rally) = self.rally {
            lengths.push(rally.returns);
            r.longest_rally = r.longest_rally.max(rally.returns);
        }
        r.mean_rally = (!lengths.is_empty())
            .then(|| f64::from(lengths.iter().sum::<u32>()) / lengths.len() as f64);
        for i in 0..2 {
            let m = self.duel.run(i).metrics();
            r.health_resets += m.health_resets;
            r.non_finite |= m.non_finite;
        }
        r
    }
}

/// Runs a whole volley session.
pub fn volley(options: &VolleyOptions) -> Result<VolleyReport, TableTennisError> {
    let mut v = Volley::new(options)?;
    while !v.finished() {
        v.step();
    }
    Ok(v.report())
}
