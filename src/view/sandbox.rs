//! The window's sandbox on a [`Live`] session, beside the physics' own hands
//! ([`crate::physics::Sim::pick`], `pull`, `drop_object`, `snapshot`): the objects the user
//! drops (a box, a ball or a load of a chosen mass, written as `[[object]]` tables with
//! `spawn_at_s` and parsed as a scene file is, so the saved scene holds the very numbers the
//! session ran), the scene saved as TOML ("save scene as": the file's text with the `--set`
//! overrides written in, the flows as the sliders stand and the dropped objects), and the
//! state a rewind goes back to.

use std::path::PathBuf;

use crate::error::{Error, Result};
use crate::physics::Snapshot;
use crate::scene::{Overrides, Role, Scene, SolidSpec};

use super::live::{FlowControl, FlowTarget, Live};

/// What a drop makes.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum DropKind {
    /// A flat 60 × 10 × 60 mm box: a payload.
    Box,
    /// A ball 20 mm across.
    Ball,
    /// A 20 mm cube: a compact weight.
    Load,
}

impl DropKind {
    /// All kinds, in the panel's order.
    pub const ALL: [DropKind; 3] = [DropKind::Box, DropKind::Ball, DropKind::Load];

    /// Its word, in names and the panel.
    pub fn word(self) -> &'static str {
        match self {
            DropKind::Box => "box",
            DropKind::Ball => "ball",
            DropKind::Load => "load",
        }
    }

    /// Half its height (mm).
    fn half_height_mm(self) -> f64 {
        match self {
            DropKind::Box => 5.0,
            DropKind::Ball | DropKind::Load => 10.0,
        }
    }

    /// Its `[[object]]` table, centred at `centre_mm`, appearing at `spawn_at_s`.
    fn table(self, name: &str, mass_g: f64, centre_mm: [f64; 3], spawn_at_s: f64) -> String {
        let shape = match self {
            DropKind::Box => "size_mm = [60.0, 10.0, 60.0]".to_string(),
            DropKind::Ball => "shape = \"sphere\"\nradius_mm = 10.0".to_string(),
            DropKind::Load => "size_mm = [20.0, 20.0, 20.0]".to_string(),
        };
        let [x, y, z] = centre_mm;
        format!(
            "\n# Dropped in `jetflex view` at t = {spawn_at_s:.3} s.\n[[object]]\nname = \"{name}\"\n{shape}\nmass_g = {mass_g:?}\nposition_mm = [{x:?}, {y:?}, {z:?}]\nspawn_at_s = {spawn_at_s:?}\n"
        )
    }
}

/// Grams a drop weighs, the panel's range.
pub const DROP_MASS_G: std::ops::RangeInclusive<f64> = 1.0..=1000.0;
/// Clearance between a dropped object's bottom and the surface under the cursor (mm).
const DROP_CLEARANCE_MM: f64 = 5.0;

/// A live session's state at one step, for the rewind ring.
pub struct LiveState {
    /// The simulation.
    pub(super) snap: Snapshot,
    flows: Vec<FlowControl>,
    solids: Vec<SolidSpec>,
    doc: String,
    dropped: Vec<String>,
    failed: Option<String>,
}

impl LiveState {
    /// Simulated time (s).
    pub fn time(&self) -> f64 {
        self.snap.time()
    }
}

impl Live {
    /// Drops a `kind` of `mass_g` grams above the surface the ray from `origin` along `dir`
    /// hits, to appear at the coming step; its name.
    pub fn drop_at(
        &mut self,
        kind: DropKind,
        mass_g: f64,
        origin: glam::Vec3,
        dir: glam::Vec3,
    ) -> std::result::Result<String, String> {
        if self.failed.is_some() {
            return Err("the run has stopped: rewind or reset first".into());
        }
        let under = self
            .sim
            .surface_hit(origin, dir, 1000.0)
            .ok_or("nothing under the cursor: point it at the ground or a body")?;
        // Above the cursor: on top of whatever stands there (the first surface a ray straight
        // down from high above the point meets), not inside a leg the cursor's ray met side-on.
        let hit = self
            .sim
            .surface_hit(under + glam::Vec3::Y, glam::Vec3::NEG_Y, 2.0)
            .unwrap_or(under);
        let taken = |n: &str| {
            self.scene.solids.iter().any(|s| s.name == n)
                || self.scene.actuators.iter().any(|a| a.name == n)
        };
        let name = (1..)
            .map(|k| format!("dropped_{}_{k}", kind.word()))
            .find(|n| !taken(n))
            .expect("some number is free");
        // Coordinates rounded to 0.01 mm: the saved file holds these numbers exactly.
        let round = |v: f64| (v * 100.0).round() / 100.0;
        let centre = [
            round(f64::from(hit.x) * 1e3),
            round(f64::from(hit.y) * 1e3 + kind.half_height_mm() + DROP_CLEARANCE_MM),
            round(f64::from(hit.z) * 1e3),
        ];
        let mass_g = mass_g.clamp(*DROP_MASS_G.start(), *DROP_MASS_G.end());
        let doc = format!(
            "{}\n{}",
            self.doc.trim_end(),
            kind.table(&name, mass_g, centre, self.time())
        );
        // Parsed as the saved file will be: the spec is the file's.
        let scene = Scene::parse(&self.path, &doc, &Overrides::default())
            .map_err(|e| format!("cannot drop it there: {e}"))?;
        let spec = scene
            .solids
            .iter()
            .find(|s| s.name == name)
            .cloned()
            .expect("the table just added");
        let spec = self.sim.drop_object(spec)?;
        self.scene.solids.push(spec);
        self.doc = doc;
        self.dropped.push(name.clone());
        Ok(name)
    }

