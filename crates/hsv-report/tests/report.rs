//! End-to-end tests: CSV traces in, figures out.

use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::Instant;

use approx::assert_relative_eq;
use hsv_report::{Figure, Panel, ReportError, Series, Table, figures, render};

/// A fresh, empty directory under the system temp dir, removed when dropped.
struct TempDir(PathBuf);

impl TempDir {
    fn new(tag: &str) -> Self {
        static COUNTER: AtomicUsize = AtomicUsize::new(0);
        let n = COUNTER.fetch_add(1, Ordering::Relaxed);
        let dir =
            std::env::temp_dir().join(format!("hsv-report-test-{}-{tag}-{n}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).expect("create temp dir");
        Self(dir)
    }
    fn path(&self) -> &Path {
        &self.0
    }
}

impl Drop for TempDir {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
    }
}

fn write(dir: &TempDir, name: &str, text: &str) -> PathBuf {
    let p = dir.path().join(name);
    std::fs::write(&p, text).expect("write test file");
    p
}

fn same(a: &[f64], b: &[f64]) -> bool {
    a.len() == b.len()
        && a.iter()
            .zip(b)
            .all(|(x, y)| x.to_bits() == y.to_bits() || (x.is_nan() && y.is_nan()))
}

#[test]
fn csv_round_trip_is_exact() {
    let dir = TempDir::new("roundtrip");
    let t = Table::from_columns(
        ["t", "v", "gamma"],
        vec![
            vec![0.0, 0.01, 0.02],
            vec![7846.4, f64::NAN, 1.0 / 3.0],
            vec![-1e-300, f64::INFINITY, 0.1 + 0.2],
        ],
    )
    .unwrap();
    let p = dir.path().join("run.csv");
    t.write_csv(&p).unwrap();
    let r = Table::read_csv(&p).unwrap();
    assert_eq!(r.names(), t.names());
    assert_eq!(r.n_rows(), 3);
    assert_eq!(r.n_columns(), 3);
    for name in t.names() {
        assert!(
            same(r.column(name).unwrap(), t.column(name).unwrap()),
            "{name}"
        );
    }
    assert_eq!(r.origin(), p.display().to_string());
}

#[test]
fn reads_headers_with_spaces_and_nan_cells() {
    let dir = TempDir::new("nan");
    let p = write(&dir, "a.csv", "t, v ,h\n0, 1, NaN\n1,nan,2.5e3\n");
    let t = Table::read_csv(&p).unwrap();
    assert!(t.has_column("v"));
    let v = t.column("v").unwrap();
    assert_relative_eq!(v[0], 1.0);
    assert!(v[1].is_nan());
    assert!(t.column("h").unwrap()[0].is_nan());
    assert_relative_eq!(t.column("h").unwrap()[1], 2500.0);
}

#[test]
fn missing_column_names_the_column_and_the_file() {
    let dir = TempDir::new("missing");
    let p = write(&dir, "run.csv", "t,v\n0,1\n");
    let t = Table::read_csv(&p).unwrap();
    let err = t.column("v_ref").unwrap_err();
    assert!(matches!(err, ReportError::MissingColumn { .. }));
    let msg = err.to_string();
    assert!(msg.contains("`v_ref`"), "{msg}");
    assert!(msg.contains(&p.display().to_string()), "{msg}");
    // builders report it too, instead of panicking
    let err = figures::velocity_tracking(&[("A", &t)]).unwrap_err();
    assert!(err.to_string().contains("run.csv"), "{err}");
}

#[test]
fn non_numeric_cell_names_file_line_and_column() {
    let dir = TempDir::new("nonnum");
    let p = write(&dir, "bad.csv", "t,v,h\n0,1,2\n0.01,1.5,x2\n");
    let err = Table::read_csv(&p).unwrap_err();
    match &err {
        ReportError::NonNumeric {
            line,
            column,
            column_index,
            value,
            ..
        } => {
            assert_eq!(*line, 3);
            assert_eq!(column, "h");
            assert_eq!(*column_index, 3);
            assert_eq!(value, "x2");
        }
        other => panic!("unexpected error {other:?}"),
    }
    let msg = err.to_string();
    assert!(
        msg.contains("bad.csv") && msg.contains("line 3") && msg.contains("`h`"),
        "{msg}"
    );
}

#[test]
fn malformed_files_are_errors() {
    let dir = TempDir::new("malformed");
    let ragged = write(&dir, "ragged.csv", "t,v\n0,1\n1,2,3\n");
    match Table::read_csv(&ragged).unwrap_err() {
        ReportError::Csv { line, .. } => assert_eq!(line, 3),
        other => panic!("unexpected error {other:?}"),
    }
    let empty = write(&dir, "empty.csv", "");
    assert!(matches!(
        Table::read_csv(&empty),
        Err(ReportError::NoHeader { .. })
    ));
    let empty_cell = write(&dir, "cell.csv", "t,v\n0,\n");
    assert!(matches!(
        Table::read_csv(&empty_cell),
        Err(ReportError::NonNumeric { line: 2, .. })
    ));
    let dup = write(&dir, "dup.csv", "t,v,v\n0,1,2\n");
    assert!(matches!(
        Table::read_csv(&dup),
        Err(ReportError::DuplicateColumn { .. })
    ));
    let absent = dir.path().join("absent.csv");
    let err = Table::read_csv(&absent).unwrap_err();
    assert!(matches!(err, ReportError::Io { .. }));
    assert!(err.to_string().contains("absent.csv"));
    // a header-only file is an empty table, not an error
    let header = write(&dir, "header.csv", "t,v\n");
    assert_eq!(Table::read_csv(&header).unwrap().n_rows(), 0);
}

#[test]
fn from_columns_checks_shapes() {
    assert!(matches!(
        Table::from_columns(["a", "b"], vec![vec![1.0]]),
        Err(ReportError::LengthMismatch { .. })
    ));
    assert!(matches!(
        Table::from_columns(["a", "b"], vec![vec![1.0], vec![1.0, 2.0]]),
        Err(ReportError::LengthMismatch { .. })
    ));
    assert!(matches!(
        Table::from_columns(["a", "a"], vec![vec![1.0], vec![2.0]]),
        Err(ReportError::DuplicateColumn { .. })
    ));
    let t = Table::from_columns(Vec::<String>::new(), vec![]).unwrap();
    assert_eq!(t.n_rows(), 0);
}

/// Decodes a PNG and returns (width, height, RGB pixels).
fn decode(path: &Path) -> (u32, u32, Vec<[u8; 3]>) {
    let img = image::open(path).expect("decode png").to_rgb8();
    let (w, h) = img.dimensions();
    (w, h, img.pixels().map(|p| p.0).collect())
}

#[test]
fn renders_long_series_to_svg_and_png_with_text() {
    let n = 60_000;
    let t: Vec<f64> = (0..n).map(|i| i as f64 * 0.01).collect();
    let wave = |f: f64, a: f64| -> Vec<f64> {
        t.iter()
            .map(|&s| a * (f * s).sin() + 0.01 * (37.0 * s).sin())
            .collect()
    };
    let mut spiky = wave(0.2, 1.0);
    spiky[30_000] = 25.0; // a one-sample peak must still set the axis range
    let fig = Figure::new("Sixty thousand points", 1)
        .with_panel(
            Panel::new("Top", "t [s]", "V [ft/s]")
                .with_series(Series::new("a", t.clone(), wave(0.05, 100.0)))
                .with_series(Series::new("b", t.clone(), wave(0.07, 80.0)))
                .with_series(Series::new("c", t.clone(), wave(0.11, 60.0))),
        )
        .with_panel(
            Panel::new("Bottom", "t [s]", "e_V [ft/s]")
                .with_series(Series::new("spiky", t.clone(), spiky))
                .with_series(Series::new("d", t.clone(), wave(0.3, 2.0))),
        );
    let dir = TempDir::new("render");
    let start = Instant::now();
    let [svg, png] = render(&fig, &dir.path().join("figs").join("long")).unwrap();
    eprintln!(
        "rendered 5 × 60 000 points (SVG + PNG) in {:.0} ms",
        start.elapsed().as_secs_f64() * 1e3
    );
    assert!(svg.ends_with("long.svg") && png.ends_with("long.png"));
    let svg_text = std::fs::read_to_string(&svg).unwrap();
    assert!(svg_text.contains("Sixty thousand points"));
    assert!(svg_text.contains("e_V [ft/s]"));

    let bytes = std::fs::metadata(&png).unwrap().len();
    assert!(bytes > 20_000, "png is only {bytes} bytes");
    let (w, h, px) = decode(&png);
    assert_eq!((w, h), hsv_report::figure_size(&fig));
    assert_eq!(w, 1200);
    assert!((800..=900).contains(&h), "height {h}");
    // the title band holds dark, anti-aliased glyph pixels: text rendered without system fonts
    let band = &px[..(w * 40) as usize];
    let dark = band.iter().filter(|p| p.iter().all(|&c| c < 80)).count();
    let grey = band
        .iter()
        .filter(|p| p.iter().all(|&c| (80..200).contains(&c)))
        .count();
    assert!(
        dark > 100 && grey > 50,
        "title pixels: {dark} dark, {grey} grey"
    );
    // several palette colours appear
    let blue = px.iter().filter(|p| **p == [0, 114, 178]).count();
    let vermillion = px.iter().filter(|p| **p == [213, 94, 0]).count();
    assert!(
        blue > 500 && vermillion > 500,
        "{blue} blue, {vermillion} vermillion"
    );
}

#[test]
fn render_survives_degenerate_data() {
    let fig = Figure::new("", 3)
        .with_panel(Panel::new("empty", "x", "y"))
        .with_panel(Panel::new("all nan", "x", "y").with_series(Series::new(
            "n",
            vec![f64::NAN; 3],
            vec![1.0, 2.0, 3.0],
        )))
        .with_panel(
            Panel::new("constant with gaps", "x", "y")
                .with_series(Series::new(
                    "c",
                    vec![0.0, 1.0, 2.0, 3.0],
                    vec![85000.0, f64::NAN, 85000.0, 85000.0],
                ))
                .with_series(Series::new("", vec![1.5], vec![85000.0])),
        )
        .with_panel(Panel::new("tiny", "x", "y").with_series(Series::new(
            "tiny",
            vec![0.0, 1.0, 2.0],
            vec![0.0, 3e-9, -2e-9],
        )));
    let dir = TempDir::new("degenerate");
    let [svg, png] = render(&fig, &dir.path().join("deg")).unwrap();
    assert!(svg.exists() && png.exists());
    let (w, h, _) = decode(&png);
    assert_eq!((w, h), (1800, 800));
    let extreme = Figure::new("extremes", 2)
        .with_panel(Panel::new("huge", "x", "y").with_series(Series::new(
            "h",
            vec![0.0, 1.0],
            vec![1e300, -1e300],
        )))
        .with_panel(Panel::new("subnormal", "x", "y").with_series(Series::new(
            "s",
            vec![1e-310, 2e-310],
            vec![1e-310, 3e-310],
        )))
        .with_panel(Panel::new("max", "x", "y").with_series(Series::new(
            "m",
            vec![-f64::MAX, f64::MAX],
            vec![f64::MAX, -f64::MAX],
        )));
    render(&extreme, &dir.path().join("extreme")).unwrap();
}

#[test]
fn render_rejects_bad_figures() {
    let dir = TempDir::new("bad");
    let stem = dir.path().join("bad");
    assert!(matches!(
        render(&Figure::new("nothing", 1), &stem),
        Err(ReportError::InvalidFigure { .. })
    ));
    let fig = Figure::new("mismatch", 1).with_panel(
        Panel::new("p", "x", "y").with_series(Series::new("s", vec![0.0, 1.0], vec![0.0])),
    );
    assert!(matches!(
        render(&fig, &stem),
        Err(ReportError::LengthMismatch { .. })
    ));
    let mut huge = Figure::new("too many panels", 1);
    huge.panels = vec![Panel::new("p", "x", "y"); 100];
    assert!(matches!(
        render(&huge, &stem),
        Err(ReportError::InvalidFigure { .. })
    ));
    assert!(!stem.with_extension("png").exists());
}

/// A full synthetic trace in the runner's column layout, written to and read back from CSV.
fn synthetic_trace(dir: &TempDir, name: &str, scale: f64) -> Table {
    let channels = ["v", "h", "gamma", "alpha", "q"];
    let mut names: Vec<String> = [
        "t",
        "v",
        "gamma",
        "h",
        "alpha",
        "q",
        "v_ref",
        "v_ref_dot",
        "h_ref",
        "h_ref_dot",
        "phi_cmd",
        "delta_e_cmd",
        "phi",
        "delta_e",
        "d_true_v",
        "d_true_gamma",
        "d_true_alpha",
        "d_true_q",
    ]
    .iter()
    .map(|s| s.to_string())
    .collect();
    for c in channels {
        for p in ["{}_cmd", "{}_cmd_dot", "e_{}", "s_{}", "dhat_{}"] {
            names.push(p.replace("{}", c));
        }
    }
    let n = 2001;
    let cols: Vec<Vec<f64>> = names
        .iter()
        .enumerate()
        .map(|(j, name)| {
            (0..n)
                .map(|i| {
                    let t = i as f64 * 0.3;
                    match name.as_str() {
                        "t" => t,
                        "v" | "v_ref" => 7846.4 + 973.6 * (1.0 - (-t / 60.0).exp()),
                        "h" | "h_ref" => 85000.0 + 1000.0 * (1.0 - (-t / 60.0).exp()),
                        "phi" => 0.27,
                        "delta_e" => 12.3_f64.to_radians(),
                        _ => scale * (0.01 * (j + 1) as f64 * t).sin() * (-t / 100.0).exp(),
                    }
                })
                .collect()
        })
        .collect();
    let t = Table::from_columns(names, cols).unwrap();
    let p = dir.path().join(name);
    t.write_csv(&p).unwrap();
    Table::read_csv(&p).unwrap()
}

#[test]
fn figure_builders_on_synthetic_runs_render() {
    let dir = TempDir::new("builders");
    let a = synthetic_trace(&dir, "a.csv", 1.0);
    let b = synthetic_trace(&dir, "b.csv", 2.0);
    let runs = [("SMPC+ELM", &a), ("SMPC", &b)];
    let figs = [
        figures::velocity_tracking(&runs).unwrap(),
        figures::altitude_tracking(&runs).unwrap(),
        figures::sliding_surfaces(&runs).unwrap(),
        figures::inputs(&runs).unwrap(),
        figures::disturbance_estimates(&runs).unwrap(),
    ];
    let panels: Vec<usize> = figs.iter().map(|f| f.panels.len()).collect();
    assert_eq!(panels, [2, 2, 5, 2, 4]);
    // δe is shown in degrees
    assert_relative_eq!(figs[3].panels[1].series[0].y[0], 12.3, epsilon = 1e-9);
    for (i, fig) in figs.iter().enumerate() {
        let [svg, png] = render(fig, &dir.path().join(format!("fig{i}"))).unwrap();
        assert!(svg.exists() && png.exists());
    }
    // a run missing one column fails that builder only
    let partial = Table::from_columns(
        ["t", "phi", "delta_e"],
        vec![vec![0.0, 1.0], vec![0.2, 0.3], vec![0.1, 0.1]],
    )
    .unwrap();
    assert!(figures::inputs(&[("p", &partial)]).is_ok());
    assert!(figures::inputs(&[("A", &a), ("p", &partial)]).is_ok());
    let err = figures::sliding_surfaces(&[("A", &a), ("p", &partial)]).unwrap_err();
    assert!(err.to_string().contains("`s_v`"), "{err}");
}

/// The `(x, y)` of every SVG `<text>` element whose content is `content` (blanks trimmed).
fn svg_text_positions(svg: &str, content: &str) -> Vec<(f64, f64)> {
    let attr = |tag: &str, name: &str| -> f64 {
        let key = format!(" {name}=\"");
        let start = tag.find(&key).expect("attribute") + key.len();
        let end = start + tag[start..].find('"').expect("closing quote");
        tag[start..end].parse().expect("numeric attribute")
    };
    svg.split("<text")
        .skip(1)
        .filter_map(|el| {
            let (tag, rest) = el.split_once('>')?;
            let text = rest.split_once("</text>")?.0.trim();
            (text == content).then(|| (attr(tag, "x"), attr(tag, "y")))
        })
        .collect()
}

#[test]
fn campaign_box_plots_name_each_method_on_the_x_axis() {
    let methods = ["case2-smpc-elm", "case2-smpc-eso", "SMPC+NDO"];
    let values: Vec<Vec<f64>> = (0..methods.len())
        .map(|k| {
            (0..200)
                .map(|i| (k + 1) as f64 * (1.0 + 0.01 * i as f64))
                .collect()
        })
        .collect();
    let samples: Vec<(&str, &[f64])> = methods
        .iter()
        .zip(&values)
        .map(|(m, v)| (*m, v.as_slice()))
        .collect();
    let fig = hsv_report::campaign::rmse_distributions("campaign", &samples, &samples).unwrap();
    for panel in &fig.panels[2..] {
        assert_eq!(panel.x_categories, methods);
        assert_eq!(panel.x_label, "method");
    }
    let dir = TempDir::new("campaign");
    let [svg, png] = render(&fig, &dir.path().join("rmse")).unwrap();
    assert!(png.exists());
    let svg = std::fs::read_to_string(&svg).unwrap();
    assert!(
        !svg.contains("legend order"),
        "the numeric method axis is gone"
    );
    // each name labels its box once in each of the two box panels (the histograms' legends say
    // "name (n = 200)"), left to right in the order given, below the plot
    let positions: Vec<Vec<(f64, f64)>> = methods
        .iter()
        .map(|m| svg_text_positions(&svg, m))
        .collect();
    for (m, p) in methods.iter().zip(&positions) {
        assert_eq!(
            p.len(),
            2,
            "`{m}` is an x-axis label of both box panels: {p:?}"
        );
    }
    let (_, fig_h) = hsv_report::figure_size(&fig);
    for panel in 0..2 {
        let row: Vec<(f64, f64)> = positions.iter().map(|p| p[panel]).collect();
        assert!(
            row.windows(2).all(|w| w[0].0 < w[1].0),
            "left to right: {row:?}"
        );
        assert!(
            row.iter().all(|p| (p.1 - row[0].1).abs() < 1e-9),
            "one baseline: {row:?}"
        );
        assert!(
            row[0].1 > 0.85 * f64::from(fig_h),
            "below the bottom plots: {row:?}"
        );
    }
}
