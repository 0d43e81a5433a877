//! Rendering a [`Figure`] to SVG and PNG with `plotters`.
//!
//! - **Font.** Text uses DejaVu Sans, embedded in the binary (`assets/DejaVuSans.ttf`, Bitstream
//!   Vera / Arev licence in `assets/DejaVuSans-LICENSE.txt`) and registered with plotters'
//!   `ab_glyph` font backend under the family name "sans-serif". The PNG therefore renders on a
//!   machine with no fonts installed; the SVG names "sans-serif" and lets the viewer choose.
//! - **Layout.** Panels fill a grid row by row ([`Figure::grid`]); each grid cell is
//!   [`PANEL_WIDTH`]`/columns` (at least 600 px) wide and [`PANEL_HEIGHT`] tall, plus a title band,
//!   so two stacked panels give a 1200 × 846 px image.
//! - **Style.** Colours follow the Okabe–Ito colour-blind-safe palette in series order, lines are
//!   1.5 px, the grid is light grey, a legend appears when a panel has more than one labelled
//!   series and is put in the corner with the least data.
//! - **Speed.** Each series is decimated to at most four points per pixel column (first, min, max,
//!   last of the column), which draws exactly what the full series would at that resolution —
//!   peaks included — so a 60 000-point trace costs about as much as a 4 000-point one.
//! - **Robustness.** Non-finite points (and magnitudes above 1e300) are skipped and break the
//!   line; axis ranges come from the drawn data only, padded by 5 % and widened when degenerate.
//!   Figures larger than [`MAX_PIXELS`] are refused.
//!
//! The PNG is drawn at twice its size and box-filtered down, which anti-aliases lines and text.

use std::path::{Path, PathBuf};
use std::sync::OnceLock;

use plotters::coord::Shift;
use plotters::coord::ranged1d::{DefaultFormatting, KeyPointHint, Ranged};
use plotters::coord::types::RangedCoordf64;
use plotters::prelude::*;
use plotters::style::FontStyle;

use crate::{Figure, Panel, ReportError};

/// The embedded font (DejaVu Sans 2.37).
static FONT_BYTES: &[u8] = include_bytes!("../assets/DejaVuSans.ttf");
/// The family name the embedded font is registered under.
const FAMILY: &str = "sans-serif";

/// The width of a one-column figure \[px\]; each grid column gets `PANEL_WIDTH / columns`, but at
/// least [`MIN_PANEL_WIDTH`].
pub const PANEL_WIDTH: u32 = 1200;
/// The narrowest a grid column gets \[px\].
pub const MIN_PANEL_WIDTH: u32 = 600;
/// The height of one grid row \[px\].
pub const PANEL_HEIGHT: u32 = 400;
/// The largest image drawn \[px\] (about 40 grid cells of 1200 × 400).
pub const MAX_PIXELS: u64 = 20_000_000;
/// Supersampling factor of the PNG (drawn at this multiple, then averaged down).
const SUPERSAMPLE: u32 = 2;

/// The Okabe–Ito palette (Okabe & Ito 2008), without yellow, which is unreadable on white.
const PALETTE: [RGBColor; 7] = [
    RGBColor(0, 114, 178),   // blue
    RGBColor(213, 94, 0),    // vermillion
    RGBColor(0, 158, 115),   // bluish green
    RGBColor(204, 121, 167), // reddish purple
    RGBColor(230, 159, 0),   // orange
    RGBColor(86, 180, 233),  // sky blue
    RGBColor(0, 0, 0),       // black
];

/// The colour of the `i`-th series of a panel as RGB (the palette repeats after seven).
pub fn series_color(i: usize) -> [u8; 3] {
    let RGBColor(r, g, b) = palette(i);
    [r, g, b]
}

fn palette(i: usize) -> RGBColor {
    PALETTE[i % PALETTE.len()]
}

/// Text sizes and line widths in logical pixels (multiplied by the supersampling factor).
struct Style {
    /// Device pixels per logical pixel.
    k: f64,
    /// Whether lines are drawn with the raster brush ([`draw_raster_segments`]).
    raster: bool,
}

impl Style {
    fn px(&self, v: f64) -> u32 {
        (v * self.k).round().max(1.0) as u32
    }
    fn font(&self, size: f64) -> TextStyle<'static> {
        TextStyle::from(FontDesc::new(
            FontFamily::Name(FAMILY),
            size * self.k,
            FontStyle::Normal,
        ))
    }
    fn font_color(&self, size: f64, color: &'static RGBColor) -> TextStyle<'static> {
        self.font(size).color(color)
    }
}

