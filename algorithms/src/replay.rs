//! The replay memory (ALGORITHM.md §1.6): a FIFO ring of `capacity` transitions
//! `(s, a, r, s', d)` in f32, structure of arrays, sampled uniformly from a given RNG.
//!
//! **Observations are stored once.** Within an episode the `s'` of one transition is the
//! `s` of the next, so observations live in a separate ring of *frames*: a transition keeps
//! the frame number of its `s`, and its `s'` is always the frame after it. A push whose `s`
//! equals (bit for bit) the previous push's `s'` reuses that frame; otherwise (a new
//! episode) `s` gets a frame of its own. The frame ring holds the live transitions' frames
//! plus one per episode end, and grows (deterministically) if very short episodes ever need
//! more room than its initial 1/16 headroom.
//!
//! Bytes per transition: `4·S` (its observation frame, plus `4·S/L` for the final frame of
//! episodes of mean length L) `+ 4·A + 4 (reward) + 1 (terminal) + 8 (frame number)`.
//! Humanoid (S = 376, A = 17): about 1,585 bytes, against 3,089 with `s'` stored separately;
//! 1M transitions ≈ 1.6 GB.

mod stored;

use nalgebra::{DMatrix, DMatrixView};
use rand::{Rng, RngCore};
use serde::{Deserialize, Serialize};

/// A FIFO replay memory of transitions. It serialises only what was written ([`stored`]).
#[derive(Debug, Clone, PartialEq)]
pub struct ReplayMemory {
    obs_dim: usize,
    action_dim: usize,
    capacity: usize,
    /// Observation frames, `frame_slots × obs_dim`; frame n lives in slot n mod frame_slots.
    frames: Vec<f32>,
    frame_slots: usize,
    /// The number of the next frame to write (frames ever written).
    next_frame: u64,
    /// Per transition slot: the frame of its `s` (`s'` is the next frame).
    start_frame: Vec<u64>,
    actions: Vec<f32>,
    rewards: Vec<f32>,
    terminals: Vec<bool>,
    /// Next transition slot to write, and transitions stored.
    head: usize,
    len: usize,
    /// Transitions ever pushed.
    pushed: u64,
}

/// A minibatch, one column per sample, laid out for the critics: `[s; a]` and `[s'; ·]`
/// stacked, so that `Q(s, a)` reads one matrix and the actor reads a row view of it.
///
/// A minibatch is scratch: every draw overwrites it, so it serialises as its shape.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Batch {
    obs_dim: usize,
    /// `[s; a]`, (S + A) × B.
    #[serde(with = "crate::scratch::matrix")]
    pub obs_action: DMatrix<f32>,
    /// `[s'; a']`, (S + A) × B: gathering fills `s'`; the agent writes its target action
    /// `a'` into the bottom rows.
    #[serde(with = "crate::scratch::matrix")]
    pub next_obs_action: DMatrix<f32>,
    #[serde(with = "crate::scratch::vec")]
    pub rewards: Vec<f32>,
    /// `1 − d`: 0 after a true terminal state, 1 otherwise (time-limit ends included, §1.2).
    #[serde(with = "crate::scratch::vec")]
    pub not_done: Vec<f32>,
    #[serde(skip)]
    indices: Vec<usize>,
}

impl Batch {
    #[must_use]
    pub fn new(obs_dim: usize, action_dim: usize, size: usize) -> Self {
        Self {
            obs_dim,
            obs_action: DMatrix::zeros(obs_dim + action_dim, size),
            next_obs_action: DMatrix::zeros(obs_dim + action_dim, size),
            rewards: vec![0.0; size],
            not_done: vec![0.0; size],
            indices: Vec::with_capacity(size),
        }
    }

    #[must_use]
    pub fn size(&self) -> usize {
        self.rewards.len()
    }

    /// `s`, S × B.
    #[must_use]
    pub fn obs(&self) -> DMatrixView<'_, f32> {
        self.obs_action.rows(0, self.obs_dim)
    }

    /// `a`, A × B.
    #[must_use]
    pub fn actions(&self) -> DMatrixView<'_, f32> {
        let action_dim = self.obs_action.nrows() - self.obs_dim;
        self.obs_action.rows(self.obs_dim, action_dim)
    }

    /// `s'`, S × B.
    #[must_use]
    pub fn next_obs(&self) -> DMatrixView<'_, f32> {
        self.next_obs_action.rows(0, self.obs_dim)
    }
}

