//! The sampled closed loop linearised about an equilibrium (spec `fahv-model.md` §7: "map the
//! stable region — eigenvalues of the linearised one-step closed-loop map at the start and end
//! trims — before optimising").
//!
//! The closed loop sampled at the control period Δ is a map z_{k+1} = F(z_k) of the stacked state
//! z = \[x (the plant's states), u (φ, δe held by the zero-order hold), c (the controller's
//! continuous internal state: integrals of the PI surfaces (paper Eq. 16, 28, 40, 46, 52), the TD
//! states (Eq. 56), δe⁻, observer states), d (the engine's delay lines, when the loop has an input or sensor delay:
//! [`crate::InputPath`], [`crate::SensorPath`])\]. One application of F is `control_every` calls of
//! the engine's one step ([`Simulation::step`]) from z: the controller sees (x, u), its command is
//! saturated, and the plant is advanced over Δ. The map is linearised by central differences about
//! an equilibrium z* reached by flying the loop for a settling time with a constant reference; the
//! closed loop is locally asymptotically stable iff every eigenvalue μ of ∂F/∂z lies inside the
//! unit circle. Each μ is also given as λ = ln(μ)/Δ \[1/s\]. The residual ‖F(z*) − z*‖∞ is
//! reported so that a false equilibrium is visible. The controller (and its observers) must expose
//! its state ([`hsv_core::Controller::save_state`]).
//!
//! **The loop broken at one input** ([`linearize_broken_loop`], for loop-at-a-time margins,
//! [`crate::loop_margins()`]): the plant's input i (φ or δe) is cut from the controller and driven by
//! an external signal e, held over each control period, while the other input stays closed. The
//! map is then z_{k+1} = F(z_k, e_k) with output y_k, the input i the path (delay, gain) would have
//! delivered to the plant in period k (a function of z_k alone: the controller commands before the
//! plant moves). Its linearisation (A = ∂F/∂z, B = ∂F/∂e, C_raw = ∂y/∂z, D_raw = ∂y/∂e, all by
//! central differences) closes back into the loop above with e = y. It is returned as the return
//! ratio of the usual negative-feedback convention, L(z) = C (zI − A)⁻¹ B + D with C = −C_raw,
//! D = −D_raw, so that the closed loop is e = −y_L and margin tools (MATLAB's `allmargin`,
//! `diskmargin`, python-control's `stability_margins`) read it directly.

use std::cell::Cell;

use hsv_core::{
    Command, FlightController, FlightPlant, Integrator, Plant, Reference, RigidState,
    StateNotExposed, StateVector,
};
use nalgebra::{Complex, DMatrix};

use crate::loop_margins::DiscreteSiso;

use crate::record::NoRecorder;
use crate::reference::{ConstantReference, ReferenceGenerator};
use crate::simulation::{SimConfig, Simulation};
use crate::termination::Envelope;

/// Why the closed loop could not be linearised.
#[derive(Debug, thiserror::Error)]
pub enum ClosedLoopError {
    /// The controller or an observer does not expose its state.
    #[error(transparent)]
    State(#[from] StateNotExposed),
    /// The eigenvalue iteration of the one-step map did not converge.
    #[error(
        "the eigenvalues of the {dim}-dimensional one-step map at V = {v} ft/s, h = {h} ft did not converge"
    )]
    Eigenvalues {
        /// Velocity \[ft/s\].
        v: f64,
        /// Altitude \[ft\].
        h: f64,
        /// Dimension of z.
        dim: usize,
    },
    /// The settling run or a perturbed step left finite values.
    #[error("the closed loop did not stay finite while settling at V = {v} ft/s, h = {h} ft")]
    NonFinite {
        /// Velocity \[ft/s\].
        v: f64,
        /// Altitude \[ft\].
        h: f64,
    },
}

/// One eigenvalue of the one-step map.
#[derive(Debug, Clone, Copy)]
pub struct Mode {
    /// Discrete eigenvalue μ of ∂F/∂z.
    pub mu: Complex<f64>,
    /// Continuous-time equivalent λ = ln(μ)/Δ \[1/s\] (`None` for μ = 0: a state the map does not
    /// carry, such as a fixed δe⁻).
    pub lambda: Option<Complex<f64>>,
}

/// The linearised closed loop at one point.
#[derive(Debug, Clone)]
pub struct ClosedLoopLinearization {
    /// Velocity of the point \[ft/s\].
    pub v: f64,
    /// Altitude of the point \[ft\].
    pub h: f64,
    /// Trim input there.
    pub trim_input: Command,
    /// Control period Δ \[s\].
    pub period: f64,
    /// Dimension of z (plant states + 2 held inputs + controller states).
    pub dim: usize,
    /// ‖F(z*) − z*‖∞ at the linearisation point, scaled per component like the perturbations \[-\].
    pub residual: f64,
    /// Modes, sorted by |μ| descending.
    pub modes: Vec<Mode>,
}

