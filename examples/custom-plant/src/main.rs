//! The Case 1 table of the custom-plant example (see the library's docs): the SMPC on the FAHV and
//! on the FAHV behind elevator actuators of four time constants, with the spectral radius of the
//! linearised closed loop at the start trim (`hsv closed-loop`; > 1: unstable).

use std::process::ExitCode;

use hsv_example_custom_plant::{load, max_lag};
use hsv_scenario::closed_loop::start_and_end;
use hsv_scenario::workspace_root;

/// The lag column starts after the first 10 s: the SMPC's first command is 2.9° from the trim
/// elevator, which the actuator takes a few τ to follow on every plant.
const LAG_FROM_S: f64 = 10.0;

fn main() -> ExitCode {
    let root = workspace_root();
    let plain = root.join("scenarios/case1-nominal.toml");
    let lagged = root.join("examples/custom-plant/case1-actuator-lag.toml");
    let mut rows = vec![("FAHV (no lag)".to_string(), plain, vec![])];
    for tau in ["0.02", "0.05", "0.07", "0.1"] {
        let set = vec![format!("plant.tau-s={tau}")];
        rows.push((format!("lag tau = {tau} s"), lagged.clone(), set));
    }
    println!(
        "{:<16} {:>11} {:>10} {:>15} {:>10}  ended",
        "plant", "e_V [ft/s]", "e_h [ft]", "max lag, t>10s", "CL radius"
    );
    for (label, path, set) in rows {
        let flown = load(&path, &set).and_then(|s| {
            let out = hsv_scenario::run(&s)?;
            let [start, _] = start_and_end(&s)?;
            Ok((out, start.spectral_radius()))
        });
        match flown {
            Ok((out, radius)) => {
                let lag = max_lag(&out, LAG_FROM_S)
                    .map_or("-".into(), |l| format!("{:.4} deg", l.to_degrees()));
                let m = &out.metrics;
                println!(
                    "{label:<16} {:>11.6} {:>10.6} {lag:>15} {radius:>10.6}  {}",
                    m.rmse_e_v_ft_s,
                    m.rmse_e_h_ft,
                    out.termination.reason()
                );
            }
            Err(e) => {
                eprintln!("error: {e:#}");
                return ExitCode::FAILURE;
            }
        }
    }
    ExitCode::SUCCESS
}
