//! The RBF-NN observer: features, the discrete law, a closed-loop estimate, defaults, validation.

use approx::assert_relative_eq;
use hsv_core::{Channel, ChannelSignals, Observer};
use hsv_elm::{Adaptation, channel_error_scale, nominal_prediction_horizon};
use hsv_observers::{ObserverError, RbfObserver, RbfParams};

#[test]
fn centres_are_evenly_spaced_and_features_gaussian() {
    let p = RbfParams {
        centres: 5,
        e_range: 2.0,
        width: 0.5,
        ..RbfParams::default()
    };
    let mut o = RbfObserver::try_new(&p).unwrap();
    let expected = [-2.0, -1.0, 0.0, 1.0, 2.0];
    for (c, x) in o.centres().iter().zip(expected) {
        assert_relative_eq!(*c, x);
    }
    o.step(0.0, 0.7, 0.0);
    for (h, c) in o.hidden_output().iter().zip(expected) {
        assert_relative_eq!(
            *h,
            (-(0.7 - c) * (0.7 - c) / (2.0 * 0.25)).exp(),
            max_relative = 1e-15
        );
    }
    let single = RbfObserver::try_new(&RbfParams { centres: 1, ..p }).unwrap();
    assert_relative_eq!(single.centres()[0], 0.0);
}

#[test]
fn weights_evolve_by_the_discrete_law() {
    let p = RbfParams {
        adaptation: Adaptation {
            initial_weight: -0.1,
            leakage: 0.25,
            ..Adaptation::new(0.8)
        },
        ..RbfParams::default()
    };
    let a = p.adaptation;
    let mut o = RbfObserver::try_new(&p).unwrap();
    let (dt, e, s, n) = (2e-3, 0.35, 1.5, 400);
    let h: Vec<f64> = o
        .centres()
        .iter()
        .map(|c| (-(e - c) * (e - c) / (2.0 * p.width * p.width)).exp())
        .collect();
    for _ in 0..n {
        o.update(
            dt,
            &ChannelSignals {
                e,
                s,
                ..Default::default()
            },
        );
    }
    // W_k = (W_{k−1} + dt η s h)/(1 + dt η σ): fixed point W* = s h/σ, W_N = W* + (W0 − W*)q^N
    let q = 1.0 / (1.0 + dt * a.learning_rate * a.leakage);
    for (w, hi) in o.weights().iter().zip(&h) {
        let w_star = s * hi / a.leakage;
        assert_relative_eq!(
            *w,
            w_star + (a.initial_weight - w_star) * q.powi(n),
            max_relative = 1e-12,
            epsilon = 1e-15
        );
    }
    let d_hat: f64 = o.weights().iter().zip(&h).map(|(w, h)| w * h).sum();
    assert_relative_eq!(o.estimate(), d_hat, max_relative = 1e-12);
    Observer::reset(&mut o);
    assert!(o.weights().iter().all(|w| (w + 0.1).abs() < 1e-15));
}

#[test]
fn errors_far_outside_the_range_silence_the_features() {
    let mut o = RbfObserver::try_new(&RbfParams::default()).unwrap();
    for _ in 0..100 {
        o.step(1e-2, 0.1, 1.0);
    }
    assert!(o.estimate().abs() > 1e-3);
    // e = 10 e_ref: every bump is ≤ exp(−8²/2) ≈ 1e-14
    let est = o.step(1e-2, 10.0 * channel_error_scale(Channel::V), 1.0);
    assert!(est.abs() < 1e-12, "{est}");
}

