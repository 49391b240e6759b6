//! Property tests of the three parsers that read user input — the TOML parameter document
//! ([`EmaParameters::from_toml_str`]), a `--set KEY=VALUE` setting
//! ([`EmaParameters::apply_setting`]) and the command-profile CSV
//! ([`ProfileTable::from_csv_reader`]): whatever the input (arbitrary text, arbitrary bytes,
//! or structured near-misses built from valid keys and tricky values), each returns a value
//! or a typed error with a one-line message, and never panics.
//!
//! `cargo fuzz` needs a nightly toolchain, which this project does not use; these tests are
//! its substitute (see docs/robustness.md).
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use ema_solver::system::OdeSystem;
use ema_system::{Actuator, Command, EmaError, EmaParameters, ProfileTable};
const STATE_COUNT: usize = 14;

use proptest::prelude::*;

/// An error's message must be one non-empty line.
fn assert_one_line(error: &EmaError) {
    let text = error.to_string();
    assert!(!text.is_empty());
    assert!(!text.contains('\n') && !text.contains('\r'), "{text:?}");
}

/// What a successful parse must satisfy: a valid parameter set that round-trips.
fn assert_valid(parameters: &EmaParameters) {
    parameters.validate().unwrap();
    let text = parameters.to_commented_toml().unwrap();
    assert_eq!(&EmaParameters::from_toml_str(&text).unwrap(), parameters);
}

fn check_toml(text: &str) {
    match EmaParameters::from_toml_str(text) {
        Ok(parameters) => assert_valid(&parameters),
        Err(error) => {
            assert_one_line(&error);
            assert!(
                matches!(error, EmaError::ParameterFile { .. }),
                "document errors are located: {error:?}"
            );
            assert!(matches!(
                error.root(),
                EmaError::Toml { .. }
                    | EmaError::UnknownKey { .. }
                    | EmaError::Setting { .. }
                    | EmaError::Parameter(_)
            ));
        }
    }
}

fn check_setting(setting: &str) {
    let mut parameters = EmaParameters::default();
    match parameters.apply_setting(setting) {
        Ok(()) => assert_valid(&parameters),
        Err(error) => {
            assert_one_line(&error);
            assert!(matches!(
                error,
                EmaError::UnknownKey { .. } | EmaError::Setting { .. } | EmaError::Parameter(_)
            ));
            // A refused setting changes nothing.
            assert_eq!(parameters, EmaParameters::default());
        }
    }
}

fn check_csv(bytes: &[u8]) {
    match ProfileTable::from_csv_reader(bytes, Some("p.csv")) {
        Ok(table) => {
            let times = table.times();
            assert!(times.len() >= 2);
            assert_eq!(times.len(), table.positions().len());
            assert!(times.windows(2).all(|w| w[0] < w[1]));
            assert!(table.positions().iter().all(|x| x.is_finite()));
            for t in [f64::NAN, -1e300, times[0], table.end_time(), 1e300] {
                let (x, rate) = table.value_and_rate(t);
                assert!(x.is_finite() && !rate.is_nan());
            }
        }
        Err(error) => {
            assert_one_line(&error);
            let EmaError::Profile { line, .. } = error else {
                panic!("not a profile error: {error:?}");
            };
            let lines = bytes.iter().filter(|&&b| b == b'\n' || b == b'\r').count() + 1;
            assert!(line <= lines, "line {line} of {lines}");
        }
    }
}

/// A key: valid, valid with a typo, a bare section, a misplaced field, or nonsense.
fn key() -> impl Strategy<Value = String> {
    let keys = EmaParameters::keys();
    let valid = prop::sample::select(keys.clone());
    let mutated = (
        prop::sample::select(keys.clone()),
        any::<prop::sample::Index>(),
        any::<char>(),
    )
        .prop_map(|(k, i, c)| {
            let mut chars: Vec<char> = k.chars().collect();
            let at = i.index(chars.len());
            chars[at] = c;
            chars.into_iter().collect()
        });
    let field_only = prop::sample::select(keys)
        .prop_map(|k| k.rsplit('.').next().unwrap_or_default().to_owned());
    prop_oneof![
        6 => valid,
        2 => mutated,
        1 => field_only,
        1 => prop::sample::select(vec!["motor", "prsm", "load", "", ".", "prsm.", ".lead"])
            .prop_map(str::to_owned),
        1 => "[a-z_.]{0,24}",
    ]
}

