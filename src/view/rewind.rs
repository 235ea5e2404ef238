//! The rewind ring of `jetflex view`: the last [`REWIND_S`] seconds of the session's full state
//! ([`LiveState`]: Rapier's sets and jetflex's own, see [`crate::physics::Snapshot`]), one
//! state per captured frame, the oldest dropped first. Scrubbing the timeline shows a state
//! without going back to it; resuming from it restores it, and what came after it is
//! dropped (a new future begins there).

use std::collections::VecDeque;

use super::live::Live;
use super::sandbox::LiveState;

/// Seconds of simulated history the ring keeps.
pub const REWIND_S: f64 = 10.0;

/// The ring.
pub struct Rewind {
    states: VecDeque<LiveState>,
    /// Steps between states (the capture interval's).
    every: usize,
    /// States kept.
    keep: usize,
}

impl Rewind {
    /// An empty ring for `live`'s scene: a state every captured frame.
    pub fn new(live: &Live) -> Self {
        let every = ((live.scene.render.capture_interval() / live.dt()).round() as usize).max(1);
        let keep = (REWIND_S / (every as f64 * live.dt())).ceil() as usize + 1;
        Rewind {
            states: VecDeque::with_capacity(keep),
            every,
            keep,
        }
    }

    /// After a step (and at the start): keeps the state if this step is one of the ring's.
    pub fn after_step(&mut self, live: &Live) {
        if !live.steps().is_multiple_of(self.every)
            || self.states.back().is_some_and(|s| s.time() >= live.time())
        {
            return;
        }
        if self.states.len() == self.keep {
            self.states.pop_front();
        }
        self.states.push_back(live.state());
    }

    /// The oldest and newest times held (s).
    pub fn span(&self) -> Option<(f64, f64)> {
        Some((self.states.front()?.time(), self.states.back()?.time()))
    }

    /// The state nearest time `t`.
    pub fn nearest(&self, t: f64) -> Option<usize> {
        (0..self.states.len()).min_by(|&a, &b| {
            let (da, db) = (
                (self.states[a].time() - t).abs(),
                (self.states[b].time() - t).abs(),
            );
            da.total_cmp(&db)
        })
    }

    /// State `i`, oldest first.
    pub fn get(&self, i: usize) -> Option<&LiveState> {
        self.states.get(i)
    }

    /// States held.
    pub fn len(&self) -> usize {
        self.states.len()
    }

    /// Drops the states after `i`: the run goes on from state `i` on a new course.
    pub fn cut_after(&mut self, i: usize) {
        self.states.truncate(i + 1);
    }
}