/// The loop of the ELM's closed-loop test (`hsv-elm/tests/elm.rs`): ẋ = −x/T + D − D̂, s = e = x.
/// Linearised: s̈ + ṡ/T + k s = 0 with k = η‖h(0)‖² (= 1/(4T²) for the default η, by
/// construction). Exactly critical damping is fragile here: D̂ = Ŵ·h(e) also moves with e, adding
/// Ŵ·h′(0) to the damping and splitting the double pole into a slow one. So the test runs at twice
/// the default η: k = 1/(2T²), poles (−1 ± j)/(2T), D̃(t) = D e^{−t/2T}(cos + sin)(t/2T), so
/// |D̃| ≤ √2·D·e^{−t/2T}, an envelope that extra damping cannot slow (until it is 41 % larger).
/// Allow a factor 2 over e^{−t/2T}.
#[test]
fn closed_loop_estimates_a_constant_disturbance() {
    let c = Channel::V;
    let t_pred = nominal_prediction_horizon(c);
    let mut p = RbfParams::per_channel_defaults(c);
    assert_relative_eq!(
        4.0 * t_pred * t_pred * p.adaptation.learning_rate * p.feature_norm_sq_at_zero(),
        1.0,
        max_relative = 1e-12
    );
    p.adaptation.learning_rate *= 2.0;
    let mut o = RbfObserver::try_new(&p).unwrap();
    let (d0, dt) = (0.5, 1e-3);
    let pole = 1.0 / (2.0 * t_pred);
    let (mut x, mut t) = (0.0, 0.0);
    let mut last = f64::NAN;
    while t < 40.0 {
        let d_hat = o.update(
            dt,
            &ChannelSignals {
                e: x,
                s: x,
                ..Default::default()
            },
        );
        last = d0 - d_hat;
        let bound = 2.0 * d0 * (-pole * t).exp();
        assert!(last.abs() <= bound, "t = {t}: {last} > {bound}");
        x += dt * (-x / t_pred + d0 - d_hat);
        t += dt;
    }
    assert!(last.abs() < 1e-6 * d0, "{last}");
}

#[test]
fn per_channel_defaults() {
    for c in Channel::ALL {
        let p = RbfParams::per_channel_defaults(c);
        p.check().unwrap();
        let e_ref = channel_error_scale(c);
        assert_eq!(p.centres, 11);
        assert_relative_eq!(p.e_range, 2.0 * e_ref);
        assert_relative_eq!(p.width, e_ref);
        // ‖h(0)‖² = 1 + 2 Σ_{j=1..5} exp(−(0.4 j)²) for these centres, independent of e_ref
        let h2 = 1.0
            + 2.0
                * (1..=5)
                    .map(|j| (-(0.4 * j as f64).powi(2)).exp())
                    .sum::<f64>();
        assert_relative_eq!(p.feature_norm_sq_at_zero(), h2, max_relative = 1e-12);
        let t = nominal_prediction_horizon(c);
        assert_relative_eq!(
            p.adaptation.learning_rate,
            1.0 / (4.0 * t * t * h2),
            max_relative = 1e-12
        );
        assert_eq!(p.adaptation, Adaptation::new(p.adaptation.learning_rate));
    }
    assert!(RbfParams::default().critical_learning_rate(0.0).is_nan());
}

#[test]
fn invalid_params_name_the_field() {
    let ok = RbfParams::default();
    let mut cases: Vec<(&str, RbfParams)> = vec![
        ("centres", RbfParams { centres: 0, ..ok }),
        ("e_range", RbfParams { e_range: 0.0, ..ok }),
        (
            "e_range",
            RbfParams {
                e_range: f64::NAN,
                ..ok
            },
        ),
        ("width", RbfParams { width: -1.0, ..ok }),
    ];
    // the adaptation law's fields (checked by `Adaptation::check`, named as its fields)
    let law = |f: fn(&mut Adaptation)| {
        let mut p = ok;
        f(&mut p.adaptation);
        p
    };
    cases.extend([
        ("learning_rate", law(|a| a.learning_rate = -1.0)),
        ("learning_rate", law(|a| a.learning_rate = f64::INFINITY)),
        ("initial_weight", law(|a| a.initial_weight = f64::NAN)),
        ("leakage", law(|a| a.leakage = -1e-3)),
        ("bound", law(|a| a.bound = Some(-1.0))),
        (
            "initial_weight",
            law(|a| {
                a.initial_weight = 1.0;
                a.bound = Some(0.5);
            }),
        ),
    ]);
    for (field, p) in cases {
        match p.check() {
            Err(ObserverError::InvalidParam { field: f, .. }) => assert_eq!(f, field, "{p:?}"),
            Ok(_) => panic!("{field} accepted in {p:?}"),
        }
        let msg = RbfObserver::try_new(&p).err().unwrap().to_string();
        assert!(
            msg.starts_with(&format!("invalid {field}: expected ")),
            "{msg}"
        );
    }
}
