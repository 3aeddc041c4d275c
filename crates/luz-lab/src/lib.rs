//! # luz-lab
//!
//! The experiments and the gallery of luz as a library: what `luz bench` and `luz demo`
//! run, so that the tool only parses arguments, makes one call per command and prints.
//!
//! * [`chart`]: line and scatter charts written as SVG and PNG (the font is embedded).
//! * [`panel`]: labelled side-by-side panels, the layout of the thesis's comparison figures.
//! * [`preview`]: a flat-shaded orthographic preview of a tracked quad mesh.
//! * [`experiments`]: the normal-estimation sweeps ([`experiments::normals`]), SMAN and ART
//!   convergence ([`experiments::sman`]) and SMAN from projections against D
//!   ([`experiments::projections`]), with their charts, CSV files and logs.
//! * [`gallery`]: the parts of the gallery page, the cache that reuses unchanged parts, the
//!   offline HTML page and its linked WebGL viewers.
//! * [`scenes`]: the built-in scene files and their `[about]` tables; [`paths`]: where the
//!   repository's data and scenes are, and atomic file output.
//! * [`Report`]: progress and log lines reach the caller through a callback, so a tool
//!   can draw a progress bar on a terminal and stay quiet when piped ([`Quiet`] shows
//!   nothing).
//!
//! A chart, as every experiment writes them:
//!
//! ```
//! use luz_lab::chart::{Chart, Series, Style};
//!
//! let dir = std::env::temp_dir().join(format!("luz-lab-doc-{}", std::process::id()));
//! let chart = Chart {
//!     title: "y = x²".into(),
//!     series: vec![Series::new("x²", (0..10).map(|i| (i as f64, (i * i) as f64)).collect(), Style::Line)],
//!     ..Chart::default()
//! };
//! chart.write(&dir.join("square"))?;
//! assert!(dir.join("square.png").is_file() && dir.join("square.svg").is_file());
//! # std::fs::remove_dir_all(&dir).ok();
//! # Ok::<(), luz_lab::LabError>(())
//! ```

#![forbid(unsafe_code)]
#![warn(missing_docs)]

pub mod chart;
mod error;
pub mod experiments;
pub mod gallery;
pub mod panel;
pub mod paths;
pub mod preview;
mod progress;
pub mod scenes;

pub use error::{Context, LabError, Result, message};
pub use progress::{Progress, Quiet, Report};