impl ReplayMemory {
    /// An empty memory for `capacity` transitions.
    ///
    /// # Panics
    /// If `capacity` is zero.
    #[must_use]
    pub fn new(obs_dim: usize, action_dim: usize, capacity: usize) -> Self {
        assert!(capacity > 0, "a replay memory needs a positive capacity");
        let frame_slots = capacity + capacity / 16 + 2;
        Self {
            obs_dim,
            action_dim,
            capacity,
            frames: Vec::new(),
            frame_slots,
            next_frame: 0,
            start_frame: vec![0; capacity],
            actions: vec![0.0; capacity * action_dim],
            rewards: vec![0.0; capacity],
            terminals: vec![false; capacity],
            head: 0,
            len: 0,
            pushed: 0,
        }
    }

    #[must_use]
    pub fn len(&self) -> usize {
        self.len
    }

    #[must_use]
    pub fn is_empty(&self) -> bool {
        self.len == 0
    }

    #[must_use]
    pub fn capacity(&self) -> usize {
        self.capacity
    }

    #[must_use]
    pub fn obs_dim(&self) -> usize {
        self.obs_dim
    }

    #[must_use]
    pub fn action_dim(&self) -> usize {
        self.action_dim
    }

    /// Transitions ever pushed (including those since evicted).
    #[must_use]
    pub fn pushed(&self) -> u64 {
        self.pushed
    }

    /// Bytes held by the stored data (frames allocated so far plus the transition arrays).
    #[must_use]
    pub fn bytes(&self) -> usize {
        self.frames.len() * 4 + self.capacity * (8 + 4 * self.action_dim + 4 + 1)
    }

    /// Stores one transition; when full, the oldest is overwritten (FIFO). Values are stored
    /// as f32, so f32 input (a staged [`crate::methods`] trajectory) goes in unchanged.
    ///
    /// # Panics
    /// If a vector has the wrong length.
    pub fn push<T: Copy + Into<f64>>(
        &mut self,
        obs: &[T],
        action: &[T],
        reward: f64,
        next_obs: &[T],
        terminal: bool,
    ) {
        assert_eq!(obs.len(), self.obs_dim, "replay: observation of the wrong length");
        assert_eq!(next_obs.len(), self.obs_dim, "replay: next observation of the wrong length");
        assert_eq!(action.len(), self.action_dim, "replay: action of the wrong length");
        if self.len == self.capacity {
            self.len -= 1; // the slot at `head` is the oldest; it is overwritten below
        }
        let obs_frame = match self.next_frame.checked_sub(1) {
            Some(last) if self.pushed > 0 && self.frame_equals(last, obs) => last,
            _ => self.write_frame(obs),
        };
        self.write_frame(next_obs);
        let slot = self.head;
        self.start_frame[slot] = obs_frame;
        for (stored, &a) in
            self.actions[slot * self.action_dim..(slot + 1) * self.action_dim].iter_mut().zip(action)
        {
            *stored = a.into() as f32;
        }
        self.rewards[slot] = reward as f32;
        self.terminals[slot] = terminal;
        self.head = (self.head + 1) % self.capacity;
        self.len += 1;
        self.pushed += 1;
    }

    /// The frame of the oldest live transition (frames before it are free).
    fn oldest_live_frame(&self) -> u64 {
        if self.len == 0 {
            return self.next_frame;
        }
        self.start_frame[self.slot(0)]
    }

    /// The ring slot of the `index`-th stored transition, oldest first.
    fn slot(&self, index: usize) -> usize {
        (self.head + self.capacity - self.len + index) % self.capacity
    }

    fn frame(&self, frame: u64) -> &[f32] {
        let start = (frame % self.frame_slots as u64) as usize * self.obs_dim;
        &self.frames[start..start + self.obs_dim]
    }

    fn frame_equals<T: Copy + Into<f64>>(&self, frame: u64, obs: &[T]) -> bool {
        self.frame(frame).iter().zip(obs).all(|(&stored, &o)| stored.to_bits() == (o.into() as f32).to_bits())
    }

    fn write_frame<T: Copy + Into<f64>>(&mut self, obs: &[T]) -> u64 {
        // The frame being written must not land on one a live transition still reads.
        let oldest = self.oldest_live_frame().min(self.next_frame.saturating_sub(1));
        if self.next_frame - oldest >= self.frame_slots as u64 {
            self.grow_frames(oldest);
        }
        let number = self.next_frame;
        let start = (number % self.frame_slots as u64) as usize * self.obs_dim;
        if self.frames.len() < start + self.obs_dim {
            // Frames are allocated as they are first used, up to frame_slots.
            self.frames.resize(start + self.obs_dim, 0.0);
        }
        for (stored, &o) in self.frames[start..start + self.obs_dim].iter_mut().zip(obs) {
            *stored = o.into() as f32;
        }
        self.next_frame += 1;
        number
    }

