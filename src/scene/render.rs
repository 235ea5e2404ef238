//! The `[render]` table: image size, frame rate and playback, camera, look, overlay and
//! follow, validated into a [`RenderSpec`].

use glam::DVec3;

use super::file::RenderFile;
use super::solid::SolidSpec;
use super::terrain::GroundSpec;
use super::validate::{ActuatorSpec, Checker};
use crate::error::Result;
use crate::frame::{Camera, Projection};
use crate::render::{CameraPreset, RenderSettings, Theme};

/// `[render]`, validated.
#[derive(Clone, Debug, PartialEq)]
pub struct RenderSpec {
    /// Image width (px).
    pub width: u32,
    /// Image height (px).
    pub height: u32,
    /// Frames per second of the GIF and MP4 (per simulated second at `playback` 1).
    pub fps: f64,
    /// Playback speed against real time (0.1: ten times slower): frames are captured every
    /// `playback / fps` simulated seconds.
    pub playback: f64,
    /// Write PNG frames.
    pub frames: bool,
    /// Which videos to write.
    pub video: VideoFormat,
    /// Target bitrate of the MP4 (kbit/s); `None`: the encoder's default for the size.
    pub video_bitrate_kbps: Option<u32>,
    /// Height of the reference plane (m), if drawn.
    pub plane_y: Option<f64>,
    /// The camera (m).
    pub camera: Camera,
    /// Colour theme.
    pub theme: Theme,
    /// Shadow map on.
    pub shadows: bool,
    /// MSAA samples (1 or 4).
    pub msaa: u32,
    /// Transparent background.
    pub transparent: bool,
    /// Tint the active channel.
    pub channel_tint: bool,
    /// Time/flow overlay.
    pub overlay: bool,
    /// The camera follows the rig: the first body's centre, else the first object's, else the
    /// actuators' centre.
    pub follow: bool,
    /// Seconds of the followed path drawn as a fading trail on the ground (0: none).
    pub trail_s: f64,
    /// The physics overlays drawn over every frame, in the order given, each once.
    pub overlays: Vec<Overlay>,
    /// Length of a force arrow per newton (m/N): `render.overlay_mm_per_newton` / 1000.
    pub overlay_m_per_newton: f64,
}

/// Default `render.overlay_mm_per_newton`: 40 mm per newton, so the quadruped's foot forces
/// (about 0.5–1 N) are 20–40 mm, its jets' 0.39 N thrust 15 mm.
pub const DEFAULT_OVERLAY_MM_PER_NEWTON: f64 = 40.0;

/// One physics overlay (`render.overlays`): what [`crate::physics::Sim::marks`] draws.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Overlay {
    /// Contact points and their normal forces (arrows, newtons × scale).
    Contacts,
    /// Each jet's thrust at its tip this step (an arrow, newtons × scale).
    Thrust,
    /// Each revolute joint's anchor and axes (x red, y green, z = hinge axis blue).
    Joints,
    /// The centre of mass of each body with its legs (and of each loose object), and its
    /// ground projection.
    Com,
    /// The support polygon: the convex hull of the ground contacts of a body's legs.
    Support,
}

impl Overlay {
    /// Every overlay, in the order of [`Self::NAMES`].
    pub const ALL: [Overlay; 5] = [
        Self::Contacts,
        Self::Thrust,
        Self::Joints,
        Self::Com,
        Self::Support,
    ];

    /// The names a scene file takes.
    pub const NAMES: [&str; 5] = ["contacts", "thrust", "joints", "com", "support"];

    /// The overlay named `name` (one of [`Self::NAMES`]).
    pub fn parse(name: &str) -> Option<Self> {
        Self::NAMES
            .iter()
            .position(|n| *n == name)
            .map(|i| Self::ALL[i])
    }

    /// Its name in a scene file.
    pub fn name(self) -> &'static str {
        Self::NAMES[Self::ALL
            .iter()
            .position(|o| *o == self)
            .expect("every overlay is in ALL")]
    }

    /// Whether it draws forces (arrows whose length is newtons × scale).
    pub fn draws_forces(self) -> bool {
        matches!(self, Self::Contacts | Self::Thrust)
    }
}

/// Which videos a run writes (`render.video`, `run --video`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum VideoFormat {
    /// `<scene>.gif` only (the default).
    Gif,
    /// `<scene>.mp4` only (H.264).
    Mp4,
    /// Both.
    Both,
    /// Neither.
    None,
}

impl VideoFormat {
    /// The names a scene file and `--video` take.
    pub const NAMES: [&str; 4] = ["gif", "mp4", "both", "none"];

    /// The format named `name` (one of [`Self::NAMES`]).
    pub fn parse(name: &str) -> Option<Self> {
        Some(match name {
            "gif" => Self::Gif,
            "mp4" => Self::Mp4,
            "both" => Self::Both,
            "none" => Self::None,
            _ => return None,
        })
    }

    /// Whether a GIF is written.
    pub fn gif(self) -> bool {
        matches!(self, Self::Gif | Self::Both)
    }

