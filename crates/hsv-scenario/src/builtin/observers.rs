//! The observer kinds hsv ships (paper §2.2–2.3, Eq. 9–13; spec §5): `none` (D̂ = 0, "SMPC
//! alone"), `elm` (the extreme learning machine of `hsv-elm`), `rbf` (an RBF network on the same
//! adaptive core, `hsv-observers`) and `eso` (a linear extended state observer). Omitted
//! parameters take the per-channel defaults of `hsv-elm` / `hsv-observers`, computed for the
//! channel's prediction horizon T_z; the default learning rate η = η_crit follows an overridden
//! `hidden` / `centres` / `width`.

use hsv_core::{BoxedChannelObserver, NoObserver};
use hsv_elm::{ElmObserver, ElmParams, SigmoidFeatures};
use hsv_observers::{Eso, EsoParams, RbfObserver, RbfParams};
use rand_chacha::ChaCha8Rng;
use serde::Deserialize;

use crate::BuildError;
use crate::checks::Checks;
use crate::registry::{ObserverContext, ObserverKind};

/// `kind = "none"`: no parameters.
#[derive(Debug, Clone, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct NoFile {}

/// The observer that estimates nothing.
#[derive(Debug, Clone, Copy)]
pub struct NoneKind;

impl ObserverKind for NoneKind {
    type File = NoFile;
    type Params = ();
    fn validate(_f: NoFile, _ctx: &ObserverContext, _c: &mut Checks) -> Option<()> {
        Some(())
    }
    fn build(
        _p: &(),
        _ctx: &ObserverContext,
        _rng: &mut ChaCha8Rng,
    ) -> Result<BoxedChannelObserver, BuildError> {
        Ok(Box::new(NoObserver))
    }
}

/// `kind = "elm"`: the ELM's parameters (every key optional).
#[derive(Debug, Clone, Default, Deserialize)]
#[serde(deny_unknown_fields, rename_all = "kebab-case")]
pub struct ElmFile {
    /// Hidden nodes n.
    pub hidden: Option<usize>,
    /// Learning rate η (default η_crit(n, T)).
    pub learning_rate: Option<f64>,
    /// Error scale e_ref \[unit of e\].
    pub input_scale: Option<f64>,
    /// Input-weight range w.
    pub weight_range: Option<f64>,
    /// Bias range b_max.
    pub bias_range: Option<f64>,
    /// Initial output weights.
    pub beta0: Option<f64>,
    /// σ-modification leakage \[s\].
    pub leakage: Option<f64>,
    /// Projection radius of ‖β̂‖.
    pub beta_bound: Option<f64>,
    /// Explicit input weights ω_i \[1/unit of e\], one per hidden node, instead of the seed's draw
    /// (with `biases`; `hidden` defaults to their length).
    pub input_weights: Option<Vec<f64>>,
    /// Explicit biases b_i \[-\], one per hidden node (with `input-weights`).
    pub biases: Option<Vec<f64>>,
}

/// The validated ELM: its parameters and, when given, its explicit network (input weights ω_i
/// \[1/unit of e\], biases b_i \[-\]).
#[derive(Debug, Clone, PartialEq)]
pub struct ElmSpec {
    /// The parameters.
    pub params: ElmParams,
    /// The explicit (ω, b), `None`: drawn from the scenario's generator.
    pub network: Option<(Vec<f64>, Vec<f64>)>,
}

/// The ELM observer kind.
#[derive(Debug, Clone, Copy)]
pub struct ElmKind;

