//! The high-value memory HM (§7.3, §7.11, Alg. 1 lines 17–26 and 34–42): which episodes enter
//! it (θ, D-16; the EA's margin, D-17), what leaves a full one (D-18), and how a learner's
//! minibatches mix it with the shared memory M (D-19).

use rand::{Rng, RngCore};
use rand_chacha::ChaCha8Rng;

use super::config::{HmConfig, HmEviction, HmMix, HmThreshold};
use super::ucb::AgentStatus;
use crate::agents::BatchSource;
use crate::methods::Trajectory;
use crate::replay::{Batch, ReplayMemory};

/// HM and its admission threshold.
#[derive(Debug, Clone)]
pub(super) struct HighValueMemory {
    /// θ (by default min_j F_j) as of the current iteration's start (D-16).
    pub(super) threshold: f64,
    pub(super) memory: ReplayMemory,
    /// HM's episodes with their returns, in admission order (`c2hrl.hm.eviction =
    /// lowest_return` only: HM is rebuilt from them after each admission).
    pub(super) episodes: Vec<(f64, Trajectory)>,
}

impl HighValueMemory {
    /// An empty HM of `capacity` transitions, admitting anything until its first threshold.
    pub(super) fn new(obs_dim: usize, action_dim: usize, capacity: usize) -> Self {
        Self {
            threshold: f64::NEG_INFINITY,
            memory: ReplayMemory::new(obs_dim, action_dim, capacity.max(1)),
            episodes: Vec::new(),
        }
    }

    /// θ for the iteration about to start, from the pool's fitness (D-16).
    pub(super) fn set_threshold(&mut self, status: &[AgentStatus], rule: HmThreshold) {
        self.threshold = hm_threshold(status, rule);
    }

    /// Alg. 1 lines 19–25: copies a complete episode of return `episode_return` into HM if it
    /// is admitted ([`admits`]), evicting by `c2hrl.hm.eviction`; the transitions it copied.
    pub(super) fn admit(
        &mut self,
        episode_return: f64,
        transitions: &Trajectory,
        ea_previous_max: Option<f64>,
        config: &HmConfig,
    ) -> usize {
        if !admits(episode_return, self.threshold, ea_previous_max, config.ea_margin) {
            return 0;
        }
        let hm = &mut self.memory;
        match config.eviction {
            HmEviction::Fifo => transitions.push_into(hm),
            HmEviction::LowestReturn => {
                self.episodes.push((episode_return, transitions.clone()));
                keep_highest_returns(&mut self.episodes, hm.capacity());
                *hm = ReplayMemory::new(hm.obs_dim(), hm.action_dim(), hm.capacity());
                for (_, kept) in &self.episodes {
                    kept.push_into(hm);
                }
            }
        }
        transitions.len()
    }

    /// The transitions HM holds.
    pub(super) fn len(&self) -> usize {
        self.memory.len()
    }

    /// HM's transitions, for the minibatches ([`PoolBatches`]).
    pub(super) fn memory(&self) -> &ReplayMemory {
        &self.memory
    }
}

/// The HM admission rule (§7.11, D-16, D-17): an episode of return R enters HM if
/// R ≥ θ (by default min_j F_j); an EA episode must also beat the EA's previous generation's best f′
/// by more than the margin F_t (always true while f′ = −∞).
#[must_use]
pub fn admits(episode_return: f64, threshold: f64, ea_previous_max: Option<f64>, ea_margin: f64) -> bool {
    episode_return >= threshold && ea_previous_max.is_none_or(|f_prev| episode_return - f_prev > ea_margin)
}

/// θ of D-16 from the pool's fitness before the iteration: its minimum (an undefined F_i,
/// D-6, counts for nothing), its maximum, or −∞ for none.
#[must_use]
pub fn hm_threshold(status: &[AgentStatus], rule: HmThreshold) -> f64 {
    let defined = status.iter().map(|s| s.fitness).filter(|f| !f.is_nan());
    match rule {
        HmThreshold::MinFitness => defined.fold(f64::INFINITY, f64::min),
        HmThreshold::MaxFitness => defined.fold(f64::NEG_INFINITY, f64::max),
        HmThreshold::None => f64::NEG_INFINITY,
    }
}

