//! The campaign file: a base scenario and the ranges every flight samples (see `docs/campaigns.md`).
//!
//! Every range is either a number (fixed) or `[lo, hi]` (uniform on [lo, hi]); coefficient groups
//! take a half-width Δ and scale by U(1 − Δ, 1 + Δ). Validation reports every problem at once, each
//! with its key and line (`hsv_scenario::Problem`), and loads the base scenario once with the
//! campaign's `set` overrides so that a bad base fails before any flight runs (and parses flight 0
//! once, so that a sampled key the scenario does not take fails then too).

use std::path::{Path, PathBuf};

use hsv_scenario::error::{locate_key, toml_problem};
use hsv_scenario::file::apply_overrides;
use hsv_scenario::{Checks, LoadError, Problem, parse_scenario};
use serde::Deserialize;

use crate::error::CampaignError;

/// A number or a `[lo, hi]` interval.
#[derive(Debug, Clone, Copy, PartialEq, Deserialize)]
#[serde(untagged)]
pub enum RangeFile {
    /// A fixed value.
    Fixed(f64),
    /// Uniform on [lo, hi].
    Interval([f64; 2]),
}

impl RangeFile {
    /// (lo, hi).
    pub fn bounds(&self) -> (f64, f64) {
        match *self {
            RangeFile::Fixed(v) => (v, v),
            RangeFile::Interval([a, b]) => (a, b),
        }
    }
}

/// The campaign file as written.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields, rename_all = "kebab-case")]
pub struct CampaignFile {
    /// Campaign name (default: the file stem).
    #[serde(default)]
    pub name: Option<String>,
    /// Free text.
    #[serde(default)]
    pub description: String,
    /// Base scenario file, relative to the campaign file.
    pub scenario: String,
    /// `--set` overrides applied to the base scenario (method, observers, duration…).
    #[serde(default)]
    pub set: Vec<String>,
    /// Campaign seed (default 0); flight i's seed derives from (seed, i).
    #[serde(default)]
    pub seed: u64,
    /// Coefficient-group scaling.
    #[serde(default)]
    pub coefficients: Option<CoefficientsFile>,
    /// Initial offsets.
    #[serde(default)]
    pub initial: Option<InitialFile>,
    /// Sampled external disturbances.
    #[serde(default)]
    pub disturbance: Vec<DisturbanceFile>,
    /// Measurement noise standard deviations.
    #[serde(default)]
    pub noise: Option<NoiseFile>,
}

/// `[coefficients]`: each group's factor ~ U(1 − Δ, 1 + Δ) over [t-start-s, t-end-s).
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields, rename_all = "kebab-case")]
pub struct CoefficientsFile {
    /// Start of the window \[s\] (default 0: from the start).
    #[serde(default)]
    pub t_start_s: f64,
    /// End of the window \[s\] (default: never).
    #[serde(default = "infinity")]
    pub t_end_s: f64,
    /// Δ of CL [-] (default 0), 0 ≤ Δ < 1.
    #[serde(default)]
    pub lift: f64,
    /// Δ of CD [-] (default 0).
    #[serde(default)]
    pub drag: f64,
    /// Δ of T [-] (default 0).
    #[serde(default)]
    pub thrust: f64,
    /// Δ of CM [-] (default 0).
    #[serde(default)]
    pub moment: f64,
}

/// `[initial]`: offsets added to the trim state (they replace the scenario's own offsets).
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields, rename_all = "kebab-case")]
pub struct InitialFile {
    /// V offset [ft/s] (default 0).
    #[serde(default = "zero_range")]
    pub velocity_offset_ft_s: RangeFile,
    /// h offset \[ft\] (default 0).
    #[serde(default = "zero_range")]
    pub altitude_offset_ft: RangeFile,
    /// α offset \[deg\] (default 0), within ±10°.
    #[serde(default = "zero_range")]
    pub alpha_offset_deg: RangeFile,
    /// γ offset \[deg\] (default 0), within ±10°.
    #[serde(default = "zero_range")]
    pub gamma_offset_deg: RangeFile,
}

