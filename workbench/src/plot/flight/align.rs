//! Putting one series on another's sample times: truth and estimate are logged at different
//! instants, so truth is interpolated (linearly) onto the estimate's times before they are
//! subtracted.

/// `values` (sampled at the increasing times `t_s`) linearly interpolated at each of
/// `at_s`; NaN outside the sampled span, where nothing is known, and where fewer than two
/// samples exist.
pub fn interpolate(t_s: &[f64], values: &[f64], at_s: &[f64]) -> Vec<f64> {
    let n = t_s.len().min(values.len());
    let (t_s, values) = (&t_s[..n], &values[..n]);
    at_s.iter()
        .map(|&t| {
            if n < 2 || !(t >= t_s[0] && t <= t_s[n - 1]) {
                return f64::NAN;
            }
            // The first sample at or after t; t_s[0] <= t so i >= 1 unless t == t_s[0].
            let i = t_s.partition_point(|&s| s < t).max(1);
            let (t0, t1) = (t_s[i - 1], t_s[i]);
            let (v0, v1) = (values[i - 1], values[i]);
            if t1 > t0 {
                v0 + (v1 - v0) * (t - t0) / (t1 - t0)
            } else {
                v1
            }
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn between_samples_is_a_straight_line() {
        let got = interpolate(&[0.0, 1.0, 3.0], &[0.0, 10.0, 30.0], &[0.0, 0.25, 2.0, 3.0]);
        assert_eq!(got, vec![0.0, 2.5, 20.0, 30.0]);
    }

    #[test]
    fn outside_the_span_is_unknown() {
        let got = interpolate(&[1.0, 2.0], &[5.0, 6.0], &[0.5, 2.5, f64::NAN]);
        assert!(got.iter().all(|v| v.is_nan()), "{got:?}");
        assert!(interpolate(&[1.0], &[5.0], &[1.0])[0].is_nan());
    }

    #[test]
    fn repeated_times_do_not_divide_by_zero() {
        let got = interpolate(&[0.0, 1.0, 1.0, 2.0], &[0.0, 1.0, 5.0, 6.0], &[1.0, 1.5]);
        assert_eq!(got, vec![1.0, 5.5]);
    }
}
