//! Line plots of time series to PNG with plotters.

use std::path::Path;

use plotters::prelude::*;

/// The rows of a numeric CSV file with a header line (a cell that is not a number reads as NaN).
///
/// # Errors
/// The file cannot be read.
pub fn read_numeric_csv(path: &Path) -> std::io::Result<Vec<Vec<f64>>> {
    let text = std::fs::read_to_string(path)?;
    Ok(text
        .lines()
        .skip(1)
        .map(|l| {
            l.split(',')
                .map(|v| v.parse().unwrap_or(f64::NAN))
                .collect()
        })
        .collect())
}

/// One named series of (x, y) points.
pub struct Series<'a> {
    /// Legend label.
    pub label: &'a str,
    /// The points.
    pub points: Vec<(f64, f64)>,
}

/// One panel of a figure: a y-axis label and its series.
pub struct Panel<'a> {
    /// The y-axis description, with units.
    pub y_label: &'a str,
    /// The series drawn in this panel.
    pub series: Vec<Series<'a>>,
}

/// A vertical line across every panel at `x`, e.g. an instruction's arrival or a fall.
pub struct Marker {
    /// Where (x-axis units).
    pub x: f64,
    /// Colour.
    pub color: RGBColor,
    /// Short label drawn at the top of the first panel (none when empty).
    pub label: String,
}

