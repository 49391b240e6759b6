//! Position commands: the 1 mm step and the tabulated profile (linearly interpolated).
//!
//! One file per concept: this one holds the command; `profile` the tabulated profile and the
//! limits of its file.

mod profile;

pub use profile::{
    DEFAULT_PROFILE_CSV, MAX_PROFILE_BYTES, MAX_PROFILE_COMMAND_MM, MAX_PROFILE_ROWS,
    ProfileLimits, ProfileTable,
};

/// A rod-position command `x_cmd(t)` in m, and its slope in m/s.
#[derive(Debug, Clone, PartialEq)]
pub enum Command {
    /// `amplitude` from `time` on, zero before.
    Step {
        /// Time of the step, s.
        time: f64,
        /// Height of the step, m.
        amplitude: f64,
    },
    /// A tabulated profile, linearly interpolated; held constant outside its time range.
    Profile(ProfileTable),
}

impl Command {
    /// The command and its slope at `time`: (m, m/s).
    pub fn value_and_rate(&self, time: f64) -> (f64, f64) {
        match self {
            Command::Step {
                time: t0,
                amplitude,
            } => {
                if time >= *t0 {
                    (*amplitude, 0.0)
                } else {
                    (0.0, 0.0)
                }
            }
            Command::Profile(table) => table.value_and_rate(time),
        }
    }

    /// Times where the command or its slope jumps (a profile's slope jumps at every node).
    pub fn breakpoints(&self) -> Vec<f64> {
        match self {
            Command::Step { time, .. } => vec![*time],
            Command::Profile(table) => table.times.clone(),
        }
    }

    /// Times where a right-hand side that reads the command jumps: where the command jumps,
    /// and, if `rate_used` (the slope enters the right-hand side, as with velocity
    /// feed-forward), where its slope jumps too. A profile is continuous, so without
    /// `rate_used` its nodes are only kinks (C0), which an adaptive method steps across at
    /// the cost of a slightly smaller step, and none is returned.
    pub fn discontinuities(&self, rate_used: bool) -> Vec<f64> {
        match self {
            Command::Step { time, .. } => vec![*time],
            Command::Profile(_) if rate_used => self.breakpoints(),
            Command::Profile(_) => Vec::new(),
        }
    }

