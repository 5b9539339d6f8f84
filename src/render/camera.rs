//! Orbit cameras: a target, yaw and pitch around it, a distance, and a projection.
//!
//! World conventions are the data's: metres, +Y up, bodies face +Z, a body's left is +X. At
//! yaw 0 the camera looks at the front of a body (it sits on +Z looking towards -Z); yaw turns
//! it counter-clockwise seen from above, so yaw 90° looks at the body's left side. Positive
//! pitch lifts the camera above the target, looking down.

use crate::geom::{Aabb, Real, Vec3};

/// How the camera projects.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Projection {
    /// A pinhole with a vertical field of view (radians).
    Perspective {
        /// Vertical field of view in radians.
        fov_y: Real,
    },
    /// Parallel rays; `height` is the world height (metres) the image shows.
    Orthographic {
        /// World height covered by the image.
        height: Real,
    },
}

/// A standard viewpoint.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum View {
    /// From the front (+Z).
    Front,
    /// From the body's left side (+X).
    Side,
    /// From the front-left, 35° around.
    ThreeQuarter,
    /// From behind (-Z).
    Back,
}

impl View {
    /// The yaw of this view, radians.
    pub fn yaw(self) -> Real {
        match self {
            View::Front => 0.0,
            View::Side => 90f64.to_radians(),
            View::ThreeQuarter => 35f64.to_radians(),
            View::Back => 180f64.to_radians(),
        }
    }

    /// Parses `front`, `side`, `three-quarter` (or `3/4`), `back`.
    pub fn parse(s: &str) -> Option<View> {
        match s.to_ascii_lowercase().as_str() {
            "front" => Some(View::Front),
            "side" | "left" => Some(View::Side),
            "three-quarter" | "three_quarter" | "3/4" | "threequarter" => Some(View::ThreeQuarter),
            "back" => Some(View::Back),
            _ => None,
        }
    }
}

/// Pitch of the fitted views: slightly above, so the floor and the shadow show.
pub const VIEW_PITCH: Real = 0.14;
/// Default vertical field of view (radians): a long lens, little distortion.
pub const DEFAULT_FOV_Y: Real = 0.5;
/// Margin around fitted bounds (fraction of the view).
const FIT_MARGIN: Real = 1.08;
/// Pitch is kept inside ±(90° - this) so the camera basis never degenerates.
const PITCH_GUARD: Real = 0.01;

/// An orbit camera.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Camera {
    /// The point orbited and looked at.
    pub target: Vec3,
    /// Rotation about +Y (radians), 0 = looking at the front.
    pub yaw: Real,
    /// Elevation (radians), positive = above the target looking down.
    pub pitch: Real,
    /// Distance from the target to the eye (metres).
    pub distance: Real,
    /// Perspective or orthographic.
    pub projection: Projection,
    /// Near clipping distance (metres); geometry closer to the eye is clipped away.
    pub near: Real,
}

/// The camera's orthonormal frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Basis {
    /// The eye position.
    pub eye: Vec3,
    /// Image right.
    pub right: Vec3,
    /// Image up.
    pub up: Vec3,
    /// Viewing direction (from the eye into the scene).
    pub forward: Vec3,
}

impl Camera {
    /// A perspective camera looking at `target` from `distance`, with the given yaw and pitch.
    pub fn orbit(target: Vec3, yaw: Real, pitch: Real, distance: Real) -> Self {
        Camera {
            target,
            yaw,
            pitch: clamp_pitch(pitch),
            distance: distance.max(1e-6),
            projection: Projection::Perspective {
                fov_y: DEFAULT_FOV_Y,
            },
            near: 0.01,
        }
    }

    /// A perspective camera for `view` that shows all of `bounds` in an image of aspect
    /// `aspect` (width / height), with a small margin.
    pub fn fit(bounds: &Aabb, view: View, aspect: Real) -> Self {
        let mut c = Camera::orbit(bounds.center(), view.yaw(), VIEW_PITCH, 1.0);
        c.refit(bounds, aspect);
        c
    }

