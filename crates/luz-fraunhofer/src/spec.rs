//! Apertures and the options of a pattern job written as text, as `luz pattern` takes
//! them.
//!
//! * [`aperture`]: `circle:R`, `hexagon:R`, `polygon:N[:R]`, `cd-pit`, `cd-tracks[:SEED]`,
//!   `slit[:W]`, `grating:N[:W[:SPACING]]`, `grating2d:N[:HOLE[:SPACING]]`, or an image
//!   file (sizes in pixels).
//! * [`form`]: `modulus`, `squared`, `log-squared[:W]`; [`normalisation`]: `peak`,
//!   `excluding-peak`, `energy`, `none`; [`layout`]: `corner`, `centred` (or `centered`); [`light`]:
//!   `equal`, `d65`, `laser:NM`; [`colour`]: `rgb3`, `spectral[:N]`.
//!
//! Every number must be finite and positive; an error names the text and the rule.

use crate::aperture::Aperture;
use crate::colour::Illuminant;
use crate::error::{FraunhoferError, Result};
use crate::job::{Colour, NormaliseBy};
use crate::pattern::{Form, Layout};
use std::path::Path;

/// The shapes [`aperture`] knows, for help and error messages.
pub const SHAPES: &str = "circle[:R], hexagon[:R], polygon:N[:R], cd-pit, cd-tracks[:SEED], \
slit[:W], grating:N[:W[:SPACING]], grating2d:N[:HOLE[:SPACING]], or an image file";

fn bad(spec: &str, rule: String) -> FraunhoferError {
    FraunhoferError::BadSpec {
        spec: spec.to_string(),
        rule,
    }
}

fn num(spec: &str, s: &str, what: &str) -> Result<f64> {
    s.parse::<f64>()
        .ok()
        .filter(|v| v.is_finite() && *v > 0.0)
        .ok_or_else(|| {
            bad(
                spec,
                format!("the {what} {s:?} must be a finite number > 0"),
            )
        })
}

fn count(spec: &str, s: &str, what: &str) -> Result<usize> {
    s.parse::<usize>()
        .ok()
        .filter(|v| *v > 0)
        .ok_or_else(|| bad(spec, format!("the {what} {s:?} must be a positive integer")))
}

