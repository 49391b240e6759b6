//! Axis ticks and number formatting shared by all figures.

/// One labelled tick, at `pos` in axis units (log10 of the value on a logarithmic axis).
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Tick {
    pub pos: f64,
    pub label: String,
}

/// The ticks of one axis: labelled major ticks and unlabelled minor ones (minor grid lines).
#[derive(Debug, Clone, Default, PartialEq)]
pub(crate) struct Ticks {
    pub major: Vec<Tick>,
    pub minor: Vec<f64>,
}

/// How tick values are chosen on a linear axis.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum StepKind {
    /// 1, 2, 5 × 10^k.
    Decimal,
    /// Like decimal below 10, then 15, 30, 45, 90, 180, 360, ... (angles in degrees).
    Degrees,
}

/// Candidate steps, ascending, covering `span / 50` to `span`.
fn candidate_steps(span: f64, kind: StepKind) -> Vec<f64> {
    let mut steps = Vec::new();
    let lo = (span / 50.0).log10().floor() as i32;
    let hi = span.log10().ceil() as i32 + 1;
    for e in lo..=hi {
        let p = 10f64.powi(e);
        for m in [1.0, 2.0, 5.0] {
            steps.push(m * p);
        }
    }
    if kind == StepKind::Degrees {
        steps.retain(|s| *s < 10.0 || (*s - 10.0).abs() < 1e-9);
        let mut d = 15.0;
        for m in [15.0, 30.0, 45.0, 90.0, 180.0] {
            steps.push(m);
            d = m;
        }
        while d < span * 2.0 {
            d *= 2.0;
            steps.push(d);
        }
    }
    steps.sort_by(f64::total_cmp);
    steps.dedup();
    steps
}

/// Linear ticks over `[lo, hi]`: the finest "nice" step giving at most `max_ticks` labels for
/// which `fits` accepts the labelled ticks (used to reject overlapping labels).
pub(crate) fn linear_ticks(
    lo: f64,
    hi: f64,
    max_ticks: usize,
    kind: StepKind,
    fits: &dyn Fn(&[Tick]) -> bool,
) -> Ticks {
    let span = hi - lo;
    if !(span.is_finite() && span > 0.0) {
        return Ticks::default();
    }
    let steps = candidate_steps(span, kind);
    let mut last = Ticks::default();
    for step in steps {
        let ticks = ticks_with_step(lo, hi, step);
        if ticks.major.len() > max_ticks.max(2) {
            continue;
        }
        if ticks.major.len() < 2 || fits(&ticks.major) {
            return ticks;
        }
        last = ticks;
    }
    last
}

fn ticks_with_step(lo: f64, hi: f64, step: f64) -> Ticks {
    let eps = step * 1e-9;
    let first = ((lo - eps) / step).ceil() as i64;
    let last = ((hi + eps) / step).floor() as i64;
    let values: Vec<f64> = (first..=last)
        .map(|k| snap(k as f64 * step, step))
        .collect();
    let labels = format_ticks(&values, step);
    let major = values
        .iter()
        .zip(labels)
        .map(|(&pos, label)| Tick { pos, label })
        .collect();
    Ticks {
        major,
        minor: Vec::new(),
    }
}

/// Rounds `v` to a multiple of `step`'s last significant decimal, turning -0 into 0.
fn snap(v: f64, step: f64) -> f64 {
    if v.abs() < step * 1e-6 {
        return 0.0;
    }
    let d = decimals_for_step(step);
    let f = 10f64.powi(d as i32);
    if d > 0 && d < 15 {
        (v * f).round() / f
    } else {
        v
    }
}

/// The number of decimals needed to print multiples of `step` exactly.
fn decimals_for_step(step: f64) -> usize {
    let step = step.abs();
    if !(step.is_finite() && step > 0.0) {
        return 0;
    }
    for d in 0..15usize {
        let scaled = step * 10f64.powi(d as i32);
        if (scaled - scaled.round()).abs() <= 1e-6 * scaled.max(1.0) {
            return d;
        }
    }
    15
}

/// Formats tick values that are multiples of `step`: fixed decimals chosen from the step, or
/// engineering notation (exponent a multiple of 3, common to the axis) for very large or very
/// small values. Never prints binary-rounding noise such as `0.30000000000000004`.
pub(crate) fn format_ticks(values: &[f64], step: f64) -> Vec<String> {
    let max_abs = values.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    let exponent = if max_abs >= 1e5 || (max_abs > 0.0 && max_abs < 1e-3) {
        (max_abs.log10() / 3.0).floor() as i32 * 3
    } else {
        0
    };
    let scale = 10f64.powi(exponent);
    let decimals = decimals_for_step(step / scale);
    values
        .iter()
        .map(|&v| {
            if v.abs() < step * 1e-6 {
                return "0".to_owned();
            }
            let mantissa = fix_minus(&format!("{:.*}", decimals, v / scale));
            if exponent == 0 {
                mantissa
            } else {
                format!("{mantissa}e{}", fix_minus(&exponent.to_string()))
            }
        })
        .collect()
}

