//! `cargo xtask`: project automation (the rust-analyzer pattern: plain Rust, no extra tools).
//!
//! - `cargo xtask sim \[SCENARIO.toml\] \[hsv sim options…\]` — optimised build, run the scenario
//!   (default `scenarios/case1-nominal.toml`), write outputs and the paper's figures.
//! - `cargo xtask report \[--quick\] \[--out DIR\]` — every case × method of `scenarios/report.toml`:
//!   the paper's tables and figures into `docs/results.md` and `docs/figures/` (`--quick`: shorter
//!   runs, for CI; give `--out` elsewhere so the published figures stay).
//! - `cargo xtask test` — the test suite (what CI runs): `cargo test --workspace`.
//! - `cargo xtask proptest \[CASES\] \[PARSER_CASES\]` — the property tests (`prop_*`) with many cases:
//!   `PROPTEST_CASES` = CASES (default 10 000) for all, `HSV_PARSER_CASES` = PARSER_CASES (default
//!   100 000) for the parser ones.
//! - `cargo xtask ci` — the tidy checks, formatting check, clippy with warnings denied, the tests.
//! - `cargo xtask tidy` — the repository-wide checks of ARCHITECTURE.md's invariants and the house
//!   rules (dependencies, code map, module cycles, functions ≤ 100 lines, no issue references, every
//!   invariant named with its check; [`mod@tidy`]).
//! - `cargo xtask bench \[FILTER\] \[--report-only\]` — the criterion benchmarks of `hsv-bench` and a
//!   table of medians and per-step costs against the 1 ms budget ([`mod@bench`]).
//! - `cargo xtask slurm-test` — the Slurm job-array recipe of `campaigns/slurm/` end to end on a
//!   one-node Slurm started here (installs Debian's Slurm and munge if missing; root;
//!   [`mod@slurm`]).

use std::path::{Path, PathBuf};
use std::process::{Command, ExitCode};

use anyhow::{Context, Result, bail};

mod bench;
mod slurm;
mod tidy;

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .expect("xtask lives in the workspace root")
        .to_path_buf()
}

fn cargo() -> Command {
    let mut c = Command::new(std::env::var("CARGO").unwrap_or_else(|_| "cargo".into()));
    c.current_dir(root());
    c
}

fn status(mut c: Command) -> Result<()> {
    let shown = format!("{c:?}");
    let st = c.status().with_context(|| format!("running {shown}"))?;
    if !st.success() {
        bail!("{shown} failed ({st})");
    }
    Ok(())
}

const DEFAULT_SCENARIO: &str = "scenarios/case1-nominal.toml";

/// `hsv SUBCOMMAND FLAGS… ARGS…` from an optimised build.
fn hsv(subcommand: &[&str], args: &[String]) -> Result<()> {
    let mut c = cargo();
    c.args([
        "run",
        "--quiet",
        "--release",
        "-p",
        "hsv-cli",
        "--bin",
        "hsv",
        "--",
    ]);
    c.args(subcommand).args(args);
    status(c)
}

fn sim(args: &[String]) -> Result<()> {
    let mut rest: Vec<String> = args.to_vec();
    if rest.first().is_none_or(|a| a.starts_with('-')) {
        rest.insert(0, DEFAULT_SCENARIO.into());
    }
    hsv(&["sim", "--plots"], &rest)
}

/// `hsv report` (release build): every case x method of scenarios/report.toml into docs/.
fn report(args: &[String]) -> Result<()> {
    hsv(&["report"], args)
}

fn test(extra: &[String]) -> Result<()> {
    let mut c = cargo();
    c.args(["test", "--workspace"]).args(extra);
    status(c)
}

/// The property tests (named `prop_*`, see `hsv-testkit`) with many cases: `PROPTEST_CASES` for
/// all of them (default 10 000), `HSV_PARSER_CASES` for the cheap parser ones (default 100 000).
fn proptest(args: &[String]) -> Result<()> {
    let cases = args.first().map(String::as_str).unwrap_or("10000");
    let parser_cases = args.get(1).map(String::as_str).unwrap_or("100000");
    for (name, v) in [("CASES", cases), ("PARSER_CASES", parser_cases)] {
        if v.parse::<u32>().is_err() {
            bail!("proptest {name}: expected a whole number of cases, found `{v}`");
        }
    }
    let mut c = cargo();
    c.env("PROPTEST_CASES", cases)
        .env("HSV_PARSER_CASES", parser_cases)
        .args(["test", "--workspace", "--release", "--", "prop_"]);
    status(c)
}

fn ci() -> Result<()> {
    tidy::tidy(&root())?;
    let mut fmt = cargo();
    fmt.args(["fmt", "--all", "--", "--check"]);
    status(fmt)?;
    let mut clippy = cargo();
    clippy.args([
        "clippy",
        "--workspace",
        "--all-targets",
        "--",
        "-D",
        "warnings",
    ]);
    status(clippy)?;
    let mut doc = cargo();
    doc.args(["doc", "--workspace", "--no-deps"])
        .env("RUSTDOCFLAGS", "-D warnings");
    status(doc)?;
    test(&[])
}

fn main() -> ExitCode {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let (cmd, rest) = match args.split_first() {
        Some((c, r)) => (c.as_str(), r),
        None => ("help", &[][..]),
    };
    let result = match cmd {
        "sim" => sim(rest),
        "report" => report(rest),
        "test" => test(rest),
        "proptest" => proptest(rest),
        "ci" => ci(),
        "tidy" => tidy::tidy(&root()),
        "bench" => bench::bench(rest),
        "slurm-test" => slurm::slurm_test(rest),
        _ => {
            eprintln!(
                "usage: cargo xtask <sim [SCENARIO] [--set k=v]… | report [--quick] [--out DIR] | test | \
                 proptest [CASES] [PARSER_CASES] | ci | tidy | bench [FILTER] [--report-only] | slurm-test>"
            );
            return ExitCode::from(if cmd == "help" { 0 } else { 2 });
        }
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("xtask: {e:#}");
            ExitCode::FAILURE
        }
    }
}
