//! The one cost every method, controller and study of this crate is judged by, in two named forms.
//!
//! For a run that completes with finite metrics:
//!
//! ```text
//! J = rmse_e_V / e_V,ref + rmse_e_h / e_h,ref + w_sat · (sat_φ + sat_δe)
//!     + w_δ · RMS(δė) / δė_ref + w_φ · RMS(φ̇) / φ̇_ref
//! ```
//!
//! - rmse_e_V \[ft/s\], rmse_e_h \[ft\]: RMSE of the tracking errors over every plant step
//!   (`Metrics::rmse_e_v_ft_s`, `rmse_e_h_ft`; spec `fahv-model.md` §6.1);
//! - e_V,ref = 0.0048 ft/s and e_h,ref = 0.5751 ft: the paper's Table 4 SMPC figures for Case 1, used
//!   only as normalisers so that one unit of J is "one paper-SMPC worth" of error in either loop
//!   (they are not targets, and our vehicle data differ from the paper's);
//! - sat_φ, sat_δe ∈ \[0, 1\]: fraction of control steps in which the command was clipped
//!   (`Metrics::phi.saturated_fraction`, `delta_e_deg.saturated_fraction`), weighted w_sat = 10, so a
//!   controller that sits on its limits 10 % of the time pays as much as one paper-SMPC of error;
//! - RMS(δė) \[deg/s\], RMS(φ̇) \[1/s\]: RMS rate of the applied inputs between consecutive control
//!   steps (`Metrics::delta_e_deg.rms_rate`, `phi.rms_rate`), the input-chattering measure; a run
//!   with fewer than two control steps has no rate and counts it as 0;
//! - δė_ref = 0.72 deg/s and φ̇_ref = 0.097 1/s: the tuned SMPC's Case 1 figures (docs/results.md,
//!   Table 4 analogue: 0.7204 deg/s, 0.0972 1/s), normalisers again; w_δ = w_φ = 0.1, so the tuned
//!   SMPC's smoothness adds 0.2 to its J and the TSMC's limit cycle (5.54 deg/s, 0.221 1/s) about
//!   1.0 (docs/tuning.md, "The cost").
//!
//! The two forms ([`CostKind`]): **`smooth`** (the default) is the whole J above; **`tracking`** is
//! the cost every gain of `scenarios/` was first tuned on (docs/tuning.md §3), the same J with
//! w_δ = w_φ = 0.
//!
//! A run that does not complete (it left the envelope, or a state or command stopped being finite), a
//! candidate the scenario validation rejects (it never starts), and a completed run with a non-finite
//! metric all cost
//!
//! ```text
//! J_fail = F + F_span · (1 − t_end / t_final)
//! ```
//!
//! with F = 1e6 and F_span = 1e6: larger than any completed run, and smaller the longer the run
//! survived, so a search can climb out of an unstable region. A rejected candidate has t_end = 0
//! (J = 2e6); a completed run with non-finite metrics has t_end = t_final (J = 1e6).
//!
//! Where a study judges feasibility (`feasibility = true`, [`crate::feasibility`]: no limit cycle,
//! stability-margin floors at each input), a completed run that misses a floor costs
//! J + F_inf, F_inf = 1e5: ranked after every feasible run and before every failed one, so that
//! the searches, the pruning bound (B ≤ J ≤ J + F_inf) and the selections need no other change.
//!
//! All constants are the fields of [`CostWeights`] with these defaults.

use serde::Serialize;

use hsv_scenario::Metrics;

/// The named forms of the cost (module docs), as `--cost` takes them.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, clap::ValueEnum)]
#[serde(rename_all = "kebab-case")]
pub enum CostKind {
    /// Tracking, saturation and input smoothness (RMS rates of δe and φ): the default.
    #[default]
    Smooth,
    /// Tracking and saturation only: the first tuning's cost (w_δ = w_φ = 0).
    Tracking,
}

