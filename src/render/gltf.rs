//! The renderer's scene as a binary glTF 2.0 file (`.glb`), for Blender, three.js,
//! `<model-viewer>` and every other program that reads glTF.
//!
//! What a run's frames hold, as the renderer draws them, in one file:
//! - one node per actuator segment (the body's rounded section over that segment, flat ends),
//!   per base block, per free body or object (box, capsule, sphere), with the renderer's colours
//!   as PBR materials (metallic 0, roughness 0.6);
//! - the ground (a square under the camera, as far as the renderer's fog lets it be seen) and
//!   every piece of terrain, static;
//! - two plume nodes per actuator (the open channel's jet and the closed channel's), a unit cone
//!   along +x scaled to the jet's length and radius, translucent and fading towards its open end
//!   (`COLOR_0`'s alpha) as the renderer's plume does; a plume that is off is scaled to zero;
//! - the scene's camera, perspective or orthographic, at the image's aspect;
//! - one animation, `motion`: every node that moves gets a translation and a rotation channel
//!   sampled at the frames' times (simulated seconds from the first frame), linear; a plume's
//!   scale steps (it goes on, off and changes size with the switch), and while it is off it
//!   holds its last pose.
//!
//! Units are metres, Y up, right-handed, as glTF specifies and as jetflex's world is. The JSON
//! is written by `gltf-json` (serde) and the container by `gltf`'s [`gltf::binary::Glb`]; the
//! same frames give the same bytes.

use std::borrow::Cow;
use std::collections::BTreeMap;

use glam::{Quat, Vec3};
use gltf_json as json;
use json::validation::Checked::Valid;
use json::validation::USize64;

use super::error::RenderError;
use super::look::{
    BASE_SRGB, BODY_SRGB, GROUND_FADE_END, JET_OPACITY, JET_SRGB, SOLID_BODY_SRGB,
    SOLID_OBJECT_SRGB, Theme, linear3,
};
use super::mesh::{self, BodyLook, BodyScratch, MeshData};
use super::terrain;
use crate::frame::{
    Camera, Cuboid, Frame, JetView, Projection, SolidRole, SolidShape, TerrainKind,
};

/// What the export needs of the render settings: the image's aspect (for the camera) and the
/// theme (for the ground's and obstacles' colours).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GltfLook {
    /// Image width / height, > 0.
    pub aspect: f32,
    /// Colour scheme.
    pub theme: Theme,
}

