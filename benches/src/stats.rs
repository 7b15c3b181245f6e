//! Order statistics for the result tables.

/// Median, 90th percentile and maximum of a sample (NaN-free values only).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct Quantiles {
    /// Number of values.
    pub count: usize,
    /// Median (linear interpolation between order statistics).
    pub median: f64,
    /// 90th percentile (linear interpolation).
    pub p90: f64,
    /// Largest value.
    pub max: f64,
}

impl Quantiles {
    /// Quantiles of the finite values in `values`; None when there are none.
    pub fn of(values: impl IntoIterator<Item = f64>) -> Option<Self> {
        let mut v: Vec<f64> = values.into_iter().filter(|x| x.is_finite()).collect();
        if v.is_empty() {
            return None;
        }
        v.sort_by(f64::total_cmp);
        Some(Self {
            count: v.len(),
            median: quantile_sorted(&v, 0.5),
            p90: quantile_sorted(&v, 0.9),
            max: v[v.len() - 1],
        })
    }
}

/// The q-quantile (0 ≤ q ≤ 1) of ascending `sorted`, interpolating linearly between order
/// statistics (the "type 7" definition of R and NumPy). NaN for an empty slice.
pub fn quantile_sorted(sorted: &[f64], q: f64) -> f64 {
    match sorted.len() {
        0 => f64::NAN,
        1 => sorted[0],
        n => {
            let h = q.clamp(0.0, 1.0) * (n - 1) as f64;
            let lo = h.floor() as usize;
            let hi = (lo + 1).min(n - 1);
            sorted[lo] + (h - lo as f64) * (sorted[hi] - sorted[lo])
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn quantiles_of_one_to_eleven_are_the_textbook_values() {
        let q = Quantiles::of((1..=11).map(f64::from)).unwrap();
        assert_eq!(q.count, 11);
        assert_eq!(q.median, 6.0);
        assert_eq!(q.p90, 10.0);
        assert_eq!(q.max, 11.0);
    }

    #[test]
    fn quantiles_interpolate_and_ignore_non_finite_values() {
        let q = Quantiles::of([4.0, f64::NAN, 1.0, 2.0, 3.0, f64::INFINITY]).unwrap();
        assert_eq!(q.count, 4);
        assert!((q.median - 2.5).abs() < 1e-15);
        assert!((q.p90 - 3.7).abs() < 1e-12);
        assert!(Quantiles::of([f64::NAN]).is_none());
    }
}
