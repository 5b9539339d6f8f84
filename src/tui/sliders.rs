//! The sliders: one per kept component (in sigma), then one per intuitive parameter (cm, kg,
//! or an annotation's 0..1) with the measured value beside the target and a pin mark.

use super::app::{App, Areas};
use crate::geom::Real;
use crate::session::body::{ParamKind, SIGMA_RANGE};
use ratatui::buffer::Buffer;
use ratatui::layout::Rect;
use ratatui::style::Style;
use ratatui::text::{Line, Span};
use ratatui::widgets::{Paragraph, Widget};

/// Width of the name column.
const NAME: usize = 14;

/// A slider track of `width` cells with the knob at `t` in [0, 1] (a centre mark for signed
/// ranges).
pub fn track(width: usize, t: Real, centre: bool) -> String {
    if width == 0 {
        return String::new();
    }
    let knob = ((t.clamp(0.0, 1.0) * (width - 1) as Real).round()) as usize;
    let mid = (width - 1) / 2;
    (0..width)
        .map(|i| {
            if i == knob {
                '●'
            } else if centre && i == mid {
                '┼'
            } else {
                '─'
            }
        })
        .collect()
}

struct Row {
    name: String,
    t: Real,
    centre: bool,
    value: String,
    pinned: bool,
    target: bool,
}

fn rows(app: &App) -> Vec<Row> {
    let Some(sp) = app.session.space() else {
        return Vec::new();
    };
    let body = app.session.body();
    let mut out: Vec<Row> = body
        .sigmas(sp)
        .iter()
        .enumerate()
        .map(|(i, s)| Row {
            name: format!("pc{}", i + 1),
            t: (s + SIGMA_RANGE) / (2.0 * SIGMA_RANGE),
            centre: true,
            value: format!("{s:+.2} σ"),
            pinned: false,
            target: false,
        })
        .collect();
    for p in &sp.params {
        let (lo, hi) = p.range;
        let measured = body.measured(&p.name);
        let v = body.value(p);
        let t = v.map_or(0.5, |v| (v - lo) / (hi - lo).max(1e-12));
        let target = match p.kind {
            ParamKind::Measurement => body.state.targets.get(&p.name).copied(),
            ParamKind::Annotation => None,
        };
        let value = match (p.kind, measured, target) {
            (ParamKind::Annotation, _, _) => match v {
                Some(v) => format!("{v:.2}"),
                None => "-".into(),
            },
            (_, Some(m), Some(t)) => format!("{m:.1}→{t:.1} {}", p.unit),
            (_, Some(m), None) => format!("{m:.1} {}", p.unit),
            (_, None, _) => "n/a".into(),
        };
        out.push(Row {
            name: p.name.clone(),
            t,
            centre: false,
            value,
            pinned: body.state.pins.contains(&p.name),
            target: target.is_some(),
        });
    }
    out
}

/// Draws the sliders into `area` (the selected one kept in view) and notes where they are.
pub fn render(app: &App, area: Rect, buf: &mut Buffer) {
    let rows = rows(app);
    let th = &app.theme;
    if rows.is_empty() {
        Paragraph::new(Line::styled(
            "no database: normalize (N) and analyze (a) on screen 1",
            th.dim(),
        ))
        .render(area, buf);
        return;
    }
    let h = area.height as usize;
    let top = if app.slider >= h {
        app.slider + 1 - h
    } else {
        0
    };
    let w = area.width as usize;
    let value_w = 15.min(w / 2);
    let name_w = NAME.min((w / 4).max(10));
    let bar_w = w.saturating_sub(name_w + value_w + 5);
    let lines: Vec<Line> = rows
        .iter()
        .enumerate()
        .skip(top)
        .take(h)
        .map(|(i, r)| {
            let sel = i == app.slider;
            let mark = if r.pinned { " P" } else { "  " };
            let name: String = r.name.chars().take(name_w).collect();
            let mut spans = vec![
                Span::styled(
                    format!("{}{name:<name_w$}", if sel { '▸' } else { ' ' }),
                    if sel { th.selected() } else { th.text() },
                ),
                Span::raw(" "),
                Span::styled(
                    track(bar_w, r.t, r.centre),
                    if r.target { th.warn() } else { th.series(0) },
                ),
                Span::raw(" "),
                Span::styled(
                    format!("{:>value_w$}", r.value),
                    if r.target { th.warn() } else { th.text() },
                ),
            ];
            spans.push(Span::styled(
                mark,
                if r.pinned { th.key() } else { Style::default() },
            ));
            Line::from(spans)
        })
        .collect();
    Paragraph::new(lines).render(area, buf);
    let mut a: Areas = app.areas.get();
    a.sliders = area;
    a.slider_top = top;
    app.areas.set(a);
}

/// One line about the last solve and the batch.
pub fn summary(app: &App) -> String {
    let s = &app.session;
    let batch = format!("batch {}", s.batch().len());
    match s.body().solve {
        Some(v) => format!(
            "solve {} · target ±{:.2} · pins ±{:.2}{} · {batch}",
            if v.converged { "met" } else { "not met" },
            v.target_error,
            v.pinned_drift,
            if v.at_bound {
                " · at the plausibility bound"
            } else {
                ""
            }
        ),
        None => {
            let pins = s.body().state.pins.len();
            if pins == 0 {
                format!("pins: default · {batch}")
            } else {
                format!("{pins} pinned · {batch}")
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_knob_sits_where_the_value_is() {
        assert_eq!(track(5, 0.0, false), "●────");
        assert_eq!(track(5, 1.0, false), "────●");
        assert_eq!(track(5, 0.5, true), "──●──");
        assert_eq!(track(5, 0.9, true), "──┼─●");
        assert_eq!(track(0, 0.5, true), "");
    }
}
