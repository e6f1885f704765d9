//! The canvas every figure draws on: the shared style (font, palette, greys, text sizes), text
//! placement and its estimated width, the SVG document with its white background, the guard
//! that turns a panic inside plotters into [`PlotError::Draw`], size checks, axis ranges with
//! margins (and the ranges plotters cannot tick), "nice" tick values and the tick-label number
//! format.

use std::panic::{catch_unwind, AssertUnwindSafe};

use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

use super::PlotError;
use crate::units::format_significant;

/// The drawing area of one SVG document (or of a part of it).
pub(super) type Area<'a> = DrawingArea<SVGBackend<'a>, Shift>;

pub(super) const FONT: &str = "sans-serif";
pub(super) const PALETTE: [RGBColor; 8] = [
    RGBColor(31, 119, 180),  // blue
    RGBColor(214, 39, 40),   // red
    RGBColor(44, 160, 44),   // green
    RGBColor(255, 127, 14),  // orange
    RGBColor(148, 103, 189), // purple
    RGBColor(140, 86, 75),   // brown
    RGBColor(227, 119, 194), // pink
    RGBColor(23, 190, 207),  // cyan
];
pub(super) const GREY_REF: RGBColor = RGBColor(110, 110, 110);
pub(super) const GRID_LIGHT: RGBColor = RGBColor(238, 238, 238);
pub(super) const GRID_BOLD: RGBColor = RGBColor(212, 212, 212);
pub(super) const MISSING: RGBColor = RGBColor(205, 205, 205);
pub(super) const TEXT: RGBColor = RGBColor(30, 30, 30);
/// Axis lines, frames and tick marks.
pub(super) const AXIS: RGBColor = RGBColor(80, 80, 80);

pub(super) const TITLE_SIZE: f64 = 20.0;
pub(super) const DESC_SIZE: f64 = 16.0;
pub(super) const LABEL_SIZE: f64 = 14.0;

/// Rough pixel width of `text` drawn with plotters font size `size`
/// (the SVG backend writes font-size = size / 1.24; sans-serif averages ~0.55 em).
pub(super) fn text_w(text: &str, size: f64) -> i32 {
    (text.chars().count() as f64 * size / 1.24 * 0.56).ceil() as i32
}

/// A plotters error as ours.
pub(super) fn de<E: std::fmt::Debug>(e: E) -> PlotError {
    PlotError::Draw(format!("{e:?}"))
}

/// Run `f`, reporting a panic inside plotters as [`PlotError::Draw`].
pub(super) fn guarded<T>(f: impl FnOnce() -> Result<T, PlotError>) -> Result<T, PlotError> {
    match catch_unwind(AssertUnwindSafe(f)) {
        Ok(r) => r,
        Err(p) => {
            let msg = p
                .downcast_ref::<&str>()
                .map(|s| s.to_string())
                .or_else(|| p.downcast_ref::<String>().cloned())
                .unwrap_or_else(|| "panic in plotting library".into());
            Err(PlotError::Draw(msg))
        }
    }
}

pub(super) fn check_size(w: u32, h: u32, min_w: u32, min_h: u32) -> Result<(), PlotError> {
    if w < min_w || h < min_h {
        return Err(PlotError::Invalid(format!(
            "size {w}x{h} too small (at least {min_w}x{min_h})"
        )));
    }
    if w > 20_000 || h > 200_000 {
        return Err(PlotError::Invalid(format!("size {w}x{h} too large")));
    }
    Ok(())
}

/// An SVG document of `width` x `height` pixels on a white background, drawn by `draw`.
pub(super) fn svg_document(
    width: u32,
    height: u32,
    draw: impl FnOnce(&Area) -> Result<(), PlotError>,
) -> Result<String, PlotError> {
    let mut buf = String::new();
    {
        let root = SVGBackend::with_string(&mut buf, (width, height)).into_drawing_area();
        root.fill(&WHITE).map_err(de)?;
        draw(&root)?;
        root.present().map_err(de)?;
    }
    Ok(buf)
}

/// Compact number for tick labels: [`crate::units::format_significant`] (4 significant digits,
/// no trailing zeros) with scientific notation from 1e5, "0" for magnitudes below 1e-12 (and
/// −0), "–" for non-finite values.
pub fn fmt_num(v: f64) -> String {
    fmt_num_digits(v, TICK_DIGITS)
}

/// Significant digits of a tick label where that tells the ticks apart.
const TICK_DIGITS: usize = 4;

/// Most significant digits a tick label gets ([`tick_digits`]); a narrower axis is one value
/// ([`ONE_VALUE_SPAN`]).
const MAX_TICK_DIGITS: usize = 8;

