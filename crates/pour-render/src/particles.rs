//! The particle view's colours and legend: a perceptually uniform colour map (a
//! five-stop approximation of matplotlib's viridis) and a labelled colour bar.

use crate::font;
use crate::image::Image;

/// Viridis at 0, ¼, ½, ¾ and 1 (sRGB).
const VIRIDIS: [[u8; 3]; 5] = [
    [68, 1, 84],
    [59, 82, 139],
    [33, 145, 140],
    [94, 201, 98],
    [253, 231, 37],
];

/// The colour-map colour (sRGB) of `s` in `[0, 1]` (clamped; NaN maps to grey).
pub fn colour_map(s: f32) -> [u8; 3] {
    if !s.is_finite() {
        return [128, 128, 128];
    }
    let x = s.clamp(0.0, 1.0) * (VIRIDIS.len() - 1) as f32;
    let i = (x.floor() as usize).min(VIRIDIS.len() - 2);
    let f = x - i as f32;
    let (a, b) = (VIRIDIS[i], VIRIDIS[i + 1]);
    [0, 1, 2].map(|c| (a[c] as f32 + (b[c] as f32 - a[c] as f32) * f).round() as u8)
}

/// The range `(min, max)` of the finite `values`, widened when it is a single value;
/// `(0, 1)` when there is none.
pub fn value_range(values: &[f32]) -> (f32, f32) {
    let (mut lo, mut hi) = (f32::INFINITY, f32::NEG_INFINITY);
    for &v in values.iter().filter(|v| v.is_finite()) {
        lo = lo.min(v);
        hi = hi.max(v);
    }
    if lo > hi {
        return (0.0, 1.0);
    }
    if hi - lo <= f32::EPSILON * hi.abs().max(1.0) {
        let pad = 0.5 * hi.abs().max(1.0);
        return (lo - pad, hi + pad);
    }
    (lo, hi)
}

/// A number short enough for a legend: four significant digits, scientific notation
/// for very large or small magnitudes.
pub fn format_number(v: f32) -> String {
    if !v.is_finite() {
        return "n/a".into();
    }
    let a = v.abs();
    if a != 0.0 && !(1e-3..1e5).contains(&a) {
        return format!("{v:.2e}");
    }
    let decimals = if a >= 1000.0 {
        0
    } else if a >= 100.0 {
        1
    } else if a >= 10.0 {
        2
    } else {
        3
    };
    format!("{v:.decimals$}")
}

/// Draws a vertical colour bar with `label` above it and the range's ends beside it,
/// in the right margin of `image`.
pub fn draw_legend(image: &mut Image, label: &str, (min, max): (f32, f32)) {
    let scale = if image.height >= 480 { 2 } else { 1 };
    let (w, h) = (image.width as i64, image.height as i64);
    let bar_w = 9 * scale as i64;
    let bar_h = (h * 45 / 100).max(20);
    let top_label = format_number(max);
    let bottom_label = format_number(min);
    let text_w = font::text_width_px(&top_label, scale)
        .max(font::text_width_px(&bottom_label, scale)) as i64;
    let label_w = font::text_width_px(label, scale) as i64;
    let margin = 10 * scale as i64;
    let panel_w = (bar_w + 6 * scale as i64 + text_w).max(label_w) + 2 * margin;
    let glyph_h = (font::GLYPH_HEIGHT as u32 * scale) as i64;
    let panel_h = bar_h + glyph_h + 3 * margin;
    let (px, py) = (w - panel_w - margin, margin);
    image.fill_rect(px, py, panel_w, panel_h, [245, 245, 245]);
    let ink = [30, 30, 30];
    image.draw_text(label, px + margin, py + margin, scale, ink);
    let (bx, by) = (px + margin, py + 2 * margin + glyph_h);
    for y in 0..bar_h {
        let s = 1.0 - y as f32 / (bar_h - 1).max(1) as f32;
        image.fill_rect(bx, by + y, bar_w, 1, colour_map(s));
    }
    let tx = bx + bar_w + 6 * scale as i64;
    image.draw_text(&top_label, tx, by, scale, ink);
    image.draw_text(&bottom_label, tx, by + bar_h - glyph_h, scale, ink);
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn colour_map_ends_and_nan() {
        assert_eq!(colour_map(0.0), VIRIDIS[0]);
        assert_eq!(colour_map(1.0), VIRIDIS[4]);
        assert_eq!(colour_map(2.0), VIRIDIS[4]);
        assert_eq!(colour_map(f32::NAN), [128; 3]);
    }

    #[test]
    fn ranges_and_numbers() {
        assert_eq!(value_range(&[]), (0.0, 1.0));
        assert_eq!(value_range(&[f32::NAN, 2.0, 5.0]), (2.0, 5.0));
        let (a, b) = value_range(&[3.0, 3.0]);
        assert!(a < 3.0 && b > 3.0);
        assert_eq!(format_number(1.23456), "1.235");
        assert_eq!(format_number(1234.5), "1234");
        assert_eq!(format_number(1.5e7), "1.50e7");
    }

    #[test]
    fn legend_fits_small_images() {
        for (w, h) in [(960, 720), (40, 30), (1, 1)] {
            let mut img = Image::new(w, h, [0; 3]);
            draw_legend(&mut img, "speed (m/s)", (0.0, 2.5));
        }
    }
}
