//! Convergence plots: error against wall time on log-log axes (plotters),
//! one line per series, with a slope −1 guide (the rate of an unbiased
//! Monte Carlo estimator: error ∝ 1/time at a fixed sample rate).

use std::path::Path;

use plotters::prelude::*;

use crate::error::{Error, Result};

/// One curve: (seconds, error) points, increasing in time.
#[derive(Clone, Debug)]
pub struct Series {
    pub name: String,
    pub points: Vec<(f64, f64)>,
}

/// TrueType fonts tried for the labels (plotters draws text with ab_glyph
/// from a font we hand it; Debian's fonts-dejavu-core provides the first).
const FONT_PATHS: &[&str] = &[
    "/usr/share/fonts/truetype/dejavu/DejaVuSans.ttf",
    "/usr/share/fonts/truetype/liberation/LiberationSans-Regular.ttf",
    "/usr/share/fonts/dejavu/DejaVuSans.ttf",
    "/usr/share/fonts/TTF/DejaVuSans.ttf",
    "/Library/Fonts/Arial.ttf",
    "C:\\Windows\\Fonts\\arial.ttf",
];

fn register_font() -> std::result::Result<(), String> {
    static REGISTERED: std::sync::OnceLock<std::result::Result<(), String>> = std::sync::OnceLock::new();
    REGISTERED
        .get_or_init(|| {
            for p in FONT_PATHS {
                if let Ok(bytes) = std::fs::read(p) {
                    // plotters keeps fonts for the whole process.
                    let bytes: &'static [u8] = Box::leak(bytes.into_boxed_slice());
                    if plotters::style::register_font("sans-serif", FontStyle::Normal, bytes).is_ok() {
                        return Ok(());
                    }
                }
            }
            Err(format!(
                "no TrueType font for the plot's labels (looked in {}); on Debian: apt-get install -y fonts-dejavu-core",
                FONT_PATHS.join(", ")
            ))
        })
        .clone()
}

/// Draws `series` to a PNG at `path`: x = wall time (s), y = `y_label`.
pub fn convergence_plot(path: &Path, title: &str, y_label: &str, series: &[Series]) -> Result<()> {
    register_font().map_err(|message| Error::Write {
        path: path.to_owned(),
        message,
    })?;
    let points = || {
        series
            .iter()
            .flat_map(|s| s.points.iter())
            .filter(|(t, e)| *t > 0.0 && *e > 0.0)
    };
    let (mut t0, mut t1, mut e0, mut e1) = (f64::MAX, f64::MIN, f64::MAX, f64::MIN);
    for &(t, e) in points() {
        (t0, t1, e0, e1) = (t0.min(t), t1.max(t), e0.min(e), e1.max(e));
    }
    if t0 > t1 {
        return Err(Error::invalid(
            "plot",
            path.display().to_string(),
            "no positive (time, error) points to plot",
        ));
    }
    let (w, h) = (800u32, 600u32);
    let mut buf = vec![255u8; (w * h * 3) as usize];
    let draw = |buf: &mut [u8]| -> std::result::Result<(), Box<dyn std::error::Error>> {
        let root = BitMapBackend::with_buffer(buf, (w, h)).into_drawing_area();
        root.fill(&WHITE)?;
        let x_range = (t0 / 1.5)..(t1 * 1.5);
        let y_range = (e0 / 1.5)..(e1 * 1.5);
        let mut chart = ChartBuilder::on(&root)
            .caption(title, ("sans-serif", 22))
            .margin(15)
            .x_label_area_size(45)
            .y_label_area_size(75)
            .build_cartesian_2d(x_range.clone().log_scale(), y_range.log_scale())?;
        chart
            .configure_mesh()
            .x_desc("wall time (s)")
            .y_desc(y_label)
            .x_label_formatter(&|v| format!("{v:.2e}"))
            .y_label_formatter(&|v| format!("{v:.0e}"))
            .draw()?;
        let palette = [BLUE, RED, GREEN, MAGENTA, CYAN, BLACK];
        for (i, s) in series.iter().enumerate() {
            let color = palette[i % palette.len()];
            let pts: Vec<(f64, f64)> = s.points.iter().copied().filter(|(t, e)| *t > 0.0 && *e > 0.0).collect();
            chart
                .draw_series(LineSeries::new(pts.clone(), color.stroke_width(2)))?
                .label(s.name.clone())
                .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], color.stroke_width(2)));
            chart.draw_series(pts.iter().map(|&p| Circle::new(p, 3, color.filled())))?;
        }
        // Slope −1 through the first series' last point.
        if let Some(&(t, e)) = series
            .first()
            .and_then(|s| s.points.iter().rev().find(|(t, e)| *t > 0.0 && *e > 0.0))
        {
            let guide = [
                (x_range.start, e * t / x_range.start),
                (x_range.end, e * t / x_range.end),
            ];
            chart
                .draw_series(LineSeries::new(guide, BLACK.mix(0.4).stroke_width(1)))?
                .label("slope -1")
                .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], BLACK.mix(0.4)));
        }
        chart
            .configure_series_labels()
            .background_style(WHITE.mix(0.8))
            .border_style(BLACK)
            .draw()?;
        root.present()?;
        Ok(())
    };
    draw(&mut buf).map_err(|e| Error::Write {
        path: path.to_owned(),
        message: format!("drawing the plot: {e}"),
    })?;
    let img = image::RgbImage::from_raw(w, h, buf).expect("plot buffer matches its size");
    crate::film::write_atomically(path, |tmp| img.save_with_format(tmp, image::ImageFormat::Png))
}
