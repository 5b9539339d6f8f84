//! Rendering meshes and models: layers, floor and shadow, overlays.

use super::camera::Camera;
use super::floor::floor;
use super::normals::shading_normals;
use super::overlay::Overlay;
use super::raster::{Frame, Scratch, Wire, with_scratch};
use super::setup::{self, Lights, LitMesh, Projector, Tri};
use super::texture::{Texture, Textured};
use super::{Floor, Image, RenderOptions, Rgb};
use crate::error::Result;
use crate::geom::{Aabb, Vec3};
use crate::landmarks::Landmarks;
use crate::mesh::Mesh;
use crate::model::Model;
use std::borrow::Cow;
use std::sync::Arc;

/// One mesh of a scene, with its colour, placement and overlays.
#[derive(Debug, Clone)]
pub struct Layer<'a> {
    /// The surface.
    pub mesh: &'a Mesh,
    /// Its colour (`None`: [`RenderOptions::color`]).
    pub color: Option<Rgb>,
    /// Translation applied to the mesh and its overlays (to place meshes side by side).
    pub offset: Vec3,
    /// Landmark marker positions, in the mesh's space.
    pub markers: Vec<Vec3>,
    /// Contours (unordered rings of points), in the mesh's space.
    pub contours: Vec<Vec<Vec3>>,
    /// The base-colour textures and UVs drawn on the mesh ([`RenderOptions::textured`]).
    pub textured: Option<Arc<Textured>>,
}

impl<'a> Layer<'a> {
    /// A bare mesh in the default colour.
    pub fn new(mesh: &'a Mesh) -> Self {
        Layer {
            mesh,
            color: None,
            offset: Vec3::zeros(),
            markers: Vec::new(),
            contours: Vec::new(),
            textured: None,
        }
    }

    /// The mesh with the markers and contours of `landmarks` resolved on its vertices (vertex
    /// anchors follow a posed mesh; point anchors stay where they are).
    pub fn annotated(mesh: &'a Mesh, landmarks: &Landmarks) -> Self {
        let p = &mesh.positions;
        Layer {
            markers: landmarks.resolve(p).into_values().collect(),
            contours: landmarks
                .contours
                .values()
                .map(|c| c.points(p))
                .filter(|c| c.len() >= 3)
                .collect(),
            ..Layer::new(mesh)
        }
    }

    /// The model's mesh with its landmarks and contours, when it has them, and its base
    /// colour textures when it has UVs and a textured material.
    pub fn from_model(model: &'a Model) -> Self {
        let layer = match &model.landmarks {
            Some(l) => Layer::annotated(&model.mesh, l),
            None => Layer::new(&model.mesh),
        };
        layer.with_texture(Textured::of(model).map(Arc::new))
    }

    /// Sets the textures (a model's [`Textured`], shared between frames of one model).
    pub fn with_texture(mut self, textured: Option<Arc<Textured>>) -> Self {
        self.textured = textured;
        self
    }

    /// Sets the colour.
    pub fn with_color(mut self, color: Rgb) -> Self {
        self.color = Some(color);
        self
    }

    /// Sets the translation.
    pub fn with_offset(mut self, offset: Vec3) -> Self {
        self.offset = offset;
        self
    }

    /// Bounds of the placed mesh.
    pub fn bounds(&self) -> Aabb {
        let b = self.mesh.bounds();
        if b.is_empty() {
            return b;
        }
        Aabb {
            min: b.min + self.offset,
            max: b.max + self.offset,
        }
    }
}

/// Bounds of all layers together.
pub fn scene_bounds(layers: &[Layer]) -> Aabb {
    let mut b = Aabb::empty();
    for l in layers {
        let lb = l.bounds();
        if !lb.is_empty() {
            b.grow(&lb.min);
            b.grow(&lb.max);
        }
    }
    b
}

/// Renders one mesh.
///
/// # Errors
/// As [`render_layers`].
///
/// # Performance
/// See [`render_layers`].
pub fn render_mesh(mesh: &Mesh, camera: &Camera, options: &RenderOptions) -> Result<Image> {
    render_layers(&[Layer::new(mesh)], camera, options)
}

/// Renders a model; with [`RenderOptions::landmarks`] / [`RenderOptions::contours`], its
/// landmarks as markers and its contours as polylines.
///
/// # Errors
/// As [`render_layers`].
///
/// # Performance
/// See [`render_layers`].
pub fn render_model(model: &Model, camera: &Camera, options: &RenderOptions) -> Result<Image> {
    render_layers(&[Layer::from_model(model)], camera, options)
}