impl ClosedLoopLinearization {
    /// max |μ|: < 1 means locally asymptotically stable.
    pub fn spectral_radius(&self) -> f64 {
        self.modes.first().map_or(0.0, |m| m.mu.norm())
    }
    /// Whether every |μ| < 1.
    pub fn is_stable(&self) -> bool {
        self.spectral_radius() < 1.0
    }
}

/// Cap on the Schur (QR) iterations of the eigenvalue computation.
const MAX_SCHUR_ITERATIONS: usize = 20_000;

/// Relative central-difference step.
const REL_STEP: f64 = 1e-6;

/// The point of a linearisation: a trim state and input, the constant reference there, the time
/// (the plant's perturbations in force then) and the settling time.
#[derive(Debug, Clone, Copy)]
pub struct OperatingPoint<S> {
    /// Trim state.
    pub x: S,
    /// Trim input.
    pub u: Command,
    /// Reference held (V, h of the trim; derivatives 0).
    pub reference: Reference,
    /// Time \[s\] at which the plant is taken (its coefficient scaling then).
    pub t: f64,
    /// Settling time with the reference held before linearising \[s\].
    pub settle_s: f64,
}

/// Linearises the closed loop of `plant` and `controller` (dt, control period and limits from
/// `config`; its envelope, steps and t₀ are replaced) about the equilibrium near `point`.
pub fn linearize_closed_loop<P, C, I>(
    plant: P,
    controller: C,
    integrator: I,
    point: OperatingPoint<P::State>,
    config: SimConfig,
) -> Result<ClosedLoopLinearization, ClosedLoopError>
where
    P: FlightPlant,
    C: FlightController,
    I: Integrator,
{
    let config = linearization_config(config, point.t);
    let (v, h) = (point.reference.v, point.reference.h);
    let ce = config.control_every;
    let mut sim = Simulation::new(
        plant,
        controller,
        ConstantReference(point.reference),
        point.x,
        point.u,
        config,
    )
    .with_integrator(integrator);
    // settle on the equilibrium
    let settle = (point.settle_s / config.control_period()).round() as usize;
    fly(&mut sim, settle * ce, v, h)?;
    let nx = sim.state().as_slice().len();
    let (mut z, nc) = stacked(&sim)?;
    if z.iter().any(|v| !v.is_finite()) {
        return Err(ClosedLoopError::NonFinite { v, h });
    }
    let layout = Layout {
        template: *sim.state(),
        nx,
        nc,
    };
    // F(z): one control period of the engine from z
    let mut apply = |z: &[f64]| -> Result<Vec<f64>, ClosedLoopError> {
        load_stacked(&mut sim, &layout, z)?;
        fly(&mut sim, ce, v, h)?;
        let (out, _) = stacked(&sim)?;
        Ok(out)
    };
    let n = z.len();
    let scale: Vec<f64> = z.iter().map(|v| v.abs().max(1.0)).collect();
    let f0 = apply(&z)?;
    let residual = scaled_residual(&f0, &z, &scale);
    let jac = jacobian(&mut z, &scale, n, &mut apply)?;
    let period = config.control_period();
    let modes = sorted_modes(&jac, period, v, h, n)?;
    Ok(ClosedLoopLinearization {
        v,
        h,
        trim_input: point.u,
        period,
        dim: n,
        residual,
        modes,
    })
}

/// `config` for a linearisation about a point at time `t` \[s\]: no step limit, envelope,
/// recording or metrics window; t₀ = `t`.
fn linearization_config(config: SimConfig, t: f64) -> SimConfig {
    SimConfig {
        steps: usize::MAX / 2,
        envelope: Envelope::UNBOUNDED,
        record_every: usize::MAX,
        t0: t,
        metrics_window: None,
        ..config
    }
}

/// Flies `sim` over `steps` plant steps: an error when it leaves finite values (at the point
/// V = `v`, h = `h`).
fn fly<P, C, R, I>(
    sim: &mut Simulation<P, C, R, I>,
    steps: usize,
    v: f64,
    h: f64,
) -> Result<(), ClosedLoopError>
where
    P: FlightPlant,
    C: FlightController,
    R: ReferenceGenerator,
    I: Integrator,
{
    for _ in 0..steps {
        if sim.step(&mut NoRecorder).is_some() {
            return Err(ClosedLoopError::NonFinite { v, h });
        }
    }
    Ok(())
}

/// Where the parts of the stacked state z lie (module docs).
struct Layout<S> {
    /// A plant state, to write z's plant part into.
    template: S,
    /// The end of the plant's states (the held input follows).
    nx: usize,
    /// The end of the controller's states (the delay lines follow).
    nc: usize,
}