const TITLE_SIZE: f64 = 22.0;
const CAPTION_SIZE: f64 = 18.0;
const AXIS_DESC_SIZE: f64 = 16.0;
const TICK_SIZE: f64 = 14.0;
const LEGEND_SIZE: f64 = 14.0;
const LINE_WIDTH: f64 = 1.5;
const TEXT_COLOR: RGBColor = RGBColor(20, 20, 20);
const AXIS_COLOR: RGBColor = RGBColor(60, 60, 60);
const GRID_COLOR: RGBColor = RGBColor(225, 225, 225);
const LEGEND_BORDER: RGBColor = RGBColor(170, 170, 170);
/// The length of a legend's line sample \[logical px\].
const LEGEND_SAMPLE: f64 = 24.0;

/// Registers the embedded font once per process.
fn ensure_font() -> Result<(), ReportError> {
    static REGISTERED: OnceLock<bool> = OnceLock::new();
    let ok = *REGISTERED.get_or_init(|| {
        plotters::style::register_font(FAMILY, FontStyle::Normal, FONT_BYTES).is_ok()
    });
    if ok { Ok(()) } else { Err(ReportError::Font) }
}

/// Renders `fig` to `<stem>.svg` and `<stem>.png` and returns the two paths (SVG first).
///
/// The extensions are appended to `stem` (so `out/fig.v2` gives `out/fig.v2.svg`); a missing
/// parent directory is created. Errors if the figure has no panel, a series' `x` and `y` differ in
/// length, or a file cannot be written.
pub fn render(fig: &Figure, stem: &Path) -> Result<[PathBuf; 2], ReportError> {
    validate(fig)?;
    ensure_font()?;
    let svg = with_extension(stem, "svg");
    let png = with_extension(stem, "png");
    if let Some(dir) = stem.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir).map_err(|source| ReportError::Io {
            action: "create directory",
            path: dir.to_path_buf(),
            source,
        })?;
    }
    let (w, h) = figure_size(fig);

    {
        let root = SVGBackend::new(&svg, (w, h)).into_drawing_area();
        draw_figure(
            &root,
            fig,
            &Style {
                k: 1.0,
                raster: false,
            },
        )
        .map_err(|m| render_err(&svg, m))?;
        root.present()
            .map_err(|e| render_err(&svg, e.to_string()))?;
    }

    let (bw, bh) = (w * SUPERSAMPLE, h * SUPERSAMPLE);
    let mut big = vec![0u8; (bw as usize) * (bh as usize) * 3];
    {
        let root = BitMapBackend::with_buffer(&mut big, (bw, bh)).into_drawing_area();
        draw_figure(
            &root,
            fig,
            &Style {
                k: f64::from(SUPERSAMPLE),
                raster: true,
            },
        )
        .map_err(|m| render_err(&png, m))?;
        root.present()
            .map_err(|e| render_err(&png, e.to_string()))?;
    }
    let small = downsample(&big, bw as usize, bh as usize, SUPERSAMPLE as usize);
    {
        let mut backend = BitMapBackend::new(&png, (w, h));
        backend
            .blit_bitmap((0, 0), (w, h), &small)
            .map_err(|e| render_err(&png, e.to_string()))?;
        backend
            .present()
            .map_err(|e| render_err(&png, e.to_string()))?;
    }
    Ok([svg, png])
}

fn render_err(path: &Path, message: String) -> ReportError {
    ReportError::Render {
        path: path.to_path_buf(),
        message,
    }
}

fn with_extension(stem: &Path, ext: &str) -> PathBuf {
    let mut s = stem.as_os_str().to_owned();
    s.push(".");
    s.push(ext);
    PathBuf::from(s)
}

fn validate(fig: &Figure) -> Result<(), ReportError> {
    if fig.panels.is_empty() {
        return Err(ReportError::InvalidFigure {
            figure: fig.title.clone(),
            message: "no panels".to_string(),
        });
    }
    let (w, h) = figure_size(fig);
    if u64::from(w) * u64::from(h) > MAX_PIXELS {
        return Err(ReportError::InvalidFigure {
            figure: fig.title.clone(),
            message: format!(
                "{} panels in {} columns make a {w} × {h} px image, more than {MAX_PIXELS} px",
                fig.panels.len(),
                fig.grid().1
            ),
        });
    }
    for panel in &fig.panels {
        for s in &panel.series {
            if s.x.len() != s.y.len() {
                return Err(ReportError::LengthMismatch {
                    origin: format!("series `{}` of panel `{}`", s.label, panel.title),
                    name: "y".to_string(),
                    expected: s.x.len(),
                    found: s.y.len(),
                });
            }
        }
    }
    Ok(())
}

