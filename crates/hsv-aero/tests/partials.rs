//! Property tests of the force model (spec `fahv-model.md` §2.2–2.4, §4 for the canard terms):
//!
//! - every analytic partial of [`forces_and_partials`] (∂/∂α, ∂/∂δe, ∂/∂φ of L, D, T, M, N1..N3)
//!   equals a central finite difference of [`forces`];
//! - [`forces`] equals the spec's formulas written out independently here;
//! - everything is finite,
//!
//! over the envelope box α ∈ [−5°, 10°], δe ∈ [−20°, 20°], φ ∈ [0, 1], V ∈ [7000, 10000] ft/s,
//! h ∈ [80000, 100000] ft, η_i ∈ [−3, 3], random [`CoefficientScaling`] factors in [0.8, 1.2], on the
//! rigid vehicle (§2.1–2.3), the representative one (§2.4) and a canard variant (k_ec ≠ 0, invented
//! non-zero canard coefficients; spec §1 has none sourced).
//!
//! # Tolerance of the finite-difference check
//! Central difference with step h = 1e-6 (rad for α and δe, unit for φ):
//! fd = f′ + h²/6·f‴ + O(ε·S/h), where S is the sum of the magnitudes of the terms of f (the size that
//! sets its rounding error) and ε = 2.2e-16.
//! - *Truncation.* Every quantity is a polynomial of degree ≤ 3 in α (the thrust's β-cubic, also in M
//!   through z_T·T), ≤ 2 in δe and 1 in φ, so the truncation is exactly h²/6·f‴ in α,
//!   |f‴| = 6 k_T|β1φ + β2| (times z_T for M), and zero in δe and φ. At h = 1e-6 it is ≤ 5e-7 lbf/ft
//!   per rad (4e-6 for M), added to the tolerance as computed.
//! - *Rounding.* Each evaluation of f carries ≲ 20ε·S of rounding, so the difference quotient carries
//!   ≲ 20ε·S/h ≈ 4.4e-9·S; the floor is 2.2e-8·S (5× margin). With q̄S ≈ 5e4 lbf/ft this is ≈ 1e-3
//!   lbf/ft per rad against partials of order 1e3–1e6: the floor only matters near a zero of a partial
//!   (e.g. ∂D/∂α = 0 at α = −CD_α/(2CD_α²) ≈ 0.22°).
//! - *Relative part* 1e-6·max(|analytic|, |fd|): the check is |fd − analytic| ≤ 1e-6·max(…) + floor +
//!   truncation. A wrong term (say a missing canard drag k_ec·CD_δc) is off by ≳ 1e-3·q̄S ≈ 50 lbf/ft,
//!   four orders above the floor.

mod common;

use hsv_aero::{AeroState, CoefficientScaling, Forces, Vehicle, forces, forces_and_partials};
use proptest::prelude::*;
use proptest::test_runner::FileFailurePersistence;

/// Finite-difference step [rad or unit φ].
const STEP: f64 = 1e-6;
/// Relative tolerance of the finite-difference check.
const RTOL: f64 = 1e-6;
/// Rounding floor factor: floor = FLOOR · S (see the module docs: 100ε/h).
const FLOOR: f64 = 100.0 * f64::EPSILON / STEP;

/// A value with the sum of the magnitudes of its terms (its rounding scale).
#[derive(Debug, Clone, Copy, Default)]
struct Acc {
    value: f64,
    scale: f64,
}

impl Acc {
    fn add(&mut self, term: f64) {
        self.value += term;
        self.scale += term.abs();
    }
    fn times(self, k: f64) -> Acc {
        Acc {
            value: self.value * k,
            scale: self.scale * k.abs(),
        }
    }
}

