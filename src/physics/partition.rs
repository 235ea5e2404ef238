//! Which parts of a scene can touch: the scene's actuators split into groups that can be stepped
//! in separate Rapier worlds, because nothing in one group can ever reach anything in another.
//!
//! An actuator on a fixed base bends in its own plane (its joints all turn about the bending
//! normal), so every point of it stays inside a flat cylinder: centred on the pivot, axis the
//! normal, radius l + t/2 (the centre line never gets farther than l from the pivot, the section
//! adds t/2) and half-height w/2. Two actuators can touch only if their cylinders, or one's
//! cylinder and the other's base block, overlap; one reaches the ground only if its cylinder does.
//! Overlap is ruled out by a separating axis (the two normals and the line between the centres)
//! with a margin of twice Rapier's speculative-contact distance. Free bodies and loose objects can
//! go anywhere, so a scene with any puts everything into one world.
//!
//! Which parts can touch is decided by the scene alone. The groups that are a lone actuator
//! with no colliders (it can reach nothing) are then packed, in scene order, into as many worlds
//! as there are threads ([`pack`]): a Rapier world's per-step bookkeeping (islands, solver set-up,
//! the pipeline's passes) is paid once for all its chains rather than once per chain (12% of the
//! CPU time of twelve 10-segment chains). Rapier steps each multibody of a world from its own bodies
//! only (no contacts without colliders, no joint between them), so an actuator's trajectory is
//! the same bits whichever chains share its world, and the output does not depend on the number
//! of threads (`tests/parallel.rs`).

use glam::DVec3;

use crate::frame::base_cuboid;
use crate::scene::{ActuatorSpec, Scene};

/// Gap (m) below which two parts are taken as able to touch: twice the speculative-contact
/// distance of the Rapier worlds ([`super::sim`]), within which Rapier starts making contacts.
const MARGIN: f64 = 2.0 * 0.001;

/// One Rapier world's share of the scene.
#[derive(Clone, Debug, PartialEq, Eq)]
pub(crate) struct WorldSpec {
    /// Its actuators, indices into the scene's, increasing.
    pub actuators: Vec<usize>,
    /// Its free bodies and objects (all of the scene's, or none).
    pub solids: bool,
    /// It has the ground (some actuator of it can reach the ground, or it has the solids).
    pub ground: bool,
    /// Its parts can touch something, so they need colliders; false for a lone actuator that
    /// can reach nothing (it cannot touch its own base: the multibody has self-contacts off).
    pub colliders: bool,
}

/// The scene's worlds, in order of their first actuator.
pub(crate) fn partition(scene: &Scene) -> Vec<WorldSpec> {
    let n = scene.actuators.len();
    if !scene.solids.is_empty() {
        return vec![WorldSpec {
            actuators: (0..n).collect(),
            solids: true,
            ground: scene.ground.is_some() || !scene.terrain.is_empty(),
            colliders: true,
        }];
    }
    let reach: Vec<Reach> = scene.actuators.iter().map(Reach::of).collect();
    // Union-find over pairs that may touch.
    let mut root: Vec<usize> = (0..n).collect();
    fn find(root: &mut [usize], mut i: usize) -> usize {
        while root[i] != i {
            root[i] = root[root[i]];
            i = root[i];
        }
        i
    }
    for i in 0..n {
        for j in i + 1..n {
            if reach[i].may_touch(&reach[j]) {
                let (a, b) = (find(&mut root, i), find(&mut root, j));
                root[a.max(b)] = a.min(b);
            }
        }
    }
    let mut worlds: Vec<WorldSpec> = Vec::new();
    let mut world_of_root = vec![usize::MAX; n];
    for (i, reach) in reach.iter().enumerate() {
        let r = find(&mut root, i);
        if world_of_root[r] == usize::MAX {
            world_of_root[r] = worlds.len();
            worlds.push(WorldSpec {
                actuators: Vec::new(),
                solids: false,
                ground: false,
                colliders: false,
            });
        }
        let w = &mut worlds[world_of_root[r]];
        w.actuators.push(i);
        // A tilted ground or terrain may rise anywhere: every world has it.
        w.ground |= !scene.terrain.is_empty()
            || scene
                .ground
                .is_some_and(|g| g.slope != 0.0 || reach.lowest() < g.y + MARGIN);
    }
    for w in &mut worlds {
        w.colliders = w.ground || w.actuators.len() > 1;
    }
    worlds
}

/// Whether a world is a lone actuator that can touch nothing: one that [`pack`] may put
/// together with others of its kind. [`partition`] gives colliders to every world with the
/// ground, the solids or more than one actuator, so that is a world without colliders.
fn isolated(w: &WorldSpec) -> bool {
    !w.colliders
}

