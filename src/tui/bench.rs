//! `--bench-frames N`: replays slider moves on the preview screen and times each frame, the
//! way the terminal would get it: apply the command (re-synthesize, re-measure, and for a
//! measurement the constrained solve), draw (render, half blocks, widgets), and ratatui's diff
//! and escape-code output through the crossterm backend into a byte counter.

use super::app::{App, Screen};
use super::console::Commands;
use super::jobs::Jobs;
use super::theme::Theme;
use crate::command::Command;
use crate::error::{Error, Result};
use crate::session::Session;
use crate::session::body::ParamKind;
use ratatui::backend::CrosstermBackend;
use ratatui::layout::Rect;
use ratatui::{Terminal, TerminalOptions, Viewport};
use std::fmt;
use std::sync::Arc;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::Instant;

/// Counts bytes written (the terminal's share of a frame).
#[derive(Debug, Default, Clone)]
struct Counter(Arc<AtomicUsize>);

impl std::io::Write for Counter {
    fn write(&mut self, b: &[u8]) -> std::io::Result<usize> {
        self.0.fetch_add(b.len(), Ordering::Relaxed);
        Ok(b.len())
    }
    fn flush(&mut self) -> std::io::Result<()> {
        Ok(())
    }
}

/// Timings of one kind of move, in milliseconds.
#[derive(Debug, Clone, PartialEq)]
pub struct Timings {
    /// What was moved.
    pub kind: &'static str,
    /// Apply (synthesis, measurement, solve) per frame.
    pub apply_ms: Vec<f64>,
    /// Draw and terminal output per frame.
    pub draw_ms: Vec<f64>,
    /// Bytes sent to the terminal per frame.
    pub bytes: Vec<usize>,
}

impl Timings {
    fn new(kind: &'static str) -> Timings {
        Timings {
            kind,
            apply_ms: Vec::new(),
            draw_ms: Vec::new(),
            bytes: Vec::new(),
        }
    }

    /// Whole frames (apply + draw), in milliseconds.
    pub fn frame_ms(&self) -> Vec<f64> {
        self.apply_ms
            .iter()
            .zip(&self.draw_ms)
            .map(|(a, d)| a + d)
            .collect()
    }
}

/// Median, 95th percentile and largest of `v`.
pub fn quantiles(v: &[f64]) -> (f64, f64, f64) {
    if v.is_empty() {
        return (f64::NAN, f64::NAN, f64::NAN);
    }
    let mut s = v.to_vec();
    s.sort_by(f64::total_cmp);
    let at = |q: f64| s[((s.len() as f64 * q).ceil() as usize).clamp(1, s.len()) - 1];
    (at(0.5), at(0.95), s[s.len() - 1])
}

/// What a bench run measured.
#[derive(Debug, Clone, PartialEq)]
pub struct FrameReport {
    /// Terminal size.
    pub size: (u16, u16),
    /// Vertices of the body.
    pub vertices: usize,
    /// Kept components.
    pub components: usize,
    /// How the preview reached the terminal: `cells`, `kitty`, `sixel` or `iterm2`.
    pub protocol: &'static str,
    /// One entry per kind of move.
    pub timings: Vec<Timings>,
}

impl fmt::Display for FrameReport {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        writeln!(
            f,
            "frames at {}x{} cells ({}), {} vertices, {} components (ms: median / p95 / max)",
            self.size.0, self.size.1, self.protocol, self.vertices, self.components
        )?;
        for t in &self.timings {
            let (a, b, c) = quantiles(&t.frame_ms());
            let (aa, ab, _) = quantiles(&t.apply_ms);
            let (da, db, _) = quantiles(&t.draw_ms);
            let bytes = t.bytes.iter().sum::<usize>() / t.bytes.len().max(1);
            writeln!(
                f,
                "  {:<22} {:>4} frames  frame {a:6.2} / {b:6.2} / {c:6.2}   apply {aa:6.2} / {ab:6.2}   draw {da:6.2} / {db:6.2}   {bytes} B/frame",
                t.kind,
                t.apply_ms.len()
            )?;
        }
        Ok(())
    }
}

