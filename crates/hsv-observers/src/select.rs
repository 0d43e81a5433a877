//! Per-loop observer selection: `none | elm | rbf | eso` as data (design.md: "SMPC without
//! observer" is a configuration, not a code path). Serde-free; the scenario crate maps its TOML keys
//! to these values.

use crate::{Eso, EsoParams, ObserverError, RbfObserver, RbfParams};
use hsv_core::{BoxedChannelObserver, Channel, NoObserver};
use hsv_elm::{ElmObserver, ElmParams};
use rand::Rng;

/// The kinds of channel observer.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum ObserverKind {
    /// No observer: D̂ = 0.
    None,
    /// The ELM observer (paper Eq. 9, 13).
    Elm,
    /// The RBF-NN adaptive observer.
    Rbf,
    /// The linear extended state observer.
    Eso,
}

impl ObserverKind {
    /// All kinds.
    pub const ALL: [ObserverKind; 4] = [
        ObserverKind::None,
        ObserverKind::Elm,
        ObserverKind::Rbf,
        ObserverKind::Eso,
    ];

    /// The configuration name: `none`, `elm`, `rbf`, `eso`.
    pub fn name(self) -> &'static str {
        match self {
            ObserverKind::None => "none",
            ObserverKind::Elm => "elm",
            ObserverKind::Rbf => "rbf",
            ObserverKind::Eso => "eso",
        }
    }

    /// The kind with this configuration name, if any.
    pub fn from_name(name: &str) -> Option<ObserverKind> {
        ObserverKind::ALL.into_iter().find(|k| k.name() == name)
    }
}

/// One loop's observer and its parameters.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub enum ObserverParams {
    /// [`NoObserver`] (the default).
    #[default]
    None,
    /// [`ElmObserver`].
    Elm(ElmParams),
    /// [`RbfObserver`].
    Rbf(RbfParams),
    /// [`Eso`].
    Eso(EsoParams),
}

impl ObserverParams {
    /// The documented per-channel defaults of the chosen kind.
    pub fn per_channel_defaults(kind: ObserverKind, channel: Channel) -> ObserverParams {
        match kind {
            ObserverKind::None => ObserverParams::None,
            ObserverKind::Elm => ObserverParams::Elm(ElmParams::per_channel_defaults(channel)),
            ObserverKind::Rbf => ObserverParams::Rbf(RbfParams::per_channel_defaults(channel)),
            ObserverKind::Eso => ObserverParams::Eso(EsoParams::per_channel_defaults(channel)),
        }
    }

    /// Which kind this is.
    pub fn kind(&self) -> ObserverKind {
        match self {
            ObserverParams::None => ObserverKind::None,
            ObserverParams::Elm(_) => ObserverKind::Elm,
            ObserverParams::Rbf(_) => ObserverKind::Rbf,
            ObserverParams::Eso(_) => ObserverKind::Eso,
        }
    }

    /// Validates the parameters without building.
    pub fn check(&self) -> Result<(), ObserverError> {
        match self {
            ObserverParams::None => Ok(()),
            ObserverParams::Elm(p) => p.check().map(|_| ()).map_err(Into::into),
            ObserverParams::Rbf(p) => p.check().map(|_| ()),
            ObserverParams::Eso(p) => p.check().map(|_| ()),
        }
    }

    /// Validates and builds the observer. Only the ELM draws from `rng` (2·hidden `next_u64()`
    /// calls); the others leave it untouched, so the caller's one seeded source stays reproducible.
    pub fn build<R: Rng + ?Sized>(
        &self,
        rng: &mut R,
    ) -> Result<BoxedChannelObserver, ObserverError> {
        Ok(match self {
            ObserverParams::None => Box::new(NoObserver),
            ObserverParams::Elm(p) => Box::new(ElmObserver::new(&p.check()?, rng)),
            ObserverParams::Rbf(p) => Box::new(RbfObserver::try_new(p)?),
            ObserverParams::Eso(p) => Box::new(Eso::new(p)?),
        })
    }
}
