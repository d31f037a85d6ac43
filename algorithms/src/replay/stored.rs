//! How a replay memory is serialised (checkpoints): only what was ever written.
//!
//! The memory allocates its transition arrays for its whole capacity up front, but until the
//! ring first wraps only the first `pushed` slots hold anything, so a checkpoint early in a
//! 1M-step run would carry megabytes of zeros. The stored form keeps the written prefix of each
//! array (frames are allocated as used already) and reading pads them back with zeros: the
//! memory that comes back is equal, field for field, to the one written.

use serde::{Deserialize, Deserializer, Serialize, Serializer};

use super::ReplayMemory;

/// The fields of a memory; `F`, `U`, `B` are borrowed slices when writing, vectors when reading.
#[derive(Serialize, Deserialize)]
struct Stored<F, U, B> {
    obs_dim: usize,
    action_dim: usize,
    capacity: usize,
    frames: F,
    frame_slots: usize,
    next_frame: u64,
    start_frame: U,
    actions: F,
    rewards: F,
    terminals: B,
    head: usize,
    len: usize,
    pushed: u64,
}

impl ReplayMemory {
    /// Transition slots ever written: a prefix of the ring until it wraps, then all of it.
    fn written(&self) -> usize {
        (self.pushed.min(self.capacity as u64)) as usize
    }
}

impl Serialize for ReplayMemory {
    fn serialize<S: Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
        let written = self.written();
        Stored {
            obs_dim: self.obs_dim,
            action_dim: self.action_dim,
            capacity: self.capacity,
            frames: self.frames.as_slice(),
            frame_slots: self.frame_slots,
            next_frame: self.next_frame,
            start_frame: &self.start_frame[..written],
            actions: &self.actions[..written * self.action_dim],
            rewards: &self.rewards[..written],
            terminals: &self.terminals[..written],
            head: self.head,
            len: self.len,
            pushed: self.pushed,
        }
        .serialize(serializer)
    }
}

impl<'de> Deserialize<'de> for ReplayMemory {
    fn deserialize<D: Deserializer<'de>>(deserializer: D) -> Result<Self, D::Error> {
        let s = Stored::<Vec<f32>, Vec<u64>, Vec<bool>>::deserialize(deserializer)?;
        let mut memory = Self {
            obs_dim: s.obs_dim,
            action_dim: s.action_dim,
            capacity: s.capacity,
            frames: s.frames,
            frame_slots: s.frame_slots,
            next_frame: s.next_frame,
            start_frame: s.start_frame,
            actions: s.actions,
            rewards: s.rewards,
            terminals: s.terminals,
            head: s.head,
            len: s.len,
            pushed: s.pushed,
        };
        let written = memory.written();
        let consistent = memory.capacity > 0
            && memory.len <= memory.capacity
            && memory.head < memory.capacity
            && memory.start_frame.len() == written
            && memory.rewards.len() == written
            && memory.terminals.len() == written
            && memory.actions.len() == written * memory.action_dim
            && memory.frames.len() <= memory.frame_slots * memory.obs_dim;
        if !consistent {
            return Err(serde::de::Error::custom("a replay memory whose arrays do not match its counters"));
        }
        let capacity = memory.capacity;
        memory.start_frame.resize(capacity, 0);
        memory.rewards.resize(capacity, 0.0);
        memory.terminals.resize(capacity, false);
        memory.actions.resize(capacity * memory.action_dim, 0.0);
        Ok(memory)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn encode(memory: &ReplayMemory) -> Vec<u8> {
        bincode::serde::encode_to_vec(memory, bincode::config::standard()).unwrap()
    }

    fn round_trip(memory: &ReplayMemory) -> ReplayMemory {
        bincode::serde::decode_from_slice(&encode(memory), bincode::config::standard()).unwrap().0
    }

    fn filled(capacity: usize, pushes: usize) -> ReplayMemory {
        let mut memory = ReplayMemory::new(3, 2, capacity);
        for i in 0..pushes {
            let x = i as f64;
            memory.push(&[x, x + 0.5, -x], &[0.1, -0.2], x, &[x + 1.0, x + 1.5, -x - 1.0], i % 7 == 6);
        }
        memory
    }

    #[test]
    fn a_memory_reads_back_equal_before_and_after_its_ring_wraps() {
        for pushes in [0, 5, 1_000, 2_500] {
            let memory = filled(1_000, pushes);
            assert_eq!(round_trip(&memory), memory, "{pushes} pushes");
        }
    }

    #[test]
    fn unwritten_slots_are_not_stored() {
        let (early, late) = (filled(100_000, 100), filled(100_000, 200));
        let per_transition = (encode(&late).len() - encode(&early).len()) as f64 / 100.0;
        // One observation frame (3 × 4 bytes), 2 × 4 action bytes, reward, terminal, frame
        // number: about 26 bytes, not the capacity's zeros.
        assert!((20.0..40.0).contains(&per_transition), "{per_transition} bytes per transition");
        assert!(encode(&early).len() < 10_000);
    }
}
