//! Heat maps: a grid of panels, each a table of coloured cells (one swept axis
//! across, another down) with the value written in every cell.

use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

use super::{FONT_FAMILY, encode_png, register_font};

/// Colours from low to high: viridis at 0, 1/4, 1/2, 3/4 and 1.
const RAMP: [(f64, f64, f64); 5] = [
    (68.0, 1.0, 84.0),
    (59.0, 82.0, 139.0),
    (33.0, 145.0, 140.0),
    (94.0, 201.0, 98.0),
    (253.0, 231.0, 37.0),
];
/// Longest tick label shown [characters]; longer ones are cut with "…".
const LABEL_CHARS: usize = 34;

/// One heat map.
pub struct HeatPanel {
    pub title: String,
    /// The values across (columns) and down (rows).
    pub x_label: String,
    pub y_label: String,
    pub x_values: Vec<String>,
    pub y_values: Vec<String>,
    /// `cells[row][column]`; `None` for an empty cell.
    pub cells: Vec<Vec<Option<f64>>>,
    /// Decimals of the value written in a cell.
    pub digits: usize,
}

/// Heat maps side by side, `columns` to a row.
pub struct HeatFigure {
    pub title: String,
    pub panels: Vec<HeatPanel>,
    pub columns: usize,
}

/// The colour of `t` in [0, 1] on the ramp.
fn ramp(t: f64) -> RGBColor {
    let t = if t.is_finite() { t.clamp(0.0, 1.0) } else { 0.0 };
    let scaled = t * (RAMP.len() - 1) as f64;
    let i = (scaled.floor() as usize).min(RAMP.len() - 2);
    let f = scaled - i as f64;
    let mix = |a: f64, b: f64| (a + f * (b - a)).round() as u8;
    let (a, b) = (RAMP[i], RAMP[i + 1]);
    RGBColor(mix(a.0, b.0), mix(a.1, b.1), mix(a.2, b.2))
}

/// A label cut to [`LABEL_CHARS`].
fn short(label: &str) -> String {
    if label.chars().count() <= LABEL_CHARS {
        label.to_string()
    } else {
        label.chars().take(LABEL_CHARS - 1).chain(['…']).collect()
    }
}

/// `figure` as a PNG of `size` pixels.
pub fn render_heat(figure: &HeatFigure, size: (u32, u32)) -> Result<Vec<u8>, String> {
    register_font();
    let mut pixels = vec![0u8; size.0 as usize * size.1 as usize * 3];
    {
        let failed = |e: &dyn std::fmt::Display| e.to_string();
        let root = BitMapBackend::with_buffer(&mut pixels, size).into_drawing_area();
        root.fill(&WHITE).map_err(|e| failed(&e))?;
        let root = root.titled(&figure.title, (FONT_FAMILY, 26)).map_err(|e| failed(&e))?;
        let columns = figure.columns.max(1);
        let rows = figure.panels.len().div_ceil(columns).max(1);
        let areas = root.split_evenly((rows, columns));
        for (panel, area) in figure.panels.iter().zip(&areas) {
            draw_heat(area, panel).map_err(|e| failed(&e))?;
        }
        root.present().map_err(|e| failed(&e))?;
    }
    encode_png(&pixels, size)
}

type Area<'a> = DrawingArea<BitMapBackend<'a>, plotters::coord::Shift>;
type DrawResult = Result<(), DrawingAreaErrorKind<<BitMapBackend<'static> as DrawingBackend>::ErrorType>>;

/// One heat map in `area`: title, row labels on the left, column labels below.
fn draw_heat(area: &Area, panel: &HeatPanel) -> DrawResult {
    let (width, height) = area.dim_in_pixel();
    let (w, h) = (width as i32, height as i32);
    let (left, top, right, bottom) = (w * 33 / 100, 60, 12, 70);
    let title = TextStyle::from((FONT_FAMILY, 19).into_font()).pos(Pos::new(HPos::Center, VPos::Top));
    area.draw(&Text::new(panel.title.clone(), (w / 2, 8), title))?;
    let (nx, ny) = (panel.x_values.len().max(1) as i32, panel.y_values.len().max(1) as i32);
    let (cell_w, cell_h) = ((w - left - right) / nx, (h - top - bottom) / ny);
    let values: Vec<f64> = panel
        .cells
        .iter()
        .flatten()
        .flatten()
        .copied()
        .filter(|v| v.is_finite())
        .collect();
    let low = values.iter().copied().fold(f64::INFINITY, f64::min);
    let high = values.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    let label_size = if cell_h < 30 || cell_w < 60 { 11 } else { 15 };
    for (row, cells) in panel.cells.iter().enumerate() {
        for (column, value) in cells.iter().enumerate() {
            let (x, y) = (left + column as i32 * cell_w, top + row as i32 * cell_h);
            let corners = [(x, y), (x + cell_w - 1, y + cell_h - 1)];
            let Some(v) = value.filter(|v| v.is_finite()) else {
                area.draw(&Rectangle::new(corners, RGBColor(230, 230, 230).filled()))?;
                continue;
            };
            let t = if high > low { (v - low) / (high - low) } else { 0.5 };
            area.draw(&Rectangle::new(corners, ramp(t).filled()))?;
            let ink = if t > 0.6 { BLACK } else { WHITE };
            let style = TextStyle::from((FONT_FAMILY, label_size).into_font())
                .color(&ink)
                .pos(Pos::new(HPos::Center, VPos::Center));
            let text = format!("{v:.prec$}", prec = panel.digits);
            area.draw(&Text::new(text, (x + cell_w / 2, y + cell_h / 2), style))?;
        }
    }
    let ticks = TextStyle::from((FONT_FAMILY, 13).into_font());
    for (row, label) in panel.y_values.iter().enumerate() {
        let style = ticks.pos(Pos::new(HPos::Right, VPos::Center));
        let y = top + row as i32 * cell_h + cell_h / 2;
        area.draw(&Text::new(short(label), (left - 6, y), style))?;
    }
    for (column, label) in panel.x_values.iter().enumerate() {
        let style = ticks.pos(Pos::new(HPos::Center, VPos::Top));
        let x = left + column as i32 * cell_w + cell_w / 2;
        area.draw(&Text::new(short(label), (x, top + ny * cell_h + 6), style))?;
    }
    let axis = TextStyle::from((FONT_FAMILY, 15).into_font());
    let across = axis.pos(Pos::new(HPos::Center, VPos::Bottom));
    area.draw(&Text::new(
        short(&panel.x_label),
        (left + nx * cell_w / 2, h - 8),
        across,
    ))?;
    let down = axis.pos(Pos::new(HPos::Left, VPos::Bottom));
    area.draw(&Text::new(
        format!("{} (down)", short(&panel.y_label)),
        (6, top - 6),
        down,
    ))?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_ramp_runs_from_dark_to_bright() {
        let grey = |c: RGBColor| u32::from(c.0) + u32::from(c.1) + u32::from(c.2);
        assert_eq!(ramp(0.0), RGBColor(68, 1, 84));
        assert_eq!(ramp(1.0), RGBColor(253, 231, 37));
        assert!((0..10).all(|i| grey(ramp(i as f64 / 10.0)) < grey(ramp((i + 1) as f64 / 10.0))));
        assert_eq!(short("abc"), "abc");
        assert_eq!(short(&"x".repeat(40)).chars().count(), LABEL_CHARS);
    }
}
