//! The viewer's scenes (`--scene` and the panel's scene buttons): the default character, the
//! push scenario, and the shows that run more than one character or scenery and props of their
//! own — the boxing bout and table tennis — built from the same library scenarios as the CLI's
//! `puppetry scenario`.
//!
//! A single-character scene is a [`TrackRun`] and every panel acts on it. A [`Show`] steps its
//! own world; the panel then offers time control and its live report, and the 3D view draws
//! its world and each character's ghost and overlays.

use control::boxing::{Bout, BoxingOptions};
use control::scenario::{self, Direction};
use control::table_tennis::volley::{Volley, VolleyOptions};
use control::table_tennis::{TableTennis, TableTennisOptions};
use control::track::TrackRun;
use sim_core::World;

/// The scenes the viewer opens.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum SceneKind {
    /// One character tracking the project's idle clip with balance.
    Default,
    /// The idle character pushed on the chest at 2 s, as `puppetry scenario push` does.
    Push,
    /// Two boxers in guard throwing punches at each other (`puppetry scenario boxing`).
    Boxing,
    /// A player returning served balls over a table (`puppetry scenario table-tennis`).
    TableTennis,
    /// Two players sharing a volley (`puppetry scenario table-tennis --players 2`).
    Volley,
}

impl SceneKind {
    /// Every scene, in the order the panel lists them.
    pub const ALL: [SceneKind; 5] = [
        SceneKind::Default,
        SceneKind::Push,
        SceneKind::Boxing,
        SceneKind::TableTennis,
        SceneKind::Volley,
    ];

    /// The scene's name, as on the command line.
    pub fn name(self) -> &'static str {
        match self {
            SceneKind::Default => "default",
            SceneKind::Push => "push",
            SceneKind::Boxing => "boxing",
            SceneKind::TableTennis => "table-tennis",
            SceneKind::Volley => "volley",
        }
    }
}

/// The push scene's push: the CLI scenario's default, 200 N for 0.2 s on the chest from the
/// front at [`scenario::ACT_AT_S`], with the gain scheduler on.
pub const PUSH_FORCE_N: f64 = 200.0;
/// How long the push scene's push lasts, s.
pub const PUSH_DURATION_S: f64 = 0.2;

/// How long the push scene's character lies after its fall before it gets up, s.
pub const GET_UP_AFTER_S: f64 = 1.0;

/// The push scene: the scenario's idle character (balance, the balance watch, the scheduler)
/// with `props` to throw and its push scheduled; once fallen it gets up
/// ([`scenario::give_get_up`]).
pub fn push_scene(props: Vec<control::reactions::PropDef>) -> anyhow::Result<TrackRun> {
    let setup = scenario::Setup::default();
    let mut run = scenario::idle_run(&setup, props)?;
    scenario::give_get_up(&mut run, GET_UP_AFTER_S)?;
    scenario::push_chest(
        &mut run,
        Direction::Front,
        PUSH_FORCE_N,
        scenario::ACT_AT_S,
        PUSH_DURATION_S,
    )?;
    Ok(run)
}

/// How long a show runs in the viewer before it stops, s (an hour: it does not end by itself
/// while someone watches).
pub const SHOW_S: f64 = 3600.0;

/// A scene with its own world: stepped, drawn and reported by the viewer.
pub enum Show {
    /// A boxing bout ([`control::boxing`]) with its default options.
    Boxing(Box<Bout>),
    /// Table tennis ([`control::table_tennis`]) with its default options.
    TableTennis(Box<TableTennis>),
    /// Two table-tennis players ([`control::table_tennis::volley`]) with its default options.
    Volley(Box<Volley>),
}

impl Show {
    /// The show of `kind`, or `None` for a single-character scene.
    pub fn new(kind: SceneKind) -> anyhow::Result<Option<Show>> {
        Ok(match kind {
            SceneKind::Default | SceneKind::Push => None,
            SceneKind::Boxing => Some(Show::Boxing(Box::new(Bout::new(&BoxingOptions {
                seconds: SHOW_S,
                ..BoxingOptions::default()
            })?))),
            SceneKind::TableTennis => Some(Show::TableTennis(Box::new(TableTennis::new(
                &TableTennisOptions {
                    seconds: SHOW_S,
                    ..TableTennisOptions::default()
                },
            )?))),
            SceneKind::Volley => Some(Show::Volley(Box::new(Volley::new(&VolleyOptions {
                seconds: SHOW_S,
                ..VolleyOptions::default()
            })?))),
        })
    }

    /// One step; an error stops the show (it is shown as an event).
    pub fn step(&mut self) -> anyhow::Result<()> {
        match self {
            Show::Boxing(b) if !b.finished() => Ok(b.step()?),
            Show::Boxing(_) => Ok(()),
            Show::TableTennis(t) => {
                if !t.finished() {
                    t.step();
                }
                Ok(())
            }
            Show::Volley(v) => {
                if !v.finished() {
                    v.step();
                }
                Ok(())
            }
        }
    }