    /// Whether an MP4 is written.
    pub fn mp4(self) -> bool {
        matches!(self, Self::Mp4 | Self::Both)
    }

    /// Whether any video is written.
    pub fn any(self) -> bool {
        self != Self::None
    }
}

impl RenderSpec {
    /// Simulated seconds between captured frames: `playback / fps`.
    pub fn capture_interval(&self) -> f64 {
        self.playback / self.fps
    }

    /// Frames a run of `duration` simulated seconds captures (from t = 0, both ends).
    pub fn frame_count(&self, duration: f64) -> usize {
        (duration / self.capture_interval() + 1e-9).floor() as usize + 1
    }

    /// The renderer settings these options describe.
    pub fn settings(&self) -> RenderSettings {
        RenderSettings {
            width: self.width,
            height: self.height,
            theme: self.theme,
            transparent: self.transparent,
            shadows: self.shadows,
            msaa: self.msaa,
            channel_tint: self.channel_tint,
        }
    }
}

pub(super) fn validate_render(
    c: &Checker,
    r: &RenderFile,
    actuators: &[ActuatorSpec],
    solids: &[SolidSpec],
    ground: Option<&GroundSpec>,
) -> Result<RenderSpec> {
    let size = |field: &str, v: Option<i64>, default: i64| -> Result<u32> {
        let v = v.unwrap_or(default);
        if (16..=4096).contains(&v) {
            Ok(v as u32)
        } else {
            Err(c.err(
                field,
                format!("must be between 16 and 4096 pixels (got {v})"),
            ))
        }
    };
    let width = size("render.width", r.width, 480)?;
    let height = size("render.height", r.height, 360)?;
    let fps = c.range(
        "render.fps",
        r.fps.unwrap_or(25.0),
        0.0,
        true,
        100.0,
        "frames per second",
    )?;
    let playback = c.range(
        "render.playback",
        r.playback.unwrap_or(1.0),
        0.0,
        true,
        100.0,
        "playback speed against real time (0.1: ten times slower)",
    )?;
    // Default framing: the bounding box of the straight actuators and their bend range.
    let (mut lo, mut hi) = (DVec3::splat(f64::INFINITY), DVec3::splat(f64::NEG_INFINITY));
    for a in actuators {
        let l = a.params.length;
        for p in [
            a.base,
            a.base + a.axis * l,
            a.base + a.lateral() * 0.8 * l,
            a.base - a.lateral() * 0.8 * l,
        ] {
            lo = lo.min(p);
            hi = hi.max(p);
        }
    }
    for s in solids {
        let h = s.shape.half_aabb().length();
        lo = lo.min(s.position - DVec3::splat(h));
        hi = hi.max(s.position + DVec3::splat(h));
    }
    let center = 0.5 * (lo + hi);
    let extent = (hi - lo).length().max(0.05);
    let plane_y = match r.plane_y_mm {
        Some(y) if y.is_finite() => Some(y * 1e-3),
        Some(y) => return Err(c.err("render.plane_y_mm", format!("must be finite (got {y})"))),
        // A tilted ground is drawn as terrain, not as the horizontal plane.
        None if ground.is_some_and(|g| g.slope != 0.0) => None,
        None => Some(match ground {
            Some(g) => g.y,
            None => {
                actuators
                    .iter()
                    .map(|a| a.base.y)
                    .fold(f64::INFINITY, f64::min)
                    - 0.015
            }
        }),
    };
    let cam = r.camera.as_ref();
    let vec_mm = |field: &str, v: Option<[f64; 3]>, default: DVec3| -> Result<DVec3> {
        match v {
            Some(v) if v.iter().all(|x| x.is_finite()) => Ok(DVec3::from_array(v) * 1e-3),
            Some(_) => Err(c.err(field, "must be finite")),
            None => Ok(default),
        }
    };
    let up = c.direction(
        "render.camera.up",
        cam.and_then(|k| k.up).unwrap_or([0.0, 1.0, 0.0]),
    )?;
    let fov_deg = c.range(
        "render.camera.fov_deg",
        cam.and_then(|k| k.fov_deg).unwrap_or(40.0),
        1.0,
        false,
        150.0,
        "vertical field of view in degrees",
    )?;
    let projection = match cam.and_then(|k| k.projection.as_deref()) {
        None | Some("perspective") => Projection::Perspective,
        Some("orthographic") => {
            let h = match cam.and_then(|k| k.ortho_height_mm) {
                Some(h) => {
                    c.positive(
                        "render.camera.ortho_height_mm",
                        h,
                        "the visible height in mm",
                    )? * 1e-3
                }
                None => 1.2 * extent,
            };
            Projection::Orthographic { height: h as f32 }
        }
        Some(other) => {
            return Err(c.err(
                "render.camera.projection",
                format!("unknown projection `{other}`: use \"perspective\" or \"orthographic\""),
            ));
        }
    };
    let preset = match cam.and_then(|k| k.preset.as_deref()) {
        None => None,
        Some("side") => Some(CameraPreset::Side),
        Some("top") => Some(CameraPreset::Top),
        Some("three_quarter") => Some(CameraPreset::ThreeQuarter),
        Some(other) => {
            return Err(c.err(
                "render.camera.preset",
                format!("unknown preset `{other}`: use \"side\", \"top\" or \"three_quarter\""),
            ));
        }
    };
    let camera = match preset {
        Some(p) => {
            if cam.is_some_and(|k| k.position_mm.is_some() || k.target_mm.is_some()) {
                return Err(c.err(
                    "render.camera.preset",
                    "cannot be combined with position_mm/target_mm: give one or the other",
                ));
            }
            let mut cam = Camera::preset(p, center.as_vec3(), (0.5 * extent) as f32, up.as_vec3());
            cam.projection = projection;
            cam
        }
        None => {
            let target = vec_mm(
                "render.camera.target_mm",
                cam.and_then(|k| k.target_mm),
                center,
            )?;
            let position = vec_mm(
                "render.camera.position_mm",
                cam.and_then(|k| k.position_mm),
                center + DVec3::new(0.0, 1.1, 0.75) * extent,
            )?;
            let view = target - position;
            if view.length() < 1e-9 {
                return Err(c.err(
                    "render.camera.position_mm",
                    "equals the target: move the camera away from what it looks at",
                ));
            }
            if view.normalize().cross(up).length() < 1e-3 {
                return Err(c.err(
                    "render.camera.up",
                    "is parallel to the viewing direction: choose an up vector across the view",
                ));
            }
            Camera {
                position: position.as_vec3(),
                target: target.as_vec3(),
                up: up.as_vec3(),
                fov_deg: fov_deg as f32,
                projection,
            }
        }
    };
    let theme = match r.theme.as_deref() {
        None | Some("light") => Theme::Light,
        Some("dark") => Theme::Dark,
        Some(other) => {
            return Err(c.err(
                "render.theme",
                format!("unknown theme `{other}`: use \"light\" or \"dark\""),
            ));
        }
    };
    let msaa = match r.msaa.unwrap_or(4) {
        1 => 1,
        4 => 4,
        other => return Err(c.err("render.msaa", format!("must be 1 or 4 (got {other})"))),
    };
    let transparent = r.transparent.unwrap_or(false);
    Ok(RenderSpec {
        width,
        height,
        fps,
        playback,
        frames: r.frames.unwrap_or(true),
        video: video_format(c, r)?,
        video_bitrate_kbps: match r.video_bitrate_kbps {
            None => None,
            Some(k) if (16..=100_000).contains(&k) => Some(k as u32),
            Some(k) => {
                return Err(c.err(
                    "render.video_bitrate_kbps",
                    format!(
                        "must be between 16 and 100000 kbit/s (got {k}); omit it for the default"
                    ),
                ));
            }
        },
        plane_y: if transparent { None } else { plane_y },
        camera,
        theme,
        shadows: r.shadows.unwrap_or(true),
        msaa,
        transparent,
        channel_tint: r.channel_tint.unwrap_or(false),
        overlay: r.overlay.unwrap_or(false),
        follow: cam.and_then(|k| k.follow).unwrap_or(false),
        trail_s: c.range(
            "render.trail_s",
            r.trail_s.unwrap_or(0.0),
            0.0,
            false,
            3600.0,
            "seconds of path to draw (0 = no trail)",
        )?,
        overlays: overlays(c, r)?,
        overlay_m_per_newton: c.positive(
            "render.overlay_mm_per_newton",
            r.overlay_mm_per_newton
                .unwrap_or(DEFAULT_OVERLAY_MM_PER_NEWTON),
            "the length of a force arrow per newton, in mm",
        )? * 1e-3,
    })
}

