//! The registry of component kinds: how a scenario's `kind = "…"` becomes a controller, an observer
//! or a plant. The kinds hsv ships (`hsv_scenario::builtin`) and a user's enter the same way: a
//! type implementing [`ControllerKind`], [`ObserverKind`] or [`PlantKind`], registered under its
//! name ([`Registry::controller`], [`Registry::observer`], [`Registry::plant`]).
//!
//! A kind declares
//! - `File`: its parameter table as serde reads it (`#[serde(deny_unknown_fields,
//!   rename_all = "kebab-case")]`: unknown keys are rejected with the closest valid key suggested,
//!   every structural problem located at its line and column, as for the rest of the file);
//! - `Params`: the validated parameters, made from the `File` by `validate`, which reports range
//!   and consistency problems through [`Checks`] with keys relative to the kind's table;
//! - `build`: the component, from the parameters and the scenario's context.
//!
//! Where the tables are: a controller's `[controller.<kind>]` (`controller.kind` names it), an
//! observer's `[observer.<channel>]` beside its `kind`, a plant's `[plant]` beside its `kind`
//! (default `"fahv"`). Tools that load scenarios (`sim`, `tune`, `sweep`, `campaign`, `report`,
//! `closed-loop`) read them through the installed registry ([`Registry::install`], what
//! `hsv_cli::App` does), so a user's kind works in every tool.

use std::any::Any;
use std::fmt;
use std::sync::Arc;

use hsv_aero::Vehicle;
use hsv_core::{
    BoxedChannelObserver, BoxedFahvController, Channel, Command, ElevatorReference, FlightPlant,
    InputLimits,
};
use hsv_dynamics::{FahvPlant, FahvState, NominalModel, Trim};
use rand_chacha::ChaCha8Rng;
use serde::de::DeserializeOwned;

use crate::checks::Checks;
use crate::error::{BuildError, Problem};
use crate::parse::{Source, deserialize_table};

/// What a component's `validate` sees of the scenario besides its own table.
#[derive(Debug, Clone, Copy)]
pub struct ScenarioContext<'a> {
    /// The nominal vehicle data.
    pub vehicle: &'a Vehicle,
    /// The trim at the initial condition (`None` when the initial condition itself is invalid).
    pub trim: Option<&'a Trim>,
    /// Plant step \[s\].
    pub dt: f64,
    /// Duration \[s\].
    pub t_final: f64,
    /// Input limits (radians inside).
    pub limits: InputLimits,
}

/// What a controller's `build` gets.
pub struct BuildContext<'a> {
    /// Nominal vehicle data (the controller's model: [`BuildContext::nominal_model`]).
    pub vehicle: &'a Vehicle,
    /// The trim at the initial condition.
    pub trim: &'a Trim,
    /// Input limits (the engine saturates; a law may also use them for anti-windup).
    pub limits: InputLimits,
    /// δe⁻ of f_γ (`controller.elevator-reference`).
    pub elevator_reference: ElevatorReference,
    /// The scenario seed.
    pub seed: u64,
    observers: Option<[BoxedChannelObserver; 4]>,
}

impl<'a> BuildContext<'a> {
    /// A context; `observers` are the observers of V, γ, α, q (for a controller that uses them).
    pub fn new(
        vehicle: &'a Vehicle,
        trim: &'a Trim,
        limits: InputLimits,
        elevator_reference: ElevatorReference,
        seed: u64,
        observers: Option<[BoxedChannelObserver; 4]>,
    ) -> Self {
        BuildContext {
            vehicle,
            trim,
            limits,
            elevator_reference,
            seed,
            observers,
        }
    }
    /// The nominal control-oriented model of spec §4 (what a controller may know of the vehicle).
    pub fn nominal_model(&self) -> NominalModel {
        NominalModel::new(self.vehicle.clone())
    }
    /// The scenario's observers of V, γ, α, q (built from `[observer.*]`, weights drawn in that
    /// order from the generator of the seed); only for a kind whose `uses_observers` is true.
    pub fn take_observers(&mut self) -> Result<[BoxedChannelObserver; 4], BuildError> {
        self.observers
            .take()
            .ok_or_else(|| BuildError::Other("the observers were taken already".into()))
    }
}

