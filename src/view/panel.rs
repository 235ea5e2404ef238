//! The window's side panel (egui): the clock, flow sliders, per-actuator numbers and strip
//! charts of the chord angle with ±Ψ, a rig's gait and live footfall diagram, the scene's text,
//! and the help overlay. It draws what the simulation published and returns the slider moves.

use eframe::egui;
use egui::{Color32, Pos2, Rect, Sense, Stroke, Ui, Vec2};

use super::sandbox::{DROP_MASS_G, DropKind};
use super::stepper::Published;

/// The keys, for the help overlay (?).
pub const HELP: [(&str, &str); 20] = [
    (
        "space",
        "pause / resume (from the state shown, after a rewind)",
    ),
    ("right arrow", "one frame forward (while paused)"),
    ("left arrow", "one frame back (rewind; pauses)"),
    ("backspace", "one second back (rewind; pauses)"),
    ("ctrl-drag", "pull a body or segment with a spring"),
    ("ctrl-right-drag", "twist a body or segment"),
    ("B  O  L", "drop a box, ball or load above the cursor"),
    ("delete", "delete the last object dropped"),
    ("ctrl-S", "save the scene as it stands (TOML)"),
    (
        "1 2 3 4 5",
        "overlays: contact forces, thrust, joint frames, centre of mass, support polygon",
    ),
    ("R", "reset: start again at t = 0"),
    ("[  ]", "time scale ¼× … 4×"),
    ("drag", "orbit the camera"),
    ("shift-drag, right-drag", "pan"),
    ("wheel", "zoom"),
    ("F", "follow the rig on / off"),
    ("C", "camera back to the scene's"),
    ("S", "screenshot (PNG, a new name)"),
    (
        "G",
        "record the next seconds (GIF, or MP4 if render.video has mp4)",
    ),
    ("?", "this help"),
];

/// Line colour of a chart's curve.
const CURVE: Color32 = Color32::from_rgb(31, 95, 168);
/// Colour of ±Ψ and of errors.
const RED: Color32 = Color32::from_rgb(192, 57, 43);

/// What the panel's controls asked for in one pass.
#[derive(Debug, Default)]
pub struct Actions {
    /// Flow slider moves: (control, L/min).
    pub flows: Vec<(usize, f64)>,
    /// Drop one of these above the cursor.
    pub drop: Option<DropKind>,
    /// Delete this dropped object.
    pub delete: Option<String>,
    /// Save the scene as it stands.
    pub save_as: bool,
    /// Show the held state nearest this time (s).
    pub seek: Option<f64>,
    /// Overlays to turn on or off.
    pub overlays: Vec<crate::scene::Overlay>,
}

/// The panel; returns what its controls asked. `drop_mass_g`: the drop mass slider's value.
pub fn show(
    ui: &mut Ui,
    p: &Published,
    scale: f64,
    paused: bool,
    status: &str,
    drop_mass_g: &mut f64,
) -> Actions {
    let mut act = Actions::default();
    let moves = &mut act.flows;
    ui.heading(format!("jetflex view — {}", p.scene_name));
    let state = if p.done {
        "done".to_string()
    } else if paused {
        "paused".to_string()
    } else {
        format!("×{:.2} real time (asked ×{scale})", p.real_time_factor)
    };
    ui.label(format!("t = {:.3} s   {state}", p.time));
    if p.playback != 1.0 {
        ui.label(format!("playback ×{} (render.playback)", p.playback));
    }
    if let Some(n) = &p.note {
        ui.label(n);
    }
    if let Some(e) = &p.failed {
        ui.colored_label(RED, format!("stopped: {e}"));
    }
    if let Some(e) = &p.reload_error {
        ui.colored_label(
            RED,
            format!("reload failed, still running the last good scene: {e}"),
        );
    } else if p.reloaded.is_some_and(|t| t.elapsed().as_secs_f64() < 3.0) {
        ui.label("reloaded");
    }
    if !status.is_empty() {
        ui.label(status);
    }
    ui.separator();
    ui.strong("Flow");
    for (k, c) in p.flows.iter().enumerate() {
        let mut v = c.lpm;
        let r = ui.add(
            egui::Slider::new(&mut v, 0.0..=c.max_lpm())
                .text(format!("{} (L/min)", c.label))
                .max_decimals(1),
        );
        if r.changed() {
            moves.push((k, v));
        }
    }
    ui.separator();
    sandbox(ui, p, drop_mass_g, &mut act);
    ui.separator();
    for (a, pts) in &p.actuators {
        let o = &a.oscillation;
        let f = o
            .frequency_hz
            .map_or_else(|| "—".to_string(), |f| format!("{f:.2} Hz"));
        ui.label(format!(
            "{}: {f}, ±{:.1}°, sustained {}, Ψ {:.1}°, {:.1} L/min",
            a.name,
            o.amplitude_deg,
            o.sustained.word(),
            a.psi_deg,
            a.flow_lpm
        ));
        chord_chart(ui, pts, a.psi_deg, p.time);
    }
    if let Some((rig, bouts)) = &p.rig {
        ui.separator();
        ui.strong(format!(
            "Gait (last {:.0} s): regime {}",
            super::live::RECENT_S / 2.0,
            rig.regime.name()
        ));
        for s in &rig.solids {
            ui.label(format!(
                "{}: {} mm/s, heading {:+.1}°",
                s.name,
                s.mean_speed_mm_s
                    .map_or_else(|| "—".into(), |v| format!("{v:.1}")),
                s.heading_drift_deg.unwrap_or(0.0)
            ));
        }
        let names: Vec<&str> = rig.actuators.iter().map(|a| a.name.as_str()).collect();
        footfalls(ui, &names, bouts, p.time);
    }
    ui.separator();
    egui::CollapsingHeader::new("Scene file (read-only)").show(ui, |ui| {
        egui::ScrollArea::vertical()
            .max_height(240.0)
            .show(ui, |ui| {
                ui.monospace(&p.scene_text);
            });
    });
    ui.label("? for the keys");
    super::timing::section(ui, p.real_time_factor);
    act
}