/// D-18's `lowest_return`: drops whole episodes, the lowest return first (the oldest among
/// equals), while they hold more than `capacity` transitions; the last episode always stays
/// (a ring of `capacity` then keeps its end).
fn keep_highest_returns(kept: &mut Vec<(f64, Trajectory)>, capacity: usize) {
    let mut held: usize = kept.iter().map(|(_, t)| t.len()).sum();
    while held > capacity && kept.len() > 1 {
        let lowest = kept.iter().enumerate().min_by(|a, b| a.1.0.total_cmp(&b.1.0)).map_or(0, |(i, _)| i);
        held -= kept.remove(lowest).1.len();
    }
}

/// Minibatches for one RL agent while HM holds more than h_t transitions: the whole batch
/// from HM with probability q, else from M (D-19), or round(q·B) samples from HM and the
/// rest from M (`hm.mix = fraction`). Counted in samples, so the logged fraction is the share
/// of samples from HM under either rule.
pub(super) struct PoolBatches<'a> {
    pub(super) shared: &'a ReplayMemory,
    pub(super) high_value: Option<&'a ReplayMemory>,
    pub(super) min_size: usize,
    pub(super) prob: f64,
    pub(super) mix: HmMix,
    pub(super) coins: &'a mut ChaCha8Rng,
    pub(super) from_high_value: usize,
    pub(super) drawn: usize,
    pub(super) indices: Vec<usize>,
}

