//! Behaviour of the ELM observer: seeding, the discrete law, leakage, projection, validation, and
//! disturbance estimation in a closed scalar loop.

use approx::assert_relative_eq;
use hsv_core::{BoxedChannelObserver, Channel, ChannelSignals, Observer};
use hsv_elm::{
    Adaptation, ElmError, ElmObserver, ElmParams, channel_error_scale, critical_learning_rate,
    nominal_prediction_horizon,
};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

fn bits(v: &[f64]) -> Vec<u64> {
    v.iter().map(|x| x.to_bits()).collect()
}

fn sigmoid(x: f64) -> f64 {
    1.0 / (1.0 + (-x).exp())
}

#[test]
fn weights_depend_only_on_the_seed() {
    let p = ElmParams::default();
    let a = ElmObserver::from_seed(&p, 7).unwrap();
    let b = ElmObserver::from_seed(&p, 7).unwrap();
    let c = ElmObserver::from_seed(&p, 8).unwrap();
    assert_eq!(bits(a.input_weights()), bits(b.input_weights()));
    assert_eq!(bits(a.biases()), bits(b.biases()));
    assert_ne!(bits(a.input_weights()), bits(c.input_weights()));
    assert_ne!(bits(a.biases()), bits(c.biases()));

    // from_seed is the caller-owned generator seeded the same way; one generator feeding two
    // observers gives two different networks (the draws continue the sequence)
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    let d = ElmObserver::try_new(&p, &mut rng).unwrap();
    let e = ElmObserver::try_new(&p, &mut rng).unwrap();
    assert_eq!(bits(a.input_weights()), bits(d.input_weights()));
    assert_ne!(bits(d.input_weights()), bits(e.input_weights()));

    // neuron-by-neuron draws: a smaller network is a prefix of a larger one
    let small = ElmObserver::from_seed(&ElmParams { hidden: 5, ..p }, 7).unwrap();
    assert_eq!(bits(small.input_weights()), bits(&a.input_weights()[..5]));
    assert_eq!(bits(small.biases()), bits(&a.biases()[..5]));
}

#[test]
fn weights_are_drawn_in_the_documented_ranges() {
    let p = ElmParams {
        hidden: 500,
        input_scale: 0.01,
        weight_range: 2.0,
        bias_range: 0.5,
        ..ElmParams::default()
    };
    let o = ElmObserver::from_seed(&p, 1).unwrap();
    let scaled: Vec<f64> = o.input_weights().iter().map(|w| w * 0.01).collect();
    assert!(scaled.iter().all(|w| (-2.0..2.0).contains(w)));
    assert!(o.biases().iter().all(|b| (-0.5..0.5).contains(b)));
    // both signs and most of the range are used
    let max = scaled.iter().cloned().fold(f64::MIN, f64::max);
    let min = scaled.iter().cloned().fold(f64::MAX, f64::min);
    assert!(max > 1.9 && min < -1.9, "{min} {max}");
}

/// Spec §7: without the 1/e_ref scaling a γ-channel error of 0.01 rad barely moves H.
#[test]
fn input_scaling_makes_h_depend_on_e() {
    let spread = |input_scale: f64| {
        let p = ElmParams {
            input_scale,
            ..ElmParams::per_channel_defaults(Channel::Gamma)
        };
        let mut o = ElmObserver::from_seed(&p, 3).unwrap();
        let h0 = o.hidden_output().to_vec();
        o.step(0.0, 0.01, 0.0);
        o.hidden_output()
            .iter()
            .zip(&h0)
            .map(|(a, b)| (a - b).abs())
            .fold(0.0, f64::max)
    };
    // σ′ ≤ 1/4: unscaled, |ΔH| ≤ 0.01·1/4; scaled by 1/0.01 the arguments move by up to 1
    assert!(spread(1.0) <= 0.0025);
    assert!(spread(channel_error_scale(Channel::Gamma)) > 0.1);
}

