//! Small line and point charts for the validation reports: axes, lines and markers are
//! drawn with `plotters` into a pixel buffer, the text with the renderer's built-in
//! bitmap font, so that no system font is needed.

use plotters::coord::Shift;
use plotters::prelude::*;
use pour_render::Image;
use std::path::Path;

/// How a series is drawn.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Style {
    /// A polyline.
    Line,
    /// Circles at the points.
    Points,
}

/// One data series.
#[derive(Clone, Debug)]
pub struct Series {
    /// Legend text.
    pub label: String,
    /// (x, y) points.
    pub points: Vec<(f64, f64)>,
    /// sRGB colour.
    pub colour: [u8; 3],
    /// Line or points.
    pub style: Style,
}

/// One chart.
#[derive(Clone, Debug)]
pub struct Panel {
    /// Title above the chart.
    pub title: String,
    /// Label of the x axis.
    pub x_label: String,
    /// Label of the y axis.
    pub y_label: String,
    /// x range.
    pub x_range: (f64, f64),
    /// y range.
    pub y_range: (f64, f64),
    /// The data.
    pub series: Vec<Series>,
    /// Whether the legend goes top left (else top right).
    pub legend_left: bool,
}

/// Distinct colours for series.
pub const PALETTE: [[u8; 3]; 6] = [
    [0, 0, 0],
    [31, 119, 180],
    [214, 39, 40],
    [44, 160, 44],
    [148, 103, 189],
    [255, 127, 14],
];

const PANEL_W: u32 = 520;
const PANEL_H: u32 = 400;
const LEFT: u32 = 64;
const RIGHT: u32 = 16;
const TOP: u32 = 34;
const BOTTOM: u32 = 48;

/// Draws `panels` side by side and writes a PNG to `path`.
pub fn write_png(panels: &[Panel], path: &Path) -> anyhow::Result<()> {
    let (w, h) = (PANEL_W * panels.len().max(1) as u32, PANEL_H);
    let mut buf = vec![255u8; (w * h * 3) as usize];
    {
        let root = BitMapBackend::with_buffer(&mut buf, (w, h)).into_drawing_area();
        for (k, panel) in panels.iter().enumerate() {
            draw_panel(panel, &root, k as u32 * PANEL_W)
                .map_err(|e| anyhow::anyhow!("plot: {e}"))?;
        }
        root.present().map_err(|e| anyhow::anyhow!("plot: {e}"))?;
    }
    let mut image = Image {
        width: w,
        height: h,
        rgb: buf,
    };
    for (k, panel) in panels.iter().enumerate() {
        label_panel(&mut image, panel, (k as u32 * PANEL_W) as i64);
    }
    image
        .write_png(path)
        .map_err(|e| anyhow::anyhow!("{}: {e}", path.display()))
}

fn rgb(c: [u8; 3]) -> RGBColor {
    RGBColor(c[0], c[1], c[2])
}

fn ticks(lo: f64, hi: f64) -> Vec<f64> {
    let span = (hi - lo).abs().max(1e-12);
    let raw = span / 5.0;
    let mag = 10f64.powf(raw.log10().floor());
    let step = [1.0, 2.0, 2.5, 5.0, 10.0]
        .iter()
        .map(|m| m * mag)
        .find(|s| *s >= raw)
        .unwrap_or(raw);
    let mut v = (lo / step).ceil() * step;
    let mut out = Vec::new();
    while v <= hi + 1e-9 * span {
        out.push(if v.abs() < 1e-12 * span { 0.0 } else { v });
        v += step;
    }
    out
}

type DrawResult<'a> =
    Result<(), DrawingAreaErrorKind<<BitMapBackend<'a> as DrawingBackend>::ErrorType>>;

/// Data → pixel of the panel whose left edge is at pixel `left`.
struct Frame {
    left: f64,
    x_range: (f64, f64),
    y_range: (f64, f64),
}

impl Frame {
    fn px(&self, x: f64, y: f64) -> (i32, i32) {
        let (x0, x1) = self.x_range;
        let (y0, y1) = self.y_range;
        let w = (PANEL_W - LEFT - RIGHT) as f64;
        let h = (PANEL_H - TOP - BOTTOM) as f64;
        (
            (self.left + LEFT as f64 + (x - x0) / (x1 - x0) * w).round() as i32,
            (TOP as f64 + (y1 - y) / (y1 - y0) * h).round() as i32,
        )
    }
}

