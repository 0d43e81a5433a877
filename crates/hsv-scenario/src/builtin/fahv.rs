//! `[plant] kind = "fahv"` (the default): the 11-state flexible air-breathing hypersonic vehicle
//! of `hsv-dynamics` (spec §3; paper Eq. 1) with the scenario's vehicle file and its scheduled
//! perturbations (Cases 2 and 3). It takes no parameters of its own.

use hsv_dynamics::FahvPlant;
use serde::Deserialize;

use crate::BuildError;
use crate::checks::Checks;
use crate::registry::{PlantContext, PlantKind, ScenarioContext};

/// `[plant]` of `kind = "fahv"`: nothing besides the kind.
#[derive(Debug, Clone, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FahvFile {}

/// The FAHV plant kind.
#[derive(Debug, Clone, Copy)]
pub struct FahvKind;

impl PlantKind for FahvKind {
    type File = FahvFile;
    type Params = ();
    type Plant = FahvPlant;
    fn validate(_f: FahvFile, _ctx: &ScenarioContext<'_>, _c: &mut Checks) -> Option<()> {
        Some(())
    }
    fn build(
        _p: &(),
        ctx: &PlantContext,
    ) -> Result<(FahvPlant, hsv_dynamics::FahvState), BuildError> {
        Ok((ctx.fahv.clone(), ctx.trim_state))
    }
}