/// The sandbox: the pull's force, drops and the dropped objects, save, the timeline.
fn sandbox(ui: &mut Ui, p: &Published, drop_mass_g: &mut f64, act: &mut Actions) {
    ui.strong("Sandbox");
    match &p.grabbed {
        Some((what, Some(push))) if push.force != glam::Vec3::ZERO => {
            ui.label(format!(
                "pulling {what}: {:.3} N ({:+.3}, {:+.3}, {:+.3})",
                push.force.length(),
                push.force.x,
                push.force.y,
                push.force.z
            ));
        }
        Some((what, Some(push))) => {
            ui.label(format!("twisting {what}: {:.4} N·m", push.torque.length()));
        }
        Some((what, None)) => {
            ui.label(format!("holding {what}"));
        }
        None => {
            ui.label("ctrl-drag a body to pull it, ctrl-right-drag to twist it");
        }
    }
    ui.add(
        egui::Slider::new(drop_mass_g, DROP_MASS_G)
            .logarithmic(true)
            .text("drop mass (g)")
            .max_decimals(0),
    );
    ui.horizontal(|ui| {
        ui.label("drop above the cursor:");
        for (k, key) in DropKind::ALL.into_iter().zip(["B", "O", "L"]) {
            if ui.button(format!("{} ({key})", k.word())).clicked() {
                act.drop = Some(k);
            }
        }
    });
    for name in &p.dropped {
        ui.horizontal(|ui| {
            ui.label(name);
            if ui.small_button("delete").clicked() {
                act.delete = Some(name.clone());
            }
        });
    }
    if ui.button("save scene as… (ctrl-S)").clicked() {
        act.save_as = true;
    }
    ui.horizontal_wrapped(|ui| {
        ui.label("overlays (1–5):");
        for o in crate::scene::Overlay::ALL {
            let mut on = p.overlays.contains(&o);
            if ui.checkbox(&mut on, o.name()).changed() {
                act.overlays.push(o);
            }
        }
    });
    if let Some((a, b, n)) = p.timeline {
        // Inside the range first: only the user moves it (the run is ahead of its last state).
        let mut t = p.time.clamp(a, b);
        let r = ui.add(
            egui::Slider::new(&mut t, a..=b.max(a + 1e-9))
                .text("timeline (s)")
                .max_decimals(2),
        );
        if r.changed() && (r.dragged() || r.clicked() || r.has_focus()) {
            act.seek = Some(t);
        }
        ui.label(match p.viewing {
            Some(_) => format!("rewound: {n} states held; space resumes from here"),
            None => format!("{n} states held (the last {:.1} s)", b - a),
        });
    }
}