/// A float across every magnitude and sign, and the special values.
fn wild_float() -> impl Strategy<Value = f64> {
    prop_oneof![
        4 => (-300i32..300, 1.0f64..10.0, any::<bool>())
            .prop_map(|(e, m, negative)| {
                let v = m * 10f64.powi(e);
                if negative { -v } else { v }
            }),
        2 => 0.0f64..1.0,
        1 => Just(0.0),
        1 => Just(-0.0),
        1 => Just(f64::NAN),
        1 => Just(f64::INFINITY),
        1 => Just(f64::NEG_INFINITY),
        1 => Just(f64::MIN_POSITIVE),
        1 => Just(f64::MAX),
        1 => any::<f64>(),
    ]
}

/// A value as TOML (or `--set`) text: numbers of every kind, booleans, strings, arrays,
/// tables, dates and junk.
fn value_text() -> impl Strategy<Value = String> {
    prop_oneof![
        4 => wild_float().prop_map(|v| format!("{v:?}")),
        2 => wild_float().prop_map(|v| format!("{v:e}")),
        2 => any::<i64>().prop_map(|v| v.to_string()),
        1 => any::<bool>().prop_map(|v| v.to_string()),
        1 => prop::sample::select(vec![
            "nan", "+inf", "-inf", "1e400", "-1e400", ".5", "5.", "1_000", "0x10", "1e", "--1",
            "\"lvdt\"", "\"motor\"", "\"hall\"", "lvdt", "motor", "'lvdt'", "[1, 2]", "{a = 1}",
            "1979-05-27", "true false", "\"unterminated", "[", "{", "=", "", " ",
        ])
        .prop_map(str::to_owned),
        1 => "\\PC{0,16}",
    ]
}

/// A TOML-like document: section headers (valid or not), key = value lines, junk lines.
fn toml_document() -> impl Strategy<Value = String> {
    let header = prop::sample::select(vec![
        "[motor]",
        "[controller]",
        "[gear]",
        "[prsm]",
        "[structure]",
        "[load]",
        "[bogus]",
        "[[prsm]]",
        "[prsm.sub]",
        "[prsm",
        "",
    ])
    .prop_map(str::to_owned);
    let field = prop::sample::select(EmaParameters::keys())
        .prop_map(|k| k.rsplit('.').next().unwrap_or_default().to_owned());
    let line = prop_oneof![
        3 => (field, value_text()).prop_map(|(k, v)| format!("{k} = {v}")),
        2 => (key(), value_text()).prop_map(|(k, v)| format!("{k} = {v}")),
        1 => header,
        1 => "\\PC{0,30}",
        1 => Just("# comment".to_owned()),
    ];
    prop::collection::vec(line, 0..12).prop_map(|lines| lines.join("\n"))
}

