//! The release law fitted to Table II, its held-out errors, and where each model starts and
//! keeps going on the paper's rod: the numbers of the manual's "The switch as physics" page.
//!
//! `cargo run --release --example psi_law`

use jetflex::actuator::{Preset, PsiLaw, lpm_to_m3s};
use jetflex::rod::start::startup;

fn main() {
    let r = PsiLaw::table_ii_report();
    println!(
        "Ψ = φ·θ_s + ψ₀·(l/100 mm)², fitted to Table II's 8 points: φ = {:.4}, ψ₀ = {:.3}°, in-sample RMS {:.2}°",
        r.law.phi,
        r.law.psi0.to_degrees(),
        r.in_sample_rms_deg
    );
    println!(
        "leave one model out (both of its points, unanchored): RMS {:.2}°, worst {:.2}°",
        r.rms_deg, r.max_deg
    );
    for (p, (e, a)) in Preset::ALL
        .iter()
        .zip(r.held_out_errors_deg.iter().zip(&r.anchored_errors_deg))
    {
        println!(
            "  Model {}: held out {:+.2}° / {:+.2}°; its 60 L/min point from its first, anchored: {:+.2}°",
            p.name(),
            e[0],
            e[1],
            a
        );
    }
    println!(
        "anchored error per degree of θ_s travelled (RMS over the models): {:.4}",
        r.anchored_per_theta_s
    );
    println!("\nthe rod at each model's Table II flows (from 1 rad; from rest θ₀ = 0):");
    for p in Preset::ALL {
        let a = p.params();
        for q in p.table_flows_lpm() {
            let s = startup(&a, 1.2, q, 1.0, &|_| false);
            println!(
                "  Model {} at {q:>4} L/min: Ψ {:>5.1}°, sustains from 1 rad {}, starts from rest {}, starts from rest from {} L/min, bend needed {}",
                p.name(),
                a.hysteresis.psi(lpm_to_m3s(q)).to_degrees(),
                s.sustains,
                s.starts_from_rest,
                s.start_flow_lpm.map_or("—".into(), |x| format!("{x:.1}")),
                s.min_bend_deg.map_or("—".into(), |x| format!("{x:.1}°")),
            );
        }
    }
    println!("\nΨ by the law beyond the table (± one σ), and by the straight line:");
    for p in Preset::ALL {
        let (law, lin) = (p.params().hysteresis, p.measured_params().hysteresis);
        let row: Vec<String> = [90.0, 120.0, 150.0, 180.0]
            .iter()
            .map(|&f| {
                let q = lpm_to_m3s(f);
                format!(
                    "{f} L/min {:.1}° ± {:.1}° (linear {:.1}°)",
                    law.psi(q).to_degrees(),
                    law.psi_sigma(q).unwrap_or(0.0).to_degrees(),
                    lin.psi(q).to_degrees()
                )
            })
            .collect();
        println!("  Model {}: {}", p.name(), row.join("; "));
    }
}
