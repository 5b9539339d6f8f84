//! Terminal images for the preview: Kitty, Sixel or iTerm2 (through ratatui-image) where the
//! terminal has them, the renderer's own half-block cells everywhere else.
//!
//! `POPULACE_GRAPHICS` chooses: `auto` (the default: ask the terminal once at start, before any
//! key is read, and use a protocol only when it answers with one), `cells` (half blocks, never
//! ask), or `kitty` / `sixel` / `iterm2` (force one, for a terminal that supports it but does not
//! say so, e.g. behind a multiplexer). Half blocks stay the fallback because they are themed
//! (256 colours, NO_COLOR), cost 1-3 KB a frame over SSH, and work in every terminal.

use crate::render::Image;
use ratatui::layout::Rect;
use ratatui_image::Resize;
use ratatui_image::picker::cap_parser::QueryStdioOptions;
use ratatui_image::picker::{Picker, ProtocolType};
use ratatui_image::protocol::Protocol;

/// The environment variable that chooses the preview's image protocol.
pub const ENV: &str = "POPULACE_GRAPHICS";

/// How long the start-up query waits for the terminal's answer (ms). Terminals answer within
/// a few milliseconds locally; this leaves room for a slow SSH link without delaying the start
/// much where nothing answers.
const QUERY_TIMEOUT_MS: i32 = 400;

/// What `POPULACE_GRAPHICS` asks for.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Choice {
    /// Ask the terminal; use what it supports.
    Auto,
    /// Half-block cells, without asking.
    Cells,
    /// This protocol, without trusting the answer.
    Force(ProtocolType),
}

impl Choice {
    /// Parses a value of [`ENV`] (case-insensitive; empty means `auto`).
    ///
    /// # Errors
    /// The message to show for an unknown value.
    pub fn parse(s: &str) -> Result<Choice, String> {
        match s.trim().to_ascii_lowercase().as_str() {
            "" | "auto" => Ok(Choice::Auto),
            "cells" | "halfblocks" | "off" | "none" => Ok(Choice::Cells),
            "kitty" => Ok(Choice::Force(ProtocolType::Kitty)),
            "sixel" => Ok(Choice::Force(ProtocolType::Sixel)),
            "iterm2" => Ok(Choice::Force(ProtocolType::Iterm2)),
            other => Err(format!(
                "{ENV}={other:?} is not a choice: use auto, cells, kitty, sixel or iterm2"
            )),
        }
    }

    /// The choice in the environment.
    ///
    /// # Errors
    /// As [`Choice::parse`].
    pub fn from_env() -> Result<Choice, String> {
        Choice::parse(&std::env::var(ENV).unwrap_or_default())
    }
}

/// A terminal image protocol and the terminal's cell size in pixels.
#[derive(Debug, Clone)]
pub struct Graphics {
    picker: Picker,
}

impl Graphics {
    /// The protocol for `choice`. Asks the terminal (escape sequences on stdout, the answer on
    /// stdin), so it must run after raw mode is on and before any event is read. `None` means
    /// half-block cells.
    pub fn detect(choice: Choice) -> Option<Graphics> {
        let query = || {
            Picker::from_query_stdio_with_options(QueryStdioOptions {
                timeout_ms: QUERY_TIMEOUT_MS,
                // Raw RGBA is about 4 MB a frame at 160x48 cells; deflated, the flat
                // background leaves a fraction of it, which is what an SSH link needs.
                kitty_compression: true,
                ..QueryStdioOptions::default()
            })
            .ok()
        };
        match choice {
            Choice::Cells => None,
            Choice::Auto => query()
                .filter(|p| p.protocol_type() != ProtocolType::Halfblocks)
                .map(|picker| Graphics { picker }),
            Choice::Force(t) => {
                let mut picker = query().unwrap_or_else(Picker::halfblocks);
                picker.set_protocol_type(t);
                Some(Graphics { picker })
            }
        }
    }

    /// `protocol` with cells of `font` pixels (width, height), without asking the terminal
    /// (the frame benchmark and tests).
    pub fn assumed(protocol: ProtocolType, font: (u16, u16)) -> Graphics {
        #[allow(deprecated)] // The replacement asks the terminal, which this must not.
        let mut picker = Picker::from_fontsize(font.into());
        picker.set_protocol_type(protocol);
        Graphics { picker }
    }

    /// The protocol's name, for the status line and reports.
    pub fn name(&self) -> &'static str {
        match self.picker.protocol_type() {
            ProtocolType::Kitty => "kitty",
            ProtocolType::Sixel => "sixel",
            ProtocolType::Iterm2 => "iterm2",
            ProtocolType::Halfblocks => "cells",
        }
    }

    /// The image size (pixels) that fills `cols` x `rows` cells.
    pub fn pixels(&self, cols: u16, rows: u16) -> (u32, u32) {
        let f = self.picker.font_size();
        (
            u32::from(cols) * u32::from(f.width.max(1)),
            u32::from(rows) * u32::from(f.height.max(1)),
        )
    }

    /// `img` encoded for the terminal, to fill `area`.
    ///
    /// # Errors
    /// The encoder's message.
    pub fn picture(&self, img: &Image, area: Rect) -> Result<Protocol, String> {
        let rgba = image::RgbaImage::from_raw(img.width(), img.height(), img.data().to_vec())
            .ok_or_else(|| "preview image of the wrong size".to_string())?;
        self.picker
            .new_protocol(
                image::DynamicImage::ImageRgba8(rgba),
                area.as_size(),
                Resize::Fit(None),
            )
            .map_err(|e| format!("terminal image ({}): {e}", self.name()))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_environment_choice_parses_and_rejects_with_the_choices() {
        assert_eq!(Choice::parse("").unwrap(), Choice::Auto);
        assert_eq!(
            Choice::parse(" Kitty ").unwrap(),
            Choice::Force(ProtocolType::Kitty)
        );
        assert_eq!(Choice::parse("cells").unwrap(), Choice::Cells);
        let e = Choice::parse("vt340").unwrap_err();
        assert!(
            e.contains("POPULACE_GRAPHICS") && e.contains("sixel"),
            "{e}"
        );
        assert!(Graphics::detect(Choice::Cells).is_none());
    }

    #[test]
    fn a_frame_becomes_a_kitty_and_a_sixel_picture_of_the_area() {
        let mut img = crate::render::blank(80, 60, crate::render::Rgb(20, 30, 40)).unwrap();
        for px in img.data_mut().chunks_exact_mut(4).skip(1000).take(500) {
            px[..3].copy_from_slice(&[250, 200, 10]);
        }
        for (proto, name) in [
            (ProtocolType::Kitty, "kitty"),
            (ProtocolType::Sixel, "sixel"),
        ] {
            let g = Graphics::assumed(proto, (8, 12));
            assert_eq!((g.name(), g.pixels(10, 5)), (name, (80, 60)));
            let p = g.picture(&img, Rect::new(0, 0, 10, 5)).unwrap();
            let mut buf = ratatui::buffer::Buffer::empty(Rect::new(0, 0, 12, 6));
            ratatui::widgets::Widget::render(
                ratatui_image::Image::new(&p),
                Rect::new(0, 0, 10, 5),
                &mut buf,
            );
            // The picture's escape sequence sits in the area's cells.
            let text: String = buf.content.iter().map(|c| c.symbol()).collect();
            let marker = if proto == ProtocolType::Kitty {
                "\x1b_G"
            } else {
                "\x1bP"
            };
            assert!(text.contains(marker), "{name}: no image sequence");
        }
    }
}