/// The stacked state z of `sim` now (module docs: the plant's states, the held input, the
/// controller's states, the delay lines) and the end of its controller's states.
fn stacked<P, C, R, I>(sim: &Simulation<P, C, R, I>) -> Result<(Vec<f64>, usize), ClosedLoopError>
where
    P: FlightPlant,
    C: FlightController,
    R: ReferenceGenerator,
    I: Integrator,
{
    let mut z: Vec<f64> = sim.state().as_slice().to_vec();
    let u = sim.applied();
    z.extend([u.phi, u.delta_e]);
    sim.controller().save_state(&mut z)?;
    let nc = z.len();
    sim.save_delays(&mut z);
    Ok((z, nc))
}

/// Sets `sim` to the stacked state `z` (laid out as `layout`, the delay lines to its end) at step 0.
fn load_stacked<P, C, R, I>(
    sim: &mut Simulation<P, C, R, I>,
    layout: &Layout<P::State>,
    z: &[f64],
) -> Result<(), ClosedLoopError>
where
    P: FlightPlant,
    C: FlightController,
    R: ReferenceGenerator,
    I: Integrator,
{
    let Layout { template, nx, nc } = *layout;
    let mut x = template;
    x.as_mut_slice().copy_from_slice(&z[..nx]);
    let u = Command {
        phi: z[nx],
        delta_e: z[nx + 1],
    };
    let mut c = &z[nx + 2..nc];
    sim.controller_mut().load_state(&mut c)?;
    sim.set_state(0, x, u);
    sim.load_delays(&mut &z[nc..]);
    Ok(())
}

/// ‖f − z‖∞ scaled per component by `scale` \[-\] (over the shorter of `f` and `z`).
fn scaled_residual(f: &[f64], z: &[f64], scale: &[f64]) -> f64 {
    f.iter()
        .zip(z)
        .zip(scale)
        .map(|((a, b), k)| ((a - b) / k).abs())
        .fold(0.0, f64::max)
}

/// The modes of the one-step map of Jacobian `jac` (dimension `n`, control period `period` \[s\],
/// at the point V = `v`, h = `h`), sorted by |μ| descending.
fn sorted_modes(
    jac: &DMatrix<f64>,
    period: f64,
    v: f64,
    h: f64,
    n: usize,
) -> Result<Vec<Mode>, ClosedLoopError> {
    // nalgebra's `complex_eigenvalues` iterates without bound; on some loops (the ELM's weights:
    // n − 1 eigenvalues at μ = 1) it does not converge, so the Schur iteration is capped
    // (and loosened step by step: a subdiagonal below eps·(|h_ii| + |h_jj|) counts as zero)
    let schur = [f64::EPSILON, 1e-14, 1e-12, 1e-10]
        .into_iter()
        .find_map(|eps| nalgebra::linalg::Schur::try_new(jac.clone(), eps, MAX_SCHUR_ITERATIONS))
        .ok_or(ClosedLoopError::Eigenvalues { v, h, dim: n })?;
    let mut modes: Vec<Mode> = schur
        .complex_eigenvalues()
        .iter()
        .map(|&mu| Mode {
            mu,
            lambda: (mu.norm() > 1e-300).then(|| mu.ln() / period),
        })
        .collect();
    modes.sort_by(|a, b| b.mu.norm().total_cmp(&a.mu.norm()));
    Ok(modes)
}

/// An input of the loop: where it is broken.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum LoopInput {
    /// The fuel ratio φ \[-\].
    Phi,
    /// The elevator δe \[rad\].
    DeltaE,
}

impl LoopInput {
    /// Both inputs, δe first.
    pub const ALL: [LoopInput; 2] = [LoopInput::DeltaE, LoopInput::Phi];
    /// The input's name in files and tables (`delta_e`, `phi`).
    pub fn name(&self) -> &'static str {
        match self {
            LoopInput::Phi => "phi",
            LoopInput::DeltaE => "delta_e",
        }
    }
    fn get(&self, u: &Command) -> f64 {
        match self {
            LoopInput::Phi => u.phi,
            LoopInput::DeltaE => u.delta_e,
        }
    }
    fn set(&self, u: &mut Command, v: f64) {
        match self {
            LoopInput::Phi => u.phi = v,
            LoopInput::DeltaE => u.delta_e = v,
        }
    }
}

/// The plant with its input `input` replaced by an external value while `e` holds one.
struct Broken<P> {
    inner: P,
    input: LoopInput,
    e: Cell<Option<f64>>,
}

impl<P: FlightPlant> Plant for Broken<P> {
    type State = P::State;
    type Input = Command;
    fn derivative(&self, t: f64, x: &P::State, u: &Command) -> P::State {
        let mut u = *u;
        if let Some(e) = self.e.get() {
            self.input.set(&mut u, e);
        }
        self.inner.derivative(t, x, &u)
    }
}