/// The image size \[px\] of a figure: grid cells plus the title band.
pub fn figure_size(fig: &Figure) -> (u32, u32) {
    let (rows, cols) = fig.grid();
    let cols = u32::try_from(cols).unwrap_or(u32::MAX);
    let rows = u32::try_from(rows).unwrap_or(u32::MAX);
    let cell_w = (PANEL_WIDTH / cols).max(MIN_PANEL_WIDTH);
    let title = if fig.title.is_empty() {
        0
    } else {
        title_band(1.0)
    };
    (
        cell_w.saturating_mul(cols),
        PANEL_HEIGHT.saturating_mul(rows).saturating_add(title),
    )
}

fn title_band(k: f64) -> u32 {
    (46.0 * k).round() as u32
}

/// Averages `k × k` blocks of an RGB buffer.
fn downsample(src: &[u8], w: usize, h: usize, k: usize) -> Vec<u8> {
    let (sw, sh) = (w / k, h / k);
    let mut out = vec![0u8; sw * sh * 3];
    let n = (k * k) as u32;
    for y in 0..sh {
        for x in 0..sw {
            let mut acc = [0u32; 3];
            for dy in 0..k {
                let row = (y * k + dy) * w;
                for dx in 0..k {
                    let p = (row + x * k + dx) * 3;
                    acc[0] += u32::from(src[p]);
                    acc[1] += u32::from(src[p + 1]);
                    acc[2] += u32::from(src[p + 2]);
                }
            }
            let o = (y * sw + x) * 3;
            for c in 0..3 {
                out[o + c] = ((acc[c] + n / 2) / n) as u8;
            }
        }
    }
    out
}

fn draw_figure<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    fig: &Figure,
    st: &Style,
) -> Result<(), String> {
    root.fill(&WHITE).map_err(|e| e.to_string())?;
    let body = if fig.title.is_empty() {
        root.clone()
    } else {
        let (top, body) = root.split_vertically(title_band(st.k));
        let (w, h) = top.dim_in_pixel();
        let style =
            st.font_color(TITLE_SIZE, &TEXT_COLOR)
                .pos(plotters::style::text_anchor::Pos::new(
                    plotters::style::text_anchor::HPos::Center,
                    plotters::style::text_anchor::VPos::Center,
                ));
        top.draw_text(&fig.title, &style, (w as i32 / 2, h as i32 / 2 + 4))
            .map_err(|e| e.to_string())?;
        body
    };
    let (rows, cols) = fig.grid();
    let cells = body.split_evenly((rows, cols));
    // one left margin per grid column, so that the plots of a column line up
    let mut y_area = vec![0u32; cols];
    for (i, panel) in fig.panels.iter().enumerate() {
        let w = y_label_area(root, panel, st)?;
        y_area[i % cols] = y_area[i % cols].max(w);
    }
    for (i, (panel, cell)) in fig.panels.iter().zip(cells.iter()).enumerate() {
        draw_panel(root, cell, panel, y_area[i % cols], st)?;
    }
    Ok(())
}

/// The width \[device px\] the y tick labels and the y-axis description of a panel need.
fn y_label_area<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    panel: &Panel,
    st: &Style,
) -> Result<u32, String> {
    let (_, (y0, y1)) = panel_ranges(panel);
    let yf = TickFormat::for_range(y0, y1, Y_TICKS);
    let tick_font = st.font(TICK_SIZE);
    let mut label_w = 0u32;
    for v in RangedCoordf64::from(y0..y1).key_points(Y_TICKS) {
        let (w, _) = root
            .estimate_text_size(&yf.format(v, y1 - y0), &tick_font)
            .map_err(|e| e.to_string())?;
        label_w = label_w.max(w);
    }
    Ok(label_w + st.px(10.0) + st.px(AXIS_DESC_SIZE * 1.6))
}

/// The largest magnitude drawn; larger values are treated like NaN (a gap), which keeps every
/// axis span finite.
const MAX_ABS: f64 = 1e300;

/// Whether a coordinate is drawn: finite and at most [`MAX_ABS`] in magnitude.
fn plottable(v: f64) -> bool {
    v.is_finite() && v.abs() <= MAX_ABS
}

/// The finite data extent of a panel: `((x_min, x_max), (y_min, y_max))`, padded for drawing.
fn panel_ranges(panel: &Panel) -> ((f64, f64), (f64, f64)) {
    let (mut x0, mut x1, mut y0, mut y1) = (
        f64::INFINITY,
        f64::NEG_INFINITY,
        f64::INFINITY,
        f64::NEG_INFINITY,
    );
    for s in &panel.series {
        for (&x, &y) in s.x.iter().zip(&s.y) {
            if plottable(x) && plottable(y) {
                x0 = x0.min(x);
                x1 = x1.max(x);
                y0 = y0.min(y);
                y1 = y1.max(y);
            }
        }
    }
    let x = if panel.x_categories.is_empty() {
        snap_to_ticks(widen(x0, x1, 0.0), X_TICKS)
    } else {
        (0.5, panel.x_categories.len() as f64 + 0.5)
    };
    let y = widen(y0, y1, 0.05);
    (x, y)
}