/// The spec's force model (§2.2–2.4, canard per §4), written independently of `hsv-aero`:
/// L, D, T, M, N1..N3, each with its term scale.
fn spec_forces(veh: &Vehicle, k: &CoefficientScaling, x: &AeroState) -> [Acc; 7] {
    let a = &veh.aero;
    let c = &veh.canard;
    let rho =
        veh.atmosphere.rho0 * (-(x.h - veh.atmosphere.h0) / veh.atmosphere.scale_height).exp();
    let qs = 0.5 * rho * x.v * x.v * veh.s_ref;
    let (al, de, phi) = (x.alpha, x.delta_e, x.phi);
    let dc = c.k_ec * de;

    let mut cl = Acc::default();
    for t in [a.cl0, a.cl_alpha * al, a.cl_de * de, c.cl_dc * dc] {
        cl.add(t);
    }
    let mut cd = Acc::default();
    for t in [
        a.cd0,
        a.cd_alpha * al,
        a.cd_alpha2 * al * al,
        a.cd_de * de,
        a.cd_de2 * de * de,
        c.cd_dc * dc,
        c.cd_dc2 * dc * dc,
    ] {
        cd.add(t);
    }
    let mut cm = Acc::default();
    for t in [
        a.cm0,
        a.cm_alpha * al,
        a.cm_alpha2 * al * al,
        a.cm_de * de,
        c.cm_dc * dc,
    ] {
        cm.add(t);
    }
    let b = &veh.thrust.beta;
    let mut thrust = Acc::default();
    for t in [
        (b[0] * phi + b[1]) * al.powi(3),
        (b[2] * phi + b[3]) * al * al,
        (b[4] * phi + b[5]) * al,
        b[6] * phi + b[7],
    ] {
        thrust.add(t);
    }
    let mut n = [Acc::default(); 3];
    for (i, m) in veh.modes.iter().enumerate() {
        let eta = x.eta[i];
        cl.add(m.cl_eta * eta);
        cd.add(m.cd_eta * eta);
        cm.add(m.cm_eta * eta);
        thrust.add(qs * m.ct_eta * eta);
        for t in [m.n_alpha2 * al * al, m.n_alpha * al, m.n_0, m.n_de * de] {
            n[i].add(t);
        }
        n[i] = n[i].times(qs);
    }
    let thrust = thrust.times(k.thrust);
    let aero_m = cm.times(k.moment * qs * veh.c_bar);
    let moment = Acc {
        value: veh.z_t * thrust.value + aero_m.value,
        scale: veh.z_t.abs() * thrust.scale + aero_m.scale,
    };
    [
        cl.times(k.lift * qs),
        cd.times(k.drag * qs),
        thrust,
        moment,
        n[0],
        n[1],
        n[2],
    ]
}

