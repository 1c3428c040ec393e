//! Line charts as SVG (plotters), for the figures the commands write.

use std::path::Path;

use plotters::prelude::*;

use crate::error::{Error, Result};
use crate::files::write_atomic;

/// Draws into an SVG string and replaces `path` with it.
fn save(
    path: &Path,
    draw: impl FnOnce(&mut String) -> std::result::Result<(), String>,
) -> Result<()> {
    let mut svg = String::new();
    draw(&mut svg).map_err(|e| Error::Io {
        path: path.to_owned(),
        error: std::io::Error::other(format!("drawing the plot: {e}")),
    })?;
    write_atomic(path, svg.as_bytes())
}

/// One line of a chart, with an optional shaded band (x, low, high) around it.
pub struct Series {
    pub label: String,
    pub points: Vec<(f64, f64)>,
    pub band: Vec<(f64, f64, f64)>,
}

impl Series {
    pub fn line(label: impl Into<String>, points: Vec<(f64, f64)>) -> Series {
        Series {
            label: label.into(),
            points,
            band: vec![],
        }
    }
}

/// A chart of lines against a shared x axis.
pub struct SvgChart<'a> {
    pub title: &'a str,
    pub x_label: &'a str,
    pub y_label: &'a str,
    /// The y range; `None` fits the data.
    pub y_range: Option<(f64, f64)>,
    /// Where the legend goes: the upper right for falling curves, else the lower right.
    pub legend_top: bool,
    pub series: Vec<Series>,
}

impl SvgChart<'_> {
    /// Draws the chart and replaces `path` with it.
    pub fn write_svg(&self, path: &Path) -> Result<()> {
        save(path, |svg| self.draw(svg).map_err(|e| e.to_string()))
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
            .margin_right(24)
            .x_label_area_size(40)
            .y_label_area_size(56)
            .build_cartesian_2d(x0..x1, y0..y1)?;
        chart
            .configure_mesh()
            .x_label_formatter(&tick_label((x0, x1)))
            .y_label_formatter(&tick_label((y0, y1)))
            .x_desc(self.x_label)
            .y_desc(self.y_label)
            .light_line_style(WHITE.mix(0.0))
            .draw()?;
        for (i, series) in self.series.iter().enumerate() {
            let color = Palette99::pick(i).to_rgba();
            if !series.band.is_empty() {
                let outline: Vec<(f64, f64)> = series
                    .band
                    .iter()
                    .map(|&(x, lo, _)| (x, lo))
                    .chain(series.band.iter().rev().map(|&(x, _, hi)| (x, hi)))
                    .collect();
                chart.draw_series(std::iter::once(Polygon::new(
                    outline,
                    color.mix(0.2).filled(),
                )))?;
            }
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
                .position(if self.legend_top {
                    SeriesLabelPosition::UpperRight
                } else {
                    SeriesLabelPosition::LowerRight
                })
                .draw()?;
        }
        root.present()?;
        Ok(())
    }
}

/// Tick labels for an axis over `range`, with as many decimals as its
/// ticks need: none once it spans 10 or more (generations, seconds,
/// robots: "300", not plotters' "300.0"), else those of a tenth of it
/// (plotters puts about ten ticks on 1, 2 or 5 × 10^k).
fn tick_label(range: (f64, f64)) -> impl Fn(&f64) -> String {
    let step = (range.1 - range.0) / 10.0;
    let decimals = if step >= 1.0 {
        0
    } else {
        (-step.log10()).ceil().clamp(0.0, 6.0) as usize
    };
    move |v: &f64| format!("{v:.decimals$}")
}

/// A channel on from one time to another: (row, start, end).
pub type Event = (usize, f64, f64);

/// Panels of on/off events against time (one row per channel, a mark
/// where it is on) above one line panel: the paper's Fig. 8.
pub struct EventChart<'a> {
    pub title: &'a str,
    /// Row labels, bottom to top.
    pub rows: Vec<String>,
    /// Per panel: its name and its events.
    pub panels: Vec<(String, Vec<Event>)>,
    /// The line panel at the bottom: its y label and points.
    pub line: (&'a str, Vec<(f64, f64)>),
    pub x_label: &'a str,
    pub x_range: (f64, f64),
}