impl CostKind {
    /// The name as spelled on the command line (`smooth`, `tracking`).
    pub fn label(self) -> &'static str {
        match self {
            CostKind::Smooth => "smooth",
            CostKind::Tracking => "tracking",
        }
    }

    /// The constants of this form.
    pub fn weights(self) -> CostWeights {
        match self {
            CostKind::Smooth => CostWeights::default(),
            CostKind::Tracking => CostWeights {
                w_delta_e_rate: 0.0,
                w_phi_rate: 0.0,
                ..CostWeights::default()
            },
        }
    }
}

impl std::fmt::Display for CostKind {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.label())
    }
}

/// The constants of the cost (module docs). The default is the `smooth` form; [`CostKind::weights`]
/// gives either named form.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct CostWeights {
    /// Normaliser of rmse_e_V \[ft/s\] (default 0.0048, paper Table 4 SMPC).
    pub e_v_ref_ft_s: f64,
    /// Normaliser of rmse_e_h \[ft\] (default 0.5751, paper Table 4 SMPC).
    pub e_h_ref_ft: f64,
    /// Weight of the summed saturated fractions of φ and δe \[-\] (default 10).
    pub w_sat: f64,
    /// Weight w_δ of the normalised RMS elevator rate \[-\] (default 0.1; 0 in the `tracking` form).
    pub w_delta_e_rate: f64,
    /// Normaliser δė_ref of the RMS elevator rate \[deg/s\] (default 0.72, the tuned SMPC on Case 1).
    pub delta_e_rate_ref_deg_s: f64,
    /// Weight w_φ of the normalised RMS equivalence-ratio rate \[-\] (default 0.1; 0 in the
    /// `tracking` form).
    pub w_phi_rate: f64,
    /// Normaliser φ̇_ref of the RMS equivalence-ratio rate \[1/s\] (default 0.097, the tuned SMPC on
    /// Case 1).
    pub phi_rate_ref_per_s: f64,
    /// Cost of any failed or rejected candidate, F (default 1e6).
    pub failure: f64,
    /// Extra failure cost for dying at t = 0, F_span, scaled by the fraction of the run not survived
    /// (default 1e6).
    pub failure_span: f64,
    /// Added to the J of a completed run that misses a feasibility floor, F_inf (default 1e5; only
    /// where the study judges feasibility, [`crate::feasibility`]): an infeasible candidate ranks
    /// after every feasible one whose J is below F_inf (a J of 1e5 is an e_V RMSE of 480 ft/s,
    /// which no run that stays in the envelope reaches) and before every failed one.
    pub infeasible: f64,
}

impl Default for CostWeights {
    fn default() -> Self {
        CostWeights {
            e_v_ref_ft_s: 0.0048,
            e_h_ref_ft: 0.5751,
            w_sat: 10.0,
            w_delta_e_rate: 0.1,
            delta_e_rate_ref_deg_s: 0.72,
            w_phi_rate: 0.1,
            phi_rate_ref_per_s: 0.097,
            failure: 1e6,
            failure_span: 1e6,
            infeasible: 1e5,
        }
    }
}