/// The bytes of a `.glb` of `frames`, each seen by the camera beside it (a following camera
/// moves), named `name` in the file. All frames must show the same things (the same actuators
/// with the same segments, the same bases and solids) as one run's frames do.
///
/// # Errors
///
/// [`RenderError::BadFrame`] when there are no frames, when a later frame shows other things than
/// the first, when a pose is not finite, or when the times do not increase;
/// [`RenderError::BadCamera`] for a camera the renderer would refuse.
pub fn glb(frames: &[(Frame, Camera)], look: GltfLook, name: &str) -> Result<Vec<u8>, RenderError> {
    let Some((first, _)) = frames.first() else {
        return Err(bad("a glTF export needs at least one frame".into()));
    };
    check_frames(frames)?;
    let mut b = Builder::default();
    let mut mats = Materials::new(look.theme);
    let mut nodes = Vec::new();
    // Static: the ground and the terrain.
    if let Some(y) = first.ground_y {
        let cam = &frames[0].1;
        let view = cam.checked_distance()?;
        let half = match cam.projection {
            Projection::Orthographic { height } => height.max(view),
            Projection::Perspective => view,
        } * GROUND_FADE_END;
        let mut m = MeshData::default();
        mesh::push_ground(
            &mut m,
            Vec3::new(cam.target.x, y, cam.target.z),
            half,
            [1.0; 4],
        );
        let mat = mats.get(&mut b, Paint::Ground);
        let mesh = b.mesh("ground", &m, mat);
        nodes.push(b.node("ground", Some(mesh), &Pose::IDENTITY));
    }
    if let Some(t) = &first.terrain {
        let colors = terrain::TerrainColors {
            ground: [1.0; 3],
            obstacle: [1.0; 3],
        };
        for (k, piece) in t.pieces.iter().enumerate() {
            let one = crate::frame::TerrainView {
                pieces: vec![piece.clone()],
            };
            let m = terrain::build(&one, &colors).mesh;
            if m.indices.is_empty() {
                continue;
            }
            let mat = mats.get(
                &mut b,
                match piece.kind {
                    TerrainKind::Ground => Paint::Ground,
                    TerrainKind::Obstacle => Paint::Obstacle,
                },
            );
            let mesh = b.mesh(&format!("terrain {k}"), &m, mat);
            nodes.push(b.node(&format!("terrain {k}"), Some(mesh), &Pose::IDENTITY));
        }
    }
    // Moving things: each a node whose pose is sampled in every frame.
    let mut tracks: Vec<Track> = Vec::new();
    let mut local = MeshData::default();
    let box_mesh = |b: &mut Builder, local: &mut MeshData, what: &str, half: Vec3, mat| {
        local.clear();
        let c = Cuboid {
            center: Vec3::ZERO,
            rotation: Quat::IDENTITY,
            half_extents: half,
        };
        mesh::push_box(local, &c, [1.0; 4], mesh::KIND_SOLID);
        b.mesh(what, local, mat)
    };
    // A capsule along local x (half_length 0: a sphere), as the renderer draws it.
    let capsule_mesh =
        |b: &mut Builder, local: &mut MeshData, what: &str, radius: f32, half_length: f32, mat| {
            local.clear();
            mesh::push_capsule(
                local,
                Vec3::ZERO,
                Quat::IDENTITY,
                radius,
                half_length,
                [1.0; 4],
            );
            b.mesh(what, local, mat)
        };
    for (i, base) in first.bases.iter().enumerate() {
        let mat = mats.get(&mut b, Paint::Base);
        let mesh = box_mesh(
            &mut b,
            &mut local,
            &format!("base {i}"),
            base.half_extents,
            mat,
        );
        tracks.push(Track::new(
            &mut b,
            &format!("base {i}"),
            mesh,
            frames,
            Step::Linear,
            |f| cuboid_pose(&f.bases[i]),
        ));
    }
    for (s, solid) in first.solids.iter().enumerate() {
        let mat = mats.get(
            &mut b,
            match solid.role {
                SolidRole::Body => Paint::SolidBody,
                SolidRole::Object => Paint::SolidObject,
            },
        );
        let what = format!("solid {s}");
        let mesh = match solid.shape {
            SolidShape::Box { half_extents } => {
                box_mesh(&mut b, &mut local, &what, half_extents, mat)
            }
            SolidShape::Capsule {
                radius,
                half_length,
            } => capsule_mesh(&mut b, &mut local, &what, radius, half_length, mat),
            SolidShape::Sphere { radius } => {
                capsule_mesh(&mut b, &mut local, &what, radius, 0.0, mat)
            }
        };
        tracks.push(Track::new(&mut b, &what, mesh, frames, Step::Linear, |f| {
            let v = &f.solids[s];
            Pose::new(v.center, v.rotation, Vec3::ONE)
        }));
    }
    let mut scratch = BodyScratch::default();
    let plume = {
        unit_plume(&mut local);
        let mat = mats.get(&mut b, Paint::Jet);
        b.mesh("plume", &local, mat)
    };
    for (a, act) in first.actuators.iter().enumerate() {
        // One mesh per distinct segment size (a chain's segments share one).
        let mut by_size: Vec<([u32; 3], json::Index<json::Mesh>)> = Vec::new();
        for (j, seg) in act.segments.iter().enumerate() {
            let key = seg.half_extents.to_array().map(f32::to_bits);
            let mesh = match by_size.iter().find(|(k, _)| *k == key) {
                Some(&(_, m)) => m,
                None => {
                    local.clear();
                    let c = Cuboid {
                        center: Vec3::ZERO,
                        rotation: Quat::IDENTITY,
                        half_extents: seg.half_extents,
                    };
                    let body = BodyLook {
                        color: [1.0; 3],
                        tint_side: None,
                        tint_color: [1.0; 3],
                    };
                    mesh::push_body(&mut local, &mut scratch, &[c], &body);
                    let mat = mats.get(&mut b, Paint::Body(a));
                    let m = b.mesh(&format!("actuator {a} segment"), &local, mat);
                    by_size.push((key, m));
                    m
                }
            };
            tracks.push(Track::new(
                &mut b,
                &format!("actuator {a} segment {j}"),
                mesh,
                frames,
                Step::Linear,
                |f| cuboid_pose(&f.actuators[a].segments[j]),
            ));
        }
        for (what, counter) in [("jet", false), ("counter jet", true)] {
            tracks.push(Track::new(
                &mut b,
                &format!("actuator {a} {what}"),
                plume,
                frames,
                Step::Plume,
                |f| {
                    let v = &f.actuators[a];
                    plume_pose(if counter { v.counter_jet } else { v.jet })
                },
            ));
        }
    }
    let camera = b.camera(&frames[0].1, look.aspect)?;
    let camera_track = Track::camera(&mut b, camera, frames)?;
    nodes.extend(tracks.iter().map(|t| t.node));
    nodes.push(camera_track.node);
    tracks.push(camera_track);
    b.animation(&tracks, frames);
    b.finish(name, nodes)
}

