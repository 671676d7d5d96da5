//! PNG figures of the reports (plotters): grids of line panels with shared
//! axes, and heat maps ([`heat`]). Rendered in memory; the report writes them.

pub mod heat;

use std::sync::Once;

use image::codecs::png::PngEncoder;
use image::{ColorType, ImageEncoder};
use plotters::prelude::*;

/// The font of every label, bundled so that plots look the same everywhere.
const FONT: &[u8] = include_bytes!("../../assets/fonts/DejaVuSans.ttf");
const FONT_FAMILY: &str = "sans-serif";
/// Curve colours in order (the first four as in every figure before).
pub const PALETTE: [RGBColor; 10] = [
    RGBColor(31, 119, 180),
    RGBColor(214, 39, 40),
    RGBColor(44, 160, 44),
    RGBColor(148, 103, 189),
    RGBColor(255, 127, 14),
    RGBColor(140, 86, 75),
    RGBColor(227, 119, 194),
    RGBColor(127, 127, 127),
    RGBColor(188, 189, 34),
    RGBColor(23, 190, 207),
];

/// Panels of more curves than this draw them 1 pixel wide (else 2): thick
/// polylines of jagged curves grow spikes at their joins.
const THICK_CURVES: usize = 2;

/// One curve of a panel.
pub struct Curve {
    pub label: String,
    /// (x, y) points; non-finite ones are left out.
    pub points: Vec<(f64, f64)>,
    /// Index into [`PALETTE`] (taken modulo its length).
    pub colour: usize,
    /// Whether the legend names it (curves of one colour group name it once).
    pub in_legend: bool,
}

/// One chart of the grid.
pub struct Panel {
    pub title: String,
    pub curves: Vec<Curve>,
    /// The y axis' label, if not the figure's.
    pub y_label: Option<String>,
}

impl Panel {
    /// A panel of curves in palette order, each in the legend.
    pub fn of(title: impl Into<String>, curves: impl IntoIterator<Item = (String, Vec<(f64, f64)>)>) -> Panel {
        Panel {
            title: title.into(),
            curves: curves
                .into_iter()
                .enumerate()
                .map(|(colour, (label, points))| Curve {
                    label,
                    points,
                    colour,
                    in_legend: true,
                })
                .collect(),
            y_label: None,
        }
    }
}

/// A figure: rows of panels; all panels share their x range, and those of a
/// row their y range unless `own_y`.
pub struct Figure {
    pub title: String,
    pub x_label: String,
    pub y_label: String,
    pub rows: Vec<Vec<Panel>>,
    /// Each panel gets the y range of its own curves.
    pub own_y: bool,
}

pub(crate) fn register_font() {
    static REGISTER: Once = Once::new();
    REGISTER.call_once(|| {
        plotters::style::register_font(FONT_FAMILY, FontStyle::Normal, FONT)
            .unwrap_or_else(|_| panic!("the bundled font is a valid TrueType font"));
    });
}

/// The RGB pixels of `size` as PNG bytes.
pub(crate) fn encode_png(pixels: &[u8], size: (u32, u32)) -> Result<Vec<u8>, String> {
    let mut png = Vec::new();
    PngEncoder::new(&mut png)
        .write_image(pixels, size.0, size.1, ColorType::Rgb8)
        .map_err(|e| e.to_string())?;
    Ok(png)
}

/// The range of an axis that shows every value of `values`: from 0 (or below,
/// for negative values) to above the largest, at least `floor` wide.
fn axis_range(values: impl Iterator<Item = f64>, floor: f64) -> (f64, f64) {
    let (min, max) = values
        .filter(|v| v.is_finite())
        .fold((0.0f64, 0.0f64), |(lo, hi), v| (lo.min(v), hi.max(v)));
    let low = if min < 0.0 { min * 1.05 } else { 0.0 };
    let high = if max > floor { max * 1.05 } else { floor };
    (low, high)
}

/// At most about `max` points of `points` for drawing: each bucket of
/// consecutive points gives its lowest and highest, so peaks stay.
pub fn thin(points: &[(f64, f64)], max: usize) -> Vec<(f64, f64)> {
    let bucket = points.len().div_ceil(max.max(2) / 2).max(1);
    if bucket <= 2 {
        return points.to_vec();
    }
    let mut thinned = Vec::with_capacity(2 * points.len() / bucket + 2);
    for chunk in points.chunks(bucket) {
        let low = chunk.iter().copied().min_by(|a, b| a.1.total_cmp(&b.1));
        let high = chunk.iter().copied().max_by(|a, b| a.1.total_cmp(&b.1));
        if let (Some(low), Some(high)) = (low, high) {
            if low.0 <= high.0 {
                thinned.extend([low, high]);
            } else {
                thinned.extend([high, low]);
            }
        }
    }
    thinned
}