/// A CSV-like file: a header (right or wrong), rows of tricky cells and separators, mixed
/// line endings.
fn csv_document() -> impl Strategy<Value = String> {
    let header = prop::sample::select(vec![
        "time_s,rod_position_command_mm",
        "time_s,rod_position_command_mm",
        "time_s,rod_position_command_mm",
        "time_s,rod_position_command_mm",
        "Time [s], Command [mm]",
        "time,x_mm",
        "time_s,position_m",
        "time_s",
        "time_s,rod_position_command_mm,extra",
        "0,0",
        "",
        "\u{feff}time_s,command_mm",
        "\"time_s\",\"command_mm\"",
    ])
    .prop_map(str::to_owned);
    let cell = prop_oneof![
        4 => (0u32..100_000).prop_map(|k| format!("{}", f64::from(k) * 1e-3)),
        2 => wild_float().prop_map(|v| format!("{v}")),
        1 => prop::sample::select(vec![
            "", " ", "NaN", "inf", "-inf", "abc", "1e999", "\"1\"", "\"1,2\"", "\"a\nb\"", "1 2",
            "0x1", "+.5", "-0",
        ])
        .prop_map(str::to_owned),
        1 => "\\PC{0,8}",
    ];
    let separator = prop::sample::select(vec![",", ",", ",", ";", "\t", ",,"]);
    let row = prop::collection::vec((cell, separator), 0..4).prop_map(|cells| {
        let mut text = String::new();
        for (i, (cell, separator)) in cells.iter().enumerate() {
            if i > 0 {
                text.push_str(separator);
            }
            text.push_str(cell);
        }
        text
    });
    let ending = prop::sample::select(vec!["\n", "\n", "\r\n", "\n\n", "\r"]);
    (
        header,
        prop::collection::vec((row, ending), 0..20),
        any::<bool>(),
    )
        .prop_map(|(header, rows, sorted_times)| {
            let mut text = format!("{header}\n");
            for (k, (row, ending)) in rows.into_iter().enumerate() {
                if sorted_times {
                    // Mostly well-formed files, so that the row checks are reached.
                    text.push_str(&format!("{},{}", k, row.len()));
                } else {
                    text.push_str(&row);
                }
                text.push_str(ending);
            }
            text
        })
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(256))]

    #[test]
    fn toml_never_panics_on_arbitrary_text(text in "\\PC{0,200}") {
        check_toml(&text);
    }

    #[test]
    fn toml_never_panics_on_arbitrary_bytes(bytes in prop::collection::vec(any::<u8>(), 0..300)) {
        check_toml(&String::from_utf8_lossy(&bytes));
    }

    #[test]
    fn toml_never_panics_on_structured_documents(text in toml_document()) {
        check_toml(&text);
    }

    #[test]
    fn merging_over_non_default_parameters_never_panics(
        settings in prop::collection::vec((key(), value_text()), 0..4),
        text in toml_document(),
    ) {
        let mut parameters = EmaParameters::default();
        for (k, v) in &settings {
            let _ = parameters.apply_setting(&format!("{k}={v}"));
        }
        let before = parameters;
        match parameters.merge_toml_str(&text) {
            Ok(()) => assert_valid(&parameters),
            Err(error) => {
                assert_one_line(&error);
                prop_assert_eq!(parameters, before);
            }
        }
    }

    #[test]
    fn settings_never_panic_on_arbitrary_text(text in "\\PC{0,80}") {
        check_setting(&text);
    }

    #[test]
    fn settings_never_panic_on_keys_with_tricky_values(
        key in key(),
        value in value_text(),
        separator in prop::sample::select(vec!["=", " = ", "==", "=\n", ":"]),
    ) {
        check_setting(&format!("{key}{separator}{value}"));
    }

    #[test]
    fn valid_numbers_on_numeric_keys_apply_or_name_the_key(
        key in prop::sample::select(EmaParameters::keys()),
        value in wild_float(),
    ) {
        let mut parameters = EmaParameters::default();
        match parameters.set_number(&key, value) {
            Ok(()) => {
                assert_valid(&parameters);
                prop_assert_eq!(parameters.number(&key).unwrap().to_bits(), value.to_bits());
            }
            Err(error) => {
                assert_one_line(&error);
                // Either not a numeric key, or the message names the key (or, for a derived
                // quantity, the key it is charged to).
                let text = error.to_string();
                let section = key.split('.').next().unwrap_or_default();
                prop_assert!(
                    text.contains(&key) || text.contains("is not a number")
                        || text.contains(section),
                    "{}", text
                );
            }
        }
    }

    #[test]
    fn csv_never_panics_on_arbitrary_bytes(bytes in prop::collection::vec(any::<u8>(), 0..400)) {
        check_csv(&bytes);
    }

    #[test]
    fn csv_never_panics_on_arbitrary_text(text in "\\PC{0,200}") {
        check_csv(text.as_bytes());
    }

    #[test]
    fn csv_never_panics_on_csv_like_text(text in csv_document()) {
        check_csv(text.as_bytes());
    }

    #[test]
    fn csv_row_limit_is_exact(rows in 2usize..60, limit in 2usize..60) {
        let mut text = String::from("time_s,rod_position_command_mm\n");
        for k in 0..rows {
            text.push_str(&format!("{k},{k}\n"));
        }
        let result = ProfileTable::from_csv_reader_with_limit(text.as_bytes(), None, limit);
        if rows <= limit {
            prop_assert_eq!(result.unwrap().times().len(), rows);
        } else {
            let error = result.unwrap_err();
            let EmaError::Profile { line, .. } = error else { panic!("{error:?}") };
            // The header is line 1, data row k (1-based) is line k + 1.
            prop_assert_eq!(line, limit + 2);
        }
    }

    #[test]
    fn interpolation_never_panics_and_stays_in_range(
        mut times in prop::collection::vec(-1e6f64..1e6, 2..30),
        positions in prop::collection::vec(-1.0f64..1.0, 30),
        probe in any::<f64>(),
    ) {
        times.sort_by(f64::total_cmp);
        times.dedup();
        prop_assume!(times.len() >= 2);
        let positions = positions[..times.len()].to_vec();
        let table = ProfileTable::new(times, positions.clone()).unwrap();
        let (x, _) = table.value_and_rate(probe);
        let (lo, hi) = table.range();
        prop_assert!(x >= lo - 1e-9 && x <= hi + 1e-9, "{} not in [{}, {}]", x, lo, hi);
    }

    /// Any parameter set that validates builds an actuator whose right-hand side can be
    /// evaluated without a panic (non-finite results are the solver's to report).
    #[test]
    fn valid_parameter_sets_evaluate_without_panicking(
        settings in prop::collection::vec(
            (prop::sample::select(EmaParameters::keys()), wild_float()), 1..6),
    ) {
        let mut parameters = EmaParameters::default();
        for (key, value) in &settings {
            let _ = parameters.set_number(key, *value);
        }
        let command = Command::Step { time: 0.1, amplitude: 1e-3 };
        if let Ok(actuator) = Actuator::new(&parameters, command) {
            let state = actuator.initial_state();
            prop_assert_eq!(state.len(), STATE_COUNT);
            let mut derivative = vec![0.0; STATE_COUNT];
            actuator.rhs(0.2, &state, &mut derivative);
            let perturbed: Vec<f64> = state.iter().map(|x| x + 1e-3).collect();
            actuator.rhs(0.2, &perturbed, &mut derivative);
            let _ = actuator.signals(0.2, &perturbed);
        }
    }
}