/// What every `.glb` jetflex writes says in its `asset.generator`, before its version.
const GENERATOR: &str = "jetflex";

/// Whether `bytes` are a `.glb` jetflex wrote: a binary glTF whose `asset.generator` is
/// jetflex's.
pub fn is_ours(bytes: &[u8]) -> bool {
    gltf::binary::Glb::from_slice(bytes)
        .ok()
        .and_then(|glb| json::Root::from_slice(&glb.json).ok())
        .and_then(|root| root.asset.generator)
        .is_some_and(|g| g.split(' ').next() == Some(GENERATOR))
}

/// Rings along the exported plume: enough for its alpha to follow the renderer's fade.
const PLUME_RINGS: u32 = 8;

/// The renderer's plume (the cone of [`mesh::push_plume`]) along +x, length 1 and open-end
/// radius 1, with [`PLUME_RINGS`] rings instead of its two, so that a per-vertex alpha can follow
/// the fade the plume shader computes per pixel, (1 − along)^1.4.
fn unit_plume(m: &mut MeshData) {
    m.clear();
    let r0 = mesh::PLUME_NOZZLE;
    let slices = mesh::CONE_SLICES;
    for ring in 0..=PLUME_RINGS {
        let along = ring as f32 / PLUME_RINGS as f32;
        let r = r0 + (1.0 - r0) * along;
        for i in 0..=slices {
            let theta = std::f32::consts::TAU * (i % slices) as f32 / slices as f32;
            let radial = Vec3::new(0.0, theta.cos(), theta.sin());
            let normal = (radial - Vec3::X * (1.0 - r0)).normalize();
            m.vertices.push(mesh::Vertex {
                position: (Vec3::X * along + radial * r).to_array(),
                normal: normal.to_array(),
                color: [1.0; 4],
                extra: [mesh::KIND_JET, along, 0.0, 0.0],
            });
        }
    }
    let row = slices + 1;
    for ring in 0..PLUME_RINGS {
        for i in 0..slices {
            let (a, b) = (ring * row + i, ring * row + i + 1);
            let (c, d) = (a + row, b + row);
            m.indices.extend_from_slice(&[a, b, d, a, d, c]);
        }
    }
}