/// `figure` as a PNG of `size` pixels.
pub fn render(figure: &Figure, size: (u32, u32)) -> Result<Vec<u8>, String> {
    register_font();
    let curves = || figure.rows.iter().flatten().flat_map(|p| &p.curves);
    let x_range = axis_range(curves().flat_map(|c| c.points.iter().map(|p| p.0)), 1e-3);
    let columns = figure.rows.iter().map(Vec::len).max().unwrap_or(1);
    let mut pixels = vec![0u8; size.0 as usize * size.1 as usize * 3];
    draw_into(figure, &mut pixels, size, x_range, columns)?;
    encode_png(&pixels, size)
}

/// Draws `figure` into `pixels` (RGB rows of `size`).
fn draw_into(
    figure: &Figure,
    pixels: &mut [u8],
    size: (u32, u32),
    x_range: (f64, f64),
    columns: usize,
) -> Result<(), String> {
    let failed = |e: &dyn std::fmt::Display| e.to_string();
    let root = BitMapBackend::with_buffer(pixels, size).into_drawing_area();
    root.fill(&WHITE).map_err(|e| failed(&e))?;
    let root = root.titled(&figure.title, (FONT_FAMILY, 26)).map_err(|e| failed(&e))?;
    let areas = root.split_evenly((figure.rows.len(), columns));
    let y_range = |panels: &[&Panel]| {
        axis_range(
            panels
                .iter()
                .flat_map(|p| &p.curves)
                .flat_map(|c| c.points.iter().map(|p| p.1)),
            1e-3,
        )
    };
    for (r, row) in figure.rows.iter().enumerate() {
        let shared = y_range(&row.iter().collect::<Vec<_>>());
        for (c, panel) in row.iter().enumerate() {
            let y_range = if figure.own_y { y_range(&[panel]) } else { shared };
            let y_label = panel.y_label.as_deref().unwrap_or(&figure.y_label);
            let area = &areas[r * columns + c];
            draw_panel(area, panel, &figure.x_label, y_label, x_range, y_range).map_err(|e| failed(&e))?;
        }
    }
    root.present().map_err(|e| failed(&e))
}

type Area<'a> = DrawingArea<BitMapBackend<'a>, plotters::coord::Shift>;
type DrawResult = Result<(), DrawingAreaErrorKind<<BitMapBackend<'static> as DrawingBackend>::ErrorType>>;

/// One panel's chart, curves and legend.
fn draw_panel(
    area: &Area,
    panel: &Panel,
    x_label: &str,
    y_label: &str,
    (x0, x1): (f64, f64),
    (y0, y1): (f64, f64),
) -> DrawResult {
    let mut chart = ChartBuilder::on(area)
        .caption(&panel.title, (FONT_FAMILY, 19))
        .margin(12)
        .x_label_area_size(42)
        .y_label_area_size(64)
        .build_cartesian_2d(x0..x1, y0..y1)?;
    chart
        .configure_mesh()
        .x_desc(x_label)
        .y_desc(y_label)
        .label_style((FONT_FAMILY, 14))
        .axis_desc_style((FONT_FAMILY, 16))
        .draw()?;
    let mut legend = false;
    let width = if panel.curves.len() > THICK_CURVES { 1 } else { 2 };
    for curve in &panel.curves {
        let style = PALETTE[curve.colour % PALETTE.len()].stroke_width(width);
        let points = curve
            .points
            .iter()
            .copied()
            .filter(|(x, y)| x.is_finite() && y.is_finite());
        let series = chart.draw_series(LineSeries::new(points, style))?;
        if curve.in_legend {
            legend = true;
            series
                .label(&curve.label)
                .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 24, y)], style));
        }
    }
    if legend {
        chart
            .configure_series_labels()
            .label_font((FONT_FAMILY, 15))
            .background_style(WHITE.mix(0.85))
            .border_style(BLACK)
            .position(SeriesLabelPosition::UpperRight)
            .draw()?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn thinning_keeps_the_envelope() {
        let points: Vec<(f64, f64)> = (0..10_000)
            .map(|i| (i as f64, if i == 4321 { 9.0 } else { 0.0 }))
            .collect();
        let thinned = thin(&points, 200);
        assert!(thinned.len() <= 202, "{}", thinned.len());
        assert!(thinned.contains(&(4321.0, 9.0)));
        assert!(thinned.windows(2).all(|w| w[0].0 <= w[1].0));
        assert_eq!(thin(&points[..50], 200).len(), 50);
    }
}
