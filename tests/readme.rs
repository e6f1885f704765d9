//! The console blocks of the README and of the guide (`docs/*.md`) run against the real binary,
//! so that a number they show cannot go stale. Each `$ advisor ...` line of a block opened with
//! ```` ```console ```` is run by trycmd in a temporary directory holding copies of `problems/`
//! and `results/` (a command that writes a file writes it there, never into the repository);
//! its stdout and stderr must match the lines below it, where `[..]` matches the rest of a line
//! and `...` any number of lines (timings, sizes, parts of a long output left out on purpose).
//! The blocks of one page share that directory and run in the page's order, so a block may read
//! what an earlier one of the same page wrote.
//!
//! A block opened with ```` ```console long ```` takes more than a few seconds in the test
//! profile: it runs with the ignored tests (CI runs them). Every output is rewritten from the
//! binary by one command, `TRYCMD=overwrite cargo test --test all -- readme:: --include-ignored`
//! (trycmd keeps the wildcards that still match).

use std::fs;
use std::ops::Range;
use std::path::{Path, PathBuf};
use std::sync::Mutex;

/// A console block of a page: its lines between the fences (0-based line indices).
struct Block {
    inner: Range<usize>,
    long: bool,
}

/// The console blocks of a page. A fence opens a block when it is not inside one; ```` ```console ````
/// with the word `long` after it marks a long one.
fn console_blocks(lines: &[&str], page: &Path) -> Vec<Block> {
    let mut blocks = Vec::new();
    let mut open: Option<(usize, Option<bool>)> = None;
    for (i, line) in lines.iter().enumerate() {
        let line = line.trim_end();
        let Some(info) = line.strip_prefix("```") else {
            continue;
        };
        match open.take() {
            None => {
                let mut words = info.split_whitespace();
                let kind = (words.next() == Some("console")).then(|| words.any(|w| w == "long"));
                open = Some((i, kind));
            }
            Some((start, kind)) if info.is_empty() => {
                if let Some(long) = kind {
                    blocks.push(Block {
                        inner: start + 1..i,
                        long,
                    });
                }
            }
            Some(still_open) => open = Some(still_open),
        }
    }
    assert!(
        open.is_none(),
        "{}: a code block is not closed",
        page.display()
    );
    blocks
}

/// A console block's steps: each a command (its `$ ` line, `> ` continuations and `? ` status)
/// and the lines of output shown below it.
fn steps<'a>(inner: &[&'a str]) -> Vec<(Vec<&'a str>, Vec<&'a str>)> {
    let mut steps: Vec<(Vec<&str>, Vec<&str>)> = Vec::new();
    for &line in inner {
        match steps.last_mut() {
            Some((_, output))
                if !line.starts_with("$ ")
                    && (!output.is_empty()
                        || !(line.starts_with("> ") || line.starts_with("? "))) =>
            {
                output.push(line)
            }
            Some((command, _)) if !line.starts_with("$ ") => command.push(line),
            _ => steps.push((vec![line], Vec::new())),
        }
    }
    steps
}

/// trycmd (1.2) compares an output shown as `X` before the fence with the command's `X\n` and
/// finds them different; it matches when a blank line follows the output, and writes one there.
/// A page shows no such line: it is added for trycmd and taken off again after a rewrite.
fn with_trailing_blank(inner: &[&str], add: bool) -> String {
    let mut text = String::new();
    for (command, mut output) in steps(inner) {
        if !add && output.last() == Some(&"\n") {
            output.pop();
        }
        text.push_str(&command.concat());
        text.push_str(&output.concat());
        if add {
            text.push('\n');
        }
    }
    text
}

fn copy_dir(from: &Path, to: &Path) {
    fs::create_dir_all(to).unwrap();
    for entry in fs::read_dir(from).unwrap() {
        let entry = entry.unwrap();
        let target = to.join(entry.file_name());
        if entry.file_type().unwrap().is_dir() {
            copy_dir(&entry.path(), &target);
        } else {
            fs::copy(entry.path(), &target).unwrap();
        }
    }
}

/// Both tests rewrite the pages under TRYCMD=overwrite: one at a time.
static PAGE_WRITE: Mutex<()> = Mutex::new(());

/// The pages whose console blocks are tests: the README, then the guide's pages by name.
fn pages(root: &Path) -> Vec<PathBuf> {
    let mut docs: Vec<PathBuf> = fs::read_dir(root.join("docs"))
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|x| x == "md"))
        .collect();
    docs.sort();
    std::iter::once(root.join("README.md"))
        .chain(docs)
        .collect()
}

/// A page's case name: `README`, `docs-control`.
fn case_name(root: &Path, page: &Path) -> String {
    let rel = page.strip_prefix(root).unwrap().with_extension("");
    rel.to_str().unwrap().replace('/', "-")
}

