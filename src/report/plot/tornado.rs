//! Tornado charts of sensitivities: one row per parameter, a blue bar from 0 to the change at
//! the parameter's low value and a red one to the change at its high value, on an axis
//! symmetric around 0, with the values printed at the bar ends.
//!
//! One number format per label set: the values at the bar ends all carry the decimals that give
//! the largest three significant digits, the axis's ticks the decimals their step needs; never
//! an exponent (the caller picks the unit that keeps the
//! largest change between 1 and 1000).

use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, VPos};

use super::canvas::{
    self, check_size, de, guarded, nice_ticks, text_w, txt, x_desc, x_tick, Area, AXIS, GRID_BOLD,
    LABEL_SIZE, PALETTE, TEXT,
};
use super::PlotError;

/// Colour of the bars at the parameters' low values.
const C_LOW: RGBColor = PALETTE[0];
/// Colour of the bars at the parameters' high values.
const C_HIGH: RGBColor = PALETTE[1];
/// Font size of the values at the bar ends.
const VALUE_SIZE: f64 = LABEL_SIZE - 1.0;
/// Significant digits of the largest value at a bar end; the others take its decimals.
const VALUE_DIGITS: i32 = 3;

/// The decimals every value label of a chart whose largest |value| is `m` takes: those that
/// give `m` [`VALUE_DIGITS`] significant digits.
fn value_decimals(m: f64) -> usize {
    if !(m > 0.0 && m.is_finite()) {
        return 0;
    }
    (VALUE_DIGITS - 1 - m.log10().floor() as i32).clamp(0, 9) as usize
}

/// Horizontal tornado chart, 900 px wide and 110 + 34 px per bar high. See [`bar_chart_svg_sized`].
pub fn bar_chart_svg(
    title: &str,
    labels: &[String],
    low: &[f64],
    high: &[f64],
    x_label: &str,
) -> Result<String, PlotError> {
    let h = 120u32.saturating_add(34u32.saturating_mul(labels.len().min(5000) as u32));
    bar_chart_svg_sized(title, labels, low, high, x_label, 900, h)
}

/// Horizontal tornado chart: one row per label (first label at the top), a bar
/// from 0 to `low[i]` (blue, "low value of parameter") and from 0 to `high[i]`
/// (red, "high value of parameter"); the values are changes relative to a
/// baseline, so the axis is symmetric around 0. When both have the same sign the
/// two are drawn at half height, low above high. Values are printed at the bar ends;
/// NaN values are drawn as nothing and printed "–".
pub fn bar_chart_svg_sized(
    title: &str,
    labels: &[String],
    low: &[f64],
    high: &[f64],
    x_label: &str,
    width: u32,
    height: u32,
) -> Result<String, PlotError> {
    if labels.len() != low.len() || labels.len() != high.len() {
        return Err(PlotError::Invalid(format!(
            "bar chart '{title}': {} labels, {} low values, {} high values",
            labels.len(),
            low.len(),
            high.len()
        )));
    }
    if labels.is_empty() {
        return Err(PlotError::Empty(format!("bar chart '{title}'")));
    }
    let m = low
        .iter()
        .chain(high)
        .filter(|v| v.is_finite())
        .fold(0.0f64, |a, v| a.max(v.abs()));
    if !low.iter().chain(high).any(|v| v.is_finite()) {
        return Err(PlotError::Empty(format!(
            "bar chart '{title}' (no finite value)"
        )));
    }
    check_size(width, height, 300, 150)?;
    let m = if m > 0.0 && m.is_finite() { m } else { 1.0 };
    guarded(|| {
        let layout = Layout::new(title, labels, low, high, (width, height), m)?;
        canvas::svg_document(width, height, |root| {
            canvas::title(root, title, 12)?;
            layout.draw_legend(root)?;
            layout.draw_x_axis(root, x_label)?;
            for (i, label) in labels.iter().enumerate() {
                layout.draw_row(root, i, label, low[i], high[i])?;
            }
            // zero line on top
            let x0 = layout.xpix(0.0);
            root.draw(&PathElement::new(
                vec![(x0, layout.top), (x0, layout.bottom)],
                BLACK.stroke_width(1),
            ))
            .map_err(de)
        })
    })
}

