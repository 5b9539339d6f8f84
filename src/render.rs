//! The CPU renderer: shaded meshes, overlays, contact sheets, plots and terminal cells.
//!
//! Everything populace shows is drawn here, without a GPU: the TUI preview, batch contact
//! sheets, turntables and the report plots. A frame is an [`Image`] (a tiny-skia `Pixmap`,
//! RGBA, premultiplied; every image drawn here is opaque).
//!
//! - [`camera`]: orbit cameras (perspective or orthographic), fitted to bounds for a [`View`].
//! - [`render_mesh`], [`render_model`], [`render_layers`]: the z-buffered triangle rasterizer
//!   with Lambert + ambient shading (a key and a fill light), optional wireframe, landmark
//!   markers, contour polylines and a floor with a ground shadow. Multi-threaded by bands of rows.
//! - [`sheet`]: contact sheets of many models with labels.
//! - [`plot`]: energy, series, curves and scatter plots with axes and text.
//! - [`cells`]: an image as terminal half-block cells (truecolor, 256 colours or none).
//! - [`save_png`] / [`encode_png`]: PNG output, written atomically.
//!
//! Geometry is `f64` everywhere else in populace; the rasterizer converts to `f32` screen
//! coordinates at its boundary.

pub mod camera;
pub mod cells;
mod floor;
mod normals;
mod overlay;
pub mod plot;
mod raster;
mod scene;
mod setup;
pub mod sheet;
pub mod text;
pub mod texture;

pub use camera::{Camera, Projection, View};
pub use scene::{Layer, render_layers, render_mesh, render_model};

use crate::error::{Error, Result};
use std::path::Path;

/// An RGBA image (premultiplied alpha; everything populace draws is opaque).
pub type Image = tiny_skia::Pixmap;

/// Largest width or height of an image populace draws (pixels).
pub const MAX_SIDE: u32 = 16_384;

/// An sRGB colour.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct Rgb(pub u8, pub u8, pub u8);

impl Rgb {
    /// Black.
    pub const BLACK: Rgb = Rgb(0, 0, 0);
    /// White.
    pub const WHITE: Rgb = Rgb(255, 255, 255);
    /// The default body colour: a warm clay.
    pub const CLAY: Rgb = Rgb(214, 178, 150);
    /// A cool blue for a second mesh (a fit over an example).
    pub const STEEL: Rgb = Rgb(120, 160, 210);

    /// The colour as a tiny-skia colour with alpha `a` in [0, 1].
    pub fn skia(self, a: f32) -> tiny_skia::Color {
        tiny_skia::Color::from_rgba8(self.0, self.1, self.2, (a.clamp(0.0, 1.0) * 255.0) as u8)
    }

    /// Linear mix: `self` at `t = 0`, `other` at `t = 1`.
    pub fn mix(self, other: Rgb, t: f32) -> Rgb {
        let m = |a: u8, b: u8| (a as f32 + (b as f32 - a as f32) * t.clamp(0.0, 1.0)).round() as u8;
        Rgb(m(self.0, other.0), m(self.1, other.1), m(self.2, other.2))
    }

    /// The colour scaled by `k` (clamped).
    pub fn scale(self, k: f32) -> Rgb {
        let s = |a: u8| (a as f32 * k).round().clamp(0.0, 255.0) as u8;
        Rgb(s(self.0), s(self.1), s(self.2))
    }
}

/// What is drawn under the model.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Floor {
    /// Nothing.
    None,
    /// A thin ground line at the lowest point of the scene.
    Line,
    /// A floor disc fading into the background, with the model's hard shadow cast on it.
    Shadow,
}

/// How a mesh render looks. [`RenderOptions::default`] is a 640x480 shaded preview.
#[derive(Debug, Clone, PartialEq)]
pub struct RenderOptions {
    /// Output width in pixels.
    pub width: u32,
    /// Output height in pixels.
    pub height: u32,
    /// Supersampling factor per axis (1 = none, 2 = 4 samples per pixel, at most 4). Smooths
    /// edges at about `s * s` times the cost.
    pub supersample: u32,
    /// Colour of a mesh without its own ([`Layer::color`] overrides it).
    pub color: Rgb,
    /// Background at the top and at the bottom of the image (a vertical gradient).
    pub background: (Rgb, Rgb),
    /// Draw the polygon edges (quads stay quads) over the shading.
    pub wireframe: bool,
    /// Colour of the wireframe.
    pub wire_color: Rgb,
    /// Draw the model's landmarks as markers ([`render_model`]).
    pub landmarks: bool,
    /// Draw the model's contours as closed polylines ([`render_model`]).
    pub contours: bool,
    /// Colour of landmark markers.
    pub landmark_color: Rgb,
    /// Colour of contour polylines.
    pub contour_color: Rgb,
    /// Floor and shadow.
    pub floor: Floor,
    /// Skip triangles seen from behind. Off by default: examples are not always closed, and
    /// an open mesh must show its inside.
    pub cull_backfaces: bool,
    /// Corners whose vertex normal is further than this from the face normal (radians) are
    /// shaded flat, so a cube keeps its edges while a body is smooth.
    pub crease_angle: f64,
    /// Draw a model's base-colour textures (sampled with its UVs, bilinear); off: clay.
    pub textured: bool,
}

impl Default for RenderOptions {
    fn default() -> Self {
        RenderOptions {
            width: 640,
            height: 480,
            supersample: 1,
            color: Rgb::CLAY,
            background: (Rgb(58, 63, 74), Rgb(150, 156, 166)),
            wireframe: false,
            wire_color: Rgb(30, 30, 36),
            landmarks: false,
            contours: false,
            landmark_color: Rgb(230, 50, 60),
            contour_color: Rgb(40, 200, 230),
            floor: Floor::Shadow,
            cull_backfaces: false,
            crease_angle: 40f64.to_radians(),
            textured: true,
        }
    }
}

