//! HTML renderer of a [`Report`]: one self-contained page — inline CSS, the figures as inline
//! SVG, no scripts, no links to files or networks — that opens offline in any browser.

use super::design::{Block, Report};

/// Escape text for HTML content and attribute values.
pub(crate) fn escape(s: &str) -> String {
    let mut o = String::with_capacity(s.len());
    for c in s.chars() {
        match c {
            '&' => o.push_str("&amp;"),
            '<' => o.push_str("&lt;"),
            '>' => o.push_str("&gt;"),
            '"' => o.push_str("&quot;"),
            '\'' => o.push_str("&#39;"),
            _ => o.push(c),
        }
    }
    o
}

/// An SVG document ready to inline in HTML5: no XML declaration, no namespace URL (HTML5
/// parsers put `<svg>` in the SVG namespace without one), scalable through its viewBox.
pub(crate) fn inline_svg(svg: &str) -> String {
    let s = svg.trim_start();
    let s = match s.strip_prefix("<?xml") {
        Some(rest) => rest.split_once("?>").map_or(rest, |(_, r)| r).trim_start(),
        None => s,
    };
    s.replacen(" xmlns=\"http://www.w3.org/2000/svg\"", "", 1)
        .replace(" xmlns:xlink=\"http://www.w3.org/1999/xlink\"", "")
}

const CSS: &str = "body{font-family:system-ui,-apple-system,'Segoe UI',sans-serif;max-width:1100px;margin:1.5em auto;padding:0 1em;color:#1e1e1e;line-height:1.45}\
h1{font-size:1.6em;border-bottom:2px solid #1f77b4;padding-bottom:.2em}\
h2{font-size:1.25em;margin-top:2em;border-bottom:1px solid #ccc;padding-bottom:.15em}\
table{border-collapse:collapse;margin:.8em 0;font-size:.92em}\
th,td{border:1px solid #ccc;padding:.25em .6em;text-align:left;vertical-align:top}\
th{background:#f0f4f8}tr:nth-child(even) td{background:#fafafa}\
figure{margin:1em 0}figcaption{font-size:.9em;color:#444;margin-top:.3em}\
svg{max-width:100%;height:auto;display:block}\
nav ol{columns:2}li{margin:.15em 0}\
@media print{h2{page-break-before:auto}figure{page-break-inside:avoid}}";

/// Anchor id of section `i`.
fn anchor(i: usize) -> String {
    format!("s{}", i + 1)
}

/// Render the report as one HTML page.
pub(crate) fn to_html(report: &Report) -> String {
    let mut s = String::new();
    s.push_str("<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n");
    s.push_str("<meta name=\"viewport\" content=\"width=device-width, initial-scale=1\">\n");
    s.push_str(&format!("<title>{}</title>\n", escape(&report.title)));
    s.push_str(&format!("<style>{CSS}</style>\n</head>\n<body>\n"));
    s.push_str(&format!("<h1>{}</h1>\n<nav><ol>\n", escape(&report.title)));
    for (i, sec) in report.sections.iter().enumerate() {
        s.push_str(&format!(
            "<li><a href=\"#{}\">{}</a></li>\n",
            anchor(i),
            escape(&sec.heading)
        ));
    }
    s.push_str("</ol></nav>\n");
    for (i, sec) in report.sections.iter().enumerate() {
        s.push_str(&format!(
            "<section id=\"{}\">\n<h2>{}. {}</h2>\n",
            anchor(i),
            i + 1,
            escape(&sec.heading)
        ));
        for b in &sec.blocks {
            match b {
                Block::Text(t) => s.push_str(&format!("<p>{}</p>\n", escape(t))),
                Block::List(items) => {
                    s.push_str("<ul>\n");
                    for it in items {
                        s.push_str(&format!("<li>{}</li>\n", escape(it)));
                    }
                    s.push_str("</ul>\n");
                }
                Block::Table(t) => {
                    s.push_str("<table>\n<thead><tr>");
                    for h in &t.header {
                        s.push_str(&format!("<th>{}</th>", escape(h)));
                    }
                    s.push_str("</tr></thead>\n<tbody>\n");
                    for r in &t.rows {
                        s.push_str("<tr>");
                        for c in r {
                            s.push_str(&format!("<td>{}</td>", escape(c)));
                        }
                        s.push_str("</tr>\n");
                    }
                    s.push_str("</tbody>\n</table>\n");
                }
                Block::Figure(f) => {
                    s.push_str("<figure>\n");
                    s.push_str(&inline_svg(&f.svg));
                    s.push_str(&format!(
                        "\n<figcaption>{}</figcaption>\n</figure>\n",
                        escape(&f.caption)
                    ));
                }
            }
        }
        s.push_str("</section>\n");
    }
    s.push_str("</body>\n</html>\n");
    s
}
