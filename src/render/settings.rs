//! [`RenderSettings`] (what the renderer is asked to draw) and the image sizes it accepts.

use super::error::RenderError;
use super::look::Theme;

/// Largest image side accepted, whatever the device allows.
pub const MAX_SIDE: u32 = 8192;

/// How the renderer draws: image size, theme, background, shadows, anti-aliasing.
#[derive(Clone, Debug, PartialEq)]
pub struct RenderSettings {
    /// Image width (pixels), 1..=8192.
    pub width: u32,
    /// Image height (pixels), 1..=8192.
    pub height: u32,
    /// Colour scheme; it decides the background colour.
    pub theme: Theme,
    /// Clear to a transparent background (alpha 0); drawn pixels keep alpha 255, the jet its
    /// own opacity. The ground is still drawn when the frame has one (set
    /// [`Frame::ground_y`](crate::frame::Frame::ground_y) to `None` to leave it out).
    pub transparent: bool,
    /// Soft directional shadows (a shadow map) on the ground, the terrain, the bases, the free
    /// bodies and objects and the actuators;
    /// `false` skips the shadow pass entirely.
    pub shadows: bool,
    /// Multisampling: 1 (none) or 4; 4 falls back to 1 where the adapter cannot do it.
    pub msaa: u32,
    /// Tint each actuator's tip region blue on the side its jet blows to.
    pub channel_tint: bool,
}

impl Default for RenderSettings {
    /// 640x480, light theme, opaque background, shadows on, 4x MSAA, no channel tint.
    fn default() -> Self {
        RenderSettings {
            width: 640,
            height: 480,
            theme: Theme::Light,
            transparent: false,
            shadows: true,
            msaa: 4,
            channel_tint: false,
        }
    }
}

pub(super) fn check_size(width: u32, height: u32, max: u32) -> Result<(), RenderError> {
    if width == 0 || height == 0 || width > max || height > max {
        Err(RenderError::BadSize { width, height, max })
    } else {
        Ok(())
    }
}