/// `[[disturbance]]`: a sine in d_V, d_γ or d_q with sampled amplitude, frequency and phase,
/// appended to the scenario's own disturbances.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields, rename_all = "kebab-case")]
pub struct DisturbanceFile {
    /// `v` [ft/s²], `gamma` [rad/s] or `q` [rad/s²].
    pub channel: String,
    /// Start \[s\] (default 0).
    #[serde(default)]
    pub t_start_s: f64,
    /// End \[s\] (default: never).
    #[serde(default = "infinity")]
    pub t_end_s: f64,
    /// Amplitude [channel unit].
    pub amplitude: RangeFile,
    /// Angular frequency [rad/s] (default 1).
    #[serde(default = "one_range")]
    pub omega_rad_s: RangeFile,
    /// Phase \[rad\] (default 0).
    #[serde(default = "zero_range")]
    pub phase_rad: RangeFile,
}

/// `[noise]`: σ of the measurement noise per rigid state (scenario `[noise]`, see
/// `docs/scenarios.md`).
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields, rename_all = "kebab-case")]
pub struct NoiseFile {
    /// σ of V [ft/s] (default 0).
    #[serde(default = "zero_range")]
    pub v_ft_s: RangeFile,
    /// σ of γ \[deg\] (default 0).
    #[serde(default = "zero_range")]
    pub gamma_deg: RangeFile,
    /// σ of h \[ft\] (default 0).
    #[serde(default = "zero_range")]
    pub h_ft: RangeFile,
    /// σ of α \[deg\] (default 0).
    #[serde(default = "zero_range")]
    pub alpha_deg: RangeFile,
    /// σ of q [deg/s] (default 0).
    #[serde(default = "zero_range")]
    pub q_deg_s: RangeFile,
}

fn infinity() -> f64 {
    f64::INFINITY
}
fn zero_range() -> RangeFile {
    RangeFile::Fixed(0.0)
}
fn one_range() -> RangeFile {
    RangeFile::Fixed(1.0)
}

