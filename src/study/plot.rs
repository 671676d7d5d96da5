//! PNG figures of force over time (plotters), a grid of panels with shared axes.

use std::path::Path;
use std::sync::Once;

use image::codecs::png::PngEncoder;
use image::{ColorType, ImageEncoder};
use plotters::prelude::*;

use crate::files::write_file;

/// The font of every label, bundled so that plots look the same everywhere.
const FONT: &[u8] = include_bytes!("../../assets/fonts/DejaVuSans.ttf");
const FONT_FAMILY: &str = "sans-serif";
const COLORS: [RGBColor; 4] = [
    RGBColor(31, 119, 180),
    RGBColor(214, 39, 40),
    RGBColor(44, 160, 44),
    RGBColor(148, 103, 189),
];

/// One curve of a panel.
pub struct Curve {
    pub label: String,
    /// (x, y) points; non-finite ones are left out.
    pub points: Vec<(f64, f64)>,
}

/// One chart of the grid.
pub struct Panel {
    pub title: String,
    pub curves: Vec<Curve>,
}

/// A figure: rows of panels; panels of a row share their y range, all their x range.
pub struct Figure {
    pub title: String,
    pub x_label: String,
    pub y_label: String,
    pub rows: Vec<Vec<Panel>>,
}

fn register_font() {
    static REGISTER: Once = Once::new();
    REGISTER.call_once(|| {
        plotters::style::register_font(FONT_FAMILY, FontStyle::Normal, FONT)
            .unwrap_or_else(|_| panic!("the bundled font is a valid TrueType font"));
    });
}

/// The upper end of an axis that shows every value of `values` (at least `floor`).
fn upper_end(values: impl Iterator<Item = f64>, floor: f64) -> f64 {
    let max = values.filter(|v| v.is_finite()).fold(0.0, f64::max);
    if max > floor { max * 1.05 } else { floor }
}

/// Draws `figure` as a PNG of `size` pixels at `path` (staged: complete, or not at all).
pub fn draw(figure: &Figure, path: &Path, size: (u32, u32)) -> Result<(), String> {
    register_font();
    let curves = || figure.rows.iter().flatten().flat_map(|p| &p.curves);
    let x_max = upper_end(curves().flat_map(|c| c.points.iter().map(|p| p.0)), 1e-3);
    let columns = figure.rows.iter().map(Vec::len).max().unwrap_or(1);
    let mut pixels = vec![0u8; size.0 as usize * size.1 as usize * 3];
    draw_into(figure, &mut pixels, size, x_max, columns)?;
    let mut png = Vec::new();
    PngEncoder::new(&mut png)
        .write_image(&pixels, size.0, size.1, ColorType::Rgb8)
        .map_err(|e| e.to_string())?;
    write_file(path, &png).map_err(|e| e.to_string())
}

/// Draws `figure` into `pixels` (RGB rows of `size`).
fn draw_into(figure: &Figure, pixels: &mut [u8], size: (u32, u32), x_max: f64, columns: usize) -> Result<(), String> {
    let failed = |e: &dyn std::fmt::Display| e.to_string();
    let root = BitMapBackend::with_buffer(pixels, size).into_drawing_area();
    root.fill(&WHITE).map_err(|e| failed(&e))?;
    let root = root.titled(&figure.title, (FONT_FAMILY, 26)).map_err(|e| failed(&e))?;
    let areas = root.split_evenly((figure.rows.len(), columns));
    for (r, row) in figure.rows.iter().enumerate() {
        let y_max = upper_end(
            row.iter()
                .flat_map(|p| &p.curves)
                .flat_map(|c| c.points.iter().map(|p| p.1)),
            1e-3,
        );
        for (c, panel) in row.iter().enumerate() {
            let mut chart = ChartBuilder::on(&areas[r * columns + c])
                .caption(&panel.title, (FONT_FAMILY, 19))
                .margin(12)
                .x_label_area_size(42)
                .y_label_area_size(64)
                .build_cartesian_2d(0.0..x_max, 0.0..y_max)
                .map_err(|e| failed(&e))?;
            chart
                .configure_mesh()
                .x_desc(&figure.x_label)
                .y_desc(&figure.y_label)
                .label_style((FONT_FAMILY, 14))
                .axis_desc_style((FONT_FAMILY, 16))
                .draw()
                .map_err(|e| failed(&e))?;
            for (curve, color) in panel.curves.iter().zip(COLORS.iter().cycle()) {
                let style = color.stroke_width(2);
                let points = curve
                    .points
                    .iter()
                    .copied()
                    .filter(|(x, y)| x.is_finite() && y.is_finite());
                chart
                    .draw_series(LineSeries::new(points, style))
                    .map_err(|e| failed(&e))?
                    .label(&curve.label)
                    .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 24, y)], style));
            }
            chart
                .configure_series_labels()
                .label_font((FONT_FAMILY, 15))
                .background_style(WHITE.mix(0.85))
                .border_style(BLACK)
                .position(SeriesLabelPosition::UpperRight)
                .draw()
                .map_err(|e| failed(&e))?;
        }
    }
    root.present().map_err(|e| failed(&e))
}
