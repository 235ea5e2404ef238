//! What the view's rewind ring costs (docs/src/benchmarks.md, "The rewind ring"): the time to
//! take one full-state snapshot and to restore it, against one simulation step, and the bytes
//! a snapshot holds (counted by a global allocator around `Sim::snapshot`), for the quadruped
//! and the conveyor 1 s into their runs. The ring keeps one snapshot per captured frame.

use std::alloc::{GlobalAlloc, Layout, System};
use std::path::Path;
use std::sync::atomic::{AtomicUsize, Ordering};

use criterion::{Criterion, criterion_group, criterion_main};
use jetflex::physics::Sim;
use jetflex::scene::{Overrides, Scene};

/// Counts the bytes live on the heap.
struct Counting;

static LIVE: AtomicUsize = AtomicUsize::new(0);

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        LIVE.fetch_add(layout.size(), Ordering::Relaxed);
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        LIVE.fetch_sub(layout.size(), Ordering::Relaxed);
        unsafe { System.dealloc(ptr, layout) }
    }
}

#[global_allocator]
static ALLOCATOR: Counting = Counting;

fn rewind(c: &mut Criterion) {
    let mut g = c.benchmark_group("rewind");
    for name in ["quadruped", "conveyor"] {
        let path = format!("scenes/{name}.toml");
        let scene = Scene::load(Path::new(&path), &Overrides::default()).expect("bundled scene");
        let mut sim = Sim::new(&scene);
        sim.advance((1.0 / scene.sim.dt).round() as usize)
            .expect("the bundled scene runs");
        let before = LIVE.load(Ordering::Relaxed);
        let snap = sim.snapshot();
        let bytes = LIVE.load(Ordering::Relaxed) - before;
        let per_s = 1.0 / scene.render.capture_interval();
        println!(
            "{name}: one snapshot holds {:.1} KiB; at {per_s:.0} snapshots per simulated second, {:.2} MiB per second of history",
            bytes as f64 / 1024.0,
            bytes as f64 * per_s / (1024.0 * 1024.0)
        );
        g.bench_function(format!("{name}/step"), |b| {
            b.iter(|| sim.step().expect("stable"))
        });
        g.bench_function(format!("{name}/snapshot"), |b| b.iter(|| sim.snapshot()));
        g.bench_function(format!("{name}/restore"), |b| b.iter(|| sim.restore(&snap)));
    }
    g.finish();
}

criterion_group!(benches, rewind);
criterion_main!(benches);
