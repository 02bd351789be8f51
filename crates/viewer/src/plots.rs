//! Live plots of the run over the last [`WINDOW_S`] seconds: the normalised COM of the reference
//! and of the simulation, the joint error, the gain of each body group (the scheduler at work),
//! the ground reaction and the assist force.
//!
//! Samples are taken every [`SAMPLE_S`] of simulated time, so the plots do not depend on the
//! frame rate. Each series keeps its points contiguous in a buffer of twice the window: when it
//! is full the older half is dropped in one move, so pushing is amortised O(1), nothing is
//! allocated after the first window, and the plots borrow the points instead of copying them.

use control::anatomy::Group;
use control::track::TrackRun;
use eframe::egui;
use egui_plot::{HLine, Legend, Line, Plot, PlotPoint, PlotPoints};
use glam::DVec3;
use sim_core::BodyId;

/// Simulated time shown, s.
pub const WINDOW_S: f64 = 10.0;

/// Simulated time between samples, s.
pub const SAMPLE_S: f64 = 0.01;

/// Below the rounding of a sum of steps, far below a step, s.
const TIME_ROUNDING_S: f64 = 1e-9;

/// Points in one window.
const WINDOW_POINTS: usize = (WINDOW_S / SAMPLE_S) as usize;

/// The body groups whose gains are plotted, with their names.
const GROUPS: [(Group, &str); 4] = [
    (Group::Trunk, "trunk"),
    (Group::Head, "head"),
    (Group::Arms, "arms"),
    (Group::Legs, "legs"),
];

/// One plotted quantity: `(t, y)` points, oldest first.
#[derive(Clone, Debug)]
pub struct Series {
    points: Vec<PlotPoint>,
}

impl Series {
    fn new() -> Series {
        Series {
            points: Vec::with_capacity(2 * WINDOW_POINTS),
        }
    }

    fn push(&mut self, t: f64, y: f64) {
        if self.points.len() == 2 * WINDOW_POINTS {
            self.points.drain(..WINDOW_POINTS);
        }
        self.points.push(PlotPoint::new(t, y));
    }

    /// The points of the last window, oldest first.
    pub fn window(&self) -> &[PlotPoint] {
        &self.points[self.points.len().saturating_sub(WINDOW_POINTS)..]
    }

    /// The newest value.
    pub fn last(&self) -> Option<f64> {
        self.points.last().map(|p| p.y)
    }

    fn clear(&mut self) {
        self.points.clear();
    }
}

/// The plotted history of a run.
#[derive(Clone, Debug)]
pub struct History {
    /// Normalised COM across the feet (`s`), reference and simulation.
    pub com_s: [Series; 2],
    /// Normalised COM along the feet (`p`), reference and simulation.
    pub com_p: [Series; 2],
    /// Joint angle RMS against the reference, degrees.
    pub joint_rms_deg: Series,
    /// Mean effective gain scale of each of [`GROUPS`].
    pub gains: [Series; 4],
    /// Magnitude of the sum of the ground's contact forces, N.
    pub ground_n: Series,
    /// Total assist force, N.
    pub assist_n: Series,
    /// Per plan body of the character: its index in [`GROUPS`].
    group_of_body: Vec<usize>,
    next_sample_s: f64,
}

impl History {
    /// An empty history for the character of `run`.
    pub fn new(run: &TrackRun) -> History {
        let group_of_body = run
            .character
            .plan
            .bodies
            .iter()
            .map(|b| {
                let g = b.part.group();
                GROUPS.iter().position(|(x, _)| *x == g).unwrap_or(0)
            })
            .collect();
        History {
            com_s: [Series::new(), Series::new()],
            com_p: [Series::new(), Series::new()],
            joint_rms_deg: Series::new(),
            gains: [Series::new(), Series::new(), Series::new(), Series::new()],
            ground_n: Series::new(),
            assist_n: Series::new(),
            group_of_body,
            next_sample_s: f64::NEG_INFINITY,
        }
    }

