//! The release profile against the dependency tree. `[profile.release.package."*"]` builds
//! every dependency at opt-level 0 (most of the build, flag parsing, files and the server's I/O,
//! is none of the run time); the crates the hot paths run on (the kernel, the searches, the
//! sweeps, the surrogates' QP, the figures of the report and of the explorer's view) are listed
//! back at opt-level 3. What stays unoptimised is named once, in
//! `[workspace.metadata.release-unoptimised]`: each root with the reason and what it costs.
//! Every other crate `cargo tree` reaches from the advisor package (outside those subtrees) must be
//! in the optimised list, so a dependency added on a hot path fails here instead of running
//! silently unoptimised; a listed crate that is no longer in the tree fails too.

use std::collections::{BTreeMap, BTreeSet};
use std::process::Command;

/// The workspace's manifest.
fn manifest() -> toml::Table {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/Cargo.toml");
    std::fs::read_to_string(path)
        .expect("the workspace manifest")
        .parse()
        .expect("the manifest parses")
}

/// The crates `[profile.release.package.NAME]` builds at opt-level 2 or more.
fn optimised(m: &toml::Table) -> BTreeSet<String> {
    let packages = m["profile"]["release"]["package"]
        .as_table()
        .expect("[profile.release.package]");
    packages
        .iter()
        .filter(|(name, t)| {
            *name != "*"
                && t.get("opt-level")
                    .and_then(toml::Value::as_integer)
                    .is_some_and(|l| l >= 2)
        })
        .map(|(name, _)| name.clone())
        .collect()
}

/// The roots left unoptimised, each with its reason and cost.
fn unoptimised(m: &toml::Table) -> BTreeMap<String, String> {
    m["workspace"]["metadata"]["release-unoptimised"]
        .as_table()
        .expect("[workspace.metadata.release-unoptimised]")
        .iter()
        .map(|(k, v)| (k.clone(), v.as_str().unwrap_or_default().to_string()))
        .collect()
}

/// The crates of `cargo tree --prefix depth --no-dedupe` output: every crate (`all`) and those
/// outside the subtrees of the `cold` roots (`hot`), without the workspace's own members (a
/// member's line names its path: `1advisor-kernel v0.1.0 (/…/kernel)`).
fn crates(tree: &str, cold: &BTreeSet<&str>) -> (BTreeSet<String>, BTreeSet<String>) {
    let (mut all, mut hot) = (BTreeSet::new(), BTreeSet::new());
    // The depth of the cold root whose subtree the walk is in.
    let mut under: Option<usize> = None;
    for line in tree.lines().filter(|l| !l.trim().is_empty()) {
        let digits = line.chars().take_while(char::is_ascii_digit).count();
        let depth: usize = line[..digits].parse().expect("a depth prefix");
        let name = line[digits..].split_whitespace().next().unwrap_or_default();
        if under.is_some_and(|d| depth <= d) {
            under = None;
        }
        if line.contains(" (/") {
            continue;
        }
        all.insert(name.to_string());
        if under.is_none() && cold.contains(name) {
            under = Some(depth);
        }
        if under.is_none() {
            hot.insert(name.to_string());
        }
    }
    (all, hot)
}