/// What a sampled value becomes in the flight's scenario.
#[derive(Debug, Clone, PartialEq)]
pub enum Target {
    /// A factor of the sampled `[[uncertainty]]` window (`lift`, `drag`, `thrust`, `moment`).
    Coefficient(&'static str),
    /// A scalar scenario key (`initial.velocity-offset-ft-s`, `noise.h-ft`…).
    Key(String),
    /// Field `amplitude`, `omega-rad-s` or `phase-rad` of the n-th sampled disturbance.
    Disturbance(usize, &'static str),
}

/// One sampled quantity: its CSV column, its range and where it goes.
#[derive(Debug, Clone, PartialEq)]
pub struct Parameter {
    /// CSV column name.
    pub column: String,
    /// Uniform on [lo, hi] (lo = hi: fixed).
    pub lo: f64,
    /// Upper bound.
    pub hi: f64,
    /// Where the value goes.
    pub target: Target,
}

/// A sampled disturbance's fixed part.
#[derive(Debug, Clone, PartialEq)]
pub struct DisturbanceSpec {
    /// `v`, `gamma` or `q`.
    pub channel: String,
    /// Start \[s\].
    pub t_start: f64,
    /// End \[s\].
    pub t_end: f64,
}

/// A validated campaign.
#[derive(Debug, Clone)]
pub struct Campaign {
    /// Name.
    pub name: String,
    /// The campaign file.
    pub path: PathBuf,
    /// The base scenario file (campaign folder joined with `scenario`).
    pub scenario_path: PathBuf,
    /// The base scenario's text.
    pub scenario_text: String,
    /// Overrides of the base scenario: the file's `set`, then the command line's.
    pub base_overrides: Vec<String>,
    /// The command line's overrides alone (recorded so that a merge can reload the campaign).
    pub extra_overrides: Vec<String>,
    /// Campaign seed.
    pub seed: u64,
    /// Coefficient window \[s\], when coefficients are sampled.
    pub coefficient_window: Option<(f64, f64)>,
    /// Sampled disturbances' fixed parts, in file order.
    pub disturbances: Vec<DisturbanceSpec>,
    /// The sampled quantities, in draw order.
    pub parameters: Vec<Parameter>,
    /// The scenario's own `[[uncertainty]]` entries (after `set`), kept before the sampled one.
    pub base_uncertainty: Vec<toml::Value>,
    /// The scenario's own `[[disturbance]]` entries (after `set`), kept before the sampled ones.
    pub base_disturbance: Vec<toml::Value>,
    /// A fingerprint of everything that decides the rows (file texts, overrides, seed).
    pub fingerprint: String,
    /// The campaign file's text (to locate its keys in messages).
    pub text: String,
}

/// A campaign range \[lo, hi\] inside \[`lo`, `hi`\] (`unit` names the unit), checked with the
/// scenario layer's one checker.
fn range(c: &mut Checks, key: &str, r: &RangeFile, lo: f64, hi: f64, unit: &str) -> (f64, f64) {
    let (a, b) = r.bounds();
    if !(a.is_finite() && b.is_finite() && a >= lo && b <= hi) {
        c.push(
            key,
            format!("expected values in {lo} to {hi} {unit}, found [{a}, {b}]"),
        );
    } else if a > b {
        c.push(
            key,
            format!("expected [lo, hi] with lo <= hi, found [{a}, {b}]"),
        );
    }
    (a, b)
}

/// A campaign window \[t0, t1\] \[s\] under `prefix` (no run length to fit in: flights have theirs).
fn window(c: &mut Checks, prefix: &str, t0: f64, t1: f64) {
    c.window(
        &format!("{prefix}.t-start-s"),
        &format!("{prefix}.t-end-s"),
        t0,
        t1,
        f64::INFINITY,
    );
}

/// 64-bit FNV-1a of a byte string (the campaign fingerprint; not cryptographic).
pub fn fnv1a(parts: &[&[u8]]) -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for p in parts {
        for b in p.iter().chain(&[0xff]) {
            h ^= u64::from(*b);
            h = h.wrapping_mul(0x0000_0100_0000_01b3);
        }
    }
    h
}

/// The campaign file at `path` is invalid with these problems.
fn invalid_file(path: &Path, problems: Vec<Problem>) -> LoadError {
    LoadError::Invalid {
        path: path.to_path_buf(),
        problems,
    }
}

/// `set`: no key overridden twice (the second would silently replace the first).
fn set_once(c: &mut Checks, set: &[String]) {
    for (j, o) in set.iter().enumerate() {
        let key = |o: &str| o.split_once('=').map(|(k, _)| k.trim().to_string());
        if let Some(k) = key(o) {
            if set[..j]
                .iter()
                .any(|p| key(p).as_deref() == Some(k.as_str()))
            {
                c.push("set", format!("sets `{k}` twice (entry {j}: `{o}`)"));
            }
        }
    }
}

impl CoefficientsFile {
    /// `[coefficients]`: the window and each half-width 0 ≤ Δ < 1, each group's factor appended
    /// to `parameters`; the window \[s\].
    fn check(&self, c: &mut Checks, parameters: &mut Vec<Parameter>) -> (f64, f64) {
        let k = self;
        window(c, "coefficients", k.t_start_s, k.t_end_s);
        for (name, delta) in [
            ("lift", k.lift),
            ("drag", k.drag),
            ("thrust", k.thrust),
            ("moment", k.moment),
        ] {
            if !(delta.is_finite() && (0.0..1.0).contains(&delta)) {
                c.push(
                    &format!("coefficients.{name}"),
                    format!("expected a half-width 0 <= delta < 1, found {delta}"),
                );
            }
            parameters.push(Parameter {
                column: format!("k_{name}"),
                lo: 1.0 - delta,
                hi: 1.0 + delta,
                target: Target::Coefficient(name),
            });
        }
        (k.t_start_s, k.t_end_s)
    }
}

impl InitialFile {
    /// `[initial]`: each offset's range within its limit, appended to `parameters`.
    fn check(&self, c: &mut Checks, parameters: &mut Vec<Parameter>) {
        let i = self;
        for (key, column, r, lim, unit) in [
            (
                "velocity-offset-ft-s",
                "dv0_ft_s",
                &i.velocity_offset_ft_s,
                1000.0,
                "ft/s",
            ),
            (
                "altitude-offset-ft",
                "dh0_ft",
                &i.altitude_offset_ft,
                10000.0,
                "ft",
            ),
            (
                "alpha-offset-deg",
                "dalpha0_deg",
                &i.alpha_offset_deg,
                10.0,
                "deg",
            ),
            (
                "gamma-offset-deg",
                "dgamma0_deg",
                &i.gamma_offset_deg,
                10.0,
                "deg",
            ),
        ] {
            let (lo, hi) = range(c, &format!("initial.{key}"), r, -lim, lim, unit);
            parameters.push(Parameter {
                column: column.into(),
                lo,
                hi,
                target: Target::Key(format!("initial.{key}")),
            });
        }
    }
}

impl DisturbanceFile {
    /// `disturbance[n]`: its channel, window and ranges, the sampled fields appended to
    /// `parameters`; its fixed part.
    fn check(&self, c: &mut Checks, n: usize, parameters: &mut Vec<Parameter>) -> DisturbanceSpec {
        let d = self;
        let key = |k: &str| format!("disturbance[{n}].{k}");
        if !matches!(d.channel.as_str(), "v" | "gamma" | "q") {
            c.push(
                &key("channel"),
                format!("expected one of v, gamma, q, found `{}`", d.channel),
            );
        }
        window(c, &format!("disturbance[{n}]"), d.t_start_s, d.t_end_s);
        let (alo, ahi) = range(
            c,
            &key("amplitude"),
            &d.amplitude,
            -1e3,
            1e3,
            "(channel unit)",
        );
        let (wlo, whi) = range(c, &key("omega-rad-s"), &d.omega_rad_s, 0.0, 1e3, "rad/s");
        let (plo, phi) = range(c, &key("phase-rad"), &d.phase_rad, -100.0, 100.0, "rad");
        for (field, col, lo, hi) in [
            ("amplitude", "amplitude", alo, ahi),
            ("omega-rad-s", "omega_rad_s", wlo, whi),
            ("phase-rad", "phase_rad", plo, phi),
        ] {
            parameters.push(Parameter {
                column: format!("dist{n}_{col}"),
                lo,
                hi,
                target: Target::Disturbance(n, field),
            });
        }
        DisturbanceSpec {
            channel: d.channel.clone(),
            t_start: d.t_start_s,
            t_end: d.t_end_s,
        }
    }
}

impl NoiseFile {
    /// `[noise]`: each σ's range in [0, 1e4], appended to `parameters`.
    fn check(&self, c: &mut Checks, parameters: &mut Vec<Parameter>) {
        let nz = self;
        for (key, column, r, unit) in [
            ("v-ft-s", "noise_v_ft_s", &nz.v_ft_s, "ft/s"),
            ("gamma-deg", "noise_gamma_deg", &nz.gamma_deg, "deg"),
            ("h-ft", "noise_h_ft", &nz.h_ft, "ft"),
            ("alpha-deg", "noise_alpha_deg", &nz.alpha_deg, "deg"),
            ("q-deg-s", "noise_q_deg_s", &nz.q_deg_s, "deg/s"),
        ] {
            let (lo, hi) = range(c, &format!("noise.{key}"), r, 0.0, 1e4, unit);
            parameters.push(Parameter {
                column: column.into(),
                lo,
                hi,
                target: Target::Key(format!("noise.{key}")),
            });
        }
    }
}

/// The base scenario `scenario` of the campaign file `path` (text `text`): its path and text (a
/// problem at `scenario` when it cannot be read).
fn read_base_scenario(
    text: &str,
    path: &Path,
    scenario: &str,
) -> Result<(PathBuf, String), CampaignError> {
    let base = path.parent().unwrap_or(Path::new("."));
    let scenario_path = base.join(scenario);
    let scenario_text = match hsv_scenario::parse::read_input_text(&scenario_path) {
        Ok(t) => t,
        Err(LoadError::Io { source, .. }) => {
            return Err(invalid_file(
                path,
                vec![Problem {
                    key: "scenario".into(),
                    location: locate_key(text, "scenario"),
                    message: format!("cannot read {}: {source}", scenario_path.display()),
                    structural: false,
                }],
            )
            .into());
        }
        Err(e) => return Err(e.into()),
    };
    Ok((scenario_path, scenario_text))
}

/// The base scenario's document with the campaign's overrides applied (a problem at `set` of the
/// campaign file `path`, text `text`, when they cannot be).
fn base_document(
    text: &str,
    path: &Path,
    scenario_path: &Path,
    scenario_text: &str,
    base_overrides: &[String],
) -> Result<toml::Table, CampaignError> {
    let mut doc: toml::Table = toml::from_str(scenario_text).map_err(|e| LoadError::Invalid {
        path: scenario_path.to_path_buf(),
        problems: vec![toml_problem(scenario_text, &e)],
    })?;
    apply_overrides(&mut doc, base_overrides).map_err(|m| {
        invalid_file(
            path,
            vec![Problem {
                key: "set".into(),
                location: locate_key(text, "set"),
                message: m,
                structural: true,
            }],
        )
    })?;
    Ok(doc)
}

impl Campaign {
    /// Loads and validates a campaign file; `extra_overrides` (the command line's `--set`) apply to
    /// the base scenario after the file's `set`.
    pub fn load(path: &Path, extra_overrides: &[String]) -> Result<Campaign, CampaignError> {
        let text = hsv_scenario::parse::read_input_text(path)?;
        Self::parse(&text, path, extra_overrides)
    }

