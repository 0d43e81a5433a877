//! Figures of Monte Carlo campaigns (`hsv-campaign`, `docs/campaigns.md`): the distribution of the
//! RMSE figures of spec `fahv-model.md` §6.1 (e_V \[ft/s\], e_h \[ft\]) over the successful flights of
//! each method, as histograms (step outlines on common bins, one per method) and box plots
//! (box p25–p75, median bar, whiskers p5–p95, a tick at the max).
//!
//! The figure model has lines only, so boxes are drawn as closed polylines, one series per method
//! (NaN breaks the line between a box's parts), on a categorical x axis that names the methods.

use crate::{Figure, Panel, ReportError, Series};

/// One method's sample: its label and the values of one figure (non-finite values are ignored).
pub type Sample<'a> = (&'a str, &'a [f64]);

const FIGURE: &str = "campaign-rmse";

fn sorted_finite(v: &[f64]) -> Vec<f64> {
    let mut s: Vec<f64> = v.iter().copied().filter(|x| x.is_finite()).collect();
    s.sort_by(f64::total_cmp);
    s
}

/// Linear-interpolated quantile (Hyndman–Fan type 7) of sorted values.
fn q(sorted: &[f64], p: f64) -> f64 {
    let h = (sorted.len() - 1) as f64 * p;
    let (lo, hi) = (h.floor() as usize, h.ceil() as usize);
    sorted[lo] + (h - lo as f64) * (sorted[hi] - sorted[lo])
}

/// Histogram outlines of every method on `bins` common bins spanning all values.
pub fn histogram_panel(
    title: &str,
    x_label: &str,
    samples: &[Sample<'_>],
    bins: usize,
) -> Result<Panel, ReportError> {
    let all: Vec<Vec<f64>> = samples.iter().map(|(_, v)| sorted_finite(v)).collect();
    let lo = all
        .iter()
        .filter_map(|v| v.first())
        .copied()
        .fold(f64::INFINITY, f64::min);
    let hi = all
        .iter()
        .filter_map(|v| v.last())
        .copied()
        .fold(f64::NEG_INFINITY, f64::max);
    if !lo.is_finite() || bins == 0 {
        return Err(ReportError::InvalidFigure {
            figure: FIGURE.into(),
            message: format!("`{title}`: no finite value in any sample (or 0 bins)"),
        });
    }
    let width = if hi > lo {
        (hi - lo) / bins as f64
    } else {
        1.0
    };
    let mut panel = Panel::new(title, x_label, "flights");
    for ((label, _), v) in samples.iter().zip(&all) {
        let mut counts = vec![0usize; bins];
        for x in v {
            let b = (((x - lo) / width) as usize).min(bins - 1);
            counts[b] += 1;
        }
        let (mut xs, mut ys) = (vec![lo], vec![0.0]);
        for (b, c) in counts.iter().enumerate() {
            let x0 = lo + b as f64 * width;
            xs.extend([x0, x0 + width]);
            ys.extend([*c as f64, *c as f64]);
        }
        xs.push(lo + bins as f64 * width);
        ys.push(0.0);
        panel = panel.with_series(Series::new(format!("{label} (n = {})", v.len()), xs, ys));
    }
    Ok(panel)
}

/// Box plots of every method at x = 1, 2, … (box p25–p75, median, whiskers p5–p95, max tick),
/// each labelled with its method's name on a categorical x axis ([`Panel::x_categories`]).
pub fn box_panel(title: &str, y_label: &str, samples: &[Sample<'_>]) -> Result<Panel, ReportError> {
    let mut panel = Panel::new(title, "method", y_label)
        .with_x_categories(samples.iter().map(|(label, _)| *label));
    for (k, (label, v)) in samples.iter().enumerate() {
        let s = sorted_finite(v);
        if s.is_empty() {
            return Err(ReportError::InvalidFigure {
                figure: FIGURE.into(),
                message: format!("`{title}`: method `{label}` has no finite value"),
            });
        }
        let x = (k + 1) as f64;
        let (p5, p25, p50, p75, p95, max) = (
            q(&s, 0.05),
            q(&s, 0.25),
            q(&s, 0.5),
            q(&s, 0.75),
            q(&s, 0.95),
            s[s.len() - 1],
        );
        let (l, r) = (x - 0.25, x + 0.25);
        let n = f64::NAN;
        let xs = vec![
            l,
            r,
            r,
            l,
            l,
            n, // box
            l,
            r,
            n, // median
            x,
            x,
            n,
            x,
            x,
            n, // whiskers
            x - 0.1,
            x + 0.1,
            n,
            x - 0.1,
            x + 0.1,
            n, // whisker caps
            x - 0.05,
            x + 0.05, // max tick
        ];
        let ys = vec![
            p25, p25, p75, p75, p25, n, p50, p50, n, p75, p95, n, p25, p5, n, p95, p95, n, p5, p5,
            n, max, max,
        ];
        panel = panel.with_series(Series::new(*label, xs, ys));
    }
    Ok(panel)
}

/// The campaign figure: histograms and box plots of RMSE e_V \[ft/s\] and RMSE e_h \[ft\] per method.
/// `e_v` and `e_h` list the same methods in the same order.
pub fn rmse_distributions(
    title: &str,
    e_v: &[Sample<'_>],
    e_h: &[Sample<'_>],
) -> Result<Figure, ReportError> {
    if e_v.is_empty() {
        return Err(ReportError::NoRuns { figure: FIGURE });
    }
    Ok(Figure::new(title, 2)
        .with_panel(histogram_panel("RMSE of e_V", "RMSE e_V [ft/s]", e_v, 30)?)
        .with_panel(histogram_panel("RMSE of e_h", "RMSE e_h [ft]", e_h, 30)?)
        .with_panel(box_panel("RMSE of e_V", "RMSE e_V [ft/s]", e_v)?)
        .with_panel(box_panel("RMSE of e_h", "RMSE e_h [ft]", e_h)?))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn histograms_count_every_value_and_boxes_sit_on_the_quantiles() {
        let a: Vec<f64> = (0..100).map(|i| i as f64).collect();
        let b = [5.0, 6.0, f64::NAN];
        let p = histogram_panel("h", "x", &[("a", &a), ("b", &b)], 10).unwrap();
        // area under each outline = number of finite values × bin width
        let width = 99.0 / 10.0;
        for (s, n) in p.series.iter().zip([100.0, 2.0]) {
            let total: f64 = s.y.iter().skip(1).step_by(2).sum::<f64>();
            assert!((total - n).abs() < 1e-9, "{}: {total}", s.label);
            assert!(s.x.windows(2).all(|w| w[1] >= w[0] - 1e-9 * width));
        }
        let bp = box_panel("b", "y", &[("a", &a)]).unwrap();
        let y = &bp.series[0].y;
        assert!((y[0] - 24.75).abs() < 1e-9 && (y[2] - 74.25).abs() < 1e-9);
        assert!((y[6] - 49.5).abs() < 1e-9);
        assert!((y[10] - 94.05).abs() < 1e-9 && (y[21] - 99.0).abs() < 1e-9);
        assert!(box_panel("b", "y", &[("nan", &[f64::NAN])]).is_err());
        assert!(rmse_distributions("t", &[], &[]).is_err());
    }
}