impl ObserverKind for ElmKind {
    type File = ElmFile;
    type Params = ElmSpec;
    fn validate(o: ElmFile, ctx: &ObserverContext, c: &mut Checks) -> Option<ElmSpec> {
        let mut p = ElmParams::for_channel(ctx.channel, ctx.horizon);
        let network = match (o.input_weights, o.biases) {
            (None, None) => None,
            (Some(w), Some(b)) => Some((w, b)),
            (Some(_), None) => {
                c.push(
                    "biases",
                    "input-weights needs biases (one per hidden node)".into(),
                );
                None
            }
            (None, Some(_)) => {
                c.push(
                    "input-weights",
                    "biases needs input-weights (one per hidden node)".into(),
                );
                None
            }
        };
        p.hidden = o
            .hidden
            .or(network.as_ref().map(|(w, _)| w.len()))
            .unwrap_or(p.hidden);
        if let Some((w, b)) = &network {
            for (key, v) in [("input-weights", w), ("biases", b)] {
                if v.len() != p.hidden {
                    c.push(
                        key,
                        format!(
                            "expected {} values (hidden = {}), found {}",
                            p.hidden,
                            p.hidden,
                            v.len()
                        ),
                    );
                } else if let Some(i) = v.iter().position(|x| !x.is_finite()) {
                    c.push(
                        key,
                        format!("expected finite values, found {} at index {i}", v[i]),
                    );
                }
            }
            // the ranges and the error scale only shape a draw
            c.unused(
                "",
                &["weight-range", "bias-range", "input-scale"],
                "with an explicit network (input-weights, biases)",
            );
        }
        // the documented default η = η_crit(n, T) follows an overridden n
        let a = &mut p.adaptation;
        a.learning_rate = o
            .learning_rate
            .unwrap_or_else(|| hsv_elm::critical_learning_rate(p.hidden, ctx.horizon));
        a.initial_weight = o.beta0.unwrap_or(a.initial_weight);
        a.leakage = o.leakage.unwrap_or(a.leakage);
        a.bound = o.beta_bound.or(a.bound);
        p.input_scale = o.input_scale.unwrap_or(p.input_scale);
        p.weight_range = o.weight_range.unwrap_or(p.weight_range);
        p.bias_range = o.bias_range.unwrap_or(p.bias_range);
        if let Err(e) = p.check() {
            c.push("", hsv_observers::ObserverError::from(e).to_string());
        }
        Some(ElmSpec { params: p, network })
    }
    /// An explicit network still takes its 2n draws from the generator (and discards them), so
    /// that giving one channel's network leaves the other channels' draws unchanged.
    fn build(
        spec: &ElmSpec,
        _ctx: &ObserverContext,
        rng: &mut ChaCha8Rng,
    ) -> Result<BoxedChannelObserver, BuildError> {
        let err = hsv_observers::ObserverError::from;
        let checked = spec.params.check().map_err(err)?;
        let drawn = ElmObserver::new(&checked, rng);
        let Some((w, b)) = &spec.network else {
            return Ok(Box::new(drawn));
        };
        let features = SigmoidFeatures::explicit(w.clone(), b.clone()).map_err(err)?;
        Ok(Box::new(
            ElmObserver::with_features(&checked, features).map_err(err)?,
        ))
    }
}

/// `kind = "rbf"`: the RBF network's parameters (every key optional).
#[derive(Debug, Clone, Default, Deserialize)]
#[serde(deny_unknown_fields, rename_all = "kebab-case")]
pub struct RbfFile {
    /// Learning rate η (default η_crit(centres, T)).
    pub learning_rate: Option<f64>,
    /// σ-modification leakage \[s\].
    pub leakage: Option<f64>,
    /// Number of centres.
    pub centres: Option<usize>,
    /// Centres span \[−e_range, e_range\] \[unit of e\].
    pub e_range: Option<f64>,
    /// Gaussian width \[unit of e\].
    pub width: Option<f64>,
    /// Explicit centres c_i \[unit of e\] in place of the evenly spaced ones (`centres` defaults
    /// to their number; `e-range` is then unused).
    pub centre_positions: Option<Vec<f64>>,
}

