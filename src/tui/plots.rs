//! The plots, drawn with ratatui's `Chart` in Braille dots rather than as rasterized images
//! (`render::plot`): in a terminal a Braille chart is four times as fine as half blocks, its
//! axis labels are real text that stays legible at 80x24, and it redraws every frame for free
//! while a GA runs.
//!
//! - Energy: the cumulative energy per component, the selection rule's kept count (which
//!   follows `+`/`-` at once) and the energy it keeps (the threshold, under the energy rule).
//! - GA: best fitness per generation, growing while the GA runs.
//! - Fit: the selected example's mesh-fit energy per iteration (skeleton sweeps in the title).
//! - Quality: generalization and specificity (mm) against k, compactness in the title.

use super::app::App;
use super::theme::Theme;
use crate::geom::Real;
use ratatui::buffer::Buffer;
use ratatui::layout::{Constraint, Layout, Rect};
use ratatui::style::Style;
use ratatui::symbols::Marker;
use ratatui::text::{Line, Span};
use ratatui::widgets::{Axis, Block, Borders, Chart, Dataset, GraphType, Paragraph, Widget, Wrap};

/// The plot titles, in cycling order.
pub const TITLES: [&str; 4] = ["Energy", "GA", "Fit", "Quality"];

struct Series {
    name: String,
    points: Vec<(f64, f64)>,
    kind: GraphType,
    style: Style,
}

struct Plot {
    title: String,
    series: Vec<Series>,
    x: (f64, f64, String),
    y: (f64, f64, String),
}

fn fmt_tick(v: f64) -> String {
    let a = v.abs();
    if v.fract() == 0.0 && a < 1e6 {
        format!("{v:.0}")
    } else if a >= 1000.0 || (a > 0.0 && a < 0.01) {
        format!("{v:.1e}")
    } else if a >= 100.0 {
        format!("{v:.0}")
    } else if a >= 10.0 {
        format!("{v:.1}")
    } else {
        format!("{v:.2}")
    }
}

fn draw(p: Plot, area: Rect, buf: &mut Buffer, th: &Theme) {
    let block = Block::default()
        .borders(Borders::ALL)
        .title(Span::styled(p.title, th.title()));
    let ds: Vec<Dataset> = p
        .series
        .iter()
        .map(|s| {
            Dataset::default()
                .name(s.name.clone())
                .marker(Marker::Braille)
                .graph_type(s.kind)
                .style(s.style)
                .data(&s.points)
        })
        .collect();
    let axis = |(lo, hi, name): (f64, f64, String)| {
        Axis::default()
            .title(Span::styled(name, th.dim()))
            .bounds([lo, hi])
            .labels([
                fmt_tick(lo),
                fmt_tick(((lo + hi) / 2.0 * 100.0).round() / 100.0),
                fmt_tick(hi),
            ])
            .style(th.dim())
    };
    Chart::new(ds)
        .block(block)
        .x_axis(axis(p.x))
        .y_axis(axis(p.y))
        .hidden_legend_constraints((Constraint::Ratio(1, 2), Constraint::Ratio(1, 2)))
        .render(area, buf);
}

fn message(title: &str, text: &str, area: Rect, buf: &mut Buffer, th: &Theme) {
    Paragraph::new(Line::styled(text.to_string(), th.dim()))
        .wrap(Wrap { trim: true })
        .block(
            Block::default()
                .borders(Borders::ALL)
                .title(Span::styled(title.to_string(), th.title())),
        )
        .render(area, buf);
}

fn range(v: impl Iterator<Item = f64>) -> (f64, f64) {
    let (lo, hi) = v
        .filter(|x| x.is_finite())
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), x| {
            (a.min(x), b.max(x))
        });
    if !lo.is_finite() {
        return (0.0, 1.0);
    }
    let pad = ((hi - lo) * 0.05).max(hi.abs() * 1e-3).max(1e-9);
    // Errors and distances are not negative; neither is their axis.
    let bottom = if lo >= 0.0 {
        (lo - pad).max(0.0)
    } else {
        lo - pad
    };
    (bottom, hi + pad)
}

