//! Powell's direction-set method with Brent line minimization (Numerical Recipes ch. 10),
//! the minimizer the thesis names for skeleton fitting (after Seo and Magnenat-Thalmann).
//!
//! Derivative-free: the skeleton error is a sum of distances through skinning, cheap to
//! evaluate and awkward to differentiate.

/// Settings of [`minimize`].
#[derive(Debug, Clone, Copy)]
pub struct PowellConfig {
    /// Most sweeps over the direction set.
    pub max_iterations: usize,
    /// Stop when one sweep lowers f by less than this fraction (plus an absolute floor).
    pub ftol: f64,
    /// Absolute improvement below which a sweep counts as converged.
    pub fabs: f64,
    /// Relative tolerance of each line minimization.
    pub line_tol: f64,
}

impl Default for PowellConfig {
    fn default() -> Self {
        PowellConfig {
            max_iterations: 40,
            ftol: 1e-6,
            fabs: 1e-10,
            line_tol: 1e-4,
        }
    }
}

/// Result of [`minimize`].
#[derive(Debug, Clone)]
pub struct Minimum {
    /// Argument of the minimum found.
    pub x: Vec<f64>,
    /// Function value there.
    pub f: f64,
    /// Sweeps over the direction set.
    pub iterations: usize,
    /// Function evaluations.
    pub evaluations: usize,
}

/// Minimizes `f` from `x0`; `steps[i]` is the initial extent along coordinate `i` (the first
/// bracket of each line search), so it sets the scale of each parameter.
pub fn minimize(
    f: &mut dyn FnMut(&[f64]) -> f64,
    x0: &[f64],
    steps: &[f64],
    cfg: &PowellConfig,
) -> Minimum {
    let n = x0.len();
    let mut evals = 0usize;
    let mut eval = |x: &[f64]| {
        evals += 1;
        f(x)
    };
    let mut x = x0.to_vec();
    let mut fx = eval(&x);
    let mut dirs: Vec<Vec<f64>> = (0..n)
        .map(|i| {
            let mut d = vec![0.0; n];
            d[i] = steps.get(i).copied().unwrap_or(1.0);
            d
        })
        .collect();
    let mut iterations = 0;
    while iterations < cfg.max_iterations {
        iterations += 1;
        let (x_start, f_start) = (x.clone(), fx);
        let (mut biggest, mut biggest_i) = (0.0, 0);
        for (i, d) in dirs.iter().enumerate() {
            let before = fx;
            let (t, ft) = line_min(&mut eval, &x, d, fx, cfg.line_tol);
            for k in 0..n {
                x[k] += t * d[k];
            }
            fx = ft;
            if before - fx > biggest {
                biggest = before - fx;
                biggest_i = i;
            }
        }
        if 2.0 * (f_start - fx) <= cfg.ftol * (f_start.abs() + fx.abs()) + cfg.fabs {
            break;
        }
        // Extrapolated point and the NR test for replacing the direction of largest decrease.
        let delta: Vec<f64> = (0..n).map(|k| x[k] - x_start[k]).collect();
        let xe: Vec<f64> = (0..n).map(|k| 2.0 * x[k] - x_start[k]).collect();
        let fe = eval(&xe);
        if fe < f_start {
            let t = 2.0 * (f_start - 2.0 * fx + fe) * (f_start - fx - biggest).powi(2)
                - biggest * (f_start - fe).powi(2);
            if t < 0.0 {
                let (s, fs) = line_min(&mut eval, &x, &delta, fx, cfg.line_tol);
                for k in 0..n {
                    x[k] += s * delta[k];
                }
                fx = fs;
                dirs[biggest_i] = dirs[n - 1].clone();
                dirs[n - 1] = delta;
            }
        }
    }
    Minimum {
        x,
        f: fx,
        iterations,
        evaluations: evals,
    }
}

const GOLD: f64 = 1.618_033_988_749_895;
const CGOLD: f64 = 0.381_966_011_250_105;

