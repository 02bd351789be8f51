//! The finer tuning panels: per-group gain multipliers, the timestep, the balance servo's
//! gains, the glue's and marker springs' springs, and the impact detection and scheduler
//! settings beyond its three main sliders. Every value is read by the run on its next step.

use control::reactions::Curve;
use control::tuning::{self, Range};
use eframe::egui;

use crate::{App, log_slider};

/// A linear slider over `range`.
fn linear(value: &mut f64, range: Range) -> egui::Slider<'_> {
    egui::Slider::new(value, range.inclusive())
}

impl App {
    /// The tracking panel's second half: group multipliers and the timestep.
    pub(crate) fn tracking_extras(&mut self, ui: &mut egui::Ui) {
        let g = &mut self.run.options.tracking.groups;
        ui.label("gain multipliers per group");
        ui.add(linear(&mut g.trunk, tuning::GROUP_GAIN).text("trunk ×"));
        ui.add(linear(&mut g.head, tuning::GROUP_GAIN).text("head ×"));
        ui.add(linear(&mut g.arms, tuning::GROUP_GAIN).text("arms ×"));
        ui.add(linear(&mut g.legs, tuning::GROUP_GAIN).text("legs ×"));
        ui.add(log_slider(&mut self.run.options.dt, tuning::TIMESTEP_S).text("timestep (s)"));
    }

    /// The balance servo's and the glue's and marker springs' settings, for the terms on.
    pub(crate) fn assist_extras(&mut self, ui: &mut egui::Ui) {
        let o = &mut self.run.options;
        if let Some(b) = o.balance.as_mut() {
            ui.label("balance servo");
            ui.add(
                linear(&mut b.frequency_hz, tuning::BALANCE_FREQUENCY_HZ).text("frequency (Hz)"),
            );
            ui.add(
                linear(&mut b.damping_ratio, tuning::BALANCE_DAMPING_RATIO).text("damping ratio"),
            );
            ui.add(linear(&mut b.max_force_n, tuning::BALANCE_MAX_FORCE_N).text("max force (N)"));
        }
        if let Some(g) = o.glue.as_mut() {
            let mut welded = g.follow_reference;
            if ui
                .checkbox(
                    &mut welded,
                    "welded glue (the foot held whole, as the mocap's)",
                )
                .changed()
            {
                *g = if welded {
                    control::glue::GlueParams::weld()
                } else {
                    control::glue::GlueParams::default()
                };
            }
            ui.label("foot glue (per sole corner)");
            ui.add(
                log_slider(&mut g.stiffness_n_per_m, tuning::GLUE_STIFFNESS_N_M).text("k (N/m)"),
            );
            ui.add(
                log_slider(&mut g.damping_ns_per_m, tuning::GLUE_DAMPING_NS_M).text("b (N·s/m)"),
            );
            ui.add(
                log_slider(&mut g.hold_damping_ns_per_m, tuning::GLUE_HOLD_DAMPING_NS_M)
                    .text("hold b, per foot (N·s/m)"),
            );
            ui.add(linear(&mut g.cap_n, tuning::GLUE_CAP_N).text("release above (N)"));
        }
        if let Some(m) = o.markers.as_mut() {
            ui.label("marker springs (per unit mass)");
            ui.add(log_slider(&mut m.stiffness, tuning::MARKER_STIFFNESS).text("k' (1/s²)"));
            ui.add(log_slider(&mut m.damping, tuning::MARKER_DAMPING).text("b' (1/s)"));
        }
    }

    /// The impact threshold and the scheduler's drop, curve and legs switch.
    pub(crate) fn scheduler_extras(&mut self, ui: &mut egui::Ui) {
        let r = &mut self.run.options.reactions;
        ui.add(
            log_slider(&mut r.impacts.threshold_ns, tuning::IMPACT_THRESHOLD_NS)
                .text("impact threshold (N·s)"),
        );
        let Some(s) = r.scheduler.as_mut() else {
            return;
        };
        ui.add(
            log_slider(&mut s.full_drop_ns, tuning::SCHEDULER_FULL_DROP_NS).text("full drop (N·s)"),
        );
        ui.horizontal(|ui| {
            ui.label("recovery curve");
            for (curve, name) in [
                (Curve::Linear, "linear"),
                (Curve::Exponential, "exponential"),
                (Curve::Smoothstep, "smoothstep"),
            ] {
                ui.radio_value(&mut s.curve, curve, name);
            }
        });
        ui.checkbox(&mut s.legs, "schedule the legs too");
    }
}