/// Typographic minus sign (U+2212) instead of the hyphen.
pub(crate) fn fix_minus(s: &str) -> String {
    s.replace('-', "\u{2212}")
}

/// Formats `v` with `sig` significant digits; engineering notation outside [1e-3, 1e5).
pub(crate) fn format_significant(v: f64, sig: usize) -> String {
    if !v.is_finite() {
        return if v.is_nan() {
            "n/a".to_owned()
        } else if v > 0.0 {
            "∞".to_owned()
        } else {
            "\u{2212}∞".to_owned()
        };
    }
    if v == 0.0 {
        return "0".to_owned();
    }
    let sig = sig.clamp(1, 15) as i32;
    // Round first so that 999.96 with 3 digits becomes 1.00e3, not 1000.0.
    let mag = v.abs().log10().floor() as i32;
    let rounded = round_to_significant(v, sig, mag);
    let mag = rounded.abs().log10().floor() as i32;
    if (-3..5).contains(&mag) {
        let decimals = (sig - 1 - mag).max(0) as usize;
        fix_minus(&format!("{:.*}", decimals, rounded))
    } else {
        let exponent = mag.div_euclid(3) * 3;
        let mantissa = rounded / 10f64.powi(exponent);
        let decimals = (sig - 1 - (mag - exponent)).max(0) as usize;
        format!(
            "{}e{}",
            fix_minus(&format!("{:.*}", decimals, mantissa)),
            fix_minus(&exponent.to_string())
        )
    }
}

fn round_to_significant(v: f64, sig: i32, mag: i32) -> f64 {
    let p = sig - 1 - mag;
    if p >= 0 {
        let f = 10f64.powi(p);
        (v * f).round() / f
    } else {
        let f = 10f64.powi(-p);
        (v / f).round() * f
    }
}

/// Formats `v` with exactly `decimals` decimals (typographic minus, no "-0").
pub(crate) fn format_fixed(v: f64, decimals: usize) -> String {
    if !v.is_finite() {
        return format_significant(v, 3);
    }
    let s = format!("{:.*}", decimals.min(15), v);
    let is_zero = s
        .trim_start_matches('-')
        .chars()
        .all(|c| c == '0' || c == '.');
    if is_zero {
        s.trim_start_matches('-').to_owned()
    } else {
        fix_minus(&s)
    }
}

/// Label of a decade 10^d on a logarithmic axis.
fn decade_label(value: f64) -> String {
    let d = value.log10().round() as i32;
    if (-3..=4).contains(&d) {
        format_fixed(value, (-d).max(0) as usize)
    } else {
        format!("1e{}", fix_minus(&d.to_string()))
    }
}

/// Ticks for a logarithmic axis spanning `[lo, hi]` in log10 units: labelled decades, with
/// 2 and 5 labelled too on short spans, and minor grid lines at 2..9 × each decade. Spans
/// under half a decade get linear nice values placed logarithmically.
pub(crate) fn log_ticks(lo: f64, hi: f64, fits: &dyn Fn(&[Tick]) -> bool) -> Ticks {
    let span = hi - lo;
    if !(span.is_finite() && span > 0.0) {
        return Ticks::default();
    }
    let eps = 1e-9;
    if span < 0.5 {
        let (a, b) = (10f64.powf(lo), 10f64.powf(hi));
        let lin = linear_ticks(a, b, 6, StepKind::Decimal, &|_| true);
        let major: Vec<Tick> = lin
            .major
            .into_iter()
            .filter(|t| t.pos > 0.0)
            .map(|t| Tick {
                pos: t.pos.log10(),
                label: t.label,
            })
            .collect();
        return Ticks {
            major,
            minor: Vec::new(),
        };
    }
    let d0 = (lo - eps).floor() as i32;
    let d1 = (hi + eps).ceil() as i32;
    let in_range = |u: f64| u >= lo - eps && u <= hi + eps;
    let mut minor = Vec::new();
    for d in d0..=d1 {
        for m in 2..=9 {
            let u = (f64::from(m) * 10f64.powi(d)).log10();
            if in_range(u) {
                minor.push(u);
            }
        }
    }
    let decades: Vec<Tick> = (d0..=d1)
        .map(f64::from)
        .filter(|&u| in_range(u))
        .map(|u| Tick {
            pos: u,
            label: decade_label(10f64.powf(u)),
        })
        .collect();
    let with_multiples = |ms: &[f64]| -> Vec<Tick> {
        let mut out = Vec::new();
        for d in d0..=d1 {
            for &m in ms {
                let value = m * 10f64.powi(d);
                let u = value.log10();
                if in_range(u) {
                    let label = if m == 1.0 {
                        decade_label(value)
                    } else {
                        format_significant(value, 1)
                    };
                    out.push(Tick { pos: u, label });
                }
            }
        }
        out
    };
    let mut candidates = Vec::new();
    if span < 2.0 {
        candidates.push(with_multiples(&[1.0, 2.0, 5.0]));
    }
    if span < 1.2 {
        candidates.insert(0, with_multiples(&[1.0, 2.0, 3.0, 5.0]));
        candidates.insert(
            0,
            with_multiples(&[1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0, 8.0, 9.0]),
        );
    }
    candidates.push(decades.clone());
    // Very wide spans: every second or third decade.
    for every in [2usize, 3, 5] {
        candidates.push(decades.iter().step_by(every).cloned().collect());
    }
    for major in candidates {
        if major.len() >= 2 && fits(&major) {
            return Ticks { major, minor };
        }
    }
    Ticks {
        major: decades,
        minor,
    }
}