impl EventChart<'_> {
    pub fn write_svg(&self, path: &Path) -> Result<()> {
        save(path, |svg| self.draw(svg).map_err(|e| e.to_string()))
    }

    fn draw(&self, svg: &mut String) -> std::result::Result<(), Box<dyn std::error::Error + '_>> {
        let panels = self.panels.len() + 1;
        let height = 60 + 170 * panels as u32;
        let root = SVGBackend::with_string(svg, (900, height)).into_drawing_area();
        root.fill(&WHITE)?;
        let root = root.titled(self.title, ("sans-serif", 20))?;
        let areas = root.split_evenly((panels, 1));
        let rows = self.rows.len();
        let (x0, x1) = self.x_range;
        for (area, (name, events)) in areas.iter().zip(&self.panels) {
            let mut chart = ChartBuilder::on(area)
                .caption(name, ("sans-serif", 14))
                .margin(6)
                .margin_right(24)
                .x_label_area_size(24)
                .y_label_area_size(56)
                .build_cartesian_2d(x0..x1, -0.5..rows as f64 - 0.5)?;
            chart
                .configure_mesh()
                .y_labels(rows)
                .x_label_formatter(&tick_label((x0, x1)))
                .y_label_formatter(&|y| {
                    let i = y.round();
                    if (y - i).abs() < 1e-6 && i >= 0.0 {
                        self.rows.get(i as usize).cloned().unwrap_or_default()
                    } else {
                        String::new()
                    }
                })
                .light_line_style(WHITE.mix(0.0))
                .draw()?;
            chart.draw_series(events.iter().map(|&(row, a, b)| {
                let y = row as f64;
                Rectangle::new([(a, y - 0.35), (b, y + 0.35)], BLACK.filled())
            }))?;
        }
        let area = areas.last().expect("at least the line panel");
        let mut chart = ChartBuilder::on(area)
            .margin(6)
            .margin_right(24)
            .x_label_area_size(36)
            .y_label_area_size(56)
            .build_cartesian_2d(x0..x1, 0.0..1.0)?;
        chart
            .configure_mesh()
            .x_label_formatter(&tick_label((x0, x1)))
            .x_desc(self.x_label)
            .y_desc(self.line.0)
            .light_line_style(WHITE.mix(0.0))
            .draw()?;
        chart.draw_series(LineSeries::new(
            self.line.1.iter().copied(),
            BLUE.stroke_width(1),
        ))?;
        root.present()?;
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// plotters escapes what reaches the XML: a title or a series label
    /// cannot open an element.
    #[test]
    fn text_in_a_plot_is_escaped() {
        let path = std::env::temp_dir().join(format!("gpu-align-plot-{}.svg", std::process::id()));
        SvgChart {
            title: "<script>alert(1)</script> & \"q\"",
            x_label: "x",
            y_label: "y",
            y_range: None,
            legend_top: false,
            series: ["</svg><x a='", "b"]
                .map(|label| Series::line(label, vec![(0.0, 0.0), (1.0, 1.0)]))
                .into(),
        }
        .write_svg(&path)
        .unwrap();
        let svg = std::fs::read_to_string(&path).unwrap();
        std::fs::remove_file(&path).unwrap();
        assert!(
            !svg.contains("<script") && !svg.contains("</svg><x"),
            "{svg}"
        );
        assert!(
            svg.contains("&lt;script&gt;") && svg.contains("&lt;/svg&gt;"),
            "{svg}"
        );
    }
}

#[cfg(test)]
mod tick_tests {
    use super::*;

    /// Every tick label of a chart of `x` against generations, as (x, text).
    fn labels(svg: &str) -> Vec<(f64, String)> {
        svg.split("<text ")
            .skip(1)
            .filter_map(|t| {
                let x = t.split("x=\"").nth(1)?.split('"').next()?.parse().ok()?;
                let text = t.split('>').nth(1)?.split('<').next()?.trim().to_owned();
                Some((x, text))
            })
            .collect()
    }

    #[test]
    fn generations_are_integers_and_no_label_passes_the_edge() {
        let path = std::env::temp_dir().join(format!("gpu-align-ticks-{}.svg", std::process::id()));
        let points = (0..=300).map(|g| (g as f64, g as f64 / 300.0)).collect();
        SvgChart {
            title: "t",
            x_label: "generation",
            y_label: "FF",
            y_range: Some((0.0, 1.0)),
            legend_top: false,
            series: vec![Series::line("best", points)],
        }
        .write_svg(&path)
        .unwrap();
        let svg = std::fs::read_to_string(&path).unwrap();
        std::fs::remove_file(&path).unwrap();
        let labels = labels(&svg);
        for tick in ["0", "100", "300", "0.5", "1.0"] {
            assert!(labels.iter().any(|(_, t)| t == tick), "{tick}: {labels:?}");
        }
        assert!(
            !labels.iter().any(|(_, t)| t.ends_with(".0") && t.len() > 3),
            "{labels:?}"
        );
        // A centred label of 9.7 px digits ends within the 800 px.
        for (x, text) in &labels {
            assert!(x + 3.0 * text.len() as f64 <= 800.0, "{text} at {x}");
        }
    }

    #[test]
    fn whole_numbers_are_labelled_as_integers() {
        let generations = tick_label((0.0, 300.0));
        assert_eq!(generations(&100.0), "100");
        assert_eq!(generations(&0.0), "0");
        let fitness = tick_label((0.0, 1.0));
        assert_eq!(fitness(&0.5), "0.5");
        assert_eq!(fitness(&1.0), "1.0");
        assert_eq!(tick_label((0.0, 0.05))(&0.005), "0.005");
    }
}