/// `cargo tree` of the advisor package: its normal dependencies with the default features,
/// without proc macros (they run in the build, not in a command), every path spelled out.
fn cargo_tree() -> String {
    let cargo = std::env::var("CARGO").unwrap_or_else(|_| "cargo".into());
    let out = Command::new(cargo)
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .args([
            "tree",
            "--offline",
            "--locked",
            "-p",
            "advisor",
            "-e",
            "normal,no-proc-macro",
            "--prefix",
            "depth",
            "--no-dedupe",
        ])
        .output()
        .expect("cargo tree runs");
    assert!(
        out.status.success(),
        "cargo tree: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8_lossy(&out.stdout).into_owned()
}

/// What is wrong with the profile: a hot crate not optimised, a listed crate no longer in the
/// tree, an unoptimised root without its reason.
fn check(
    hot: &BTreeSet<String>,
    all: &BTreeSet<String>,
    optimised: &BTreeSet<String>,
    unoptimised: &BTreeMap<String, String>,
) -> Vec<String> {
    let mut problems = Vec::new();
    for c in hot.difference(optimised) {
        problems.push(format!(
            "{c} runs on a hot path but is built at opt-level 0: add [profile.release.package.{c}] opt-level = 3, or name its root in [workspace.metadata.release-unoptimised] with the reason and what it costs"
        ));
    }
    for c in optimised.difference(all) {
        problems.push(format!(
            "[profile.release.package.{c}]: no such crate in the tree any more"
        ));
    }
    for (c, why) in unoptimised {
        if !all.contains(c) {
            problems.push(format!(
                "release-unoptimised.{c}: no such crate in the tree any more"
            ));
        }
        if why.trim().is_empty() {
            problems.push(format!(
                "release-unoptimised.{c}: say why and what it costs"
            ));
        }
    }
    problems
}

#[test]
fn every_crate_on_a_hot_path_is_optimised_in_release() {
    let m = manifest();
    let unopt = unoptimised(&m);
    let cold: BTreeSet<&str> = unopt.keys().map(String::as_str).collect();
    let (all, hot) = crates(&cargo_tree(), &cold);
    let problems = check(&hot, &all, &optimised(&m), &unopt);
    assert!(problems.is_empty(), "{}", problems.join("\n"));
}

#[test]
fn a_hot_crate_off_the_list_or_a_stale_entry_fails() {
    let set = |xs: &[&str]| xs.iter().map(|s| s.to_string()).collect::<BTreeSet<_>>();
    let all = set(&["clap", "clap_builder", "nalgebra", "rayon", "rayon-core"]);
    let hot = set(&["nalgebra", "rayon", "rayon-core"]);
    let cold: BTreeMap<String, String> =
        [("clap".to_string(), "flags, parsed once".to_string())].into();
    assert!(check(
        &hot,
        &all,
        &set(&["nalgebra", "rayon", "rayon-core"]),
        &cold
    )
    .is_empty());
    let p = check(&hot, &all, &set(&["nalgebra", "rayon"]), &cold);
    assert_eq!(p.len(), 1, "{p:?}");
    assert!(p[0].starts_with("rayon-core runs on a hot path"), "{p:?}");
    let p = check(
        &hot,
        &all,
        &set(&["nalgebra", "rayon", "rayon-core", "gone"]),
        &cold,
    );
    assert_eq!(
        p,
        ["[profile.release.package.gone]: no such crate in the tree any more"]
    );
    let silent: BTreeMap<String, String> = [("clap".to_string(), " ".to_string())].into();
    let p = check(
        &hot,
        &all,
        &set(&["nalgebra", "rayon", "rayon-core"]),
        &silent,
    );
    assert_eq!(p, ["release-unoptimised.clap: say why and what it costs"]);
}

#[test]
fn the_tree_walk_skips_the_cold_subtrees_and_the_workspace_members() {
    let out = "0advisor v0.1.0 (/work/x)\n1advisor-kernel v0.1.0 (/work/x/kernel)\n2nalgebra v0.34.2\n3num-traits v0.2.19\n1clap v4.6.10\n2clap_builder v4.6.0\n3anstyle v1.0.13\n1rayon v1.12.0\n\n";
    let cold: BTreeSet<&str> = ["clap"].into();
    let (all, hot) = crates(out, &cold);
    let v = |s: BTreeSet<String>| s.into_iter().collect::<Vec<_>>();
    assert_eq!(v(hot), ["nalgebra", "num-traits", "rayon"]);
    assert_eq!(
        v(all),
        [
            "anstyle",
            "clap",
            "clap_builder",
            "nalgebra",
            "num-traits",
            "rayon"
        ]
    );
}