/// Relative span at or below which an axis's values are drawn as one value (padded by 10 % of
/// it): they agree to 7 significant digits, more than a tick label shows and than the solver's
/// tolerances resolve (the switch-off speeds of one design across loads differ in the 9th
/// digit; drawn to scale, they filled the axis with ticks that all read "0.8422").
const ONE_VALUE_SPAN: f64 = 1e-7;

/// Significant digits the tick labels of an axis from `lo` to `hi` with about `labels` ticks
/// need so that no two of them read the same: [`TICK_DIGITS`], more where the ticks differ
/// only in later digits, at most [`MAX_TICK_DIGITS`].
pub(super) fn tick_digits(lo: f64, hi: f64, labels: usize) -> usize {
    let step = (hi - lo) / labels.max(1) as f64;
    let mag = lo.abs().max(hi.abs());
    if !(step > 0.0 && mag.is_finite() && mag > 0.0) {
        return TICK_DIGITS;
    }
    let needed = (mag / step).log10().ceil().max(0.0) as usize + 1;
    needed.clamp(TICK_DIGITS, MAX_TICK_DIGITS)
}

/// [`fmt_num`] with `digits` significant digits.
pub(super) fn fmt_num_digits(v: f64, digits: usize) -> String {
    if !v.is_finite() {
        return "–".into();
    }
    if v.abs() < 1e-12 {
        return "0".into();
    }
    let s = format_significant(v, digits, 5);
    if s == "-0" {
        "0".into()
    } else {
        s
    }
}

/// Whether plotters can compute ticks for this axis range (it loops forever on
/// ranges that underflow, e.g. spans near 1e-320, so stay well inside f64).
fn range_ok((lo, hi): (f64, f64), log: bool) -> bool {
    let span = hi - lo;
    if log {
        lo > 0.0 && lo.log10() > -250.0 && hi.log10() < 250.0 && hi > lo
    } else {
        lo.abs().max(hi.abs()) < 1e250 && span > 1e-250 && span > 1e-10 * lo.abs().max(hi.abs())
    }
}

/// The range `r` when plotters can tick it; else [`PlotError::Invalid`] naming `what`.
pub(super) fn checked(r: (f64, f64), log: bool, what: &str) -> Result<(f64, f64), PlotError> {
    if range_ok(r, log) {
        Ok(r)
    } else {
        Err(PlotError::Invalid(format!(
            "{what}: data range {:e} .. {:e} cannot be plotted",
            r.0, r.1
        )))
    }
}

/// Range of finite values with a relative margin; never of zero width.
pub(super) fn padded_range(
    vals: impl Iterator<Item = f64>,
    margin: f64,
    log: bool,
) -> Option<(f64, f64)> {
    let mut lo = f64::INFINITY;
    let mut hi = f64::NEG_INFINITY;
    for v in vals {
        if !v.is_finite() || (log && v <= 0.0) {
            continue;
        }
        let v = if log { v.log10() } else { v };
        lo = lo.min(v);
        hi = hi.max(v);
    }
    if lo > hi {
        return None;
    }
    let span = hi - lo;
    let (lo, hi) = if !span.is_finite() {
        return None;
    } else if span <= ONE_VALUE_SPAN * lo.abs().max(hi.abs()) {
        let pad = if log {
            0.5
        } else if lo.abs() > 0.0 {
            lo.abs() * 0.1
        } else {
            1.0
        };
        (lo - pad, hi + pad)
    } else {
        (lo - span * margin, hi + span * margin)
    };
    if log {
        Some((10f64.powf(lo), 10f64.powf(hi)))
    } else if lo.is_finite() && hi.is_finite() && (hi - lo).is_finite() {
        Some((lo, hi))
    } else {
        None
    }
}

/// `v` with `decimals` decimals: one number format for every label of an axis (never `-0`, `–`
/// when not finite).
pub(super) fn fixed(v: f64, decimals: usize) -> String {
    if !v.is_finite() {
        return "–".into();
    }
    let s = format!("{v:.decimals$}");
    match s.strip_prefix('-') {
        Some(rest) if rest.chars().all(|c| c == '0' || c == '.') => rest.to_string(),
        _ => s,
    }
}

/// Most decimals an axis's labels take.
const MAX_DECIMALS: i32 = 9;

/// The decimals a step of `step` needs (a step of 2.5·10ⁿ one more than 10ⁿ).
fn step_decimals(step: f64) -> usize {
    if !(step > 0.0 && step.is_finite()) {
        return 0;
    }
    let d = -(step.log10().floor()) as i32;
    let mantissa = step * 10f64.powi(d);
    let extra = i32::from((mantissa - mantissa.round()).abs() > 1e-6);
    (d + extra).clamp(0, MAX_DECIMALS) as usize
}

