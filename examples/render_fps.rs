//! The off-screen renderer's frame rate on the frames `jetflex view` draws (benches/view.sh):
//! the scene is stepped as the window's simulation steps it and a frame kept every 1/30 s
//! (the window's publication rate), then only the rendering is timed, at the view's size and
//! settings (the readback included: the off-screen renderer always reads its image back).
//!
//! With `--beside-physics`, a second copy of the scene is stepped in real time on a thread of its
//! own while the frames are rendered, as the window's simulation thread steps it: the renderer's
//! pace with the same physics beside it (on a 2-core machine the physics' share of the CPU is
//! not the window's to give back).
//!
//!   cargo run --release --example render_fps -- SCENE SECONDS [--size WxH] [--set key=value]...
//!       [--beside-physics]

use std::path::PathBuf;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Instant;

use jetflex::render::Renderer;
use jetflex::scene::SetField;
use jetflex::view::Live;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let mut args = std::env::args().skip(1);
    let usage =
        "usage: render_fps SCENE SECONDS [--size WxH] [--set key=value]... [--beside-physics]";
    let scene = PathBuf::from(args.next().ok_or(usage)?);
    let secs: f64 = args.next().ok_or(usage)?.parse()?;
    let (mut size, mut sets, mut beside) = (None, Vec::new(), false);
    while let Some(a) = args.next() {
        if a == "--beside-physics" {
            beside = true;
        } else if a == "--set" {
            sets.push(SetField::parse(&args.next().ok_or(usage)?)?);
        } else if a == "--size" {
            let s = args.next().ok_or(usage)?;
            let (w, h) = s.split_once('x').ok_or(usage)?;
            size = Some((w.parse::<u32>()?, h.parse::<u32>()?));
        } else {
            return Err(usage.into());
        }
    }
    let mut live = Live::load(&scene, &sets)?;
    let mut settings = live.scene.render.settings();
    if let Some((w, h)) = size {
        settings.width = w;
        settings.height = h;
    }
    let mut frames = Vec::new();
    let every = ((1.0 / 30.0) / live.dt()).round().max(1.0) as usize;
    while live.time() < secs {
        let k = live.steps() + every;
        live.step_to(k, &mut || true);
        frames.push(live.frame());
    }
    let mut r = Renderer::new(settings)?;
    r.render(&frames[0].0, &frames[0].1)?; // warm-up: pipelines compiled, buffers grown
    let stop = Arc::new(AtomicBool::new(false));
    let physics = beside.then(|| {
        let (scene, sets, stop) = (scene.clone(), sets.clone(), stop.clone());
        std::thread::spawn(move || -> Result<f64, String> {
            let mut live = Live::load(&scene, &sets).map_err(|e| e.to_string())?;
            let t0 = Instant::now();
            while !stop.load(Ordering::Relaxed) {
                // Real time: the step the wall clock has reached, as the window's stepper paces.
                let due = (t0.elapsed().as_secs_f64() / live.dt()) as usize;
                if due > live.steps() {
                    live.step_to(due, &mut || !stop.load(Ordering::Relaxed));
                } else {
                    std::thread::sleep(std::time::Duration::from_millis(2));
                }
            }
            Ok(live.time() / t0.elapsed().as_secs_f64())
        })
    });
    let (mut render, mut readback) = (0.0, 0.0);
    let t0 = Instant::now();
    for (f, c) in &frames {
        r.render(f, c)?;
        let t = r.timing();
        render += t.build_s + t.gpu_s;
        readback += t.readback_s;
    }
    let wall = t0.elapsed().as_secs_f64();
    stop.store(true, Ordering::Relaxed);
    let beside = match physics {
        Some(h) => {
            let rtf = h.join().map_err(|_| "the physics thread panicked")??;
            format!(" beside the physics in real time (×{rtf:.2})")
        }
        None => String::new(),
    };
    let n = frames.len() as f64;
    println!(
        "off-screen {}{beside}: {} frames {}x{} in {wall:.2} s: {:.1} fps (render {:.1} ms, readback {:.1} ms per frame)",
        scene.display(),
        frames.len(),
        r.width(),
        r.height(),
        n / wall,
        1e3 * render / n,
        1e3 * readback / n
    );
    Ok(())
}
