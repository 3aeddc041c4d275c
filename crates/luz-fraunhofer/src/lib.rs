//! Fraunhofer far-field diffraction patterns of apertures by FFT, validated against optics,
//! composed for white light (theory §6).
//!
//! The pipeline: an [`Aperture`] (a transmittance image in [0, 1], anti-aliased built-in
//! shapes or an image file) → a planned [`FarField`] transform (zero-padded, real-to-complex,
//! parallel) → a [`Pattern`] of intensity |F|² per frequency bin, corner-centred → a display
//! [`Form`] and [`Normalisation`] → a colour composite ([`thesis_composite`],
//! [`ScaledSampler`], [`SpectralComposite`]) as an [`RgbImage`] → PNG/TGA/EXR.
//! [`PhysicalAxes`] turn bins into direction sines for a wavelength and pixel pitch.
//! [`NearField`] propagates an aperture to a finite distance (Fresnel diffraction: the
//! angular spectrum or the Fresnel impulse response, sampling checked), with the far
//! field as its limit; [`near_field`] is the one-call form. [`PatternJob`] is the whole job
//! of `luz pattern` (aperture to file, timed by stage), its options parsed by [`spec`].
//!
//! ```
//! use luz_fraunhofer::{Aperture, FarField};
//!
//! let aperture = Aperture::circle(64, 8.0, 1e-6, 4)?;      // 64², radius 8 px, 1 µm pitch
//! let pattern = FarField::new(64, 64, 4)?.intensity(&aperture)?; // 256² bins
//! let ring = pattern.first_dark_ring().expect("a circle has dark rings");
//! // Airy: the first zero of J₁ is at 3.8317, i.e. 3.8317 · 256 / (2π · 8) bins.
//! assert!((ring - 3.8317 * 256.0 / (2.0 * std::f64::consts::PI * 8.0)).abs() < 0.25);
//! assert!((pattern.total() / aperture.energy() - 1.0).abs() < 1e-4); // Parseval
//! # Ok::<(), luz_fraunhofer::FraunhoferError>(())
//! ```

#![forbid(unsafe_code)]
pub mod aperture;
pub mod axes;
mod buffer;
pub mod cie;
pub mod colour;
pub mod error;
pub mod farfield;
pub mod job;
pub mod nearfield;
pub mod pattern;
pub mod rgb;
pub mod rng;
pub mod spec;
pub mod speckle;
pub mod validation;

pub use aperture::{Aperture, ApertureShape, MAX_APERTURE_SIDE, MAX_POLYGON_SIDES};
pub use axes::{PhysicalAxes, fraunhofer_distance, fresnel_number, is_far_field};
pub use colour::{
    Illuminant, ScaledSampler, SpectralComposite, THESIS_WAVELENGTHS_NM, thesis_composite,
};
/// The former name of [`Illuminant`] (a spectrum, not a light source).
#[deprecated(since = "0.1.0", note = "renamed `Illuminant`")]
pub type Light = Illuminant;
pub use error::FraunhoferError;
pub use farfield::{FarField, intensity};
pub use job::{Colour, NearSummary, NormaliseBy, PatternJob, PatternStages, PatternSummary};
pub use nearfield::{
    NearField, NearFieldPattern, PropagationMethod, SamplingWarning, near_field, on_axis_intensity,
};
pub use pattern::{Extrema, Extremum, Form, Layout, Normalisation, Pattern, RadialBin};
pub use rgb::{RgbImage, write_pattern};
pub use speckle::Speckle;
