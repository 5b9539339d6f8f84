//! The few distribution functions the core needs: the normal distribution's tail and its
//! quantile (the mapping's plausibility radius, the pose-leak check's significance).

use crate::geom::Real;

/// `erfc(x)` for `x >= 0` (Abramowitz and Stegun 7.1.26, error under 1.5e-7).
pub fn erfc(x: Real) -> Real {
    let t = 1.0 / (1.0 + 0.327_591_1 * x);
    let poly = t
        * (0.254_829_592
            + t * (-0.284_496_736
                + t * (1.421_413_741 + t * (-1.453_152_027 + t * 1.061_405_429))));
    poly * (-x * x).exp()
}

/// The standard normal quantile `z` with `P(Z > z) = q`, for `0 < q < 0.5` (Abramowitz and
/// Stegun 26.2.23, error under 4.5e-4).
pub fn upper_quantile(q: Real) -> Real {
    let t = (-2.0 * q.ln()).sqrt();
    t - (2.515_517 + t * (0.802_853 + t * 0.010_328))
        / (1.0 + t * (1.432_788 + t * (0.189_269 + t * 0.001_308)))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_tail_and_the_quantile_match_the_tables() {
        // P(|Z| > 1.96) = 0.05; P(Z > 3.090) = 0.001.
        assert!((erfc(1.96 / std::f64::consts::SQRT_2) - 0.05).abs() < 1e-4);
        assert!((upper_quantile(0.025) - 1.960).abs() < 1e-3);
        assert!((upper_quantile(0.001) - 3.090).abs() < 1e-3);
    }
}