/// A controller kind (module docs).
pub trait ControllerKind: Send + Sync + 'static {
    /// The `[controller.<kind>]` table as read from the file.
    type File: DeserializeOwned;
    /// The validated parameters.
    type Params: Clone + fmt::Debug + Send + Sync + 'static;
    /// Whether the table must be given (otherwise an absent table reads as an empty one).
    const TABLE_REQUIRED: bool = false;
    /// Whether the law uses the `[observer.*]` disturbance observers (otherwise an observer other
    /// than `none` is an error).
    const USES_OBSERVERS: bool = false;
    /// Checks the values (keys relative to the table) and returns the parameters, or `None` when a
    /// problem was pushed that leaves no usable parameters.
    fn validate(
        file: Self::File,
        ctx: &ScenarioContext<'_>,
        checks: &mut Checks,
    ) -> Option<Self::Params>;
    /// The controller.
    fn build(
        params: &Self::Params,
        ctx: &mut BuildContext<'_>,
    ) -> Result<BoxedFahvController, BuildError>;
    /// The prediction horizon T \[s\] of the law in an observed channel (V, γ, α, q), from which
    /// observers take their default rates; `None`: the nominal horizons of `hsv-elm`.
    fn horizon(_params: &Self::Params, _channel: Channel) -> Option<f64> {
        None
    }
    /// The parameters to linearise the closed loop with (`hsv closed-loop`): a law that can start
    /// on the equilibrium (bumpless) does so here.
    fn at_equilibrium(params: &Self::Params) -> Self::Params {
        params.clone()
    }
}

/// What an observer kind sees of its channel.
#[derive(Debug, Clone, Copy)]
pub struct ObserverContext {
    /// The channel (V, γ, α or q).
    pub channel: Channel,
    /// The controller's prediction horizon T_z in this channel \[s\].
    pub horizon: f64,
}

/// An observer kind (module docs).
pub trait ObserverKind: Send + Sync + 'static {
    /// The `[observer.<channel>]` table (without `kind`) as read from the file.
    type File: DeserializeOwned;
    /// The validated parameters.
    type Params: Clone + fmt::Debug + Send + Sync + 'static;
    /// Checks the values (keys relative to the table) and returns the parameters.
    fn validate(
        file: Self::File,
        ctx: &ObserverContext,
        checks: &mut Checks,
    ) -> Option<Self::Params>;
    /// The observer; random draws (weights, say) come from `rng`, the scenario's one generator.
    fn build(
        params: &Self::Params,
        ctx: &ObserverContext,
        rng: &mut ChaCha8Rng,
    ) -> Result<BoxedChannelObserver, BuildError>;
}

/// What a plant kind gets to build from.
#[derive(Debug, Clone)]
pub struct PlantContext {
    /// The scenario's FAHV truth plant (vehicle and scheduled perturbations), to wrap or ignore.
    pub fahv: FahvPlant,
    /// The FAHV trim state at the point flown from (with the initial offsets added).
    pub trim_state: FahvState,
    /// The trim input there.
    pub trim_input: Command,
}

/// A plant kind (module docs).
pub trait PlantKind: Send + Sync + 'static {
    /// The `[plant]` table (without `kind`) as read from the file.
    type File: DeserializeOwned;
    /// The validated parameters.
    type Params: Clone + fmt::Debug + Send + Sync + 'static;
    /// The plant type (static dispatch in the engine).
    type Plant: FlightPlant + Send + 'static;
    /// Checks the values (keys relative to `[plant]`) and returns the parameters.
    fn validate(
        file: Self::File,
        ctx: &ScenarioContext<'_>,
        checks: &mut Checks,
    ) -> Option<Self::Params>;
    /// The plant and its initial state at the trim of `ctx`.
    fn build(
        params: &Self::Params,
        ctx: &PlantContext,
    ) -> Result<(Self::Plant, <Self::Plant as hsv_core::Plant>::State), BuildError>;
}

