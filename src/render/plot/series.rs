//! Line plots: series per iteration (GA best fitness, fitting error) and curves against a
//! shared x (compactness, generalization, specificity against k).

use super::axes::{self, Axes, short_number};
use super::{PALETTE, PlotSpec, check_spec, check_values};
use crate::error::{Error, Result};
use crate::render::text;
use crate::render::{Image, Rgb};

/// Series against their iteration (0, 1, 2, ...), one line each with a legend.
///
/// # Errors
/// [`Error::Invalid`] when there is no series, a series is empty or has a non-finite value
/// (or a non-positive one on a log axis); [`crate::Error::Limit`] for a bad size.
pub fn plot_series<S: AsRef<str>>(spec: &PlotSpec, series: &[(S, Vec<f64>)]) -> Result<Image> {
    let n = series.iter().map(|(_, v)| v.len()).max().unwrap_or(0);
    let xs: Vec<f64> = (0..n).map(|i| i as f64).collect();
    Ok(draw(spec, &xs, series, true, "plot_series")?.0)
}

/// Curves over shared x values (each curve's values at `xs[0..len]`), with dots at the data
/// points and a legend.
///
/// # Errors
/// As [`plot_series`], and [`Error::Invalid`] when a curve has more values than `xs` or the
/// x values are not finite.
pub fn plot_curves<S: AsRef<str>>(
    spec: &PlotSpec,
    xs: &[f64],
    curves: &[(S, Vec<f64>)],
) -> Result<Image> {
    let integer = xs.iter().all(|x| x.fract() == 0.0);
    Ok(draw(spec, xs, curves, integer, "plot_curves")?.0)
}

pub(crate) fn draw<S: AsRef<str>>(
    spec: &PlotSpec,
    xs: &[f64],
    series: &[(S, Vec<f64>)],
    integer_x: bool,
    what: &str,
) -> Result<(Image, Axes)> {
    check_spec(what, spec)?;
    if series.is_empty() {
        return Err(Error::invalid(
            what,
            "nothing to plot",
            "pass at least one series",
        ));
    }
    check_values(what, "the x values", xs, false)?;
    let mut lo = f64::INFINITY;
    let mut hi = f64::NEG_INFINITY;
    for (name, v) in series {
        let name = name.as_ref();
        if v.is_empty() {
            return Err(Error::invalid(
                what,
                format!("series {name:?} is empty"),
                "drop it or record at least one value",
            ));
        }
        if v.len() > xs.len() {
            return Err(Error::invalid(
                what,
                format!(
                    "series {name:?} has {} values for {} x values",
                    v.len(),
                    xs.len()
                ),
                "give one x value per point",
            ));
        }
        check_values(what, &format!("series {name:?}"), v, spec.log_y)?;
        for y in v {
            lo = lo.min(*y);
            hi = hi.max(*y);
        }
    }
    let used = series.iter().map(|(_, v)| v.len()).max().unwrap_or(1);
    let (x_lo, x_hi) = xs[..used]
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), x| {
            (a.min(*x), b.max(*x))
        });
    let (x_lo, x_hi) = if x_hi > x_lo {
        (x_lo, x_hi)
    } else {
        (x_lo - 1.0, x_lo + 1.0)
    };
    let subtitle = summary(series, spec.width as f32 * 0.94, axes::font_px(spec.height));
    let (mut img, ax) = axes::frame(spec, &subtitle, (x_lo, x_hi), (lo, hi), integer_x)?;
    let mut legend = Vec::new();
    let mut drawn = Vec::new();
    for (k, (name, v)) in series.iter().enumerate() {
        let c = PALETTE[k % PALETTE.len()];
        let pts: Vec<(f32, f32)> = v
            .iter()
            .zip(xs)
            .map(|(y, x)| (ax.map_x(*x), ax.map_y(*y)))
            .collect();
        if pts.len() == 1 {
            axes::dot(&mut img, pts[0].0, pts[0].1, 3.0, c);
        } else {
            axes::line(&mut img, &pts, c, 2.0);
        }
        if pts.len() <= 40 {
            for (x, y) in &pts {
                axes::dot(&mut img, *x, *y, 2.8, c);
            }
        }
        axes::sample_polyline(&pts, 4.0, &mut drawn);
        legend.push((name.as_ref().to_string(), c));
    }
    if series.len() > 1 || !series[0].0.as_ref().is_empty() {
        axes::legend(&mut img, &ax, &legend, &drawn);
    }
    Ok((img, ax))
}

