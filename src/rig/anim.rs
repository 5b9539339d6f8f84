//! Animation clips: per-bone translation, rotation and scale channels, sampled at any time.

use super::{Pose, Skeleton};
use crate::error::{Error, Result};
use crate::geom::{Quat, Real, Vec3};
use nalgebra as na;

/// How a channel interpolates between keys (glTF's `sampler.interpolation`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
pub enum Interpolation {
    /// Linear (slerp for rotations, along the shorter arc).
    Linear,
    /// Hold each key until the next.
    Step,
    /// Cubic Hermite with in/out tangents per key (values hold 3 entries per key).
    CubicSpline,
}

/// The keyed values of a channel. For [`Interpolation::CubicSpline`] each key holds three
/// entries: in-tangent, value, out-tangent.
#[derive(Debug, Clone, PartialEq)]
pub enum ChannelValues {
    /// Local translations.
    Translation(Vec<Vec3>),
    /// Local rotations.
    Rotation(Vec<Quat>),
    /// Local scales.
    Scale(Vec<Vec3>),
}

impl ChannelValues {
    /// Number of stored entries.
    pub fn len(&self) -> usize {
        match self {
            ChannelValues::Translation(v) | ChannelValues::Scale(v) => v.len(),
            ChannelValues::Rotation(v) => v.len(),
        }
    }

    /// True when there are no entries.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// `translation`, `rotation` or `scale` (glTF's `target.path`).
    pub fn path(&self) -> &'static str {
        match self {
            ChannelValues::Translation(_) => "translation",
            ChannelValues::Rotation(_) => "rotation",
            ChannelValues::Scale(_) => "scale",
        }
    }
}

/// One animated property of one bone.
#[derive(Debug, Clone, PartialEq)]
pub struct Channel {
    /// The animated bone (joint index).
    pub bone: usize,
    /// Interpolation between keys.
    pub interpolation: Interpolation,
    /// Key times in seconds, strictly increasing.
    pub times: Vec<Real>,
    /// Keyed values.
    pub values: ChannelValues,
}

/// A named animation.
#[derive(Debug, Clone, PartialEq)]
pub struct Clip {
    /// Name (glTF `animation.name`).
    pub name: String,
    /// The channels.
    pub channels: Vec<Channel>,
}

impl Channel {
    /// Checks key counts and times.
    ///
    /// # Errors
    /// [`Error::Invalid`] when times are empty, not increasing or not finite, or the value
    /// count does not match the key count.
    pub fn validate(&self, bone_count: usize) -> Result<()> {
        let bad = |m: String| Error::invalid("animation channel", m, "re-export the animation");
        if self.bone >= bone_count {
            return Err(bad(format!("targets bone {} of {bone_count}", self.bone)));
        }
        if self.times.is_empty() {
            return Err(bad("has no keys".into()));
        }
        if self.times.iter().any(|t| !t.is_finite()) || self.times.windows(2).any(|w| w[1] <= w[0])
        {
            return Err(bad(
                "key times are not finite and strictly increasing".into()
            ));
        }
        let per_key = if self.interpolation == Interpolation::CubicSpline {
            3
        } else {
            1
        };
        if self.values.len() != self.times.len() * per_key {
            return Err(bad(format!(
                "{} {} values for {} keys",
                self.values.len(),
                self.values.path(),
                self.times.len()
            )));
        }
        Ok(())
    }

    /// Key interval containing `t` and the fraction inside it (clamped at both ends).
    fn locate(&self, t: Real) -> (usize, usize, Real, Real) {
        let ts = &self.times;
        if t <= ts[0] || ts.len() == 1 {
            return (0, 0, 0.0, 0.0);
        }
        let last = ts.len() - 1;
        if t >= ts[last] {
            return (last, last, 0.0, 0.0);
        }
        let i = ts.partition_point(|&k| k <= t) - 1;
        let dt = ts[i + 1] - ts[i];
        (i, i + 1, (t - ts[i]) / dt, dt)
    }