fn run_blocks(long: bool) {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let dir = tempfile::tempdir().unwrap();
    // `advisor fmu` packs the FMU's shared library, which this test does not build: a stand-in
    // with the marks the command checks for (the block shows what the command prints).
    let library = dir.path().join("libadvisor_fmu.so");
    fs::write(&library, b"\x7fELF stand-in fmi3DoStep").unwrap();
    let mut cases = Vec::new();
    for page in pages(root) {
        let text = fs::read_to_string(&page).unwrap();
        let lines: Vec<&str> = text.split_inclusive('\n').collect();
        let chosen: Vec<Block> = console_blocks(&lines, &page)
            .into_iter()
            .filter(|b| b.long == long)
            .collect();
        if chosen.is_empty() {
            continue;
        }
        // trycmd runs a case `X.md` in the directory `X.in` beside it.
        let name = case_name(root, &page);
        let cwd = dir.path().join(format!("{name}.in"));
        for d in ["problems", "results"] {
            copy_dir(&root.join(d), &cwd.join(d));
        }
        let case = dir.path().join(format!("{name}.md"));
        let mut md = String::new();
        for b in &chosen {
            md.push_str("```console\n");
            md.push_str(&with_trailing_blank(&lines[b.inner.clone()], true));
            md.push_str("```\n\n");
        }
        fs::write(&case, &md).unwrap();
        cases.push((page, case));
    }
    assert!(!cases.is_empty(), "no page has such a console block");

    let run = trycmd::TestCases::new();
    run.register_bin("advisor", trycmd::cargo::cargo_bin!("advisor"))
        .env("ADVISOR_FMU_LIBRARY", library.to_str().unwrap());
    for (_, case) in &cases {
        run.case(case);
    }
    run.run();

    if std::env::var_os("TRYCMD").is_some_and(|m| m == "overwrite") {
        for (page, case) in &cases {
            splice_back(page, &fs::read_to_string(case).unwrap(), long);
        }
    }
}

/// Puts the blocks trycmd rewrote in the temporary file back in their places in the page.
fn splice_back(page: &Path, rewritten: &str, long: bool) {
    let _one_at_a_time = PAGE_WRITE.lock().unwrap_or_else(|e| e.into_inner());
    let text = fs::read_to_string(page).unwrap();
    let lines: Vec<&str> = text.split_inclusive('\n').collect();
    let new_lines: Vec<&str> = rewritten.split_inclusive('\n').collect();
    let new_blocks = console_blocks(&new_lines, page);
    let chosen: Vec<Block> = console_blocks(&lines, page)
        .into_iter()
        .filter(|b| b.long == long)
        .collect();
    assert_eq!(
        chosen.len(),
        new_blocks.len(),
        "{} changed during the run",
        page.display()
    );
    let mut out = String::new();
    let mut next = 0;
    for (old, new) in chosen.iter().zip(&new_blocks) {
        out.push_str(&lines[next..old.inner.start].concat());
        out.push_str(&with_trailing_blank(&new_lines[new.inner.clone()], false));
        next = old.inner.end;
    }
    out.push_str(&lines[next..].concat());
    fs::write(page, out).unwrap();
}

#[test]
fn console_blocks_match_the_binary() {
    run_blocks(false);
}

#[test]
#[ignore = "long: the console blocks marked long (control, the envelope optimisation, fit)"]
fn long_console_blocks_match_the_binary() {
    run_blocks(true);
}

#[test]
fn blocks_are_found_and_marked() {
    let md = "text\n```sh\n$ advisor x\n```\n```console\n$ advisor a\nout\n```\n\
              ```console long\n$ advisor b\n```\n```text\n```console\n```\n";
    let lines: Vec<&str> = md.split_inclusive('\n').collect();
    let blocks = console_blocks(&lines, Path::new("page.md"));
    let found: Vec<(Range<usize>, bool)> =
        blocks.iter().map(|b| (b.inner.clone(), b.long)).collect();
    // The sh block and the ```console line inside the text block are not console blocks.
    assert_eq!(found, vec![(5..7, false), (9..10, true)]);
}

#[test]
fn a_trailing_blank_line_is_added_for_trycmd_and_taken_off_again() {
    let inner = [
        "$ advisor a\n",
        "> --x\n",
        "out\n",
        "$ advisor b\n",
        "? 1\n",
        "$ advisor c\n",
        "...\n",
    ];
    let padded = with_trailing_blank(&inner, true);
    assert_eq!(
        padded,
        "$ advisor a\n> --x\nout\n\n$ advisor b\n? 1\n\n$ advisor c\n...\n\n"
    );
    let lines: Vec<&str> = padded.split_inclusive('\n').collect();
    assert_eq!(with_trailing_blank(&lines, false), inner.concat());
}