/// The seven checked entries of a [`Forces`] (q̄ excluded: it has no partials), with names.
fn entries(f: &Forces) -> [(&'static str, f64); 7] {
    [
        ("lift", f.lift),
        ("drag", f.drag),
        ("thrust", f.thrust),
        ("moment", f.moment),
        ("n1", f.n[0]),
        ("n2", f.n[1]),
        ("n3", f.n[2]),
    ]
}

fn all_finite(f: &Forces) -> bool {
    f.qbar.is_finite() && entries(f).iter().all(|(_, v)| v.is_finite())
}

/// Which variable a partial is taken with respect to.
#[derive(Debug, Clone, Copy)]
enum Var {
    Alpha,
    DeltaE,
    Phi,
}

fn shifted(x: &AeroState, var: Var, d: f64) -> AeroState {
    let mut y = *x;
    match var {
        Var::Alpha => y.alpha += d,
        Var::DeltaE => y.delta_e += d,
        Var::Phi => y.phi += d,
    }
    y
}

/// Checks all partials at `x` against central differences; returns the largest ratio
/// |fd − analytic| / tolerance (≤ 1 passes) or a description of the first failure.
fn check_partials(veh: &Vehicle, k: &CoefficientScaling, x: &AeroState) -> Result<f64, String> {
    let (f, p) = forces_and_partials(veh, k, x);
    if !all_finite(&f) {
        return Err(format!("non-finite forces {f:?} at {x:?}"));
    }
    let mut worst: f64 = 0.0;
    for (var, analytic) in [
        (Var::Alpha, &p.d_alpha),
        (Var::DeltaE, &p.d_delta_e),
        (Var::Phi, &p.d_phi),
    ] {
        if !all_finite(analytic) {
            return Err(format!("non-finite partials {var:?}: {analytic:?}"));
        }
        let xp = shifted(x, var, STEP);
        let xm = shifted(x, var, -STEP);
        let (fp, fm) = (forces(veh, k, &xp), forces(veh, k, &xm));
        let (sp, sm) = (spec_forces(veh, k, &xp), spec_forces(veh, k, &xm));
        // exact truncation bound h²/6·|f‴| (α only): f‴ of T is 6 k_T (β1 φ + β2)
        let b = &veh.thrust.beta;
        let t3 = match var {
            Var::Alpha => 6.0 * (k.thrust * (b[0] * x.phi + b[1])).abs(),
            _ => 0.0,
        };
        let trunc = STEP * STEP / 6.0 * t3;
        let ep = entries(&fp);
        let em = entries(&fm);
        for (i, (name, an)) in entries(analytic).iter().enumerate() {
            let fd = (ep[i].1 - em[i].1) / (2.0 * STEP);
            let scale = sp[i].scale.max(sm[i].scale);
            let trunc_i = match i {
                2 => trunc,
                3 => veh.z_t.abs() * trunc,
                _ => 0.0,
            };
            let tol = RTOL * an.abs().max(fd.abs()) + FLOOR * scale + trunc_i;
            let err = (fd - an).abs();
            if err.is_nan() || err > tol {
                return Err(format!(
                    "d{name}/d{var:?}: analytic {an:.12e}, central difference {fd:.12e}, \
                     |diff| {err:.3e} > tol {tol:.3e} at {x:?}, k = {k:?}"
                ));
            }
            worst = worst.max(err / tol);
        }
    }
    Ok(worst)
}

prop_compose! {
    /// A point of the envelope box (module docs).
    fn envelope()(
        alpha_deg in -5.0f64..=10.0,
        de_deg in -20.0f64..=20.0,
        phi in 0.0f64..=1.0,
        v in 7000.0f64..=10000.0,
        h in 80000.0f64..=100000.0,
        eta in prop::array::uniform3(-3.0f64..=3.0),
    ) -> AeroState {
        AeroState { v, h, alpha: alpha_deg.to_radians(), delta_e: de_deg.to_radians(), phi, eta }
    }
}

prop_compose! {
    /// Random coefficient scaling, each factor in [0.8, 1.2].
    fn scaling()(f in prop::array::uniform4(0.8f64..=1.2)) -> CoefficientScaling {
        CoefficientScaling { lift: f[0], drag: f[1], thrust: f[2], moment: f[3] }
    }
}

prop_compose! {
    /// A non-zero canard interconnect gain k_ec ∈ ±[0.2, 2].
    fn k_ec()(mag in 0.2f64..=2.0, neg in any::<bool>()) -> f64 {
        if neg { -mag } else { mag }
    }
}

/// Proptest configuration: the default (256 cases, or `PROPTEST_CASES`), with failing cases saved
/// beside this file (`partials.proptest-regressions`) rather than looked up under a `src/lib.rs`.
fn config() -> ProptestConfig {
    ProptestConfig {
        failure_persistence: Some(Box::new(FileFailurePersistence::WithSource(
            "proptest-regressions",
        ))),
        ..ProptestConfig::default()
    }
}

proptest! {
    #![proptest_config(config())]

    /// Rigid vehicle (§2.1–2.3): analytic partials = central differences; all finite.
    #[test]
    fn prop_partials_match_central_differences_rigid(x in envelope(), k in scaling()) {
        let r = check_partials(&common::rigid(), &k, &x);
        prop_assert!(r.is_ok(), "{}", r.unwrap_err());
    }

    /// Representative vehicle (§2.4, elastic couplings on): analytic partials = central differences.
    #[test]
    fn prop_partials_match_central_differences_representative(x in envelope(), k in scaling()) {
        let r = check_partials(&common::representative(), &k, &x);
        prop_assert!(r.is_ok(), "{}", r.unwrap_err());
    }

    /// Canard variant (k_ec ≠ 0, non-zero CL_δc, CD_δc, CD_δc², CM_δc): the δc = k_ec·δe chain rule.
    #[test]
    fn prop_partials_match_central_differences_canard(
        x in envelope(),
        k in scaling(),
        kec in k_ec(),
    ) {
        let veh = common::canard(kec);
        let r = check_partials(&veh, &k, &x);
        prop_assert!(r.is_ok(), "{}", r.unwrap_err());
        // the canard really is exercised: ∂L/∂δe carries k_ec·CL_δc
        let (f, p) = forces_and_partials(&veh, &k, &x);
        let qs = f.qbar * veh.s_ref;
        let want = k.lift * qs * (veh.aero.cl_de + kec * veh.canard.cl_dc);
        prop_assert!((p.d_delta_e.lift - want).abs() <= 1e-12 * want.abs());
    }

    /// `forces` equals the spec's formulas (§2.1–2.4, canard §4) evaluated independently, to rounding
    /// (1e-12 of the term scale), for all three vehicles; q̄ = ½ρ(h)V².
    #[test]
    fn prop_forces_match_spec_formulas(
        x in envelope(),
        k in scaling(),
        kec in k_ec(),
        which in 0usize..3,
    ) {
        let veh = match which {
            0 => common::rigid(),
            1 => common::representative(),
            _ => common::canard(kec),
        };
        let f = forces(&veh, &k, &x);
        prop_assert!(all_finite(&f));
        let rho = veh.atmosphere.density(x.h);
        let qbar = 0.5 * rho * x.v * x.v;
        prop_assert!((f.qbar - qbar).abs() <= 1e-14 * qbar);
        let want = spec_forces(&veh, &k, &x);
        for (i, (name, got)) in entries(&f).iter().enumerate() {
            let tol = 1e-12 * want[i].scale + 1e-300;
            prop_assert!(
                (got - want[i].value).abs() <= tol,
                "{}: hsv-aero {:.15e}, spec {:.15e}", name, got, want[i].value
            );
        }
    }
}

/// The worst tolerance ratio over a deterministic grid of the box, printed for the record
/// (`cargo test -- --nocapture`), and asserted ≤ 1 like the properties.
#[test]
fn partials_grid_worst_case() {
    let mut worst: f64 = 0.0;
    let k = CoefficientScaling {
        lift: 1.2,
        drag: 0.8,
        thrust: 1.1,
        moment: 0.9,
    };
    for veh in [
        common::rigid(),
        common::representative(),
        common::canard(-1.3),
    ] {
        for alpha_deg in [-5.0f64, -0.5, 0.2227, 1.5, 10.0] {
            for de_deg in [-20.0f64, 0.0, 12.3, 20.0] {
                for (v, h) in [(7000.0, 100000.0), (10000.0, 80000.0)] {
                    let x = AeroState {
                        v,
                        h,
                        alpha: alpha_deg.to_radians(),
                        delta_e: de_deg.to_radians(),
                        phi: 0.5,
                        eta: [3.0, -3.0, 1.0],
                    };
                    match check_partials(&veh, &k, &x) {
                        Ok(w) => worst = worst.max(w),
                        Err(e) => panic!("{}: {e}", veh.name),
                    }
                }
            }
        }
    }
    eprintln!("worst |fd - analytic| / tol on the grid: {worst:.3e}");
}