    fn sample_vec(&self, v: &[Vec3], t: Real) -> Vec3 {
        let (i, j, u, dt) = self.locate(t);
        match self.interpolation {
            Interpolation::Step => v[i],
            Interpolation::Linear => v[i] * (1.0 - u) + v[j] * u,
            Interpolation::CubicSpline => {
                if i == j {
                    return v[3 * i + 1];
                }
                hermite(
                    v[3 * i + 1],
                    v[3 * i + 2] * dt,
                    v[3 * j + 1],
                    v[3 * j] * dt,
                    u,
                )
            }
        }
    }

    fn sample_quat(&self, q: &[Quat], t: Real) -> Quat {
        let (i, j, u, dt) = self.locate(t);
        match self.interpolation {
            Interpolation::Step => q[i],
            Interpolation::Linear => slerp(&q[i], &q[j], u),
            Interpolation::CubicSpline => {
                if i == j {
                    return q[3 * i + 1];
                }
                let c = |k: usize| q[k].into_inner().coords;
                let r = hermite4(
                    c(3 * i + 1),
                    c(3 * i + 2) * dt,
                    c(3 * j + 1),
                    c(3 * j) * dt,
                    u,
                );
                Quat::new_normalize(na::Quaternion::from(r))
            }
        }
    }
}

fn hermite(p0: Vec3, m0: Vec3, p1: Vec3, m1: Vec3, u: Real) -> Vec3 {
    let (u2, u3) = (u * u, u * u * u);
    p0 * (2.0 * u3 - 3.0 * u2 + 1.0)
        + m0 * (u3 - 2.0 * u2 + u)
        + p1 * (-2.0 * u3 + 3.0 * u2)
        + m1 * (u3 - u2)
}

fn hermite4(
    p0: na::Vector4<Real>,
    m0: na::Vector4<Real>,
    p1: na::Vector4<Real>,
    m1: na::Vector4<Real>,
    u: Real,
) -> na::Vector4<Real> {
    let (u2, u3) = (u * u, u * u * u);
    p0 * (2.0 * u3 - 3.0 * u2 + 1.0)
        + m0 * (u3 - 2.0 * u2 + u)
        + p1 * (-2.0 * u3 + 3.0 * u2)
        + m1 * (u3 - u2)
}

/// Spherical linear interpolation along the shorter arc.
pub(crate) fn slerp(a: &Quat, b: &Quat, u: Real) -> Quat {
    let (qa, mut qb) = (a.into_inner().coords, b.into_inner().coords);
    let mut d = qa.dot(&qb);
    if d < 0.0 {
        qb = -qb;
        d = -d;
    }
    let r = if d > 0.9995 {
        qa * (1.0 - u) + qb * u
    } else {
        let th = d.clamp(-1.0, 1.0).acos();
        let s = th.sin();
        qa * (((1.0 - u) * th).sin() / s) + qb * ((u * th).sin() / s)
    };
    Quat::new_normalize(na::Quaternion::from(r))
}

impl Clip {
    /// Time of the first key.
    pub fn start(&self) -> Real {
        self.channels
            .iter()
            .filter_map(|c| c.times.first().copied())
            .fold(Real::INFINITY, Real::min)
            .min(Real::INFINITY)
    }

    /// Time of the last key (the clip's length when it starts at 0).
    pub fn duration(&self) -> Real {
        self.channels
            .iter()
            .filter_map(|c| c.times.last().copied())
            .fold(0.0, Real::max)
    }

    /// Number of keys over all channels.
    pub fn key_count(&self) -> usize {
        self.channels.iter().map(|c| c.times.len()).sum()
    }

    /// Checks every channel.
    ///
    /// # Errors
    /// The first channel error, naming the clip.
    pub fn validate(&self, bone_count: usize) -> Result<()> {
        for (i, c) in self.channels.iter().enumerate() {
            c.validate(bone_count).map_err(|e| match e {
                Error::Invalid { msg, hint, .. } => {
                    Error::invalid(format!("clip {:?} channel {i}", self.name), msg, hint)
                }
                e => e,
            })?;
        }
        Ok(())
    }