    /// An orthographic camera for `view` that shows all of `bounds` (see [`Camera::fit`]).
    pub fn fit_orthographic(bounds: &Aabb, view: View, aspect: Real) -> Self {
        let mut c = Camera::fit(bounds, view, aspect);
        c.projection = Projection::Orthographic { height: 1.0 };
        c.refit(bounds, aspect);
        c
    }

    /// Keeps the orientation and projection kind, and recentres on `bounds` and sets the
    /// distance (perspective) or the height (orthographic) so all of them show.
    pub fn refit(&mut self, bounds: &Aabb, aspect: Real) {
        if bounds.is_empty() {
            return;
        }
        self.target = bounds.center();
        let aspect = aspect.max(1e-6);
        let b = self.basis();
        let corners = corners(bounds);
        let radius = bounds.diagonal().max(1e-6) * 0.5;
        match self.projection {
            Projection::Perspective { fov_y } => {
                let ty = (fov_y * 0.5).tan() / FIT_MARGIN;
                let tx = ty * aspect;
                // A corner at camera coordinates (x, y, z) relative to the target shows when
                // |x| <= tx (d + z) and |y| <= ty (d + z), with z along the view direction.
                let mut d: Real = 0.0;
                for p in &corners {
                    let q = p - self.target;
                    let z = q.dot(&b.forward);
                    d = d.max(q.dot(&b.right).abs() / tx - z);
                    d = d.max(q.dot(&b.up).abs() / ty - z);
                }
                self.distance = d.max(radius * 1.05);
                self.near = (self.distance - radius * 1.5).max(self.distance * 0.01);
            }
            Projection::Orthographic { .. } => {
                let mut h: Real = 0.0;
                for p in &corners {
                    let q = p - self.target;
                    h = h.max(2.0 * q.dot(&b.up).abs());
                    h = h.max(2.0 * q.dot(&b.right).abs() / aspect);
                }
                self.projection = Projection::Orthographic {
                    height: (h * FIT_MARGIN).max(1e-6),
                };
                self.distance = radius * 3.0;
                self.near = radius * 0.5;
            }
        }
    }

    /// Turns the camera around the target by `d_yaw` and `d_pitch` radians.
    pub fn rotate(&mut self, d_yaw: Real, d_pitch: Real) {
        self.yaw = (self.yaw + d_yaw).rem_euclid(std::f64::consts::TAU);
        self.pitch = clamp_pitch(self.pitch + d_pitch);
    }

    /// Moves closer (`factor > 1`) or further away (`factor < 1`); orthographic cameras
    /// shrink or grow the height they show instead.
    pub fn zoom(&mut self, factor: Real) {
        if !(factor.is_finite() && factor > 0.0) {
            return;
        }
        match &mut self.projection {
            Projection::Perspective { .. } => {
                let old = self.distance;
                self.distance = (self.distance / factor).max(1e-6);
                // Keep the near plane at the same fraction of the distance.
                self.near *= self.distance / old;
            }
            Projection::Orthographic { height } => *height = (*height / factor).max(1e-9),
        }
    }

    /// Moves the target (and the eye with it) by `dx` metres along the image's right and
    /// `dy` along its up.
    pub fn pan(&mut self, dx: Real, dy: Real) {
        let b = self.basis();
        self.target += b.right * dx + b.up * dy;
    }

    /// Pans by a drag of `dx`, `dy` pixels in an image `height` pixels high, so the point
    /// under the cursor at the target's depth follows it.
    pub fn pan_pixels(&mut self, dx: Real, dy: Real, height: u32) {
        let m = self.world_per_pixel(height);
        self.pan(-dx * m, dy * m);
    }

    /// World size of one pixel at the target's depth in an image `height` pixels high.
    pub fn world_per_pixel(&self, height: u32) -> Real {
        let h = match self.projection {
            Projection::Perspective { fov_y } => 2.0 * self.distance * (fov_y * 0.5).tan(),
            Projection::Orthographic { height } => height,
        };
        h / height.max(1) as Real
    }

    /// The eye and the image axes.
    pub fn basis(&self) -> Basis {
        let (sy, cy) = self.yaw.sin_cos();
        let (sp, cp) = clamp_pitch(self.pitch).sin_cos();
        let to_eye = Vec3::new(sy * cp, sp, cy * cp);
        let forward = -to_eye;
        let right = Vec3::new(cy, 0.0, -sy);
        let up = right.cross(&forward);
        Basis {
            eye: self.target + to_eye * self.distance,
            right,
            up,
            forward,
        }
    }