/// The aperture `spec` on a `size × size` grid: `pitch` overrides the shape's pixel pitch
/// (metres), `supersample` anti-aliases its edges (samples per pixel side).
pub fn aperture(
    spec: &str,
    size: usize,
    pitch: Option<f64>,
    supersample: usize,
) -> Result<Aperture> {
    let (n, s) = (size, supersample);
    let parts: Vec<&str> = spec.split(':').collect();
    let arg = |i: usize| parts.get(i).copied();
    let default_r = n as f64 / 8.0;
    let pitch = |default_m: f64| pitch.unwrap_or(default_m);
    let radius = |i: usize| arg(i).map_or(Ok(default_r), |v| num(spec, v, "radius"));
    let required = |i: usize, what: &str, form: &str| {
        arg(i).ok_or_else(|| bad(spec, format!("{} needs a {what}: {form}", parts[0])))
    };
    // The most parameters each shape takes (its name included): more are refused, not
    // dropped.
    let most = match parts[0] {
        "cd-pit" => Some((1, "cd-pit")),
        "circle" => Some((2, "circle[:R]")),
        "hexagon" => Some((2, "hexagon[:R]")),
        "cd-tracks" => Some((2, "cd-tracks[:SEED]")),
        "slit" => Some((2, "slit[:W]")),
        "polygon" => Some((3, "polygon:N[:R]")),
        "grating" => Some((4, "grating:N[:W[:SPACING]]")),
        "grating2d" => Some((4, "grating2d:N[:HOLE[:SPACING]]")),
        _ => None,
    };
    if let Some((most, form)) = most
        && parts.len() > most
    {
        return Err(bad(
            spec,
            format!(
                "{} takes at most {} parameter{} ({form}): `{}` does not apply",
                parts[0],
                most - 1,
                if most == 2 { "" } else { "s" },
                parts[most..].join(":")
            ),
        ));
    }
    Ok(match parts[0] {
        "circle" => Aperture::circle(n, radius(1)?, pitch(1e-6), s)?,
        "hexagon" => Aperture::hexagon(n, radius(1)?, pitch(1e-6), s)?,
        "polygon" => {
            let sides = count(
                spec,
                required(1, "side count", "polygon:N[:R]")?,
                "side count",
            )?;
            Aperture::polygon(n, sides, radius(2)?, pitch(1e-6), s)?
        }
        "cd-pit" => {
            let p = pitch(crate::aperture::cd::SHORTEST_PIT / (n as f64 / 8.0));
            Aperture::cd_pit(n, p, s)?
        }
        "cd-tracks" => {
            let seed = arg(1).map_or(Ok(1), |v| {
                v.parse::<u64>()
                    .map_err(|_| bad(spec, format!("the seed {v:?} must be an integer")))
            })?;
            let p = pitch(crate::aperture::cd::TRACK_PITCH * 16.0 / n as f64);
            Aperture::cd_tracks(n, p, seed, s)?
        }
        "slit" => {
            let w = arg(1).map_or(Ok(n as f64 / 32.0), |v| num(spec, v, "slit width"))?;
            Aperture::slit(n, w, pitch(1e-6), s)?
        }
        "grating" => {
            let k = count(
                spec,
                required(1, "slit count", "grating:N[:W[:SPACING]]")?,
                "slit count",
            )?;
            let w = arg(2).map_or(Ok(n as f64 / 64.0), |v| num(spec, v, "slit width"))?;
            let sp = arg(3).map_or(Ok(4.0 * w), |v| num(spec, v, "slit spacing"))?;
            Aperture::grating(n, k, w, sp, pitch(1e-6), s)?
        }
        "grating2d" => {
            let k = count(
                spec,
                required(1, "hole count", "grating2d:N[:HOLE[:SPACING]]")?,
                "hole count",
            )?;
            let h = arg(2).map_or(Ok(n as f64 / 64.0), |v| num(spec, v, "hole size"))?;
            let sp = arg(3).map_or(Ok(3.0 * h), |v| num(spec, v, "hole spacing"))?;
            Aperture::grating_2d(n, k, k, h, sp, pitch(1e-6), s)?
        }
        _ => {
            let path = Path::new(spec);
            // Anything that exists goes to the reader, which names a directory, a FIFO
            // or a device as such.
            if !path.exists() {
                return Err(bad(
                    spec,
                    format!("neither a built-in shape ({SHAPES}) nor a readable file"),
                ));
            }
            Aperture::from_image_file(path, pitch(1e-6))?
        }
    })
}

/// The display form `spec`: `modulus`, `squared` or `log-squared[:W]` (W, the log weight,
/// default 1000).
pub fn form(spec: &str) -> Result<Form> {
    let (name, w) = spec
        .split_once(':')
        .map_or((spec, None), |(a, b)| (a, Some(b)));
    if let (Some(w), "modulus" | "squared") = (w, name) {
        return Err(bad(
            spec,
            format!("{name} takes no parameter (`:{w}` does not apply); only log-squared[:W] does"),
        ));
    }
    Ok(match name {
        "modulus" => Form::Modulus,
        "squared" => Form::Squared,
        "log-squared" => Form::LogSquared {
            weight: w.map_or(Ok(1000.0), |v| num(spec, v, "log weight"))? as f32,
        },
        _ => {
            return Err(bad(
                spec,
                "expected modulus, squared or log-squared[:W]".into(),
            ));
        }
    })
}

/// The light of a spectral composite: `equal`, `d65` or `laser:NM`.
pub fn light(spec: &str) -> Result<Illuminant> {
    Ok(match spec {
        "equal" => Illuminant::EqualEnergy,
        "d65" => Illuminant::D65,
        _ => match spec.strip_prefix("laser:") {
            Some(nm) => Illuminant::Laser {
                wavelength_nm: num(spec, nm, "laser wavelength")?,
            },
            None => return Err(bad(spec, "expected equal, d65 or laser:NM".into())),
        },
    })
}