/// Moves the ends of a tight range out to the next tick when that is within 2 % of the span, so
/// that e.g. a trace sampled up to 599.99 s gets its "600" tick.
fn snap_to_ticks((lo, hi): (f64, f64), n: usize) -> (f64, f64) {
    let ticks = RangedCoordf64::from(lo..hi).key_points(n);
    let step = ticks
        .windows(2)
        .map(|w| w[1] - w[0])
        .fold(f64::INFINITY, f64::min);
    if !(step.is_finite() && step > 0.0) {
        return (lo, hi);
    }
    let span = hi - lo;
    let up = (hi / step).ceil() * step;
    let down = (lo / step).floor() * step;
    let hi = if up - hi <= 0.02 * span { up } else { hi };
    let lo = if lo - down <= 0.02 * span { down } else { lo };
    (lo, hi)
}

/// Pads `[lo, hi]` by `pad` of its span on each side; widens empty or degenerate ranges.
fn widen(lo: f64, hi: f64, pad: f64) -> (f64, f64) {
    if !(lo.is_finite() && hi.is_finite()) {
        return (0.0, 1.0);
    }
    let span = hi - lo;
    let mid = 0.5 * (lo + hi);
    let scale = lo.abs().max(hi.abs());
    if !span.is_finite() {
        return (-MAX_ABS, MAX_ABS);
    }
    if span <= scale * 1e-9 || span <= f64::MIN_POSITIVE {
        let half = if scale > 0.0 { scale * 0.05 } else { 1.0 };
        return (mid - half, mid + half);
    }
    (lo - pad * span, hi + pad * span)
}

/// Formats tick values with as many decimals as the tick spacing needs (scientific notation for
/// very small or very large values).
struct TickFormat {
    decimals: usize,
    scientific: bool,
}

impl TickFormat {
    fn for_range(lo: f64, hi: f64, n: usize) -> Self {
        let ticks = RangedCoordf64::from(lo..hi).key_points(n);
        let step = ticks
            .windows(2)
            .map(|w| (w[1] - w[0]).abs())
            .fold(f64::INFINITY, f64::min);
        let step = if step.is_finite() && step > 0.0 {
            step
        } else {
            (hi - lo).abs().max(f64::MIN_POSITIVE)
        };
        let mag = lo.abs().max(hi.abs());
        let scientific = mag >= 1e6 || step < 1e-4;
        let decimals = if scientific {
            // significant digits after the leading one so that neighbouring ticks differ
            let lead = mag.log10().floor();
            let last = step.log10().floor();
            (lead - last).clamp(0.0, 12.0) as usize
        } else {
            (-step.log10().floor()).clamp(0.0, 12.0) as usize
        };
        Self {
            decimals,
            scientific,
        }
    }

    /// Formats `v`; values within 1e-9 of the axis `span` of zero print as zero.
    fn format(&self, v: f64, span: f64) -> String {
        let v = if v.abs() < span * 1e-9 { 0.0 } else { v };
        if self.scientific {
            if v == 0.0 {
                return "0".to_string();
            }
            let s = format!("{:.*e}", self.decimals, v);
            s.replace("e-", "e\u{2212}").replace('-', "\u{2212}")
        } else {
            format!("{:.*}", self.decimals, v).replace('-', "\u{2212}")
        }
    }
}

/// A numeric x axis with the given ticks: plotters' own for a numeric axis, one per category for a
/// categorical one. (plotters' `WithKeyPoints` on an `f64` range has no value formatter, which
/// `configure_mesh` needs.)
struct XAxis {
    range: RangedCoordf64,
    ticks: Vec<f64>,
}

impl Ranged for XAxis {
    type FormatOption = DefaultFormatting;
    type ValueType = f64;

    fn map(&self, value: &f64, limit: (i32, i32)) -> i32 {
        self.range.map(value, limit)
    }

    /// The ticks for the grid lines and labels; no light lines (the renderer draws none).
    fn key_points<H: KeyPointHint>(&self, hint: H) -> Vec<f64> {
        if hint.weight().allow_light_points() {
            Vec::new()
        } else {
            self.ticks.clone()
        }
    }

    fn range(&self) -> std::ops::Range<f64> {
        self.range.range()
    }
}

/// The number of labelled ticks asked of plotters on each axis.
const X_TICKS: usize = 8;
const Y_TICKS: usize = 8;