    /// Parses and validates campaign text (`path` locates the scenario and names the file).
    pub fn parse(
        text: &str,
        path: &Path,
        extra_overrides: &[String],
    ) -> Result<Campaign, CampaignError> {
        let invalid = |problems| invalid_file(path, problems);
        let f: CampaignFile =
            toml::from_str(text).map_err(|e| invalid(vec![toml_problem(text, &e)]))?;
        let mut c = Checks::new(Some(text), None);
        set_once(&mut c, &f.set);
        if let Some(name) = &f.name {
            // the re-run commands write to results/<name>-flight-<i>
            c.path_component("name", name);
        }
        let mut parameters = Vec::new();
        let mut coefficient_window = None;
        if let Some(k) = &f.coefficients {
            coefficient_window = Some(k.check(&mut c, &mut parameters));
        }
        if let Some(i) = &f.initial {
            i.check(&mut c, &mut parameters);
        }
        let mut disturbances = Vec::new();
        for (n, d) in f.disturbance.iter().enumerate() {
            disturbances.push(d.check(&mut c, n, &mut parameters));
        }
        if let Some(nz) = &f.noise {
            nz.check(&mut c, &mut parameters);
        }
        if !c.problems().is_empty() {
            return Err(invalid(c.take_problems()).into());
        }

        // the base scenario, with the campaign's overrides
        let (scenario_path, scenario_text) = read_base_scenario(text, path, &f.scenario)?;
        let mut base_overrides = f.set.clone();
        base_overrides.extend(extra_overrides.iter().cloned());
        parse_scenario(&scenario_text, &scenario_path, &base_overrides)?;
        let doc = base_document(text, path, &scenario_path, &scenario_text, &base_overrides)?;
        let array = |k: &str| {
            doc.get(k)
                .and_then(|v| v.as_array())
                .cloned()
                .unwrap_or_default()
        };
        let name = f.name.clone().unwrap_or_else(|| {
            path.file_stem()
                .map(|s| s.to_string_lossy().into_owned())
                .unwrap_or_else(|| "campaign".into())
        });
        let fingerprint = format!(
            "{:016x}",
            fnv1a(&[
                text.as_bytes(),
                scenario_text.as_bytes(),
                base_overrides.join("\n").as_bytes(),
            ])
        );
        let campaign = Campaign {
            name,
            path: path.to_path_buf(),
            scenario_path,
            scenario_text,
            base_overrides,
            extra_overrides: extra_overrides.to_vec(),
            seed: f.seed,
            coefficient_window,
            disturbances,
            parameters,
            base_uncertainty: array("uncertainty"),
            base_disturbance: array("disturbance"),
            fingerprint,
            text: text.to_string(),
        };
        campaign.check_sampled_keys()?;
        Ok(campaign)
    }