/// Replays `frames` slider moves on `session` at `size` and times them: three of four move a
/// component (bouncing by 0.3 sigma), one of four moves `stature` (the constrained solve) by
/// one centimetre.
///
/// # Errors
/// [`Error::Invalid`] when the session has no database.
///
/// # Performance
/// This is the measurement; see BENCHMARKS.md, `## Workstation`.
pub fn bench_frames(
    session: Session,
    frames: usize,
    size: (u16, u16),
    theme: Theme,
    graphics: Option<super::graphics::Graphics>,
) -> Result<FrameReport> {
    let sp = session.space().ok_or_else(|| {
        Error::invalid(
            "--bench-frames",
            "the session has no database",
            "open a database file or a folder with populace.safetensors",
        )
    })?;
    let k = sp.synth.space().dim();
    let param = sp
        .params
        .iter()
        .find(|p| p.kind == ParamKind::Measurement && p.name == "stature")
        .or_else(|| sp.params.iter().find(|p| p.kind == ParamKind::Measurement))
        .map(|p| p.name.clone());
    let vertices = sp.db.pca().vertex_count();
    let mut app = App::with(session, theme, Jobs::inline(), Box::new(Commands));
    app.screen = Screen::Preview;
    let protocol = graphics.as_ref().map_or("cells", |g| g.name());
    app.graphics = graphics;
    let area = Rect::new(0, 0, size.0, size.1);
    let counter = Counter::default();
    let mut term = Terminal::with_options(
        CrosstermBackend::new(counter.clone()),
        TerminalOptions {
            viewport: Viewport::Fixed(area),
        },
    )
    .map_err(|e| Error::io("bench terminal", e))?;
    let draw = |app: &App, term: &mut Terminal<CrosstermBackend<Counter>>| -> Result<usize> {
        let before = counter.0.load(Ordering::Relaxed);
        term.draw(|f| f.render_widget(app, f.area()))
            .map_err(|e| Error::io("bench terminal", e))?;
        Ok(counter.0.load(Ordering::Relaxed) - before)
    };
    draw(&app, &mut term)?;
    let mut comp = Timings::new("component (pcN ±0.3σ)");
    let mut meas = Timings::new("stature ±1 cm (solve)");
    for i in 0..frames {
        let sign = if (i / 8) % 2 == 0 { 1.0 } else { -1.0 };
        let (cmd, t) = match &param {
            Some(p) if i % 4 == 3 => (
                Command::NudgeParameter {
                    name: p.clone(),
                    by: sign,
                },
                &mut meas,
            ),
            _ => (
                Command::NudgeComponent {
                    index: (i / 2) % k.max(1),
                    by: 0.3 * sign,
                },
                &mut comp,
            ),
        };
        app.slider = match &cmd {
            Command::NudgeComponent { index, .. } => *index,
            _ => k,
        };
        let t0 = Instant::now();
        app.apply(cmd);
        let t1 = Instant::now();
        let bytes = draw(&app, &mut term)?;
        let t2 = Instant::now();
        t.apply_ms.push((t1 - t0).as_secs_f64() * 1e3);
        t.draw_ms.push((t2 - t1).as_secs_f64() * 1e3);
        t.bytes.push(bytes);
    }
    Ok(FrameReport {
        size,
        vertices,
        components: k,
        protocol,
        timings: [comp, meas]
            .into_iter()
            .filter(|t| !t.apply_ms.is_empty())
            .collect(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn quantiles_pick_order_statistics() {
        let v: Vec<f64> = (1..=100).map(f64::from).collect();
        assert_eq!(quantiles(&v), (50.0, 95.0, 100.0));
        assert!(quantiles(&[]).0.is_nan());
    }
}
