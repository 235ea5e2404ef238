//! The off-screen renderer's frame rate on the frames `jetflex view` draws (benches/view.sh):
//! the scene is stepped as the window's simulation steps it and a frame kept every 1/30 s
//! (the window's publication rate), then only the rendering is timed, at the view's size and
//! settings (the readback included: the off-screen renderer always reads its image back).
//!
//!   cargo run --release --example render_fps -- SCENE SECONDS [WxH] [--set key=value]...

use std::path::PathBuf;
use std::time::Instant;

use jetflex::render::Renderer;
use jetflex::scene::SetField;
use jetflex::view::Live;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let mut args = std::env::args().skip(1);
    let usage = "usage: render_fps SCENE SECONDS [WxH] [--set key=value]...";
    let scene = PathBuf::from(args.next().ok_or(usage)?);
    let secs: f64 = args.next().ok_or(usage)?.parse()?;
    let (mut size, mut sets) = (None, Vec::new());
    while let Some(a) = args.next() {
        if a == "--set" {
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
    let (mut render, mut readback) = (0.0, 0.0);
    let t0 = Instant::now();
    for (f, c) in &frames {
        r.render(f, c)?;
        let t = r.timing();
        render += t.build_s + t.gpu_s;
        readback += t.readback_s;
    }
    let wall = t0.elapsed().as_secs_f64();
    let n = frames.len() as f64;
    println!(
        "off-screen {}: {} frames {}x{} in {wall:.2} s: {:.1} fps (render {:.1} ms, readback {:.1} ms per frame)",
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