    /// Stops a campaign whose sampled keys the base scenario does not take (an unknown key, a
    /// wrong type: a structural problem of a flight's scenario), before any flight: flight 0 of
    /// the file's seed is parsed once. A flight whose sampled *values* the validation rejects is
    /// not an error: it is recorded as `invalid`.
    ///
    /// Flight 0 also shows the problems every flight shares: a value problem at a key the
    /// campaign does not sample (a coefficient window that starts after `run.t-final-s`, say), or
    /// a controller that cannot be built, makes every flight `invalid` for the same reason, so the
    /// campaign stops before its first flight ([`CampaignError::AlwaysInvalid`]).
    fn check_sampled_keys(&self) -> Result<(), CampaignError> {
        let probe = self.flight(self.seed, 0);
        let e = match parse_scenario(&self.scenario_text, &self.scenario_path, &probe.overrides) {
            Ok(settings) => {
                return match hsv_scenario::build_controller(&settings) {
                    Ok(_) => Ok(()),
                    Err(e) => Err(CampaignError::AlwaysInvalid(format!(
                        "{}: the controller cannot be built: {e}",
                        self.scenario_path.display()
                    ))),
                };
            }
            Err(e @ LoadError::Io { .. }) => return Err(e.into()),
            Err(e) => e,
        };
        let structural: Vec<Problem> = e
            .problems()
            .iter()
            .filter(|p| p.structural)
            .cloned()
            .collect();
        if !structural.is_empty() {
            return Err(LoadError::Invalid {
                path: self.scenario_path.clone(),
                problems: structural,
            }
            .into());
        }
        let sampled = self.sampled_keys();
        let (mut mine, mut scenario) = (Vec::new(), Vec::new());
        for p in e.problems() {
            if sampled.contains(&p.key) {
                continue;
            }
            // the campaign's scalars and windows are the campaign file's keys
            match self.campaign_key(&p.key) {
                Some(key) => {
                    // the campaign wrote it into an override of the flight's scenario
                    let mut message = p.message.clone();
                    if let Some(i) = message.rfind(" (from --set ") {
                        message.truncate(i);
                    }
                    mine.push(Problem {
                        location: locate_key(&self.text, &key),
                        key,
                        message,
                        structural: false,
                    })
                }
                None => scenario.push(p.clone()),
            }
        }
        let mut blocks = Vec::new();
        if !mine.is_empty() {
            blocks.push(
                LoadError::Invalid {
                    path: self.path.clone(),
                    problems: mine,
                }
                .to_string(),
            );
        }
        if !scenario.is_empty() {
            blocks.push(
                LoadError::Invalid {
                    path: self.scenario_path.clone(),
                    problems: scenario,
                }
                .to_string(),
            );
        }
        if blocks.is_empty() {
            Ok(())
        } else {
            Err(CampaignError::AlwaysInvalid(blocks.join("\n")))
        }
    }

