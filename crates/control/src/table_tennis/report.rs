//! What a table-tennis session measured: a record per serve and the report over them (see
//! the counting rules in [`crate::table_tennis`]).

use glam::DVec3;

use crate::table_tennis::ball::Sample;
use crate::table_tennis::table::{Table, Third};

/// What a session did.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct TableTennisReport {
    /// Simulated time, s.
    pub seconds: f64,
    /// Serves launched.
    pub serves: u32,
    /// Swings started (a serve whose flight could not be planned gets none).
    pub swings: u32,
    /// Serves the paddle touched.
    pub hits: u32,
    /// Hits that landed on the far half.
    pub returns: u32,
    /// Returns that landed in the commanded third.
    pub in_aimed_third: u32,
    /// Returns per third where they landed: left, centre, right.
    pub landed: [u32; 3],
    /// Hits that touched the net on the way.
    pub net_touches: u32,
    /// Mean over serves of the closest approach of the ball's centre to the paddle face's
    /// centre, m (`None` before the first serve ends).
    pub mean_paddle_miss_m: Option<f64>,
    /// Mean over hits of the hit's time minus the planned one, s (negative: early).
    pub mean_hit_timing_s: Option<f64>,
    /// Health resets of the character.
    pub health_resets: u32,
    /// Whether any state became NaN.
    pub non_finite: bool,
}

impl TableTennisReport {
    /// The counts over `serves` on `table`, returns aimed at `aim` (time, swings and the
    /// run's health are the session's to fill in).
    pub fn of_serves(serves: &[ServeRecord], table: &Table, aim: Third) -> TableTennisReport {
        let mut r = TableTennisReport {
            serves: serves.len() as u32,
            ..TableTennisReport::default()
        };
        let (mut misses, mut timings) = (Vec::new(), Vec::new());
        for s in serves {
            if s.closest_m.is_finite() {
                misses.push(s.closest_m);
            }
            let Some(hit) = s.hit_s else {
                continue;
            };
            r.hits += 1;
            if let Some(m) = s.meet {
                timings.push(hit - m.t);
            }
            if s.net {
                r.net_touches += 1;
            }
            if let Some(p) = s.return_landing(table) {
                r.returns += 1;
                let third = Third::of_x(p.x);
                if third == aim {
                    r.in_aimed_third += 1;
                }
                let k = match third {
                    Third::Left => 0,
                    Third::Centre => 1,
                    Third::Right => 2,
                };
                r.landed[k] += 1;
            }
        }
        let mean = |v: &[f64]| (!v.is_empty()).then(|| v.iter().sum::<f64>() / v.len() as f64);
        r.mean_paddle_miss_m = mean(&misses);
        r.mean_hit_timing_s = mean(&timings);
        r
    }

    /// Share of the returns that landed in the commanded third (`None` without returns).
    pub fn aimed_share(&self) -> Option<f64> {
        (self.returns > 0).then(|| f64::from(self.in_aimed_third) / f64::from(self.returns))
    }
}

/// What one serve did (its window runs from its launch to the next serve).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ServeRecord {
    /// Launch time, s.
    pub launched_s: f64,
    /// Whether it came to the forehand (the player's right).
    pub forehand: bool,
    /// The predicted meeting: world time (s), ball position (m) and velocity (m/s); `None`
    /// when the predicted flight never came back through the swing's plane.
    pub meet: Option<Sample>,
    /// When the swing was started, s.
    pub swing_s: Option<f64>,
    /// When the ball first touched the paddle's shape, s.
    pub hit_s: Option<f64>,
    /// The ball's velocity as it left the paddle, m/s.
    pub return_velocity: Option<DVec3>,
    /// The ball's first touch of a static shape or the floor after the hit (net aside): where
    /// (world, m), and whether it was the table top.
    pub landing: Option<(DVec3, bool)>,
    /// Whether the ball touched the net after the hit.
    pub net: bool,
    /// Closest approach of the ball's centre to the paddle face's centre before the hit (or
    /// before the ball passed the player), m.
    pub closest_m: f64,
    /// Whether the ball passed the player without a hit.
    pub past: bool,
    /// The planned swing's face normal and face-centre velocity (m/s) at its hit (the
    /// reference's), when a swing was planned.
    pub planned_paddle: Option<(DVec3, DVec3)>,
    /// The planned swing's γ (weight of the high example), α (speed-up) and hand turn (rad).
    pub swing_params: Option<[f64; 3]>,
    /// When the planned swing was to start, s.
    pub swing_due_s: Option<f64>,
    /// The simulated paddle's face normal (the hitting face's) and face-centre velocity (m/s)
    /// at the hit, and the ball's velocity the step before (m/s).
    pub at_hit: Option<(DVec3, DVec3, DVec3)>,
}

impl ServeRecord {
    /// Where a return landed on the far half of `table`, when this serve was returned.
    pub fn return_landing(&self, table: &Table) -> Option<DVec3> {
        self.hit_s?;
        match self.landing {
            Some((p, true)) if table.on_far_half(p) => Some(p),
            _ => None,
        }
    }
}
