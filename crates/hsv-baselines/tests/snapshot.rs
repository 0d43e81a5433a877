//! `save_state` / `load_state` of the baselines (the closed-loop linearisation `hsv closed-loop`
//! relies on them): a snapshot reproduces the commands bit for bit, its layout is
//! \[law integrals, δe⁻, TD states\], a short vector is an error, and the closed loop of each Case 1
//! scenario linearises to finite eigenvalues.

use hsv_core::Command;
use hsv_scenario::closed_loop::linearize_closed_loop;
use hsv_scenario::runner::build_controller;
use hsv_scenario::{Settings, load_scenario, workspace_root};

fn scenario(file: &str, overrides: &[&str]) -> Settings {
    let o: Vec<String> = overrides.iter().map(|s| s.to_string()).collect();
    load_scenario(&workspace_root().join("scenarios").join(file), &o).expect("scenario")
}

use hsv_testkit::{commands_over, first_different_command, wandering_measurement as measurement};

fn same(a: &Command, b: &Command) -> bool {
    a.phi.to_bits() == b.phi.to_bits() && a.delta_e.to_bits() == b.delta_e.to_bits()
}

/// TSMC (time-invariant): a fresh controller restored from the snapshot continues exactly as the
/// original, for both switching functions and both elevator references.
#[test]
fn tsmc_snapshot_reproduces_the_commands_in_a_fresh_controller() {
    for o in [
        &[][..],
        &["controller.tsmc.switching=\"sign\""][..],
        &["controller.tsmc.linear-zone=0.1"][..],
        &["controller.elevator-reference=\"low-pass\""][..],
    ] {
        let s = scenario("case1-tsmc.toml", o);
        let mut c = build_controller(&s).unwrap();
        for k in 0..500 {
            let (r, y) = measurement(k);
            c.control(1e-3, &r, &y);
        }
        let mut snap = Vec::new();
        c.save_state(&mut snap).unwrap();
        assert_eq!(snap.len(), 5 + 1 + 9, "{o:?}: σ × 5, δe⁻, TDs");
        assert!(snap.iter().all(|v| v.is_finite()));
        assert!(
            snap[..5].iter().any(|v| v.abs() > 0.0),
            "the integrals moved"
        );
        let first = commands_over(500..800, |r, y| c.control(1e-3, r, y));
        let mut fresh = build_controller(&s).unwrap();
        let mut input = snap.as_slice();
        fresh.load_state(&mut input).unwrap();
        assert!(input.is_empty(), "{o:?}: {} values left", input.len());
        let again = commands_over(500..800, |r, y| fresh.control(1e-3, r, y));
        assert_eq!(first_different_command(&first, &again), None, "{o:?}");
        let mut short = &snap[..snap.len() - 1];
        assert!(fresh.load_state(&mut short).is_err());
    }
}

/// PPC-BSC (time-varying through ρ(t)): after a load the laws' time is frozen at the time the
/// controller had reached, so two controllers flown alike and restored from the same snapshot
/// continue bit for bit alike, and differently from the unfrozen original once time has moved.
#[test]
fn ppc_bsc_snapshot_reproduces_the_commands_at_the_frozen_time() {
    for (o, n) in [
        (&[][..], 1 + 9),
        (
            &["controller.ppc-bsc.v.ki=0.5", "controller.ppc-bsc.h.ki=0.1"][..],
            2 + 1 + 9,
        ),
    ] {
        let s = scenario("case1-ppc-bsc.toml", o);
        let flown = || {
            let mut c = build_controller(&s).unwrap();
            for k in 0..500 {
                let (r, y) = measurement(k);
                c.control(1e-3, &r, &y);
            }
            c
        };
        let mut a = flown();
        let mut snap = Vec::new();
        a.save_state(&mut snap).unwrap();
        assert_eq!(snap.len(), n, "{o:?}: ζ (only when k_i > 0), δe⁻, TDs");
        if n > 10 {
            assert!(
                snap[0].abs() > 0.0 && snap[1].abs() > 0.0,
                "ζ moved: {snap:?}"
            );
        }
        let unfrozen: Vec<Command> = (500..800)
            .map(|k| {
                let (r, y) = measurement(k);
                a.control(1e-3, &r, &y)
            })
            .collect();
        let restored = |c: &mut hsv_core::BoxedFahvController| -> Vec<Command> {
            let mut input = snap.as_slice();
            c.load_state(&mut input).unwrap();
            assert!(input.is_empty());
            (500..800)
                .map(|k| {
                    let (r, y) = measurement(k);
                    c.control(1e-3, &r, &y)
                })
                .collect()
        };
        let (mut b, mut c) = (flown(), flown());
        let (rb, rc) = (restored(&mut b), restored(&mut c));
        assert!(rb.iter().zip(&rc).all(|(x, y)| same(x, y)), "{o:?}");
        // the first restored step is the original's next step but for the frozen time (one control
        // period earlier); later the frozen funnel differs from the moving one
        assert!((rb[0].phi - unfrozen[0].phi).abs() < 1e-3 * unfrozen[0].phi.abs().max(1.0));
        assert!(rb.iter().zip(&unfrozen).any(|(x, y)| !same(x, y)));
        // loading again keeps the time frozen where it was first frozen
        let again = restored(&mut b);
        assert!(again.iter().zip(&rc).all(|(x, y)| same(x, y)), "{o:?}");
        let mut short = &snap[..snap.len() - 1];
        assert!(b.load_state(&mut short).is_err());
    }
}

/// `hsv closed-loop` on the baselines' Case 1 files: the linearisation exists and its eigenvalues
/// are finite (11 plant states + 2 held inputs + the controller's states).
#[test]
fn baseline_closed_loops_linearise() {
    for (file, o, nc) in [
        ("case1-tsmc.toml", &[][..], 15),
        ("case1-ppc-bsc.toml", &[][..], 10),
        (
            "case1-ppc-bsc.toml",
            &["controller.ppc-bsc.h.ki=0.1"][..],
            11,
        ),
    ] {
        let s = scenario(file, o);
        let l = linearize_closed_loop(&s, s.trim.v, s.trim.h, 0.0).unwrap();
        assert_eq!(l.dim, 13 + nc, "{file} {o:?}");
        assert!(l.spectral_radius().is_finite(), "{file} {o:?}");
        eprintln!(
            "{file} {o:?}: dim {} residual {:e} spectral radius {} stable {} slowest {:?}",
            l.dim,
            l.residual,
            l.spectral_radius(),
            l.is_stable(),
            l.modes.first().map(|m| m.lambda)
        );
    }
}
