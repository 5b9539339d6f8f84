//! The pipeline panel: reference, examples (normalized or not, fit error, failures with the
//! reason), database (components kept, energy), mappings, running jobs with progress and ETA,
//! and the log.

use super::app::App;
use crate::geom::Real;
use crate::mapping::artistic::Method;
use crate::session::{ExampleStatus, Level};
use ratatui::buffer::Buffer;
use ratatui::layout::{Constraint, Layout, Rect};
use ratatui::text::{Line, Span};
use ratatui::widgets::{Block, Borders, Gauge, Paragraph, Widget, Wrap};
use std::time::Instant;

fn file_name(p: &std::path::Path) -> String {
    p.file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_else(|| p.display().to_string())
}

fn boxed<'a>(title: &'a str, app: &App) -> Block<'a> {
    Block::default()
        .borders(Borders::ALL)
        .title(Span::styled(title, app.theme.title()))
}

/// The summary lines: reference, database, mappings, batch.
fn summary(app: &App, wide: bool) -> Vec<Line<'static>> {
    let s = &app.session;
    let th = &app.theme;
    let mut out = Vec::new();
    match s.reference() {
        Some((p, m)) => {
            let bones = m.rig.as_ref().map_or(0, |r| r.skeleton.bone_count());
            let lm = m.landmarks.as_ref().map_or(0, |l| l.landmarks.len());
            let clips: Vec<&str> = m.clips.iter().map(|c| c.name.as_str()).collect();
            out.push(Line::from(vec![
                Span::styled("Reference ", th.title()),
                Span::raw(p.map_or("(from the database)".into(), file_name)),
                Span::styled(
                    format!(
                        "  {} v, {bones} bones, {lm} landmarks, clips {}",
                        m.mesh.vertex_count(),
                        if clips.is_empty() {
                            "none".into()
                        } else {
                            clips.join(",")
                        }
                    ),
                    th.dim(),
                ),
            ]));
        }
        None => out.push(Line::from(vec![
            Span::styled("Reference ", th.title()),
            Span::styled(
                "none: put reference.glb in the folder or use --reference",
                th.error(),
            ),
        ])),
    }
    let (path, saved) = s.database_file();
    match s.database() {
        Some(db) => {
            let p = db.pca();
            let sel = p.selection();
            out.push(Line::from(vec![
                Span::styled("Database ", th.title()),
                Span::raw(format!(
                    "{} of {} kept ({:.2}% energy), {} examples",
                    p.kept(),
                    p.eigenvalues().len(),
                    sel.energy * 100.0,
                    p.example_count(),
                )),
                Span::styled(
                    format!(
                        "  {} {}",
                        file_name(path),
                        if saved { "saved" } else { "unsaved" }
                    ),
                    if saved { th.dim() } else { th.warn() },
                ),
            ]));
        }
        None => out.push(Line::from(vec![
            Span::styled("Database ", th.title()),
            Span::styled("none yet: N normalizes, a analyzes", th.dim()),
        ])),
    }
    // Pose leaking into shape: the strongest component-bone correlation, as analyze warns.
    let leaks = s.pose_leaks();
    if let Some(l) = leaks.first() {
        out.push(Line::from(vec![
            Span::styled("Pose leak ", th.title()),
            Span::styled(
                format!(
                    "component {} follows {}'s pose (r {:+.2}){}",
                    l.component + 1,
                    l.bone,
                    l.r,
                    if leaks.len() > 1 {
                        format!(", {} more pairs", leaks.len() - 1)
                    } else {
                        String::new()
                    }
                ),
                th.warn(),
            ),
        ]));
    }
    let kept = s
        .kept_by_selection()
        .map_or(String::new(), |k| format!(" -> keeps {k}"));
    out.push(Line::from(vec![
        Span::styled("Selection ", th.title()),
        Span::raw(format!("{}{kept}", s.selection())),
        Span::styled("  (+/- t change it, a applies)", th.dim()),
    ]));
    if let Some(sp) = s.space() {
        let m = &sp.mappings;
        // The mapping the sliders use: the one with the smallest leave-one-out error.
        let art = match &m.artistic {
            Some(a) => {
                let best = a.best();
                let e = a
                    .errors()
                    .into_iter()
                    .find(|(m, _)| *m == best)
                    .map_or(Real::NAN, |(_, e)| e);
                let name = match best {
                    Method::Linear => "linear",
                    Method::Rbf => "RBF",
                    Method::Polynomial => "polynomial",
                };
                format!(", {} annotations ({name} LOO {e:.1} mm)", a.names.len())
            }
            None => String::new(),
        };
        let ga: Vec<&str> = m.ga.keys().map(String::as_str).collect();
        out.push(Line::from(vec![
            Span::styled("Mappings ", th.title()),
            Span::raw(format!("{} measurements{art}", m.measurements.len())),
            Span::styled(
                if ga.is_empty() {
                    "  GA: none".to_string()
                } else {
                    format!("  GA: {}", ga.join(", "))
                },
                th.dim(),
            ),
        ]));
    }
    if wide || !s.batch().is_empty() {
        out.push(Line::from(vec![
            Span::styled("Batch ", th.title()),
            Span::raw(format!("{} queued", s.batch().len())),
            Span::styled("  (b on the preview queues, B writes)", th.dim()),
        ]));
    }
    out
}

