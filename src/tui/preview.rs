//! The preview: the software-rasterized model as half-block cells (two pixels per cell, 2x2
//! supersampled), orbited, zoomed and panned; the current body (optionally walking), an
//! example, an example beside its normalized fit, or the reference. Frames are cached on
//! everything they depend on, so a redraw without a change costs a copy.

use super::app::{App, Toggles};
use super::theme::cell_color;
use crate::geom::{Aabb, Real, Vec3};
use crate::mesh::Mesh;
use crate::model::Model;
use crate::render::cells::{Cells, ColorMode, halfblocks};
use crate::render::{Camera, Layer, Rgb, View, render_layers};
use ratatui::buffer::Buffer;
use ratatui::layout::Rect;
use ratatui::style::Style;
use ratatui::text::Line;
use ratatui::widgets::{Paragraph, Widget, Wrap};
use std::sync::Arc;

/// The clip played on the body.
pub const WALK: &str = "walk";

/// Camera orbit relative to the fitted front view.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Orbit {
    /// Extra yaw (radians).
    pub yaw: Real,
    /// Extra pitch (radians).
    pub pitch: Real,
    /// Zoom factor (> 1 closer).
    pub zoom: Real,
    /// Pan as fractions of the view's height (right, up).
    pub pan: (Real, Real),
}

impl Default for Orbit {
    fn default() -> Self {
        Orbit {
            yaw: 0.0,
            pitch: 0.0,
            zoom: 1.0,
            pan: (0.0, 0.0),
        }
    }
}

impl Orbit {
    /// Keeps zoom and pitch in sane ranges.
    pub fn clamp(&mut self) {
        self.zoom = self.zoom.clamp(0.2, 20.0);
        self.pitch = self.pitch.clamp(-1.4, 1.4);
    }

    /// The camera for `bounds` in an image of aspect `aspect`.
    pub fn camera(&self, bounds: &Aabb, aspect: Real) -> Camera {
        let mut c = Camera::fit(bounds, View::Front, aspect);
        c.rotate(self.yaw, self.pitch);
        c.refit(bounds, aspect);
        let h = bounds.diagonal().max(1e-6);
        c.pan(self.pan.0 * h, self.pan.1 * h);
        c.zoom(self.zoom);
        c
    }
}

/// What the preview shows.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub enum Source {
    /// The body on the sliders.
    #[default]
    Body,
    /// The selected example as loaded.
    Example,
    /// The selected example beside its normalized fit.
    Compare,
    /// The reference.
    Reference,
}

impl Source {
    /// The next source in the cycle.
    pub fn next(self) -> Source {
        match self {
            Source::Body => Source::Example,
            Source::Example => Source::Compare,
            Source::Compare => Source::Reference,
            Source::Reference => Source::Body,
        }
    }

    /// A caption.
    pub fn caption(self) -> &'static str {
        match self {
            Source::Body => "body",
            Source::Example => "example",
            Source::Compare => "example | fit",
            Source::Reference => "reference",
        }
    }
}

#[derive(Debug, Clone, PartialEq)]
struct Key {
    revision: u64,
    source: Source,
    example: usize,
    orbit: [u64; 5],
    toggles: Toggles,
    time: Option<u64>,
    size: (u16, u16),
    mode: ColorMode,
}

/// The last frame and what it was made of.
#[derive(Default)]
pub struct PreviewCache {
    key: Option<Key>,
    frame: Option<Result<Drawn, String>>,
    caption: String,
    /// The camera of the last frame and its image size in pixels (for the mouse).
    pub(super) camera: Option<(Camera, u32, u32)>,
}

/// A frame as the terminal gets it.
enum Drawn {
    /// Half-block cells.
    Cells(Cells),
    /// A Kitty / Sixel / iTerm2 picture.
    Picture(ratatui_image::protocol::Protocol),
}

impl std::fmt::Debug for PreviewCache {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("PreviewCache")
            .field("key", &self.key)
            .field("caption", &self.caption)
            .finish_non_exhaustive()
    }
}

/// The meshes of a source, with colours and offsets, and a caption.
struct Scene {
    meshes: Vec<(Arc<Model>, Option<Mesh>, Rgb, Vec3)>,
    bounds: Aabb,
    caption: String,
}

