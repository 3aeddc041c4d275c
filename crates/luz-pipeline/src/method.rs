//! Normal methods by name: the one parser behind `luz normals --method`, the `normals`
//! field of volume shapes in scene files and `luz render --normals`.

use crate::error::{PipelineError, Result};
use crate::sman::{SmanFromFile, SmanFromVoxels};
use luz_normals::{
    CovarianceBlob, FaceAverage, Gman, IntegralInvariant, Interpolation, NormalEstimator, Sobel,
};
use std::path::PathBuf;

/// The method names [`Method`] parses, for help and error messages.
pub const METHODS: &str = "face-average, sobel-trilinear, sobel-tricubic (Catmull-Rom), \
     sobel-bspline (cubic B-spline), gman[:ALPHA], ii[:R] (integral invariant, ball radius R, \
     default 5), covariance-blob[:A] (blob-weighted covariance, support A, default 5), sman[:FILE] \
     (SMAN from a coefficient file of `luz art --out`, or fitted to the voxels)";

/// A vertex-normal method of luz-normals with its parameters (theory §4).
#[derive(Debug, Clone, PartialEq)]
pub enum Method {
    /// Normalised average of the face normals around each vertex.
    FaceAverage,
    /// Sobel gradient interpolated to the vertices.
    Sobel(Interpolation),
    /// GMAN; `None` is the thesis's blob (α = 30.2523, a = 4.9416), `Some(α)` takes the
    /// radius from the cubic relation (theory eq 3.4).
    Gman(Option<f64>),
    /// Integral invariant (covariance of a ball of radius R ∩ object).
    IntegralInvariant(f64),
    /// Blob-weighted covariance with support A.
    CovarianceBlob(f64),
    /// SMAN from a coefficient file.
    SmanFile(PathBuf),
    /// SMAN fitted to the voxels of the source.
    Sman(SmanFromVoxels),
}

impl Method {
    /// Parses `face-average`, `sobel-tricubic`, `gman:30`, `ii:5`, `sman:c.nrrd`, … (see
    /// [`METHODS`]); `option` names the option or field in error messages.
    pub fn parse(spec: &str, option: &str) -> Result<Self> {
        let (name, arg) = match spec.split_once(':') {
            Some((n, a)) => (n, Some(a)),
            None => (spec, None),
        };
        let number = |what: &str| -> Result<Option<f64>> {
            // Every parameter (GMAN's α, the radius of ii, the support of covariance-blob)
            // is a positive length or taper: refused here under its own name, not later
            // under an estimator's internal one.
            arg.map(|a| match a.parse::<f64>() {
                Ok(v) if v.is_finite() && v > 0.0 => Ok(v),
                _ => Err(PipelineError::invalid(
                    option,
                    spec,
                    format!("the {what} after `{name}:` must be a finite number > 0"),
                )),
            })
            .transpose()
        };
        let no_arg = |m: Method| -> Result<Method> {
            match arg {
                Some(_) => Err(PipelineError::invalid(
                    option,
                    spec,
                    format!("method `{name}` takes no parameter"),
                )),
                None => Ok(m),
            }
        };
        match name {
            "face-average" => no_arg(Method::FaceAverage),
            "sobel-trilinear" => no_arg(Method::Sobel(Interpolation::Trilinear)),
            "sobel-tricubic" => no_arg(Method::Sobel(Interpolation::Tricubic)),
            "sobel-bspline" => no_arg(Method::Sobel(Interpolation::TricubicBSpline)),
            "gman" => Ok(Method::Gman(number("alpha")?)),
            "ii" => Ok(Method::IntegralInvariant(
                number("radius")?.unwrap_or(IntegralInvariant::DEFAULT_RADIUS),
            )),
            "covariance-blob" => Ok(Method::CovarianceBlob(
                number("support radius")?.unwrap_or(CovarianceBlob::DEFAULT_SUPPORT),
            )),
            "sman" => Ok(match arg {
                Some(file) if !file.is_empty() => Method::SmanFile(PathBuf::from(file)),
                Some(_) => {
                    return Err(PipelineError::invalid(
                        option,
                        spec,
                        "`sman:` needs a coefficient file after the colon",
                    ));
                }
                None => Method::Sman(SmanFromVoxels::default()),
            }),
            _ => Err(PipelineError::invalid(
                option,
                spec,
                format!("unknown method; expected one of {METHODS}"),
            )),
        }
    }

    /// A short, file-name-safe label: `face-average`, `gman`, `sman`, …
    pub fn label(&self) -> &'static str {
        match self {
            Method::FaceAverage => "face-average",
            Method::Sobel(Interpolation::Trilinear) => "sobel-trilinear",
            Method::Sobel(Interpolation::Tricubic) => "sobel-tricubic",
            Method::Sobel(Interpolation::TricubicBSpline) => "sobel-bspline",
            Method::Gman(_) => "gman",
            Method::IntegralInvariant(_) => "ii",
            Method::CovarianceBlob(_) => "covariance-blob",
            Method::SmanFile(_) | Method::Sman(_) => "sman",
        }
    }

    /// The estimator, with its parameters checked.
    pub fn estimator(&self) -> Result<Box<dyn NormalEstimator>> {
        Ok(match self {
            Method::FaceAverage => Box::new(FaceAverage),
            Method::Sobel(i) => Box::new(Sobel::new(*i)),
            Method::Gman(None) => Box::new(Gman::thesis()?),
            Method::Gman(Some(alpha)) => Box::new(Gman::with_alpha(*alpha)?),
            Method::IntegralInvariant(r) => Box::new(IntegralInvariant::new(*r)?),
            Method::CovarianceBlob(a) => Box::new(CovarianceBlob::with_alpha(
                CovarianceBlob::DEFAULT_ALPHA,
                *a,
            )?),
            Method::SmanFile(path) => Box::new(SmanFromFile { path: path.clone() }),
            Method::Sman(s) => {
                s.settings.smoothing()?;
                Box::new(*s)
            }
        })
    }
}

