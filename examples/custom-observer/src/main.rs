//! The comparison table of the custom-observer example (see the library's docs).

use std::path::PathBuf;
use std::process::ExitCode;

use hsv_example_custom_observer::{fly, registry, rows};
use hsv_scenario::workspace_root;

fn main() -> ExitCode {
    let path = std::env::args()
        .nth(1)
        .map(PathBuf::from)
        .unwrap_or_else(|| workspace_root().join("scenarios/case2-uncertainty.toml"));
    if registry().install().is_err() {
        return ExitCode::FAILURE;
    }
    println!(
        "{:<22} {:>12} {:>12} {:>10}  ended",
        "observer", "e_V [ft/s]", "e_h [ft]", "RMS s_h"
    );
    for (label, set) in rows() {
        match fly(&path, &set) {
            Ok(out) => {
                let m = &out.metrics;
                println!(
                    "{label:<22} {:>12.6} {:>12.6} {:>10.4}  {}",
                    m.rmse_e_v_ft_s,
                    m.rmse_e_h_ft,
                    m.rms_s_h_ft.unwrap_or(f64::NAN),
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
