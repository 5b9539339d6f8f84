//! The frame: tabs, the screen, a status line and the help bar (from the key table), with the
//! full key list over it on `?`. `impl Widget for &App`: drawing only reads the state.

use super::app::{App, Areas, Screen};
use super::keys;
use super::{pipeline, plots, preview, sliders};
use ratatui::buffer::Buffer;
use ratatui::layout::{Constraint, Layout, Rect};
use ratatui::text::{Line, Span};
use ratatui::widgets::{Block, Borders, Clear, Paragraph, Widget};

impl Widget for &App {
    fn render(self, area: Rect, buf: &mut Buffer) {
        let [tabs, body, status, bar] = Layout::vertical([
            Constraint::Length(1),
            Constraint::Min(4),
            Constraint::Length(1),
            Constraint::Length(1),
        ])
        .areas(area);
        self.areas.set(Areas::default());
        render_tabs(self, tabs, buf);
        match self.screen {
            Screen::Pipeline => pipeline::render(self, body, buf),
            Screen::Preview => render_preview(self, body, buf),
            Screen::Plots => plots::render(self, body, buf),
            Screen::Console => render_console(self, body, buf),
        }
        render_status(self, status, buf);
        render_bar(self, bar, buf);
        if self.help {
            render_help(self, body, buf);
        }
    }
}

fn render_tabs(app: &App, area: Rect, buf: &mut Buffer) {
    let th = &app.theme;
    let name = app
        .session
        .dir()
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_else(|| app.session.dir().display().to_string());
    let mut spans = vec![Span::styled(format!("populace · {name} "), th.title())];
    for (i, s) in Screen::ALL.iter().enumerate() {
        let label = format!(" {} {} ", i + 1, s.title());
        spans.push(Span::styled(
            label,
            if *s == app.screen {
                th.selected()
            } else {
                th.dim()
            },
        ));
    }
    if app.resynth.busy() {
        spans.push(Span::styled("  re-synthesizing", th.warn()));
    }
    let n = app.jobs.running().len();
    if n > 0 {
        spans.push(Span::styled(format!("  {n} job(s) running"), th.warn()));
    }
    Paragraph::new(Line::from(spans)).render(area, buf);
}

fn render_status(app: &App, area: Rect, buf: &mut Buffer) {
    let th = &app.theme;
    let line = match &app.status {
        Some((true, t)) => Line::styled(t.lines().collect::<Vec<_>>().join(" · "), th.error()),
        Some((false, t)) => Line::styled(t.clone(), th.text()),
        None => Line::styled("ready", th.dim()),
    };
    Paragraph::new(line).render(area, buf);
}

fn render_bar(app: &App, area: Rect, buf: &mut Buffer) {
    let th = &app.theme;
    let mut spans = Vec::new();
    let mut used = 0usize;
    for b in keys::listed(app.screen, true) {
        let w = b.label.chars().count() + b.help.chars().count() + 3;
        if used + w > area.width as usize {
            break;
        }
        used += w;
        spans.push(Span::styled(b.label, th.key()));
        spans.push(Span::raw(format!(" {}  ", b.help)));
    }
    Paragraph::new(Line::from(spans)).render(area, buf);
}

fn render_help(app: &App, area: Rect, buf: &mut Buffer) {
    let th = &app.theme;
    let items = keys::listed(app.screen, false);
    // Two columns when one would not fit the height.
    let inner_h = area.height.saturating_sub(2).max(1) as usize;
    let cols = if items.len() > inner_h && area.width >= 60 {
        2
    } else {
        1
    };
    let per_col = items.len().div_ceil(cols);
    let w = area.width.min(if cols == 2 { 100 } else { 50 });
    let h = (per_col as u16 + 2).min(area.height);
    let r = Rect::new(area.x + (area.width - w) / 2, area.y, w, h);
    Clear.render(r, buf);
    let block = Block::default().borders(Borders::ALL).title(Span::styled(
        format!("Keys: {} (any key closes)", app.screen.title()),
        th.title(),
    ));
    let inner = block.inner(r);
    block.render(r, buf);
    let parts = Layout::horizontal(vec![Constraint::Ratio(1, cols as u32); cols]).split(inner);
    for (c, part) in parts.iter().enumerate() {
        let lines: Vec<Line> = items
            .iter()
            .skip(c * per_col)
            .take(per_col)
            .map(|b| {
                Line::from(vec![
                    Span::styled(format!("{:>11}  ", b.label), th.key()),
                    Span::raw(b.help),
                ])
            })
            .collect();
        Paragraph::new(lines).render(*part, buf);
    }
}

