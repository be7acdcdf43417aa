//! Shared plumbing of the costate examples: an output folder per example, CSV output, a small
//! line-plot helper (PNG or SVG, text rendered with the bundled DejaVu Sans, no system fonts)
//! and the final `RESULT {json}` line.
//!
//! Every example follows the same shape:
//!
//! ```no_run
//! use costate_examples::{Series, line_plot, out_dir, result_line, write_csv};
//! let dir = out_dir("my_example")?;                       // out/my_example/
//! write_csv(&dir.join("traj.csv"), &["t", "x"], &[vec![0.0, 1.0], vec![1.0, 0.5]])?;
//! line_plot(&dir.join("traj.png"), "trajectory", "t", "x",
//!           &[Series::new("x", vec![(0.0, 1.0), (1.0, 0.5)])])?;
//! result_line(&serde_json::json!({"x_final": 0.5}));      // prints RESULT {"x_final":0.5}
//! # Ok::<(), costate_examples::ExampleError>(())
//! ```

pub mod crocoddyl;
pub mod fleet;
pub mod models;
pub mod ocp;
pub mod problems;
pub mod sqp_problems;
include!("track.rs");

use std::path::{Path, PathBuf};
use std::sync::Once;

use plotters::prelude::*;
use plotters::style::FontStyle;