impl<P: FlightPlant> FlightPlant for Broken<P> {
    fn state_names(&self) -> Vec<String> {
        self.inner.state_names()
    }
    fn rigid(&self, x: &P::State) -> RigidState {
        self.inner.rigid(x)
    }
}

/// The loop broken at one input, linearised (module docs): the discrete single-input,
/// single-output system x_{k+1} = A x_k + B e_k, y_k = C x_k + D e_k over one control period,
/// whose return ratio L(z) = C (zI − A)⁻¹ B + D closes the loop by e = −y (negative feedback).
#[derive(Debug, Clone)]
pub struct BrokenLoop {
    /// Where the loop is broken.
    pub input: LoopInput,
    /// Velocity of the point \[ft/s\].
    pub v: f64,
    /// Altitude of the point \[ft\].
    pub h: f64,
    /// ‖F(z*, e*) − z*‖∞ at the point, scaled per component \[-\].
    pub residual: f64,
    /// The return ratio L as a state-space system (input and output in the input's unit: φ -,
    /// δe rad).
    pub system: DiscreteSiso,
}

/// Central-difference Jacobian of `f` at `z` (steps `REL_STEP · scale`).
fn jacobian(
    z: &mut [f64],
    scale: &[f64],
    m: usize,
    mut f: impl FnMut(&[f64]) -> Result<Vec<f64>, ClosedLoopError>,
) -> Result<DMatrix<f64>, ClosedLoopError> {
    let n = z.len();
    let mut jac = DMatrix::zeros(m, n);
    for j in 0..n {
        let d = REL_STEP * scale[j];
        let z0 = z[j];
        z[j] = z0 + d;
        let fp = f(z)?;
        z[j] = z0 - d;
        let fm = f(z)?;
        z[j] = z0;
        for i in 0..m {
            jac[(i, j)] = (fp[i] - fm[i]) / (2.0 * d);
        }
    }
    Ok(jac)
}

/// Linearises the closed loop of `plant` and `controller` broken at `input` (module docs) about the
/// equilibrium near `point` (settled with the loop closed, as [`linearize_closed_loop`]).
pub fn linearize_broken_loop<P, C, I>(
    plant: P,
    controller: C,
    integrator: I,
    point: OperatingPoint<P::State>,
    config: SimConfig,
    input: LoopInput,
) -> Result<BrokenLoop, ClosedLoopError>
where
    P: FlightPlant,
    C: FlightController,
    I: Integrator,
{
    let config = linearization_config(config, point.t);
    let (v, h) = (point.reference.v, point.reference.h);
    let ce = config.control_every;
    let plant = Broken {
        inner: plant,
        input,
        e: Cell::new(None),
    };
    let mut sim = Simulation::new(
        plant,
        controller,
        ConstantReference(point.reference),
        point.x,
        point.u,
        config,
    )
    .with_integrator(integrator);
    let settle = (point.settle_s / config.control_period()).round() as usize;
    fly(&mut sim, settle * ce, v, h)?;
    // the equilibrium's plant input: the external signal starts there
    let e_star = input.get(&sim.plant_input());
    sim.plant().e.set(Some(e_star));
    let nx = sim.state().as_slice().len();
    let (mut z, nc) = stacked(&sim)?;
    let n = z.len();
    z.push(e_star);
    if z.iter().any(|v| !v.is_finite()) {
        return Err(ClosedLoopError::NonFinite { v, h });
    }
    let layout = Layout {
        template: *sim.state(),
        nx,
        nc,
    };
    // (z, e) → (F(z, e), y)
    let mut apply = |ze: &[f64]| -> Result<Vec<f64>, ClosedLoopError> {
        load_stacked(&mut sim, &layout, &ze[..n])?;
        sim.plant().e.set(Some(ze[n]));
        fly(&mut sim, ce, v, h)?;
        let (mut out, _) = stacked(&sim)?;
        out.push(input.get(&sim.plant_input()));
        Ok(out)
    };
    let scale: Vec<f64> = z.iter().map(|v| v.abs().max(1.0)).collect();
    let f0 = apply(&z)?;
    let residual = scaled_residual(&f0[..n], &z, &scale);
    let jac = jacobian(&mut z, &scale, n + 1, &mut apply)?;
    Ok(BrokenLoop {
        input,
        v,
        h,
        residual,
        system: DiscreteSiso {
            a: jac.view((0, 0), (n, n)).into_owned(),
            b: jac.view((0, n), (n, 1)).column(0).into_owned(),
            c: -jac.view((n, 0), (1, n)).row(0).into_owned(),
            d: -jac[(n, n)],
            period: config.control_period(),
        },
    })
}
