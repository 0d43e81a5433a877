//! Atomic file writes and CSV formatting.

use std::fs;
use std::io::Write;
use std::path::{Component, Path, PathBuf};

use crate::cost::{CostWeights, MetricsSummary};
use crate::error::{Result, TuneError};
use crate::study::Evaluation;

/// Writes `contents` to a temporary file beside `path` and renames it into place, creating the
/// folder first: an interrupted write never leaves a half-written `path`.
pub(crate) fn write_atomic(path: &Path, contents: &[u8]) -> Result<()> {
    let dir = parent_dir(path);
    fs::create_dir_all(&dir).map_err(|e| TuneError::io(&dir, e))?;
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_else(|| "out".into());
    let tmp = dir.join(format!(".{name}.tmp-{}", std::process::id()));
    let result = (|| {
        let mut f = fs::File::create(&tmp)?;
        f.write_all(contents)?;
        f.sync_all()?;
        fs::rename(&tmp, path)
    })();
    if let Err(e) = result {
        let _ = fs::remove_file(&tmp);
        return Err(TuneError::io(path, e));
    }
    Ok(())
}

/// The folder of `path` (`.` for a bare file name).
pub(crate) fn parent_dir(path: &Path) -> PathBuf {
    match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
        _ => PathBuf::from("."),
    }
}

/// `to` relative to the folder `from` (both absolute and canonical), with `/` separators; `None`
/// when they share nothing below the root (other trees, other drives: an absolute path is clearer).
pub(crate) fn relative_path(from: &Path, to: &Path) -> Option<String> {
    let f: Vec<Component> = from.components().collect();
    let t: Vec<Component> = to.components().collect();
    let common = f.iter().zip(&t).take_while(|(a, b)| a == b).count();
    let root = f
        .iter()
        .take_while(|c| matches!(c, Component::Prefix(_) | Component::RootDir))
        .count();
    if common <= root {
        return None;
    }
    let mut parts: Vec<String> = vec!["..".into(); f.len() - common];
    parts.extend(
        t[common..]
            .iter()
            .map(|c| c.as_os_str().to_string_lossy().into_owned()),
    );
    Some(if parts.is_empty() {
        ".".into()
    } else {
        parts.join("/")
    })
}

/// A CSV field, quoted when it needs to be.
pub(crate) fn csv_field(s: &str) -> String {
    if s.contains([',', '"', '\n', '\r']) {
        format!("\"{}\"", s.replace('"', "\"\""))
    } else {
        s.to_string()
    }
}

/// The columns after the keys, for every record of evaluations (a search record adds `on_edge`
/// before `reason`).
pub(crate) const EVALUATION_COLUMNS: [&str; 23] = [
    "cost",
    "cost_velocity",
    "cost_altitude",
    "cost_saturation",
    "cost_delta_e_rate",
    "cost_phi_rate",
    "failed",
    "termination",
    "t_end_s",
    "feasible",
    "violations",
    "rmse_e_v_ft_s",
    "rmse_e_h_ft",
    "rms_s_h_ft",
    "max_abs_e_v_ft_s",
    "max_abs_e_h_ft",
    "phi_saturated_fraction",
    "delta_e_saturated_fraction",
    "rms_delta_e_rate_deg_s",
    "rms_phi_rate_per_s",
    "cost_name",
    "cost_definition",
    "reason",
];

/// The CSV text of evaluations: `index`, the keys, then [`EVALUATION_COLUMNS`]; with `on_edge`, a
/// column of that name (one text per row) before `reason`.
pub(crate) fn evaluations_csv(
    keys: &[String],
    rows: &[Evaluation],
    weights: &CostWeights,
    on_edge: Option<&dyn Fn(&Evaluation) -> String>,
) -> String {
    let mut s = String::from("index");
    for k in keys {
        s.push(',');
        s.push_str(&csv_field(k));
    }
    for c in EVALUATION_COLUMNS {
        if c == "reason" && on_edge.is_some() {
            s.push_str(",on_edge");
        }
        s.push(',');
        s.push_str(c);
    }
    let name = weights.name();
    let definition = csv_field(&weights.describe());
    s.push('\n');
    for e in rows {
        let m = e.outcome.metrics.unwrap_or(MetricsSummary {
            rmse_e_v_ft_s: f64::NAN,
            rmse_e_h_ft: f64::NAN,
            rms_s_h_ft: f64::NAN,
            max_abs_e_v_ft_s: f64::NAN,
            max_abs_e_h_ft: f64::NAN,
            phi_saturated_fraction: f64::NAN,
            delta_e_saturated_fraction: f64::NAN,
            rms_delta_e_rate_deg_s: f64::NAN,
            rms_phi_rate_per_s: f64::NAN,
        });
        let mut fields: Vec<String> = vec![e.index.to_string()];
        fields.extend(e.values.iter().map(|v| format!("{v:?}")));
        fields.extend(
            [
                e.cost.total,
                e.cost.velocity,
                e.cost.altitude,
                e.cost.saturation,
                e.cost.delta_e_rate,
                e.cost.phi_rate,
            ]
            .iter()
            .map(|v| format!("{v:?}")),
        );
        fields.push(e.cost.failed.to_string());
        fields.push(e.outcome.termination.clone());
        fields.push(format!("{:?}", e.outcome.t_end_s));
        fields.push(e.outcome.feasibility.label().to_string());
        fields.push(csv_field(&e.outcome.feasibility.violations()));
        fields.extend(
            [
                m.rmse_e_v_ft_s,
                m.rmse_e_h_ft,
                m.rms_s_h_ft,
                m.max_abs_e_v_ft_s,
                m.max_abs_e_h_ft,
                m.phi_saturated_fraction,
                m.delta_e_saturated_fraction,
                m.rms_delta_e_rate_deg_s,
                m.rms_phi_rate_per_s,
            ]
            .iter()
            .map(|v| format!("{v:?}")),
        );
        fields.push(name.to_string());
        fields.push(definition.clone());
        if let Some(f) = on_edge {
            fields.push(csv_field(&f(e)));
        }
        fields.push(csv_field(&e.outcome.reason));
        s.push_str(&fields.join(","));
        s.push('\n');
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn relative_paths() {
        let r = |a: &str, b: &str| relative_path(Path::new(a), Path::new(b)).unwrap();
        assert_eq!(
            r("/w/results/tune", "/w/vehicles/v.toml"),
            "../../vehicles/v.toml"
        );
        assert_eq!(r("/w/scenarios", "/w/scenarios/v.toml"), "v.toml");
        assert_eq!(r("/w", "/w"), ".");
        assert_eq!(
            relative_path(Path::new("/tmp/x"), Path::new("/w/v.toml")),
            None
        );
    }

    #[test]
    fn csv_quoting() {
        assert_eq!(csv_field("a b"), "a b");
        assert_eq!(csv_field("a, \"b\""), "\"a, \"\"b\"\"\"");
    }
}