/// What can go wrong while writing an example's output.
#[derive(Debug, thiserror::Error)]
pub enum ExampleError {
    /// Creating a folder or file failed.
    #[error("i/o: {0}")]
    Io(#[from] std::io::Error),
    /// Writing CSV failed.
    #[error("csv: {0}")]
    Csv(#[from] csv::Error),
    /// Drawing the plot failed.
    #[error("plot: {0}")]
    Plot(String),
    /// A solver failed.
    #[error("solver: {0}")]
    Solver(#[from] costate::lqr::LqrError),
    /// An ADP or HJB solver failed.
    #[error("adp: {0}")]
    Adp(#[from] costate::adp::AdpError),
    /// A committed fixture does not have the expected shape.
    #[error("fixture: {0}")]
    Fixture(String),
    /// An iLQR / DDP solve was given malformed input.
    #[error("ddp: {0}")]
    Ddp(#[from] costate::ddp::DdpError),
    /// An iLQR solve on learned models failed.
    #[error("learn: {0}")]
    Learn(#[from] costate::learn::LearnError),
    /// A discrete DP table or Q-learning run was given malformed input.
    #[error("dp: {0}")]
    Dp(#[from] costate::dp::DpError),
    /// A per-knot reference did not cover a solve's horizon.
    #[error("per-knot data: {0}")]
    PerKnot(#[from] costate::model::PerKnotError),
    /// A batch's thread pool could not be built.
    #[error("batch: {0}")]
    Batch(#[from] costate::batch::BatchError),
    /// A line of an example's JSON-lines input is malformed (its number, from 1, and why).
    #[error("input line {line}: {reason}")]
    Input {
        /// The line's number, from 1.
        line: usize,
        /// What is wrong with it.
        reason: String,
    },
    /// An SQP solve was given malformed input.
    #[error("sqp: {0}")]
    Sqp(#[from] costate::sqp::SqpError),
}

/// The output folder `out/<example>/` at the workspace root (gitignored), created if missing.
pub fn out_dir(example: &str) -> Result<PathBuf, ExampleError> {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .unwrap_or(Path::new("."));
    let dir = root.join("out").join(example);
    std::fs::create_dir_all(&dir)?;
    Ok(dir)
}

/// Writes a CSV file with a header row and one row of numbers per entry of `rows`, and says
/// so on stdout (`wrote out/NAME/file.csv`).
pub fn write_csv(path: &Path, header: &[&str], rows: &[Vec<f64>]) -> Result<(), ExampleError> {
    let mut w = csv::Writer::from_path(path)?;
    w.write_record(header)?;
    for r in rows {
        w.write_record(r.iter().map(|v| format!("{v:.17e}")))?;
    }
    w.flush()?;
    announce(path);
    Ok(())
}

/// Prints `wrote PATH`, relative to the workspace root where possible.
fn announce(path: &Path) {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .unwrap_or(Path::new("."));
    println!(
        "wrote {}",
        path.strip_prefix(root).unwrap_or(path).display()
    );
}

/// How a [`Series`] is drawn.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Style {
    /// A solid line: something computed.
    Solid,
    /// A dashed line with a marker at every point, drawn over the solid ones: a reference
    /// (exact solution, published table), which stays visible where it coincides.
    Reference,
    /// A dashed line without markers: a second computed variant to compare with.
    Dashed,
}

/// One named curve of a [`line_plot`].
#[derive(Debug, Clone)]
pub struct Series {
    /// Legend label.
    pub name: String,
    /// The points `(x, y)` in drawing order.
    pub points: Vec<(f64, f64)>,
    /// How it is drawn.
    pub style: Style,
}

impl Series {
    /// A named solid curve.
    pub fn new(name: impl Into<String>, points: Vec<(f64, f64)>) -> Self {
        Self {
            name: name.into(),
            points,
            style: Style::Solid,
        }
    }

    /// A named reference curve (dashed, with markers).
    pub fn reference(name: impl Into<String>, points: Vec<(f64, f64)>) -> Self {
        Self {
            style: Style::Reference,
            ..Self::new(name, points)
        }
    }

    /// A named dashed curve.
    pub fn dashed(name: impl Into<String>, points: Vec<(f64, f64)>) -> Self {
        Self {
            style: Style::Dashed,
            ..Self::new(name, points)
        }
    }
}

/// The first earlier series that `s` lies on (same abscissae, ordinates within 0.2 % of the
/// plot's height), for a legend that says so instead of hiding a curve.
fn coincides_with<'a>(s: &Series, earlier: &'a [Series], height: f64) -> Option<&'a str> {
    earlier
        .iter()
        .find(|e| {
            e.points.len() == s.points.len()
                && e.points.iter().zip(&s.points).all(|(a, b)| {
                    a.0 == b.0 && (a.1 - b.1).abs() <= 2e-3 * height.max(f64::MIN_POSITIVE)
                })
        })
        .map(|e| e.name.as_str())
}

fn register_fonts() {
    static ONCE: Once = Once::new();
    ONCE.call_once(|| {
        // The bundled font is valid; a failure would only mean text-less plots.
        let _ = plotters::style::register_font(
            "sans-serif",
            FontStyle::Normal,
            dejavu::sans::regular(),
        );
    });
}

/// A robot's distance (m) and angle (rad) from its target pose at each knot, `dt` apart, as
/// one [`line_plot`] (the `panda_reach` and `talos_arm` figures).
pub fn pose_error_plot(
    path: &Path,
    title: &str,
    dt: f64,
    errors: impl IntoIterator<Item = (f64, f64)>,
) -> Result<(), ExampleError> {
    let (position, orientation): (Vec<_>, Vec<_>) = errors
        .into_iter()
        .enumerate()
        .map(|(k, (p, r))| ((k as f64 * dt, p), (k as f64 * dt, r)))
        .unzip();
    line_plot(
        path,
        title,
        "t (s)",
        "error (m, rad)",
        &[
            Series::new("position (m)", position),
            Series::new("orientation (rad)", orientation),
        ],
    )
}

/// Draws the series with a legend into `path`: SVG if it ends in `.svg`, else PNG (800 x 500),
/// and says so on stdout. Reference and dashed series are drawn after the solid ones, and a
/// series that lies on an earlier one says so in the legend (`... (on x1)`): every series is
/// either visible or named as coinciding. Put the system and its parameters in `title`.
pub fn line_plot(
    path: &Path,
    title: &str,
    x_label: &str,
    y_label: &str,
    series: &[Series],
) -> Result<(), ExampleError> {
    register_fonts();
    let drawn = if path.extension().is_some_and(|e| e == "svg") {
        draw(
            SVGBackend::new(path, (800, 500)).into_drawing_area(),
            title,
            x_label,
            y_label,
            series,
        )
    } else {
        draw(
            BitMapBackend::new(path, (800, 500)).into_drawing_area(),
            title,
            x_label,
            y_label,
            series,
        )
    };
    drawn.map(|()| announce(path))
}

fn draw<DB: DrawingBackend>(
    root: DrawingArea<DB, plotters::coord::Shift>,
    title: &str,
    x_label: &str,
    y_label: &str,
    series: &[Series],
) -> Result<(), ExampleError>
where
    DB::ErrorType: 'static,
{
    let e = |err: DrawingAreaErrorKind<DB::ErrorType>| ExampleError::Plot(err.to_string());
    root.fill(&WHITE).map_err(e)?;
    let pts = series.iter().flat_map(|s| s.points.iter());
    let (mut x0, mut x1, mut y0, mut y1) = (
        f64::INFINITY,
        f64::NEG_INFINITY,
        f64::INFINITY,
        f64::NEG_INFINITY,
    );
    for &(x, y) in pts.filter(|(x, y)| x.is_finite() && y.is_finite()) {
        x0 = x0.min(x);
        x1 = x1.max(x);
        y0 = y0.min(y);
        y1 = y1.max(y);
    }
    if x0 > x1 {
        (x0, x1, y0, y1) = (0.0, 1.0, 0.0, 1.0);
    }
    if x1 - x0 <= 0.0 {
        x1 = x0 + 1.0;
    }
    let pad = ((y1 - y0) * 0.05).max(1e-12);
    let mut chart = ChartBuilder::on(&root)
        // a long title (system and parameters) gets a smaller font rather than being cut
        .caption(
            title,
            ("sans-serif", if title.len() > 64 { 17 } else { 22 }),
        )
        .margin(12)
        .x_label_area_size(40)
        .y_label_area_size(60)
        .build_cartesian_2d(x0..x1, (y0 - pad)..(y1 + pad))
        .map_err(e)?;
    chart
        .configure_mesh()
        .x_desc(x_label)
        .y_desc(y_label)
        .label_style(("sans-serif", 14))
        .draw()
        .map_err(e)?;
    // solid curves first, so dashed ones and markers stay visible on top of them
    let mut order: Vec<usize> = (0..series.len()).collect();
    order.sort_by_key(|&i| series[i].style != Style::Solid);
    let height = y1 - y0;
    for (k, &i) in order.iter().enumerate() {
        let s = &series[i];
        let color = Palette99::pick(i).to_rgba();
        let earlier: Vec<Series> = order[..k].iter().map(|&j| series[j].clone()).collect();
        let label = match coincides_with(s, &earlier, height) {
            Some(other) => format!("{} (on {other})", s.name),
            None => s.name.clone(),
        };
        let pts = s.points.iter().copied();
        let drawn = match s.style {
            Style::Solid => chart.draw_series(LineSeries::new(pts, color.stroke_width(2))),
            Style::Dashed | Style::Reference => {
                chart.draw_series(DashedLineSeries::new(pts, 8, 6, color.stroke_width(2)))
            }
        }
        .map_err(e)?;
        // a dashed legend entry is two short strokes, a solid one a single stroke
        let (first, second) = match s.style {
            Style::Solid => ((0, 18), (18, 18)),
            Style::Dashed | Style::Reference => ((0, 7), (11, 18)),
        };
        drawn.label(label).legend(move |(x, y)| {
            EmptyElement::at((x, y))
                + PathElement::new(vec![(first.0, 0), (first.1, 0)], color.stroke_width(2))
                + PathElement::new(vec![(second.0, 0), (second.1, 0)], color.stroke_width(2))
        });
        if s.style == Style::Reference {
            chart
                .draw_series(
                    // about 25 markers, however dense the samples
                    s.points
                        .iter()
                        .step_by(s.points.len().div_ceil(25).max(1))
                        .map(|&p| Circle::new(p, 3, color.stroke_width(1))),
                )
                .map_err(e)?;
        }
    }
    chart
        .configure_series_labels()
        .background_style(WHITE.mix(0.8))
        .border_style(BLACK)
        .label_font(("sans-serif", 14))
        .draw()
        .map_err(e)?;
    root.present().map_err(e)?;
    Ok(())
}

/// Prints the example's last line, `RESULT {json}` (compact JSON).
pub fn result_line(value: &serde_json::Value) {
    println!("RESULT {value}");
}

/// Converts a faer matrix to a JSON list of rows.
pub fn mat_json(m: faer::MatRef<'_, f64>) -> serde_json::Value {
    serde_json::Value::Array(
        (0..m.nrows())
            .map(|i| serde_json::json!((0..m.ncols()).map(|j| m[(i, j)]).collect::<Vec<_>>()))
            .collect(),
    )
}

/// The value matrices printed in seed 002 for its power plant
/// ([`costate::adp::plant::power_plant`], `Q = I`, `R = 1`), 4 decimals, as printed.
pub mod seed002 {
    use faer::Mat;

    /// The "CARE:" table (not the solution of the CARE: see the `power_plant_lqr` example).
    pub const P_CARE: [[f64; 4]; 4] = [
        [0.4750, 0.4766, 0.0601, 0.4751],
        [0.4766, 0.7831, 0.1237, 0.3829],
        [0.0601, 0.1237, 0.0513, 0.0298],
        [0.4751, 0.3829, 0.0298, 2.3370],
    ];

    /// The "P_CT-HDP" table (what the integral-RL / CT-HDP iteration converged to).
    pub const P_CT_HDP: [[f64; 4]; 4] = [
        [0.4753, 0.4771, 0.0602, 0.4770],
        [0.4771, 0.7838, 0.1238, 0.3852],
        [0.0602, 0.1238, 0.0513, 0.0302],
        [0.4770, 0.3852, 0.0302, 2.3462],
    ];

    /// The "P_DT-ADHDP" table (T = 0.01, 400 iterations; printed as in the seed, not
    /// symmetric).
    pub const P_DT_ADHDP: [[f64; 4]; 4] = [
        [0.4802, 0.4768, 0.0603, 0.4754],
        [0.4768, 0.7887, 0.1239, 0.3834],
        [0.0603, 0.1239, 0.0567, 0.0300],
        [0.4754, 0.3843, 0.0300, 2.3433],
    ];

    /// A table as a 4 x 4 matrix.
    pub fn table(m: &[[f64; 4]; 4]) -> Mat<f64> {
        Mat::from_fn(4, 4, |i, j| m[i][j])
    }
}