/// The chart a panel is drawn on: the x axis of [`XAxis`], a numeric y axis.
type PanelChart<'a, DB> = ChartContext<'a, DB, Cartesian2d<XAxis, RangedCoordf64>>;

/// The chart of a panel, with its axes: margins, label areas, the caption and the x ticks (their
/// number returned beside the chart).
fn build_chart<'a, DB: DrawingBackend>(
    area: &'a DrawingArea<DB, Shift>,
    panel: &Panel,
    (x0, x1): (f64, f64),
    (y0, y1): (f64, f64),
    y_area: u32,
    st: &Style,
) -> Result<(PanelChart<'a, DB>, usize), String> {
    let e = |e: DrawingAreaErrorKind<DB::ErrorType>| e.to_string();
    let x_area = st.px(TICK_SIZE * 1.4 + AXIS_DESC_SIZE * 1.8);

    let mut builder = ChartBuilder::on(area);
    builder
        .margin_top(st.px(10.0))
        .margin_bottom(st.px(6.0))
        .margin_left(st.px(8.0))
        .margin_right(st.px(22.0))
        .x_label_area_size(x_area)
        .y_label_area_size(y_area);
    if !panel.title.is_empty() {
        builder.caption(&panel.title, st.font_color(CAPTION_SIZE, &TEXT_COLOR));
    }
    // x ticks: plotters' numeric ones, or one per category at x = 1, 2, …
    let categories = &panel.x_categories;
    let x_ticks: Vec<f64> = if categories.is_empty() {
        RangedCoordf64::from(x0..x1).key_points(X_TICKS)
    } else {
        (1..=categories.len()).map(|i| i as f64).collect()
    };
    let n_x_ticks = x_ticks.len();
    let chart = builder
        .build_cartesian_2d(
            XAxis {
                range: RangedCoordf64::from(x0..x1),
                ticks: x_ticks,
            },
            y0..y1,
        )
        .map_err(e)?;
    Ok((chart, n_x_ticks))
}

/// Draws the series' data, in legend order with the series marked `on_top` last: markers as dots,
/// lines from their decimated segments.
fn draw_data<'a, DB: DrawingBackend + 'a>(
    root: &DrawingArea<DB, Shift>,
    chart: &mut PanelChart<'a, DB>,
    panel: &Panel,
    decimated: &[Vec<Vec<(f64, f64)>>],
    st: &Style,
) -> Result<(), String> {
    let e = |e: DrawingAreaErrorKind<DB::ErrorType>| e.to_string();
    let order = (0..panel.series.len())
        .filter(|&i| !panel.series[i].on_top)
        .chain((0..panel.series.len()).filter(|&i| panel.series[i].on_top));
    for i in order {
        let (color, segments) = (
            palette(panel.series[i].color_of.unwrap_or(i)),
            &decimated[i],
        );
        if panel.series[i].markers {
            let s = &panel.series[i];
            let r = st.px(2.5);
            let dots =
                s.x.iter()
                    .zip(&s.y)
                    .filter(|(x, y)| plottable(**x) && plottable(**y))
                    .map(|(&x, &y)| Circle::new((x, y), r, color.filled()));
            chart.draw_series(dots).map_err(e)?;
            continue;
        }
        if st.raster {
            draw_raster_segments(root, chart.plotting_area(), segments, color, st)?;
        } else {
            for seg in segments {
                chart
                    .draw_series(LineSeries::new(seg.iter().copied(), color.stroke_width(1)))
                    .map_err(e)?;
            }
        }
    }
    Ok(())
}

/// Draws the legend of the labelled series, in the corner of the plot with the least data.
fn draw_legend<'a, DB: DrawingBackend + 'a>(
    chart: &mut PanelChart<'a, DB>,
    panel: &Panel,
    decimated: &[Vec<Vec<(f64, f64)>>],
    ((x0, x1), (y0, y1)): ((f64, f64), (f64, f64)),
    st: &Style,
) -> Result<(), String> {
    let e = |e: DrawingAreaErrorKind<DB::ErrorType>| e.to_string();
    let font = st.font_color(LEGEND_SIZE, &TEXT_COLOR);
    let mut text = MultiLineText::<(i32, i32), &str>::new((0, 0), font.clone());
    for s in panel.series.iter().filter(|s| !s.label.is_empty()) {
        text.push_line(s.label.as_str());
    }
    let (tw, th) = text.estimate_dimension().map_err(|e| e.to_string())?;
    let margin = st.px(7.0);
    let sample = st.px(LEGEND_SAMPLE + 8.0);
    let size = (tw + (sample + 2 * margin) as i32, th + (2 * margin) as i32);
    let position = legend_position(
        decimated,
        ((x0, x1), (y0, y1)),
        chart.plotting_area().dim_in_pixel(),
        size,
        st.px(10.0) as i32,
    );
    chart
        .configure_series_labels()
        .position(position)
        .margin(margin)
        .legend_area_size(sample)
        .label_font(font)
        .background_style(WHITE.mix(0.9))
        .border_style(LEGEND_BORDER.stroke_width(st.px(1.0)))
        .draw()
        .map_err(e)?;
    Ok(())
}