/// Minimizes `g(t) = f(x + t d)`; returns `(t, g(t))`, never worse than `t = 0`.
fn line_min(
    eval: &mut dyn FnMut(&[f64]) -> f64,
    x: &[f64],
    d: &[f64],
    f0: f64,
    tol: f64,
) -> (f64, f64) {
    let mut buf = vec![0.0; x.len()];
    let mut g = |t: f64| {
        for k in 0..x.len() {
            buf[k] = x[k] + t * d[k];
        }
        eval(&buf)
    };
    // Bracket (mnbrak).
    let (mut a, mut b) = (0.0, 1.0);
    let (mut fa, mut fb) = (f0, g(b));
    if fb > fa {
        std::mem::swap(&mut a, &mut b);
        std::mem::swap(&mut fa, &mut fb);
    }
    let mut c = b + GOLD * (b - a);
    let mut fc = g(c);
    let mut guard = 0;
    while fb > fc && guard < 50 {
        guard += 1;
        let (na, nfa) = (b, fb);
        b = c;
        fb = fc;
        a = na;
        fa = nfa;
        c = b + GOLD * (b - a);
        fc = g(c);
    }
    let _ = fa;
    // Brent on [min(a, c), max(a, c)] with b the best point so far.
    let (mut lo, mut hi) = if a < c { (a, c) } else { (c, a) };
    let (mut xb, mut w, mut v) = (b, b, b);
    let (mut fxb, mut fw, mut fv) = (fb, fb, fb);
    let (mut dstep, mut e): (f64, f64) = (0.0, 0.0);
    for _ in 0..60 {
        let xm = 0.5 * (lo + hi);
        let tol1 = tol * xb.abs() + 1e-10;
        let tol2 = 2.0 * tol1;
        if (xb - xm).abs() <= tol2 - 0.5 * (hi - lo) {
            break;
        }
        let mut golden = true;
        if e.abs() > tol1 {
            let r = (xb - w) * (fxb - fv);
            let mut q = (xb - v) * (fxb - fw);
            let mut p = (xb - v) * q - (xb - w) * r;
            q = 2.0 * (q - r);
            if q > 0.0 {
                p = -p;
            }
            q = q.abs();
            let etemp = e;
            e = dstep;
            if !(p.abs() >= (0.5 * q * etemp).abs() || p <= q * (lo - xb) || p >= q * (hi - xb)) {
                dstep = p / q;
                let u = xb + dstep;
                if u - lo < tol2 || hi - u < tol2 {
                    dstep = tol1.copysign(xm - xb);
                }
                golden = false;
            }
        }
        if golden {
            e = if xb >= xm { lo - xb } else { hi - xb };
            dstep = CGOLD * e;
        }
        let u = if dstep.abs() >= tol1 {
            xb + dstep
        } else {
            xb + tol1.copysign(dstep)
        };
        let fu = g(u);
        if fu <= fxb {
            if u >= xb {
                lo = xb;
            } else {
                hi = xb;
            }
            v = w;
            fv = fw;
            w = xb;
            fw = fxb;
            xb = u;
            fxb = fu;
        } else {
            if u < xb {
                lo = u;
            } else {
                hi = u;
            }
            if fu <= fw || w == xb {
                v = w;
                fv = fw;
                w = u;
                fw = fu;
            } else if fu <= fv || v == xb || v == w {
                v = u;
                fv = fu;
            }
        }
    }
    if fxb <= f0 { (xb, fxb) } else { (0.0, f0) }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rosenbrock() {
        let mut f = |x: &[f64]| (1.0 - x[0]).powi(2) + 100.0 * (x[1] - x[0] * x[0]).powi(2);
        let cfg = PowellConfig {
            max_iterations: 200,
            ftol: 1e-12,
            fabs: 1e-16,
            line_tol: 1e-8,
        };
        let m = minimize(&mut f, &[-1.2, 1.0], &[0.1, 0.1], &cfg);
        assert!(
            (m.x[0] - 1.0).abs() < 1e-4 && (m.x[1] - 1.0).abs() < 1e-4,
            "{m:?}"
        );
    }

    #[test]
    fn quadratic_bowl_in_five_dimensions_and_never_worse() {
        let c = [1.0, -2.0, 0.5, 3.0, -0.1];
        let mut f = |x: &[f64]| {
            x.iter()
                .zip(&c)
                .enumerate()
                .map(|(i, (a, b))| (i + 1) as f64 * (a - b).powi(2))
                .sum()
        };
        let m = minimize(&mut f, &[0.0; 5], &[1.0; 5], &PowellConfig::default());
        for (a, b) in m.x.iter().zip(&c) {
            assert!((a - b).abs() < 1e-3, "{m:?}");
        }
        // Non-smooth (the thesis's unsquared distances): still descends to the minimum.
        let mut g = |x: &[f64]| (x[0] - 0.3).abs() + (x[1] + 0.2).abs() * 2.0;
        let m = minimize(&mut g, &[1.0, 1.0], &[0.5, 0.5], &PowellConfig::default());
        assert!(m.f < 1e-3, "{m:?}");
    }
}