/// Where everything of a tornado chart goes, in pixels.
struct Layout {
    /// The plot area: `left`..`right` x `top`..`bottom`.
    left: i32,
    right: i32,
    top: i32,
    bottom: i32,
    /// The value axis: −`m` at `ax0`, +`m` at `ax1` (room for the value labels outside).
    ax0: i32,
    ax1: i32,
    m: f64,
    row_h: f64,
    bar_h: f64,
    /// Decimals of every value label ([`value_decimals`]).
    decimals: usize,
}

impl Layout {
    fn new(
        title: &str,
        labels: &[String],
        low: &[f64],
        high: &[f64],
        (width, height): (u32, u32),
        m: f64,
    ) -> Result<Self, PlotError> {
        let (w, h) = (width as i32, height as i32);
        let label_w = labels
            .iter()
            .map(|s| text_w(s, LABEL_SIZE))
            .max()
            .unwrap_or(0)
            .min(w * 2 / 5);
        let top = if title.is_empty() { 15 } else { 45 } + 28; // + legend row
        let bottom = h - 62;
        let left = 15 + label_w + 10;
        let right = w - 20;
        if right - left < 100 || bottom - top < 20 {
            return Err(PlotError::Invalid(format!(
                "bar chart size {width}x{height} too small for the labels"
            )));
        }
        // value-label room on each side
        let decimals = value_decimals(m);
        let vals_w = low
            .iter()
            .chain(high)
            .map(|v| text_w(&canvas::fixed(*v, decimals), VALUE_SIZE) + 12)
            .max()
            .unwrap_or(40)
            .min((right - left) / 4);
        let row_h = (bottom - top) as f64 / labels.len() as f64;
        Ok(Self {
            left,
            right,
            top,
            bottom,
            ax0: left + vals_w,
            ax1: right - vals_w,
            m,
            row_h,
            bar_h: (row_h * 0.62).min(30.0),
            decimals,
        })
    }

    /// The pixel x of value `v`.
    fn xpix(&self, v: f64) -> i32 {
        let (ax0, ax1) = (self.ax0, self.ax1);
        ((ax0 + ax1) as f64 / 2.0 + v / self.m * (ax1 - ax0) as f64 / 2.0).round() as i32
    }

    /// The legend row above the plot: a swatch and a label for each colour.
    fn draw_legend(&self, root: &Area) -> Result<(), PlotError> {
        let ly = self.top - 16;
        let l1 = "low value of parameter";
        let l2 = "high value of parameter";
        let total = 14 + 6 + text_w(l1, LABEL_SIZE) + 24 + 14 + 6 + text_w(l2, LABEL_SIZE);
        let mut lx = (self.left + self.right) / 2 - total / 2;
        for (label, c) in [(l1, C_LOW), (l2, C_HIGH)] {
            root.draw(&Rectangle::new(
                [(lx, ly - 6), (lx + 14, ly + 6)],
                c.filled(),
            ))
            .map_err(de)?;
            txt(
                root,
                label,
                (lx + 20, ly),
                LABEL_SIZE,
                TEXT,
                HPos::Left,
                VPos::Center,
            )?;
            lx += 14 + 6 + text_w(label, LABEL_SIZE) + 24;
        }
        Ok(())
    }

    /// Vertical grid lines at nice ticks of the visible range, their labels, the frame and the
    /// axis label.
    fn draw_x_axis(&self, root: &Area, x_label: &str) -> Result<(), PlotError> {
        let (left, right, top, bottom) = (self.left, self.right, self.top, self.bottom);
        let vis = self.m * (right - left) as f64 / (self.ax1 - self.ax0) as f64; // visible half-range
        let ticks = nice_ticks(-vis, vis, 8);
        let decimals = canvas::ticks_decimals(&ticks);
        for t in ticks {
            let x = self.xpix(t);
            if x < left || x > right {
                continue;
            }
            root.draw(&PathElement::new(vec![(x, top), (x, bottom)], GRID_BOLD))
                .map_err(de)?;
            x_tick(root, &canvas::fixed(t, decimals), x, bottom)?;
        }
        root.draw(&Rectangle::new(
            [(left, top), (right, bottom)],
            AXIS.stroke_width(1),
        ))
        .map_err(de)?;
        x_desc(root, x_label, left, right)
    }

