//! The figures a document prints, read from the document itself, so that a test checks the
//! page and the page cannot drift from what the model computes.
//!
//! A test names a phrase of the document (which must appear in it verbatim) and gives the
//! value of every figure printed in it, in order and in the printed unit; each value must
//! round to the printed figure: lie within half a unit of its last printed digit (13.45 %
//! takes 13.445 ..= 13.455). Tables are read row by row the same way.

// Shared by several test files, each using a part of it; a failed read of the document is
// a test failure like any other.
#![allow(dead_code, clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use ema_solver::model::Model;
use ema_system::TraceSink;
use std::path::PathBuf;

/// A document of the repository.
pub struct Doc {
    name: &'static str,
    text: String,
}

/// One printed figure: its text, its value and half a unit of its last printed digit.
#[derive(Debug, Clone, PartialEq)]
pub struct Printed {
    /// As printed.
    pub text: String,
    /// Its value.
    pub value: f64,
    /// Half a unit of its last printed digit.
    pub half_unit: f64,
}

impl Printed {
    /// The figure `text` (`13.45`, `−3.09`, `3.8e-10`, `+7382`), or `None` if it is none.
    pub fn parse(text: &str) -> Option<Self> {
        let normal = text.trim().replace('\u{2212}', "-");
        let (mantissa, exponent) = match normal.split_once(['e', 'E']) {
            Some((m, e)) => (m, e.parse::<i32>().ok()?),
            None => (normal.as_str(), 0),
        };
        let digits = mantissa.trim_start_matches(['-', '+']);
        if digits.is_empty() || !digits.chars().all(|c| c.is_ascii_digit() || c == '.') {
            return None;
        }
        let decimals = digits.split_once('.').map_or(0, |(_, d)| d.len()) as i32;
        let value: f64 = normal.parse().ok()?;
        Some(Self {
            text: text.trim().to_owned(),
            value,
            half_unit: 0.5 * 10f64.powi(exponent - decimals),
        })
    }

    /// Whether `value` rounds to this figure.
    pub fn holds(&self, value: f64) -> bool {
        (value - self.value).abs() <= self.half_unit * (1.0 + 1e-9)
    }

    /// Checks that `value` rounds to this figure, naming `what` if not.
    pub fn check(&self, what: &str, value: f64) {
        assert!(
            self.holds(value),
            "{what}: the document prints {} but the model gives {value}",
            self.text
        );
    }
}

/// The figures printed in `text`, in order: numbers not glued to a word (`R20`, `ζ₁` and
/// `x_cmd` hold none), with a leading minus (`-` or `−`) or plus kept.
pub fn figures_in(text: &str) -> Vec<Printed> {
    let chars: Vec<char> = text.chars().collect();
    let mut found = Vec::new();
    let mut i = 0;
    while i < chars.len() {
        let c = chars[i];
        let glued = i > 0 && (chars[i - 1].is_alphanumeric() || chars[i - 1] == '_');
        if c.is_ascii_digit() && !glued {
            let mut start = i;
            if i > 0 && matches!(chars[i - 1], '-' | '\u{2212}' | '+') {
                let before = if i > 1 { Some(chars[i - 2]) } else { None };
                if before.is_none_or(|b| !b.is_alphanumeric()) {
                    start = i - 1;
                }
            }
            let mut end = i;
            while end < chars.len() && (chars[end].is_ascii_digit() || chars[end] == '.') {
                end += 1;
            }
            // An exponent: `e` or `E`, an optional sign, digits.
            if end < chars.len() && matches!(chars[end], 'e' | 'E') {
                let mut k = end + 1;
                if k < chars.len() && matches!(chars[k], '-' | '+' | '\u{2212}') {
                    k += 1;
                }
                if k < chars.len() && chars[k].is_ascii_digit() {
                    while k < chars.len() && chars[k].is_ascii_digit() {
                        k += 1;
                    }
                    end = k;
                }
            }
            // A trailing `.` ends a sentence, not a number.
            while end > i && chars[end - 1] == '.' {
                end -= 1;
            }
            // A number glued to a word after it is part of a symbol (`2π`), not a figure.
            let symbol = end < chars.len() && (chars[end].is_alphabetic() || chars[end] == '_');
            let token: String = chars[start..end].iter().collect();
            if let Some(p) = Printed::parse(&token).filter(|_| !symbol) {
                found.push(p);
            }
            i = end.max(i + 1);
        } else if c.is_alphanumeric() || c == '_' {
            // Skip the word, digits glued to it included.
            while i < chars.len() && (chars[i].is_alphanumeric() || chars[i] == '_') {
                i += 1;
            }
        } else {
            i += 1;
        }
    }
    found
}

impl Doc {
    /// `docs/{name}` of the repository (found above the crate that runs the test).
    pub fn read(name: &'static str) -> Self {
        let path: PathBuf = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
            .ancestors()
            .map(|dir| dir.join("docs").join(name))
            .find(|path| path.is_file())
            .unwrap_or_else(|| panic!("no docs/{name} above {}", env!("CARGO_MANIFEST_DIR")));
        let text =
            std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
        Self { name, text }
    }

    /// The whole text.
    pub fn text(&self) -> &str {
        &self.text
    }