#[test]
fn beta_evolves_by_the_discrete_law() {
    let p = ElmParams {
        hidden: 8,
        adaptation: Adaptation {
            initial_weight: 0.05,
            ..Adaptation::new(0.3)
        },
        ..ElmParams::default()
    };
    let mut o = ElmObserver::from_seed(&p, 11).unwrap();
    let (dt, e, s, n) = (1e-3, 0.4, -0.7, 250);
    let h: Vec<f64> = o
        .input_weights()
        .iter()
        .zip(o.biases())
        .map(|(w, b)| sigmoid(w * e + b))
        .collect();
    let mut last = 0.0;
    for _ in 0..n {
        last = o.step(dt, e, s);
    }
    for (i, (beta, hi)) in o.weights().iter().zip(&h).enumerate() {
        let expected = 0.05 + n as f64 * dt * 0.3 * s * hi;
        assert_relative_eq!(*beta, expected, max_relative = 1e-12);
        assert_relative_eq!(o.hidden_output()[i], *hi, max_relative = 1e-15);
    }
    let d_hat: f64 = o.weights().iter().zip(&h).map(|(b, h)| b * h).sum();
    assert_relative_eq!(last, d_hat, max_relative = 1e-12);
    assert_relative_eq!(o.estimate(), d_hat, max_relative = 1e-12);

    // the Observer interface reads e and s; reset restores β̂₀ and keeps ω, b
    let omega = bits(o.input_weights());
    let mut boxed: BoxedChannelObserver = Box::new(o);
    boxed.reset();
    let sig = ChannelSignals {
        e,
        s,
        z: 123.0,
        model_rate: -4.0,
    };
    let first = boxed.update(dt, &sig);
    let expected: f64 = h.iter().map(|hi| (0.05 + dt * 0.3 * s * hi) * hi).sum();
    assert_relative_eq!(first, expected, max_relative = 1e-12);
    let mut again = ElmObserver::from_seed(&p, 11).unwrap();
    assert_eq!(bits(again.input_weights()), omega);
    again.reset();
    assert!(again.weights().iter().all(|b| (b - 0.05).abs() < 1e-15));
}

/// With s = 0 the implicit leakage step is β̂ ← β̂/(1 + dt η σ): β̂_N = β̂₀(1 + dt η σ)^{−N}, which
/// approaches the continuous e^{−ησt} as dt → 0.
#[test]
fn leakage_decays_beta_when_s_is_zero() {
    let (eta, sigma) = (2.0, 0.5);
    let p = ElmParams {
        adaptation: Adaptation {
            initial_weight: 1.0,
            leakage: sigma,
            ..Adaptation::new(eta)
        },
        ..ElmParams::default()
    };
    let mut o = ElmObserver::from_seed(&p, 5).unwrap();
    let (dt, n) = (1e-3, 3000);
    for _ in 0..n {
        o.step(dt, 0.2, 0.0);
    }
    let discrete = (1.0 + dt * eta * sigma).powi(-n);
    let continuous = (-eta * sigma * n as f64 * dt).exp();
    for b in o.weights() {
        assert_relative_eq!(*b, discrete, max_relative = 1e-12);
        // relative gap ≈ t·(ησ)²·dt/2 = 3e-3
        assert_relative_eq!(*b, continuous, max_relative = 4e-3);
    }
    // without leakage the weights stay put
    let mut q = p;
    q.adaptation.leakage = 0.0;
    let mut still = ElmObserver::from_seed(&q, 5).unwrap();
    still.step(dt, 0.2, 0.0);
    assert!(still.weights().iter().all(|b| (b - 1.0).abs() < 1e-15));
}

#[test]
fn projection_keeps_beta_in_the_ball() {
    let bound = 0.5;
    let p = ElmParams {
        adaptation: Adaptation {
            bound: Some(bound),
            ..Adaptation::new(10.0)
        },
        ..ElmParams::default()
    };
    let mut o = ElmObserver::from_seed(&p, 9).unwrap();
    let mut max_norm = 0.0_f64;
    for k in 0..2000 {
        o.step(1e-3, 0.3 * (k as f64 * 0.01).sin(), 5.0);
        let norm = o.weights().iter().map(|b| b * b).sum::<f64>().sqrt();
        max_norm = max_norm.max(norm);
    }
    assert!(max_norm <= bound * (1.0 + 1e-12), "{max_norm}");
    assert!(
        max_norm >= bound * (1.0 - 1e-12),
        "the projection was never active"
    );
}

