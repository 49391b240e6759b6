//! How a number is written in a message: compactly, so that `1e-300` does not become three
//! hundred zeros, yet with every digit it needs to differ from the limit it is compared with.

/// [`format_number`] of `value`, with every digit it needs to differ from `other` when the two
/// differ but would print alike: a message comparing a value with its limit never reads
/// "10000 s is out of range: at most 10000 s".
pub fn format_distinct(value: f64, other: f64) -> String {
    let shown = format_number(value);
    if value != other && shown == format_number(other) {
        if (1e-4..1e7).contains(&value.abs()) {
            format!("{value}")
        } else {
            format!("{value:e}")
        }
    } else {
        shown
    }
}

/// A number for a message, rounded to 10 significant digits and then printed in its shortest
/// form: plain when that is short (`0.25`, `1400000`, `0.235` rather than
/// `0.23500000000000001`), scientific otherwise (`1e-300`, `9.36981041e-8`), so that it stays
/// readable.
pub fn format_number(value: f64) -> String {
    if value == 0.0 || !value.is_finite() {
        return format!("{value}");
    }
    let rounded: f64 = format!("{value:.9e}").parse().unwrap_or(value);
    if (1e-4..1e7).contains(&rounded.abs()) {
        format!("{rounded}")
    } else {
        format!("{rounded:e}")
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn numbers_stay_short() {
        assert_eq!(format_number(0.25), "0.25");
        assert_eq!(format_number(1.4e6), "1400000");
        assert_eq!(format_number(1e-300), "1e-300");
        assert_eq!(format_number(1e300), "1e300");
        assert_eq!(format_number(-2e-9), "-2e-9");
        assert_eq!(format_number(0.0), "0");
        assert_eq!(format_number(f64::NAN), "NaN");
        assert_eq!(format_number(f64::NEG_INFINITY), "-inf");
        assert_eq!(format_number(0.23500000000000001), "0.235");
        assert_eq!(format_number(0.0010000000000000009), "0.001");
        assert_eq!(format_number(9.369810415671285e-8), "9.369810416e-8");
    }
}
