//! The registry's built-in observer kinds (`hsv_scenario::builtin::observers`; paper Eq. 9–13,
//! spec §5): each builds from its per-channel defaults and estimates, only the ELM draws from the
//! scenario's generator (so switching another channel's observer never moves the ELM's weights),
//! and invalid parameters fail to build naming the field.

use approx::assert_relative_eq;
use hsv_core::{BoxedChannelObserver, Channel, ChannelSignals};
use hsv_elm::ElmParams;
use hsv_observers::{EsoParams, ObserverError, RbfParams};
use hsv_scenario::builtin::observers::{ElmKind, EsoKind, NoneKind, RbfKind, RbfSpec};
use hsv_scenario::{BuildError, ObserverContext, ObserverKind};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// The per-channel defaults of `kind` at the channel's nominal horizon, built.
fn defaults(kind: &str, channel: Channel, rng: &mut ChaCha8Rng) -> BoxedChannelObserver {
    let horizon = hsv_elm::nominal_prediction_horizon(channel);
    let ctx = ObserverContext { channel, horizon };
    match kind {
        "none" => NoneKind::build(&(), &ctx, rng),
        "elm" => ElmKind::build(&spec(ElmParams::for_channel(channel, horizon)), &ctx, rng),
        "rbf" => RbfKind::build(
            &RbfSpec {
                params: RbfParams::for_channel(channel, horizon),
                centres: None,
            },
            &ctx,
            rng,
        ),
        "eso" => EsoKind::build(&EsoParams::for_channel(channel, horizon), &ctx, rng),
        other => panic!("no kind {other}"),
    }
    .unwrap()
}

const KINDS: [&str; 4] = ["none", "elm", "rbf", "eso"];

#[test]
fn every_kind_builds_and_estimates() {
    let sig = ChannelSignals {
        e: 0.01,
        s: 0.02,
        z: 1.0,
        model_rate: 0.5,
    };
    for c in [Channel::V, Channel::Gamma, Channel::Alpha, Channel::Q] {
        for k in KINDS {
            let mut o = defaults(k, c, &mut ChaCha8Rng::seed_from_u64(1));
            let mut d = 0.0;
            for i in 0..100 {
                let z = sig.z + 0.01 * i as f64;
                d = o.update(1e-3, &ChannelSignals { z, ..sig });
            }
            assert!(d.is_finite());
            if k == "none" {
                assert_relative_eq!(d, 0.0);
            } else {
                assert!(d.abs() > 0.0, "{k} on {c:?} estimated nothing");
            }
        }
    }
}

#[test]
fn only_the_elm_draws_from_the_generator() {
    let next_after = |kind: &str| {
        let mut rng = ChaCha8Rng::seed_from_u64(99);
        defaults(kind, Channel::V, &mut rng);
        rng.next_u64()
    };
    let fresh = ChaCha8Rng::seed_from_u64(99).next_u64();
    for k in ["none", "rbf", "eso"] {
        assert_eq!(next_after(k), fresh, "{k}");
    }
    let mut rng = ChaCha8Rng::seed_from_u64(99);
    for _ in 0..2 * ElmParams::per_channel_defaults(Channel::V).hidden {
        rng.next_u64();
    }
    assert_eq!(next_after("elm"), rng.next_u64());
}

#[test]
fn invalid_params_fail_to_build_naming_the_field() {
    let ctx = ObserverContext {
        channel: Channel::V,
        horizon: 1.0,
    };
    let rng = &mut ChaCha8Rng::seed_from_u64(0);
    let field = |r: Result<BoxedChannelObserver, BuildError>| match r {
        Err(BuildError::Observer(ObserverError::InvalidParam { field, .. })) => field,
        Err(e) => panic!("another error: {e}"),
        Ok(_) => panic!("built"),
    };
    let elm = ElmParams::per_channel_defaults(Channel::V);
    let hidden = ElmParams { hidden: 0, ..elm };
    assert_eq!(field(ElmKind::build(&spec(hidden), &ctx, rng)), "hidden");
    let scale = ElmParams {
        input_scale: f64::NAN,
        ..elm
    };
    assert_eq!(
        field(ElmKind::build(&spec(scale), &ctx, rng)),
        "input_scale"
    );
    let width = RbfParams {
        width: 0.0,
        ..RbfParams::per_channel_defaults(Channel::V)
    };
    let width = RbfSpec {
        params: width,
        centres: None,
    };
    assert_eq!(field(RbfKind::build(&width, &ctx, rng)), "width");
    let eso = EsoParams { bandwidth: -1.0 };
    assert_eq!(field(EsoKind::build(&eso, &ctx, rng)), "bandwidth");
}

/// An ELM kind's parameters without an explicit network.
fn spec(params: ElmParams) -> hsv_scenario::builtin::observers::ElmSpec {
    hsv_scenario::builtin::observers::ElmSpec {
        params,
        network: None,
    }
}