#[test]
fn invalid_params_name_the_field() {
    let ok = ElmParams::default();
    let mut cases: Vec<(&str, ElmParams)> = vec![
        ("hidden", ElmParams { hidden: 0, ..ok }),
        (
            "hidden",
            ElmParams {
                hidden: 1 << 20,
                ..ok
            },
        ),
        (
            "input_scale",
            ElmParams {
                input_scale: 0.0,
                ..ok
            },
        ),
        (
            "input_scale",
            ElmParams {
                input_scale: -0.01,
                ..ok
            },
        ),
        (
            "input_scale",
            ElmParams {
                input_scale: f64::NAN,
                ..ok
            },
        ),
        (
            "weight_range",
            ElmParams {
                weight_range: f64::INFINITY,
                ..ok
            },
        ),
        (
            "bias_range",
            ElmParams {
                bias_range: -1.0,
                ..ok
            },
        ),
    ];
    // the adaptation law's fields (checked by `Adaptation::check`, named as its fields)
    let law = |f: fn(&mut Adaptation)| {
        let mut p = ok;
        f(&mut p.adaptation);
        p
    };
    cases.extend([
        ("learning_rate", law(|a| a.learning_rate = -1e-3)),
        ("learning_rate", law(|a| a.learning_rate = f64::NAN)),
        ("initial_weight", law(|a| a.initial_weight = f64::NAN)),
        ("leakage", law(|a| a.leakage = -0.1)),
        ("bound", law(|a| a.bound = Some(0.0))),
        ("bound", law(|a| a.bound = Some(f64::NAN))),
        (
            "initial_weight",
            law(|a| {
                a.initial_weight = 1.0;
                a.bound = Some(1.0);
            }),
        ),
    ]);
    for (field, p) in cases {
        match p.check() {
            Err(ElmError::InvalidParam { field: f, .. }) => assert_eq!(f, field, "{p:?}"),
            Ok(_) => panic!("{field} accepted in {p:?}"),
        }
        let msg = ElmObserver::from_seed(&p, 0).err().unwrap().to_string();
        assert!(
            msg.starts_with(&format!("invalid {field}: expected ")),
            "{msg}"
        );
    }
    assert_eq!(
        ElmParams { hidden: 0, ..ok }
            .check()
            .unwrap_err()
            .to_string(),
        "invalid hidden: expected an integer in 1..=65536, found 0"
    );
}

#[test]
fn per_channel_defaults_follow_the_documented_rules() {
    let expected = [
        (Channel::V, 1.0, 0.05),
        (Channel::H, 1.0, 0.0125),
        (Channel::Gamma, 0.01, 0.0125),
        (Channel::Alpha, 0.01, 0.2),
        (Channel::Q, 0.1, 5.0),
    ];
    for (c, e_ref, eta) in expected {
        let p = ElmParams::per_channel_defaults(c);
        p.check().unwrap();
        assert_eq!(p.hidden, 20);
        assert_relative_eq!(p.input_scale, e_ref);
        assert_relative_eq!(p.adaptation.learning_rate, eta, max_relative = 1e-15);
        let t = nominal_prediction_horizon(c);
        assert_relative_eq!(p.adaptation.learning_rate, critical_learning_rate(20, t));
        assert_eq!(p.adaptation, Adaptation::new(p.adaptation.learning_rate));
    }
    assert!(critical_learning_rate(0, 1.0).is_nan());
    assert!(critical_learning_rate(20, 0.0).is_nan());
    assert!(ElmParams::for_channel(Channel::V, -1.0).check().is_err());
}