/// Renders several meshes into one image: overlaid in the same space (an example and its
/// fit) or placed side by side with [`Layer::offset`]. The z-buffer sorts them out.
///
/// Triangles with out-of-range indices, degenerate or non-finite triangles are skipped, never
/// a panic.
///
/// # Errors
/// [`crate::Error::Limit`] / [`crate::Error::Invalid`] from [`RenderOptions::check`].
///
/// # Performance
/// Setup is O(V + F) and parallel over triangles; rasterization is parallel over bands of 16
/// rows. A 13k-vertex body: about 1 ms at 320x180, 6 ms at 1920x1080 on two cores (see
/// BENCHMARKS.md); supersampling multiplies the pixel work by `s * s`.
pub fn render_layers(layers: &[Layer], camera: &Camera, options: &RenderOptions) -> Result<Image> {
    options.check()?;
    with_scratch(|sc| render_with(layers, camera, options, sc))
}

fn render_with(
    layers: &[Layer],
    camera: &Camera,
    options: &RenderOptions,
    sc: &mut Scratch,
) -> Result<Image> {
    let s = options.supersample as usize;
    let (w, h) = (options.width as usize * s, options.height as usize * s);
    let proj = Projector::new(camera, w as u32, h as u32);
    let lights = Lights::new(&proj.basis);
    let bounds = scene_bounds(layers);
    let Scratch {
        tris,
        floor_tris,
        buffers,
    } = sc;
    tris.clear();
    floor_tris.clear();
    let placed: Vec<Cow<[Vec3]>> = layers.iter().map(placed_positions).collect();
    // Every layer's textures in one list; a triangle names its texture by index + 1.
    let mut textures: Vec<&Texture> = Vec::new();
    let mut first_texture = Vec::with_capacity(layers.len());
    for layer in layers {
        first_texture.push(textures.len());
        if let Some(t) = layer.textured.as_ref().filter(|_| options.textured) {
            textures.extend(t.textures.iter().map(|(t, _)| t.as_ref()));
        }
    }
    let lit_layers = |tris: &mut Vec<Tri>| {
        for ((layer, pos), &first) in layers.iter().zip(&placed).zip(&first_texture) {
            let normals = shading_normals(pos, &layer.mesh.triangles, options.crease_angle);
            let wire = if options.wireframe {
                setup::wire_flags(layer.mesh)
            } else {
                Vec::new()
            };
            let c = layer.color.unwrap_or(options.color);
            let textured = layer
                .textured
                .as_deref()
                .filter(|t| options.textured && t.uvs.len() == layer.mesh.triangles.len());
            let (tex, tex_colors): (Vec<u16>, Vec<[f32; 3]>) = match textured {
                Some(t) => (
                    t.which
                        .iter()
                        .map(|w| w.map_or(0, |k| (first + k as usize + 1) as u16))
                        .collect(),
                    // Indexed like the frame's textures: this layer's start at `first`.
                    std::iter::repeat_n([255.0; 3], first)
                        .chain(t.textures.iter().map(|(_, f)| f.map(|x| 255.0 * x)))
                        .collect(),
                ),
                None => (Vec::new(), Vec::new()),
            };
            let m = LitMesh {
                positions: pos,
                normals: &normals,
                triangles: &layer.mesh.triangles,
                wire: &wire,
                color: [c.0 as f32, c.1 as f32, c.2 as f32],
                cull: options.cull_backfaces,
                tex: &tex,
                uvs: textured.map_or(&[], |t| &t.uvs),
                tex_colors: &tex_colors,
            };
            setup::lit(&m, &proj, &lights, tris);
        }
    };
    let floor_and_shadow = |out: &mut Vec<Tri>| {
        if !bounds.is_empty() {
            floor(&bounds, layers, &placed, camera, options, &proj, out);
        }
    };
    // The floor with its shadows and the shaded meshes are independent: set up side by side
    // (one hand-off to the pool, worth it from a 320x180 preview up).
    if rayon::current_num_threads() > 1 && options.floor == Floor::Shadow {
        rayon::join(|| floor_and_shadow(floor_tris), || lit_layers(tris));
    } else {
        floor_and_shadow(floor_tris);
        lit_layers(tris);
    }
    // Order does not matter to the z-buffer; the floor goes last only for the copy.
    tris.extend_from_slice(floor_tris);
    let wire = options.wireframe.then_some(Wire {
        color: options.wire_color,
        width: s as f32 * (options.height as f32 / 900.0).clamp(0.8, 1.6),
    });
    let mut frame = Frame::draw(
        w,
        h,
        options.background,
        tris,
        &textures,
        wire,
        buffers,
        s > 1,
    );
    let mut img = frame.resolve(s)?;
    if options.landmarks || options.contours {
        let ov = Overlay {
            frame: &frame,
            proj: &proj,
            supersample: s,
            tolerance: bounds.diagonal() * 0.012,
        };
        let scale = (options.height as f32 / 240.0).clamp(1.0, 4.0);
        for layer in layers {
            let shift = |pts: &[Vec3]| pts.iter().map(|p| p + layer.offset).collect::<Vec<_>>();
            if options.contours {
                for c in &layer.contours {
                    ov.contour(&mut img, &shift(c), options.contour_color, 1.2 * scale);
                }
            }
            if options.landmarks {
                ov.markers(
                    &mut img,
                    &shift(&layer.markers),
                    options.landmark_color,
                    2.2 * scale,
                );
            }
        }
    }
    frame.recycle(buffers);
    Ok(img)
}