fn render_preview(app: &App, area: Rect, buf: &mut Buffer) {
    // The image gets a bit over half the width; the sliders need about 40 columns.
    let side = (area.width * 9 / 20).clamp(38.min(area.width), 72);
    let [img, panel] =
        Layout::horizontal([Constraint::Min(10), Constraint::Length(side)]).areas(area);
    let [cap, pic] = Layout::vertical([Constraint::Length(1), Constraint::Min(1)]).areas(img);
    let caption = preview::render(app, pic, buf);
    let mut a = app.areas.get();
    a.preview = pic;
    app.areas.set(a);
    let t = &app.toggles;
    let flags: Vec<&str> = [
        (t.wireframe, "wire"),
        (t.landmarks, "landmarks"),
        (t.contours, "contours"),
        (t.flat, "flat"),
    ]
    .iter()
    .filter(|(on, _)| *on)
    .map(|(_, n)| *n)
    .collect();
    let mut cap_text = format!("{} {}", app.source.caption(), caption_rest(&caption));
    if !flags.is_empty() {
        cap_text.push_str(&format!(" [{}]", flags.join(" ")));
    }
    Paragraph::new(Line::styled(cap_text, app.theme.dim())).render(cap, buf);
    let n = app.slider_count();
    let title = if n == 0 {
        "Sliders".to_string()
    } else {
        format!("Sliders {}/{n}", app.slider + 1)
    };
    let b = Block::default()
        .borders(Borders::LEFT | Borders::TOP)
        .title(Span::styled(title, app.theme.title()));
    let inner = b.inner(panel);
    b.render(panel, buf);
    let [list, sum] = Layout::vertical([Constraint::Min(1), Constraint::Length(1)]).areas(inner);
    sliders::render(app, list, buf);
    Paragraph::new(Line::styled(sliders::summary(app), app.theme.dim())).render(sum, buf);
}

/// The caption without the source's own name (it is shown first).
fn caption_rest(c: &str) -> String {
    c.split_once(' ')
        .map(|(_, r)| format!("· {r}"))
        .unwrap_or_default()
}

fn render_console(app: &App, area: Rect, buf: &mut Buffer) {
    let th = &app.theme;
    let c = &app.console;
    let input_lines = c.pending.len() as u16 + 1;
    let [out, inp] = Layout::vertical([
        Constraint::Min(1),
        Constraint::Length(input_lines.min(area.height / 2)),
    ])
    .areas(area);
    let block = Block::default().borders(Borders::TOP).title(Span::styled(
        if c.busy() {
            "Console (running: Esc cancels)".to_string()
        } else {
            format!("Console ({} lines)", c.output.len())
        },
        th.title(),
    ));
    let inner = block.inner(out);
    block.render(out, buf);
    // Wrap here, so the newest lines are the ones that show at the bottom.
    let h = inner.height as usize;
    let w = inner.width.max(1) as usize;
    let end = c.output.len().saturating_sub(c.scroll);
    let mut rows: Vec<Line> = Vec::new();
    for l in c.output[..end].iter().rev() {
        let st = if l.error {
            th.error()
        } else if l.input {
            th.key()
        } else {
            th.text()
        };
        let chars: Vec<char> = l.text.chars().collect();
        let pieces: Vec<String> = if chars.is_empty() {
            vec![String::new()]
        } else {
            chars.chunks(w).map(|p| p.iter().collect()).collect()
        };
        for p in pieces.into_iter().rev() {
            rows.push(Line::styled(p, st));
        }
        if rows.len() >= h {
            break;
        }
    }
    rows.truncate(h);
    rows.reverse();
    Paragraph::new(rows).render(inner, buf);
    let mut ilines: Vec<Line> = c
        .pending
        .iter()
        .enumerate()
        .map(|(i, l)| {
            let p = if i == 0 { c.prompt_first() } else { c.prompt() };
            Line::from(vec![Span::styled(p, th.key()), Span::raw(l.clone())])
        })
        .collect();
    ilines.push(Line::from(vec![
        Span::styled(c.prompt(), th.key()),
        Span::raw(c.input.clone()),
    ]));
    Paragraph::new(ilines).render(inp, buf);
    // The cursor as a reversed cell (the real cursor stays hidden).
    let px = inp.x + c.prompt().chars().count() as u16 + c.cursor as u16;
    let py = inp.y + inp.height.saturating_sub(1);
    if let Some(cell) = buf.cell_mut((px.min(inp.right().saturating_sub(1)), py)) {
        cell.set_style(th.selected());
    }
}
