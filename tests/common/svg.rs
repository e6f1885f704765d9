//! What can be checked of a figure in its SVG text, shared by every figure test: the text boxes
//! (estimated from the font size and the string's length, as the plots' own layout estimates
//! them), the lines and dots, and the checks a reader's eye makes — no two texts overlapping,
//! every text inside the canvas, no line drawn through a text, one legend entry per drawn
//! series, a tick label on either side of a marked value.
#![allow(dead_code)]

/// Average advance of a sans-serif glyph, em (digits are 0.556 em, lower case a little less).
const GLYPH_EM: f64 = 0.55;
/// Entries of one legend lie within this many px of each other (a panel is taller).
const LEGEND_SPAN: f64 = 200.0;
/// Overlaps smaller than this (px) are the estimate's noise, not a defect.
const SLACK: f64 = 1.0;

/// A text element: its string, font size and estimated box on the canvas.
#[derive(Debug, Clone, PartialEq)]
pub struct TextBox {
    pub text: String,
    pub size: f64,
    pub fill: String,
    /// Left, top, right, bottom (px).
    pub b: [f64; 4],
    /// Drawn rotated (an axis label).
    pub rotated: bool,
}

/// A polyline: its stroke colour, width and points.
#[derive(Debug, Clone, PartialEq)]
pub struct Line {
    pub stroke: String,
    pub width: f64,
    pub points: Vec<(f64, f64)>,
}

impl Line {
    pub fn length(&self) -> f64 {
        self.points
            .windows(2)
            .map(|w| (w[1].0 - w[0].0).hypot(w[1].1 - w[0].1))
            .sum()
    }
}

/// A circle (a dot of a series, or a ring: its colour is then the stroke's).
#[derive(Debug, Clone, PartialEq)]
pub struct Dot {
    pub fill: String,
    pub c: (f64, f64),
}

/// A parsed figure.
#[derive(Debug, Clone)]
pub struct Svg {
    pub width: f64,
    pub height: f64,
    pub texts: Vec<TextBox>,
    pub lines: Vec<Line>,
    pub dots: Vec<Dot>,
}

fn attr<'a>(tag: &'a str, name: &str) -> Option<&'a str> {
    // the first attribute follows the tag's name, the others a space
    let first = format!("{name}=\"");
    let key = format!(" {first}");
    let at = if tag.starts_with(&first) {
        first.len()
    } else {
        tag.find(&key)? + key.len()
    };
    tag[at..].split('"').next()
}

fn num(tag: &str, name: &str) -> Option<f64> {
    attr(tag, name)?.trim_end_matches("px").parse().ok()
}

/// The elements `<tag ...>` of `svg`: their opening tags and the text up to the next `<`.
fn elements<'a>(svg: &'a str, tag: &str) -> Vec<(&'a str, &'a str)> {
    svg.split(&format!("<{tag} "))
        .skip(1)
        .map(|e| {
            let (open, rest) = e.split_once('>').unwrap_or((e, ""));
            (open, rest.split('<').next().unwrap_or(""))
        })
        .collect()
}

fn unescape(s: &str) -> String {
    s.trim()
        .replace("&lt;", "<")
        .replace("&gt;", ">")
        .replace("&quot;", "\"")
        .replace("&apos;", "'")
        .replace("&amp;", "&")
}

/// The box of a text drawn at `(x, y)` with plotters' anchors (text-anchor; dy 0.76em = top,
/// 0.5ex = centre, -0.5ex = bottom), rotated by `deg` about `(x, y)`.
fn text_box(x: f64, y: f64, w: f64, h: f64, anchor: &str, dy: &str, deg: f64) -> [f64; 4] {
    let x0 = match anchor {
        "middle" => -w / 2.0,
        "end" => -w,
        _ => 0.0,
    };
    let y0 = match dy {
        "0.76em" => 0.0,
        "-0.5ex" => -h,
        "0.5ex" => -h / 2.0,
        _ => -0.8 * h,
    };
    let (s, c) = deg.to_radians().sin_cos();
    let corners = [(x0, y0), (x0 + w, y0), (x0, y0 + h), (x0 + w, y0 + h)]
        .map(|(a, b)| (x + a * c - b * s, y + a * s + b * c));
    let xs = corners.map(|p| p.0);
    let ys = corners.map(|p| p.1);
    let min = |v: [f64; 4]| v.iter().copied().fold(f64::INFINITY, f64::min);
    let max = |v: [f64; 4]| v.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    [min(xs), min(ys), max(xs), max(ys)]
}

