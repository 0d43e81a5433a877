//! Observer selection by configuration.

use approx::assert_relative_eq;
use hsv_core::{Channel, ChannelSignals};
use hsv_elm::ElmParams;
use hsv_observers::{EsoParams, ObserverError, ObserverKind, ObserverParams, RbfParams};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

#[test]
fn kinds_round_trip_by_name() {
    for k in ObserverKind::ALL {
        assert_eq!(ObserverKind::from_name(k.name()), Some(k));
        assert_eq!(
            ObserverParams::per_channel_defaults(k, Channel::Q).kind(),
            k
        );
    }
    assert_eq!(ObserverKind::from_name("kalman"), None);
    assert_eq!(ObserverParams::default(), ObserverParams::None);
}

#[test]
fn every_kind_builds_and_estimates() {
    let sig = ChannelSignals {
        e: 0.01,
        s: 0.02,
        z: 1.0,
        model_rate: 0.5,
    };
    for c in Channel::ALL {
        for k in ObserverKind::ALL {
            let params = ObserverParams::per_channel_defaults(k, c);
            params.check().unwrap();
            let mut o = params.build(&mut ChaCha8Rng::seed_from_u64(1)).unwrap();
            let mut d = 0.0;
            for i in 0..100 {
                let z = sig.z + 0.01 * i as f64;
                d = o.update(1e-3, &ChannelSignals { z, ..sig });
            }
            assert!(d.is_finite());
            if k == ObserverKind::None {
                assert_relative_eq!(d, 0.0);
            } else {
                assert!(d.abs() > 0.0, "{k:?} on {c:?} estimated nothing");
            }
        }
    }
}

#[test]
fn only_the_elm_draws_from_the_generator() {
    let next_after = |params: ObserverParams| {
        let mut rng = ChaCha8Rng::seed_from_u64(99);
        params.build(&mut rng).unwrap();
        rng.next_u64()
    };
    let fresh = ChaCha8Rng::seed_from_u64(99).next_u64();
    assert_eq!(next_after(ObserverParams::None), fresh);
    assert_eq!(next_after(ObserverParams::Rbf(RbfParams::default())), fresh);
    assert_eq!(next_after(ObserverParams::Eso(EsoParams::default())), fresh);
    let mut rng = ChaCha8Rng::seed_from_u64(99);
    for _ in 0..2 * ElmParams::default().hidden {
        rng.next_u64();
    }
    assert_eq!(
        next_after(ObserverParams::Elm(ElmParams::default())),
        rng.next_u64()
    );
}

#[test]
fn invalid_params_fail_to_build_naming_the_field() {
    let cases = [
        (
            ObserverParams::Elm(ElmParams {
                hidden: 0,
                ..ElmParams::default()
            }),
            "hidden",
        ),
        (
            ObserverParams::Elm(ElmParams {
                input_scale: f64::NAN,
                ..ElmParams::default()
            }),
            "input_scale",
        ),
        (
            ObserverParams::Rbf(RbfParams {
                width: 0.0,
                ..RbfParams::default()
            }),
            "width",
        ),
        (
            ObserverParams::Eso(EsoParams { bandwidth: -1.0 }),
            "bandwidth",
        ),
    ];
    for (params, field) in cases {
        assert!(matches!(
            params.check(),
            Err(ObserverError::InvalidParam { field: f, .. }) if f == field
        ));
        match params.build(&mut ChaCha8Rng::seed_from_u64(0)) {
            Err(ObserverError::InvalidParam { field: f, .. }) => assert_eq!(f, field),
            Ok(_) => panic!("{params:?} built"),
        }
    }
}