fn draw_panel<'a>(
    panel: &Panel,
    root: &DrawingArea<BitMapBackend<'a>, Shift>,
    left: u32,
) -> DrawResult<'a> {
    let (x0, x1) = panel.x_range;
    let (y0, y1) = panel.y_range;
    let f = Frame {
        left: left as f64,
        x_range: panel.x_range,
        y_range: panel.y_range,
    };
    let grid = RGBColor(225, 225, 225);
    for t in ticks(x0, x1) {
        root.draw(&PathElement::new(vec![f.px(t, y0), f.px(t, y1)], grid))?;
    }
    for t in ticks(y0, y1) {
        root.draw(&PathElement::new(vec![f.px(x0, t), f.px(x1, t)], grid))?;
    }
    let corners = [(x0, y0), (x1, y0), (x1, y1), (x0, y1), (x0, y0)];
    root.draw(&PathElement::new(
        corners.iter().map(|&(x, y)| f.px(x, y)).collect::<Vec<_>>(),
        BLACK,
    ))?;
    let inside = |&(x, y): &(f64, f64)| x >= x0 && x <= x1 && y >= y0 && y <= y1;
    for s in &panel.series {
        let colour = rgb(s.colour);
        let pts: Vec<(i32, i32)> = s
            .points
            .iter()
            .filter(|p| inside(p))
            .map(|&(x, y)| f.px(x, y))
            .collect();
        match s.style {
            Style::Line => root.draw(&PathElement::new(pts, colour.stroke_width(2)))?,
            Style::Points => {
                for p in pts {
                    root.draw(&Circle::new(p, 4, colour.stroke_width(2)))?;
                }
            }
        }
    }
    Ok(())
}

fn label_panel(image: &mut Image, panel: &Panel, left: i64) {
    let (x0, x1) = panel.x_range;
    let (y0, y1) = panel.y_range;
    let (pw, ph) = (
        (PANEL_W - LEFT - RIGHT) as f64,
        (PANEL_H - TOP - BOTTOM) as f64,
    );
    let to_px = |x: f64| left + LEFT as i64 + ((x - x0) / (x1 - x0) * pw) as i64;
    let to_py = |y: f64| TOP as i64 + ((y1 - y) / (y1 - y0) * ph) as i64;
    let black = [0, 0, 0];
    let fmt = |v: f64| {
        let s = format!("{v:.3}");
        let s = s.trim_end_matches('0').trim_end_matches('.').to_string();
        if s == "-0" { "0".to_string() } else { s }
    };
    for t in ticks(x0, x1) {
        let text = fmt(t);
        let w = pour_render::font::text_width_px(&text, 1) as i64;
        image.draw_text(
            &text,
            to_px(t) - w / 2,
            (PANEL_H - BOTTOM + 6) as i64,
            1,
            black,
        );
    }
    for t in ticks(y0, y1) {
        let text = fmt(t);
        let w = pour_render::font::text_width_px(&text, 1) as i64;
        image.draw_text(&text, left + LEFT as i64 - 6 - w, to_py(t) - 3, 1, black);
    }
    let w = pour_render::font::text_width_px(&panel.x_label, 2) as i64;
    image.draw_text(
        &panel.x_label,
        left + LEFT as i64 + pw as i64 / 2 - w / 2,
        (PANEL_H - BOTTOM + 24) as i64,
        2,
        black,
    );
    image.draw_text(&panel.y_label, left + 6, 8, 2, black);
    let w = pour_render::font::text_width_px(&panel.title, 2) as i64;
    image.draw_text(
        &panel.title,
        left + (PANEL_W as i64 - w).max(LEFT as i64 * 2) / 2 + 20,
        8,
        2,
        black,
    );
    let mut y = TOP as i64 + 8;
    let widest = panel
        .series
        .iter()
        .map(|s| pour_render::font::text_width_px(&s.label, 1) as i64)
        .max()
        .unwrap_or(0);
    for s in &panel.series {
        let x = if panel.legend_left {
            left + LEFT as i64 + 10
        } else {
            left + (PANEL_W - RIGHT) as i64 - 34 - widest
        };
        image.fill_rect(x, y + 2, 14, 4, s.colour);
        image.draw_text(&s.label, x + 20, y, 1, black);
        y += 12;
    }
}