/// The validated RBF network: its parameters and, when given, its explicit centres c_i
/// \[unit of e\].
#[derive(Debug, Clone, PartialEq)]
pub struct RbfSpec {
    /// The parameters.
    pub params: RbfParams,
    /// The explicit centres, `None`: evenly spaced over ±e_range.
    pub centres: Option<Vec<f64>>,
}

/// The RBF observer kind.
#[derive(Debug, Clone, Copy)]
pub struct RbfKind;

impl ObserverKind for RbfKind {
    type File = RbfFile;
    type Params = RbfSpec;
    fn validate(o: RbfFile, ctx: &ObserverContext, c: &mut Checks) -> Option<RbfSpec> {
        let mut p = RbfParams::for_channel(ctx.channel, ctx.horizon);
        let explicit = o.centre_positions;
        p.centres = o
            .centres
            .or(explicit.as_ref().map(Vec::len))
            .unwrap_or(p.centres);
        p.e_range = o.e_range.unwrap_or(p.e_range);
        p.width = o.width.unwrap_or(p.width);
        if let Some(cs) = &explicit {
            if cs.len() != p.centres {
                c.push(
                    "centre-positions",
                    format!(
                        "expected {} values (centres = {}), found {}",
                        p.centres,
                        p.centres,
                        cs.len()
                    ),
                );
            }
            if let Some(x) = cs.iter().find(|x| !x.is_finite()) {
                c.push(
                    "centre-positions",
                    format!("expected finite centres [unit of e], found {x}"),
                );
            }
            if o.e_range.is_some() {
                c.push(
                    "e-range",
                    "unused with explicit centre-positions: remove one of them".into(),
                );
            }
        }
        // the documented default η = η_crit(centres, T) follows the centres and widths in use
        let h2 = match &explicit {
            Some(cs) => hsv_observers::feature_norm_sq_at_zero(cs, p.width),
            None => p.feature_norm_sq_at_zero(),
        };
        p.adaptation.learning_rate = o
            .learning_rate
            .unwrap_or_else(|| hsv_observers::critical_learning_rate_of(h2, ctx.horizon));
        p.adaptation.leakage = o.leakage.unwrap_or(p.adaptation.leakage);
        if let Err(e) = p.check() {
            c.push("", e.to_string());
        }
        Some(RbfSpec {
            params: p,
            centres: explicit,
        })
    }
    fn build(
        spec: &RbfSpec,
        _ctx: &ObserverContext,
        _rng: &mut ChaCha8Rng,
    ) -> Result<BoxedChannelObserver, BuildError> {
        let checked = spec.params.check()?;
        Ok(match &spec.centres {
            None => Box::new(RbfObserver::new(&checked)),
            Some(cs) => Box::new(RbfObserver::with_centres(&checked, cs)?),
        })
    }
}

/// `kind = "eso"`: the bandwidth.
#[derive(Debug, Clone, Default, Deserialize)]
#[serde(deny_unknown_fields, rename_all = "kebab-case")]
pub struct EsoFile {
    /// Bandwidth ω_o \[rad/s\] (default 5/T).
    pub bandwidth_rad_s: Option<f64>,
}

/// The ESO kind.
#[derive(Debug, Clone, Copy)]
pub struct EsoKind;

impl ObserverKind for EsoKind {
    type File = EsoFile;
    type Params = EsoParams;
    fn validate(o: EsoFile, ctx: &ObserverContext, c: &mut Checks) -> Option<EsoParams> {
        let mut p = EsoParams::for_channel(ctx.channel, ctx.horizon);
        p.bandwidth = o.bandwidth_rad_s.unwrap_or(p.bandwidth);
        if let Err(e) = p.check() {
            c.push("", e.to_string());
        }
        Some(p)
    }
    fn build(
        p: &EsoParams,
        _ctx: &ObserverContext,
        _rng: &mut ChaCha8Rng,
    ) -> Result<BoxedChannelObserver, BuildError> {
        Ok(Box::new(Eso::new(p)?))
    }
}
