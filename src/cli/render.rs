//! `populace render` and `populace sheet`.

use super::{Outcome, out};
use clap::{Args, ValueEnum};
use populace::io;
use populace::render::camera::turntable_bounds;
use populace::render::sheet::{SheetItem, SheetOptions, contact_sheet};
use populace::render::{self, Camera, Floor, Layer, RenderOptions, View};
use populace::{Error, Model};
use std::path::{Path, PathBuf};

/// A viewpoint on the command line.
#[derive(ValueEnum, Clone, Copy, Debug)]
pub enum ViewArg {
    /// From the front.
    Front,
    /// From the body's left.
    Side,
    /// From the front-left.
    ThreeQuarter,
    /// From behind.
    Back,
}

impl From<ViewArg> for View {
    fn from(v: ViewArg) -> View {
        match v {
            ViewArg::Front => View::Front,
            ViewArg::Side => View::Side,
            ViewArg::ThreeQuarter => View::ThreeQuarter,
            ViewArg::Back => View::Back,
        }
    }
}

/// What goes under the model.
#[derive(ValueEnum, Clone, Copy, Debug)]
pub enum FloorArg {
    /// Nothing.
    None,
    /// A ground line.
    Line,
    /// A floor with the model's shadow.
    Shadow,
}

/// Options shared by `render` and `sheet`.
#[derive(Args, Debug)]
pub struct Look {
    /// Viewpoint.
    #[arg(long, value_enum, default_value = "front")]
    view: ViewArg,
    /// Draw the polygon edges.
    #[arg(long)]
    wireframe: bool,
    /// Draw the landmarks (from NAME.landmarks.json).
    #[arg(long)]
    landmarks: bool,
    /// Draw the contours (from NAME.landmarks.json).
    #[arg(long)]
    contours: bool,
    /// Orthographic instead of perspective projection.
    #[arg(long)]
    ortho: bool,
    /// Floor under the model.
    #[arg(long, value_enum, default_value = "shadow")]
    floor: FloorArg,
    /// Supersampling per axis (1-4): smoother edges for s*s the time.
    #[arg(long, default_value_t = 2)]
    supersample: u32,
    /// Clay only: leave out the model's base-colour texture.
    #[arg(long)]
    flat: bool,
}

impl Look {
    fn options(&self, width: u32, height: u32) -> RenderOptions {
        RenderOptions {
            width,
            height,
            supersample: self.supersample,
            wireframe: self.wireframe,
            landmarks: self.landmarks,
            contours: self.contours,
            floor: match self.floor {
                FloorArg::None => Floor::None,
                FloorArg::Line => Floor::Line,
                FloorArg::Shadow => Floor::Shadow,
            },
            textured: !self.flat,
            ..RenderOptions::default()
        }
    }
}

/// Arguments of `populace render`.
#[derive(Args, Debug)]
pub struct RenderArgs {
    /// The model (OBJ, GLB or glTF).
    model: PathBuf,
    /// The PNG to write (with --turntable N: OUT_000.png ... OUT_{N-1}.png beside it).
    output: PathBuf,
    /// Image size, WIDTHxHEIGHT.
    #[arg(long, default_value = "960x1280", value_parser = parse_size)]
    size: (u32, u32),
    /// Write N frames turning once around the model (one camera scale for all frames).
    #[arg(long, value_name = "N")]
    turntable: Option<usize>,
    /// Pose the model by this clip (a rigged GLB) at --time.
    #[arg(long)]
    clip: Option<String>,
    /// Time in the clip, seconds.
    #[arg(long, default_value_t = 0.0)]
    time: f64,
    #[command(flatten)]
    look: Look,
}

/// Arguments of `populace sheet`.
#[derive(Args, Debug)]
pub struct SheetArgs {
    /// The models, then the PNG to write last.
    #[arg(required = true, num_args = 2.., value_name = "MODELS... OUT.png")]
    files: Vec<PathBuf>,
    /// Columns (default: chosen from the count and the sheet's shape).
    #[arg(long, default_value_t = 0)]
    cols: usize,
    /// Sheet size, WIDTHxHEIGHT.
    #[arg(long, default_value = "2400x1600", value_parser = parse_size)]
    size: (u32, u32),
    /// Fill each cell with its model instead of one scale for all.
    #[arg(long)]
    fill: bool,
    #[command(flatten)]
    look: Look,
}

