//! The window's 3D view drawn on a thread of its own: it draws the newest frame the simulation
//! published whenever it is free, and the window picks the image up when it is done, so that
//! the renderer drawing frame N + 1 and egui painting the window with frame N overlap (on
//! lavapipe both are CPU work: run one after the other, each left the other's cores idle), and
//! the window repaints when there is a new view to show, not each time the simulation
//! publishes (egui painting a ~1000 × 720 window costs lavapipe more than the 3D view). The renderer and the adaptive
//! quality ([`Quality`]) sit behind one lock: the window's own draws (recordings, the S
//! screenshot at full quality) take it too, waiting for the view in flight.

use std::sync::mpsc::{Receiver, channel};
use std::sync::{Arc, Condvar, Mutex};
use std::thread::JoinHandle;

use crate::error::{Error, Result};
use crate::render::{RenderTiming, Renderer};

use super::input::Orbit;
use super::stepper::Shared;
use super::timing::Quality;

/// The renderer and its quality levels.
pub struct Drawing {
    /// The renderer at the scene's settings (full quality).
    pub renderer: Renderer,
    /// The adaptive quality and its lower levels' renderers.
    pub quality: Quality,
}

/// Which published frame and camera moves a view shows.
pub type Tag = (u64, Orbit);

/// What the drawing thread waits on: a newly published frame, a camera move, or the end.
#[derive(Debug, Default)]
pub struct Wake {
    /// Frames the simulation has published (a count: the thread reads the newest).
    pub published: u64,
    /// The user's camera moves now.
    pub orbit: Orbit,
    /// The window closes.
    pub quit: bool,
    /// The window's last second (for the adaptive quality), and whether the run is going.
    pub recent: (super::timing::Breakdown, bool),
}

/// The drawing thread's wake-up: the simulation counts `published` up when it publishes, the
/// window sets `orbit` when the camera moves.
#[derive(Default)]
pub struct Waker {
    state: Mutex<Wake>,
    cond: Condvar,
}

impl Waker {
    /// Changes what the thread waits on and wakes it.
    pub fn set(&self, f: impl FnOnce(&mut Wake)) {
        f(&mut self.state.lock().expect("waker"));
        self.cond.notify_all();
    }
}

/// A view drawn.
pub struct Drawn {
    /// The pixels at the view's size (a view drawn at half the size is scaled up to it).
    pub image: image::RgbaImage,
    /// The renderer's times for it.
    pub render: RenderTiming,
    /// Drawn at a lowered quality.
    pub lowered: bool,
    /// What the panel says of the quality.
    pub note: Option<String>,
    /// What it shows.
    pub tag: Tag,
}

/// The drawing thread and the way to it.
pub struct Drawer {
    drawing: Arc<Mutex<Drawing>>,
    waker: Arc<Waker>,
    done: Receiver<Result<Drawn>>,
    thread: Option<JoinHandle<()>>,
}

impl Drawer {
    /// Starts the thread: it draws the newest frame `shared` publishes (at full quality once
    /// the scripted run is done), with the camera moves `waker` is given, whenever either
    /// changes and it is free; `shown` asks the window for a pass when a view is done.
    pub fn new(
        renderer: Renderer,
        shown: super::shell::ViewWaker,
        shared: Arc<Shared>,
        waker: Arc<Waker>,
    ) -> Result<Self> {
        let drawing = Arc::new(Mutex::new(Drawing {
            renderer,
            quality: Quality::default(),
        }));
        let (finished, done) = channel();
        let d = drawing.clone();
        let w = waker.clone();
        let thread = std::thread::Builder::new()
            .name("jetflex-draw".into())
            .spawn(move || {
                let mut seen: Option<(u64, Orbit)> = None;
                let mut drawn: Option<Tag> = None;
                loop {
                    let (orbit, (recent, running)) = {
                        let mut s = w.state.lock().expect("waker");
                        while !s.quit && seen == Some((s.published, s.orbit)) {
                            s = w.cond.wait(s).expect("waker");
                        }
                        if s.quit {
                            return;
                        }
                        seen = Some((s.published, s.orbit));
                        (s.orbit, s.recent)
                    };
                    let (frame, seq, full) = {
                        let p = shared.published.lock().expect("published");
                        (p.frame.clone(), p.seq, p.done)
                    };
                    let tag = (seq, orbit);
                    if drawn == Some(tag) {
                        continue;
                    }
                    drawn = Some(tag);
                    let Some((frame, camera)) = frame else {
                        continue;
                    };
                    let camera = orbit.apply(&camera);
                    let out = {
                        let mut g = d.lock().expect("drawing");
                        let Drawing { renderer, quality } = &mut *g;
                        quality.update(recent, running, renderer);
                        quality.draw(renderer, &frame, &camera, full).map(|image| {
                            let (render, lowered) = quality.timing(renderer);
                            let note = quality.note();
                            let size = (renderer.width(), renderer.height());
                            (image, render, lowered, note, size)
                        })
                    };
                    let out = out.map(|(image, render, lowered, note, (w, h))| Drawn {
                        note,
                        image: if image.dimensions() == (w, h) {
                            image
                        } else {
                            image::imageops::resize(
                                &image,
                                w,
                                h,
                                image::imageops::FilterType::Triangle,
                            )
                        },
                        render,
                        lowered,
                        tag,
                    });
                    if finished.send(out).is_err() {
                        return;
                    }
                    shown.wake();
                }
            })
            .map_err(|e| Error::Window {
                message: format!("cannot start the drawing thread: {e}"),
            })?;
        Ok(Drawer {
            drawing,
            waker,
            done,
            thread: Some(thread),
        })
    }

    /// The newest view drawn since the last look, if any.
    pub fn take(&mut self) -> Option<Result<Drawn>> {
        let mut last = None;
        while let Ok(d) = self.done.try_recv() {
            last = Some(d);
        }
        last
    }

    /// Runs `f` on the renderer and quality, waiting for a view in flight.
    pub fn with<R>(&self, f: impl FnOnce(&mut Drawing) -> R) -> R {
        f(&mut self.drawing.lock().expect("drawing"))
    }
}

impl Drop for Drawer {
    fn drop(&mut self) {
        self.waker.set(|w| w.quit = true);
        if let Some(t) = self.thread.take() {
            let _ = t.join();
        }
    }
}
