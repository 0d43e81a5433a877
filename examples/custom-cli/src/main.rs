//! `hsv` with a user's component kinds: every command of the hsv command line (`sim`, `tune`,
//! `sweep`, `campaign`, `report`, `closed-loop`, …) with, besides hsv's own kinds, the NDO of
//! `examples/custom-observer` as `[observer.<channel>] kind = "ndo"` and the lagged FAHV of
//! `examples/custom-plant` as `[plant] kind = "fahv-actuator-lag"` (`docs/extending.md`).
//!
//! ```text
//! cargo run --release -p hsv-example-custom-cli -- sim examples/custom-cli/case2-ndo.toml
//! cargo run --release -p hsv-example-custom-cli -- report --manifest examples/custom-cli/report.toml --out /tmp/ndo-report
//! ```

use std::process::ExitCode;

use hsv_example_custom_observer::NdoKind;
use hsv_example_custom_plant::LagKind;

fn main() -> ExitCode {
    hsv_cli::App::new()
        .observer::<NdoKind>("ndo")
        .plant::<LagKind>("fahv-actuator-lag")
        .run()
}