/// Draws stacked panels sharing the x-axis (`x_label`, with units) into a PNG at `path`.
///
/// # Errors
/// Any drawing or file error, as text.
pub fn stacked_panels(
    path: &Path,
    title: &str,
    x_label: &str,
    panels: &[Panel<'_>],
) -> anyhow::Result<()> {
    stacked_panels_with_markers(path, title, x_label, panels, &[])
}

/// [`stacked_panels`] with vertical `markers`.
///
/// # Errors
/// Any drawing or file error, as text.
pub fn stacked_panels_with_markers(
    path: &Path,
    title: &str,
    x_label: &str,
    panels: &[Panel<'_>],
    markers: &[Marker],
) -> anyhow::Result<()> {
    let height = 260 * panels.len().max(1) as u32 + 40;
    let root = BitMapBackend::new(path, (1000, height)).into_drawing_area();
    root.fill(&WHITE)?;
    let root = root.titled(title, ("sans-serif", 22))?;
    let areas = root.split_evenly((panels.len().max(1), 1));
    for (panel_index, (area, panel)) in areas.iter().zip(panels).enumerate() {
        let all = panel.series.iter().flat_map(|s| s.points.iter());
        let (mut x0, mut x1, mut y0, mut y1) = (f64::MAX, f64::MIN, f64::MAX, f64::MIN);
        for &(x, y) in all {
            x0 = x0.min(x);
            x1 = x1.max(x);
            y0 = y0.min(y);
            y1 = y1.max(y);
        }
        if x0 > x1 {
            (x0, x1, y0, y1) = (0.0, 1.0, 0.0, 1.0);
        }
        let pad = ((y1 - y0) * 0.1).max(1e-3);
        let mut chart = ChartBuilder::on(area)
            .margin(8)
            .x_label_area_size(30)
            .y_label_area_size(60)
            .build_cartesian_2d(x0..x1.max(x0 + 1e-6), (y0 - pad)..(y1 + pad))?;
        chart
            .configure_mesh()
            .x_desc(x_label)
            .y_desc(panel.y_label)
            .draw()?;
        for marker in markers {
            chart.draw_series(std::iter::once(PathElement::new(
                vec![(marker.x, y0 - pad), (marker.x, y1 + pad)],
                marker.color.stroke_width(1),
            )))?;
            if panel_index == 0 && !marker.label.is_empty() {
                chart.draw_series(std::iter::once(Text::new(
                    marker.label.clone(),
                    (marker.x, y1 + pad),
                    ("sans-serif", 12).into_font().color(&marker.color),
                )))?;
            }
        }
        for (k, series) in panel.series.iter().enumerate() {
            let color = Palette99::pick(k).to_rgba();
            chart
                .draw_series(LineSeries::new(
                    series.points.iter().copied(),
                    color.stroke_width(2),
                ))?
                .label(series.label)
                .legend(move |(x, y)| {
                    PathElement::new(vec![(x, y), (x + 20, y)], color.stroke_width(2))
                });
        }
        chart
            .configure_series_labels()
            .background_style(WHITE.mix(0.8))
            .border_style(BLACK)
            .draw()?;
    }
    root.present()?;
    Ok(())
}

/// A heatmap of percentages: `values[row][column]`, rows labelled `row_labels` (bottom to top as
/// given top to bottom), columns `column_labels`; each cell shows its value. Written as PNG or
/// SVG by the extension of `path`.
///
/// # Errors
/// Any drawing or file error.
pub fn heatmap(
    path: &Path,
    title: &str,
    x_label: &str,
    y_label: &str,
    row_labels: &[String],
    column_labels: &[String],
    values: &[Vec<f64>],
) -> anyhow::Result<()> {
    let size = (
        140 + 110 * column_labels.len() as u32,
        120 + 80 * row_labels.len() as u32,
    );
    match path.extension().and_then(|e| e.to_str()) {
        Some("svg") => draw_heatmap(
            SVGBackend::new(path, size).into_drawing_area(),
            title,
            x_label,
            y_label,
            row_labels,
            column_labels,
            values,
        ),
        _ => draw_heatmap(
            BitMapBackend::new(path, size).into_drawing_area(),
            title,
            x_label,
            y_label,
            row_labels,
            column_labels,
            values,
        ),
    }
}

fn draw_heatmap<DB: DrawingBackend>(
    root: DrawingArea<DB, plotters::coord::Shift>,
    title: &str,
    x_label: &str,
    y_label: &str,
    row_labels: &[String],
    column_labels: &[String],
    values: &[Vec<f64>],
) -> anyhow::Result<()>
where
    DB::ErrorType: 'static,
{
    root.fill(&WHITE).map_err(|e| anyhow::anyhow!("{e}"))?;
    let max = values.iter().flatten().copied().fold(1e-9, f64::max);
    let (cols, rows) = (column_labels.len(), row_labels.len());
    let mut chart = ChartBuilder::on(&root)
        .caption(title, ("sans-serif", 20))
        .margin(10)
        .x_label_area_size(40)
        .y_label_area_size(50)
        .build_cartesian_2d(0.0..cols as f64, 0.0..rows as f64)
        .map_err(|e| anyhow::anyhow!("{e}"))?;
    // Labels sit at cell centres (k + 0.5); other tick positions stay blank.
    let centre_label = |labels: &[String], v: f64| {
        let k = (v - 0.5).round();
        if (v - 0.5 - k).abs() < 1e-6 && k >= 0.0 {
            labels.get(k as usize).cloned().unwrap_or_default()
        } else {
            String::new()
        }
    };
    chart
        .configure_mesh()
        .disable_mesh()
        .x_desc(x_label)
        .y_desc(y_label)
        .x_labels(2 * cols + 1)
        .y_labels(2 * rows + 1)
        .x_label_formatter(&|v| centre_label(column_labels, *v))
        .y_label_formatter(&|v| centre_label(row_labels, *v))
        .draw()
        .map_err(|e| anyhow::anyhow!("{e}"))?;
    for (r, row) in values.iter().enumerate() {
        for (c, &v) in row.iter().enumerate() {
            let shade = (v / max).clamp(0.0, 1.0);
            let color = RGBColor(
                255,
                (255.0 * (1.0 - 0.8 * shade)) as u8,
                (255.0 * (1.0 - 0.9 * shade)) as u8,
            );
            let (x, y) = (c as f64, r as f64);
            chart
                .draw_series(std::iter::once(Rectangle::new(
                    [(x, y), (x + 1.0, y + 1.0)],
                    color.filled(),
                )))
                .map_err(|e| anyhow::anyhow!("{e}"))?;
            let label = format!("{v:.2}%");
            chart
                .draw_series(std::iter::once(Text::new(
                    label,
                    (x + 0.3, y + 0.6),
                    ("sans-serif", 16).into_font(),
                )))
                .map_err(|e| anyhow::anyhow!("{e}"))?;
        }
    }
    root.present().map_err(|e| anyhow::anyhow!("{e}"))?;
    Ok(())
}

/// A point with a short label drawn beside it.
pub struct LabelledPoint {
    /// Drawn beside the point (none when empty).
    pub label: String,
    /// Where (x-axis units).
    pub x: f64,
    /// Where (y-axis units).
    pub y: f64,
}

/// Points drawn as one line (in the given order) with a legend entry.
pub struct PointSeries {
    /// Legend label.
    pub label: String,
    /// The points.
    pub points: Vec<LabelledPoint>,
}

/// Side-by-side panels (titled by `panels[i].0`) of labelled point series on shared axes
/// (`x_label` and `y_label`, with units), into a PNG at `path`.
///
/// # Errors
/// Any drawing or file error.
pub fn labelled_points(
    path: &Path,
    title: &str,
    x_label: &str,
    y_label: &str,
    panels: &[(String, Vec<PointSeries>)],
) -> anyhow::Result<()> {
    let root =
        BitMapBackend::new(path, (640 * panels.len().max(1) as u32, 560)).into_drawing_area();
    root.fill(&WHITE)?;
    let root = root.titled(title, ("sans-serif", 22))?;
    let all = || {
        panels
            .iter()
            .flat_map(|(_, s)| s.iter().flat_map(|s| &s.points))
    };
    let x1 = all().map(|p| p.x).fold(1.0f64, f64::max) * 1.15;
    let y0 = all().map(|p| p.y).fold(0.0f64, f64::min);
    let y1 = all().map(|p| p.y).fold(100.0f64, f64::max);
    for (area, (panel_title, series)) in root
        .split_evenly((1, panels.len().max(1)))
        .iter()
        .zip(panels)
    {
        let mut chart = ChartBuilder::on(area)
            .caption(panel_title, ("sans-serif", 18))
            .margin(12)
            .x_label_area_size(40)
            .y_label_area_size(60)
            .build_cartesian_2d(0.0..x1, (y0 - 5.0)..(y1 + 5.0))?;
        chart
            .configure_mesh()
            .x_desc(x_label)
            .y_desc(y_label)
            .draw()?;
        for (k, s) in series.iter().enumerate() {
            let color = Palette99::pick(k).to_rgba();
            chart
                .draw_series(LineSeries::new(
                    s.points.iter().map(|p| (p.x, p.y)),
                    color.stroke_width(2),
                ))?
                .label(s.label.as_str())
                .legend(move |(x, y)| {
                    PathElement::new(vec![(x, y), (x + 20, y)], color.stroke_width(2))
                });
            chart.draw_series(
                s.points
                    .iter()
                    .map(|p| Circle::new((p.x, p.y), 4, color.filled())),
            )?;
            chart.draw_series(s.points.iter().filter(|p| !p.label.is_empty()).map(|p| {
                Text::new(
                    p.label.clone(),
                    (p.x, p.y),
                    ("sans-serif", 12).into_font().color(&color),
                )
            }))?;
        }
        chart
            .configure_series_labels()
            .position(SeriesLabelPosition::LowerRight)
            .background_style(WHITE.mix(0.8))
            .border_style(BLACK)
            .draw()?;
    }
    root.present()?;
    Ok(())
}