/// Packs the isolated worlds of `worlds` (see [`isolated`]) into at most `bins` worlds, each a
/// run of consecutive isolated actuators in scene order, of about equal cost (N² for N segments:
/// Rapier's mass matrix of a chain has N² entries, each a sum over the links): an
/// actuator goes to the bin its cost's midpoint falls in, of `bins` equal shares of the total.
/// The other worlds are kept as they are. The result is in order of each world's first
/// actuator, as [`partition`]'s is.
pub(crate) fn pack(worlds: Vec<WorldSpec>, scene: &Scene, bins: usize) -> Vec<WorldSpec> {
    let (lone, mut out): (Vec<WorldSpec>, Vec<WorldSpec>) = worlds.into_iter().partition(isolated);
    let cost = |w: &WorldSpec| scene.actuators[w.actuators[0]].segments.max(1).pow(2);
    let total: usize = lone.iter().map(cost).sum();
    let bins = bins.max(1);
    let mut done = 0;
    let mut packed: Vec<(usize, WorldSpec)> = Vec::new();
    for w in lone {
        let c = cost(&w);
        let bin = (2 * done + c) * bins / (2 * total);
        done += c;
        match packed.last_mut() {
            Some((b, last)) if *b == bin => last.actuators.extend(w.actuators),
            _ => packed.push((bin, w)),
        }
    }
    out.extend(packed.into_iter().map(|(_, w)| w));
    out.sort_by_key(|w| w.actuators[0]);
    out
}

/// Where one actuator on a fixed base can be: its flat cylinder and its base block.
struct Reach {
    pivot: DVec3,
    normal: DVec3,
    radius: f64,
    half_height: f64,
    /// Base block: centre, axes (unit), half extents.
    block: (DVec3, [DVec3; 3], DVec3),
}

impl Reach {
    fn of(a: &ActuatorSpec) -> Self {
        let b = base_cuboid(a);
        let axes =
            [glam::Vec3::X, glam::Vec3::Y, glam::Vec3::Z].map(|e| (b.rotation * e).as_dvec3());
        Self {
            pivot: a.base,
            normal: a.normal,
            radius: a.params.length + 0.5 * a.thickness,
            half_height: 0.5 * a.width,
            block: (b.center.as_dvec3(), axes, b.half_extents.as_dvec3()),
        }
    }

    /// Half-width of the cylinder's projection on unit `u`.
    fn cylinder_extent(&self, u: DVec3) -> f64 {
        let c = self.normal.dot(u).abs().min(1.0);
        self.radius * (1.0 - c * c).sqrt() + self.half_height * c
    }

    /// Half-width of the base block's projection on unit `u`.
    fn block_extent(&self, u: DVec3) -> f64 {
        let (_, axes, h) = &self.block;
        (0..3).map(|k| h[k] * axes[k].dot(u).abs()).sum()
    }

    /// Lowest height (m) the actuator can reach.
    fn lowest(&self) -> f64 {
        self.pivot.y - self.cylinder_extent(DVec3::Y)
    }

