//! The tracking differentiators of the virtual commands γ_d, α_d, q_d in a controller's table
//! (`[controller.<kind>.td.gamma|alpha|q]`): the arctangent TD of paper Eq. 56 (spec §5) or a
//! first-order filter, read and checked for every controller kind that uses them.

use hsv_td::{DifferentiatorParams, TdParams};
use serde::Deserialize;

use crate::checks::Checks;

/// Which differentiator.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum TdKind {
    /// The arctangent tracking differentiator (Eq. 56).
    #[default]
    Arctan,
    /// A first-order filter s/(τs + 1).
    FirstOrder,
}

/// `[controller.<kind>.td]`: one differentiator per virtual command.
#[derive(Debug, Clone, Default, Deserialize)]
#[serde(deny_unknown_fields, rename_all = "kebab-case", default)]
pub struct TdSetFile {
    /// For γ_d.
    pub gamma: TdFile,
    /// For α_d.
    pub alpha: TdFile,
    /// For q_d.
    pub q: TdFile,
}

/// A differentiator: `kind = "arctan"` (Eq. 56) with r, a1, b1, a2, b2, or `"first-order"` with τ.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields, rename_all = "kebab-case", default)]
pub struct TdFile {
    /// `arctan` (default) or `first-order`.
    pub kind: TdKind,
    /// Speed factor r \[1/s\] (default 20).
    pub r: f64,
    /// a1 (default 1).
    pub a1: f64,
    /// b1 (default 1).
    pub b1: f64,
    /// a2 (default 1).
    pub a2: f64,
    /// b2 (default 2).
    pub b2: f64,
    /// First-order filter time constant \[s\] (default 0.05).
    pub tau_s: f64,
}

impl Default for TdFile {
    fn default() -> Self {
        TdFile {
            kind: TdKind::Arctan,
            r: 20.0,
            a1: 1.0,
            b1: 1.0,
            a2: 1.0,
            b2: 2.0,
            tau_s: 0.05,
        }
    }
}

/// The differentiator of `t`, checked; keys relative to `key` (the TD's table).
pub fn td_params(key: &str, t: &TdFile, c: &mut Checks) -> DifferentiatorParams {
    c.within(key, |c| match t.kind {
        TdKind::Arctan => {
            c.unused("", &["tau-s"], "for the arctan differentiator");
            for (k, v) in [
                ("r", t.r),
                ("a1", t.a1),
                ("b1", t.b1),
                ("a2", t.a2),
                ("b2", t.b2),
            ] {
                c.positive(k, v);
            }
            DifferentiatorParams::Arctan(TdParams {
                r: t.r,
                a1: t.a1,
                b1: t.b1,
                a2: t.a2,
                b2: t.b2,
            })
        }
        TdKind::FirstOrder => {
            c.unused(
                "",
                &["r", "a1", "b1", "a2", "b2"],
                "for the first-order differentiator",
            );
            c.positive("tau-s", t.tau_s);
            DifferentiatorParams::FirstOrder { tau: t.tau_s }
        }
    })
}

/// The three differentiators of a `td` table (keys relative to it).
pub fn td_set(key: &str, t: &TdSetFile, c: &mut Checks) -> [DifferentiatorParams; 3] {
    [
        td_params(&format!("{key}.gamma"), &t.gamma, c),
        td_params(&format!("{key}.alpha"), &t.alpha, c),
        td_params(&format!("{key}.q"), &t.q, c),
    ]
}
