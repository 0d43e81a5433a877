//! Renders every figure builder on a synthetic 600 s, 100 Hz trace of three "runs" into a
//! directory (default `target/hsv-report-demo`), and prints the time each render took.
//!
//! `cargo run -p hsv-report --example demo -- [DIR]`

use std::path::PathBuf;
use std::time::Instant;

use hsv_report::{Table, figures, render};

/// A plausible-looking trace: second-order reference responses, small decaying errors, a
/// parameter step at 300 s and a sine disturbance on 300–400 s.
fn synthetic_run(gain: f64, seed: u64) -> Table {
    let n = 60_000;
    let dt = 0.01;
    let mut rng = seed.wrapping_mul(6364136223846793005).wrapping_add(1);
    let mut noise = move || {
        rng = rng
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        ((rng >> 11) as f64 / (1u64 << 53) as f64) - 0.5
    };
    let names = [
        "t",
        "v",
        "v_ref",
        "e_v",
        "h",
        "h_ref",
        "e_h",
        "s_v",
        "s_h",
        "s_gamma",
        "s_alpha",
        "s_q",
        "phi",
        "delta_e",
        "d_true_v",
        "d_true_gamma",
        "d_true_alpha",
        "d_true_q",
        "dhat_v",
        "dhat_gamma",
        "dhat_alpha",
        "dhat_q",
    ];
    let mut cols: Vec<Vec<f64>> = vec![Vec::with_capacity(n); names.len()];
    let (wn, zeta) = (0.03_f64, 0.95_f64);
    let wd = wn * (1.0 - zeta * zeta).sqrt();
    for i in 0..n {
        let t = i as f64 * dt;
        let step =
            1.0 - (-zeta * wn * t).exp() * ((wd * t).cos() + zeta * wn / wd * (wd * t).sin());
        let v_ref = 7846.4 + (8820.0 - 7846.4) * step;
        let h_ref = 85000.0 + 1000.0 * step;
        let bump = if t >= 300.0 {
            (-(t - 300.0) / 8.0).exp()
        } else {
            0.0
        };
        let dist = if (300.0..=400.0).contains(&t) {
            (0.05 * std::f64::consts::PI * t).sin()
        } else {
            0.0
        };
        let e_v = gain * (0.02 * (-t / 20.0).exp() * (0.5 * t).sin() + 0.05 * bump + 0.01 * dist)
            + 0.0005 * noise();
        let e_h = gain * (0.8 * (-t / 30.0).exp() * (0.3 * t).sin() + 2.0 * bump + 0.5 * dist)
            + 0.01 * noise();
        let d_v = 2.0 * 0.5 * dist + 0.3 * bump;
        let d_g = 0.005 * 0.5 * dist;
        let d_a = 0.001 * bump;
        let d_q = 0.5 * 0.5 * dist;
        let lag = 1.0 - gain * 0.3;
        let row = [
            t,
            v_ref + e_v,
            v_ref,
            e_v,
            h_ref + e_h,
            h_ref,
            e_h,
            e_v * 1.2,
            e_h * 1.1,
            gain * 2e-5 * (0.3 * t).cos() * (-t / 30.0).exp(),
            gain * 1e-4 * (0.3 * t).cos() * (-t / 30.0).exp(),
            gain * 5e-4 * (0.3 * t).sin() * (-t / 30.0).exp() + 1e-5 * noise(),
            0.27 + 0.05 * step + 0.08 * bump + 0.05 * dist,
            (12.3 + 0.5 * step + 1.5 * bump + 3.0 * dist).to_radians(),
            d_v,
            d_g,
            d_a,
            d_q,
            d_v * lag,
            d_g * lag,
            d_a * lag,
            d_q * lag + 0.01 * noise() * gain,
        ];
        for (c, v) in cols.iter_mut().zip(row) {
            c.push(v);
        }
    }
    Table::from_columns(names, cols).expect("consistent columns")
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let dir = std::env::args()
        .nth(1)
        .map_or_else(|| PathBuf::from("target/hsv-report-demo"), PathBuf::from);
    let a = synthetic_run(0.2, 1);
    let b = synthetic_run(0.6, 2);
    let c = synthetic_run(1.0, 3);
    let runs = [("SMPC+ELM", &a), ("SMPC+RBF", &b), ("SMPC+ESO", &c)];
    let figs = [
        ("velocity", figures::velocity_tracking(&runs)?),
        ("altitude", figures::altitude_tracking(&runs)?),
        ("surfaces", figures::sliding_surfaces(&runs)?),
        ("inputs", figures::inputs(&runs)?),
        ("disturbances", figures::disturbance_estimates(&runs)?),
    ];
    for (name, fig) in &figs {
        let start = Instant::now();
        let [svg, png] = render(fig, &dir.join(name))?;
        println!(
            "{} + {} in {:.0} ms",
            svg.display(),
            png.display(),
            start.elapsed().as_secs_f64() * 1e3
        );
    }
    Ok(())
}
