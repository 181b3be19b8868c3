//! Order statistics of timings and residuals: the one median and percentile every benchmark and
//! report uses (sorted with `total_cmp`, so a NaN sorts last instead of panicking).

/// The median (the upper one of an even count), 0 for no values; sorts `values`.
pub fn median(values: &mut [f64]) -> f64 {
    percentile(values, 0.5)
}

/// The `p`-quantile (0 ≤ p ≤ 1) by the nearest rank `round((n − 1) p)`, except that the median
/// of an even count is the upper middle value; 0 for no values; sorts `values`.
pub fn percentile(values: &mut [f64], p: f64) -> f64 {
    values.sort_by(f64::total_cmp);
    let n = values.len();
    if n == 0 {
        return 0.0;
    }
    let rank = if p == 0.5 { n / 2 } else { ((n - 1) as f64 * p.clamp(0.0, 1.0)).round() as usize };
    values[rank.min(n - 1)]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn medians_and_percentiles_by_rank() {
        assert_eq!(median(&mut [3.0, 1.0, 2.0]), 2.0);
        assert_eq!(median(&mut [4.0, 1.0, 3.0, 2.0]), 3.0);
        assert_eq!(median(&mut []), 0.0);
        let mut v: Vec<f64> = (0..101).map(f64::from).rev().collect();
        assert_eq!(percentile(&mut v, 0.99), 99.0);
        assert_eq!(percentile(&mut v, 0.0), 0.0);
        assert_eq!(percentile(&mut v, 1.0), 100.0);
        assert_eq!(median(&mut [f64::NAN, 1.0, 2.0]), 2.0);
    }
}
