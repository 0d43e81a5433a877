//! The linear ESO on ż = u + D: exact step response, sine lag bound, discretisation, validation.

use approx::assert_relative_eq;
use hsv_core::{Channel, ChannelSignals, Observer};
use hsv_observers::{Eso, EsoParams, ObserverError};

/// Simulates ż = u + D(t) exactly (u held per step, D integrated analytically by `d_int`, the
/// antiderivative of D) and feeds the ESO; returns (t_k, D̂_k) for k ≥ 0.
fn run(w: f64, dt: f64, n: usize, d_int: impl Fn(f64) -> f64) -> Vec<(f64, f64)> {
    let mut eso = Eso::new(&EsoParams { bandwidth: w }).unwrap();
    let u = |t: f64| 0.3 * (2.0 * t).sin() - 1.0;
    let mut z = 10.0;
    let mut out = vec![(
        0.0,
        eso.update(
            dt,
            &ChannelSignals {
                z,
                ..Default::default()
            },
        ),
    )];
    for k in 0..n {
        let (t0, t1) = (k as f64 * dt, (k + 1) as f64 * dt);
        let uk = u(t0);
        z += dt * uk + d_int(t1) - d_int(t0);
        let sig = ChannelSignals {
            z,
            model_rate: uk,
            ..Default::default()
        };
        out.push((t1, eso.update(dt, &sig)));
    }
    out
}

/// The transfer ẑ2/D = ω²/(s + ω)² gives, for a step D from ẑ2 = 0, the error D(1 + ωt)e^{−ωt}.
/// With z interpolated linearly and u held the discretisation is exact, so the sampled estimate
/// matches it to rounding.
#[test]
fn constant_disturbance_follows_the_exact_step_response() {
    let (w, d) = (5.0, -2.5);
    for dt in [1e-3, 0.05, 0.5] {
        let n = (4.0 / dt) as usize;
        for (t, d_hat) in run(w, dt, n, |t| d * t) {
            let expected = d - d * (1.0 + w * t) * (-w * t).exp();
            assert!(
                (d_hat - expected).abs() < 1e-9 * d.abs() / dt.min(1.0),
                "dt = {dt}, t = {t}: {d_hat} vs {expected}"
            );
        }
    }
}

/// D = A sin(Ωt): steady error amplitude A|G(jΩ) − 1| = AΩ√(Ω² + 4ω²)/(ω² + Ω²), plus at most the
/// half-step lag AΩ·dt/2 of the step-averaged input (module docs).
#[test]
fn sine_disturbance_within_the_lag_bound() {
    let (w, a, om, dt) = (5.0_f64, 0.7, 1.0_f64, 1e-3);
    let g_mag = w * w / (w * w + om * om);
    let g_arg = -2.0 * (om / w).atan();
    let err_amp = a * om * (om * om + 4.0 * w * w).sqrt() / (w * w + om * om);
    let sampling = a * om * dt / 2.0;
    let trace = run(w, dt, 20_000, |t| -a * (om * t).cos() / om);
    let (mut max_err, mut max_dev) = (0.0_f64, 0.0_f64);
    for &(t, d_hat) in trace.iter().filter(|(t, _)| *t > 8.0) {
        max_err = max_err.max((d_hat - a * (om * t).sin()).abs());
        max_dev = max_dev.max((d_hat - a * g_mag * (om * t + g_arg).sin()).abs());
    }
    assert!(
        max_err <= err_amp + sampling,
        "{max_err} > {err_amp} + {sampling}"
    );
    assert!(
        max_err >= 0.99 * err_amp,
        "{max_err} ≪ {err_amp}: the lag analysis is off"
    );
    // the transient (1 + ωt)e^{−ωt} is 1e-16 by t = 8 s: only sampling separates D̂ from the
    // continuous steady state
    assert!(max_dev <= sampling, "{max_dev} > {sampling}");
}

#[test]
fn first_update_initialises_and_reset_rearms() {
    let mut eso = Eso::new(&EsoParams::default()).unwrap();
    let sig = ChannelSignals {
        z: 42.0,
        model_rate: 3.0,
        ..Default::default()
    };
    assert_relative_eq!(eso.update(1e-3, &sig), 0.0);
    assert_eq!(eso.states().0.to_bits(), 42.0_f64.to_bits());
    eso.update(1e-3, &ChannelSignals { z: 42.1, ..sig });
    assert!(eso.estimate().abs() > 0.0);
    Observer::reset(&mut eso);
    assert_relative_eq!(eso.update(1e-3, &ChannelSignals { z: -1.0, ..sig }), 0.0);
    assert_relative_eq!(eso.states().0, -1.0);
    // bad steps only record the measurement
    for dt in [0.0, -1.0, f64::NAN] {
        assert_relative_eq!(eso.update(dt, &ChannelSignals { z: 5.0, ..sig }), 0.0);
        assert_relative_eq!(eso.states().0, -1.0);
    }
}

#[test]
fn bandwidth_is_validated() {
    for bandwidth in [0.0, -5.0, f64::NAN, f64::INFINITY] {
        match Eso::new(&EsoParams { bandwidth }) {
            Err(ObserverError::InvalidParam { field, .. }) => assert_eq!(field, "bandwidth"),
            Ok(_) => panic!("bandwidth = {bandwidth} accepted"),
        }
    }
    assert_eq!(
        EsoParams { bandwidth: 0.0 }
            .check()
            .unwrap_err()
            .to_string(),
        "invalid bandwidth: expected a finite value > 0, found 0"
    );
}

#[test]
fn per_channel_defaults_are_five_over_t() {
    for (c, w) in [
        (Channel::V, 5.0),
        (Channel::H, 2.5),
        (Channel::Gamma, 2.5),
        (Channel::Alpha, 10.0),
        (Channel::Q, 50.0),
    ] {
        assert_relative_eq!(EsoParams::per_channel_defaults(c).bandwidth, w);
    }
    assert!(EsoParams::for_channel(Channel::V, 0.0).check().is_err());
}