impl CostWeights {
    /// The form's name: `tracking` when both smoothness weights are 0, `smooth` otherwise.
    pub fn name(&self) -> &'static str {
        if self.w_delta_e_rate == 0.0 && self.w_phi_rate == 0.0 {
            CostKind::Tracking.label()
        } else {
            CostKind::Smooth.label()
        }
    }

    /// The cost definition in one line, with its name and these constants (for headers, reports and
    /// the search record's `cost_definition` column: it holds no comma, so it needs no CSV quoting).
    pub fn describe(&self) -> String {
        let smooth = if self.name() == "tracking" {
            String::new()
        } else {
            format!(
                " + {}*rms_delta_e_rate/{} deg/s + {}*rms_phi_rate/{} 1/s",
                self.w_delta_e_rate,
                self.delta_e_rate_ref_deg_s,
                self.w_phi_rate,
                self.phi_rate_ref_per_s
            )
        };
        format!(
            "[{}] J = rmse_e_v/{} ft/s + rmse_e_h/{} ft + {}*(phi_saturated_fraction + delta_e_saturated_fraction){smooth} \
             (a rate is 0 with fewer than two control steps); a run that fails or is rejected or has a non-finite metric: \
             J = {:e} + {:e}*(1 - t_end/t_final)",
            self.name(),
            self.e_v_ref_ft_s,
            self.e_h_ref_ft,
            self.w_sat,
            self.failure,
            self.failure_span
        )
    }

    /// The cost of one evaluated candidate: J, plus F_inf when its [`Outcome::feasibility`] is
    /// [`Verdict::Infeasible`].
    pub fn cost(&self, outcome: &Outcome) -> Cost {
        let mut c = self.run_cost(outcome);
        if !c.failed && matches!(outcome.feasibility, Verdict::Infeasible { .. }) {
            c.total += self.infeasible;
            c.infeasible = true;
        }
        c
    }

    /// J of the run alone (module docs), without the feasibility term.
    fn run_cost(&self, outcome: &Outcome) -> Cost {
        let m = outcome.metrics.as_ref();
        let velocity = m.map_or(f64::NAN, |m| m.rmse_e_v_ft_s / self.e_v_ref_ft_s);
        let altitude = m.map_or(f64::NAN, |m| m.rmse_e_h_ft / self.e_h_ref_ft);
        let saturation = m.map_or(f64::NAN, |m| {
            self.w_sat * (m.phi_saturated_fraction + m.delta_e_saturated_fraction)
        });
        let delta_e_rate = m.map_or(f64::NAN, |m| {
            self.w_delta_e_rate * m.rms_delta_e_rate_deg_s / self.delta_e_rate_ref_deg_s
        });
        let phi_rate = m.map_or(f64::NAN, |m| {
            self.w_phi_rate * m.rms_phi_rate_per_s / self.phi_rate_ref_per_s
        });
        let total = velocity + altitude + saturation + delta_e_rate + phi_rate;
        if outcome.completed() && total.is_finite() {
            return Cost {
                total,
                velocity,
                altitude,
                saturation,
                delta_e_rate,
                phi_rate,
                failed: false,
                infeasible: false,
            };
        }
        let survived = if outcome.t_final_s > 0.0 && outcome.t_end_s.is_finite() {
            (outcome.t_end_s / outcome.t_final_s).clamp(0.0, 1.0)
        } else {
            0.0
        };
        Cost {
            total: self.failure + self.failure_span * (1.0 - survived),
            velocity,
            altitude,
            saturation,
            delta_e_rate,
            phi_rate,
            failed: true,
            infeasible: false,
        }
    }
}

/// Where a run stands when its lower bound is taken: plant samples and control steps so far and at
/// the end of a complete run (the engine's counts: one metrics sample per plant step k = 0..=steps,
/// one control step per `control_every` plant steps below `steps`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Progress {
    /// Plant samples the metrics have seen so far.
    pub samples: usize,
    /// Plant samples of the complete run (`steps + 1`).
    pub samples_final: usize,
    /// Control steps so far.
    pub control_steps: usize,
    /// Control steps of the complete run (`ceil(steps / control_every)`).
    pub control_steps_final: usize,
}

/// Relative margin taken off a lower bound so that the rounding of the partial sums' reconstruction
/// (a few ulps) can never lift it above the final value.
pub const BOUND_MARGIN: f64 = 1e-9;