    /// Row `i`: the parameter's label, its two bars (full height on opposite sides of zero,
    /// half height one above the other when on the same side), and their values.
    fn draw_row(
        &self,
        root: &Area,
        i: usize,
        label: &str,
        a: f64,
        b: f64,
    ) -> Result<(), PlotError> {
        let yc = self.top as f64 + (i as f64 + 0.5) * self.row_h;
        let yc_i = yc.round() as i32;
        txt(
            root,
            label,
            (self.left - 8, yc_i),
            LABEL_SIZE,
            TEXT,
            HPos::Right,
            VPos::Center,
        )?;
        let same_side = a.is_finite() && b.is_finite() && a.signum() == b.signum();
        if same_side {
            // both changes on one side of zero: two half-height bars one above the other (low
            // value above), each with its value, so neither hides the other
            let hh = self.bar_h / 2.0;
            for (v, c, y0, y1) in [
                (a, C_LOW, yc - hh, yc - 1.0),
                (b, C_HIGH, yc + 1.0, yc + hh),
            ] {
                self.bar(root, (y0, y1), v, c)?;
                let x = if v < 0.0 {
                    self.xpix(v) - 4
                } else {
                    self.xpix(v) + 4
                };
                value(
                    root,
                    v,
                    self.decimals,
                    (x, ((y0 + y1) / 2.0).round() as i32),
                    c,
                )?;
            }
            return Ok(());
        }
        let full = (yc - self.bar_h / 2.0, yc + self.bar_h / 2.0);
        self.bar(root, full, a, C_LOW)?;
        self.bar(root, full, b, C_HIGH)?;
        let end = |v: f64| {
            if v < 0.0 {
                self.xpix(v) - 4
            } else {
                self.xpix(v) + 4
            }
        };
        for (v, c, other) in [(a, C_LOW, b), (b, C_HIGH, a)] {
            if v.is_finite() {
                value(root, v, self.decimals, (end(v), yc_i), c)?;
            } else {
                // missing value: "–" on the side opposite the other bar
                let left_of_zero = other >= 0.0 || !other.is_finite();
                let (x, anchor) = if left_of_zero {
                    (self.xpix(0.0) - 4, HPos::Right)
                } else {
                    (self.xpix(0.0) + 4, HPos::Left)
                };
                txt(root, "–", (x, yc_i), VALUE_SIZE, c, anchor, VPos::Center)?;
            }
        }
        Ok(())
    }

    /// A bar from 0 to `v` between pixel rows `y0` and `y1`; nothing for NaN.
    fn bar(&self, root: &Area, (y0, y1): (f64, f64), v: f64, c: RGBColor) -> Result<(), PlotError> {
        if !v.is_finite() {
            return Ok(());
        }
        let (x0, x1) = (
            self.xpix(0.0).min(self.xpix(v)),
            self.xpix(0.0).max(self.xpix(v)),
        );
        root.draw(&Rectangle::new(
            [(x0, y0.round() as i32), (x1.max(x0 + 1), y1.round() as i32)],
            c.filled(),
        ))
        .map_err(de)
    }
}

/// The value `v` with `decimals` decimals at `at`, away from the zero line.
fn value(
    root: &Area,
    v: f64,
    decimals: usize,
    at: (i32, i32),
    c: RGBColor,
) -> Result<(), PlotError> {
    let anchor = if v < 0.0 { HPos::Right } else { HPos::Left };
    txt(
        root,
        &canvas::fixed(v, decimals),
        at,
        VALUE_SIZE,
        c,
        anchor,
        VPos::Center,
    )
}

