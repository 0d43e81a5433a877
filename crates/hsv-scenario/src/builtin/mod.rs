//! The component kinds hsv ships, registered exactly as a user registers theirs
//! ([`crate::registry`]): controllers `smpc`, `tsmc`, `ppc-bsc`, `open-loop`; observers `none`,
//! `elm`, `rbf`, `eso`; plant `fahv`.

pub mod baselines;
pub mod fahv;
pub mod observers;
pub mod open_loop;
pub mod smpc;

use std::sync::OnceLock;

use crate::registry::Registry;

/// A registry of hsv's own kinds (start of a user's: `builtin::registry().observer::<Mine>("mine")`).
pub fn registry() -> Registry {
    Registry::empty()
        .controller::<smpc::Smpc>("smpc")
        .controller::<baselines::TsmcKind>("tsmc")
        .controller::<baselines::PpcBscKind>("ppc-bsc")
        .controller::<open_loop::OpenLoopKind>("open-loop")
        .observer::<observers::NoneKind>("none")
        .observer::<observers::ElmKind>("elm")
        .observer::<observers::RbfKind>("rbf")
        .observer::<observers::EsoKind>("eso")
        .plant::<fahv::FahvKind>("fahv")
}

static INSTALLED: OnceLock<Registry> = OnceLock::new();

impl Registry {
    /// Makes this the registry every tool of this process reads scenarios with (once, before the
    /// first scenario is read; later calls return the registry back as `Err`).
    pub fn install(self) -> Result<(), Registry> {
        INSTALLED.set(self)
    }

    /// The installed registry, or hsv's built-in kinds when none was installed.
    pub fn installed() -> &'static Registry {
        INSTALLED.get_or_init(crate::builtin::registry)
    }
}