pub fn parse(svg: &str) -> Svg {
    let (root, _) = elements(svg, "svg")[0];
    let texts = elements(svg, "text")
        .into_iter()
        .filter_map(|(tag, body)| {
            let text = unescape(body);
            if text.is_empty() {
                return None;
            }
            let size = num(tag, "font-size")?;
            let w = text.chars().count() as f64 * size * GLYPH_EM;
            let deg = attr(tag, "transform")
                .and_then(|t| t.strip_prefix("rotate("))
                .and_then(|t| t.split(',').next())
                .and_then(|d| d.trim().parse::<f64>().ok())
                .unwrap_or(0.0);
            let b = text_box(
                num(tag, "x")?,
                num(tag, "y")?,
                w,
                size,
                attr(tag, "text-anchor").unwrap_or("start"),
                attr(tag, "dy").unwrap_or(""),
                deg,
            );
            Some(TextBox {
                text,
                size,
                fill: attr(tag, "fill").unwrap_or("").to_string(),
                b,
                rotated: deg != 0.0,
            })
        })
        .collect();
    let lines = elements(svg, "polyline")
        .into_iter()
        // an invisible piece (a legend sample's gap) is not drawn
        .filter(|(tag, _)| attr(tag, "opacity") != Some("0"))
        .map(|(tag, _)| Line {
            stroke: attr(tag, "stroke").unwrap_or("").to_string(),
            width: num(tag, "stroke-width").unwrap_or(1.0),
            points: attr(tag, "points")
                .unwrap_or("")
                .split_whitespace()
                .filter_map(|p| {
                    let (a, b) = p.split_once(',')?;
                    Some((a.parse().ok()?, b.parse().ok()?))
                })
                .collect(),
        })
        .collect();
    let dots = elements(svg, "circle")
        .into_iter()
        .filter_map(|(tag, _)| {
            // a ring (a dashed series' marker) is drawn in its stroke's colour
            let fill = match attr(tag, "fill")? {
                "none" => attr(tag, "stroke")?,
                f => f,
            };
            Some(Dot {
                fill: fill.to_string(),
                c: (num(tag, "cx")?, num(tag, "cy")?),
            })
        })
        .collect();
    Svg {
        width: num(root, "width").unwrap_or(0.0),
        height: num(root, "height").unwrap_or(0.0),
        texts,
        lines,
        dots,
    }
}

fn overlap(p: &[f64; 4], q: &[f64; 4]) -> bool {
    p[0] + SLACK < q[2] && q[0] + SLACK < p[2] && p[1] + SLACK < q[3] && q[1] + SLACK < p[3]
}

/// Does the segment `a`-`b` pass through the box `r` (Liang–Barsky)?
fn crosses(a: (f64, f64), b: (f64, f64), r: &[f64; 4]) -> bool {
    let r = [r[0] + SLACK, r[1] + SLACK, r[2] - SLACK, r[3] - SLACK];
    let (dx, dy) = (b.0 - a.0, b.1 - a.1);
    let (mut t0, mut t1) = (0.0f64, 1.0f64);
    for (p, q) in [
        (-dx, a.0 - r[0]),
        (dx, r[2] - a.0),
        (-dy, a.1 - r[1]),
        (dy, r[3] - a.1),
    ] {
        if p == 0.0 {
            if q < 0.0 {
                return false;
            }
        } else {
            let t = q / p;
            if p < 0.0 {
                t0 = t0.max(t);
            } else {
                t1 = t1.min(t);
            }
        }
    }
    t0 < t1
}

impl Svg {
    /// Every pair of texts whose boxes overlap.
    pub fn overlapping_texts(&self) -> Vec<(&TextBox, &TextBox)> {
        let mut out = Vec::new();
        for (i, p) in self.texts.iter().enumerate() {
            for q in &self.texts[i + 1..] {
                if overlap(&p.b, &q.b) {
                    out.push((p, q));
                }
            }
        }
        out
    }

    /// Every text that reaches outside the canvas.
    pub fn texts_outside(&self) -> Vec<&TextBox> {
        self.texts
            .iter()
            .filter(|t| t.b[0] < 0.0 || t.b[1] < 0.0 || t.b[2] > self.width || t.b[3] > self.height)
            .collect()
    }

    /// The texts a line of colour `stroke` passes through.
    pub fn texts_crossed_by(&self, stroke: &str) -> Vec<&TextBox> {
        self.texts
            .iter()
            .filter(|t| {
                self.lines
                    .iter()
                    .filter(|l| l.stroke == stroke)
                    .any(|l| l.points.windows(2).any(|w| crosses(w[0], w[1], &t.b)))
            })
            .collect()
    }