    /// The world every character and prop of the show is in.
    pub fn world(&self) -> &World {
        match self {
            Show::Boxing(b) => b.duel().world(),
            Show::TableTennis(t) => &t.run().world,
            Show::Volley(v) => v.duel().world(),
        }
    }

    /// The show's characters (their references, balance and events; their own `world` is a
    /// stand-in: read [`Show::world`]).
    pub fn runs(&self) -> Vec<&TrackRun> {
        match self {
            Show::Boxing(b) => vec![b.duel().run(0), b.duel().run(1)],
            Show::TableTennis(t) => vec![t.run()],
            Show::Volley(v) => vec![v.duel().run(0), v.duel().run(1)],
        }
    }

    /// The step, s.
    pub fn dt(&self) -> f64 {
        self.runs().first().map_or(1e-3, |r| r.options.dt)
    }

    /// Simulated time, s.
    pub fn time(&self) -> f64 {
        self.world().state().t
    }

    /// The live report, a line per figure.
    pub fn report(&self) -> Vec<String> {
        match self {
            Show::Boxing(b) => {
                let r = b.report();
                let s = |x: Option<f64>| x.map_or("—".to_string(), |x| format!("{x:.2} s"));
                vec![
                    format!(
                        "punches {}, hits {} (head {})",
                        r.punches, r.hits, r.head_hits
                    ),
                    format!("blocked {}, falls {}", r.blocked, r.falls),
                    format!(
                        "recovery after a hit: mean {}, worst {}",
                        s(r.mean_recovery_s),
                        s(r.max_recovery_s)
                    ),
                ]
            }
            Show::TableTennis(t) => {
                let r = t.report();
                let miss = r
                    .mean_paddle_miss_m
                    .map_or("—".to_string(), |m| format!("{:.1} cm", 100.0 * m));
                vec![
                    format!("serves {}, swings {}, hits {}", r.serves, r.swings, r.hits),
                    format!(
                        "returns {} ({} in the aimed third)",
                        r.returns, r.in_aimed_third
                    ),
                    format!("mean paddle miss {miss}"),
                ]
            }
            Show::Volley(v) => {
                let r = v.report();
                vec![
                    format!("rallies {}, longest {} returns", r.rallies, r.longest_rally),
                    format!("hits {} / {}", r.hits[0], r.hits[1]),
                    format!("returns {} / {}", r.returns[0], r.returns[1]),
                ]
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_push_scene_pushes_the_chest_at_two_seconds() {
        let mut run = push_scene(Vec::new()).expect("builds");
        let chest = run.character.body_id(run.character.chest());
        let dt = run.options.dt;
        let steps = |run: &mut TrackRun, s: f64| {
            for _ in 0..(s / dt).round() as usize {
                run.step();
            }
        };
        steps(&mut run, scenario::ACT_AT_S - 0.1);
        let before = run.world.body_velocity(chest).linear.length();
        steps(&mut run, 0.3);
        let after = run.world.body_velocity(chest).linear.length();
        assert!(
            before < 0.1 && after > 0.3,
            "chest speed {before} → {after} m/s"
        );
    }

    #[test]
    fn the_boxing_show_steps_two_characters_in_one_world() {
        let mut show = Show::new(SceneKind::Boxing)
            .expect("builds")
            .expect("a show");
        let runs = show.runs();
        assert_eq!(runs.len(), 2);
        let bodies: usize = runs.iter().map(|r| r.character.body_count()).sum();
        assert!(show.world().model().body_count() > bodies);
        let t0 = show.time();
        for _ in 0..10 {
            show.step().expect("steps");
        }
        assert!((show.time() - t0 - 10.0 * show.dt()).abs() < 1e-9);
        assert_eq!(show.report().len(), 3);
    }

    #[test]
    fn the_table_tennis_shows_have_their_table_and_step() {
        let mut show = Show::new(SceneKind::TableTennis)
            .expect("builds")
            .expect("a show");
        // The table and net are static shapes of the world the view draws.
        let statics = show
            .world()
            .model()
            .shapes()
            .iter()
            .filter(|s| s.body == sim_core::BodyId::WORLD)
            .count();
        assert!(statics >= 3, "{statics} static shapes");
        let t0 = show.time();
        for _ in 0..10 {
            show.step().expect("steps");
        }
        assert!((show.time() - t0 - 10.0 * show.dt()).abs() < 1e-9);
        assert_eq!(show.runs().len(), 1);
        let mut volley = Show::new(SceneKind::Volley)
            .expect("builds")
            .expect("a show");
        assert_eq!(volley.runs().len(), 2);
        for _ in 0..10 {
            volley.step().expect("steps");
        }
        assert_eq!(volley.report().len(), 3);
    }
}