/// The layout `spec`: `corner` (zero frequency at the corners) or `centred` (also spelt
/// `centered`).
pub fn layout(spec: &str) -> Result<Layout> {
    match spec {
        "corner" => Ok(Layout::Corner),
        "centered" | "centred" => Ok(Layout::Centred),
        _ => Err(bad(spec, "expected corner or centred".into())),
    }
}

/// The normalisation `spec`: `peak`, `excluding-peak`, `energy` or `none`.
pub fn normalisation(spec: &str) -> Result<NormaliseBy> {
    match spec {
        "peak" => Ok(NormaliseBy::Peak),
        "excluding-peak" => Ok(NormaliseBy::ExcludingPeak),
        "energy" => Ok(NormaliseBy::Energy),
        "none" => Ok(NormaliseBy::None),
        _ => Err(bad(
            spec,
            "expected peak, excluding-peak, energy or none".into(),
        )),
    }
}

/// The colour `spec`: `rgb3` (the thesis's three scaled channels) or `spectral[:N]` (N
/// wavelengths, default 31).
pub fn colour(spec: &str) -> Result<Colour> {
    if spec == "rgb3" {
        return Ok(Colour::Thesis);
    }
    match spec.strip_prefix("spectral") {
        Some("") => Ok(Colour::Spectral { samples: 31 }),
        Some(rest) => match rest.strip_prefix(':') {
            Some(v) => Ok(Colour::Spectral {
                samples: count(spec, v, "spectral sample count")?,
            }),
            None => Err(bad(spec, "expected rgb3 or spectral[:N]".into())),
        },
        None => Err(bad(spec, "expected rgb3 or spectral[:N]".into())),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn job_options_parse_and_bad_ones_name_the_rule() {
        assert_eq!(
            form("log-squared:300").unwrap(),
            Form::LogSquared { weight: 300.0 }
        );
        assert_eq!(form("squared").unwrap(), Form::Squared);
        assert_eq!(layout("centred").unwrap(), Layout::Centred);
        assert_eq!(
            colour("spectral").unwrap(),
            Colour::Spectral { samples: 31 }
        );
        assert_eq!(
            colour("spectral:1").unwrap(),
            Colour::Spectral { samples: 1 }
        );
        assert_eq!(
            normalisation("excluding-peak").unwrap(),
            NormaliseBy::ExcludingPeak
        );
        assert!(matches!(
            light("laser:632.8").unwrap(),
            Illuminant::Laser { wavelength_nm } if wavelength_nm == 632.8
        ));
        for (e, rule) in [
            (form("cubed").unwrap_err(), "expected modulus"),
            (form("squared:3").unwrap_err(), "takes no parameter"),
            (form("log-squared:nan").unwrap_err(), "finite"),
            (light("laser:0").unwrap_err(), "finite number > 0"),
            (light("sun").unwrap_err(), "expected equal"),
            (layout("sideways").unwrap_err(), "expected corner"),
            (normalisation("max").unwrap_err(), "expected peak"),
            (colour("spectral:0").unwrap_err(), "positive integer"),
            (colour("spectralx").unwrap_err(), "expected rgb3"),
        ] {
            assert!(e.to_string().contains(rule), "{e}");
        }
    }

    #[test]
    fn shapes_parse_and_bad_numbers_name_the_rule() {
        for ok in [
            "circle",
            "circle:4",
            "hexagon:5",
            "polygon:7",
            "cd-pit",
            "slit:2",
            "grating:3",
        ] {
            assert!(aperture(ok, 32, None, 2).is_ok(), "{ok}");
        }
        for (bad, rule) in [
            ("circle:nan", "finite"),
            ("circle:-3", "finite"),
            ("polygon", "side count"),
            ("polygon:0", "positive integer"),
            ("no-such-shape", "built-in shape"),
            ("circle:1:2:3", "`2:3` does not apply"),
            ("cd-pit:4", "at most 0 parameters"),
            ("polygon:5:3:1", "`1` does not apply"),
            ("grating:3:1:4:9", "`9` does not apply"),
            ("grating:1000000000000", "at most one slit"),
            ("grating2d:100000", "at most one hole"),
        ] {
            let e = aperture(bad, 32, None, 2).unwrap_err().to_string();
            assert!(e.contains(rule), "{bad}: {e}");
        }
    }
}