    pub fn text(&self, s: &str) -> Option<&TextBox> {
        self.texts.iter().find(|t| t.text == s)
    }

    /// The legend: each entry's text with its sample's colour and style (`"solid"`, `"dashed"`,
    /// `"dot"`), the sample being the short line or dot just left of the text (within 35 px,
    /// on its row).
    pub fn legend(&self) -> Vec<(String, String, &'static str)> {
        self.legend_at()
            .into_iter()
            .map(|(t, c, s, _)| (t, c, s))
            .collect()
    }

    /// [`Self::legend`] with each entry's y (px).
    fn legend_at(&self) -> Vec<(String, String, &'static str, f64)> {
        self.texts
            .iter()
            // a tick label is no legend entry
            .filter(|t| !t.rotated && t.text.parse::<f64>().is_err())
            .filter_map(|t| {
                let cy = (t.b[1] + t.b[3]) / 2.0;
                let near =
                    |(x, y): (f64, f64)| (y - cy).abs() <= 3.0 && x < t.b[0] && x >= t.b[0] - 35.0;
                let pieces: Vec<&Line> = self
                    .lines
                    .iter()
                    // a sample is drawn in the data's width (tick marks are thinner)
                    .filter(|l| l.width >= 2.0 && l.length() <= 22.0)
                    .filter(|l| l.points.iter().all(|&p| near(p)))
                    .collect();
                let dot = self.dots.iter().find(|d| near(d.c));
                let stroke = pieces.first().map(|l| l.stroke.clone());
                // dashed when the pieces leave gaps in the sample's span
                let xs = pieces.iter().flat_map(|l| l.points.iter().map(|p| p.0));
                let span =
                    xs.clone().fold(f64::NEG_INFINITY, f64::max) - xs.fold(f64::INFINITY, f64::min);
                let covered: f64 = pieces.iter().map(|l| l.length()).sum();
                match (stroke, dot) {
                    (Some(s), _) if covered < span - 1.5 => Some((t.text.clone(), s, "dashed", cy)),
                    (Some(s), _) => Some((t.text.clone(), s, "solid", cy)),
                    (None, Some(d)) => Some((t.text.clone(), d.fill.clone(), "dot", cy)),
                    _ => None,
                }
            })
            .collect()
    }

    /// Entries of one legend (within [`LEGEND_SPAN`] px of each other: another panel's legend
    /// is further) that share a colour and style: a reader cannot tell them apart. One label
    /// twice is one series in two panels' legends.
    pub fn ambiguous_legend(&self) -> Vec<(String, String)> {
        let l = self.legend_at();
        let mut out = Vec::new();
        for (i, a) in l.iter().enumerate() {
            for b in &l[i + 1..] {
                if a.0 != b.0 && (a.3 - b.3).abs() < LEGEND_SPAN && a.1 == b.1 && a.2 == b.2 {
                    out.push((a.0.clone(), b.0.clone()));
                }
            }
        }
        out
    }

    /// The colours of the data (lines longer than a legend sample, and dots off the legend)
    /// that no legend entry names.
    pub fn unlabelled_colours(&self, ignore: &[&str]) -> Vec<String> {
        let legend: Vec<String> = self.legend().into_iter().map(|e| e.1).collect();
        let mut drawn: Vec<String> = self
            .lines
            .iter()
            .filter(|l| l.length() > 30.0)
            .map(|l| l.stroke.clone())
            .chain(self.dots.iter().map(|d| d.fill.clone()))
            .filter(|c| !ignore.contains(&c.as_str()) && !legend.contains(c))
            .collect();
        drawn.sort();
        drawn.dedup();
        drawn
    }

    /// The numeric tick labels right of x = `x_px` and left of the plot at x (those of a left y
    /// axis, anchored at their right end), with their centre's y, px.
    pub fn y_ticks_left_of(&self, x_px: f64) -> Vec<(f64, f64)> {
        self.texts
            .iter()
            .filter(|t| !t.rotated && t.b[2] <= x_px && t.b[2] > x_px - 15.0)
            .filter_map(|t| Some((t.text.parse::<f64>().ok()?, (t.b[1] + t.b[3]) / 2.0)))
            .collect()
    }
}