/// The decimals evenly spaced ticks `ticks` need to read apart (those of their step).
pub(super) fn ticks_decimals(ticks: &[f64]) -> usize {
    match ticks {
        [a, b, ..] => step_decimals((b - a).abs()),
        _ => 0,
    }
}

/// The decimals of the tick labels plotters puts on a linear axis from `lo` to `hi` with at most
/// `max_points` labels: its step is 1, 2 or 5 × 10ⁿ, the first of those (from a tenth of the
/// span's decade down) that still gives at most `max_points` labels (plotters'
/// `compute_f64_key_points`).
pub(super) fn axis_decimals(lo: f64, hi: f64, max_points: usize) -> usize {
    let span = hi - lo;
    if !(span > 0.0 && span.is_finite()) {
        return 0;
    }
    let count = |step: f64| 1.0 + ((hi / step).floor() - (lo / step).ceil());
    let mut scale = 10f64.powf(span.log10().floor());
    if count(scale) > max_points as f64 {
        scale *= 10.0;
    }
    let mut step = scale;
    'outer: for _ in 0..40 {
        let old = scale;
        for nxt in [2.0, 5.0, 10.0] {
            if count(old / nxt).round() > max_points as f64 {
                break 'outer;
            }
            step = old / nxt;
        }
        scale = old / 10.0;
    }
    step_decimals(step)
}

/// The decimals that write every value of `values` as it reads to `sig` significant digits (its
/// trailing zeros dropped), as one format for all of them: `80, 100, 120` take none, `0.3964,
/// 0.5276` four, `17, 27.5` one (the cell labels of a heat map's axes).
pub(super) fn values_decimals(values: &[f64], sig: i32) -> usize {
    values
        .iter()
        .filter(|v| v.is_finite() && **v != 0.0)
        .map(|v| {
            let d = (sig - 1 - v.abs().log10().floor() as i32).clamp(0, MAX_DECIMALS) as usize;
            let text = format!("{v:.d$}");
            let trimmed = text.trim_end_matches('0');
            trimmed.split_once('.').map_or(0, |(_, frac)| frac.len())
        })
        .max()
        .unwrap_or(0)
}

/// "Nice" tick values covering [lo, hi].
#[allow(clippy::neg_cmp_op_on_partial_ord)] // written so that NaN is rejected
pub(super) fn nice_ticks(lo: f64, hi: f64, max_n: usize) -> Vec<f64> {
    let span = hi - lo;
    if !(span > 0.0) || !span.is_finite() {
        return vec![];
    }
    let raw = span / max_n.max(1) as f64;
    let mag = 10f64.powf(raw.log10().floor());
    let step = [1.0, 2.0, 2.5, 5.0, 10.0]
        .iter()
        .map(|m| m * mag)
        .find(|s| span / s <= max_n as f64)
        .unwrap_or(10.0 * mag);
    if !(step > 0.0) || !step.is_finite() {
        return vec![];
    }
    let mut out = Vec::new();
    let mut v = (lo / step).ceil() * step;
    while v <= hi + step * 1e-9 && out.len() < 100 {
        out.push(if v.abs() < step * 1e-9 { 0.0 } else { v });
        v += step;
    }
    out
}

/// Text `s` anchored at `at` (area coordinates).
pub(super) fn txt(
    area: &Area,
    s: &str,
    at: (i32, i32),
    size: f64,
    c: RGBColor,
    h: HPos,
    v: VPos,
) -> Result<(), PlotError> {
    let style = (FONT, size).into_font().color(&c).pos(Pos::new(h, v));
    area.draw(&Text::new(s.to_string(), at, style)).map_err(de)
}

/// Text `s` turned by 270° (reading upwards), centred at `at`.
pub(super) fn txt_rot(
    area: &Area,
    s: &str,
    at: (i32, i32),
    size: f64,
    c: RGBColor,
) -> Result<(), PlotError> {
    let style = (FONT, size)
        .into_font()
        .transform(FontTransform::Rotate270)
        .color(&c)
        .pos(Pos::new(HPos::Center, VPos::Top));
    area.draw(&Text::new(s.to_string(), at, style)).map_err(de)
}

/// Smallest font size a long title is shrunk to.
const MIN_TITLE_SIZE: f64 = 10.0;

