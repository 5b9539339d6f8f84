//! Plots as images: PCA energy, series per iteration, curves against k, scatter.
//!
//! Every plot has a title, axes with ticks and tick labels, axis labels and, where there is
//! more than one thing drawn, a legend. Inputs are checked: empty or non-finite data is an
//! [`crate::Error::Invalid`] naming the plot and the bad value, never a panic.

mod axes;
mod energy;
mod scatter;
mod series;

pub use energy::{kept_components, plot_energy, plot_selection};
pub use scatter::plot_scatter;
pub use series::{plot_curves, plot_series, series_color};

use super::Rgb;
use crate::error::{Error, Result};

/// Title, axis labels and size of a plot.
#[derive(Debug, Clone, PartialEq)]
pub struct PlotSpec {
    /// Title over the plot.
    pub title: String,
    /// Label under the x axis.
    pub x_label: String,
    /// Label left of the y axis.
    pub y_label: String,
    /// Width in pixels.
    pub width: u32,
    /// Height in pixels.
    pub height: u32,
    /// Logarithmic y axis (all values must then be positive).
    pub log_y: bool,
}

impl PlotSpec {
    /// A 900x560 plot with these texts and a linear y axis.
    pub fn new(
        title: impl Into<String>,
        x_label: impl Into<String>,
        y_label: impl Into<String>,
    ) -> Self {
        PlotSpec {
            title: title.into(),
            x_label: x_label.into(),
            y_label: y_label.into(),
            width: 900,
            height: 560,
            log_y: false,
        }
    }

    /// The same with another size.
    pub fn sized(mut self, width: u32, height: u32) -> Self {
        self.width = width;
        self.height = height;
        self
    }

    /// The same with a logarithmic y axis.
    pub fn log_y(mut self) -> Self {
        self.log_y = true;
        self
    }
}

/// Smallest plot side: below this the text cannot fit.
pub const MIN_PLOT_SIDE: u32 = 120;

/// Colours of successive series (the widely used "tab10" set).
pub const PALETTE: [Rgb; 8] = [
    Rgb(31, 119, 180),
    Rgb(255, 127, 14),
    Rgb(44, 160, 44),
    Rgb(214, 39, 40),
    Rgb(148, 103, 189),
    Rgb(140, 86, 75),
    Rgb(227, 119, 194),
    Rgb(127, 127, 127),
];

/// Checks a plot's size.
fn check_spec(what: &str, spec: &PlotSpec) -> Result<()> {
    super::check_size(what, spec.width, spec.height)?;
    if spec.width < MIN_PLOT_SIDE || spec.height < MIN_PLOT_SIDE {
        return Err(Error::limit(
            what,
            format!("plot size {}x{}", spec.width, spec.height),
            format!("at least {MIN_PLOT_SIDE} pixels a side"),
            "give a larger plot size",
        ));
    }
    Ok(())
}

/// Checks that `values` are finite (and positive on a log axis).
fn check_values(what: &str, name: &str, values: &[f64], log: bool) -> Result<()> {
    if let Some((i, v)) = values
        .iter()
        .enumerate()
        .find(|(_, v)| !v.is_finite() || (log && **v <= 0.0))
    {
        return Err(Error::invalid(
            what,
            format!("{name} has the value {v} at index {i}"),
            if log {
                "a log axis needs positive finite values; use a linear axis or drop the point"
            } else {
                "pass finite numbers only (drop or clamp NaN and infinite values)"
            },
        ));
    }
    Ok(())
}
