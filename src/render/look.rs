//! The scene's look: colours, opacities, grid, fog, groove and trail sizes, the light's
//! direction, the [`Theme`]s and the sRGB transfer functions.

use super::overlay::OverlayLook;

// Scene look (colours are sRGB 0..1, converted to linear before use).
pub(super) const BASE_SRGB: [f32; 3] = [0.50, 0.52, 0.55];
pub(super) const BODY_SRGB: [[f32; 3]; 2] = [[0.96, 0.58, 0.30], [0.30, 0.70, 0.68]];
pub(super) const JET_SRGB: [f32; 3] = [0.26, 0.58, 1.0];
pub(super) const JET_OPACITY: f32 = 0.72;
pub(super) const TINT_SRGB: [f32; 3] = [0.30, 0.52, 0.98];
/// Free rigid bodies (robot bodies): a warm grey, apart from the bases' cool grey.
pub(super) const SOLID_BODY_SRGB: [f32; 3] = [0.66, 0.62, 0.57];
/// Loose objects: amber, apart from the actuators' orange and teal.
pub(super) const SOLID_OBJECT_SRGB: [f32; 3] = [0.95, 0.74, 0.22];
/// Opacity of the trail at its newest end (its oldest end is clear).
pub(super) const TRAIL_OPACITY: f32 = 0.8;
/// Width of the trail (m), at least; it widens with the view beyond this.
pub(super) const TRAIL_WIDTH: f32 = 0.0015;
/// Width of the trail as a share of the view's size, where that is more than [`TRAIL_WIDTH`].
pub(super) const TRAIL_WIDTH_SHARE: f32 = 0.008;
/// Height of the trail above the ground, as a share of its width (0.3 mm at 1.5 mm).
pub(super) const TRAIL_LIFT: f32 = 0.2;
/// Unit vector towards the light is this, normalised: above, to the right and in front.
pub(super) const LIGHT_TOWARDS: [f32; 3] = [0.45, 1.0, 0.6];
/// Grid spacings on the ground (m).
pub(super) const GRID_MINOR: f32 = 0.01;
pub(super) const GRID_MAJOR: f32 = 0.05;
/// Darkening at the grooves between segments (0 none, 1 black).
pub(super) const GROOVE: f32 = 0.12;

/// Ground fog starts and ends at these multiples of the camera's viewing distance; the ground
/// quad reaches a little beyond the end, so its edge is never seen.
pub(super) const GROUND_FADE_START: f32 = 2.5;
pub(super) const GROUND_FADE_END: f32 = 12.0;
pub(super) const GROUND_HALF_SIZE: f32 = 14.0;

/// Colour scheme of the image.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum Theme {
    /// White background (#FFFFFF) and a light-grey ground, for papers.
    #[default]
    Light,
    /// Dark background (#16181C), a dark ground with lighter grid lines, for slides.
    Dark,
}

/// What a theme looks like (sRGB 0..1 unless said otherwise).
pub(super) struct ThemeLook {
    pub(super) background: [f32; 3],
    pub(super) ground: [f32; 3],
    pub(super) grid: [f32; 3],
    /// The trail on the ground.
    pub(super) trail: [f32; 3],
    /// Static obstacles (terrain of kind `Obstacle`): a muted slate blue, apart from the
    /// ground, the bases' grey, the bodies' warm grey, the objects' amber and the actuators.
    pub(super) obstacle: [f32; 3],
    pub(super) ambient: f32,
    pub(super) overlay: OverlayLook,
}

impl Theme {
    pub(super) fn look(self) -> ThemeLook {
        match self {
            Theme::Light => ThemeLook {
                background: [1.0, 1.0, 1.0],
                ground: [0.90, 0.90, 0.89],
                grid: [0.72, 0.72, 0.72],
                trail: [0.78, 0.10, 0.36],
                obstacle: [0.56, 0.63, 0.73],
                ambient: 0.32,
                overlay: OverlayLook {
                    text: [0x1c, 0x1e, 0x22],
                    panel: [0xff, 0xff, 0xff],
                    panel_alpha: 0.78,
                },
            },
            Theme::Dark => ThemeLook {
                background: [22.0 / 255.0, 24.0 / 255.0, 28.0 / 255.0],
                ground: [0.15, 0.16, 0.18],
                grid: [0.34, 0.36, 0.40],
                trail: [0.98, 0.42, 0.64],
                obstacle: [0.34, 0.39, 0.47],
                ambient: 0.36,
                overlay: OverlayLook {
                    text: [0xec, 0xee, 0xf2],
                    panel: [0x16, 0x18, 0x1c],
                    panel_alpha: 0.72,
                },
            },
        }
    }
}

/// sRGB transfer function, decode (0..1 in, linear out).
pub(super) fn srgb_to_linear(c: f32) -> f32 {
    if c <= 0.04045 {
        c / 12.92
    } else {
        ((c + 0.055) / 1.055).powf(2.4)
    }
}

pub(super) fn linear3(c: [f32; 3]) -> [f32; 3] {
    c.map(srgb_to_linear)
}

/// sRGB transfer function, encode (linear 0..1 in, 0..1 out).
pub(super) fn linear_to_srgb(c: f32) -> f32 {
    if c <= 0.003_130_8 {
        c * 12.92
    } else {
        1.055 * c.powf(1.0 / 2.4) - 0.055
    }
}