impl Svg {
    /// The legends: their entries grouped by nearness (within [`LEGEND_SPAN`] px of the group's
    /// first), one group a panel's legend.
    pub fn legend_groups(&self) -> Vec<Vec<String>> {
        let mut groups: Vec<(f64, Vec<String>)> = Vec::new();
        let mut entries = self.legend_at();
        entries.sort_by(|a, b| a.3.total_cmp(&b.3));
        for (text, _, _, y) in entries {
            match groups.last_mut() {
                Some((y0, g)) if y - *y0 < LEGEND_SPAN && !g.contains(&text) => g.push(text),
                _ => groups.push((y, vec![text])),
            }
        }
        groups.into_iter().map(|g| g.1).collect()
    }

    /// The number labels of each axis: evenly spaced runs of three or more on one row (an x
    /// axis), or starting or ending at one x (a colour bar's, a y axis's): the labels of one
    /// key split where the gap to the next is far from the run's.
    pub fn number_label_sets(&self) -> Vec<Vec<String>> {
        let numbers: Vec<&TextBox> = self
            .texts
            .iter()
            .filter(|t| !t.rotated && t.text.parse::<f64>().is_ok())
            .collect();
        let centre_x = |t: &TextBox| (t.b[0] + t.b[2]) / 2.0;
        let centre_y = |t: &TextBox| (t.b[1] + t.b[3]) / 2.0;
        let mut sets: Vec<Vec<String>> = Vec::new();
        let mut add = |key: &dyn Fn(&TextBox) -> f64, along: &dyn Fn(&TextBox) -> f64| {
            let mut seen: Vec<(f64, Vec<&TextBox>)> = Vec::new();
            for t in &numbers {
                let k = key(t);
                match seen.iter_mut().find(|(x, _)| (x - k).abs() < 1.5) {
                    Some((_, v)) => v.push(t),
                    None => seen.push((k, vec![t])),
                }
            }
            for (_, mut group) in seen {
                group.sort_by(|a, b| along(a).total_cmp(&along(b)));
                let mut run: Vec<&TextBox> = Vec::new();
                for t in group {
                    let gap = |a: &TextBox, b: &TextBox| along(b) - along(a);
                    let splits = match run.as_slice() {
                        [.., a, b] => {
                            let (g0, g1) = (gap(a, b), gap(b, t));
                            g1 > 1.3 * g0 || g1 < g0 / 1.3
                        }
                        _ => false,
                    };
                    if splits {
                        if run.len() >= 3 {
                            sets.push(run.iter().map(|t| t.text.clone()).collect());
                        }
                        run = vec![run[run.len() - 1]];
                    }
                    run.push(t);
                }
                if run.len() >= 3 {
                    sets.push(run.iter().map(|t| t.text.clone()).collect());
                }
            }
        };
        add(&|t| centre_y(t), &|t| centre_x(t));
        add(&|t| t.b[2], &|t| centre_y(t));
        add(&|t| t.b[0], &|t| centre_y(t));
        sets
    }
}

/// The label rules of the report's figures: at most five entries in each legend, and every axis's
/// number labels in one format (the same decimals, no exponent).
pub fn assert_well_labelled(name: &str, s: &Svg) {
    for g in s.legend_groups() {
        assert!(
            g.len() <= 5,
            "{name}: a legend of {} entries: {g:?}",
            g.len()
        );
    }
    for set in s.number_label_sets() {
        let decimals = |t: &String| t.split_once('.').map_or(0, |(_, f)| f.len());
        let d0 = decimals(&set[0]);
        assert!(
            set.iter()
                .all(|t| decimals(t) == d0 && !t.contains(['e', 'E'])),
            "{name}: number labels of one axis in more than one format: {set:?}"
        );
    }
}

/// The checks every figure passes: no overlapping texts, every text inside the canvas.
pub fn assert_readable(name: &str, svg: &str) -> Svg {
    let s = parse(svg);
    assert!(s.width > 0.0 && s.height > 0.0, "{name}: no size");
    let o: Vec<String> = s
        .overlapping_texts()
        .iter()
        .map(|(a, b)| format!("{:?} {:?} / {:?} {:?}", a.text, a.b, b.text, b.b))
        .collect();
    assert!(o.is_empty(), "{name}: overlapping texts:\n{}", o.join("\n"));
    let out: Vec<String> = s
        .texts_outside()
        .iter()
        .map(|t| format!("{:?} {:?}", t.text, t.b))
        .collect();
    assert!(
        out.is_empty(),
        "{name}: texts outside the {}x{} canvas:\n{}",
        s.width,
        s.height,
        out.join("\n")
    );
    let amb = s.ambiguous_legend();
    assert!(
        amb.is_empty(),
        "{name}: legend entries drawn alike: {amb:?}"
    );
    s
}
