//! Colours: what the terminal can show (24-bit, 256 colours, or nothing under `NO_COLOR`), and
//! the styles of the panels.

use crate::render::cells::{CellColor, ColorMode};
use crate::render::{RenderOptions, Rgb};
use ratatui::style::{Color, Modifier, Style};

/// The workstation's colours.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Theme {
    /// What the terminal shows.
    pub mode: ColorMode,
}

impl Theme {
    /// From the environment: `NO_COLOR` (set and not empty) turns colour off (<https://no-color.org>);
    /// `COLORTERM=truecolor|24bit` gives 24-bit colour; otherwise the 256-colour palette, which
    /// every terminal an artist uses over SSH shows (and tmux passes through).
    pub fn from_env() -> Theme {
        let var = |k: &str| std::env::var(k).unwrap_or_default();
        Theme::detect(&var("NO_COLOR"), &var("COLORTERM"))
    }

    /// The decision of [`Theme::from_env`] on given values.
    pub fn detect(no_color: &str, colorterm: &str) -> Theme {
        let mode = if !no_color.is_empty() {
            ColorMode::None
        } else if matches!(colorterm, "truecolor" | "24bit") {
            ColorMode::TrueColor
        } else {
            ColorMode::Ansi256
        };
        Theme { mode }
    }

    /// No colour at all (snapshot tests, `NO_COLOR`).
    pub fn plain() -> Theme {
        Theme {
            mode: ColorMode::None,
        }
    }

    fn color(&self, c: Color) -> Style {
        match self.mode {
            ColorMode::None => Style::default(),
            _ => Style::default().fg(c),
        }
    }

    /// Plain text.
    pub fn text(&self) -> Style {
        Style::default()
    }

    /// Secondary text (units, hints).
    pub fn dim(&self) -> Style {
        match self.mode {
            ColorMode::None => Style::default(),
            _ => Style::default().fg(Color::DarkGray),
        }
    }

    /// Titles and the current tab.
    pub fn title(&self) -> Style {
        self.color(Color::Cyan).add_modifier(Modifier::BOLD)
    }

    /// The selected row.
    pub fn selected(&self) -> Style {
        Style::default().add_modifier(Modifier::REVERSED)
    }

    /// Good news (normalized, converged).
    pub fn ok(&self) -> Style {
        self.color(Color::Green)
    }

    /// Work in progress or something to notice.
    pub fn warn(&self) -> Style {
        self.color(Color::Yellow)
    }

    /// Failures.
    pub fn error(&self) -> Style {
        self.color(Color::Red).add_modifier(Modifier::BOLD)
    }

    /// Keys in the help bar.
    pub fn key(&self) -> Style {
        self.color(Color::Cyan).add_modifier(Modifier::BOLD)
    }

    /// A plot's series colour by index.
    pub fn series(&self, i: usize) -> Style {
        const C: [Color; 5] = [
            Color::Cyan,
            Color::Yellow,
            Color::Magenta,
            Color::Green,
            Color::Red,
        ];
        self.color(C[i % C.len()])
    }

    /// Render options for the preview: a dark gradient in colour; in monochrome a black
    /// ground with no floor, so the body is what shows bright.
    pub fn render_options(&self, width: u32, height: u32) -> RenderOptions {
        let mut o = RenderOptions::sized(width, height);
        o.supersample = 2;
        if self.mode == ColorMode::None {
            o.background = (Rgb::BLACK, Rgb::BLACK);
            o.floor = crate::render::Floor::None;
            o.color = Rgb(235, 235, 235);
            o.wire_color = Rgb::BLACK;
        } else {
            o.background = (Rgb(28, 30, 36), Rgb(70, 74, 84));
        }
        o
    }
}

/// A renderer cell colour as a terminal colour.
pub fn cell_color(c: CellColor) -> Color {
    match c {
        CellColor::Rgb(r, g, b) => Color::Rgb(r, g, b),
        CellColor::Indexed(i) => Color::Indexed(i),
        CellColor::Default => Color::Reset,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn no_color_wins_and_truecolor_is_asked_for() {
        assert_eq!(Theme::detect("1", "truecolor").mode, ColorMode::None);
        assert_eq!(Theme::detect("", "truecolor").mode, ColorMode::TrueColor);
        assert_eq!(Theme::detect("", "24bit").mode, ColorMode::TrueColor);
        assert_eq!(Theme::detect("", "").mode, ColorMode::Ansi256);
        assert_eq!(Theme::plain().error().fg, None);
        assert_eq!(Theme::detect("", "").error().fg, Some(Color::Red));
    }
}