    /// The ray through pixel (`x`, `y`) of a `width` x `height` image (pixels from the top
    /// left; `x + 0.5` is a pixel's centre): its origin and unit direction. It is the inverse
    /// of the renderer's projection, so a point drawn at a pixel lies on that pixel's ray
    /// (picking a vertex under the mouse).
    pub fn ray(&self, x: Real, y: Real, width: u32, height: u32) -> (Vec3, Vec3) {
        let b = self.basis();
        let (half_w, half_h) = (width as Real * 0.5, height as Real * 0.5);
        match self.projection {
            Projection::Perspective { fov_y } => {
                let scale = half_h / (fov_y * 0.5).tan();
                let d =
                    b.right * ((x - half_w) / scale) + b.up * ((half_h - y) / scale) + b.forward;
                (b.eye, d.normalize())
            }
            Projection::Orthographic { height: h } => {
                let scale = height as Real / h.max(1e-12);
                let o = b.eye + b.right * ((x - half_w) / scale) + b.up * ((half_h - y) / scale);
                (o, b.forward)
            }
        }
    }

    /// Where the renderer draws world point `p` in a `width` x `height` image (pixels from the
    /// top left), or `None` behind the near plane.
    pub fn project(&self, p: &Vec3, width: u32, height: u32) -> Option<(Real, Real)> {
        super::setup::Projector::new(self, width, height)
            .project(p)
            .map(|s| (s[0] as Real, s[1] as Real))
    }

    /// The cameras of a turntable: `frames` yaws evenly around, starting at this camera's.
    pub fn turntable(&self, frames: usize) -> Vec<Camera> {
        (0..frames)
            .map(|i| {
                let mut c = *self;
                c.rotate(
                    std::f64::consts::TAU * i as Real / frames.max(1) as Real,
                    0.0,
                );
                c
            })
            .collect()
    }
}

/// Bounds that contain `bounds` turned by any yaw about its vertical centre line, so one
/// fitted camera frames every turntable frame at the same scale.
pub fn turntable_bounds(bounds: &Aabb) -> Aabb {
    if bounds.is_empty() {
        return *bounds;
    }
    let c = bounds.center();
    let e = bounds.extent() * 0.5;
    let r = (e.x * e.x + e.z * e.z).sqrt();
    Aabb {
        min: Vec3::new(c.x - r, bounds.min.y, c.z - r),
        max: Vec3::new(c.x + r, bounds.max.y, c.z + r),
    }
}

fn clamp_pitch(p: Real) -> Real {
    let lim = std::f64::consts::FRAC_PI_2 - PITCH_GUARD;
    if p.is_finite() {
        p.clamp(-lim, lim)
    } else {
        0.0
    }
}