    /// The scenario keys whose values the campaign samples from a range lo < hi (a problem at one
    /// of them may be a draw's; a problem anywhere else, a fixed value's included, is every
    /// flight's).
    fn sampled_keys(&self) -> Vec<String> {
        let u = self.base_uncertainty.len();
        let d = self.base_disturbance.len();
        self.parameters
            .iter()
            .filter(|p| p.hi > p.lo)
            .map(|p| match &p.target {
                Target::Key(k) => k.clone(),
                Target::Coefficient(name) => format!("uncertainty[{u}].{name}"),
                Target::Disturbance(n, field) => format!("disturbance[{}].{field}", d + n),
            })
            .collect()
    }

    /// The campaign file's key of a flight-scenario key the campaign writes (its scalars, the
    /// sampled windows' times), if it is one.
    fn campaign_key(&self, key: &str) -> Option<String> {
        let u = self.base_uncertainty.len();
        let d = self.base_disturbance.len();
        // a scalar the campaign sets has the same key in the campaign file
        if self
            .parameters
            .iter()
            .any(|p| matches!(&p.target, Target::Key(k) if k == key))
        {
            return Some(key.to_string());
        }
        let (table, field) = key.rsplit_once('.')?;
        if !matches!(field, "t-start-s" | "t-end-s") {
            return None;
        }
        if self.coefficient_window.is_some() && table == format!("uncertainty[{u}]") {
            return Some(format!("coefficients.{field}"));
        }
        (0..self.disturbances.len())
            .find(|n| table == format!("disturbance[{}]", d + n))
            .map(|n| format!("disturbance[{n}].{field}"))
    }
}