fn placed_positions<'a>(layer: &Layer<'a>) -> Cow<'a, [Vec3]> {
    if layer.offset == Vec3::zeros() {
        Cow::Borrowed(&layer.mesh.positions)
    } else {
        Cow::Owned(
            layer
                .mesh
                .positions
                .iter()
                .map(|p| p + layer.offset)
                .collect(),
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mesh::fixtures::cube;
    use crate::render::camera::{Projection, View};
    use crate::render::pixel;
    use std::collections::BTreeMap;

    const KEY: Rgb = Rgb(255, 0, 255);

    fn plain(w: u32, h: u32) -> RenderOptions {
        RenderOptions {
            background: (KEY, KEY),
            floor: Floor::None,
            ..RenderOptions::sized(w, h)
        }
    }

    fn histogram(img: &Image) -> BTreeMap<(u8, u8, u8), usize> {
        let mut m = BTreeMap::new();
        for y in 0..img.height() {
            for x in 0..img.width() {
                let p = pixel(img, x, y).unwrap();
                *m.entry((p.0, p.1, p.2)).or_insert(0) += 1;
            }
        }
        m
    }

    #[test]
    fn a_flat_face_shades_flat_and_two_faces_differ() {
        let c = cube();
        let cam = Camera {
            projection: Projection::Orthographic { height: 2.0 },
            ..Camera::orbit(Vec3::new(0.5, 0.5, 0.5), 0.0, 0.0, 3.0)
        };
        let img = render_mesh(&c, &cam, &plain(64, 64)).unwrap();
        let h = histogram(&img);
        // Background plus one face colour: the front face is a single flat shade.
        assert_eq!(h.len(), 2, "{h:?}");
        let three_q = Camera::fit(&c.bounds(), View::ThreeQuarter, 1.0);
        let img = render_mesh(&c, &three_q, &plain(64, 64)).unwrap();
        let h = histogram(&img);
        let big: Vec<_> = h
            .iter()
            .filter(|(k, n)| **n > 200 && **k != (255, 0, 255))
            .collect();
        assert!(big.len() >= 2, "two visible faces, two shades: {h:?}");
    }

    #[test]
    fn the_nearer_layer_wins_whatever_the_order() {
        let c = cube();
        let cam = Camera::orbit(Vec3::new(0.5, 0.5, 0.5), 0.0, 0.0, 4.0);
        let near = Layer::new(&c)
            .with_color(Rgb(250, 10, 10))
            .with_offset(Vec3::new(0.0, 0.0, 1.5));
        let far = Layer::new(&c).with_color(Rgb(10, 250, 10));
        let a = render_layers(&[near.clone(), far.clone()], &cam, &plain(48, 48)).unwrap();
        let b = render_layers(&[far, near], &cam, &plain(48, 48)).unwrap();
        assert_eq!(a.data(), b.data());
        let p = pixel(&a, 24, 24).unwrap();
        assert!(p.0 > p.1, "centre shows the nearer, red cube: {p:?}");
    }

    #[test]
    fn supersampling_and_floor_change_the_picture_not_the_frame() {
        let c = cube();
        let cam = Camera::fit(&c.bounds(), View::Front, 1.0);
        let one = render_mesh(&c, &cam, &plain(40, 40)).unwrap();
        let o = RenderOptions {
            supersample: 3,
            ..plain(40, 40)
        };
        let three = render_mesh(&c, &cam, &o).unwrap();
        assert_eq!((three.width(), three.height()), (40, 40));
        // Edge pixels blend background and cube: more distinct colours.
        assert!(histogram(&three).len() > histogram(&one).len());
        let floor = RenderOptions {
            floor: Floor::Shadow,
            ..plain(40, 40)
        };
        let f = render_mesh(&c, &cam, &floor).unwrap();
        assert!(
            histogram(&f).get(&(255, 0, 255)).copied().unwrap_or(0)
                < histogram(&one)[&(255, 0, 255)]
        );
    }

    #[test]
    fn broken_meshes_render_without_panicking() {
        let mut m = cube();
        m.triangles.push([0, 1, 99]);
        m.positions[6] = Vec3::new(f64::NAN, 0.0, 0.0);
        let cam = Camera::fit(&cube().bounds(), View::Front, 1.0);
        assert!(render_mesh(&m, &cam, &plain(32, 32)).is_ok());
        let empty = Mesh::default();
        assert!(render_mesh(&empty, &cam, &RenderOptions::sized(16, 16)).is_ok());
        assert!(render_mesh(&m, &cam, &RenderOptions::sized(0, 16)).is_err());
    }
}
