//! The default method against diffsol's methods, timed in alternation: each round runs ours,
//! then every peer, on one scenario, so that a change of the machine's load (this VM's medians
//! move by ±40 % between consecutive criterion benchmarks) falls on both sides of a ratio.
//! Prints, per scenario, the median wall time of each and the median over rounds of each
//! round's ratio default/peer. A supplement to `cargo bench -- solvers/`, whose runs are
//! sequential.
//!
//! Run: `cargo run --release -p ema-bench --example paired -- [ROUNDS [SCENARIO [METHOD]]]`
//! (default 30 rounds, both scenarios, the default method; METHOD `trbdf2` or `dopri5` to time
//! a named one in its place).
#![allow(clippy::unwrap_used, clippy::print_stdout, missing_docs, dead_code)]

#[path = "../benches/peers/diffsol.rs"]
mod diffsol_peer;

use diffsol_peer::{Peer, run, tolerances};
use ema_system::{EmaParameters, NoTrace, Scenario, SimulationOptions, run_scenario};
use std::hint::black_box;
use std::time::Instant;

fn median(mut values: Vec<f64>) -> f64 {
    values.sort_by(f64::total_cmp);
    values[values.len() / 2]
}

fn main() {
    let arguments: Vec<String> = std::env::args().skip(1).collect();
    let rounds: usize = arguments.first().map_or(30, |a| a.parse().unwrap());
    let only = arguments.get(1).cloned();
    let parameters = EmaParameters::default();
    let options = match arguments.get(2).map(String::as_str) {
        Some("trbdf2") => SimulationOptions::trbdf2(),
        Some("dopri5") => SimulationOptions {
            method: ema_system::Method::Adaptive,
            ..SimulationOptions::default()
        },
        _ => SimulationOptions::default(),
    };
    for scenario in [Scenario::Step, Scenario::Profile] {
        if only
            .as_deref()
            .is_some_and(|name| name != "both" && name != scenario.to_string())
        {
            continue;
        }
        // One untimed run of each first: the built-in profile's parse, the caches.
        run_scenario(&parameters, scenario, None, &options, &mut NoTrace).unwrap();
        for peer in Peer::ALL {
            let (rtol, atol) = tolerances(peer);
            run(peer, scenario, rtol, atol);
        }
        let mut ours = Vec::new();
        let mut peers: Vec<Vec<f64>> = vec![Vec::new(); Peer::ALL.len()];
        let mut ratios: Vec<Vec<f64>> = vec![Vec::new(); Peer::ALL.len()];
        for _ in 0..rounds {
            let started = Instant::now();
            black_box(run_scenario(&parameters, scenario, None, &options, &mut NoTrace).unwrap());
            let own = started.elapsed().as_secs_f64();
            ours.push(own);
            for (k, peer) in Peer::ALL.into_iter().enumerate() {
                let (rtol, atol) = tolerances(peer);
                let started = Instant::now();
                black_box(run(peer, scenario, rtol, atol));
                let theirs = started.elapsed().as_secs_f64();
                peers[k].push(theirs);
                ratios[k].push(own / theirs);
            }
        }
        println!(
            "{scenario}: default {:.2} ms (median of {rounds})",
            median(ours) * 1e3
        );
        for (k, peer) in Peer::ALL.into_iter().enumerate() {
            println!(
                "  {:>16}: {:.2} ms, default/peer median of the rounds' ratios {:.3}",
                peer.name(),
                median(peers[k].clone()) * 1e3,
                median(ratios[k].clone())
            );
        }
    }
}