#[test]
fn a_byte_order_mark_and_quoted_cells_are_read() {
    let text = "\u{feff}time_s,command_mm\r\n\"0\",\"1.5\"\r\n1,2\r\n";
    let table = ProfileTable::from_csv_reader(text.as_bytes(), None).unwrap();
    assert_eq!(table.positions(), &[1.5e-3, 2e-3]);
}

#[test]
fn deeply_nested_toml_is_refused_without_overflowing_the_stack() {
    for depth in [100, 10_000] {
        let text = format!(
            "[prsm]\nlead = {}{}\n",
            "[".repeat(depth),
            "]".repeat(depth)
        );
        check_toml(&text);
        let text = format!(
            "[prsm]\nlead = {}1{}\n",
            "{a=".repeat(depth),
            "}".repeat(depth)
        );
        check_toml(&text);
    }
}

#[test]
fn a_profile_of_many_rows_streams_to_the_limit() {
    // A generated reader: 2 million rows, never held in memory as text.
    struct Rows {
        next: usize,
        total: usize,
        pending: Vec<u8>,
    }
    impl std::io::Read for Rows {
        fn read(&mut self, buf: &mut [u8]) -> std::io::Result<usize> {
            while self.pending.len() < buf.len() && self.next <= self.total {
                if self.next == 0 {
                    self.pending
                        .extend_from_slice(b"time_s,rod_position_command_mm\n");
                } else {
                    self.pending
                        .extend_from_slice(format!("{},0\n", self.next).as_bytes());
                }
                self.next += 1;
            }
            let n = buf.len().min(self.pending.len());
            buf[..n].copy_from_slice(&self.pending[..n]);
            self.pending.drain(..n);
            Ok(n)
        }
    }
    let rows = Rows {
        next: 0,
        total: 2_000_000,
        pending: Vec::new(),
    };
    let error =
        ProfileTable::from_csv_reader_with_limit(rows, Some("big.csv"), 100_000).unwrap_err();
    assert!(
        error.to_string().contains("line 100002") && error.to_string().contains("100000"),
        "{error}"
    );
}