fn bad(reason: String) -> RenderError {
    RenderError::BadFrame { reason }
}

/// Every frame shows what the first does, with finite poses and increasing times.
fn check_frames(frames: &[(Frame, Camera)]) -> Result<(), RenderError> {
    let (first, _) = &frames[0];
    let shape = |f: &Frame| {
        (
            f.bases.len(),
            f.solids.iter().map(|s| s.role).collect::<Vec<_>>(),
            f.actuators
                .iter()
                .map(|a| a.segments.len())
                .collect::<Vec<_>>(),
            f.ground_y.is_some(),
        )
    };
    let want = shape(first);
    let mut last = f32::NEG_INFINITY;
    for (k, (f, _)) in frames.iter().enumerate() {
        if shape(f) != want {
            return Err(bad(format!(
                "frame {k} (t = {} s) shows other bases, solids or segments than frame 0: a glTF animation moves one set of nodes",
                f.time
            )));
        }
        if !(f.time.is_finite() && f.time > last) {
            return Err(bad(format!(
                "frame {k}'s time {} s does not follow {last} s: frames must be in increasing time",
                f.time
            )));
        }
        last = f.time;
        let finite = |c: &Cuboid| c.center.is_finite() && c.rotation.is_finite();
        let poses_finite = f.bases.iter().all(finite)
            && f.actuators.iter().all(|a| a.segments.iter().all(finite))
            && f.solids
                .iter()
                .all(|s| s.center.is_finite() && s.rotation.is_finite());
        if !poses_finite {
            return Err(bad(format!(
                "frame {k} (t = {} s) has a pose that is not finite: the simulation probably diverged",
                f.time
            )));
        }
    }
    Ok(())
}

/// A node's translation, rotation (unit) and scale.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Pose {
    t: Vec3,
    r: Quat,
    s: Vec3,
}

impl Pose {
    const IDENTITY: Pose = Pose {
        t: Vec3::ZERO,
        r: Quat::IDENTITY,
        s: Vec3::ONE,
    };

    fn new(t: Vec3, r: Quat, s: Vec3) -> Pose {
        Pose {
            t,
            r: r.normalize(),
            s,
        }
    }
}

fn cuboid_pose(c: &Cuboid) -> Pose {
    Pose::new(c.center, c.rotation, Vec3::ONE)
}

/// The unit plume (along +x, length 1, open-end radius 1) placed on `jet`; scaled to nothing
/// when there is none.
fn plume_pose(jet: Option<JetView>) -> Pose {
    match jet {
        Some(j) if j.direction.is_finite() && j.direction.length_squared() > 0.0 => Pose::new(
            j.origin,
            Quat::from_rotation_arc(Vec3::X, j.direction.normalize()),
            Vec3::new(j.length, j.radius, j.radius),
        ),
        _ => Pose {
            s: Vec3::ZERO,
            ..Pose::IDENTITY
        },
    }
}

/// The camera's node pose: glTF's camera looks down its local −z with +y up.
fn camera_pose(c: &Camera) -> Pose {
    let view = glam::camera::rh::view::look_at_mat4(c.position, c.target, c.up);
    let (_, r, t) = view.inverse().to_scale_rotation_translation();
    Pose::new(t, r, Vec3::ONE)
}

/// How a track's node is animated.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Step {
    /// Translation, rotation and scale interpolated linearly between the samples.
    Linear,
    /// A plume: translation and rotation linear (it follows the tip), its scale stepped (it
    /// goes on and off, and changes size, with the switch). While it is off (scale 0) it stays
    /// where it was last on, or where it next comes on, so that it never slides in from the
    /// origin.
    Plume,
}

/// One node and its poses over the frames (`None` when it never moves).
struct Track {
    node: json::Index<json::Node>,
    poses: Option<Vec<Pose>>,
    interpolation: Step,
}