/// A validated component: its kind name and its parameters (type-erased; [`Spec::params`] gives
/// them back by kind type).
pub struct Spec<V: ?Sized> {
    kind: String,
    inner: Arc<V>,
}

impl<V: ?Sized> Clone for Spec<V> {
    fn clone(&self) -> Self {
        Spec {
            kind: self.kind.clone(),
            inner: self.inner.clone(),
        }
    }
}

impl<V: ?Sized + Erased> fmt::Debug for Spec<V> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{} ", self.kind)?;
        self.inner.debug(f)
    }
}

/// Two components are equal when they are of the same kind with the same parameters (compared by
/// their `Debug` output, which prints every `f64` exactly).
impl<V: ?Sized + Erased> PartialEq for Spec<V> {
    fn eq(&self, other: &Self) -> bool {
        self.kind == other.kind && format!("{self:?}") == format!("{other:?}")
    }
}

impl<V: ?Sized + Erased> Spec<V> {
    /// The `kind` name.
    pub fn kind(&self) -> &str {
        &self.kind
    }
    /// The parameters, when the component is of kind type `K` (`K::Params`).
    pub fn params<P: 'static>(&self) -> Option<&P> {
        self.inner.any().downcast_ref::<P>()
    }
}

/// What every type-erased validated component offers.
pub trait Erased: Send + Sync {
    /// The parameters as `Any`.
    fn any(&self) -> &dyn Any;
    /// Debug output of the parameters.
    fn debug(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result;
}

/// A validated controller.
pub trait ValidController: Erased {
    /// Builds it.
    fn build(&self, ctx: &mut BuildContext<'_>) -> Result<BoxedFahvController, BuildError>;
    /// Whether it uses the observers.
    fn uses_observers(&self) -> bool;
    /// Its horizon in an observed channel.
    fn horizon(&self, channel: Channel) -> Option<f64>;
    /// The parameters to linearise with.
    fn at_equilibrium(&self) -> Arc<dyn ValidController>;
}

/// A validated observer.
pub trait ValidObserver: Erased {
    /// Builds it.
    fn build(&self, rng: &mut ChaCha8Rng) -> Result<BoxedChannelObserver, BuildError>;
}

/// A validated plant: flies a loop with its own plant type (static dispatch inside).
pub trait ValidPlant: Erased {
    /// Flies `parts` with the plant built at `ctx`.
    fn fly(
        &self,
        ctx: &PlantContext,
        parts: crate::fly::LoopParts,
        sink: crate::fly::Sink<'_>,
    ) -> Result<crate::record::RunOutput, crate::error::RunError>;
    /// Linearises the closed loop at an operating point (the plant built at `ctx`).
    fn linearize(
        &self,
        ctx: &PlantContext,
        controller: BoxedFahvController,
        point: crate::fly::PointAt,
        config: hsv_sim::SimConfig,
    ) -> Result<hsv_sim::ClosedLoopLinearization, crate::error::RunError>;
}

/// A validated controller of some kind.
pub type ControllerSpec = Spec<dyn ValidController>;
/// A validated observer of some kind.
pub type ObserverSpec = Spec<dyn ValidObserver>;
/// A validated plant of some kind.
pub type PlantSpec = Spec<dyn ValidPlant>;

struct Valid<K, P> {
    params: P,
    ctx: Option<ObserverContext>,
    kind: std::marker::PhantomData<fn() -> K>,
}

impl<K: 'static, P: fmt::Debug + Send + Sync + 'static> Erased for Valid<K, P> {
    fn any(&self) -> &dyn Any {
        &self.params
    }
    fn debug(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        self.params.fmt(f)
    }
}

impl<K: ControllerKind> ValidController for Valid<K, K::Params> {
    fn build(&self, ctx: &mut BuildContext<'_>) -> Result<BoxedFahvController, BuildError> {
        K::build(&self.params, ctx)
    }
    fn uses_observers(&self) -> bool {
        K::USES_OBSERVERS
    }
    fn horizon(&self, channel: Channel) -> Option<f64> {
        K::horizon(&self.params, channel)
    }
    fn at_equilibrium(&self) -> Arc<dyn ValidController> {
        Arc::new(Valid::<K, K::Params> {
            params: K::at_equilibrium(&self.params),
            ctx: None,
            kind: std::marker::PhantomData,
        })
    }
}

impl ControllerSpec {
    /// The same controller, to linearise with ([`ControllerKind::at_equilibrium`]).
    pub fn at_equilibrium(&self) -> ControllerSpec {
        Spec {
            kind: self.kind.clone(),
            inner: self.inner.at_equilibrium(),
        }
    }
    /// Builds the controller.
    pub fn build(&self, ctx: &mut BuildContext<'_>) -> Result<BoxedFahvController, BuildError> {
        self.inner.build(ctx)
    }
    /// Whether the law uses the observers.
    pub fn uses_observers(&self) -> bool {
        self.inner.uses_observers()
    }
    /// The law's horizon in an observed channel.
    pub fn horizon(&self, channel: Channel) -> Option<f64> {
        self.inner.horizon(channel)
    }
}

impl<K: ObserverKind> ValidObserver for Valid<K, K::Params> {
    fn build(&self, rng: &mut ChaCha8Rng) -> Result<BoxedChannelObserver, BuildError> {
        let ctx = self
            .ctx
            .ok_or_else(|| BuildError::Other("no channel".into()))?;
        K::build(&self.params, &ctx, rng)
    }
}

impl ObserverSpec {
    /// Builds the observer, drawing from `rng`.
    pub fn build(&self, rng: &mut ChaCha8Rng) -> Result<BoxedChannelObserver, BuildError> {
        self.inner.build(rng)
    }
}

impl<K: PlantKind> ValidPlant for Valid<K, K::Params>
where
    <K::Plant as hsv_core::Plant>::State: Send,
{
    fn fly(
        &self,
        ctx: &PlantContext,
        parts: crate::fly::LoopParts,
        sink: crate::fly::Sink<'_>,
    ) -> Result<crate::record::RunOutput, crate::error::RunError> {
        let (plant, x0) = K::build(&self.params, ctx)?;
        crate::fly::fly_plant(plant, x0, parts, sink)
    }
    fn linearize(
        &self,
        ctx: &PlantContext,
        controller: BoxedFahvController,
        point: crate::fly::PointAt,
        config: hsv_sim::SimConfig,
    ) -> Result<hsv_sim::ClosedLoopLinearization, crate::error::RunError> {
        let (plant, x) = K::build(&self.params, ctx)?;
        let point = hsv_sim::OperatingPoint {
            x,
            u: ctx.trim_input,
            reference: point.reference,
            t: point.t,
            settle_s: point.settle_s,
        };
        Ok(hsv_sim::linearize_closed_loop(
            plant,
            controller,
            hsv_core::Rk4,
            point,
            config,
        )?)
    }
}

impl PlantSpec {
    /// Flies a loop with this plant (see [`crate::runner::run`]).
    pub fn fly(
        &self,
        ctx: &PlantContext,
        parts: crate::fly::LoopParts,
        sink: crate::fly::Sink<'_>,
    ) -> Result<crate::record::RunOutput, crate::error::RunError> {
        self.inner.fly(ctx, parts, sink)
    }
    /// Linearises a closed loop with this plant.
    pub fn linearize(
        &self,
        ctx: &PlantContext,
        controller: BoxedFahvController,
        point: crate::fly::PointAt,
        config: hsv_sim::SimConfig,
    ) -> Result<hsv_sim::ClosedLoopLinearization, crate::error::RunError> {
        self.inner.linearize(ctx, controller, point, config)
    }
}

/// A validated component of kind `K` named `kind`, erased to `V` by `erase`.
fn valid<K, P, V: ?Sized>(
    kind: &str,
    params: P,
    ctx: Option<ObserverContext>,
    erase: impl FnOnce(Valid<K, P>) -> Arc<V>,
) -> Spec<V> {
    Spec {
        kind: kind.to_string(),
        inner: erase(Valid {
            params,
            ctx,
            kind: std::marker::PhantomData,
        }),
    }
}

/// Reads a component table: serde for its shape (structural problems), then `validate`.
fn read<F: DeserializeOwned, P>(
    table: toml::Table,
    prefix: &str,
    source: &Source<'_>,
    checks: &mut Checks,
    validate: impl FnOnce(F, &mut Checks) -> Option<P>,
) -> Option<P> {
    match deserialize_table::<F>(table, prefix, source) {
        Ok(file) => checks.within(prefix, |c| validate(file, c)),
        Err(problems) => {
            checks.extend(problems);
            None
        }
    }
}

pub(crate) type ControllerReader = Box<
    dyn Fn(
            toml::Table,
            &str,
            &Source<'_>,
            &ScenarioContext<'_>,
            &mut Checks,
        ) -> Option<ControllerSpec>
        + Send
        + Sync,
>;
pub(crate) type ObserverReader = Box<
    dyn Fn(toml::Table, &str, &Source<'_>, &ObserverContext, &mut Checks) -> Option<ObserverSpec>
        + Send
        + Sync,
>;
pub(crate) type PlantReader = Box<
    dyn Fn(toml::Table, &str, &Source<'_>, &ScenarioContext<'_>, &mut Checks) -> Option<PlantSpec>
        + Send
        + Sync,
>;

pub(crate) type ShapeReader =
    Box<dyn Fn(toml::Table, &str, &Source<'_>) -> Vec<Problem> + Send + Sync>;

/// The structural problems of a table read as `F`.
fn shape<F: DeserializeOwned>() -> ShapeReader {
    Box::new(|table, prefix, source| {
        deserialize_table::<F>(table, prefix, source)
            .err()
            .unwrap_or_default()
    })
}

/// A registered kind: how to read its table, how to check only its shape, whether it is required.
pub(crate) struct Entry<R> {
    read: R,
    shape: ShapeReader,
    /// Whether the kind's table must be given.
    pub(crate) table_required: bool,
}

/// Named entries in registration order (messages list the kinds in that order).
pub(crate) struct Kinds<E>(Vec<(String, E)>);

impl<E> Default for Kinds<E> {
    fn default() -> Self {
        Kinds(Vec::new())
    }
}

impl<E> Kinds<E> {
    fn insert(&mut self, name: String, e: E) {
        match self.0.iter_mut().find(|(n, _)| *n == name) {
            Some(slot) => slot.1 = e,
            None => self.0.push((name, e)),
        }
    }
    pub(crate) fn get(&self, name: &str) -> Option<&E> {
        self.0.iter().find(|(n, _)| n == name).map(|(_, e)| e)
    }
    fn keys(&self) -> impl Iterator<Item = &String> {
        self.0.iter().map(|(n, _)| n)
    }
    fn names(&self) -> Vec<&str> {
        self.keys().map(String::as_str).collect()
    }
}

impl<R> Kinds<Entry<R>> {
    /// The structural problems of kind `kind`'s table (none for an unknown kind).
    pub(crate) fn shape(
        &self,
        kind: &str,
        table: toml::Table,
        prefix: &str,
        source: &Source<'_>,
    ) -> Vec<Problem> {
        self.get(kind)
            .map(|e| (e.shape)(table, prefix, source))
            .unwrap_or_default()
    }
    /// `read` with kind `kind`'s reader; an unknown kind is a problem at `kind_key` listing the
    /// kinds, and an unknown key of the kind's table says whose table it is (`what` kind `kind`).
    pub(crate) fn read<S>(
        &self,
        kind: &str,
        kind_key: &str,
        what: &str,
        checks: &mut Checks,
        read: impl FnOnce(&R, &mut Checks) -> Option<S>,
    ) -> Option<S> {
        let Some(e) = self.get(kind) else {
            checks.one_of(kind_key, kind, &self.names());
            return None;
        };
        let n = checks.problems().len();
        let spec = read(&e.read, checks);
        checks.name_unknown_keys(n, &format!("{what} kind `{kind}`"));
        spec
    }
}

/// The component kinds a scenario may name.
#[derive(Default)]
pub struct Registry {
    pub(crate) controllers: Kinds<Entry<ControllerReader>>,
    pub(crate) observers: Kinds<Entry<ObserverReader>>,
    pub(crate) plants: Kinds<Entry<PlantReader>>,
}

impl fmt::Debug for Registry {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("Registry")
            .field("controllers", &self.controller_kinds())
            .field("observers", &self.observer_kinds())
            .field("plants", &self.plant_kinds())
            .finish()
    }
}

impl Registry {
    /// A registry without any kind (see `hsv_scenario::builtin::registry` for hsv's own).
    pub fn empty() -> Self {
        Registry::default()
    }

    /// Registers controller kind `K` under `name` (replacing a kind of that name).
    pub fn controller<K: ControllerKind>(mut self, name: &str) -> Self {
        let kind = name.to_string();
        let read: ControllerReader = Box::new(move |table, prefix, source, ctx, checks| {
            read::<K::File, K::Params>(table, prefix, source, checks, |f, c| K::validate(f, ctx, c))
                .map(|params| {
                    valid::<K, _, dyn ValidController>(&kind, params, None, |v| Arc::new(v))
                })
        });
        let entry = Entry {
            read,
            shape: shape::<K::File>(),
            table_required: K::TABLE_REQUIRED,
        };
        self.controllers.insert(name.to_string(), entry);
        self
    }

    /// Registers observer kind `K` under `name`.
    pub fn observer<K: ObserverKind>(mut self, name: &str) -> Self {
        let kind = name.to_string();
        let read: ObserverReader = Box::new(move |table, prefix, source, ctx, checks| {
            read::<K::File, K::Params>(table, prefix, source, checks, |f, c| K::validate(f, ctx, c))
                .map(|params| {
                    valid::<K, _, dyn ValidObserver>(&kind, params, Some(*ctx), |v| Arc::new(v))
                })
        });
        let entry = Entry {
            read,
            shape: shape::<K::File>(),
            table_required: false,
        };
        self.observers.insert(name.to_string(), entry);
        self
    }

    /// Registers plant kind `K` under `name`.
    pub fn plant<K: PlantKind>(mut self, name: &str) -> Self
    where
        <K::Plant as hsv_core::Plant>::State: Send,
    {
        let kind = name.to_string();
        let read: PlantReader = Box::new(move |table, prefix, source, ctx, checks| {
            read::<K::File, K::Params>(table, prefix, source, checks, |f, c| K::validate(f, ctx, c))
                .map(|params| valid::<K, _, dyn ValidPlant>(&kind, params, None, |v| Arc::new(v)))
        });
        let entry = Entry {
            read,
            shape: shape::<K::File>(),
            table_required: false,
        };
        self.plants.insert(name.to_string(), entry);
        self
    }

    /// The registered controller kinds.
    pub fn controller_kinds(&self) -> Vec<&str> {
        self.controllers.names()
    }
    /// The registered observer kinds.
    pub fn observer_kinds(&self) -> Vec<&str> {
        self.observers.names()
    }
    /// The registered plant kinds.
    pub fn plant_kinds(&self) -> Vec<&str> {
        self.plants.names()
    }
}
