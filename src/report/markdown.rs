//! Markdown renderer of a [`Report`]: `report.md` text plus the figures as separate SVG files
//! (returned as name → content; the CLI writes them beside the Markdown).

use super::design::{Block, Report};

/// The Markdown text and the SVG files it links (`(file name, svg)`).
pub(crate) struct Markdown {
    pub text: String,
    pub files: Vec<(String, String)>,
}

/// Escape the characters that would break a table cell or start markup.
fn cell(s: &str) -> String {
    s.replace('|', "\\|").replace('\n', " ")
}

/// Render the report as Markdown.
pub(crate) fn to_markdown(report: &Report) -> Markdown {
    let mut s = format!("# {}\n\n", report.title);
    let mut files = Vec::new();
    for (i, sec) in report.sections.iter().enumerate() {
        s.push_str(&format!("## {}. {}\n\n", i + 1, sec.heading));
        for b in &sec.blocks {
            match b {
                Block::Text(t) => s.push_str(&format!("{t}\n\n")),
                Block::List(items) => {
                    for it in items {
                        s.push_str(&format!("- {it}\n"));
                    }
                    s.push('\n');
                }
                Block::Table(t) => {
                    let row = |cells: &[String]| {
                        format!(
                            "| {} |\n",
                            cells
                                .iter()
                                .map(|c| cell(c))
                                .collect::<Vec<_>>()
                                .join(" | ")
                        )
                    };
                    s.push_str(&row(&t.header));
                    s.push_str(&format!("|{}\n", "---|".repeat(t.header.len())));
                    for r in &t.rows {
                        s.push_str(&row(r));
                    }
                    s.push('\n');
                }
                Block::Figure(f) => {
                    let name = format!("{}.svg", f.name);
                    s.push_str(&format!("![{}]({name})\n\n*{}*\n\n", f.caption, f.caption));
                    files.push((name, f.svg.clone()));
                }
            }
        }
    }
    Markdown { text: s, files }
}
