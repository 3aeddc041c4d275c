//! Real roots of low-degree polynomials on an interval, by derivative isolation and
//! bracketed Newton steps (bisection where a step would leave the bracket): robust at
//! double roots and for tangent (grazing) configurations, where closed formulas for cubics
//! and quartics lose accuracy.

/// p(x) for coefficients in increasing degree.
#[inline]
pub fn eval(coefficients: &[f64], x: f64) -> f64 {
    coefficients.iter().rev().fold(0.0, |acc, &c| acc * x + c)
}

/// The real roots of the polynomial with `coefficients` (increasing degree, at most
/// degree 8) in `[lo, hi]`, sorted. Roots of even multiplicity (no sign change) are found
/// only when the polynomial is exactly zero at a critical point; a polynomial that does not
/// change sign contributes nothing, which is what chord computations need.
pub fn roots_in(coefficients: &[f64], lo: f64, hi: f64) -> Vec<f64> {
    let mut c = coefficients.to_vec();
    while c.len() > 1 && c[c.len() - 1] == 0.0 {
        c.pop();
    }
    let mut out = Vec::new();
    if c.len() < 2 || lo.is_nan() || hi.is_nan() || lo >= hi {
        return out;
    }
    if c.len() == 2 {
        let x = -c[0] / c[1];
        if x >= lo && x <= hi {
            out.push(x);
        }
        return out;
    }
    // Critical points split [lo, hi] into monotone pieces.
    let derivative: Vec<f64> = c
        .iter()
        .enumerate()
        .skip(1)
        .map(|(k, &v)| k as f64 * v)
        .collect();
    let mut knots = vec![lo];
    knots.extend(roots_in(&derivative, lo, hi));
    knots.push(hi);
    for w in knots.windows(2) {
        let (a, b) = (w[0], w[1]);
        let (fa, fb) = (eval(&c, a), eval(&c, b));
        if fa == 0.0 {
            if out.last().is_none_or(|&l| l < a) {
                out.push(a);
            }
            continue;
        }
        if fa.signum() != fb.signum() {
            if fb == 0.0 {
                continue; // pushed as the next piece's left end
            }
            out.push(refine(&c, a, b, fa));
        }
    }
    let fh = eval(&c, hi);
    if fh == 0.0 && out.last().is_none_or(|&l| l < hi) {
        out.push(hi);
    }
    out
}

/// The root in a monotone bracket [a, b] with `f(a) = fa` of the opposite sign to f(b):
/// Newton steps from the midpoint, each kept only if it lands strictly inside the current
/// bracket (else the bracket's midpoint is taken), and the bracket shrunk on every
/// evaluation. On a monotone piece this converges quadratically near the root and never
/// worse than bisection; it stops when a step no longer moves the iterate.
fn refine(c: &[f64], mut a: f64, mut b: f64, fa: f64) -> f64 {
    let sa = fa.signum();
    let mut x = 0.5 * (a + b);
    for _ in 0..200 {
        let (f, df) = eval_with_derivative(c, x);
        if f == 0.0 {
            return x;
        }
        if f.signum() == sa {
            a = x;
        } else {
            b = x;
        }
        let newton = x - f / df;
        let next = if newton > a && newton < b {
            newton
        } else {
            0.5 * (a + b)
        };
        if next == x || !(next > a && next < b) {
            break;
        }
        let step = (next - x).abs();
        x = next;
        if step <= 4.0 * f64::EPSILON * x.abs().max(f64::MIN_POSITIVE) {
            break;
        }
    }
    x
}

/// (p(x), p′(x)) by Horner's scheme.
#[inline]
fn eval_with_derivative(coefficients: &[f64], x: f64) -> (f64, f64) {
    let mut p = 0.0;
    let mut dp = 0.0;
    for &c in coefficients.iter().rev() {
        dp = dp * x + p;
        p = p * x + c;
    }
    (p, dp)
}