impl Track {
    fn new(
        b: &mut Builder,
        name: &str,
        mesh: json::Index<json::Mesh>,
        frames: &[(Frame, Camera)],
        interpolation: Step,
        pose: impl Fn(&Frame) -> Pose,
    ) -> Track {
        let mut poses: Vec<Pose> = frames.iter().map(|(f, _)| pose(f)).collect();
        if interpolation == Step::Plume {
            hold_where_hidden(&mut poses);
        }
        continuous(&mut poses);
        let node = b.node(name, Some(mesh), &poses[0]);
        Track {
            node,
            poses: poses.iter().any(|p| *p != poses[0]).then_some(poses),
            interpolation,
        }
    }

    fn camera(
        b: &mut Builder,
        camera: json::Index<json::camera::Camera>,
        frames: &[(Frame, Camera)],
    ) -> Result<Track, RenderError> {
        let mut poses = Vec::with_capacity(frames.len());
        for (_, c) in frames {
            c.checked_distance()?;
            poses.push(camera_pose(c));
        }
        continuous(&mut poses);
        let node = b.push_node(json::Node {
            camera: Some(camera),
            name: Some("camera".into()),
            ..pose_node(&poses[0])
        });
        Ok(Track {
            node,
            poses: poses.iter().any(|p| *p != poses[0]).then_some(poses),
            interpolation: Step::Linear,
        })
    }
}

/// Each pose scaled to nothing takes the translation and rotation of the last one before it that
/// is shown, or, before the first shown, of that one.
fn hold_where_hidden(poses: &mut [Pose]) {
    let shown = |p: &Pose| p.s != Vec3::ZERO;
    let Some(first) = poses.iter().position(shown) else {
        return;
    };
    let mut last = poses[first];
    for p in poses.iter_mut() {
        if shown(p) {
            last = *p;
        } else {
            (p.t, p.r) = (last.t, last.r);
        }
    }
}

/// Each rotation on the same side as the one before it, so that interpolation turns the short
/// way.
fn continuous(poses: &mut [Pose]) {
    for k in 1..poses.len() {
        if poses[k].r.dot(poses[k - 1].r) < 0.0 {
            poses[k].r = -poses[k].r;
        }
    }
}

fn pose_node(p: &Pose) -> json::Node {
    json::Node {
        translation: (p.t != Vec3::ZERO).then(|| p.t.to_array()),
        rotation: (p.r != Quat::IDENTITY).then(|| json::scene::UnitQuaternion(p.r.to_array())),
        scale: (p.s != Vec3::ONE).then(|| p.s.to_array()),
        ..Default::default()
    }
}

/// A material of the file: one of the renderer's colours.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Paint {
    Base,
    Body(usize),
    SolidBody,
    SolidObject,
    Jet,
    Ground,
    Obstacle,
}

/// The file's materials, each made the first time a mesh uses it (an unused one would be an
/// unused object to the validator): the renderer's colours, linear, as PBR factors.
struct Materials {
    theme: Theme,
    made: Vec<(Paint, json::Index<json::Material>)>,
}

impl Materials {
    fn new(theme: Theme) -> Materials {
        Materials {
            theme,
            made: Vec::new(),
        }
    }