impl CostWeights {
    /// A lower bound of the final J of a run that has flown `progress` of its steps, with metrics
    /// `m` so far (docs/tuning.md §11 gives the proof):
    ///
    /// - RMSE(e) = √(S_N / N) with S the sum of squares over the N samples of the complete run. S
    ///   only grows (finite non-negative terms), so √(S_n / N) ≤ RMSE(e), and S_n / n is the partial
    ///   RMSE squared: the bound is RMSE_n · √(n / N);
    /// - a saturated fraction is count / N_c: count_n / N_c = frac_n · n_c / N_c;
    /// - an RMS rate is √(R / (N_c − 1)): RMS_n · √((n_c − 1) / (N_c − 1));
    /// - a run that goes on to fail costs at least F ([`CostWeights::failure`]), so the bound is the
    ///   smaller of the above and F.
    ///
    /// The sum is taken down by [`BOUND_MARGIN`]. A non-finite partial metric gives 0 (no bound).
    pub fn lower_bound(&self, m: &Metrics, progress: Progress) -> Cost {
        let ratio = |n: usize, total: usize| {
            if total == 0 {
                0.0
            } else {
                (n.min(total) as f64 / total as f64).clamp(0.0, 1.0)
            }
        };
        let samples = ratio(progress.samples, progress.samples_final).sqrt();
        let control = ratio(progress.control_steps, progress.control_steps_final);
        let rates = ratio(
            progress.control_steps.saturating_sub(1),
            progress.control_steps_final.saturating_sub(1),
        )
        .sqrt();
        let velocity = m.rmse_e_v_ft_s * samples / self.e_v_ref_ft_s;
        let altitude = m.rmse_e_h_ft * samples / self.e_h_ref_ft;
        let saturation = self.w_sat
            * (m.phi.saturated_fraction * control + m.delta_e_deg.saturated_fraction * control);
        let delta_e_rate = self.w_delta_e_rate * m.delta_e_deg.rms_rate.unwrap_or(0.0) * rates
            / self.delta_e_rate_ref_deg_s;
        let phi_rate =
            self.w_phi_rate * m.phi.rms_rate.unwrap_or(0.0) * rates / self.phi_rate_ref_per_s;
        let sum = velocity + altitude + saturation + delta_e_rate + phi_rate;
        let total = if sum.is_finite() {
            (sum * (1.0 - BOUND_MARGIN)).min(self.failure)
        } else {
            0.0
        };
        Cost {
            total,
            velocity,
            altitude,
            saturation,
            delta_e_rate,
            phi_rate,
            failed: false,
            infeasible: false,
        }
    }
}

/// A candidate's cost and its terms.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Cost {
    /// J (module docs).
    pub total: f64,
    /// rmse_e_V / e_V,ref (over the part of the run that was simulated; NaN when it never ran).
    pub velocity: f64,
    /// rmse_e_h / e_h,ref (idem).
    pub altitude: f64,
    /// w_sat · (sat_φ + sat_δe) (idem).
    pub saturation: f64,
    /// w_δ · RMS(δė) / δė_ref, the elevator's smoothness term (idem; 0 in the `tracking` form).
    pub delta_e_rate: f64,
    /// w_φ · RMS(φ̇) / φ̇_ref, the equivalence ratio's smoothness term (idem; 0 in the `tracking`
    /// form).
    pub phi_rate: f64,
    /// Whether `total` is the failure cost.
    pub failed: bool,
    /// Whether `total` holds the infeasibility cost F_inf ([`CostWeights::infeasible`]) on top of
    /// the run's J.
    #[serde(default)]
    pub infeasible: bool,
}

impl Cost {
    /// J of the run alone: `total` without the F_inf of an infeasible candidate (`weights` those
    /// the cost was computed with).
    pub fn run_total(&self, weights: &CostWeights) -> f64 {
        if self.infeasible {
            self.total - weights.infeasible
        } else {
            self.total
        }
    }
}

/// The metrics a study keeps of a run (a subset of [`hsv_scenario::Metrics`]).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, serde::Deserialize)]
pub struct MetricsSummary {
    /// RMSE of e_V \[ft/s\].
    pub rmse_e_v_ft_s: f64,
    /// RMSE of e_h \[ft\].
    pub rmse_e_h_ft: f64,
    /// RMS of s_h \[ft\].
    pub rms_s_h_ft: f64,
    /// max |e_V| \[ft/s\].
    pub max_abs_e_v_ft_s: f64,
    /// max |e_h| \[ft\].
    pub max_abs_e_h_ft: f64,
    /// Fraction of control steps with φ clipped \[-\].
    pub phi_saturated_fraction: f64,
    /// Fraction of control steps with δe clipped \[-\].
    pub delta_e_saturated_fraction: f64,
    /// RMS rate of the applied δe \[deg/s\] (0 with fewer than two control steps).
    pub rms_delta_e_rate_deg_s: f64,
    /// RMS rate of the applied φ \[1/s\] (0 with fewer than two control steps).
    pub rms_phi_rate_per_s: f64,
}