/// Draws a panel into `area` of `root`: axes and grid, the legend entries, the data, the frame and the
/// legend.
fn draw_panel<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    area: &DrawingArea<DB, Shift>,
    panel: &Panel,
    y_area: u32,
    st: &Style,
) -> Result<(), String> {
    let e = |e: DrawingAreaErrorKind<DB::ErrorType>| e.to_string();
    let ((x0, x1), (y0, y1)) = panel_ranges(panel);
    let xf = TickFormat::for_range(x0, x1, X_TICKS);
    let yf = TickFormat::for_range(y0, y1, Y_TICKS);
    let x_span = (x1 - x0).abs();
    let y_span = (y1 - y0).abs();
    let (mut chart, n_x_ticks) = build_chart(area, panel, (x0, x1), (y0, y1), y_area, st)?;
    let categories = &panel.x_categories;

    let x_fmt = |v: &f64| {
        if categories.is_empty() {
            xf.format(*v, x_span)
        } else {
            let i = (v.round() as usize).clamp(1, categories.len());
            categories[i - 1].clone()
        }
    };
    let y_fmt = |v: &f64| yf.format(*v, y_span);
    let mut mesh = chart.configure_mesh();
    mesh.x_labels(n_x_ticks.max(1))
        .y_labels(Y_TICKS)
        .max_light_lines(0)
        .bold_line_style(GRID_COLOR.stroke_width(st.px(1.0)))
        .axis_style(AXIS_COLOR.stroke_width(st.px(1.0)))
        .set_all_tick_mark_size(st.px(5.0))
        .x_label_formatter(&x_fmt)
        .y_label_formatter(&y_fmt)
        .label_style(st.font_color(TICK_SIZE, &TEXT_COLOR))
        .axis_desc_style(st.font_color(AXIS_DESC_SIZE, &TEXT_COLOR))
        .x_desc(panel.x_label.as_str())
        .y_desc(panel.y_label.as_str());
    if !categories.is_empty() {
        // no vertical grid line through the middle of each category's drawing
        mesh.disable_x_mesh();
    }
    mesh.draw().map_err(e)?;

    let (plot_w, _) = chart.plotting_area().dim_in_pixel();
    let buckets = (plot_w as usize).max(1);
    let mut decimated = Vec::with_capacity(panel.series.len());
    for s in &panel.series {
        decimated.push(decimate(&s.x, &s.y, x0, x1, buckets));
    }
    let labelled = if categories.is_empty() {
        panel.series.iter().filter(|s| !s.label.is_empty()).count()
    } else {
        0
    };
    for (i, s) in panel.series.iter().enumerate() {
        let legend_style = palette(s.color_of.unwrap_or(i)).stroke_width(st.px(LINE_WIDTH));
        // an empty series carries the legend entry; the data are drawn below
        let ann = chart
            .draw_series(LineSeries::new(std::iter::empty(), legend_style))
            .map_err(e)?;
        if labelled > 1 && !s.label.is_empty() {
            let lw = st.px(LEGEND_SAMPLE) as i32;
            ann.label(s.label.as_str())
                .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + lw, y)], legend_style));
        }
    }
    // data: in legend order, the series marked on_top last
    draw_data(root, &mut chart, panel, &decimated, st)?;
    // close the frame (top and right edges)
    chart
        .plotting_area()
        .draw(&Rectangle::new(
            [(x0, y0), (x1, y1)],
            AXIS_COLOR.stroke_width(st.px(1.0)),
        ))
        .map_err(e)?;
    if labelled > 1 {
        draw_legend(&mut chart, panel, &decimated, ((x0, x1), (y0, y1)), st)?;
    }
    Ok(())
}

