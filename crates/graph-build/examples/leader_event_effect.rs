//! How far the leader's event moves the AGENT: for each leader-event scene, the AGENT's position
//! at the last step with the event and in the counterfactual without it (the same scene, the
//! leader kept following). This bounds what a transmitted trajectory can add over its history:
//! an event that does not move the AGENT cannot be predicted better by knowing it.
//!
//! `cargo run --release -p graph-build --example leader_event_effect -- [SCENES] [SEED]`
//! (defaults 600 and 1001, the held-out seed of docs/results.md's run 4).

use graph_build::scene::TOTAL_STEPS;
use graph_build::synth::{self, leader_event};

fn quantile(sorted: &[f64], q: f64) -> f64 {
    sorted[((sorted.len() - 1) as f64 * q).round() as usize]
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let mut args = std::env::args().skip(1);
    let scenes: usize = args.next().map_or(Ok(600), |a| a.parse())?;
    let seed: u64 = args.next().map_or(Ok(1001), |a| a.parse())?;
    let net = synth::network(seed);
    let mut by_kind: std::collections::BTreeMap<String, Vec<f64>> = Default::default();
    for index in 0..scenes {
        let (with, event) = leader_event::simulate(&net, seed, index, true)?;
        let (without, _) = leader_event::simulate(&net, seed, index, false)?;
        let end = |s: &graph_build::Scene| s.xy_m[TOTAL_STEPS - 1];
        let (a, b) = (end(&with), end(&without));
        let moved = ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2)).sqrt();
        for key in [format!("{:?}", event.kind), "all".to_string()] {
            by_kind.entry(key).or_default().push(moved);
        }
    }
    println!(
        "AGENT's final position, with the event vs without (m), {scenes} scenes of seed {seed}"
    );
    println!("| kind | scenes | mean | median | 90 % | max | share > 0.5 m | share > 2 m |");
    println!("|---|---:|---:|---:|---:|---:|---:|---:|");
    for (kind, mut d) in by_kind {
        d.sort_by(f64::total_cmp);
        let n = d.len() as f64;
        let share = |t: f64| d.iter().filter(|&&x| x > t).count() as f64 / n * 100.0;
        println!(
            "| {kind} | {} | {:.2} | {:.2} | {:.2} | {:.2} | {:.0} % | {:.0} % |",
            d.len(),
            d.iter().sum::<f64>() / n,
            quantile(&d, 0.5),
            quantile(&d, 0.9),
            d[d.len() - 1],
            share(0.5),
            share(2.0)
        );
    }
    Ok(())
}