    /// Makes the frame ring 1.5× larger, moving the live frames `oldest..next_frame`.
    fn grow_frames(&mut self, oldest: u64) {
        let new_slots = self.frame_slots + self.frame_slots / 2;
        let mut frames = vec![0.0; new_slots * self.obs_dim];
        for number in oldest..self.next_frame {
            let to = (number % new_slots as u64) as usize * self.obs_dim;
            frames[to..to + self.obs_dim].copy_from_slice(self.frame(number));
        }
        self.frames = frames;
        self.frame_slots = new_slots;
    }

    /// Draws `batch.size()` transition indices uniformly from `rng` — with replacement (TD3,
    /// SAC, C2HRL) or without (CERL) — and gathers them into `batch`.
    ///
    /// # Panics
    /// If the memory is empty, or holds fewer transitions than a batch without replacement needs.
    pub fn sample(&self, rng: &mut dyn RngCore, with_replacement: bool, batch: &mut Batch) {
        assert!(!self.is_empty(), "replay: sampling from an empty memory");
        let size = batch.size();
        let mut indices = std::mem::take(&mut batch.indices);
        indices.clear();
        if with_replacement {
            indices.extend((0..size).map(|_| rng.random_range(0..self.len)));
        } else {
            assert!(self.len >= size, "replay: {size} distinct samples from {} transitions", self.len);
            indices.extend(rand::seq::index::sample(rng, self.len, size));
        }
        self.gather(&indices, batch);
        batch.indices = indices;
    }

    /// Copies the transitions at `indices` (0 = oldest) into `batch`'s columns.
    ///
    /// # Panics
    /// If an index is out of range or `indices` and `batch` differ in size.
    pub fn gather(&self, indices: &[usize], batch: &mut Batch) {
        assert_eq!(indices.len(), batch.size(), "replay: gather size mismatch");
        self.gather_at(indices, batch, 0);
    }

    /// Copies the transitions at `indices` into `batch`'s columns from `first` on (a batch
    /// drawn from two memories, D-19's `hm.mix = fraction`).
    ///
    /// # Panics
    /// If an index is out of range or the columns run past the batch.
    pub fn gather_at(&self, indices: &[usize], batch: &mut Batch, first: usize) {
        assert!(first + indices.len() <= batch.size(), "replay: gather past the batch");
        let (s, a) = (self.obs_dim, self.action_dim);
        for (column, &index) in (first..).zip(indices) {
            assert!(index < self.len, "replay: index {index} out of {} transitions", self.len);
            let slot = self.slot(index);
            let frame = self.start_frame[slot];
            let mut current = batch.obs_action.column_mut(column);
            current.rows_mut(0, s).copy_from_slice(self.frame(frame));
            current.rows_mut(s, a).copy_from_slice(&self.actions[slot * a..(slot + 1) * a]);
            batch.next_obs_action.column_mut(column).rows_mut(0, s).copy_from_slice(self.frame(frame + 1));
            batch.rewards[column] = self.rewards[slot];
            batch.not_done[column] = if self.terminals[slot] { 0.0 } else { 1.0 };
        }
    }

    /// The `index`-th stored transition (0 = oldest), copied out.
    #[must_use]
    pub fn get(&self, index: usize) -> Option<StoredTransition> {
        (index < self.len).then(|| {
            let slot = self.slot(index);
            let frame = self.start_frame[slot];
            let a = self.action_dim;
            StoredTransition {
                obs: self.frame(frame).to_vec(),
                action: self.actions[slot * a..(slot + 1) * a].to_vec(),
                reward: self.rewards[slot],
                next_obs: self.frame(frame + 1).to_vec(),
                terminal: self.terminals[slot],
            }
        })
    }
}

/// One transition as stored (f32).
#[derive(Debug, Clone, PartialEq)]
pub struct StoredTransition {
    pub obs: Vec<f32>,
    pub action: Vec<f32>,
    pub reward: f32,
    pub next_obs: Vec<f32>,
    pub terminal: bool,
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;
    use rand_chacha::ChaCha8Rng;