impl RenderOptions {
    /// Options of `width` x `height` pixels, the rest default.
    pub fn sized(width: u32, height: u32) -> Self {
        RenderOptions {
            width,
            height,
            ..Default::default()
        }
    }

    /// Width over height.
    pub fn aspect(&self) -> f64 {
        self.width.max(1) as f64 / self.height.max(1) as f64
    }

    /// Checks the size and the supersampling factor.
    ///
    /// # Errors
    /// [`Error::Limit`] for a zero or too large size, [`Error::Invalid`] for a supersampling
    /// factor outside 1..=4.
    pub fn check(&self) -> Result<()> {
        check_size("render", self.width, self.height)?;
        if !(1..=4).contains(&self.supersample) {
            return Err(Error::invalid(
                "render",
                format!("supersampling factor {}", self.supersample),
                "use 1 (none), 2, 3 or 4",
            ));
        }
        check_size(
            "render (supersampled)",
            self.width * self.supersample,
            self.height * self.supersample,
        )
    }
}

/// Checks that an image of `width` x `height` can be made.
///
/// # Errors
/// [`Error::Limit`] when a side is 0 or above [`MAX_SIDE`].
pub fn check_size(context: &str, width: u32, height: u32) -> Result<()> {
    if width == 0 || height == 0 || width > MAX_SIDE || height > MAX_SIDE {
        return Err(Error::limit(
            context,
            format!("image size {width}x{height}"),
            format!("1..={MAX_SIDE} pixels a side"),
            "give a size such as 640x480",
        ));
    }
    Ok(())
}

/// A blank opaque image of one colour.
///
/// # Errors
/// As [`check_size`].
pub fn blank(width: u32, height: u32, color: Rgb) -> Result<Image> {
    check_size("image", width, height)?;
    let mut img = Image::new(width, height).ok_or_else(|| {
        Error::limit(
            "image",
            format!("cannot allocate {width}x{height}"),
            format!("{MAX_SIDE} pixels a side"),
            "give a smaller size",
        )
    })?;
    img.fill(color.skia(1.0));
    Ok(img)
}

/// The image as PNG bytes (8-bit RGBA, fast compression: previews and turntables are
/// written often and read rarely).
///
/// # Errors
/// [`Error::Invalid`] if the encoder fails (it does not for images made here).
pub fn encode_png(image: &Image) -> Result<Vec<u8>> {
    use image::ImageEncoder;
    use image::codecs::png::{CompressionType, FilterType, PngEncoder};
    // PNG stores straight alpha; opaque pixels are the same premultiplied or not.
    let opaque = image.pixels().iter().all(|p| p.alpha() == 255);
    let straight: std::borrow::Cow<[u8]> = if opaque {
        std::borrow::Cow::Borrowed(image.data())
    } else {
        std::borrow::Cow::Owned(image.clone().take_demultiplied())
    };
    let mut out = Vec::new();
    PngEncoder::new_with_quality(&mut out, CompressionType::Fast, FilterType::Adaptive)
        .write_image(
            &straight,
            image.width(),
            image.height(),
            image::ExtendedColorType::Rgba8,
        )
        .map_err(|e| {
            Error::invalid(
                "encode PNG",
                e.to_string(),
                "this is a bug in populace; report it",
            )
        })?;
    Ok(out)
}

/// Writes the image as a PNG, atomically (a failed write leaves no partial file).
///
/// # Errors
/// [`Error::Io`] naming `path` when the file cannot be written.
///
/// # Performance
/// Dominated by PNG compression (see `encode PNG` in BENCHMARKS.md).
pub fn save_png(image: &Image, path: impl AsRef<Path>) -> Result<()> {
    crate::io::write_atomic(path.as_ref(), &encode_png(image)?)
}

/// The RGB of the pixel at (`x`, `y`) of an opaque image (`None` outside it).
pub fn pixel(image: &Image, x: u32, y: u32) -> Option<Rgb> {
    let p = image.pixel(x, y)?;
    Some(Rgb(p.red(), p.green(), p.blue()))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn options_are_checked() {
        assert!(RenderOptions::default().check().is_ok());
        assert!(RenderOptions::sized(0, 10).check().is_err());
        assert!(RenderOptions::sized(20_000, 10).check().is_err());
        let o = RenderOptions {
            supersample: 5,
            ..Default::default()
        };
        assert!(o.check().is_err());
    }

    #[test]
    fn png_round_trips_through_an_atomic_write() {
        let img = blank(7, 5, Rgb(10, 200, 30)).unwrap();
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("x.png");
        save_png(&img, &p).unwrap();
        let back = image::open(&p).unwrap().to_rgba8();
        assert_eq!(back.dimensions(), (7, 5));
        assert_eq!(back.get_pixel(3, 2).0, [10, 200, 30, 255]);
        // A translucent pixel is written with straight alpha.
        let mut t = Image::new(1, 1).unwrap();
        t.fill(tiny_skia::Color::from_rgba8(200, 100, 50, 128));
        save_png(&t, &p).unwrap();
        let px = image::open(&p).unwrap().to_rgba8().get_pixel(0, 0).0;
        assert!(
            px[0].abs_diff(200) <= 2 && px[1].abs_diff(100) <= 2 && px[3] == 128,
            "{px:?}"
        );
        assert!(save_png(&img, dir.path().join("missing/x.png")).is_err());
    }

    #[test]
    fn colours_mix_and_scale() {
        assert_eq!(Rgb::BLACK.mix(Rgb::WHITE, 0.5), Rgb(128, 128, 128));
        assert_eq!(Rgb(100, 200, 50).scale(2.0), Rgb(200, 255, 100));
    }
}
