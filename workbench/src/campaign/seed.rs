//! Trial seeds. Trial k's seed is a function of (campaign seed, k) and nothing else — not
//! the worker, the shard or the order trials finish in — so a campaign split any way gives
//! the same trials, and any one of them can be rebuilt alone (`--replay K`).

/// SplitMix64's increment, the golden ratio in 64 bits.
const GOLDEN_GAMMA: u64 = 0x9e37_79b9_7f4a_7c15;

/// SplitMix64's output mix (Steele, Lea & Flood 2014; Vigna's `splitmix64.c`): bijective,
/// with full avalanche, so neighbouring inputs give unrelated outputs.
fn mix(x: u64) -> u64 {
    let mut z = x;
    z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    z ^ (z >> 31)
}

/// The seed of trial `index`: output `index` (0-based) of SplitMix64 seeded with
/// `campaign_seed`. SplitMix64's state advances by a constant, so any output is reached in
/// one step, which is what lets trials be seeded out of order.
pub fn trial_seed(campaign_seed: u64, index: u64) -> u64 {
    mix(campaign_seed.wrapping_add(GOLDEN_GAMMA.wrapping_mul(index.wrapping_add(1))))
}

/// The stream a trial's dispersion is drawn from. It is keyed apart from the trial seed
/// itself, which the runner hands to the simulator, so the vehicle draw and the simulator's
/// noise never share numbers.
pub(crate) fn dispersion_rng(trial_seed: u64) -> rand_pcg::Pcg64Mcg {
    // "disperse" in ASCII: a fixed key, never to change, or every stored campaign's draws
    // would no longer replay.
    const KEY: u64 = 0x6469_7370_6572_7365;
    let hi = mix(trial_seed ^ KEY);
    let lo = mix(hi.wrapping_add(GOLDEN_GAMMA));
    rand_pcg::Pcg64Mcg::new((u128::from(hi) << 64) | u128::from(lo))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn trial_seeds_are_the_splitmix64_sequence() {
        // The first outputs of splitmix64.c seeded with 0 (Vigna's reference values).
        assert_eq!(trial_seed(0, 0), 0xe220_a839_7b1d_cdaf);
        assert_eq!(trial_seed(0, 1), 0x6e78_9e6a_a1b9_65f4);
        assert_eq!(trial_seed(0, 2), 0x06c4_5d18_8009_454f);
    }

    #[test]
    fn neighbouring_seeds_and_trials_differ() {
        let seeds: std::collections::BTreeSet<u64> = (0..4)
            .flat_map(|s| (0..1000).map(move |k| trial_seed(s, k)))
            .collect();
        assert_eq!(seeds.len(), 4000);
    }
}