impl BatchSource for PoolBatches<'_> {
    fn fill(&mut self, rng: &mut dyn RngCore, batch: &mut Batch) {
        let size = batch.size();
        self.drawn += size;
        let hm = self.high_value.filter(|hm| hm.len() > self.min_size);
        match (self.mix, hm) {
            (HmMix::WholeBatch, hm) => {
                let u: f64 = self.coins.random();
                match hm {
                    Some(hm) if u < self.prob => {
                        self.from_high_value += size;
                        hm.sample(rng, true, batch);
                    }
                    _ => self.shared.sample(rng, true, batch),
                }
            }
            (HmMix::Fraction, None) => self.shared.sample(rng, true, batch),
            (HmMix::Fraction, Some(hm)) => {
                let from_hm = ((self.prob * size as f64).round() as usize).min(size);
                self.from_high_value += from_hm;
                self.indices.clear();
                self.indices.extend((0..from_hm).map(|_| rng.random_range(0..hm.len())));
                hm.gather_at(&self.indices, batch, 0);
                self.indices.clear();
                self.indices.extend((from_hm..size).map(|_| rng.random_range(0..self.shared.len())));
                self.shared.gather_at(&self.indices, batch, from_hm);
            }
        }
    }

    fn len(&self) -> usize {
        self.shared.len()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::seeding::stream;

    #[test]
    fn rl_episodes_need_only_beat_the_weakest_fitness() {
        assert!(admits(50.0, 50.0, None, 10.0));
        assert!(!admits(49.9, 50.0, None, 10.0));
    }

    /// D-16's alternatives: θ is the pool's highest fitness, or nothing; an undefined
    /// fitness (D-6) counts for neither end.
    #[test]
    fn the_hm_threshold_follows_its_rule() {
        let status = [-50.0, 300.0, f64::NAN].map(AgentStatus::new);
        assert_eq!(hm_threshold(&status, HmThreshold::MinFitness), -50.0);
        assert_eq!(hm_threshold(&status, HmThreshold::MaxFitness), 300.0);
        assert_eq!(hm_threshold(&status, HmThreshold::None), f64::NEG_INFINITY);
        assert!(admits(-1e9, hm_threshold(&status, HmThreshold::None), None, 10.0));
    }

    /// Appendix A: an EA episode enters HM only when it beats both thresholds.
    #[test]
    fn ea_episodes_must_also_beat_the_previous_generation_by_the_margin() {
        assert!(admits(100.0, 0.0, Some(f64::NEG_INFINITY), 10.0));
        assert!(admits(100.0, 0.0, Some(89.9), 10.0));
        assert!(!admits(100.0, 0.0, Some(90.0), 10.0));
        assert!(!admits(100.0, 150.0, Some(0.0), 10.0));
    }

    /// Appendix A: no minibatch comes from HM while it holds h_t transitions or fewer.
    #[test]
    fn batches_come_from_the_high_value_memory_only_once_it_is_large_enough() {
        let (mut shared, mut hm) = (ReplayMemory::new(1, 1, 100), ReplayMemory::new(1, 1, 100));
        for i in 0..10 {
            shared.push(&[0.0], &[0.0], 0.0, &[0.0], false);
            hm.push(&[f64::from(i) + 1.0], &[0.0], 1.0, &[0.0], false);
        }
        let mut coins = stream(0, "coins");
        let mut rng = stream(0, "sample");
        let mut batch = Batch::new(1, 1, 4);
        let mut draw = |min_size: usize, prob: f64, rng: &mut ChaCha8Rng, coins: &mut ChaCha8Rng| {
            let mut source = PoolBatches {
                shared: &shared,
                high_value: Some(&hm),
                min_size,
                prob,
                mix: HmMix::WholeBatch,
                coins,
                from_high_value: 0,
                drawn: 0,
                indices: Vec::new(),
            };
            for _ in 0..200 {
                source.fill(rng, &mut batch);
            }
            source.from_high_value / 4
        };
        assert_eq!(draw(10, 1.0, &mut rng, &mut coins), 0, "|HM| = h_t: never sampled");
        let from_hm = draw(9, 0.4, &mut rng, &mut coins);
        assert!((50..110).contains(&from_hm), "about 40% of 200 batches, got {from_hm}");
    }

    /// D-18's alternative: a full HM loses its lowest-return episodes, not its oldest
    /// transitions. Episodes of 4 transitions, capacity 10: returns 5, 1, 9 hold 12, so the
    /// return-1 episode goes; then an 8 makes 12 again and the 5 goes.
    #[test]
    fn lowest_return_eviction_drops_whole_episodes_lowest_first() {
        let episode = || {
            let mut t = Trajectory::new(1, 1);
            for _ in 0..4 {
                t.push(&[0.0], &[0.0], 0.0, &[0.0], false);
            }
            t
        };
        let mut kept = Vec::new();
        for r in [5.0, 1.0, 9.0] {
            kept.push((r, episode()));
            keep_highest_returns(&mut kept, 10);
        }
        assert_eq!(kept.iter().map(|e| e.0).collect::<Vec<_>>(), [5.0, 9.0]);
        kept.push((8.0, episode()));
        keep_highest_returns(&mut kept, 10);
        assert_eq!(kept.iter().map(|e| e.0).collect::<Vec<_>>(), [9.0, 8.0], "admission order kept");
        let mut tie = vec![(3.0, episode()), (3.0, episode()), (3.0, episode())];
        keep_highest_returns(&mut tie, 10);
        assert_eq!(tie.len(), 2, "the oldest of equals goes first");
    }

    /// D-19's alternative: every batch holds round(q·B) HM samples, first, and M fills the rest;
    /// while HM is too small it is all M. (HM's rewards are 1, M's 0.)
    #[test]
    fn a_fraction_mix_puts_q_b_hm_samples_in_every_batch() {
        let (mut shared, mut hm) = (ReplayMemory::new(1, 1, 100), ReplayMemory::new(1, 1, 100));
        for _ in 0..10 {
            shared.push(&[0.0], &[0.0], 0.0, &[0.0], false);
            hm.push(&[1.0], &[0.0], 1.0, &[0.0], false);
        }
        let (mut coins, mut rng) = (stream(0, "coins"), stream(0, "sample"));
        let mut batch = Batch::new(1, 1, 10);
        let mut source = PoolBatches {
            shared: &shared,
            high_value: Some(&hm),
            min_size: 5,
            prob: 0.3,
            mix: HmMix::Fraction,
            coins: &mut coins,
            from_high_value: 0,
            drawn: 0,
            indices: Vec::new(),
        };
        for _ in 0..5 {
            source.fill(&mut rng, &mut batch);
            assert_eq!(batch.rewards, [1.0, 1.0, 1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0]);
        }
        assert_eq!((source.from_high_value, source.drawn), (15, 50));
        source.min_size = 10;
        source.fill(&mut rng, &mut batch);
        assert!(batch.rewards.iter().all(|&r| r == 0.0), "|HM| = h_t: all from M");
    }
}