#[cfg(test)]
mod tests {
    use super::super::fixtures::assert_has;
    use super::*;

    #[test]
    fn tornado() {
        let labels: Vec<String> = [
            "orifice diameter",
            "bulk modulus",
            "moving mass",
            "supply pressure",
            "seal friction",
        ]
        .iter()
        .map(|s| s.to_string())
        .collect();
        let low = [-3.2, -1.5, 0.8, -0.4, f64::NAN];
        let high = [4.1, 1.2, 2.3, 0.5, 0.1];
        let svg = bar_chart_svg(
            "Sensitivity of peak pressure",
            &labels,
            &low,
            &high,
            "change of peak pressure (MPa)",
        )
        .unwrap();
        assert!(svg.contains("<svg"));
        for l in &labels {
            assert!(svg.contains(l.as_str()));
        }
        assert_has(
            &svg,
            &[
                "change of peak pressure (MPa)",
                "Sensitivity of peak pressure",
                "low value of parameter",
                "high value of parameter",
                "-3.2",
                "4.1",
                "0.8",
            ],
        );
        std::fs::write("/tmp/plot-tornado.svg", &svg).unwrap();
        assert!(matches!(
            bar_chart_svg("t", &labels, &low[..2], &high, "x"),
            Err(PlotError::Invalid(_))
        ));
        assert!(matches!(
            bar_chart_svg("t", &[], &[], &[], "x"),
            Err(PlotError::Empty(_))
        ));
        let nan = [f64::NAN; 5];
        assert!(matches!(
            bar_chart_svg("t", &labels, &nan, &nan, "x"),
            Err(PlotError::Empty(_))
        ));
        let zero = [0.0; 5];
        assert!(bar_chart_svg("t", &labels, &zero, &zero, "x").is_ok());
        let inf = [f64::INFINITY, 1.0, 2.0, 3.0, 4.0];
        assert!(bar_chart_svg("", &labels, &inf, &zero, "").is_ok());
    }

    /// The bars (filled in the low or high colour) of a tornado SVG as (x0, y0, x1, y1).
    fn bars(svg: &str) -> Vec<(f64, f64, f64, f64)> {
        let colours =
            [C_LOW, C_HIGH].map(|c| format!("fill=\"#{:02X}{:02X}{:02X}\"", c.0, c.1, c.2));
        let attr = |r: &str, name: &str| -> f64 {
            let at = r.find(&format!(" {name}=\"")).expect("attribute") + name.len() + 3;
            r[at..].split('"').next().unwrap().parse().unwrap()
        };
        svg.split("<rect")
            .skip(1)
            .map(|r| r.split('>').next().unwrap())
            .filter(|r| colours.iter().any(|c| r.contains(c.as_str())))
            .map(|r| {
                let (x, y) = (attr(r, "x"), attr(r, "y"));
                (x, y, x + attr(r, "width"), y + attr(r, "height"))
            })
            .collect()
    }

    #[test]
    fn bars_never_overlap() {
        // the report's case: bulk modulus and stiction ±10 % both lengthen the braking time
        let labels: Vec<String> = [
            "mass ±10 %",
            "bulk modulus ±10 %",
            "stiction friction ±10 %",
        ]
        .iter()
        .map(|s| s.to_string())
        .collect();
        let low = [-4.4, 3.35, 2.56];
        let high = [6.0, -1.5, 2.98];
        let svg = bar_chart_svg("t", &labels, &low, &high, "ms").unwrap();
        let b = bars(&svg);
        // the legend's two swatches and six bars
        assert_eq!(b.len(), 8, "{b:?}");
        for (i, p) in b.iter().enumerate() {
            for q in &b[i + 1..] {
                let overlap = p.0 < q.2 && q.0 < p.2 && p.1 < q.3 && q.1 < p.3;
                assert!(!overlap, "bars {p:?} and {q:?} overlap");
            }
        }
        assert_has(&svg, &["2.56", "2.98", "-4.4", "6"]);
    }
}