/// Options given beside a method name, as `luz normals --alpha/--coefficients` and the
/// keyword arguments of the Python bindings give them; [`Method::with_options`] folds them
/// into the method.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct MethodOptions {
    /// GMAN taper α (same as `gman:ALPHA`).
    pub alpha: Option<f64>,
    /// SMAN coefficient file of `luz art --out` (same as `sman:FILE`).
    pub coefficients: Option<PathBuf>,
    /// How the options are spelled in messages: `["--alpha", "--coefficients"]` for the
    /// command line, `["alpha", "coefficients"]` for keywords.
    pub names: [&'static str; 2],
}

impl Method {
    /// The method with `options` folded in: α into `gman`, the coefficient file into
    /// `sman`. An option that the method does not take, or that repeats what the method
    /// name already gives, is an error naming both.
    pub fn with_options(self, options: &MethodOptions) -> Result<Method> {
        let [alpha, file] = options.names;
        let label = self.label();
        let bad_alpha = |a: f64, rule: String| PipelineError::invalid(alpha, a, rule);
        let bad_file = |f: &PathBuf, rule: String| PipelineError::invalid(file, f.display(), rule);
        Ok(match (&self, options.alpha, &options.coefficients) {
            (Method::Gman(None), Some(a), None) => Method::Gman(Some(a)),
            (Method::Gman(Some(_)), Some(a), _) => {
                return Err(bad_alpha(a, "gman:ALPHA gives α already: use one".into()));
            }
            (_, Some(a), _) => {
                return Err(bad_alpha(
                    a,
                    format!("applies to method gman only, not {label}"),
                ));
            }
            (Method::Sman(_), None, Some(f)) => Method::SmanFile(f.clone()),
            (Method::SmanFile(_), None, Some(f)) => {
                return Err(bad_file(
                    f,
                    "sman:FILE gives the file already: use one".into(),
                ));
            }
            (_, None, Some(f)) => {
                return Err(bad_file(
                    f,
                    format!("applies to method sman only, not {label}"),
                ));
            }
            (_, None, None) => self,
        })
    }
}

impl std::str::FromStr for Method {
    type Err = PipelineError;
    fn from_str(s: &str) -> Result<Self> {
        Method::parse(s, "method")
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_listed_method_parses() {
        for spec in [
            "face-average",
            "sobel-trilinear",
            "sobel-tricubic",
            "sobel-bspline",
            "gman",
            "gman:30.25",
            "ii",
            "ii:3",
            "covariance-blob",
            "covariance-blob:4",
            "sman",
            "sman:c.nrrd",
        ] {
            let m = Method::parse(spec, "--method").unwrap();
            assert!(METHODS.contains(m.label()), "{spec}");
        }
    }

    #[test]
    fn bad_specs_name_the_option_and_the_rule() {
        for (spec, rule) in [
            ("gmann", "unknown method"),
            ("gman:x", "finite number"),
            ("gman:nan", "finite number"),
            ("face-average:3", "takes no parameter"),
            ("sman:", "coefficient file"),
            (
                "covariance-blob:0",
                "support radius after `covariance-blob:` must be a finite number > 0",
            ),
            ("ii:-3", "radius after `ii:`"),
            ("gman:0", "alpha after `gman:`"),
        ] {
            let e = Method::parse(spec, "--method").unwrap_err().to_string();
            assert!(e.contains("--method") && e.contains(rule), "{spec}: {e}");
        }
    }

    #[test]
    fn options_fold_into_their_method_and_clash_otherwise() {
        let o = |alpha: Option<f64>, file: Option<&str>| MethodOptions {
            alpha,
            coefficients: file.map(PathBuf::from),
            names: ["alpha", "coefficients"],
        };
        let gman = Method::parse("gman", "m").unwrap();
        assert_eq!(
            gman.clone().with_options(&o(Some(30.0), None)).unwrap(),
            Method::Gman(Some(30.0))
        );
        let sman = Method::parse("sman", "m").unwrap();
        assert_eq!(
            sman.with_options(&o(None, Some("c.nrrd"))).unwrap(),
            Method::SmanFile(PathBuf::from("c.nrrd"))
        );
        for (spec, alpha, file, rule) in [
            ("gman:30", Some(30.0), None, "already"),
            ("ii", Some(30.0), None, "gman only"),
            ("sman:c.nrrd", None, Some("d.nrrd"), "already"),
            ("gman", None, Some("c.nrrd"), "sman only"),
        ] {
            let e = Method::parse(spec, "m")
                .unwrap()
                .with_options(&o(alpha, file))
                .unwrap_err()
                .to_string();
            assert!(e.contains(rule), "{spec}: {e}");
        }
    }

    #[test]
    fn out_of_range_parameters_fail_when_the_estimator_is_built() {
        // Positive but out of an estimator's range: refused when it is built.
        assert!(Method::parse("ii:1e9", "m").unwrap().estimator().is_err());
        assert!(Method::parse("gman:1e9", "m").unwrap().estimator().is_err());
    }
}
