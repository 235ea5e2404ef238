//! Reading the finished image back from the GPU: copying the resolved target into the
//! readback buffer, mapping it, stripping the row padding and fixing the alpha.

use std::sync::mpsc;

use super::error::{RenderError, one_line};
use super::gpu::Targets;
use super::look::{linear_to_srgb, srgb_to_linear};

/// Records copying the resolved `width` x `height` image into the readback buffer.
pub(super) fn record_copy(
    encoder: &mut wgpu::CommandEncoder,
    targets: &Targets,
    width: u32,
    height: u32,
) {
    encoder.copy_texture_to_buffer(
        wgpu::TexelCopyTextureInfo {
            texture: &targets.resolve,
            mip_level: 0,
            origin: wgpu::Origin3d::ZERO,
            aspect: wgpu::TextureAspect::All,
        },
        wgpu::TexelCopyBufferInfo {
            buffer: &targets.readback,
            layout: wgpu::TexelCopyBufferLayout {
                offset: 0,
                bytes_per_row: Some(targets.padded_bytes_per_row),
                rows_per_image: Some(height),
            },
        },
        wgpu::Extent3d {
            width,
            height,
            depth_or_array_layers: 1,
        },
    );
}

/// Maps the readback buffer, strips the row padding, fixes the alpha and returns the
/// image, and when the GPU had finished (the wait for the frame ends there; the copy after it
/// is the readback proper).
pub(super) fn read_back(
    device: &wgpu::Device,
    targets: &Targets,
    width: u32,
    height: u32,
    transparent: bool,
) -> Result<(image::RgbaImage, std::time::Instant), RenderError> {
    let buffer = &targets.readback;
    let (tx, rx) = mpsc::channel();
    buffer.map_async(wgpu::MapMode::Read, .., move |result| {
        // The receiver lives until after the poll below; a failed send changes nothing.
        let _ = tx.send(result);
    });
    device
        .poll(wgpu::PollType::wait_indefinitely())
        .map_err(|e| RenderError::Readback {
            message: one_line(&e.to_string()),
        })?;
    let finished = std::time::Instant::now();
    match rx.try_recv() {
        Ok(Ok(())) => {}
        Ok(Err(e)) => {
            return Err(RenderError::Readback {
                message: one_line(&e.to_string()),
            });
        }
        Err(_) => {
            return Err(RenderError::Readback {
                message: "the GPU finished without mapping the readback buffer".to_string(),
            });
        }
    }
    let row = width as usize * 4;
    let padded = targets.padded_bytes_per_row as usize;
    let mut pixels = Vec::with_capacity(row * height as usize);
    let copied = match buffer.get_mapped_range(..) {
        Ok(view) => {
            for y in 0..height as usize {
                let start = y * padded;
                pixels.extend_from_slice(&view[start..start + row]);
            }
            Ok(())
        }
        Err(e) => Err(RenderError::Readback {
            message: one_line(&e.to_string()),
        }),
    };
    buffer.unmap();
    copied?;
    if transparent {
        unpremultiply(&mut pixels);
    } else {
        for px in pixels.chunks_exact_mut(4) {
            px[3] = 255;
        }
    }
    let img =
        image::RgbaImage::from_raw(width, height, pixels).ok_or_else(|| RenderError::Readback {
            message: "the read-back pixel data has the wrong length".to_string(),
        })?;
    Ok((img, finished))
}

/// Turns sRGB-encoded premultiplied pixels (what blending in linear over a transparent clear
/// leaves) into straight alpha: decode, divide by alpha, encode.
fn unpremultiply(pixels: &mut [u8]) {
    let decode: Vec<f32> = (0..=255u8)
        .map(|b| srgb_to_linear(f32::from(b) / 255.0))
        .collect();
    for px in pixels.chunks_exact_mut(4) {
        let a = px[3];
        if a == 0 {
            px[0] = 0;
            px[1] = 0;
            px[2] = 0;
        } else if a < 255 {
            let af = f32::from(a) / 255.0;
            for c in &mut px[..3] {
                let lin = (decode[usize::from(*c)] / af).min(1.0);
                *c = (linear_to_srgb(lin) * 255.0).round().clamp(0.0, 255.0) as u8;
            }
        }
    }
}