/// Expands `[lo, hi]` by `margin` of its span on each side; a degenerate range becomes a
/// small interval around its value.
pub(crate) fn with_margin(lo: f64, hi: f64, margin: f64) -> (f64, f64) {
    let span = hi - lo;
    if span > 0.0 && span.is_finite() {
        (lo - margin * span, hi + margin * span)
    } else {
        let half = if lo == 0.0 { 1.0 } else { lo.abs() * 0.1 };
        (lo - half, hi + half)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn no_binary_noise_in_tick_labels() {
        let t = linear_ticks(0.0, 1.0, 11, StepKind::Decimal, &|_| true);
        let labels: Vec<_> = t.major.iter().map(|t| t.label.as_str()).collect();
        assert_eq!(
            labels,
            [
                "0", "0.1", "0.2", "0.3", "0.4", "0.5", "0.6", "0.7", "0.8", "0.9", "1.0"
            ]
        );
    }

    #[test]
    fn negative_ticks_use_minus_sign_and_no_negative_zero() {
        let t = linear_ticks(-1.0, 1.0, 5, StepKind::Decimal, &|_| true);
        let labels: Vec<_> = t.major.iter().map(|t| t.label.as_str()).collect();
        assert_eq!(labels, ["\u{2212}1.0", "\u{2212}0.5", "0", "0.5", "1.0"]);
    }

    #[test]
    fn large_and_small_values_use_engineering_notation() {
        let t = linear_ticks(0.0, 2e6, 5, StepKind::Decimal, &|_| true);
        let labels: Vec<_> = t.major.iter().map(|t| t.label.as_str()).collect();
        assert_eq!(labels, ["0", "0.5e6", "1.0e6", "1.5e6", "2.0e6"]);
        let t = linear_ticks(0.0, 2e-4, 5, StepKind::Decimal, &|_| true);
        let labels: Vec<_> = t.major.iter().map(|t| t.label.as_str()).collect();
        assert_eq!(
            labels,
            [
                "0",
                "50e\u{2212}6",
                "100e\u{2212}6",
                "150e\u{2212}6",
                "200e\u{2212}6"
            ]
        );
    }

    #[test]
    fn degree_ticks_use_angle_steps() {
        let t = linear_ticks(-180.0, 0.0, 6, StepKind::Degrees, &|_| true);
        let labels: Vec<_> = t.major.iter().map(|t| t.label.as_str()).collect();
        assert_eq!(
            labels,
            [
                "\u{2212}180",
                "\u{2212}135",
                "\u{2212}90",
                "\u{2212}45",
                "0"
            ]
        );
    }

    #[test]
    fn log_ticks_label_decades() {
        let t = log_ticks(0.0, 3.0, &|_| true);
        let labels: Vec<_> = t.major.iter().map(|t| t.label.as_str()).collect();
        assert_eq!(labels, ["1", "10", "100", "1000"]);
        assert_eq!(t.minor.len(), 8 * 3);
    }

    #[test]
    fn significant_formatting() {
        assert_eq!(format_significant(12.345, 3), "12.3");
        assert_eq!(format_significant(0.012345, 3), "0.0123");
        assert_eq!(format_significant(999.96, 3), "1000");
        assert_eq!(format_significant(1.5e6, 3), "1.50e6");
        assert_eq!(format_significant(-2.5e-5, 2), "\u{2212}25e\u{2212}6");
        assert_eq!(format_fixed(-0.0001, 2), "0.00");
    }
}
