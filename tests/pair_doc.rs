//! docs/studies.md's "Designs of your own": the redundant pair's modes against the reference's
//! and its faults on one chain, each figure read from the page and checked at its printed
//! precision (see `doc_figures`), from the example's own design and mission.
#![allow(clippy::unwrap_used, clippy::panic)]

#[path = "../examples/redundant_pair.rs"]
#[allow(dead_code)]
mod redundant_pair;

#[path = "../crates/ema-system/tests/doc_figures/mod.rs"]
mod doc_figures;

use doc_figures::{Doc, figures_in};
use ema_actuator::system::EmaParameters;
use ema_actuator::system::linear::{LinearOptions, modes};
use ema_actuator::system::mission::{FaultMetrics, MissionOptions, MissionReport};
use ema_actuator::system::variant::summarise;

fn doc() -> Doc {
    Doc::read("studies.md")
}

fn chain<'a>(run: &'a MissionReport, name: &str) -> &'a FaultMetrics {
    run.chains
        .iter()
        .find(|c| c.chain == name)
        .and_then(|c| c.faults.as_ref())
        .unwrap_or_else(|| panic!("no faults on the chain `{name}`"))
}

#[test]
fn the_pairs_modes_against_the_references() {
    let p = EmaParameters::default();
    let reference = modes(&p, &LinearOptions::default()).unwrap();
    let pair = summarise(
        &redundant_pair::design(&p),
        ("position_command", "surface_position"),
    )
    .unwrap();
    let rows = doc().table("| | reference | redundant pair |");
    assert_eq!(rows.len(), 4);
    for (k, row) in rows.iter().enumerate() {
        let own = &reference.structural.modes[k];
        let printed = figures_in(&row[1]);
        printed[0].check(&row[0], own.freq_hz);
        printed[1].check(&row[0], own.damping_ratio);
        // The surface's mode once; each chain mode of the reference twice (the chains against
        // each other, and together).
        let split: Vec<_> = if k == 0 {
            vec![&pair.structural_modes[0]]
        } else {
            vec![
                &pair.structural_modes[2 * k - 1],
                &pair.structural_modes[2 * k],
            ]
        };
        let printed = figures_in(&row[2]);
        match (split.as_slice(), printed.as_slice()) {
            ([one], [f, z]) => {
                f.check(&row[0], one.freq_hz);
                z.check(&row[0], one.damping_ratio);
            }
            ([a, b], [fa, za, fb, zb]) => {
                fa.check(&row[0], a.freq_hz);
                za.check(&row[0], a.damping_ratio);
                fb.check(&row[0], b.freq_hz);
                zb.check(&row[0], b.damping_ratio);
            }
            // Both at one damping ratio: `1427.335 and 1427.336 (0.40494)`.
            ([a, b], [fa, fb, z]) => {
                fa.check(&row[0], a.freq_hz);
                fb.check(&row[0], b.freq_hz);
                z.check(&row[0], a.damping_ratio);
                z.check(&row[0], b.damping_ratio);
            }
            _ => panic!("`{}` prints {} figures", row[2], printed.len()),
        }
    }
    let closed = &pair.closed_loop_modes[0];
    let own = &reference.closed_loop.modes[0];
    doc().check(
        "The closed loop: 12.501 Hz (ζ 0.00737) against the reference's 8.888 Hz (0.00766).",
        &[
            closed.freq_hz,
            closed.damping_ratio,
            own.freq_hz,
            own.damping_ratio,
        ],
    );
}

#[test]
fn a_jam_on_one_chain_of_the_pair() {
    let p = EmaParameters::default();
    let run = redundant_pair::mission(&p, &["right.jam@0.5".to_owned()]).unwrap();
    let (right, left) = (chain(&run, "right"), chain(&run, "left"));
    let e = &run.energy;
    doc().check(
        "the right chain's stop holds 232.2 kN (both motors stall against it: the left pushes \
         through the surface), its anchorage 123.8 kN, the left's 116.8 kN; tracking error beyond \
         1 mm 0.890 s after the onset on the right, 1.005 s on the left | residual 8.6 µJ of \
         726.0 kJ drawn: 1.2e-11 |",
        &[
            right.peak_jam_force_n.unwrap() / 1e3,
            right.peak_anchorage_force_n / 1e3,
            left.peak_anchorage_force_n / 1e3,
            MissionOptions::default().detection_threshold * 1e3,
            right.detection_time_s.unwrap(),
            left.detection_time_s.unwrap(),
            e.residual_j * 1e6,
            e.drawn_j / 1e3,
            e.relative_residual,
        ],
    );
}

#[test]
fn a_sensor_bias_on_one_chain_of_the_pair() {
    let p = EmaParameters::default();
    let run =
        redundant_pair::mission(&p, &["left.position_sensor.bias=1e-5@0.3".to_owned()]).unwrap();
    let (left, right) = (chain(&run, "left"), chain(&run, "right"));
    let e = &run.energy;
    let d = doc();
    for f in [left, right] {
        d.check(
            "peak forces 3.75 kN on both chains",
            &[f.peak_contact_force_n / 1e3],
        );
    }
    d.check(
        "detection 1.547 s (left), 1.550 s (right) after the onset | residual 12.9 µJ of 58.6 \
         kJ: 2.2e-10 |",
        &[
            left.detection_time_s.unwrap(),
            right.detection_time_s.unwrap(),
            e.residual_j * 1e6,
            e.drawn_j / 1e3,
            e.relative_residual,
        ],
    );
}