    fn get(&mut self, b: &mut Builder, paint: Paint) -> json::Index<json::Material> {
        // The actuators alternate two colours, as the renderer's do.
        let paint = match paint {
            Paint::Body(a) => Paint::Body(a % 2),
            p => p,
        };
        if let Some(&(_, m)) = self.made.iter().find(|(p, _)| *p == paint) {
            return m;
        }
        let look = self.theme.look();
        let (name, srgb, alpha) = match paint {
            Paint::Base => ("base", BASE_SRGB, 1.0),
            Paint::Body(0) => ("actuator (orange)", BODY_SRGB[0], 1.0),
            Paint::Body(_) => ("actuator (teal)", BODY_SRGB[1], 1.0),
            Paint::SolidBody => ("body", SOLID_BODY_SRGB, 1.0),
            Paint::SolidObject => ("object", SOLID_OBJECT_SRGB, 1.0),
            Paint::Jet => ("jet", JET_SRGB, JET_OPACITY),
            Paint::Ground => ("ground", look.ground, 1.0),
            Paint::Obstacle => ("obstacle", look.obstacle, 1.0),
        };
        let c = linear3(srgb);
        let m = b.root.push(json::Material {
            name: Some(name.into()),
            alpha_mode: Valid(if alpha < 1.0 {
                json::material::AlphaMode::Blend
            } else {
                json::material::AlphaMode::Opaque
            }),
            double_sided: alpha < 1.0,
            pbr_metallic_roughness: json::material::PbrMetallicRoughness {
                base_color_factor: json::material::PbrBaseColorFactor([c[0], c[1], c[2], alpha]),
                metallic_factor: json::material::StrengthFactor(0.0),
                roughness_factor: json::material::StrengthFactor(0.6),
                ..Default::default()
            },
            ..Default::default()
        });
        self.made.push((paint, m));
        m
    }
}

/// The glTF document and its one binary buffer, filled as things are added.
#[derive(Default)]
struct Builder {
    root: json::Root,
    bin: Vec<u8>,
}

impl Builder {
    /// A buffer view of `bytes` (padded to 4 bytes), for `target` or animation data (`None`).
    fn view(
        &mut self,
        bytes: &[u8],
        target: Option<json::buffer::Target>,
    ) -> json::Index<json::buffer::View> {
        let offset = self.bin.len();
        self.bin.extend_from_slice(bytes);
        while self.bin.len() % 4 != 0 {
            self.bin.push(0);
        }
        self.root.push(json::buffer::View {
            buffer: json::Index::new(0),
            byte_length: USize64::from(bytes.len()),
            byte_offset: Some(USize64::from(offset)),
            byte_stride: None,
            extensions: Default::default(),
            extras: Default::default(),
            name: None,
            target: target.map(Valid),
        })
    }

    /// An accessor of `count` f32 elements of `type_` (flattened in `values`), with bounds
    /// when `bounds`.
    fn floats(
        &mut self,
        values: &[f32],
        type_: json::accessor::Type,
        target: Option<json::buffer::Target>,
        bounds: bool,
    ) -> json::Index<json::Accessor> {
        let width = type_.multiplicity();
        let count = values.len() / width;
        let (min, max) = if bounds {
            let mut lo = vec![f32::INFINITY; width];
            let mut hi = vec![f32::NEG_INFINITY; width];
            for v in values.chunks(width) {
                for c in 0..width {
                    lo[c] = lo[c].min(v[c]);
                    hi[c] = hi[c].max(v[c]);
                }
            }
            (Some(json::Value::from(lo)), Some(json::Value::from(hi)))
        } else {
            (None, None)
        };
        let view = self.view(bytemuck::cast_slice(values), target);
        self.root.push(json::Accessor {
            buffer_view: Some(view),
            byte_offset: None,
            count: USize64::from(count),
            component_type: Valid(json::accessor::GenericComponentType(
                json::accessor::ComponentType::F32,
            )),
            extensions: Default::default(),
            extras: Default::default(),
            type_: Valid(type_),
            min,
            max,
            name: None,
            normalized: false,
            sparse: None,
        })
    }

