//! The figure model: a [`Figure`] is a grid of [`Panel`]s, each holding labelled [`Series`].
//!
//! It carries no style: colours, line widths, fonts and sizes are the renderer's
//! ([`crate::render()`]), so every figure of a report looks alike.

/// One line on a panel: `y` against `x`, both in the units the panel's axis labels state.
///
/// Non-finite points (NaN, ±∞) are skipped, and the line breaks there.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Series {
    /// The legend entry (shown when the panel has more than one series).
    pub label: String,
    /// Abscissae (usually time \[s\]); same length as `y`.
    pub x: Vec<f64>,
    /// Ordinates; same length as `x`.
    pub y: Vec<f64>,
    /// Drawn after the panel's other series (its legend place is unchanged), so that a reference —
    /// the true disturbance beside its estimates, say — is not hidden under them.
    pub on_top: bool,
    /// Draw each point as a small dot, without joining them (a scatter: the candidates of a
    /// search, say), instead of a line.
    pub markers: bool,
    /// Take the colour of the panel's series at this index instead of its own (e.g. a front drawn
    /// over the points it belongs to); the series at that index should come first.
    pub color_of: Option<usize>,
}

impl Series {
    /// A series from its label and coordinates.
    pub fn new(label: impl Into<String>, x: Vec<f64>, y: Vec<f64>) -> Self {
        Self {
            label: label.into(),
            x,
            y,
            on_top: false,
            markers: false,
            color_of: None,
        }
    }

    /// The series, in the colour of the panel's series `i` ([`Series::color_of`]).
    #[must_use]
    pub fn colored_as(mut self, i: usize) -> Self {
        self.color_of = Some(i);
        self
    }

    /// The series, drawn as dots ([`Series::markers`]).
    #[must_use]
    pub fn as_markers(mut self) -> Self {
        self.markers = true;
        self
    }

    /// The series, drawn on top of the others ([`Series::on_top`]).
    #[must_use]
    pub fn drawn_on_top(mut self) -> Self {
        self.on_top = true;
        self
    }
}

/// One plot of a figure: a title, two axis labels and its series.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Panel {
    /// The panel's title, drawn above it (may be empty).
    pub title: String,
    /// The x-axis label, with units, e.g. "t \[s\]".
    pub x_label: String,
    /// The y-axis label, with units, e.g. "e_V \[ft/s\]".
    pub y_label: String,
    /// The lines drawn, in legend order; colours follow this order.
    pub series: Vec<Series>,
    /// The names of a categorical x axis (empty: a numeric axis). Category `i` (from 0) is centred
    /// at x = i + 1, the axis spans 0.5 to n + 0.5 and is labelled with the names instead of
    /// numbers, and the panel draws no legend: its axis names what is drawn.
    pub x_categories: Vec<String>,
}

impl Panel {
    /// An empty panel with its title and axis labels.
    pub fn new(
        title: impl Into<String>,
        x_label: impl Into<String>,
        y_label: impl Into<String>,
    ) -> Self {
        Self {
            title: title.into(),
            x_label: x_label.into(),
            y_label: y_label.into(),
            series: Vec::new(),
            x_categories: Vec::new(),
        }
    }

    /// The panel with a categorical x axis of these names ([`Panel::x_categories`]).
    #[must_use]
    pub fn with_x_categories<S: Into<String>>(
        mut self,
        names: impl IntoIterator<Item = S>,
    ) -> Self {
        self.x_categories = names.into_iter().map(Into::into).collect();
        self
    }

    /// The panel with one more series.
    #[must_use]
    pub fn with_series(mut self, series: Series) -> Self {
        self.series.push(series);
        self
    }
}

/// A figure: a title and panels laid out row by row in a grid `columns` wide.
#[derive(Debug, Clone, PartialEq)]
pub struct Figure {
    /// The figure's title, drawn across the top (may be empty).
    pub title: String,
    /// The panels, filled row by row.
    pub panels: Vec<Panel>,
    /// The number of grid columns (1 stacks the panels; 0 is treated as 1).
    pub columns: usize,
}

impl Figure {
    /// An empty figure with `columns` grid columns.
    pub fn new(title: impl Into<String>, columns: usize) -> Self {
        Self {
            title: title.into(),
            panels: Vec::new(),
            columns,
        }
    }

    /// The figure with one more panel.
    #[must_use]
    pub fn with_panel(mut self, panel: Panel) -> Self {
        self.panels.push(panel);
        self
    }

    /// The grid shape `(rows, columns)` the renderer uses: `columns` clamped to `1..=panels`.
    pub fn grid(&self) -> (usize, usize) {
        let n = self.panels.len().max(1);
        let cols = self.columns.clamp(1, n);
        (n.div_ceil(cols), cols)
    }
}
