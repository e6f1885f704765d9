//! The report request: the optimize question (or the given design judged over its envelope,
//! `no_optimize`) with the design report a person reads (`advisor report`, `optimize --report`,
//! `advisor.report(...)`): its studies ([`crate::analysis`]) and the document
//! ([`crate::report::design`]) as the files a door writes: `index.html` (self-contained),
//! `report.md`, `report.json` (the same report as data) and its SVG figures.

use super::optimize::{OptimizeAnswer, OptimizeRequest};
use super::RequestError;
use crate::analysis::{self, control::ControlTable};
use crate::optimize::Evaluation;
use crate::problem::{Field, InputError};
use crate::progress::Observer;
use crate::report::design::{self, Report, ReportInput};
use crate::report::{html, markdown};
use crate::spelling::Spelling;

/// The design report of an optimize question.
#[derive(Debug, Clone, PartialEq)]
pub struct ReportRequest {
    /// The optimize question the report answers.
    pub optimize: OptimizeRequest,
    /// Report the problem's own design (every variable at its value) without optimising; the
    /// baseline is still found for comparison (default: false).
    pub no_optimize: bool,
}

impl ReportRequest {
    /// Optimise (or judge the given design) and build the report, its text worded in
    /// `spelling`.
    pub fn run<O: Observer<Evaluation> + Send>(
        &self,
        observer: &mut O,
        spelling: &dyn Spelling,
    ) -> Result<ReportAnswer, RequestError> {
        if self.optimize.shard.is_some() {
            return Err(InputError::bad(
                Field::option("shard"),
                "runs one shard of the Monte Carlo samples, and a report needs them all: run optimize with ⟨samples⟩ N and ⟨shard⟩ I/K per shard, then merge the parts for the statistics",
            )
            .into());
        }
        let answer = self.answer(observer)?;
        let report = report_of(&answer, spelling)?;
        Ok(ReportAnswer { answer, report })
    }

    /// The answer the report is built on: the optimisation, or (`no_optimize`) the problem's
    /// own design judged over the envelope (the envelope view of `advisor serve`). A judged
    /// design needs no free variable: its values are given, so all of them may be.
    pub(crate) fn answer<O: Observer<Evaluation> + Send>(
        &self,
        observer: &mut O,
    ) -> Result<OptimizeAnswer, RequestError> {
        let mut optimize = self.optimize.clone();
        if self.no_optimize {
            // Nothing is searched: the space only bounds the baseline's bisection on the
            // opening, which is the same whichever variables were given.
            optimize.given.clear();
            optimize.free = None;
        }
        let mut study = optimize.validate()?;
        study.robust.given = self.no_optimize;
        let mut answer = study.run(observer)?;
        answer.optimized = !self.no_optimize;
        Ok(answer)
    }
}

/// The design report of an answer, worded in `spelling`.
pub fn report_of(answer: &OptimizeAnswer, spelling: &dyn Spelling) -> Result<Report, RequestError> {
    let st = &answer.study;
    let r = &answer.result.result;
    let analysis = analysis::analyse(&st.problem, &answer.result)?;
    Ok(design::build(ReportInput {
        problem: &st.problem,
        pmax_pa: st.settings.pmax_pa,
        result: r,
        optimized: answer.optimized,
        spelling,
        analysis: &analysis,
        robust: &answer.result,
        identity: &st.identity,
        settings: &st.settings,
    })?)
}

/// The control-program table of an answer's design (switch-off lead over speeds and masses),
/// without the rest of the report.
pub fn control_table(answer: &OptimizeAnswer) -> Result<ControlTable, RequestError> {
    let (lightest_kg, heaviest_kg) = answer.study.envelope.masses.range();
    Ok(analysis::control_table(
        &answer.study.problem,
        &answer.result.result.best.design,
        &analysis::Duty {
            lightest_kg,
            heaviest_kg,
        },
    )?)
}

/// A control-program table as CSV and as JSON (the `--control FILE` of either kind).
pub fn control_texts(table: &ControlTable) -> (String, String) {
    (
        crate::report::control::to_csv(table),
        format!("{:#}\n", crate::report::control::to_json(table)),
    )
}

/// The answer of a report request.
#[derive(Debug, Clone)]
pub struct ReportAnswer {
    /// The optimize answer.
    pub answer: OptimizeAnswer,
    /// The design report.
    pub report: Report,
}

impl ReportAnswer {
    /// The report's files, name and text: `index.html`, `report.md`, `report.json` and the figures.
    pub fn files(&self) -> Vec<(String, String)> {
        files(&self.report)
    }
}

/// Whether a file of a report folder is one a report writes (`index.html`, `report.md`, the
/// `.svg` figures): the folder is replaced whole, so it may hold nothing else but the run's other
/// outputs written into it ([`crate::files::check_dir`]).
pub fn is_report_file(name: &str) -> bool {
    name == "index.html" || name == "report.md" || name == "report.json" || name.ends_with(".svg")
}

/// The files of a report: `index.html`, `report.md`, `report.json` and its SVG figures.
pub fn files(report: &Report) -> Vec<(String, String)> {
    let md = markdown::to_markdown(report);
    let mut out = vec![
        ("index.html".to_string(), html::to_html(report)),
        ("report.md".to_string(), md.text),
        (
            "report.json".to_string(),
            format!("{:#}\n", crate::report::json::to_json(report)),
        ),
    ];
    out.extend(md.files);
    out
}

impl serde::Serialize for ReportAnswer {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        self.answer.serialize(s)
    }
}

impl super::Answer for ReportAnswer {
    fn status(&self) -> super::ExitStatus {
        self.answer.status()
    }
}
