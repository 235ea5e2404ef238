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
//! A group is decided by the scene alone, never by the number of threads, so the output does not
//! depend on how the groups are scheduled.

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
            ground: scene.ground.is_some(),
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
        if let Some(g) = scene.ground {
            w.ground |= reach.lowest() < g.y + MARGIN;
        }
    }
    for w in &mut worlds {
        w.colliders = w.ground || w.actuators.len() > 1;
    }
    worlds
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