/// `render.overlays`: known names, each kept once in the order given.
fn overlays(c: &Checker, r: &RenderFile) -> Result<Vec<Overlay>> {
    let mut out = Vec::new();
    for (i, name) in r.overlays.iter().flatten().enumerate() {
        let Some(o) = Overlay::parse(name) else {
            let allowed = Overlay::NAMES.map(|n| format!("\"{n}\"")).join(", ");
            return Err(c.err(
                &format!("render.overlays[{i}]"),
                format!("unknown overlay `{name}`: use any of {allowed}"),
            ));
        };
        if !out.contains(&o) {
            out.push(o);
        }
    }
    Ok(out)
}

/// `render.video`, or the older `render.gif` (false: no video); both given must agree.
fn video_format(c: &Checker, r: &RenderFile) -> Result<VideoFormat> {
    let Some(name) = r.video.as_deref() else {
        return Ok(if r.gif.unwrap_or(true) {
            VideoFormat::Gif
        } else {
            VideoFormat::None
        });
    };
    let Some(v) = VideoFormat::parse(name) else {
        return Err(c.err(
            "render.video",
            format!("unknown video format `{name}`: use \"gif\", \"mp4\", \"both\" or \"none\""),
        ));
    };
    if r.gif.is_some_and(|g| g != v.gif()) {
        return Err(c.err(
            "render.gif",
            format!("contradicts render.video = \"{name}\": remove render.gif (render.video replaces it)"),
        ));
    }
    Ok(v)
}
