//! Line charts as SVG (plotters), for the figures the commands write.

use std::path::Path;

use plotters::prelude::*;

use crate::error::{Error, Result};
use crate::files::write_atomic;

/// One line of a chart.
pub struct Series {
    pub label: String,
    pub points: Vec<(f64, f64)>,
}

/// A chart of lines against a shared x axis.
pub struct Chart<'a> {
    pub title: &'a str,
    pub x_label: &'a str,
    pub y_label: &'a str,
    /// The y range; `None` fits the data.
    pub y_range: Option<(f64, f64)>,
    pub series: Vec<Series>,
}

impl Chart<'_> {
    /// Draws the chart and replaces `path` with it.
    pub fn write_svg(&self, path: &Path) -> Result<()> {
        let mut svg = String::new();
        self.draw(&mut svg).map_err(|e| Error::Io {
            path: path.to_owned(),
            error: std::io::Error::other(format!("drawing the plot: {e}")),
        })?;
        write_atomic(path, svg.as_bytes())
    }

    fn draw(&self, svg: &mut String) -> std::result::Result<(), Box<dyn std::error::Error + '_>> {
        let points = || self.series.iter().flat_map(|s| s.points.iter());
        let (mut x0, mut x1) = points().fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), p| {
            (a.min(p.0), b.max(p.0))
        });
        if x0.is_nan() || x1.is_nan() || x0 >= x1 {
            // No points, or one x: a unit range that holds it.
            let x = if x0.is_finite() { x0 } else { 0.0 };
            (x0, x1) = (x, x + 1.0);
        }
        let (y0, y1) = self.y_range.unwrap_or_else(|| {
            let (a, b) = points().fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), p| {
                (a.min(p.1), b.max(p.1))
            });
            if a < b {
                (a, b + 0.05 * (b - a))
            } else {
                let y = if a.is_finite() { a } else { 0.0 };
                (y - 0.5, y + 0.5)
            }
        });
        let root = SVGBackend::with_string(svg, (800, 500)).into_drawing_area();
        root.fill(&WHITE)?;
        let mut chart = ChartBuilder::on(&root)
            .caption(self.title, ("sans-serif", 20))
            .margin(12)
            .x_label_area_size(40)
            .y_label_area_size(56)
            .build_cartesian_2d(x0..x1, y0..y1)?;
        chart
            .configure_mesh()
            .x_desc(self.x_label)
            .y_desc(self.y_label)
            .light_line_style(WHITE.mix(0.0))
            .draw()?;
        for (i, series) in self.series.iter().enumerate() {
            let color = Palette99::pick(i).to_rgba();
            chart
                .draw_series(LineSeries::new(
                    series.points.iter().copied(),
                    color.stroke_width(2),
                ))?
                .label(series.label.as_str())
                .legend(move |(x, y)| {
                    PathElement::new([(x, y), (x + 18, y)], color.stroke_width(2))
                });
        }
        if self.series.len() > 1 {
            chart
                .configure_series_labels()
                .background_style(WHITE.mix(0.85))
                .border_style(BLACK)
                .position(SeriesLabelPosition::LowerRight)
                .draw()?;
        }
        root.present()?;
        Ok(())
    }
}