    /// Takes a sample of `run` after a step, when one is due.
    pub fn record(&mut self, run: &TrackRun) {
        let step = run.last_step();
        let t = step.t;
        if t < self.next_sample_s - SAMPLE_S {
            // Time went back (a new run): start over.
            self.clear();
        }
        // Steps of dt add up to the sample times only to rounding.
        if t + TIME_ROUNDING_S < self.next_sample_s {
            return;
        }
        self.next_sample_s = t + SAMPLE_S;
        let nan = f64::NAN;
        let com = [step.com_reference, step.com_simulated];
        for (k, c) in com.iter().enumerate() {
            self.com_s[k].push(t, c.map_or(nan, |c| c.x));
            self.com_p[k].push(t, c.map_or(nan, |c| c.y));
        }
        self.joint_rms_deg.push(t, step.joint_rms_deg);
        let mut sum = [0.0; 4];
        let mut count = [0u32; 4];
        for (b, &scale) in run.effective_gain_scale().iter().enumerate() {
            if let Some(&g) = self.group_of_body.get(b) {
                sum[g] += scale;
                count[g] += 1;
            }
        }
        for g in 0..GROUPS.len() {
            let mean = if count[g] > 0 {
                sum[g] / f64::from(count[g])
            } else {
                nan
            };
            self.gains[g].push(t, mean);
        }
        self.ground_n.push(t, ground_reaction(run).length());
        self.assist_n.push(t, step.assist_n);
    }

    fn clear(&mut self) {
        for s in self.all_mut() {
            s.clear();
        }
        self.next_sample_s = f64::NEG_INFINITY;
    }

    fn all_mut(&mut self) -> impl Iterator<Item = &mut Series> {
        self.com_s
            .iter_mut()
            .chain(&mut self.com_p)
            .chain(std::iter::once(&mut self.joint_rms_deg))
            .chain(&mut self.gains)
            .chain([&mut self.ground_n, &mut self.assist_n])
    }

    /// Draws the plots side by side, `height` points tall; `weight_n` is drawn on the ground
    /// reaction for scale.
    pub fn show(&self, ui: &mut egui::Ui, height: f32, weight_n: f64) {
        let plot = |id: &str| {
            Plot::new(id)
                .height(height)
                .legend(Legend::default())
                .allow_drag(false)
                .allow_zoom(false)
                .allow_scroll(false)
                .allow_boxed_zoom(false)
                .auto_bounds(true)
        };
        ui.columns(5, |cols| {
            cols[0].label("COM between the feet (s, p)");
            plot("plot_com")
                .include_y(0.0)
                .include_y(1.0)
                .show(&mut cols[0], |p| {
                    p.line(line("s reference", &self.com_s[0]));
                    p.line(line("s simulated", &self.com_s[1]));
                    p.line(line("p reference", &self.com_p[0]));
                    p.line(line("p simulated", &self.com_p[1]));
                });
            cols[1].label("joint error RMS (°)");
            plot("plot_joint_error")
                .include_y(0.0)
                .show(&mut cols[1], |p| {
                    p.line(line("joint RMS", &self.joint_rms_deg));
                });
            cols[2].label("gain scale per group");
            plot("plot_gains")
                .include_y(0.0)
                .include_y(1.0)
                .show(&mut cols[2], |p| {
                    for (g, (_, name)) in GROUPS.iter().enumerate() {
                        p.line(line(name, &self.gains[g]));
                    }
                });
            cols[3].label("ground reaction |ΣF| (N)");
            plot("plot_contact").include_y(0.0).show(&mut cols[3], |p| {
                p.line(line("ground", &self.ground_n));
                p.hline(HLine::new("weight", weight_n));
            });
            cols[4].label("assist force (N)");
            plot("plot_assist").include_y(0.0).show(&mut cols[4], |p| {
                p.line(line("assist", &self.assist_n));
            });
        });
    }
}

/// A line over the last window of `s`, borrowing its points.
fn line<'a>(name: &str, s: &'a Series) -> Line<'a> {
    Line::new(name, PlotPoints::Borrowed(s.window()))
}

/// Sum of the forces the ground exerted on everything in the last step, world frame, N.
pub fn ground_reaction(run: &TrackRun) -> DVec3 {
    run.world
        .contacts()
        .iter()
        .map(|c| {
            // `force` acts on body `a` and its opposite on `b`: the ground's force on the other
            // body is `force` when the ground is `b`, `-force` when it is `a`.
            if c.body_b == BodyId::WORLD {
                c.force
            } else if c.body_a == BodyId::WORLD {
                -c.force
            } else {
                DVec3::ZERO
            }
        })
        .sum()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_series_keeps_the_last_window_contiguous_without_growing() {
        let mut s = Series::new();
        let capacity = s.points.capacity();
        for i in 0..(5 * WINDOW_POINTS + 7) {
            s.push(i as f64, 2.0 * i as f64);
        }
        assert_eq!(s.points.capacity(), capacity, "no reallocation");
        let w = s.window();
        assert_eq!(w.len(), WINDOW_POINTS);
        let newest = (5 * WINDOW_POINTS + 6) as f64;
        assert_eq!(w[w.len() - 1].x, newest);
        assert_eq!(w[0].x, newest - (WINDOW_POINTS - 1) as f64);
        assert!(w.windows(2).all(|p| p[1].x - p[0].x == 1.0));
    }
}
