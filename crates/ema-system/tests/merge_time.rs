//! The time to merge a large parameter document, alone in its test binary so that the other
//! tests' threads do not share its cores while it is timed.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use ema_system::EmaParameters;

/// A document of 10⁵ keys merges in time linear in its size: one parse, the keys sorted by
/// their offsets, and each value converted only when its key is reached (a linear search of
/// the key locations per key was quadratic: minutes for 0.8 MB).
#[test]
fn a_document_of_a_hundred_thousand_keys_merges_in_under_a_second() {
    let mut text = String::from("[prsm]\nclearance = 1e-5\n[extra]\n");
    for k in 0..100_000 {
        text.push_str(&format!("key_{k:06} = {k}\n"));
    }
    assert!(text.len() > 1_000_000);
    let started = std::time::Instant::now();
    let err = EmaParameters::from_toml_str(&text).unwrap_err();
    let elapsed = started.elapsed();
    // The first unknown key in file order, on line 4.
    let message = err.to_string();
    assert!(
        message.starts_with("parameter file, line 4, column 1: "),
        "{message}"
    );
    assert!(message.contains("extra.key_000000"), "{message}");
    assert!(elapsed.as_secs_f64() < 1.0, "took {elapsed:?}");
    println!("10^5-key merge: {:.3} s", elapsed.as_secs_f64());
}