    /// Smallest and largest value the command takes, m.
    pub fn range(&self) -> (f64, f64) {
        match self {
            Command::Step { amplitude, .. } => (amplitude.min(0.0), amplitude.max(0.0)),
            Command::Profile(table) => table.range(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::io::Read;

    #[test]
    fn builtin_profile_loads_in_metres() {
        let p = ProfileTable::builtin().unwrap();
        assert_eq!(p.times().len(), 4001);
        assert_eq!(p.end_time(), 40.0);
        let (lo, hi) = p.range();
        assert!((lo + 0.075).abs() < 1e-12 && (hi - 0.075).abs() < 1e-12);
    }

    #[test]
    fn interpolation_is_linear_between_nodes_and_held_outside() {
        let p = ProfileTable::new(vec![0.0, 1.0, 3.0], vec![0.0, 2.0, -2.0]).unwrap();
        assert_eq!(p.value_and_rate(0.5), (1.0, 2.0));
        assert_eq!(p.value_and_rate(2.0), (0.0, -2.0));
        assert_eq!(p.value_and_rate(1.0), (2.0, -2.0));
        assert_eq!(p.value_and_rate(-1.0), (0.0, 0.0));
        assert_eq!(p.value_and_rate(5.0), (-2.0, 0.0));
    }

    #[test]
    fn guessed_segment_equals_the_binary_search_on_uniform_and_uneven_tables() {
        let uniform = ProfileTable::builtin().unwrap();
        let uneven = ProfileTable::new(
            (0..200).map(|i| (i as f64).powi(3) * 1e-4).collect(),
            (0..200).map(|i| (i as f64).sin()).collect(),
        )
        .unwrap();
        for table in [&uniform, &uneven] {
            let (t0, t1) = (table.times()[0], table.end_time());
            // The slope of each segment is that of its two nodes, as interpolated.
            for (k, pair) in table.times().windows(2).enumerate() {
                let middle = 0.5 * (pair[0] + pair[1]);
                let (value, rate) = table.value_and_rate(middle);
                let x = &table.positions[k..k + 2];
                assert_eq!(rate, (x[1] - x[0]) / (pair[1] - pair[0]));
                assert!(
                    (value - 0.5 * (x[0] + x[1])).abs()
                        <= 1e-12 * x[0].abs().max(x[1].abs()).max(1e-3)
                );
            }
            for k in 1..20_000 {
                let time = t0 + (t1 - t0) * k as f64 / 20_000.0;
                let expected = table.times().partition_point(|&t| t <= time) - 1;
                assert_eq!(table.segment_start(time, t0), expected, "t = {time}");
            }
            // Exactly on the nodes too.
            for &time in &table.times()[1..table.times().len() - 1] {
                let expected = table.times().partition_point(|&t| t <= time) - 1;
                assert_eq!(table.segment_start(time, t0), expected, "node {time}");
            }
        }
    }

    #[test]
    fn step_command_jumps_at_its_time() {
        let c = Command::Step {
            time: 0.1,
            amplitude: 1e-3,
        };
        assert_eq!(c.value_and_rate(0.0999), (0.0, 0.0));
        assert_eq!(c.value_and_rate(0.1), (1e-3, 0.0));
        assert_eq!(c.breakpoints(), vec![0.1]);
    }

    #[test]
    fn bad_files_give_line_numbers() {
        let cases = [
            ("time_s,rod_position_command_mm\n0,0\n1,x\n", "line 3"),
            ("time_s,rod_position_command_mm\n0,0\n0,1\n", "line 3"),
            ("time_s,rod_position_command_mm\n0,0\n1,NaN\n", "line 3"),
            ("time_s,rod_position_command_mm\n0,0\n1,2,3\n", "line 3"),
            ("time_s,position_m\n0,0\n1,1\n", "line 1"),
            ("time_s,rod_position_command_mm\n0,0\n", "at least two"),
            ("", "header"),
        ];
        for (text, expected) in cases {
            let err = ProfileTable::from_csv_reader(text.as_bytes(), Some("f.csv")).unwrap_err();
            assert!(err.to_string().contains(expected), "{text:?}: {err}");
            assert!(err.to_string().contains("f.csv"));
        }
    }

    #[test]
    fn line_numbers_count_blank_lines_and_the_header() {
        let text = "time_s,rod_position_command_mm\n0,0\n\n1,1\n2,oops\n";
        let err = ProfileTable::from_csv_reader(text.as_bytes(), None).unwrap_err();
        assert!(err.to_string().contains("line 5"), "{err}");
        let err = ProfileTable::from_csv_reader("\n\n".as_bytes(), None).unwrap_err();
        assert!(err.to_string().contains("empty"), "{err}");
    }

    #[test]
    fn row_and_byte_limits_refuse_large_files() {
        let mut text = String::from("time_s,rod_position_command_mm\n");
        for k in 0..100 {
            text.push_str(&format!("{k},0\n"));
        }
        assert!(ProfileTable::from_csv_reader_with_limit(text.as_bytes(), None, 100).is_ok());
        let err = ProfileTable::from_csv_reader_with_limit(text.as_bytes(), None, 99).unwrap_err();
        assert!(err.to_string().contains("line 101"), "{err}");
        assert!(err.to_string().contains("more than 99 data rows"), "{err}");

        let limits = ProfileLimits {
            max_rows: 1000,
            max_bytes: text.len() as u64,
        };
        assert!(ProfileTable::from_csv_reader_with_limits(text.as_bytes(), None, limits).is_ok());
        let limits = ProfileLimits {
            max_bytes: 64,
            ..limits
        };
        let err =
            ProfileTable::from_csv_reader_with_limits(text.as_bytes(), None, limits).unwrap_err();
        assert!(
            err.to_string()
                .contains("larger than the limit of 64 bytes"),
            "{err}"
        );
        // An endless line of zeros is refused once the limit is read.
        let zeros = std::io::repeat(0).take(1 << 20);
        let limits = ProfileLimits {
            max_rows: 10,
            max_bytes: 4096,
        };
        assert!(ProfileTable::from_csv_reader_with_limits(zeros, None, limits).is_err());
    }

    #[test]
    fn interpolation_never_panics_at_odd_times() {
        let p = ProfileTable::new(vec![0.0, 1.0], vec![0.0, 1.0]).unwrap();
        for t in [
            f64::NAN,
            f64::INFINITY,
            f64::NEG_INFINITY,
            -0.0,
            1e-320,
            1.0 - 1e-16,
        ] {
            let (x, rate) = p.value_and_rate(t);
            assert!(x.is_finite() && rate.is_finite(), "{t}");
        }
        assert!(ProfileTable::new(vec![0.0], vec![0.0]).is_err());
        assert!(ProfileTable::new(vec![0.0, 0.0], vec![0.0, 1.0]).is_err());
        assert!(ProfileTable::new(vec![0.0, 1.0], vec![0.0]).is_err());
        assert!(ProfileTable::new(vec![0.0, f64::NAN], vec![0.0, 1.0]).is_err());
    }
}