/// Draws line segments on a bitmap with a square brush of one-pixel lines.
///
/// plotters draws a wide polyline as one filled polygon with mitred joins, which spikes and
/// leaves holes on the sharp reversals of dense, decimated data; one-pixel lines have no joins.
/// The brush is [`LINE_WIDTH`] logical pixels wide (3 device pixels at 2× supersampling).
fn draw_raster_segments<DB: DrawingBackend, CT: CoordTranslate<From = (f64, f64)>>(
    root: &DrawingArea<DB, Shift>,
    plot: &DrawingArea<DB, CT>,
    segments: &[Vec<(f64, f64)>],
    color: RGBColor,
    st: &Style,
) -> Result<(), String> {
    let brush = st.px(LINE_WIDTH) as i32;
    let lo = -(brush - 1) / 2;
    let hi = lo + brush - 1;
    let style = color.stroke_width(1);
    for seg in segments {
        let pix: Vec<(i32, i32)> = seg.iter().map(|p| plot.map_coordinate(p)).collect();
        for dx in lo..=hi {
            for dy in lo..=hi {
                let shifted: Vec<(i32, i32)> = pix.iter().map(|&(x, y)| (x + dx, y + dy)).collect();
                if shifted.len() == 1 {
                    root.draw(&Pixel::new(shifted[0], style.color))
                        .map_err(|e| e.to_string())?;
                } else {
                    root.draw(&PathElement::new(shifted, style))
                        .map_err(|e| e.to_string())?;
                }
            }
        }
    }
    Ok(())
}

/// Places a legend box of `size` \[device px\] in the corner of the plot area (`dim` \[device px\])
/// that covers the fewest data points, `inset` px from the frame; ties go to upper right, upper
/// left, lower right, lower left in that order.
fn legend_position(
    series: &[Vec<Vec<(f64, f64)>>],
    ((x0, x1), (y0, y1)): ((f64, f64), (f64, f64)),
    dim: (u32, u32),
    size: (i32, i32),
    inset: i32,
) -> SeriesLabelPosition {
    let (pw, ph) = (f64::from(dim.0), f64::from(dim.1));
    let (w, h) = (f64::from(size.0), f64::from(size.1));
    let inset_f = f64::from(inset);
    let left = (inset_f, inset_f + w);
    let right = (pw - inset_f - w, pw - inset_f);
    let top = (inset_f, inset_f + h);
    let bottom = (ph - inset_f - h, ph - inset_f);
    let corners = [(right, top), (left, top), (right, bottom), (left, bottom)];
    let mut counts = [0usize; 4];
    let (sx, sy) = (pw / (x1 - x0), ph / (y1 - y0));
    // a few pixels of clearance around the box
    let pad = 4.0;
    for &(x, y) in series.iter().flatten().flatten() {
        let px = (x - x0) * sx;
        let py = (y1 - y) * sy;
        for (count, &((bx0, bx1), (by0, by1))) in counts.iter_mut().zip(&corners) {
            if px >= bx0 - pad && px <= bx1 + pad && py >= by0 - pad && py <= by1 + pad {
                *count += 1;
            }
        }
    }
    let best = (0..4).min_by_key(|&i| counts[i]).unwrap_or(0);
    let ((bx0, _), (by0, _)) = corners[best];
    SeriesLabelPosition::Coordinate(bx0.round() as i32, by0.round() as i32)
}

/// One pixel column's extremes while decimating.
#[derive(Clone, Copy)]
struct Bucket {
    id: usize,
    first: (usize, f64, f64),
    last: (usize, f64, f64),
    min: (usize, f64, f64),
    max: (usize, f64, f64),
}

impl Bucket {
    fn new(id: usize, p: (usize, f64, f64)) -> Self {
        Self {
            id,
            first: p,
            last: p,
            min: p,
            max: p,
        }
    }
    fn add(&mut self, p: (usize, f64, f64)) {
        self.last = p;
        if p.2 < self.min.2 {
            self.min = p;
        }
        if p.2 > self.max.2 {
            self.max = p;
        }
    }
    fn flush(&self, out: &mut Vec<(f64, f64)>) {
        let mut pts = [self.first, self.min, self.max, self.last];
        pts.sort_by_key(|p| p.0);
        let mut prev = usize::MAX;
        for p in pts {
            if p.0 != prev {
                out.push((p.1, p.2));
                prev = p.0;
            }
        }
    }
}