fn scene(app: &App) -> Result<Scene, String> {
    let s = &app.session;
    let ex = s.examples().get(app.example);
    let one = |m: Arc<Model>, caption: String| {
        let bounds = m.mesh.bounds();
        Scene {
            meshes: vec![(m, None, Rgb::CLAY, Vec3::zeros())],
            bounds,
            caption,
        }
    };
    match app.source {
        Source::Body => {
            let m = s
                .body()
                .model
                .clone()
                .ok_or("no body yet: normalize (N) and analyze (a) on screen 1")?;
            let bounds = m.mesh.bounds();
            let posed = match app.play {
                Some(t) => {
                    let d = m.clip(WALK).map_or(1.0, |c| c.duration().max(1e-3));
                    Some(
                        m.animated_mesh(WALK, t.rem_euclid(d))
                            .map_err(|e| e.to_string())?,
                    )
                }
                None => None,
            };
            let caption = match app.play {
                Some(t) => format!("body · walk {t:.1} s"),
                None => "body".into(),
            };
            // The camera is fitted to the rest pose so the walk does not shake it.
            Ok(Scene {
                meshes: vec![(m, posed, Rgb::CLAY, Vec3::zeros())],
                bounds,
                caption,
            })
        }
        Source::Reference => {
            let (_, r) = s.reference().ok_or("no reference loaded")?;
            Ok(one(Arc::new(r.clone()), "reference".into()))
        }
        Source::Example => {
            let e = ex.ok_or("no examples")?;
            let m = e.model.clone().ok_or(format!("{} did not load", e.name))?;
            Ok(one(m, format!("example {}", e.name)))
        }
        Source::Compare => {
            let e = ex.ok_or("no examples")?;
            let m = e.model.clone().ok_or(format!("{} did not load", e.name))?;
            let fit = e.fit().ok_or(format!(
                "{} is not normalized yet (key n on screen 1)",
                e.name
            ))?;
            // The fitted reference in the example's own pose when it is known, else the
            // normalized rest shape.
            let (fit_model, label) = match &fit.fitted {
                Some(p) => {
                    let mut fm = fit.model.clone();
                    fm.mesh = fm
                        .mesh
                        .with_positions(p.clone())
                        .map_err(|e| e.to_string())?;
                    if let Some(l) = &mut fm.landmarks {
                        l.contours.clear();
                    }
                    (fm, "fit")
                }
                None => (fit.model.clone(), "normalized"),
            };
            let b = m.mesh.bounds();
            let w = (b.max.x - b.min.x).max(0.2) * 1.15;
            let fb = fit_model.mesh.bounds();
            let off = Vec3::new(b.max.x - fb.min.x + w * 0.1, 0.0, 0.0);
            let mut bounds = b;
            bounds.grow(&(fb.min + off));
            bounds.grow(&(fb.max + off));
            Ok(Scene {
                meshes: vec![
                    (m, None, Rgb::CLAY, Vec3::zeros()),
                    (Arc::new(fit_model), None, Rgb::STEEL, off),
                ],
                bounds,
                caption: format!("{} | {label}", e.name),
            })
        }
    }
}

