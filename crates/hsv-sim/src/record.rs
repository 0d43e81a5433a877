//! Recording: what the engine hands out at each recorded sample, and where it goes.
//!
//! The engine calls [`Recorder::record`] every `record_every` plant steps with a [`Sample`]. The
//! trace layout ([`trace_columns`]) is: `t`, the plant's own state names, the reference
//! (`v_ref`, `v_ref_dot`, `h_ref`, `h_ref_dot`), five columns per channel V, h, γ, α, q from the
//! controller's telemetry (`<z>_cmd`, `<z>_cmd_dot`, `e_<z>`, `s_<z>`, `dhat_<z>`), the commanded
//! and applied inputs, and — when the plant offers them — the true lumped disturbances
//! (`d_true_v`, `d_true_gamma`, `d_true_alpha`, `d_true_q`). Field units: `docs/outputs.md`.
//!
//! Recorders: [`MemoryTrace`] (rows in memory), [`NoRecorder`], any `FnMut(&Sample<S>)` closure;
//! `hsv-scenario` streams CSV to a file.

use hsv_core::{Channel, Command, ControlTelemetry, Reference, StateVector};

/// One recorded sample.
#[derive(Debug, Clone, Copy)]
pub struct Sample<'a, S> {
    /// Time \[s\].
    pub t: f64,
    /// The plant's full (true) state.
    pub x: &'a S,
    /// The reference.
    pub reference: &'a Reference,
    /// The controller's internal signals of its last step.
    pub telemetry: &'a ControlTelemetry,
    /// The controller's last command, before saturation.
    pub command: &'a Command,
    /// The input applied (saturated, held).
    pub applied: &'a Command,
    /// The true lumped disturbances \[D_V ft/s², D_γ rad/s, D_α rad/s, D_q rad/s²\], when the
    /// plant offers them.
    pub d_true: Option<[f64; 4]>,
}

impl<S: StateVector> Sample<'_, S> {
    /// Calls `f` with each value of the row, in [`trace_columns`] order (no allocation).
    pub fn for_each_value(&self, mut f: impl FnMut(f64)) {
        f(self.t);
        for v in self.x.as_slice() {
            f(*v);
        }
        let r = self.reference;
        for v in [r.v, r.v_dot, r.h, r.h_dot] {
            f(v);
        }
        for c in &self.telemetry.channels {
            for v in [c.command, c.command_dot, c.error, c.surface, c.estimate] {
                f(v);
            }
        }
        for v in [
            self.command.phi,
            self.command.delta_e,
            self.applied.phi,
            self.applied.delta_e,
        ] {
            f(v);
        }
        if let Some(d) = self.d_true {
            for v in d {
                f(v);
            }
        }
    }
}

/// The trace column names for a plant with these state names; `d_true` when it offers the true
/// lumped disturbances.
pub fn trace_columns(state_names: &[String], d_true: bool) -> Vec<String> {
    let mut c: Vec<String> = vec!["t".into()];
    c.extend(state_names.iter().cloned());
    for s in ["v_ref", "v_ref_dot", "h_ref", "h_ref_dot"] {
        c.push(s.into());
    }
    for ch in Channel::ALL {
        let n = ch.name();
        c.push(format!("{n}_cmd"));
        c.push(format!("{n}_cmd_dot"));
        c.push(format!("e_{n}"));
        c.push(format!("s_{n}"));
        c.push(format!("dhat_{n}"));
    }
    for s in ["phi_cmd", "delta_e_cmd", "phi", "delta_e"] {
        c.push(s.into());
    }
    if d_true {
        for s in ["d_true_v", "d_true_gamma", "d_true_alpha", "d_true_q"] {
            c.push(s.into());
        }
    }
    c
}

/// Receives the recorded samples of a run.
pub trait Recorder<S> {
    /// One sample (called every `record_every` plant steps, and at the last step).
    fn record(&mut self, sample: &Sample<'_, S>);
}

/// Discards every sample (the metrics are still computed).
#[derive(Debug, Clone, Copy, Default)]
pub struct NoRecorder;

impl<S> Recorder<S> for NoRecorder {
    #[inline]
    fn record(&mut self, _sample: &Sample<'_, S>) {}
}

impl<S, F: FnMut(&Sample<'_, S>)> Recorder<S> for F {
    fn record(&mut self, sample: &Sample<'_, S>) {
        self(sample)
    }
}

/// The trace held in memory, row-major.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct MemoryTrace {
    /// Column names ([`trace_columns`]).
    pub columns: Vec<String>,
    /// Values, `columns.len()` per row.
    pub data: Vec<f64>,
}

impl MemoryTrace {
    /// An empty trace with these columns and room for `rows` rows.
    pub fn new(columns: Vec<String>, rows: usize) -> Self {
        let data = Vec::with_capacity(rows * columns.len());
        MemoryTrace { columns, data }
    }
    /// Number of rows.
    pub fn rows(&self) -> usize {
        self.data.len() / self.columns.len().max(1)
    }
    /// The rows.
    pub fn iter_rows(&self) -> impl Iterator<Item = &[f64]> {
        self.data.chunks_exact(self.columns.len().max(1))
    }
    /// The values of the named column, `None` when there is no such column.
    pub fn column(&self, name: &str) -> Option<impl Iterator<Item = f64> + '_> {
        let i = self.columns.iter().position(|c| c == name)?;
        Some(self.iter_rows().map(move |r| r[i]))
    }
}

impl<S: StateVector> Recorder<S> for MemoryTrace {
    fn record(&mut self, sample: &Sample<'_, S>) {
        sample.for_each_value(|v| self.data.push(v));
    }
}