    /// Whether the two actuators' moving parts, or one's moving part and the other's base, may
    /// come within [`MARGIN`] of each other. (Two bases are fixed: they never make contacts.)
    fn may_touch(&self, other: &Reach) -> bool {
        let overlap =
            |c1: DVec3, e1: &dyn Fn(DVec3) -> f64, c2: DVec3, e2: &dyn Fn(DVec3) -> f64| {
                let d = c2 - c1;
                let axes = [Some(self.normal), Some(other.normal), d.try_normalize()];
                !axes
                    .into_iter()
                    .flatten()
                    .any(|u| d.dot(u).abs() > e1(u) + e2(u) + MARGIN)
            };
        let cyl_a = |u| self.cylinder_extent(u);
        let cyl_b = |u| other.cylinder_extent(u);
        let block_a = |u| self.block_extent(u);
        let block_b = |u| other.block_extent(u);
        overlap(self.pivot, &cyl_a, other.pivot, &cyl_b)
            || overlap(self.pivot, &cyl_a, other.block.0, &block_b)
            || overlap(self.block.0, &block_a, other.pivot, &cyl_b)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scene::Overrides;

    fn bundled(name: &str) -> Scene {
        let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("scenes")
            .join(name);
        Scene::load(&path, &Overrides::default()).unwrap()
    }

    #[test]
    fn stacked_actuators_in_their_own_planes_are_independent() {
        // array12: bending planes 20 mm apart, sections 10 mm wide, bases 16 mm tall.
        let w = partition(&bundled("array12.toml"));
        assert_eq!(w.len(), 12);
        assert!(
            w.iter()
                .enumerate()
                .all(|(i, w)| w.actuators == [i] && !w.colliders && !w.ground)
        );
    }

    /// The worlds of `pack` as lists of actuators.
    fn packed(worlds: Vec<WorldSpec>, scene: &Scene, bins: usize) -> Vec<Vec<usize>> {
        pack(worlds, scene, bins)
            .into_iter()
            .map(|w| w.actuators)
            .collect()
    }

    #[test]
    fn lone_chains_pack_into_runs_of_equal_cost() {
        let s = bundled("array12.toml"); // twelve 8-segment chains
        let run = |a: usize, b: usize| (a..b).collect::<Vec<_>>();
        assert_eq!(packed(partition(&s), &s, 1), [run(0, 12)]);
        assert_eq!(packed(partition(&s), &s, 2), [run(0, 6), run(6, 12)]);
        assert_eq!(
            packed(partition(&s), &s, 5),
            [run(0, 2), run(2, 5), run(5, 7), run(7, 10), run(10, 12)]
        );
        assert_eq!(packed(partition(&s), &s, 12).len(), 12);
        assert_eq!(
            packed(partition(&s), &s, 40).len(),
            12,
            "a bin per chain at most"
        );
        assert!(
            pack(partition(&s), &s, 3)
                .iter()
                .all(|w| !w.colliders && !w.ground)
        );
        // The cost is N²: one 16-segment chain weighs as much as four of 8.
        let mut s = s;
        s.actuators[0].segments = 16;
        assert_eq!(packed(partition(&s), &s, 2), [run(0, 4), run(4, 12)]);
    }

    #[test]
    fn a_world_without_colliders_is_one_actuator_that_reaches_nothing() {
        // What `isolated` relies on, over every bundled scene and the test scenes here.
        let mut scenes: Vec<Scene> =
            std::fs::read_dir(std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes"))
                .unwrap()
                .map(|e| e.unwrap().path())
                .filter(|p| p.extension().is_some_and(|x| x == "toml"))
                .map(|p| Scene::load(&p, &Overrides::default()).unwrap())
                .collect();
        scenes.extend([
            facing(150.0, false),
            facing(150.0, true),
            facing(200.0, true),
        ]);
        let mut lone = 0;
        for s in &scenes {
            for w in partition(s).iter().filter(|w| !w.colliders) {
                assert!(w.actuators.len() == 1 && !w.ground && !w.solids, "{w:?}");
                lone += 1;
            }
        }
        assert!(lone >= 12, "the scenes hold lone actuators ({lone})");
    }

    #[test]
    fn worlds_that_can_touch_are_not_packed() {
        // Two facing actuators that can meet, then two lone ones; and a rig with solids.
        let mut s = facing(150.0, false);
        for y in [60.0, 100.0] {
            let mut a = s.actuators[0].clone();
            a.base.y = y * 1e-3;
            s.actuators.push(a);
        }
        let w = partition(&s);
        assert_eq!(w.len(), 3);
        let p = pack(w.clone(), &s, 1);
        assert_eq!(p.len(), 2);
        assert_eq!(p[0], w[0], "the pair is kept as it was");
        assert_eq!(p[1].actuators, [2, 3]);
        assert!(!p[1].colliders);
        let c = bundled("conveyor.toml");
        assert_eq!(pack(partition(&c), &c, 1), partition(&c));
    }

    #[test]
    fn solids_put_everything_in_one_world() {
        let s = bundled("conveyor.toml");
        let w = partition(&s);
        assert_eq!(w.len(), 1);
        assert_eq!(w[0].actuators.len(), s.actuators.len());
        assert!(w[0].solids && w[0].ground && w[0].colliders);
    }

    /// Two Model A actuators in one horizontal plane 20 mm up, facing each other with pivots
    /// `apart_mm` apart along x; a ground at y = 0 when `ground`.
    fn facing(apart_mm: f64, ground: bool) -> Scene {
        let g = if ground { "[ground]\n" } else { "" };
        let src = format!(
            "{g}[[actuator]]\npreset = \"A\"\nflow_lpm = 60\nbase_mm = [0, 20, 0]\n\
             [[actuator]]\npreset = \"A\"\nflow_lpm = 60\nbase_mm = [{apart_mm}, 20, 0]\n\
             axis = [-1, 0, 0]\n"
        );
        Scene::parse("pair.toml".as_ref(), &src, &Overrides::default()).unwrap()
    }

    #[test]
    fn actuators_that_can_reach_each_other_share_a_world() {
        // Each reaches 80 mm + 6 mm from its pivot: 150 mm apart they can meet, 200 mm not.
        let w = partition(&facing(150.0, false));
        assert_eq!(w.len(), 1);
        assert_eq!(w[0].actuators, [0, 1]);
        assert!(w[0].colliders && !w[0].ground);
        assert_eq!(partition(&facing(200.0, false)).len(), 2);
    }

    #[test]
    fn an_actuator_within_reach_of_the_ground_gets_it() {
        // Horizontal bending planes 20 mm up: 15 mm clear of the ground.
        let w = partition(&facing(200.0, true));
        assert!(w.iter().all(|w| !w.ground && !w.colliders));
        // A vertical bending plane (bend normal along z) sweeps down through the ground.
        let src = "[ground]\n[[actuator]]\npreset = \"A\"\nflow_lpm = 60\nbase_mm = [0, 20, 0]\nbend_normal = [0, 0, 1]\n";
        let s = Scene::parse("v.toml".as_ref(), src, &Overrides::default()).unwrap();
        let w = partition(&s);
        assert!(w[0].ground && w[0].colliders);
    }
}