/// Parses `WIDTHxHEIGHT`.
pub fn parse_size(s: &str) -> Result<(u32, u32), String> {
    let (w, h) = s
        .split_once(['x', 'X'])
        .ok_or_else(|| format!("{s:?} is not WIDTHxHEIGHT (e.g. 640x480)"))?;
    let p = |v: &str| {
        v.trim()
            .parse::<u32>()
            .map_err(|_| format!("{s:?}: {v:?} is not a whole number of pixels"))
    };
    let (w, h) = (p(w)?, p(h)?);
    render::check_size("--size", w, h).map_err(|e| e.to_string())?;
    Ok((w, h))
}

fn check_png(path: &Path) -> Result<(), Error> {
    let ok = path
        .extension()
        .and_then(|e| e.to_str())
        .is_some_and(|e| e.eq_ignore_ascii_case("png"));
    if ok {
        Ok(())
    } else {
        Err(Error::invalid(
            format!("output {}", path.display()),
            "is not a .png file",
            "name the output OUT.png",
        ))
    }
}

/// `populace render MODEL OUT.png`.
pub fn render(a: &RenderArgs) -> Outcome {
    check_png(&a.output)?;
    let opts = a.look.options(a.size.0, a.size.1);
    opts.check()?;
    if a.turntable == Some(0) {
        return Err(Error::invalid("--turntable", "0 frames", "give at least 1 frame").into());
    }
    let model = io::load(&a.model)?;
    let posed;
    let layer = match &a.clip {
        Some(clip) => {
            posed = model.animated_mesh(clip, a.time)?;
            annotated(&model, &posed)
        }
        None => Layer::from_model(&model),
    };
    let view = View::from(a.look.view);
    let fit = |b| {
        if a.look.ortho {
            Camera::fit_orthographic(&b, view, opts.aspect())
        } else {
            Camera::fit(&b, view, opts.aspect())
        }
    };
    let bounds = layer.bounds();
    match a.turntable {
        None => {
            let img = render::render_layers(std::slice::from_ref(&layer), &fit(bounds), &opts)?;
            render::save_png(&img, &a.output)?;
            out(&format!(
                "wrote {} ({}x{})\n",
                a.output.display(),
                a.size.0,
                a.size.1
            ))
        }
        Some(n) => {
            let cams = fit(turntable_bounds(&bounds)).turntable(n);
            let mut names = Vec::with_capacity(n);
            for (i, cam) in cams.iter().enumerate() {
                let img = render::render_layers(std::slice::from_ref(&layer), cam, &opts)?;
                let path = frame_path(&a.output, i, n);
                render::save_png(&img, &path)?;
                names.push(path);
            }
            out(&format!(
                "wrote {} frames {} .. {}\n",
                n,
                names[0].display(),
                names[n - 1].display()
            ))
        }
    }
}

/// The posed mesh with the model's landmarks resolved on it and its textures.
fn annotated<'a>(model: &Model, posed: &'a populace::Mesh) -> Layer<'a> {
    let layer = match &model.landmarks {
        Some(l) => Layer::annotated(posed, l),
        None => Layer::new(posed),
    };
    layer.with_texture(render::texture::Textured::of(model).map(std::sync::Arc::new))
}

/// `OUT.png` -> `OUT_007.png` (at least three digits, more for long turntables).
pub fn frame_path(output: &Path, i: usize, n: usize) -> PathBuf {
    let stem = output
        .file_stem()
        .and_then(|s| s.to_str())
        .unwrap_or("frame");
    let digits = (n.saturating_sub(1).max(1).ilog10() as usize + 1).max(3);
    output.with_file_name(format!("{stem}_{i:0digits$}.png"))
}

/// `populace sheet MODELS... OUT.png`.
pub fn sheet(a: &SheetArgs) -> Outcome {
    let (output, inputs) = a
        .files
        .split_last()
        .ok_or_else(|| Error::invalid("sheet", "no files", "give models then OUT.png"))?;
    check_png(output)?;
    let models = inputs
        .iter()
        .map(io::load)
        .collect::<Result<Vec<Model>, Error>>()?;
    let items: Vec<SheetItem> = models.iter().map(SheetItem::model).collect();
    let opts = SheetOptions {
        width: a.size.0,
        height: a.size.1,
        cols: a.cols,
        view: a.look.view.into(),
        same_scale: !a.fill,
        orthographic: a.look.ortho,
        render: a.look.options(1, 1),
    };
    let img = contact_sheet(&items, &opts)?;
    render::save_png(&img, output)?;
    out(&format!(
        "wrote {} ({} models, {}x{})\n",
        output.display(),
        models.len(),
        a.size.0,
        a.size.1
    ))
}
