//! The model against the reference values of spec `fahv-model.md` §6.2: trim table, static elastic
//! deflections, the published Jacobian of the rigid model, and RK4's order of convergence.

use hsv_aero::CoefficientScaling;
use hsv_core::{Command, Integrator, Plant, Rk4};
use hsv_dynamics::{FahvPlant, dopri5, idx, linearize, trim};
use hsv_scenario::{load_vehicle, workspace_root};

fn vehicle(name: &str) -> hsv_aero::Vehicle {
    load_vehicle(&workspace_root().join(format!("vehicles/{name}.toml"))).expect("vehicle file")
}

#[test]
fn trim_reproduces_spec_table() {
    let cases = [
        ("parker2007-rigid", 7702.0808, 1.644566, 12.539973, 0.268090),
        ("parker2007-rigid", 7846.4, 1.554120, 12.327096, 0.270209),
        ("fahv-representative", 7846.4, 1.505438, 12.368179, 0.266923),
    ];
    for (name, v, alpha_deg, de_deg, phi) in cases {
        let veh = vehicle(name);
        let t = trim(&veh, &CoefficientScaling::NOMINAL, v, 85000.0).expect("trim");
        assert!(
            (t.alpha.to_degrees() - alpha_deg).abs() < 1e-4,
            "{name} {v}: alpha {}",
            t.alpha.to_degrees()
        );
        assert!(
            (t.delta_e.to_degrees() - de_deg).abs() < 1e-4,
            "{name} {v}: de {}",
            t.delta_e.to_degrees()
        );
        assert!((t.phi - phi).abs() < 1e-5, "{name} {v}: phi {}", t.phi);
        // the trimmed state is an equilibrium of the full 11-state plant (h and η̇ included)
        let plant = FahvPlant::nominal(veh.clone());
        let dx = plant.derivative(0.0, &t.state(), &t.input());
        for (i, d) in dx.iter().enumerate() {
            assert!(d.abs() < 1e-9, "{name}: d/dt {} = {d}", idx::NAMES[i]);
        }
    }
}

#[test]
fn static_elastic_deflection_matches_spec() {
    let t = trim(
        &vehicle("fahv-representative"),
        &CoefficientScaling::NOMINAL,
        7846.4,
        85000.0,
    )
    .unwrap();
    for (got, want) in t.eta.iter().zip([1.354214, 0.164725, 0.020118]) {
        assert!((got - want).abs() < 1e-6, "eta {got} vs {want}");
    }
}

/// Spec §6.2: the published linearization (state [h, V, α, θ, q], g = 32.2) against our Jacobian.
#[test]
fn jacobian_matches_published_linearization() {
    let mut veh = vehicle("parker2007-rigid");
    veh.gravity = 32.2;
    let plant = FahvPlant::nominal(veh);
    let a_deg = 1.5153f64.to_radians();
    let mut x = [0.0; 11];
    x[idx::V] = 7702.0808;
    x[idx::H] = 85000.0;
    x[idx::ALPHA] = a_deg;
    x[idx::GAMMA] = 0.0; // θ = α, so γ = 0
    let u = Command {
        phi: 0.2514,
        delta_e: 11.4635f64.to_radians(),
    };
    let lin = linearize(&plant, 0.0, &x, &u);
    // new coordinates z = [h, V, α, θ, q]; old x_r = [V, γ, h, α, q] with γ = θ − α
    // x_r = T z
    let mut t = nalgebra::DMatrix::<f64>::zeros(5, 5);
    t[(0, 1)] = 1.0; // V
    t[(1, 3)] = 1.0; // γ = θ − α
    t[(1, 2)] = -1.0;
    t[(2, 0)] = 1.0; // h
    t[(3, 2)] = 1.0; // α
    t[(4, 4)] = 1.0; // q
    let a_r = lin.a.view((0, 0), (5, 5)).into_owned();
    let b_r = lin.b.view((0, 0), (5, 2)).into_owned();
    let tinv = t.clone().try_inverse().unwrap();
    let a_z = &tinv * a_r * &t;
    let b_z = &tinv * b_r;
    // published rows 2..5 (V, α, θ, q); row 1 (h) was not given
    let a_pub = [
        [0.0, -0.001346, 21.284, -32.2, 0.0],
        [0.0, -9.919e-7, -0.0696, 0.0, 1.0],
        [0.0, 0.0, 0.0, 0.0, 1.0],
        [0.0, -2.08e-6, 2.945, 0.0, 0.0],
    ];
    let b_pub = [
        [24.43, -37.19],
        [-8.385e-5, -0.01121],
        [0.0, 0.0],
        [0.123, -1.49],
    ];
    let close = |got: f64, want: f64| {
        if want == 0.0 {
            got.abs() < 1e-9
        } else {
            ((got - want) / want).abs() < 0.01
        }
    };
    for (r, row) in a_pub.iter().enumerate() {
        for c in 2..5 {
            let got = a_z[(r + 1, c)];
            assert!(
                close(got, row[c]),
                "A({},{}) = {got}, published {}",
                r + 2,
                c + 1,
                row[c]
            );
        }
    }
    for (r, row) in b_pub.iter().enumerate() {
        for c in 0..2 {
            let got = b_z[(r + 1, c)];
            assert!(
                close(got, row[c]),
                "B({},{}) = {got}, published {}",
                r + 2,
                c + 1,
                row[c]
            );
        }
    }
}

/// RK4 from a perturbed trim, 1 s, against Dormand–Prince at tight tolerance: order 4.
#[test]
fn rk4_converges_at_fourth_order() {
    let veh = vehicle("fahv-representative");
    let tr = trim(&veh, &CoefficientScaling::NOMINAL, 7846.4, 85000.0).unwrap();
    let plant = FahvPlant::nominal(veh);
    let mut x0 = tr.state();
    x0[idx::ALPHA] += 0.5f64.to_radians();
    x0[idx::Q] += 0.01;
    x0[idx::ETA[0]] += 0.05;
    let u = tr.input();
    let reference = dopri5(&plant, 0.0, &x0, &u, 1.0, 1e-13, 1e-13).unwrap();
    // weighted max-norm over the states (angles in rad, lengths in ft)
    let err = |dt: f64| {
        let n = (1.0 / dt).round() as usize;
        let mut x = x0;
        for i in 0..n {
            x = Rk4.step(&plant, i as f64 * dt, &x, &u, dt);
        }
        x.iter()
            .zip(&reference)
            .map(|(a, b)| (a - b).abs() / (1.0 + b.abs()))
            .fold(0.0, f64::max)
    };
    let (e4, e2, e1, e05) = (err(0.004), err(0.002), err(0.001), err(0.0005));
    let (r1, r2, r3) = (e4 / e2, e2 / e1, e1 / e05);
    eprintln!(
        "rk4 error: dt=4ms {e4:.3e}, 2ms {e2:.3e}, 1ms {e1:.3e}, 0.5ms {e05:.3e}; ratios {r1:.2}, {r2:.2}, {r3:.2}"
    );
    // the third elastic mode (109 rad/s, ω·dt = 0.44 at 4 ms) keeps the coarsest step pre-asymptotic:
    // the ratio climbs toward 2⁴ = 16 as dt falls
    assert!(r1 > 10.0 && r2 > 13.0, "ratios {r1} {r2}");
    assert!((15.0..17.0).contains(&r3), "asymptotic ratio {r3}");
    assert!(
        r1 < r2 && r2 < r3 + 0.5,
        "ratios not approaching 16: {r1} {r2} {r3}"
    );
}
