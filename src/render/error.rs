//! [`RenderError`], and catching wgpu's errors: error scopes around GPU calls, the sink for
//! uncaptured errors and one-line messages.

use std::sync::{Arc, Mutex};

/// Error from the renderer. Every message is one line.
#[derive(Debug, thiserror::Error)]
pub enum RenderError {
    /// No graphics adapter was found on any backend wgpu tried.
    #[error(
        "no graphics adapter found (wgpu tried: {backends}): install a Vulkan driver with scripts/setup (mesa-vulkan-drivers provides lavapipe for machines with no GPU)"
    )]
    NoAdapter {
        /// The backends wgpu tried, e.g. "vulkan, gl".
        backends: String,
    },
    /// The adapter was found but refused to open a device.
    #[error("the graphics device on {adapter} could not be opened: {message}")]
    RequestDevice {
        /// The adapter, as [`Renderer::adapter_info`](super::Renderer::adapter_info) names it.
        adapter: String,
        /// What wgpu said.
        message: String,
    },
    /// The GPU reported an error while creating resources or drawing (out of memory, a
    /// limit exceeded, a validation failure).
    #[error("graphics error while {action}: {message}")]
    Gpu {
        /// What the renderer was doing, e.g. "rendering a frame".
        action: String,
        /// What wgpu said.
        message: String,
    },
    /// Reading the rendered image back from the GPU failed.
    #[error("reading the rendered image back from the GPU failed: {message}")]
    Readback {
        /// What went wrong.
        message: String,
    },
    /// Width or height is 0 or above `max` (8192, or less where the device allows less).
    #[error("image size {width}x{height} is not allowed: width and height must each be 1..={max}")]
    BadSize {
        /// Requested width (pixels).
        width: u32,
        /// Requested height (pixels).
        height: u32,
        /// Largest side allowed (pixels).
        max: u32,
    },
    /// A settings value other than the size is unusable.
    #[error("bad render settings: {reason}")]
    BadSettings {
        /// What is wrong and how to fix it.
        reason: String,
    },
    /// The camera cannot produce a view.
    #[error("bad camera: {reason}")]
    BadCamera {
        /// What is wrong and how to fix it.
        reason: String,
    },
    /// The frame holds values that cannot be drawn (NaN or infinite numbers, a zero jet
    /// direction), usually a sign that the simulation diverged.
    #[error("bad frame: {reason}")]
    BadFrame {
        /// Which value is wrong.
        reason: String,
    },
}

/// Squeezes a (possibly multi-line) wgpu message onto one line.
pub(super) fn one_line(s: &str) -> String {
    s.split_whitespace().collect::<Vec<_>>().join(" ")
}

/// Errors captured by wgpu's uncaptured-error handler (kept so wgpu never panics on them).
pub(super) type ErrorSink = Arc<Mutex<Vec<String>>>;

/// Catches out-of-memory and validation errors around a block of GPU calls.
pub(super) struct Scopes {
    oom: wgpu::ErrorScopeGuard,
    validation: wgpu::ErrorScopeGuard,
}

impl Scopes {
    pub(super) fn push(device: &wgpu::Device) -> Scopes {
        let oom = device.push_error_scope(wgpu::ErrorFilter::OutOfMemory);
        let validation = device.push_error_scope(wgpu::ErrorFilter::Validation);
        Scopes { oom, validation }
    }

    /// Pops both scopes (innermost first) and turns a caught error into [`RenderError::Gpu`].
    pub(super) fn pop(self, action: &str, sink: &ErrorSink) -> Result<(), RenderError> {
        let validation = pollster::block_on(self.validation.pop());
        let oom = pollster::block_on(self.oom.pop());
        let uncaptured = sink
            .lock()
            .map(|mut v| std::mem::take(&mut *v))
            .unwrap_or_default();
        let message = match (oom, validation) {
            (Some(e), _) => Some(format!("out of GPU memory ({})", one_line(&e.to_string()))),
            (None, Some(e)) => Some(one_line(&e.to_string())),
            (None, None) => uncaptured.first().map(|m| one_line(m)),
        };
        match message {
            Some(message) => Err(RenderError::Gpu {
                action: action.to_string(),
                message,
            }),
            None => Ok(()),
        }
    }
}