fn energy(app: &App) -> Result<Plot, String> {
    let db = app
        .session
        .database()
        .ok_or("no database yet: normalize (N) and analyze (a)")?;
    let ev = db.pca().eigenvalues();
    let total: f64 = ev.iter().sum();
    let r = ev.len();
    let rule = app.session.selection();
    let k_new = app
        .session
        .kept_by_selection()
        .unwrap_or_else(|| db.pca().kept());
    let k_now = db.pca().kept();
    let th = &app.theme;
    let energy = db.pca().energy();
    let cumulative: Vec<(f64, f64)> = energy
        .iter()
        .enumerate()
        .map(|(i, e)| ((i + 1) as f64, *e))
        .collect();
    // The energy line: the threshold itself under the energy rule, else what the rule keeps.
    let kept_energy = energy.get(k_new.max(1) - 1).copied().unwrap_or(1.0);
    let t = match rule {
        crate::pca::Rule::Energy { threshold } => threshold,
        _ => kept_energy,
    };
    // The first component of a body set holds most of the variance; the axis starts just
    // below it (and the threshold) so the knee of the curve shows.
    let first = energy.first().copied().unwrap_or(0.0).min(t);
    let lo = ((first - 0.02) * 20.0).floor().max(0.0) / 20.0;
    let x1 = r.max(2) as f64 + 0.5;
    let note = if k_new == k_now {
        format!("{k_now} of {r} kept")
    } else {
        format!("{k_now} kept, {k_new} by the new rule (a applies)")
    };
    let pc1 = ev.first().map_or(0.0, |l| l / total.max(1e-300) * 100.0);
    Ok(Plot {
        title: format!(
            "Energy: {rule} · {note} ({:.2}%) · pc1 {pc1:.1}%",
            kept_energy * 100.0
        ),
        series: vec![
            Series {
                name: "cumulative".into(),
                points: cumulative.clone(),
                kind: GraphType::Line,
                style: th.series(1),
            },
            Series {
                name: "component".into(),
                points: cumulative,
                kind: GraphType::Scatter,
                style: th.series(0),
            },
            Series {
                name: "energy kept".into(),
                points: vec![(0.5, t), (x1, t)],
                kind: GraphType::Line,
                style: th.series(2),
            },
            Series {
                name: "kept".into(),
                points: vec![(k_new as f64, lo), (k_new as f64, 1.0)],
                kind: GraphType::Line,
                style: th.series(3),
            },
        ],
        x: (0.5, x1, "components".into()),
        y: (lo, 1.0, "energy".into()),
    })
}

fn ga(app: &App) -> Result<Plot, String> {
    let g = app
        .session
        .ga()
        .ok_or("no GA run yet: select a measurement slider, then g on screen 1")?;
    if g.best_fitness.is_empty() {
        return Err(format!("GA {}: starting", g.parameter));
    }
    let pts: Vec<(f64, f64)> = g
        .best_fitness
        .iter()
        .enumerate()
        .map(|(i, f)| ((i + 1) as f64, *f))
        .collect();
    let y = range(g.best_fitness.iter().copied());
    let status = match g.crosstalk_cm {
        Some(c) => format!("done, crosstalk {c:.1} cm"),
        None => format!("generation {}/{}", g.best_fitness.len(), g.iterations),
    };
    Ok(Plot {
        title: format!("GA {} from {}: {status}", g.parameter, g.example),
        series: vec![Series {
            name: "best fitness".into(),
            points: pts,
            kind: GraphType::Line,
            style: app.theme.series(0),
        }],
        x: (1.0, g.iterations.max(2) as f64, "generation".into()),
        y: (y.0, y.1, "fitness".into()),
    })
}