#[test]
fn layers_are_validated_together_once_all_are_applied() {
    let together = ["prsm.load_friction_c=0.01", "prsm.load_friction_d=0.005"];
    let p = EmaParameters::from_layers(None, &together).unwrap();
    assert_eq!(p.prsm.load_friction_c, 0.01);
    assert_eq!(p.prsm.load_friction_d, 0.005);
    // Applied one at a time, the first is refused (d = 0.02 > c = 0.01 in between).
    assert!(EmaParameters::default().apply_setting(together[0]).is_err());
    let reversed = [together[1], together[0]];
    assert_eq!(EmaParameters::from_layers(None, &reversed).unwrap(), p);
    // Still refused when the result breaks the rule, naming the key.
    let err = EmaParameters::from_layers(None, &["prsm.load_friction_d=0.5"]).unwrap_err();
    assert!(matches!(err.root(), EmaError::Parameter(e) if e.key == "prsm.load_friction_d"));
    // Names and types are still checked setting by setting.
    let err = EmaParameters::from_layers(None, &["prsm.clearence=1"]).unwrap_err();
    assert!(matches!(err, EmaError::UnknownKey { .. }), "{err}");
    let none: [&str; 0] = [];
    assert_eq!(
        EmaParameters::from_layers(None, &none).unwrap(),
        EmaParameters::default()
    );
}

#[test]
fn a_range_error_from_a_file_is_located_unless_a_setting_overrides_it() {
    let dir = std::env::temp_dir().join(format!("ema-layers-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("p.toml");
    std::fs::write(
        &path,
        "[structure]\nnut_mass = 1\n[prsm]\nload_friction_d = 0.05\n",
    )
    .unwrap();
    let err = EmaParameters::from_layers(Some(&path), &["prsm.load_friction_c=0.04"]).unwrap_err();
    let message = err.to_string();
    assert!(message.contains("line 4, column 1"), "{message}");
    assert!(message.contains("prsm.load_friction_d"), "{message}");
    // The setting that fixes it.
    let p = EmaParameters::from_layers(Some(&path), &["prsm.load_friction_c=0.06"]).unwrap();
    assert_eq!(p.structure.nut_mass, 1.0);
    // The setting's own value out of range: reported as the setting's, without a location.
    let err = EmaParameters::from_layers(Some(&path), &["prsm.load_friction_d=0.5"]).unwrap_err();
    assert!(!err.to_string().contains("line"), "{err}");
    std::fs::remove_dir_all(&dir).unwrap();
}

#[cfg(unix)]
#[test]
fn pending_temporaries_are_removed_on_request() {
    use std::io::Write as _;
    let dir = std::env::temp_dir().join(format!("ema-pending-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("out.csv");
    std::fs::write(&path, "old").unwrap();
    let temporaries = || {
        std::fs::read_dir(&dir)
            .unwrap()
            .filter(|e| {
                e.as_ref()
                    .unwrap()
                    .file_name()
                    .to_string_lossy()
                    .ends_with(".tmp")
            })
            .count()
    };
    let mut file = ema_system::output::AtomicFile::create(&path).unwrap();
    file.write_all(b"partial").unwrap();
    assert_eq!(temporaries(), 1);
    ema_system::output::remove_pending_temporaries();
    assert_eq!(temporaries(), 0);
    assert_eq!(std::fs::read_to_string(&path).unwrap(), "old");
    drop(file);
    std::fs::remove_dir_all(&dir).unwrap();
}
