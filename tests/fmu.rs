//! `advisor fmu` through the real binary: the archive it writes, start values from the flags,
//! and the errors when the FMU's shared library is missing or wrong. (The FMU itself is
//! simulated by FMPy in fmu/check.sh, and its C API is tested in fmu/src/lib.rs.)

use assert_cmd::Command;
use std::io::Read;

fn advisor() -> Command {
    let mut c = Command::cargo_bin("advisor").unwrap();
    c.env_remove("ADVISOR_FMU_LIBRARY");
    c
}

#[test]
fn writes_an_fmu_with_start_values_from_the_flags() {
    let dir = tempfile::tempdir().unwrap();
    let lib = dir.path().join("libadvisor_fmu.so");
    std::fs::write(&lib, b"\x7fELF ... fmi3DoStep ...").unwrap();
    let out = dir.path().join("a.fmu");
    let assert = advisor()
        .args([
            "fmu",
            "--out",
            out.to_str().unwrap(),
            "--library",
            lib.to_str().unwrap(),
        ])
        .args(["--mass", "47kg", "--set", "response_time=30ms"])
        .assert()
        .success();
    let text = String::from_utf8(assert.get_output().stdout.clone()).unwrap();
    assert!(
        text.contains("FMI 3.0 Co-Simulation") && text.contains("m = 47 kg"),
        "{text}"
    );
    let mut z = zip::ZipArchive::new(std::fs::File::open(&out).unwrap()).unwrap();
    let mut xml = String::new();
    z.by_name("modelDescription.xml")
        .unwrap()
        .read_to_string(&mut xml)
        .unwrap();
    assert!(xml.contains(r#"name="mass" valueReference="121" causality="parameter" variability="fixed" start="4.7e1""#));
    assert!(xml.contains(r#"name="response_time" valueReference="124" causality="parameter" variability="tunable" start="3e-2""#));
    let (platform, ext) = advisor::fmu::host_platform();
    assert!(z
        .by_name(&format!("binaries/{platform}/advisor_fmu.{ext}"))
        .is_ok());
    assert!(z.by_name("resources/problem.toml").is_ok());
}

#[test]
fn the_fmu_names_the_problem_it_was_made_on() {
    let dir = tempfile::tempdir().unwrap();
    let lib = dir.path().join("libadvisor_fmu.so");
    std::fs::write(&lib, b"\x7fELF ... fmi3DoStep ...").unwrap();
    let press = dir.path().join("press.toml");
    std::fs::write(
        &press,
        "piston_diameter = \"63 mm\"\nrod_diameter = \"36 mm\"\nstroke = \"500 mm\"\npump_pressure = \"16 MPa\"\n",
    )
    .unwrap();
    let out = dir.path().join("a.fmu");
    let fp = advisor::Problem::from_toml(&std::fs::read_to_string(&press).unwrap(), "p")
        .unwrap()
        .fingerprint();
    let assert = advisor()
        .args(["fmu", "--out", out.to_str().unwrap(), "--library"])
        .arg(&lib)
        .arg("--problem")
        .arg(&press)
        .assert()
        .success();
    let text = String::from_utf8(assert.get_output().stdout.clone()).unwrap();
    assert!(text.contains(&format!("(fingerprint {fp})")), "{text}");
    let mut z = zip::ZipArchive::new(std::fs::File::open(&out).unwrap()).unwrap();
    let read = |z: &mut zip::ZipArchive<std::fs::File>, name: &str| {
        let mut s = String::new();
        z.by_name(name).unwrap().read_to_string(&mut s).unwrap();
        s
    };
    let xml = read(&mut z, "modelDescription.xml");
    assert!(
        xml.contains(&format!("(fingerprint {fp}): 4 parameters differ from the paper&apos;s: pump_pressure 16 MPa (paper 6.3 MPa)"))
            || xml.contains(&format!("(fingerprint {fp}): 4 parameters differ from the paper's: pump_pressure 16 MPa (paper 6.3 MPa)")),
        "{xml}"
    );
    let id: serde_json::Value =
        serde_json::from_str(&read(&mut z, "resources/problem.json")).unwrap();
    assert_eq!(id["fingerprint"], fp);
    assert_eq!(id["differs_from_paper"][3]["name"], "stroke");
    assert_eq!(id["differs_from_paper"][3]["value"], 0.5);
    assert_eq!(id["differs_from_paper"][3]["other"], 0.8);
}

#[test]
fn a_missing_or_wrong_library_is_a_usage_error() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("a.fmu");
    let missing = dir.path().join("nothing.so");
    advisor()
        .args([
            "fmu",
            "--out",
            out.to_str().unwrap(),
            "--library",
            missing.to_str().unwrap(),
        ])
        .assert()
        .code(2)
        .stderr(predicates::str::contains("nothing.so"));
    let wrong = dir.path().join("wrong.so");
    std::fs::write(&wrong, b"not a library").unwrap();
    advisor()
        .args([
            "fmu",
            "--out",
            out.to_str().unwrap(),
            "--library",
            wrong.to_str().unwrap(),
        ])
        .assert()
        .code(2)
        .stderr(predicates::str::contains(
            "not the advisor-fmu shared library",
        ));
    advisor()
        .args([
            "fmu",
            "--out",
            out.to_str().unwrap(),
            "--mass",
            "-3kg",
            "--library",
        ])
        .arg(wrong.to_str().unwrap())
        .assert()
        .code(2)
        .stderr(predicates::str::contains("mass"));
    assert!(!out.exists());
}
