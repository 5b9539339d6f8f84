//! Landmark markers and contour polylines drawn over a rendered frame, hidden parts faded
//! by a test against the frame's depth buffer.

use super::raster::Frame;
use super::setup::Projector;
use super::{Image, Rgb};
use crate::geom::{Real, Vec3};
use crate::landmarks::Plane;
use tiny_skia::{FillRule, Paint, PathBuilder, Stroke, Transform};

/// Where overlay points land and whether the surface hides them.
pub(crate) struct Overlay<'a> {
    pub frame: &'a Frame,
    /// The projector of the supersampled frame.
    pub proj: &'a Projector,
    pub supersample: usize,
    /// How far behind the visible surface a point may be and still count as on it (metres).
    pub tolerance: Real,
}

/// A projected overlay point: output pixel position and visibility.
#[derive(Debug, Clone, Copy)]
struct Spot {
    x: f32,
    y: f32,
    visible: bool,
}

impl Overlay<'_> {
    fn spot(&self, p: &Vec3) -> Option<Spot> {
        let v = self.proj.project(p)?;
        let s = self.supersample as f32;
        let (x, y) = (v[0] / s, v[1] / s);
        let key = self
            .frame
            .key_at(x.floor() as i64, y.floor() as i64, self.supersample);
        let visible = !key.is_finite()
            || self.proj.depth_of_key(v[2]) <= self.proj.depth_of_key(key) + self.tolerance;
        Some(Spot { x, y, visible })
    }

    /// Filled markers for visible points, faint rings for hidden ones.
    pub fn markers(&self, img: &mut Image, points: &[Vec3], color: Rgb, radius: f32) {
        for p in points {
            let Some(s) = self.spot(p) else { continue };
            let Some(circle) = PathBuilder::from_circle(s.x, s.y, radius) else {
                continue;
            };
            if s.visible {
                img.fill_path(
                    &circle,
                    &paint(color, 1.0),
                    FillRule::Winding,
                    Transform::identity(),
                    None,
                );
                stroke(img, &circle, Rgb::WHITE, 0.9, (radius * 0.3).max(1.0));
            } else {
                stroke(img, &circle, color, 0.45, (radius * 0.35).max(1.0));
            }
        }
    }

    /// A closed polyline through `points` (ordered around their plane first), solid where
    /// visible and faint where hidden.
    pub fn contour(&self, img: &mut Image, points: &[Vec3], color: Rgb, width: f32) {
        let ring = order_loop(points);
        let spots: Vec<Option<Spot>> = ring.iter().map(|p| self.spot(p)).collect();
        for i in 0..spots.len() {
            let (Some(a), Some(b)) = (spots[i], spots[(i + 1) % spots.len()]) else {
                continue;
            };
            let mut pb = PathBuilder::new();
            pb.move_to(a.x, a.y);
            pb.line_to(b.x, b.y);
            let Some(path) = pb.finish() else { continue };
            if a.visible && b.visible {
                stroke(img, &path, color, 1.0, width);
            } else {
                stroke(img, &path, color, 0.3, width * 0.6);
            }
        }
    }
}

fn paint(color: Rgb, alpha: f32) -> Paint<'static> {
    let mut p = Paint::default();
    p.set_color(color.skia(alpha));
    p.anti_alias = true;
    p
}

fn stroke(img: &mut Image, path: &tiny_skia::Path, color: Rgb, alpha: f32, width: f32) {
    let s = Stroke {
        width,
        ..Default::default()
    };
    img.stroke_path(path, &paint(color, alpha), &s, Transform::identity(), None);
}

/// The points of a contour (an unordered ring around a limb) sorted by angle around their
/// centroid in their best-fit plane, so consecutive points are neighbours on the ring.
pub(crate) fn order_loop(points: &[Vec3]) -> Vec<Vec3> {
    let Some(plane) = Plane::fit(points) else {
        return points.to_vec();
    };
    let n = plane.normal;
    let seed = if n.x.abs() < 0.9 {
        Vec3::x()
    } else {
        Vec3::y()
    };
    let u = n.cross(&seed).normalize();
    let v = n.cross(&u);
    let mut keyed: Vec<(Real, Vec3)> = points
        .iter()
        .map(|p| {
            let q = p - plane.point;
            (q.dot(&v).atan2(q.dot(&u)), *p)
        })
        .collect();
    keyed.sort_by(|a, b| a.0.total_cmp(&b.0));
    keyed.into_iter().map(|(_, p)| p).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_shuffled_ring_comes_back_in_angular_order() {
        let ring: Vec<Vec3> = (0..12)
            .map(|i| {
                let a = i as f64 / 12.0 * std::f64::consts::TAU;
                Vec3::new(a.cos() * 0.1, 1.0 + 0.001 * a.sin(), a.sin() * 0.1)
            })
            .collect();
        let shuffled: Vec<Vec3> = [5, 0, 9, 3, 11, 1, 7, 2, 10, 4, 8, 6]
            .iter()
            .map(|&i| ring[i])
            .collect();
        let ordered = order_loop(&shuffled);
        // Neighbours on the ordered loop are neighbours on the ring: every step is short.
        let step = (ring[1] - ring[0]).norm();
        for i in 0..12 {
            let d = (ordered[(i + 1) % 12] - ordered[i]).norm();
            assert!(d < step * 1.01, "step {i}: {d}");
        }
    }
}