/// Splits a series at non-finite points into line segments and, when `x` is non-decreasing,
/// keeps at most the first, lowest, highest and last point of each of `buckets` equal columns of
/// `[x0, x1]`. The drawn line is then the same, at that resolution, as the full series'.
pub(crate) fn decimate(
    x: &[f64],
    y: &[f64],
    x0: f64,
    x1: f64,
    buckets: usize,
) -> Vec<Vec<(f64, f64)>> {
    let monotone = {
        let mut prev = f64::NEG_INFINITY;
        let mut ok = true;
        for &v in x.iter().filter(|v| plottable(**v)) {
            if v < prev {
                ok = false;
                break;
            }
            prev = v;
        }
        ok
    };
    let span = x1 - x0;
    let bucketed = monotone && buckets > 0 && span > 0.0 && span.is_finite();
    let nb = buckets as f64;
    let mut segments = Vec::new();
    let mut current: Vec<(f64, f64)> = Vec::new();
    let mut bucket: Option<Bucket> = None;
    for (i, (&xi, &yi)) in x.iter().zip(y).enumerate() {
        if !(plottable(xi) && plottable(yi)) {
            if let Some(b) = bucket.take() {
                b.flush(&mut current);
            }
            if !current.is_empty() {
                segments.push(std::mem::take(&mut current));
            }
            continue;
        }
        if !bucketed {
            current.push((xi, yi));
            continue;
        }
        let id = (((xi - x0) / span * nb).floor().max(0.0) as usize).min(buckets - 1);
        let p = (i, xi, yi);
        match bucket.as_mut() {
            Some(b) if b.id == id => b.add(p),
            _ => {
                if let Some(b) = bucket.replace(Bucket::new(id, p)) {
                    b.flush(&mut current);
                }
            }
        }
    }
    if let Some(b) = bucket.take() {
        b.flush(&mut current);
    }
    if !current.is_empty() {
        segments.push(current);
    }
    segments
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    #[test]
    fn decimation_keeps_peaks_and_bounds_points() {
        let n = 60_000;
        let x: Vec<f64> = (0..n).map(|i| i as f64 * 0.01).collect();
        let mut y: Vec<f64> = x.iter().map(|t| (0.3 * t).sin()).collect();
        y[12_345] = 7.0;
        y[40_000] = -5.0;
        let segs = decimate(&x, &y, 0.0, 600.0, 1000);
        assert_eq!(segs.len(), 1);
        let s = &segs[0];
        assert!(s.len() <= 4000, "{} points", s.len());
        let ymax = s.iter().map(|p| p.1).fold(f64::NEG_INFINITY, f64::max);
        let ymin = s.iter().map(|p| p.1).fold(f64::INFINITY, f64::min);
        assert_relative_eq!(ymax, 7.0);
        assert_relative_eq!(ymin, -5.0);
        // first and last points are kept
        assert_relative_eq!(s[0].0, 0.0);
        assert_relative_eq!(s[s.len() - 1].0, x[n - 1]);
    }

    #[test]
    fn nan_breaks_the_line() {
        let x = [0.0, 1.0, 2.0, 3.0, 4.0];
        let y = [1.0, f64::NAN, 2.0, 3.0, f64::NAN];
        let segs = decimate(&x, &y, 0.0, 4.0, 100);
        assert_eq!(segs.len(), 2);
        assert_eq!(segs[0].len(), 1);
        assert_eq!(segs[1].len(), 2);
    }

    #[test]
    fn non_monotone_x_is_not_decimated() {
        let x = [0.0, 2.0, 1.0, 3.0];
        let y = [0.0, 1.0, 2.0, 3.0];
        let segs = decimate(&x, &y, 0.0, 3.0, 1);
        assert_eq!(segs[0].len(), 4);
    }

    #[test]
    fn ranges_skip_nan_and_pad_degenerate() {
        let (lo, hi) = widen(5.0, 5.0, 0.05);
        assert!(lo < 5.0 && hi > 5.0);
        let (lo, hi) = widen(0.0, 0.0, 0.05);
        assert_relative_eq!(lo, -1.0);
        assert_relative_eq!(hi, 1.0);
        let (lo, hi) = widen(f64::INFINITY, f64::NEG_INFINITY, 0.05);
        assert!(lo < hi);
        let panel = Panel::new("p", "x", "y").with_series(crate::Series::new(
            "a",
            vec![0.0, 1.0, 2.0],
            vec![f64::NAN, 1.0, 3.0],
        ));
        let ((x0, x1), (y0, y1)) = panel_ranges(&panel);
        assert_relative_eq!(x0, 1.0);
        assert_relative_eq!(x1, 2.0);
        let (lo, hi) = snap_to_ticks((0.0, 599.99), X_TICKS);
        assert_relative_eq!(lo, 0.0);
        assert_relative_eq!(hi, 600.0);
        assert_relative_eq!(y0, 0.9);
        assert_relative_eq!(y1, 3.1);
    }

    #[test]
    fn tick_labels_have_enough_decimals() {
        let f = TickFormat::for_range(0.0, 600.0, 8);
        assert_eq!(f.format(100.0, 600.0), "100");
        let f = TickFormat::for_range(-0.013, 0.012, 6);
        assert_eq!(f.format(-0.01, 0.025), "\u{2212}0.010");
        let f = TickFormat::for_range(0.0, 2e-6, 6);
        assert!(f.scientific);
    }
}
