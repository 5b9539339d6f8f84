//! What is drawn under the models: a floor disc fading into the background with the models'
//! hard shadows on it, or a ground line.

use super::camera::Camera;
use super::scene::Layer;
use super::setup::{self, Flat, Projector, Tri};
use super::{Floor, RenderOptions, Rgb};
use crate::geom::{Aabb, Real, Vec3};
use std::borrow::Cow;

/// Where shadows fall, relative to the camera like the lights: steeply down, a little to
/// the image's right and away from the viewer, so a shadow shows behind and beside the
/// model in every view, consistent with the key light at the upper left.
const SHADOW_DIR: [Real; 3] = [0.18, -1.0, 0.3];
const DISC_SEGMENTS: usize = 64;

/// The floor disc and the shadows (or the ground line), as flat triangles.
pub(crate) fn floor(
    bounds: &Aabb,
    layers: &[Layer],
    placed: &[Cow<[Vec3]>],
    camera: &Camera,
    options: &RenderOptions,
    proj: &Projector,
    tris: &mut Vec<Tri>,
) {
    let e = bounds.extent();
    let c = bounds.center();
    let y = bounds.min.y;
    let size = e.y.max(e.x).max(e.z).max(1e-6);
    // From below the floor, a floor would hide the model.
    if options.floor == Floor::None || proj.basis.eye.y <= y {
        return;
    }
    let rgb = |c: Rgb| [c.0 as f32, c.1 as f32, c.2 as f32];
    let bottom = options.background.1;
    if options.floor == Floor::Line {
        // A thin upright quad facing the camera, so it shows even at eye level.
        let r = proj.basis.right;
        let half = 0.5 * e.x.max(e.z) + 0.4 * size;
        let t = camera.world_per_pixel(options.height) * 1.5;
        let base = Vec3::new(c.x, y, c.z);
        let pos = vec![
            base - r * half,
            base + r * half,
            base + r * half - Vec3::y() * t,
            base - r * half - Vec3::y() * t,
        ];
        let col = vec![rgb(bottom.scale(0.45)); 4];
        let f = Flat {
            positions: &pos,
            colors: &col,
            triangles: &[[0, 1, 2], [0, 2, 3]],
        };
        setup::flat(&f, proj, tris);
        return;
    }
    // A disc in three rings: flat floor colour inside, fading to the background at the rim.
    let floor_c = bottom.mix(Rgb::WHITE, 0.25);
    let r = 0.5 * e.x.max(e.z) + 0.6 * size;
    let disc_y = y - 0.004 * size;
    let mut pos = vec![Vec3::new(c.x, disc_y, c.z)];
    let mut col = vec![rgb(floor_c)];
    for (radius, colour) in [(0.55 * r, floor_c), (r, bottom)] {
        for k in 0..DISC_SEGMENTS {
            let a = k as Real / DISC_SEGMENTS as Real * std::f64::consts::TAU;
            pos.push(Vec3::new(
                c.x + radius * a.cos(),
                disc_y,
                c.z + radius * a.sin(),
            ));
            col.push(rgb(colour));
        }
    }
    let n = DISC_SEGMENTS as u32;
    let mut ts = Vec::with_capacity(3 * DISC_SEGMENTS);
    for k in 0..n {
        let (a, b) = (1 + k, 1 + (k + 1) % n);
        ts.push([0, a, b]);
        ts.push([a, a + n, b + n]);
        ts.push([a, b + n, b]);
    }
    setup::flat(
        &Flat {
            positions: &pos,
            colors: &col,
            triangles: &ts,
        },
        proj,
        tris,
    );
    let away = Vec3::new(proj.basis.forward.x, 0.0, proj.basis.forward.z)
        .try_normalize(1e-9)
        .unwrap_or_else(|| -Vec3::z());
    let [sx, sy, sz] = SHADOW_DIR;
    let l = (proj.basis.right * sx + Vec3::y() * sy + away * sz).normalize();
    let shadow_y = y - 0.002 * size;
    let shade = rgb(floor_c.scale(0.62));
    for (layer, positions) in layers.iter().zip(placed) {
        // Each vertex slides along the light onto the floor; the triangles keep their
        // indices, so the shadow is the mesh's own silhouette from the light.
        let flat_pos: Vec<Vec3> = positions
            .iter()
            .map(|p| p + l * ((shadow_y - p.y) / l.y))
            .collect();
        let cols = vec![shade; flat_pos.len()];
        setup::flat(
            &Flat {
                positions: &flat_pos,
                colors: &cols,
                triangles: &layer.mesh.triangles,
            },
            proj,
            tris,
        );
    }
}