/// A strip chart of the chord angle (degrees) over the last 2 s, with ±Ψ dashed.
fn chord_chart(ui: &mut Ui, pts: &[(f64, f64)], psi: f64, now: f64) {
    // The chart ends at its newest sample (the numbers are refreshed a few times a second).
    let now = pts.last().map_or(now, |p| p.0);
    let w = ui.available_width().min(320.0);
    let (r, painter) = ui.allocate_painter(Vec2::new(w, 46.0), Sense::hover());
    let rect = r.rect;
    painter.rect_filled(rect, 2.0, Color32::from_gray(248));
    let span = pts.iter().fold(psi.abs(), |m, p| m.max(p.1.abs())).max(1.0) * 1.1;
    let x = |t: f64| rect.left() + ((t - (now - 2.0)) / 2.0).clamp(0.0, 1.0) as f32 * rect.width();
    let y = |v: f64| rect.center().y - (v / span) as f32 * 0.5 * rect.height();
    for s in [psi, -psi] {
        let yy = y(s);
        let mut xx = rect.left();
        while xx < rect.right() {
            painter.line_segment(
                [
                    Pos2::new(xx, yy),
                    Pos2::new((xx + 5.0).min(rect.right()), yy),
                ],
                Stroke::new(1.0, RED),
            );
            xx += 9.0;
        }
    }
    painter.line_segment(
        [
            Pos2::new(rect.left(), y(0.0)),
            Pos2::new(rect.right(), y(0.0)),
        ],
        Stroke::new(0.5, Color32::from_gray(180)),
    );
    let line: Vec<Pos2> = pts.iter().map(|&(t, v)| Pos2::new(x(t), y(v))).collect();
    painter.add(egui::Shape::line(line, Stroke::new(1.2, CURVE)));
}

/// The footfall diagram: per leg its stance bouts over the last 2 s.
fn footfalls(ui: &mut Ui, names: &[&str], bouts: &[Vec<(f64, f64)>], now: f64) {
    let now = bouts
        .iter()
        .flatten()
        .map(|b| b.1)
        .fold(now.min(f64::MAX), f64::max)
        .min(now);
    let w = ui.available_width().min(320.0);
    let row = 14.0;
    let (r, painter) =
        ui.allocate_painter(Vec2::new(w, row * names.len() as f32 + 4.0), Sense::hover());
    let rect = r.rect;
    let label_w = 40.0;
    let x = |t: f64| {
        rect.left()
            + label_w
            + ((t - (now - 2.0)) / 2.0).clamp(0.0, 1.0) as f32 * (rect.width() - label_w)
    };
    for (i, (name, b)) in names.iter().zip(bouts).enumerate() {
        let top = rect.top() + 2.0 + i as f32 * row;
        painter.text(
            Pos2::new(rect.left(), top + row * 0.5),
            egui::Align2::LEFT_CENTER,
            *name,
            egui::FontId::proportional(11.0),
            Color32::from_gray(60),
        );
        painter.rect_filled(
            Rect::from_min_max(
                Pos2::new(rect.left() + label_w, top + 2.0),
                Pos2::new(rect.right(), top + row - 2.0),
            ),
            0.0,
            Color32::from_gray(240),
        );
        for &(t0, t1) in b {
            painter.rect_filled(
                Rect::from_min_max(
                    Pos2::new(x(t0), top + 2.0),
                    Pos2::new(x(t1).max(x(t0) + 1.0), top + row - 2.0),
                ),
                0.0,
                Color32::from_rgb(60, 60, 60),
            );
        }
    }
}

/// The help overlay.
pub fn help(ctx: &egui::Context, open: &mut bool) {
    egui::Window::new("Keys")
        .open(open)
        .collapsible(false)
        .resizable(false)
        .show(ctx, |ui| {
            egui::Grid::new("keys").striped(true).show(ui, |ui| {
                for (k, what) in HELP {
                    ui.strong(k);
                    ui.label(what);
                    ui.end_row();
                }
            });
        });
}

#[cfg(test)]
mod tests {
    #[test]
    fn every_key_of_the_help_is_in_the_manuals_key_table() {
        let page = std::fs::read_to_string(
            std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("docs/src/view.md"),
        )
        .expect("the manual's view page");
        for (k, what) in super::HELP {
            let row = format!("| {k} | {what} |");
            assert!(page.contains(&row), "docs/src/view.md lacks the row {row}");
        }
    }
}
