//! Optical elements and refractive indices written as text, as `luz polar apply` and
//! `luz polar fresnel` take them: `linear-polarizer:30`, `retarder:0:90`, `0.18+3.42i`.
//! Every number must be finite, gains of passive elements lie in [0, 1], and the errors
//! quote the text and say the rule.

use crate::error::PolarError;
use crate::mueller::Mueller;
use num_complex::Complex64;
use std::f64::consts::FRAC_PI_4;

fn bad(spec: &str, rule: impl Into<String>) -> PolarError {
    PolarError::BadSpec {
        spec: spec.to_string(),
        rule: rule.into(),
    }
}

/// Degrees to radians, exact for multiples of 45° (so 90° polarizers cross exactly).
pub fn radians(deg: f64) -> f64 {
    deg / 45.0 * FRAC_PI_4
}

/// A relative refractive index `N`, `N+Ki` or `N-Ki` (also with `j`): finite, with a
/// positive real part and |n| ≤ 1000 (real materials stay below 100; larger values
/// overflow the Fresnel formulas), and absorption K ≥ 0.
pub fn refractive_index(text: &str) -> Result<Complex64, PolarError> {
    let t: String = text.chars().filter(|c| !c.is_whitespace()).collect();
    let number = |s: &str, what: &str| -> Result<f64, PolarError> {
        s.parse::<f64>()
            .map_err(|_| bad(text, format!("{what} {s:?} is not a number")))
    };
    let eta = match t.strip_suffix(['i', 'j']) {
        None => Complex64::new(number(&t, "the index")?, 0.0),
        Some(b) => {
            let bytes = b.as_bytes();
            let split = (1..bytes.len())
                .rev()
                .find(|&i| {
                    (bytes[i] == b'+' || bytes[i] == b'-') && !matches!(bytes[i - 1], b'e' | b'E')
                })
                .ok_or_else(|| bad(text, "expected N+Ki"))?;
            let re = number(&b[..split], "the real part")?;
            let im_text = &b[split..];
            let im = match im_text {
                "+" => 1.0,
                "-" => -1.0,
                _ => number(im_text, "the imaginary part")?,
            };
            Complex64::new(re, im)
        }
    };
    if !(eta.re.is_finite() && eta.im.is_finite() && eta.re > 0.0 && eta.norm() <= 1e3) {
        return Err(bad(
            text,
            "the index must have a finite real part > 0 and |n| <= 1000 (real materials stay below 100; larger values overflow the Fresnel formulas)",
        ));
    }
    if eta.im < 0.0 {
        return Err(bad(
            text,
            format!("K = {} < 0; K is absorption and must be >= 0", eta.im),
        ));
    }
    Ok(eta)
}

/// Finite numbers separated by `,` or `:`.
pub fn numbers(text: &str) -> Result<Vec<f64>, PolarError> {
    text.split([',', ':'])
        .map(|p| match p.trim().parse::<f64>() {
            Ok(v) if v.is_finite() => Ok(v),
            Ok(v) => Err(bad(text, format!("{v} is not a finite number"))),
            Err(_) => Err(bad(text, format!("{p:?} is not a number"))),
        })
        .collect()
}

/// A gain of a passive element: in [0, 1] (it cannot add light or make it negative).
fn gain(spec: &str, name: &str, v: f64) -> Result<f64, PolarError> {
    if (0.0..=1.0).contains(&v) {
        Ok(v)
    } else {
        Err(bad(
            spec,
            format!(
                "the {name} {v} must lie in [0, 1] (a passive element cannot add light or make it negative)"
            ),
        ))
    }
}

/// The names [`element`] knows.
pub const ELEMENTS: &str = "linear-polarizer:A, quarter-wave:A, half-wave:A, retarder:A:PHASE, \
rotator:A, diattenuator:TX:TY, attenuator:S, depolarizer:S (angles in degrees)";

/// One optical element written as `NAME:ARGS` (see [`ELEMENTS`]); angles in degrees from
/// the frame's x axis (Mitsuba's and Goldstein's conventions, docs/polarization.md).
pub fn element(spec: &str) -> Result<Mueller, PolarError> {
    let (name, rest) = spec.split_once(':').unwrap_or((spec, ""));
    let args = if rest.is_empty() {
        Vec::new()
    } else {
        numbers(rest).map_err(|e| match e {
            PolarError::BadSpec { rule, .. } => bad(spec, rule),
            other => other,
        })?
    };
    let need = |n: usize| -> Result<(), PolarError> {
        if args.len() == n {
            Ok(())
        } else {
            Err(bad(
                spec,
                format!("{name} takes {n} value(s), got {}", args.len()),
            ))
        }
    };
    Ok(match name {
        "linear-polarizer" | "polarizer" => {
            need(1)?;
            Mueller::linear_polarizer(radians(args[0]))
        }
        "quarter-wave" => {
            need(1)?;
            Mueller::quarter_wave(radians(args[0]))
        }
        "half-wave" => {
            need(1)?;
            Mueller::half_wave(radians(args[0]))
        }
        "retarder" => {
            need(2)?;
            Mueller::linear_retarder(radians(args[0]), radians(args[1]))
        }
        "rotator" => {
            need(1)?;
            Mueller::rotator(radians(args[0]))
        }
        "diattenuator" => {
            need(2)?;
            Mueller::diattenuator(
                gain(spec, "x transmittance", args[0])?,
                gain(spec, "y transmittance", args[1])?,
            )?
        }
        "attenuator" => {
            need(1)?;
            Mueller::attenuator(gain(spec, "transmittance", args[0])?)
        }
        "depolarizer" => {
            need(1)?;
            Mueller::depolarizer(gain(spec, "transmittance", args[0])?)
        }
        _ => return Err(bad(spec, format!("unknown element; expected {ELEMENTS}"))),
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::Stokes;

    #[test]
    fn indices_parse_with_and_without_absorption() {
        assert_eq!(refractive_index("1.5").ok(), Some(Complex64::new(1.5, 0.0)));
        assert_eq!(
            refractive_index("0.18+3.42i").ok(),
            Some(Complex64::new(0.18, 3.42))
        );
        assert_eq!(
            refractive_index("1e-1+2E+0j").ok(),
            Some(Complex64::new(0.1, 2.0))
        );
        for bad in ["0.18-3.42i", "abc", "nan", "1e300", "-1.5", "inf+1i"] {
            assert!(refractive_index(bad).is_err(), "{bad}");
        }
    }

    #[test]
    fn crossed_polarizers_block_and_gains_stay_passive() {
        let a = element("linear-polarizer:0").unwrap();
        let b = element("linear-polarizer:90").unwrap();
        assert_eq!(b * (a * Stokes::unpolarized(1.0)), Stokes::ZERO);
        for bad in [
            "quarter-wave",
            "mirror:3",
            "attenuator:-2",
            "depolarizer:2",
            "linear-polarizer:nan",
            "diattenuator:1:7",
        ] {
            let e = element(bad).unwrap_err().to_string();
            assert!(e.contains(bad.split(':').next().unwrap()), "{bad}: {e}");
        }
    }
}