    /// Checks that the document says `phrase` (line breaks and runs of spaces count as one
    /// space), and that each figure printed in it is the model's: `values` in order, in the
    /// printed units.
    pub fn check(&self, phrase: &str, values: &[f64]) {
        let flat = |text: &str| text.split_whitespace().collect::<Vec<_>>().join(" ");
        let phrase = flat(phrase);
        assert!(
            flat(&self.text).contains(&phrase),
            "docs/{} no longer says: {phrase}",
            self.name
        );
        let printed = figures_in(&phrase);
        assert_eq!(
            printed.len(),
            values.len(),
            "`{phrase}` prints {} figures ({:?}); the test gives {}",
            printed.len(),
            printed.iter().map(|p| &p.text).collect::<Vec<_>>(),
            values.len()
        );
        for (p, v) in printed.iter().zip(values) {
            p.check(&format!("docs/{}: `{phrase}`", self.name), *v);
        }
    }

    /// The body rows of the Markdown table whose header row is `header` (the whole line),
    /// each cell trimmed (the separator row left out).
    pub fn table(&self, header: &str) -> Vec<Vec<String>> {
        let mut lines = self.text.lines().skip_while(|l| l.trim() != header);
        assert!(
            lines.next().is_some(),
            "docs/{} has no table headed `{header}`",
            self.name
        );
        lines
            .skip(1)
            .take_while(|l| l.starts_with('|'))
            .map(|l| {
                l.trim()
                    .trim_matches('|')
                    .split('|')
                    .map(|c| c.trim().to_owned())
                    .collect()
            })
            .collect()
    }
}

/// One sample of a run: its time, state, inputs and signals.
#[derive(Debug, Clone)]
struct Sample {
    time: f64,
    state: Vec<f64>,
    inputs: Vec<f64>,
    signals: Vec<f64>,
}

/// Every sample of a run, by name: what a figure over a run's time series is computed from.
#[derive(Debug, Default)]
pub struct Recorded {
    states: Vec<String>,
    inputs: Vec<String>,
    signals: Vec<String>,
    samples: Vec<Sample>,
}

impl TraceSink for Recorded {
    fn begin(&mut self, model: &Model) {
        self.states = model.state_names().to_vec();
        self.inputs = model.input_names().to_vec();
        self.signals = model.signal_names().to_vec();
    }

    fn record(&mut self, time: f64, state: &[f64], inputs: &[f64], signals: &[f64]) {
        self.samples.push(Sample {
            time,
            state: state.to_vec(),
            inputs: inputs.to_vec(),
            signals: signals.to_vec(),
        });
    }
}

impl Recorded {
    /// `(time, value)` of the state, input or signal `name` at every sample.
    pub fn series(&self, name: &str) -> Vec<(f64, f64)> {
        let find = |names: &[String]| names.iter().position(|n| n == name);
        let value = |sample: &Sample| {
            if let Some(i) = find(&self.states) {
                sample.state[i]
            } else if let Some(i) = find(&self.inputs) {
                sample.inputs[i]
            } else if let Some(i) = find(&self.signals) {
                sample.signals[i]
            } else {
                panic!("the run has no quantity `{name}`")
            }
        };
        self.samples.iter().map(|s| (s.time, value(s))).collect()
    }

    /// The value of `name` at the sample nearest to `time`.
    pub fn at(&self, name: &str, time: f64) -> f64 {
        self.series(name)
            .into_iter()
            .min_by(|a, b| (a.0 - time).abs().total_cmp(&(b.0 - time).abs()))
            .map(|(_, v)| v)
            .unwrap()
    }
}

/// The largest `|value|` of `series` at or after `from`, and its time.
pub fn largest_after(series: &[(f64, f64)], from: f64) -> (f64, f64) {
    series
        .iter()
        .filter(|(t, _)| *t >= from)
        .map(|(t, v)| (*t, v.abs()))
        .fold(
            (f64::NAN, 0.0),
            |best, (t, v)| if v > best.1 { (t, v) } else { best },
        )
}

/// The RMS of `series` at or after `from`.
pub fn rms_after(series: &[(f64, f64)], from: f64) -> f64 {
    let values: Vec<f64> = series
        .iter()
        .filter(|(t, _)| *t >= from)
        .map(|(_, v)| *v)
        .collect();
    (values.iter().map(|v| v * v).sum::<f64>() / values.len() as f64).sqrt()
}

/// The one figure printed in `cell` (a table cell).
pub fn cell(cell: &str) -> Printed {
    let found = figures_in(cell);
    assert_eq!(found.len(), 1, "the cell `{cell}` should print one figure");
    found.into_iter().next().unwrap()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn figures_are_read_with_their_precision() {
        let found = figures_in(
            "overshoot 13.45 % → 15.93 %, −3.09 dB, 3.8e-10 of R20·α, +7382 N, ζ₁ 0.0138.",
        );
        let texts: Vec<&str> = found.iter().map(|p| p.text.as_str()).collect();
        assert_eq!(
            texts,
            ["13.45", "15.93", "−3.09", "3.8e-10", "+7382", "0.0138"]
        );
        assert_eq!(found[2].value, -3.09);
        assert!((found[3].half_unit - 0.5e-11).abs() < 1e-25);
        assert!(found[0].holds(13.4549) && !found[0].holds(13.4551));
    }
}