    /// Episodes of the given lengths with observations [episode, step] and reward = step.
    fn fill(memory: &mut ReplayMemory, lengths: &[usize]) -> Vec<(Vec<f32>, f32, Vec<f32>, bool)> {
        let mut expected = Vec::new();
        for (episode, &length) in lengths.iter().enumerate() {
            for step in 0..length {
                let obs = [episode as f64, step as f64];
                let next = [episode as f64, (step + 1) as f64];
                let terminal = step + 1 == length && episode % 2 == 0;
                memory.push(&obs, &[step as f64 * 0.5], step as f64, &next, terminal);
                expected.push((
                    vec![obs[0] as f32, obs[1] as f32],
                    step as f32,
                    vec![next[0] as f32, next[1] as f32],
                    terminal,
                ));
            }
        }
        expected
    }

    #[test]
    fn transitions_come_back_as_stored_with_s_prime_from_the_next_frame() {
        let mut memory = ReplayMemory::new(2, 1, 100);
        let expected = fill(&mut memory, &[3, 1, 4]);
        assert_eq!(memory.len(), 8);
        for (index, (obs, reward, next, terminal)) in expected.iter().enumerate() {
            let t = memory.get(index).unwrap();
            assert_eq!(
                (&t.obs, t.reward, &t.next_obs, t.terminal),
                (obs, *reward, next, *terminal),
                "transition {index}"
            );
            assert_eq!(t.action, vec![*reward * 0.5]);
        }
        // Three episodes of 8 transitions need 8 + 3 frames, not 16.
        assert_eq!(memory.next_frame, 11);
    }

    #[test]
    fn a_full_memory_forgets_the_oldest_transitions_first() {
        let mut memory = ReplayMemory::new(2, 1, 5);
        let expected = fill(&mut memory, &[4, 4, 3]);
        assert_eq!(memory.len(), 5);
        assert_eq!(memory.pushed(), 11);
        for index in 0..5 {
            let t = memory.get(index).unwrap();
            let (obs, reward, next, terminal) = &expected[6 + index];
            assert_eq!((&t.obs, t.reward, &t.next_obs, t.terminal), (obs, *reward, next, *terminal));
        }
        assert!(memory.get(5).is_none());
    }

    #[test]
    fn very_short_episodes_grow_the_frame_ring_without_losing_transitions() {
        // Episodes of length 1 need two frames per transition: twice the initial headroom.
        let mut memory = ReplayMemory::new(2, 1, 64);
        let expected = fill(&mut memory, &[1; 200]);
        assert!(memory.frame_slots >= 2 * 64);
        for index in 0..64 {
            let t = memory.get(index).unwrap();
            assert_eq!((&t.obs, &t.next_obs), (&expected[136 + index].0, &expected[136 + index].2));
        }
    }

    #[test]
    fn sampling_is_determined_by_the_rng_and_gathers_columns() {
        let mut memory = ReplayMemory::new(2, 1, 100);
        fill(&mut memory, &[10, 10]);
        let mut batch = Batch::new(2, 1, 8);
        memory.sample(&mut ChaCha8Rng::seed_from_u64(1), true, &mut batch);
        let first = batch.obs_action.clone();
        memory.sample(&mut ChaCha8Rng::seed_from_u64(1), true, &mut batch);
        assert_eq!(batch.obs_action, first);
        for column in 0..8 {
            // obs = [episode, step], action = step/2, reward = step, s' = [episode, step+1].
            let step = batch.obs()[(1, column)];
            assert_eq!(batch.actions()[(0, column)], step * 0.5);
            assert_eq!(batch.rewards[column], step);
            assert_eq!(batch.next_obs()[(1, column)], step + 1.0);
            assert_eq!(batch.next_obs()[(0, column)], batch.obs()[(0, column)]);
        }
    }

    #[test]
    fn sampling_without_replacement_draws_distinct_transitions() {
        let mut memory = ReplayMemory::new(2, 1, 100);
        fill(&mut memory, &[16]);
        let mut batch = Batch::new(2, 1, 16);
        memory.sample(&mut ChaCha8Rng::seed_from_u64(2), false, &mut batch);
        let mut steps: Vec<i32> = (0..16).map(|c| batch.obs()[(1, c)] as i32).collect();
        steps.sort_unstable();
        assert_eq!(steps, (0..16).collect::<Vec<_>>());
    }

    #[test]
    fn terminal_flags_become_not_done_zero_and_time_limits_stay_one() {
        let mut memory = ReplayMemory::new(1, 1, 10);
        memory.push(&[0.0], &[0.0], 1.0, &[1.0], false); // time-limit end: d = 0
        memory.push(&[5.0], &[0.0], 1.0, &[6.0], true);
        let mut batch = Batch::new(1, 1, 2);
        memory.gather(&[0, 1], &mut batch);
        assert_eq!(batch.not_done, vec![1.0, 0.0]);
    }
}
