//! [`Num`]: numbers in messages, readable whatever their size.

/// Displays an `f64` for a human: plain decimal (shortest round-trip digits) between 10⁻⁴ and
/// 10⁹, scientific notation outside (so `1e300` is not printed as 301 digits).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Num(pub f64);

impl std::fmt::Display for Num {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let v = self.0;
        let a = v.abs();
        if v == 0.0 || !v.is_finite() || (1e-4..1e9).contains(&a) {
            write!(f, "{v}")
        } else {
            write!(f, "{v:e}")
        }
    }
}

#[cfg(test)]
mod tests {
    use super::Num;

    #[test]
    fn huge_and_tiny_numbers_are_short() {
        assert_eq!(Num(1e300).to_string(), "1e300");
        assert_eq!(Num(-1.5e-12).to_string(), "-1.5e-12");
        assert_eq!(Num(0.25).to_string(), "0.25");
        assert_eq!(Num(123456.5).to_string(), "123456.5");
        assert_eq!(Num(f64::NAN).to_string(), "NaN");
        assert_eq!(Num(f64::NEG_INFINITY).to_string(), "-inf");
    }
}