    /// A mesh of one indexed triangle primitive: `m`'s positions and normals.
    fn mesh(
        &mut self,
        name: &str,
        m: &MeshData,
        material: json::Index<json::Material>,
    ) -> json::Index<json::Mesh> {
        use json::accessor::Type;
        use json::buffer::Target;
        let positions: Vec<f32> = m.vertices.iter().flat_map(|v| v.position).collect();
        let normals: Vec<f32> = m
            .vertices
            .iter()
            .flat_map(|v| Vec3::from(v.normal).normalize_or(Vec3::Y).to_array())
            .collect();
        let positions = self.floats(&positions, Type::Vec3, Some(Target::ArrayBuffer), true);
        let normals = self.floats(&normals, Type::Vec3, Some(Target::ArrayBuffer), false);
        let fades = m.vertices.iter().all(|v| v.extra[0] == mesh::KIND_JET);
        let colors = fades.then(|| {
            let c: Vec<f32> = m
                .vertices
                .iter()
                .flat_map(|v| [1.0, 1.0, 1.0, (1.0 - v.extra[1].clamp(0.0, 1.0)).powf(1.4)])
                .collect();
            self.floats(&c, Type::Vec4, Some(Target::ArrayBuffer), false)
        });
        let view = self.view(
            bytemuck::cast_slice(&m.indices),
            Some(Target::ElementArrayBuffer),
        );
        let indices = self.root.push(json::Accessor {
            buffer_view: Some(view),
            byte_offset: None,
            count: USize64::from(m.indices.len()),
            component_type: Valid(json::accessor::GenericComponentType(
                json::accessor::ComponentType::U32,
            )),
            extensions: Default::default(),
            extras: Default::default(),
            type_: Valid(Type::Scalar),
            min: None,
            max: None,
            name: None,
            normalized: false,
            sparse: None,
        });
        let mut attributes = BTreeMap::new();
        attributes.insert(Valid(json::mesh::Semantic::Positions), positions);
        attributes.insert(Valid(json::mesh::Semantic::Normals), normals);
        if let Some(c) = colors {
            attributes.insert(Valid(json::mesh::Semantic::Colors(0)), c);
        }
        self.root.push(json::Mesh {
            extensions: Default::default(),
            extras: Default::default(),
            name: Some(name.into()),
            primitives: vec![json::mesh::Primitive {
                attributes,
                extensions: Default::default(),
                extras: Default::default(),
                indices: Some(indices),
                material: Some(material),
                mode: Valid(json::mesh::Mode::Triangles),
                targets: None,
            }],
            weights: None,
        })
    }

    fn push_node(&mut self, node: json::Node) -> json::Index<json::Node> {
        self.root.push(node)
    }

    fn node(
        &mut self,
        name: &str,
        mesh: Option<json::Index<json::Mesh>>,
        pose: &Pose,
    ) -> json::Index<json::Node> {
        self.push_node(json::Node {
            mesh,
            name: Some(name.into()),
            ..pose_node(pose)
        })
    }

    /// The scene's camera: the renderer's projection at `aspect`, its clip planes at 1/100 and
    /// 100 times the viewing distance as the renderer's.
    fn camera(
        &mut self,
        c: &Camera,
        aspect: f32,
    ) -> Result<json::Index<json::camera::Camera>, RenderError> {
        let d = c.checked_distance()?;
        let (znear, zfar) = (0.01 * d, 100.0 * d);
        let (type_, perspective, orthographic) = match c.projection {
            Projection::Perspective => (
                json::camera::Type::Perspective,
                Some(json::camera::Perspective {
                    aspect_ratio: Some(aspect),
                    yfov: c.fov_deg.to_radians(),
                    zfar: Some(zfar),
                    znear,
                    extensions: Default::default(),
                    extras: Default::default(),
                }),
                None,
            ),
            Projection::Orthographic { height } => (
                json::camera::Type::Orthographic,
                None,
                Some(json::camera::Orthographic {
                    xmag: 0.5 * height * aspect,
                    ymag: 0.5 * height,
                    zfar,
                    znear,
                    extensions: Default::default(),
                    extras: Default::default(),
                }),
            ),
        };
        Ok(self.root.push(json::camera::Camera {
            name: Some("camera".into()),
            orthographic,
            perspective,
            type_: Valid(type_),
            extensions: Default::default(),
            extras: Default::default(),
        }))
    }