fn fit(app: &App) -> Result<Plot, String> {
    let e = app
        .session
        .examples()
        .get(app.example)
        .ok_or("no examples")?;
    let f = e
        .fit()
        .ok_or(format!("{} is not normalized (n on screen 1)", e.name))?;
    let r = &f.report;
    if r.mesh_errors.is_empty() {
        return Err(format!("{}: no per-iteration errors in its report", e.name));
    }
    let pts: Vec<(f64, f64)> = r
        .mesh_errors
        .iter()
        .enumerate()
        .map(|(i, v)| ((i + 1) as f64, *v))
        .collect();
    let sk = &r.skeleton_errors_mm;
    let skel = match (sk.first(), sk.last()) {
        (Some(a), Some(b)) => format!(" · skeleton {a:.1}→{b:.1} mm"),
        _ => String::new(),
    };
    let y = range(r.mesh_errors.iter().copied());
    Ok(Plot {
        title: format!("Fit {}: mesh energy per iteration{skel}", e.name),
        series: vec![Series {
            name: "mesh fit".into(),
            points: pts,
            kind: GraphType::Line,
            style: app.theme.series(0),
        }],
        x: (1.0, r.mesh_errors.len().max(2) as f64, "iteration".into()),
        y: (y.0, y.1, "energy".into()),
    })
}

fn quality(app: &App) -> Result<Plot, String> {
    let db = app.session.database().ok_or("no database yet")?;
    let q = db.quality().ok_or(
        "this database has no quality curves (analyze here, or populace analyze --report)",
    )?;
    let ks: Vec<f64> = q.k.iter().map(|&k| k as f64).collect();
    let pair =
        |v: &[Real]| -> Vec<(f64, f64)> { ks.iter().copied().zip(v.iter().copied()).collect() };
    let g = pair(&q.generalization_mm);
    let s = pair(&q.specificity_mm);
    let y = range(q.generalization_mm.iter().chain(&q.specificity_mm).copied());
    let kept = db.pca().kept();
    let c = q
        .index_of(kept)
        .map(|i| format!(" · compactness {:.3} at k={kept}", q.compactness[i]))
        .unwrap_or_default();
    let x1 = ks.last().copied().unwrap_or(1.0).max(2.0);
    Ok(Plot {
        title: format!("Quality (mm){c}"),
        series: vec![
            Series {
                name: "generalization".into(),
                points: g,
                kind: GraphType::Line,
                style: app.theme.series(0),
            },
            Series {
                name: "specificity".into(),
                points: s,
                kind: GraphType::Line,
                style: app.theme.series(1),
            },
            Series {
                name: "kept".into(),
                points: vec![(kept as f64, y.0), (kept as f64, y.1)],
                kind: GraphType::Line,
                style: app.theme.series(3),
            },
        ],
        x: (1.0, x1, "k".into()),
        y: (y.0, y.1, "mm".into()),
    })
}

/// Draws plot `i` (see [`TITLES`]).
pub fn plot(app: &App, i: usize, area: Rect, buf: &mut Buffer) {
    let r = match i % 4 {
        0 => energy(app),
        1 => ga(app),
        2 => fit(app),
        _ => quality(app),
    };
    match r {
        Ok(p) => draw(p, area, buf, &app.theme),
        Err(m) => message(TITLES[i % 4], &m, area, buf, &app.theme),
    }
}

/// The plots screen: all four in a grid when there is room (at least 120x36), else the
/// selected one with a selector line.
pub fn render(app: &App, area: Rect, buf: &mut Buffer) {
    if area.width >= 120 && area.height >= 30 {
        let rows = Layout::vertical([Constraint::Ratio(1, 2); 2]).split(area);
        for (r, row) in rows.iter().enumerate() {
            let cols = Layout::horizontal([Constraint::Ratio(1, 2); 2]).split(*row);
            for (c, cell) in cols.iter().enumerate() {
                plot(app, r * 2 + c, *cell, buf);
            }
        }
        return;
    }
    let [sel, body] = Layout::vertical([Constraint::Length(1), Constraint::Min(0)]).areas(area);
    let spans: Vec<Span> = TITLES
        .iter()
        .enumerate()
        .flat_map(|(i, t)| {
            let s = if i == app.plot % 4 {
                app.theme.selected()
            } else {
                app.theme.dim()
            };
            [Span::styled(format!(" {t} "), s), Span::raw(" ")]
        })
        .collect();
    Paragraph::new(Line::from(spans)).render(sel, buf);
    plot(app, app.plot, body, buf);
}