/// Simulates ẋ = −x/T + D(t) − D̂ with s = e = x (explicit Euler, dt = 1 ms) and returns
/// (t, D − D̂) samples, plus k = η‖H(0)‖².
fn closed_loop(d: impl Fn(f64) -> f64, t_end: f64) -> (Vec<(f64, f64)>, f64, f64) {
    let c = Channel::V;
    let t_pred = nominal_prediction_horizon(c);
    let p = ElmParams::per_channel_defaults(c);
    let mut o = ElmObserver::from_seed(&p, 2024).unwrap();
    let k = p.adaptation.learning_rate * o.hidden_output().iter().map(|h| h * h).sum::<f64>();
    let dt = 1e-3;
    let (mut x, mut t) = (0.0, 0.0);
    let mut out = Vec::new();
    while t < t_end {
        let d_hat = o.update(
            dt,
            &ChannelSignals {
                e: x,
                s: x,
                ..Default::default()
            },
        );
        out.push((t, d(t) - d_hat));
        x += dt * (-x / t_pred + d(t) - d_hat);
        t += dt;
    }
    (out, k, t_pred)
}

/// Linearised about s = 0 (H ≈ H(0)): ṡ = −s/T + D̃, D̂̇ = k s, k = η‖H(0)‖², i.e.
/// λ² + λ/T + k = 0. At critical damping (k = 1/(4T²)) a step D gives D̃(t) = D(1 + pt)e^{−pt},
/// p = 1/(2T); in general p is the slowest pole's rate, and we allow a factor 2 for k ≠ 1/(4T²)
/// and for H(e) moving during the transient.
#[test]
fn closed_loop_estimates_a_constant_disturbance() {
    let d0 = 0.5;
    let (trace, k, t) = closed_loop(|_| d0, 40.0);
    let kappa = 4.0 * t * t * k;
    assert!(
        (0.8..1.3).contains(&kappa),
        "‖H(0)‖² far from n/4: κ = {kappa}"
    );
    let p = if kappa <= 1.0 {
        (1.0 - (1.0 - kappa).sqrt()) / (2.0 * t)
    } else {
        1.0 / (2.0 * t)
    };
    for &(time, err) in trace.iter().filter(|(time, _)| *time > 5.0) {
        let bound = 2.0 * d0 * (1.0 + p * time) * (-p * time).exp();
        assert!(
            err.abs() <= bound,
            "t = {time}: |D − D̂| = {} > {bound}",
            err.abs()
        );
    }
    let (_, last) = trace.last().unwrap();
    assert!(last.abs() < 1e-6 * d0, "{last}");
}

/// D = D0 + A sin(Ωt): the linearised error transfer is E(s) = s(s + 1/T)/(s² + s/T + k), so the
/// steady error amplitude is A|E(jΩ)| (≈ AΩ/(kT) = 4AΩT at critical damping). Allow 20 % for the
/// variation of H(e) and the Euler steps.
#[test]
fn closed_loop_tracks_a_slowly_varying_disturbance() {
    let (d0, a, w) = (0.5, 0.3, 0.05);
    let (trace, k, t) = closed_loop(|time| d0 + a * (w * time).sin(), 300.0);
    // |E(jΩ)| = Ω√(Ω² + 1/T²) / |k − Ω² + jΩ/T|
    let e_mag = w * (w * w + 1.0 / (t * t)).sqrt() / ((k - w * w).powi(2) + (w / t).powi(2)).sqrt();
    let bound = a * e_mag;
    let max_err = trace
        .iter()
        .filter(|(time, _)| *time > 100.0)
        .map(|(_, e)| e.abs())
        .fold(0.0, f64::max);
    assert!(max_err <= 1.2 * bound, "{max_err} > 1.2·{bound}");
    assert!(
        max_err >= 0.8 * bound,
        "{max_err} ≪ {bound}: the analysis is off"
    );
    // and far better than no observer (error amplitude ≈ D0 + A)
    assert!(max_err < 0.15 * (d0 + a));
}