/// Font size of `title` on an area `width` pixels wide: [`TITLE_SIZE`], or smaller so that a
/// long title fits with 10 px to spare on each side (down to [`MIN_TITLE_SIZE`]).
pub(super) fn title_size(title: &str, width: u32) -> f64 {
    let avail = (width as f64 - 20.0).max(1.0);
    let full = text_w(title, TITLE_SIZE) as f64;
    if full <= avail {
        TITLE_SIZE
    } else {
        // text_w rounds up: step down until the estimate fits
        let mut size = (TITLE_SIZE * avail / full).max(MIN_TITLE_SIZE);
        while size > MIN_TITLE_SIZE && text_w(title, size) as f64 > avail {
            size -= 0.25;
        }
        size.max(MIN_TITLE_SIZE)
    }
}

/// A figure's title, centred at the top (`y` pixels down), shrunk to fit the width
/// ([`title_size`]); nothing when it is empty.
pub(super) fn title(area: &Area, title: &str, y: i32) -> Result<(), PlotError> {
    if title.is_empty() {
        return Ok(());
    }
    let (w, _) = area.dim_in_pixel();
    txt(
        area,
        title,
        (w as i32 / 2, y),
        title_size(title, w),
        TEXT,
        HPos::Center,
        VPos::Top,
    )
}

/// A tick label below a horizontal axis at pixel `x` (tick mark `bottom`..`bottom + 5`).
pub(super) fn x_tick(area: &Area, label: &str, x: i32, bottom: i32) -> Result<(), PlotError> {
    area.draw(&PathElement::new(vec![(x, bottom), (x, bottom + 5)], AXIS))
        .map_err(de)?;
    txt(
        area,
        label,
        (x, bottom + 8),
        LABEL_SIZE,
        TEXT,
        HPos::Center,
        VPos::Top,
    )
}

/// The label of a horizontal axis, centred between `left` and `right`, 24 px above the bottom.
pub(super) fn x_desc(area: &Area, label: &str, left: i32, right: i32) -> Result<(), PlotError> {
    let (_, h) = area.dim_in_pixel();
    txt(
        area,
        label,
        ((left + right) / 2, h as i32 - 24),
        DESC_SIZE,
        TEXT,
        HPos::Center,
        VPos::Center,
    )
}

/// Convert an absolute backend coordinate to one relative to `area`.
pub(super) fn area_rel(area: &Area, (x, y): (i32, i32)) -> (i32, i32) {
    let (xr, yr) = area.get_pixel_range();
    (x - xr.start, y - yr.start)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn long_titles_are_shrunk_to_fit() {
        // the realistic panel (b) title of `simulate --plot`, cut at both edges at 20 px
        let t = "(b) chamber pressures — peak 14.38 MPa in chamber 2 — physics: realistic (cavitation vapour, floor -0.100 MPa, 0.50 % air, end stops)";
        let size = title_size(t, 1000);
        assert!((MIN_TITLE_SIZE..TITLE_SIZE).contains(&size));
        assert!(text_w(t, size) <= 980, "{} px", text_w(t, size));
        assert_eq!(title_size("Fig. 6", 1000), TITLE_SIZE);
        assert_eq!(title_size(&"x".repeat(2000), 300), MIN_TITLE_SIZE);
    }

    #[test]
    fn number_format() {
        assert_eq!(fmt_num(0.30000000000000004), "0.3");
        assert_eq!(fmt_num(20.63), "20.63");
        assert_eq!(fmt_num(2.5e6), "2.5e6");
        assert_eq!(fmt_num(-0.0), "0");
        assert_eq!(fmt_num(1234.5678), "1235");
        assert_eq!(fmt_num(f64::NAN), "–");
    }

    #[test]
    fn ticks_of_a_narrow_axis_read_differently_and_a_flat_one_is_one_value() {
        // 0.84 .. 0.8401 in 8 ticks: steps of 1.25e-5 need 6 digits (4 read "0.84" eight times).
        let d = tick_digits(0.84, 0.8401, 8);
        let labels: Vec<String> = nice_ticks(0.84, 0.8401, 8)
            .iter()
            .map(|&t| fmt_num_digits(t, d))
            .collect();
        let mut distinct = labels.clone();
        distinct.dedup();
        assert_eq!(distinct.len(), labels.len(), "{d}: {labels:?}");
        assert_eq!(tick_digits(0.0, 1.0, 8), TICK_DIGITS);
        // Values equal to the 9th digit (one design's speed at every load) are one value.
        let flat = [0.842237374178, 0.842237375404, 0.842237374351];
        let (lo, hi) = padded_range(flat.into_iter(), 0.02, false).unwrap();
        assert!(
            (lo - 0.9 * 0.842237374178).abs() < 1e-9 && hi > 1.09 * 0.8422,
            "{lo} {hi}"
        );
    }
}