fn draw_frame(
    app: &App,
    cols: u16,
    rows: u16,
    camera: &mut Option<(Camera, u32, u32)>,
) -> (Result<Drawn, String>, String) {
    let sc = match scene(app) {
        Ok(s) => s,
        Err(e) => return (Err(e), String::new()),
    };
    let graphics = app
        .graphics
        .as_ref()
        .filter(|_| app.theme.mode != ColorMode::None);
    let (w, h) = graphics.map_or((cols as u32, rows as u32 * 2), |g| g.pixels(cols, rows));
    let mut opts = app.theme.render_options(w, h);
    if graphics.is_some() {
        // Terminal pixels are fine enough without supersampling.
        opts.supersample = 1;
    }
    opts.wireframe = app.toggles.wireframe;
    opts.landmarks = app.toggles.landmarks;
    opts.contours = app.toggles.contours;
    let cam = app.orbit.camera(&sc.bounds, opts.aspect());
    *camera = Some((cam, w, h));
    let layers: Vec<Layer> = sc
        .meshes
        .iter()
        .map(|(m, posed, color, off)| {
            let mesh = posed.as_ref().unwrap_or(&m.mesh);
            let l = match &m.landmarks {
                Some(lm) => Layer::annotated(mesh, lm),
                None => Layer::new(mesh),
            };
            // The body shows its base-colour texture (clay with `f`); a fit drawn beside it
            // stays steel.
            let l = if *color == Rgb::CLAY && !app.toggles.flat {
                l.with_texture(crate::render::texture::Textured::of(m).map(Arc::new))
            } else {
                l
            };
            l.with_color(*color).with_offset(*off)
        })
        .collect();
    let mut img = match render_layers(&layers, &cam, &opts) {
        Ok(i) => i,
        Err(e) => return (Err(e.to_string()), sc.caption),
    };
    if let Some(g) = graphics {
        let caption = format!("{} · {}", sc.caption, g.name());
        return (
            g.picture(&img, Rect::new(0, 0, cols, rows))
                .map(Drawn::Picture),
            caption,
        );
    }
    if app.theme.mode == ColorMode::None {
        silhouette(&mut img);
    }
    (
        Ok(Drawn::Cells(halfblocks(
            &img,
            cols as usize,
            rows as usize,
            app.theme.mode,
        ))),
        sc.caption,
    )
}

/// Without colour the cells show shape by brightness: every pixel that is not the black
/// ground becomes white, so shading cannot break the silhouette (wire edges and the ground
/// stay black).
fn silhouette(img: &mut crate::render::Image) {
    for px in img.data_mut().chunks_exact_mut(4) {
        let on = px[0] as u32 + px[1] as u32 + px[2] as u32 > 24;
        let v = if on { 255 } else { 0 };
        px[..3].fill(v);
    }
}

/// Draws the preview into `area` of `buf`; returns its caption.
pub fn render(app: &App, area: Rect, buf: &mut Buffer) -> String {
    if area.width == 0 || area.height == 0 {
        return String::new();
    }
    let o = &app.orbit;
    let key = Key {
        revision: app.session.revision(),
        source: app.source,
        example: app.example,
        orbit: [o.yaw, o.pitch, o.zoom, o.pan.0, o.pan.1].map(f64::to_bits),
        toggles: app.toggles,
        // The walk advances in 1/30 s steps.
        time: app.play.map(|t| (t * 30.0) as u64),
        size: (area.width, area.height),
        mode: app.theme.mode,
    };
    let mut cache = app.cache.borrow_mut();
    if cache.key.as_ref() != Some(&key) {
        let mut camera = None;
        let (frame, caption) = draw_frame(app, area.width, area.height, &mut camera);
        cache.camera = camera;
        cache.frame = Some(frame);
        cache.caption = caption;
        cache.key = Some(key);
    }
    match &cache.frame {
        Some(Ok(Drawn::Cells(cells))) => {
            blit(cells, area, buf);
            if let Some(c) = &cache.camera {
                super::marks::overlay(app, c, area, buf);
            }
        }
        Some(Ok(Drawn::Picture(p))) => ratatui_image::Image::new(p).render(area, buf),
        Some(Err(msg)) => {
            Paragraph::new(Line::styled(msg.clone(), app.theme.dim()))
                .wrap(Wrap { trim: true })
                .render(area, buf);
        }
        None => {}
    }
    match app.mark() {
        Some((name, i, n)) if app.toggles.landmarks => {
            format!("{} · ◆ {name} {}/{n}", cache.caption, i + 1)
        }
        _ => cache.caption.clone(),
    }
}

/// Copies cells into the buffer.
fn blit(cells: &Cells, area: Rect, buf: &mut Buffer) {
    for y in 0..cells.rows.min(area.height as usize) {
        for (x, c) in cells.row(y).iter().enumerate().take(area.width as usize) {
            let mut s = Style::default();
            let fg = cell_color(c.fg);
            let bg = cell_color(c.bg);
            if fg != ratatui::style::Color::Reset {
                s = s.fg(fg);
            }
            if bg != ratatui::style::Color::Reset {
                s = s.bg(bg);
            }
            if let Some(cell) = buf.cell_mut((area.x + x as u16, area.y + y as u16)) {
                cell.set_char(c.ch).set_style(s);
            }
        }
    }
}