    /// Objects dropped in this session, oldest first.
    pub fn dropped(&self) -> &[String] {
        &self.dropped
    }

    /// Deletes the dropped object `name`.
    pub fn delete(&mut self, name: &str) -> std::result::Result<(), String> {
        if !self.dropped.iter().any(|n| n == name) {
            return Err(format!("`{name}` was not dropped in this session"));
        }
        self.sim.remove_object(name)?;
        self.scene.solids.retain(|s| s.name != name);
        for (k, s) in self
            .scene
            .solids
            .iter_mut()
            .filter(|s| s.role == Role::Object)
            .enumerate()
        {
            s.index = k;
        }
        self.dropped.retain(|n| n != name);
        let mut doc: toml_edit::DocumentMut = self.doc.parse().expect("the session's own text");
        if let Some(objects) = doc
            .get_mut("object")
            .and_then(|o| o.as_array_of_tables_mut())
        {
            objects.retain(|t| t.get("name").and_then(|n| n.as_str()) != Some(name));
        }
        self.doc = doc.to_string();
        Ok(())
    }

    /// The scene as it stands, as a scene file: the file's text with the `--set` overrides
    /// written in, the flows as the sliders stand (a supply's schedule replaced by the
    /// slider's constant flow) and the dropped objects, each appearing at its time.
    pub fn scene_text(&self) -> String {
        let mut doc: toml_edit::DocumentMut = self.doc.parse().expect("the session's own text");
        for c in &self.flows {
            if c.lpm == c.nominal_lpm {
                continue;
            }
            let (array, i) = match c.target {
                FlowTarget::Supply(s) => ("supply", s),
                FlowTarget::Actuator(i) => ("actuator", i),
            };
            if let Some(t) = doc
                .get_mut(array)
                .and_then(|a| a.as_array_of_tables_mut())
                .and_then(|a| a.get_mut(i))
            {
                t.remove("schedule");
                t["flow_lpm"] = toml_edit::value(c.lpm);
            }
        }
        if self.overlays_changed {
            let names: toml_edit::Array = self
                .scene
                .render
                .overlays
                .iter()
                .map(|o| o.name())
                .collect();
            if let Some(r) = doc
                .entry("render")
                .or_insert(toml_edit::table())
                .as_table_like_mut()
            {
                r.insert("overlays", toml_edit::value(names));
            }
        }
        format!(
            "# Saved by `jetflex view` from {} at t = {:.3} s: the flows as the sliders stood, the\n# objects dropped (each appears at its spawn_at_s). `jetflex run` reproduces the session\n# where no flow moved after t = 0 and nothing was pulled.\n{}",
            self.path.display(),
            self.time(),
            doc
        )
    }

    /// Writes [`Self::scene_text`] beside the scene file (its relative paths stay right) under
    /// a name no file has, `<scene>_saved_NNN.toml`, after checking it loads; its path.
    pub fn save_as(&self) -> Result<PathBuf> {
        let dir = self
            .path
            .parent()
            .map(|d| {
                if d.as_os_str().is_empty() {
                    std::path::Path::new(".")
                } else {
                    d
                }
            })
            .unwrap_or(std::path::Path::new("."));
        let path = (1..)
            .map(|k| dir.join(format!("{}_saved_{k:03}.toml", self.scene.name)))
            .find(|p| !p.exists())
            .expect("some number names no file");
        let text = self.scene_text();
        Scene::parse(&path, &text, &Overrides::default())?;
        crate::output::write_atomic(&path, text.as_bytes())?;
        Ok(path)
    }

    /// The state now, for the rewind ring.
    pub fn state(&self) -> LiveState {
        LiveState {
            snap: self.sim.snapshot(),
            flows: self.flows.clone(),
            solids: self.scene.solids.clone(),
            doc: self.doc.clone(),
            dropped: self.dropped.clone(),
            failed: self.failed.clone(),
        }
    }

    /// Goes back to `s`: the simulation, the sliders, the dropped objects; a pull is let go.
    pub fn restore(&mut self, s: &LiveState) {
        self.sim.restore(&s.snap);
        self.flows = s.flows.clone();
        self.scene.solids = s.solids.clone();
        self.doc = s.doc.clone();
        self.dropped = s.dropped.clone();
        self.failed = s.failed.clone();
        if self.failed.is_none() {
            self.failure = None;
        }
    }

    /// The frame `s` shows, drawn as [`Self::frame`] draws the state now (the trail up to its
    /// time), without going back to it.
    pub fn frame_at(&self, s: &LiveState) -> (crate::frame::Frame, crate::frame::Camera) {
        let peek = self.sim.peek(&s.snap);
        let path = self.sim.first_solid_path();
        let k = ((s.time() / self.dt()).round() as usize + 1).min(path.len());
        self.frame_of(&peek, &path[..k])
    }
}

/// `--trace`'s error when the file exists: nothing of the user's is replaced.
pub fn check_trace_path(path: &std::path::Path) -> Result<()> {
    if path.exists() {
        return Err(Error::BadArgument {
            arg: "--trace",
            message: format!(
                "{} exists: give a new file name (jetflex replaces no file it cannot prove it wrote)",
                path.display()
            ),
        });
    }
    Ok(())
}