impl From<&Metrics> for MetricsSummary {
    fn from(m: &Metrics) -> Self {
        MetricsSummary {
            rmse_e_v_ft_s: m.rmse_e_v_ft_s,
            rmse_e_h_ft: m.rmse_e_h_ft,
            rms_s_h_ft: m.rms_s_h_ft.unwrap_or(f64::NAN),
            max_abs_e_v_ft_s: m.max_abs_e_v_ft_s,
            max_abs_e_h_ft: m.max_abs_e_h_ft,
            phi_saturated_fraction: m.phi.saturated_fraction,
            delta_e_saturated_fraction: m.delta_e_deg.saturated_fraction,
            rms_delta_e_rate_deg_s: m.delta_e_deg.rms_rate.unwrap_or(0.0),
            rms_phi_rate_per_s: m.phi.rms_rate.unwrap_or(0.0),
        }
    }
}

/// How one candidate's run went.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Outcome {
    /// `completed`, `envelope`, `non-finite` (the runner's termination kinds) or `invalid` (the
    /// scenario validation or the controller rejected the candidate; it never ran).
    pub termination: String,
    /// Human-readable reason.
    pub reason: String,
    /// Time the run ended \[s\] (0 when it never ran).
    pub t_end_s: f64,
    /// Duration asked for \[s\] (0 when unknown).
    pub t_final_s: f64,
    /// Metrics over the simulated part of the run (`None` when it never ran).
    pub metrics: Option<MetricsSummary>,
    /// The feasibility verdict of a completed run, where the study judges it.
    pub feasibility: Verdict,
}

/// A completed candidate's feasibility ([`crate::feasibility`]).
#[derive(Debug, Clone, PartialEq, Eq, Default, Serialize)]
#[serde(rename_all = "kebab-case", tag = "verdict")]
pub enum Verdict {
    /// Not judged: the study has no floors, or the run did not complete.
    #[default]
    Unjudged,
    /// Every floor met.
    Feasible,
    /// Some floor missed; each violation named.
    Infeasible {
        /// The violated floors ([`crate::feasibility::Feasibility::violations`]).
        violations: Vec<String>,
    },
}

impl Verdict {
    /// Whether every floor is met (`None`: not judged).
    pub fn feasible(&self) -> Option<bool> {
        match self {
            Verdict::Unjudged => None,
            Verdict::Feasible => Some(true),
            Verdict::Infeasible { .. } => Some(false),
        }
    }

    /// The violated floors (empty unless infeasible).
    pub fn violation_list(&self) -> &[String] {
        match self {
            Verdict::Infeasible { violations } => violations,
            _ => &[],
        }
    }

    /// `true`, `false`, or empty when unjudged (the search CSV's `feasible` column).
    pub fn label(&self) -> &'static str {
        match self.feasible() {
            None => "",
            Some(true) => "true",
            Some(false) => "false",
        }
    }

    /// The violations joined by `; ` (empty unless infeasible).
    pub fn violations(&self) -> String {
        self.violation_list().join("; ")
    }
}

impl Outcome {
    /// Whether the run reached t-final.
    pub fn completed(&self) -> bool {
        self.termination == "completed"
    }
}

impl Cost {
    /// The two smoothness terms together, w_δ·RMS(δė)/δė_ref + w_φ·RMS(φ̇)/φ̇_ref.
    pub fn smoothness(&self) -> f64 {
        self.delta_e_rate + self.phi_rate
    }
}

/// One evaluated point of a search or a sweep.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Evaluation {
    /// Position in the candidate (or grid) order.
    pub index: usize,
    /// The value of each key, in the order of the search box (or grid).
    pub values: Vec<f64>,
    /// How the run went.
    pub outcome: Outcome,
    /// Its cost (for a pruned candidate, termination `pruned`: the lower bound of J where it was
    /// stopped).
    pub cost: Cost,
    /// Flight time simulated for it \[s\] (0 when it never ran).
    pub simulated_s: f64,
}