/// "first -> last" of each series, so the plot states its result in numbers too; series
/// are dropped from the end until the line fits `width` pixels.
fn summary<S: AsRef<str>>(series: &[(S, Vec<f64>)], width: f32, px: f32) -> String {
    let parts: Vec<String> = series
        .iter()
        .map(|(n, v)| {
            // Round-off around zero (1e-17 for a value that is 0) reads as 0.
            let big = v.iter().fold(0.0f64, |m, x| m.max(x.abs()));
            let tidy = |x: f64| if x.abs() <= big * 1e-12 { 0.0 } else { x };
            let (a, b) = (short_number(tidy(v[0])), short_number(tidy(v[v.len() - 1])));
            let name = n.as_ref();
            if name.is_empty() {
                format!("{a} -> {b}")
            } else {
                format!("{name}: {a} -> {b}")
            }
        })
        .collect();
    for keep in (1..=parts.len()).rev() {
        let s = parts[..keep].join("   ");
        if text::text_width(&s, px) <= width {
            return s;
        }
    }
    String::new()
}

/// The colour of series `k`.
pub fn series_color(k: usize) -> Rgb {
    PALETTE[k % PALETTE.len()]
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::render::pixel;

    fn near(img: &Image, x: f32, y: f32, c: Rgb) -> bool {
        (-2i64..=2).any(|dy| {
            (-2i64..=2).any(|dx| {
                let p = pixel(img, (x as i64 + dx) as u32, (y as i64 + dy) as u32).unwrap();
                (p.0 as i32 - c.0 as i32).abs() < 40
                    && (p.1 as i32 - c.1 as i32).abs() < 40
                    && (p.2 as i32 - c.2 as i32).abs() < 40
            })
        })
    }

    #[test]
    fn series_points_land_on_their_lines() {
        let best: Vec<f64> = (0..30).map(|i| 10.0 / (1.0 + i as f64)).collect();
        let mean: Vec<f64> = (0..30).map(|i| 12.0 / (1.0 + 0.5 * i as f64)).collect();
        let spec = PlotSpec::new("GA", "iteration", "fitness");
        let xs: Vec<f64> = (0..30).map(|i| i as f64).collect();
        let s = [("best", best.clone()), ("mean", mean.clone())];
        let (img, ax) = draw(&spec, &xs, &s, true, "t").unwrap();
        for i in [0usize, 7, 29] {
            assert!(
                near(&img, ax.map_x(i as f64), ax.map_y(best[i]), series_color(0)),
                "best {i}"
            );
            assert!(
                near(&img, ax.map_x(i as f64), ax.map_y(mean[i]), series_color(1)),
                "mean {i}"
            );
        }
        assert!(plot_series(&spec, &s).is_ok());
    }

    #[test]
    fn log_axis_and_bad_input() {
        let err: Vec<f64> = (0..20).map(|i| 0.1 * 0.5f64.powi(i)).collect();
        let spec = PlotSpec::new("fit", "iteration", "error (m)").log_y();
        let xs: Vec<f64> = (0..20).map(|i| i as f64).collect();
        let (img, ax) = draw(&spec, &xs, &[("error", err.clone())], true, "t").unwrap();
        // Equal ratios make equal steps on a log axis.
        let d1 = ax.map_y(err[2]) - ax.map_y(err[0]);
        let d2 = ax.map_y(err[12]) - ax.map_y(err[10]);
        assert!((d1 - d2).abs() < 0.01, "{d1} {d2}");
        assert!(near(
            &img,
            ax.map_x(10.0),
            ax.map_y(err[10]),
            series_color(0)
        ));
        let neg = [("e", vec![1.0, -1.0])];
        assert!(plot_series(&spec, &neg).is_err());
        let nan = [("e", vec![1.0, f64::NAN])];
        assert!(plot_series(&PlotSpec::new("", "", ""), &nan).is_err());
        assert!(plot_series::<&str>(&PlotSpec::new("", "", ""), &[]).is_err());
        let tiny = PlotSpec::new("", "", "").sized(50, 50);
        assert!(plot_series(&tiny, &[("a", vec![1.0])]).is_err());
    }

    #[test]
    fn curves_share_their_x_values() {
        let k = [1.0, 2.0, 4.0, 8.0, 16.0];
        let spec = PlotSpec::new("model quality", "components k", "mm");
        let c = [
            ("generalization", vec![9.0, 6.0, 4.0, 3.0, 2.5]),
            ("specificity", vec![3.0, 3.5, 4.0, 4.2, 4.3]),
        ];
        let (img, ax) = draw(&spec, &k, &c, true, "t").unwrap();
        assert!(near(&img, ax.map_x(8.0), ax.map_y(3.0), series_color(0)));
        assert!(near(&img, ax.map_x(16.0), ax.map_y(4.3), series_color(1)));
        assert!(plot_curves(&spec, &k[..2], &c).is_err());
    }
}