    /// The animation `motion`: a translation and a rotation channel for each track that moves
    /// (and a scale channel where the scale changes), over the frames' times.
    fn animation(&mut self, tracks: &[Track], frames: &[(Frame, Camera)]) {
        use json::accessor::Type;
        if frames.len() < 2 || tracks.iter().all(|t| t.poses.is_none()) {
            return;
        }
        let t0 = frames[0].0.time;
        let times: Vec<f32> = frames.iter().map(|(f, _)| f.time - t0).collect();
        let input = self.floats(&times, Type::Scalar, None, true);
        let mut channels = Vec::new();
        let mut samplers = Vec::new();
        for track in tracks {
            let Some(poses) = &track.poses else { continue };
            let mut channel = |b: &mut Builder, path, values: Vec<f32>, type_, step: bool| {
                let output = b.floats(&values, type_, None, false);
                let interpolation = if step {
                    json::animation::Interpolation::Step
                } else {
                    json::animation::Interpolation::Linear
                };
                let sampler = json::Index::push(
                    &mut samplers,
                    json::animation::Sampler {
                        input,
                        interpolation: Valid(interpolation),
                        output,
                        extensions: Default::default(),
                        extras: Default::default(),
                    },
                );
                channels.push(json::animation::Channel {
                    sampler,
                    target: json::animation::Target {
                        node: track.node,
                        path: Valid(path),
                        extensions: Default::default(),
                        extras: Default::default(),
                    },
                    extensions: Default::default(),
                    extras: Default::default(),
                });
            };
            use json::animation::Property;
            let t = poses.iter().flat_map(|p| p.t.to_array()).collect();
            channel(self, Property::Translation, t, Type::Vec3, false);
            let r = poses.iter().flat_map(|p| p.r.to_array()).collect();
            channel(self, Property::Rotation, r, Type::Vec4, false);
            if poses.iter().any(|p| p.s != poses[0].s) {
                let s = poses.iter().flat_map(|p| p.s.to_array()).collect();
                let step = track.interpolation == Step::Plume;
                channel(self, Property::Scale, s, Type::Vec3, step);
            }
        }
        self.root.push(json::Animation {
            name: Some("motion".into()),
            channels,
            samplers,
            extensions: Default::default(),
            extras: Default::default(),
        });
    }

    /// The `.glb`'s bytes: the scene of `nodes`, the one buffer, the JSON.
    fn finish(
        mut self,
        name: &str,
        nodes: Vec<json::Index<json::Node>>,
    ) -> Result<Vec<u8>, RenderError> {
        self.root.asset.generator = Some(format!("{GENERATOR} {}", env!("CARGO_PKG_VERSION")));
        self.root.push(json::Buffer {
            byte_length: USize64::from(self.bin.len()),
            extensions: Default::default(),
            extras: Default::default(),
            name: None,
            uri: None,
        });
        let scene = self.root.push(json::Scene {
            extensions: Default::default(),
            extras: Default::default(),
            name: Some(name.into()),
            nodes,
        });
        self.root.scene = Some(scene);
        let encode = |message: String| RenderError::Gpu {
            action: "encoding the glTF".into(),
            message,
        };
        let json_bytes = json::serialize::to_vec(&self.root).map_err(|e| encode(e.to_string()))?;
        let pad = |n: usize| (n + 3) & !3;
        let length = 12 + 8 + pad(json_bytes.len()) + 8 + pad(self.bin.len());
        let glb = gltf::binary::Glb {
            header: gltf::binary::Header {
                magic: *b"glTF",
                version: 2,
                length: u32::try_from(length)
                    .map_err(|_| encode(format!("{length} bytes is more than a .glb can hold (4 GiB): export fewer frames (--export-rate)")))?,
            },
            json: Cow::Owned(json_bytes),
            bin: Some(Cow::Owned(self.bin)),
        };
        glb.to_vec().map_err(|e| encode(e.to_string()))
    }
}
