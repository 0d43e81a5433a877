//! The baselines the paper compares SMPC against (paper §5, Table 4; spec `fahv-model.md` §5,
//! "Baselines"): terminal sliding mode control ([`Tsmc`]) and prescribed performance control with
//! backstepping ([`PpcBsc`]). Their equations are not in the paper; the module docs of [`tsmc`] and
//! [`ppc`] give the laws and the literature they follow.
//!
//! Both are built on the **same** decoupled structure as `hsv-smpc` ([`chain`]: velocity loop on φ,
//! altitude chain h → γ_d → α_d → q_d → δe), the same nominal model (through
//! [`hsv_core::ControlModel`], spec §4, with the shared [`hsv_core::ElevatorReference`] δe⁻ in f_γ)
//! and the same tracking differentiators (`hsv-td`, paper Eq. 56) for the virtual-command
//! derivatives, so a comparison isolates the control law. Neither uses a disturbance observer.
//!
//! Architecture: this crate never depends on `hsv-dynamics` (the truth plant); the per-step code
//! allocates nothing (the differentiators are boxed at construction).

pub mod chain;
mod error;
pub mod ppc;
pub mod tsmc;

pub use chain::{ChannelLaw, Decoupled, LawInput, sig};
pub use error::BaselineError;
pub use ppc::{FUNNEL_GUARD, PerformanceFunction, PerformanceGains, PpcBsc, PpcBscParams, PpcLaw};
pub use tsmc::{LINEAR_ZONE_MAX, Switching, Tsmc, TsmcGains, TsmcLaw, TsmcParams, sig_linear_zone};
