//! The summary of a set of trial records: `summary.json`.
//!
//! It is a function of the campaign identity and the set of records only (they are taken in
//! trial order, whatever order they come in), with no shard, host or time in it, so a
//! merged campaign's summary is byte for byte the one the unsharded run writes.

use std::collections::BTreeMap;

use serde::{Deserialize, Serialize};

use super::{Campaign, TrialRecord};

/// The campaign's figures.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Summary {
    /// The campaign summarised.
    pub campaign: Campaign,
    /// How many trials the records hold: N for a whole campaign, a shard's share for one.
    pub trials_run: u64,
    /// How many failed.
    pub failures: u64,
    /// failures / trials_run (0 when none ran).
    pub failure_rate: f64,
    /// The failed trials, in trial order, enough to replay each.
    pub failing: Vec<Failing>,
    /// Each metric's distribution over the trials that report it.
    pub metrics: BTreeMap<String, MetricStats>,
}

/// A failed trial.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Failing {
    /// k in 0..N (`--replay K`).
    pub index: u64,
    /// The trial's seed.
    pub seed: u64,
    /// Why it failed.
    pub reason: Option<String>,
}

/// One metric's distribution. Percentiles interpolate linearly between order statistics
/// (Hyndman & Fan type 7, numpy's default), so they match what an analyst recomputes.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct MetricStats {
    /// Trials reporting it.
    pub count: u64,
    /// Smallest value.
    pub min: f64,
    /// 5th percentile.
    pub p5: f64,
    /// Median.
    pub p50: f64,
    /// 95th percentile.
    pub p95: f64,
    /// Largest value.
    pub max: f64,
    /// Mean, summed in trial order.
    pub mean: f64,
}

impl Summary {
    /// Summarises `records` of `campaign`.
    pub fn of(campaign: &Campaign, records: &[TrialRecord]) -> Summary {
        let mut in_order: Vec<&TrialRecord> = records.iter().collect();
        in_order.sort_by_key(|r| r.index);
        let failing: Vec<Failing> = in_order
            .iter()
            .filter(|r| !r.passed)
            .map(|r| Failing {
                index: r.index,
                seed: r.seed,
                reason: r.reason.clone(),
            })
            .collect();
        let mut values: BTreeMap<&str, Vec<f64>> = BTreeMap::new();
        for record in &in_order {
            for (name, &value) in &record.metrics {
                values.entry(name).or_default().push(value);
            }
        }
        let trials_run = in_order.len() as u64;
        let failures = failing.len() as u64;
        Summary {
            campaign: campaign.clone(),
            trials_run,
            failures,
            failure_rate: if trials_run == 0 {
                0.0
            } else {
                failures as f64 / trials_run as f64
            },
            failing,
            metrics: values
                .into_iter()
                .map(|(name, v)| (name.to_string(), MetricStats::of(&v)))
                .collect(),
        }
    }
}

impl MetricStats {
    /// The distribution of `values` (not empty, all finite), which are in trial order.
    fn of(values: &[f64]) -> MetricStats {
        let mean = values.iter().sum::<f64>() / values.len() as f64;
        let mut sorted = values.to_vec();
        sorted.sort_by(f64::total_cmp);
        MetricStats {
            count: values.len() as u64,
            min: sorted[0],
            p5: percentile(&sorted, 0.05),
            p50: percentile(&sorted, 0.50),
            p95: percentile(&sorted, 0.95),
            max: sorted[sorted.len() - 1],
            mean,
        }
    }
}

/// The `q` quantile of ascending `sorted`, type 7.
fn percentile(sorted: &[f64], q: f64) -> f64 {
    let h = q * (sorted.len() - 1) as f64;
    let (lo, frac) = (h.floor() as usize, h.fract());
    match sorted.get(lo + 1) {
        Some(&next) if frac > 0.0 => sorted[lo] + frac * (next - sorted[lo]),
        _ => sorted[lo],
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn percentiles_match_numpy() {
        // numpy.percentile([1..=10], [5, 50, 95]) = 1.45, 5.5, 9.55
        let v: Vec<f64> = (1..=10).map(f64::from).collect();
        assert!((percentile(&v, 0.05) - 1.45).abs() < 1e-12);
        assert!((percentile(&v, 0.50) - 5.5).abs() < 1e-12);
        assert!((percentile(&v, 0.95) - 9.55).abs() < 1e-12);
        assert_eq!(percentile(&[3.0], 0.95), 3.0);
        let stats = MetricStats::of(&[4.0, 1.0, 3.0, 2.0]);
        assert_eq!(
            (stats.min, stats.max, stats.mean, stats.count),
            (1.0, 4.0, 2.5, 4)
        );
    }
}
