//! JSON renderer of a [`Report`] (`report.json` beside `index.html` and `report.md`): the
//! title, the problem it was made on, the envelope in words, and every section's blocks as
//! data — texts, lists, tables as header and rows of the cells the other renderers print, and
//! each figure with the point its numbers belong to and the numbers it states (`values`, SI) —
//! so that a script reads the same report a person does, and can check a figure against the
//! table of the same point.

use super::design::{Block, Report};
use serde_json::{json, Map, Value};

/// The report as JSON.
pub(crate) fn to_json(report: &Report) -> Value {
    let sections: Vec<Value> = report
        .sections
        .iter()
        .enumerate()
        .map(|(i, sec)| {
            let blocks: Vec<Value> = sec
                .blocks
                .iter()
                .map(|b| match b {
                    Block::Text(t) => json!({"text": t}),
                    Block::List(items) => json!({"list": items}),
                    Block::Table(t) => json!({"table": {"header": t.header, "rows": t.rows}}),
                    Block::Figure(f) => {
                        let values: Map<String, Value> = f
                            .values
                            .iter()
                            .map(|(k, v)| (k.clone(), json!(v)))
                            .collect();
                        json!({"figure": {
                            "name": f.name,
                            "file": format!("{}.svg", f.name),
                            "caption": f.caption,
                            "point": f.point,
                            "values": values,
                        }})
                    }
                })
                .collect();
            json!({"number": i + 1, "heading": sec.heading, "blocks": blocks})
        })
        .collect();
    json!({
        "title": report.title,
        "problem": report.problem,
        "envelope": report.envelope,
        "sections": sections,
    })
}