    /// The pose at time `t` seconds (clamped to the keyed range): animated properties from the
    /// channels, everything else from the rest pose.
    pub fn sample(&self, skeleton: &Skeleton, t: Real) -> Pose {
        let mut pose = Pose::rest(skeleton);
        for c in &self.channels {
            let Some(bp) = pose.bones.get_mut(c.bone) else {
                continue;
            };
            match &c.values {
                ChannelValues::Translation(v) => bp.translation = c.sample_vec(v, t),
                ChannelValues::Scale(v) => bp.scale = c.sample_vec(v, t),
                ChannelValues::Rotation(q) => bp.rotation = c.sample_quat(q, t),
            }
        }
        pose
    }

    /// The pose at `t` with the clip looping over `[0, duration]`.
    pub fn sample_looped(&self, skeleton: &Skeleton, t: Real) -> Pose {
        let d = self.duration();
        let t = if d > 0.0 { t.rem_euclid(d) } else { 0.0 };
        self.sample(skeleton, t)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rig::skeleton::fixtures::chain3;
    use approx::assert_relative_eq;

    fn clip(interp: Interpolation) -> Clip {
        let q0 = Quat::identity();
        let q1 = Quat::from_axis_angle(&Vec3::z_axis(), 1.0);
        Clip {
            name: "bend".into(),
            channels: vec![
                Channel {
                    bone: 1,
                    interpolation: interp,
                    times: vec![0.0, 1.0],
                    values: ChannelValues::Rotation(vec![q0, q1]),
                },
                Channel {
                    bone: 0,
                    interpolation: interp,
                    times: vec![0.0, 2.0],
                    values: ChannelValues::Translation(vec![
                        Vec3::zeros(),
                        Vec3::new(2.0, 0.0, 0.0),
                    ]),
                },
            ],
        }
    }

    #[test]
    fn linear_and_step_sampling() {
        let s = chain3();
        let c = clip(Interpolation::Linear);
        c.validate(3).unwrap();
        assert_relative_eq!(c.duration(), 2.0);
        let p = c.sample(&s, 0.5);
        assert_relative_eq!(p.bones[1].rotation.angle(), 0.5, epsilon = 1e-12);
        assert_relative_eq!(p.bones[0].translation.x, 0.5, epsilon = 1e-12);
        let p = clip(Interpolation::Step).sample(&s, 0.5);
        assert_relative_eq!(p.bones[1].rotation.angle(), 0.0, epsilon = 1e-12);
        // Clamped past the end, wrapped when looped.
        assert_relative_eq!(
            c.sample(&s, 5.0).bones[0].translation.x,
            2.0,
            epsilon = 1e-12
        );
        assert_relative_eq!(
            c.sample_looped(&s, 2.5).bones[0].translation.x,
            0.5,
            epsilon = 1e-12
        );
    }

    #[test]
    fn slerp_takes_short_arc() {
        let a = Quat::from_axis_angle(&Vec3::y_axis(), 0.1);
        let b = Quat::new_unchecked(-Quat::from_axis_angle(&Vec3::y_axis(), 0.3).into_inner());
        let m = slerp(&a, &b, 0.5);
        assert_relative_eq!(m.angle(), 0.2, epsilon = 1e-9);
    }

    #[test]
    fn cubic_spline_hits_keys_and_rejects_bad_counts() {
        let s = chain3();
        let v = |x: f64| Vec3::new(x, 0.0, 0.0);
        let c = Channel {
            bone: 0,
            interpolation: Interpolation::CubicSpline,
            times: vec![0.0, 1.0],
            values: ChannelValues::Translation(vec![v(0.), v(0.), v(0.), v(0.), v(1.), v(0.)]),
        };
        c.validate(3).unwrap();
        let clip = Clip {
            name: "c".into(),
            channels: vec![c.clone()],
        };
        assert_relative_eq!(clip.sample(&s, 1.0).bones[0].translation.x, 1.0);
        assert_relative_eq!(
            clip.sample(&s, 0.5).bones[0].translation.x,
            0.5,
            epsilon = 1e-12
        );
        let mut bad = c;
        bad.times = vec![0.0, 0.0];
        assert!(bad.validate(3).is_err());
    }
}