fn example_lines(app: &App, height: usize, width: usize) -> Vec<Line<'static>> {
    let th = &app.theme;
    let ex = app.session.examples();
    if ex.is_empty() {
        return vec![Line::styled(
            "no examples (OBJ/GLB with NAME.landmarks.json) in the folder",
            th.dim(),
        )];
    }
    let top = app.example.saturating_sub(height.saturating_sub(1));
    ex.iter()
        .enumerate()
        .skip(top)
        .take(height)
        .map(|(i, e)| {
            let sel = i == app.example;
            let name = format!("{}{:<14}", if sel { '▸' } else { ' ' }, e.name);
            let (status, style) = match &e.status {
                ExampleStatus::Pending => ("pending".to_string(), th.dim()),
                ExampleStatus::Normalized(f) => {
                    let r = &f.report;
                    // The pose's residual and its least sure bone, when the report has them.
                    let pose = match r.pose.first() {
                        Some(b) if r.pose_surface_rms_mm.is_finite() => format!(
                            "  pose {:.1} mm ({} {:.0})",
                            r.pose_surface_rms_mm, b.bone, b.surface_mm
                        ),
                        _ => String::new(),
                    };
                    // A fit `populace normalize` would say to check ([`FitReport::concerns`]).
                    let check = !r.concerns().is_empty();
                    (
                        format!(
                            "{}fit {:.1}/{:.1} mm  lm {:.1} mm{pose}",
                            if check { "CHECK " } else { "" },
                            r.to_example.mean_mm,
                            r.to_example.p95_mm,
                            r.landmark_rms_mm
                        ),
                        if check { th.warn() } else { th.ok() },
                    )
                }
                ExampleStatus::Failed(why) => {
                    let first = why.lines().next().unwrap_or_default();
                    (format!("FAILED {first}"), th.error())
                }
            };
            let status: String = status.chars().take(width.saturating_sub(16)).collect();
            Line::from(vec![
                Span::styled(name, if sel { th.selected() } else { th.text() }),
                Span::raw(" "),
                Span::styled(status, style),
            ])
        })
        .collect()
}

fn jobs(app: &App, area: Rect, buf: &mut Buffer) {
    let th = &app.theme;
    let running = app.jobs.running();
    if running.is_empty() {
        Paragraph::new(Line::styled("no jobs running", th.dim())).render(area, buf);
        return;
    }
    let now = Instant::now();
    for (i, r) in running.iter().enumerate().take(area.height as usize) {
        let row = Rect::new(area.x, area.y + i as u16, area.width, 1);
        let eta = r.eta(now).map_or(String::new(), |d| {
            format!(" eta {:.0} s", d.as_secs_f64().ceil())
        });
        let label = format!(
            "{} · {} {}/{}{eta}",
            r.task.title(),
            r.progress.message,
            r.progress.done,
            r.progress.total
        );
        Gauge::default()
            .ratio(r.progress.fraction())
            .label(Span::raw(label))
            .gauge_style(th.warn())
            .render(row, buf);
    }
}

fn log_lines(app: &App, n: usize) -> Vec<Line<'static>> {
    let th = &app.theme;
    let log = app.session.log();
    let start = log.len().saturating_sub(n);
    log[start..]
        .iter()
        .map(|l| {
            let text = l.text.lines().collect::<Vec<_>>().join(" · ");
            Line::styled(
                text,
                if l.level == Level::Error {
                    th.error()
                } else {
                    th.text()
                },
            )
        })
        .collect()
}

/// Draws the pipeline screen.
pub fn render(app: &App, area: Rect, buf: &mut Buffer) {
    let wide = area.width >= 120 && area.height >= 30;
    let summary = summary(app, wide);
    let jobs_h = app.jobs.running().len().clamp(1, 4) as u16;
    if wide {
        let [left, right] =
            Layout::horizontal([Constraint::Percentage(50), Constraint::Percentage(50)])
                .areas(area);
        let b = boxed("Examples", app);
        let inner = b.inner(left);
        b.render(left, buf);
        Paragraph::new(example_lines(
            app,
            inner.height as usize,
            inner.width as usize,
        ))
        .render(inner, buf);
        let [top, jb, lg] = Layout::vertical([
            Constraint::Length(summary.len() as u16 + 2),
            Constraint::Length(jobs_h + 2),
            Constraint::Min(3),
        ])
        .areas(right);
        Paragraph::new(summary)
            .wrap(Wrap { trim: true })
            .block(boxed("Project", app))
            .render(top, buf);
        let b = boxed("Jobs", app);
        let inner = b.inner(jb);
        b.render(jb, buf);
        jobs(app, inner, buf);
        let b = boxed("Log", app);
        let inner = b.inner(lg);
        b.render(lg, buf);
        Paragraph::new(log_lines(app, inner.height as usize))
            .wrap(Wrap { trim: true })
            .render(inner, buf);
        return;
    }
    let [top, list, jb, lg] = Layout::vertical([
        Constraint::Length(summary.len() as u16),
        Constraint::Min(3),
        Constraint::Length(jobs_h),
        Constraint::Length(2),
    ])
    .areas(area);
    Paragraph::new(summary).render(top, buf);
    let b = Block::default()
        .borders(Borders::TOP)
        .title(Span::styled("Examples", app.theme.title()));
    let inner = b.inner(list);
    b.render(list, buf);
    Paragraph::new(example_lines(
        app,
        inner.height as usize,
        inner.width as usize,
    ))
    .render(inner, buf);
    jobs(app, jb, buf);
    Paragraph::new(log_lines(app, 2)).render(lg, buf);
}