/// The eight corners of a box.
pub(crate) fn corners(b: &Aabb) -> [Vec3; 8] {
    let (l, h) = (b.min, b.max);
    [
        Vec3::new(l.x, l.y, l.z),
        Vec3::new(h.x, l.y, l.z),
        Vec3::new(l.x, h.y, l.z),
        Vec3::new(h.x, h.y, l.z),
        Vec3::new(l.x, l.y, h.z),
        Vec3::new(h.x, l.y, h.z),
        Vec3::new(l.x, h.y, h.z),
        Vec3::new(h.x, h.y, h.z),
    ]
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::render::setup::Projector;
    use approx::assert_relative_eq;

    #[test]
    fn the_ray_through_a_drawn_point_passes_through_it() {
        let p = Vec3::new(0.1, 1.2, 0.05);
        for ortho in [false, true] {
            let mut c = Camera::fit(&body_box(), View::ThreeQuarter, 1.5);
            if ortho {
                c = Camera::fit_orthographic(&body_box(), View::ThreeQuarter, 1.5);
            }
            let s = c.project(&p, 300, 200).unwrap();
            let (o, d) = c.ray(s.0, s.1, 300, 200);
            let off = (p - o) - d * (p - o).dot(&d);
            assert!(off.norm() < 1e-5, "ortho {ortho}: {}", off.norm());
            assert_relative_eq!(d.norm(), 1.0, epsilon = 1e-12);
        }
    }

    fn body_box() -> Aabb {
        Aabb {
            min: Vec3::new(-0.4, 0.0, -0.15),
            max: Vec3::new(0.4, 1.8, 0.2),
        }
    }

    #[test]
    fn basis_is_orthonormal_and_front_looks_down_minus_z() {
        let c = Camera::orbit(Vec3::zeros(), 0.0, 0.0, 3.0);
        let b = c.basis();
        assert_relative_eq!(b.eye, Vec3::new(0.0, 0.0, 3.0), epsilon = 1e-12);
        assert_relative_eq!(b.forward, -Vec3::z(), epsilon = 1e-12);
        assert_relative_eq!(b.right, Vec3::x(), epsilon = 1e-12);
        assert_relative_eq!(b.up, Vec3::y(), epsilon = 1e-12);
        let s = Camera::orbit(Vec3::zeros(), View::Side.yaw(), 0.3, 2.0).basis();
        assert!(s.eye.x > 1.0, "side view sits on +X: {:?}", s.eye);
        assert_relative_eq!(s.right.dot(&s.up), 0.0, epsilon = 1e-12);
        assert_relative_eq!(s.up.dot(&s.forward), 0.0, epsilon = 1e-12);
        assert_relative_eq!(s.up.norm(), 1.0, epsilon = 1e-12);
    }

    #[test]
    fn fitted_cameras_show_every_corner_inside_the_image() {
        for view in [View::Front, View::Side, View::ThreeQuarter, View::Back] {
            for (w, h) in [(320u32, 180u32), (300, 600)] {
                let aspect = w as f64 / h as f64;
                for cam in [
                    Camera::fit(&body_box(), view, aspect),
                    Camera::fit_orthographic(&body_box(), view, aspect),
                ] {
                    let p = Projector::new(&cam, w, h);
                    let mut touches = false;
                    for q in corners(&body_box()) {
                        let s = p.project(&q).expect("in front of the camera");
                        assert!(s[0] >= 0.0 && s[0] <= w as f32, "{view:?} {s:?}");
                        assert!(s[1] >= 0.0 && s[1] <= h as f32, "{view:?} {s:?}");
                        touches |= s[0] < 0.1 * w as f32 || s[1] < 0.1 * h as f32;
                    }
                    assert!(touches, "{view:?}: the fit is tight, not tiny");
                }
            }
        }
    }

    #[test]
    fn zoom_pan_and_rotate() {
        let mut c = Camera::fit(&body_box(), View::Front, 1.0);
        let d = c.distance;
        c.zoom(2.0);
        assert_relative_eq!(c.distance, d / 2.0, epsilon = 1e-12);
        let (t, b) = (c.target, c.basis());
        c.pan(0.1, -0.2);
        assert_relative_eq!(c.target, t + b.right * 0.1 - b.up * 0.2, epsilon = 1e-12);
        assert_relative_eq!(c.basis().eye - c.target, b.eye - t, epsilon = 1e-12);
        c.rotate(0.0, 10.0);
        assert!(c.pitch < std::f64::consts::FRAC_PI_2);
        let mut o = Camera::fit_orthographic(&body_box(), View::Front, 1.0);
        let Projection::Orthographic { height } = o.projection else {
            panic!()
        };
        o.zoom(4.0);
        assert_eq!(
            o.projection,
            Projection::Orthographic {
                height: height / 4.0
            }
        );
        assert_eq!(View::parse("three-quarter"), Some(View::ThreeQuarter));
        assert_eq!(View::parse("top"), None);
    }

    #[test]
    fn turntable_keeps_scale_and_turns_all_the_way() {
        let b = turntable_bounds(&body_box());
        let c = Camera::fit(&b, View::Front, 1.0);
        let frames = c.turntable(8);
        assert_eq!(frames.len(), 8);
        assert!(frames.iter().all(|f| f.distance == c.distance));
        assert_relative_eq!(frames[4].yaw, std::f64::consts::PI, epsilon = 1e-12);
    }
}
