//! The shell model from the command line: `cases/shell/` run on a coarse mesh (n = 1, two
//! thickness points: about a second each), the summary against the library's own sweep, the
//! result file's layout read back, the XDMF sidecar against the datasets it names, a failed
//! run, and the shell's bad input (exit 2 with the place and the key).

use std::path::{Path, PathBuf};

mod common;
use common::{repo, softjet, stderr};
use softjet_mesh::capsule::Sector;
use softjet_solver::analyses::shell_statics::{
    ShellCableModel, ShellCableSweep, ShellStaticParams,
};

fn scratch(name: &str) -> PathBuf {
    common::scratch_in("shell", name)
}

/// The overrides that make a bundled shell case coarse: 16 elements around, 2 points through
/// the thickness.
const COARSE: [&str; 4] = [
    "--set",
    "shell.refinement=1",
    "--set",
    "shell.thickness_points=2",
];

/// `softjet run CASE --json -o DIR` with `extra` arguments; (exit code, summary, stderr).
fn run(case: &Path, dir: &Path, extra: &[&str]) -> (Option<i32>, serde_json::Value, String) {
    let mut args = vec![
        "run",
        case.to_str().unwrap(),
        "-o",
        dir.to_str().unwrap(),
        "--json",
    ];
    args.extend_from_slice(extra);
    let out = softjet(&args);
    let err = stderr(&out);
    assert!(!err.contains("panicked"), "{err}");
    let summary = serde_json::from_slice(&out.stdout)
        .unwrap_or_else(|e| panic!("one JSON object on stdout ({e}): {err}"));
    (out.status.code(), summary, err)
}

fn str_attr(loc: &hdf5::Location, name: &str) -> String {
    loc.attr(name)
        .unwrap()
        .read_scalar::<hdf5::types::VarLenUnicode>()
        .unwrap()
        .to_string()
}

/// The static case at n = 1: its 28 mm volume and tension are the library's sweep's on the same
/// mesh to round-off, and the result file holds the mesh, every level's fields with units,
/// and `nodes = reference_nodes + displacement`.
#[test]
fn the_static_case_is_the_library_sweep_and_its_result_file_reads_back() {
    let dir = scratch("static");
    let (code, v, err) = run(&repo().join("cases/shell/static.toml"), &dir, &COARSE);
    assert_eq!(code, Some(0), "{err}");
    assert_eq!(v["status"], "completed");
    assert_eq!(
        (v["model"].as_str(), v["analysis"].as_str()),
        (Some("shell"), Some("static"))
    );
    assert_eq!(v["contraction_m"], 0.028);
    assert_eq!(v["levels_completed"], 14);

    // The library on the same mesh and levels (every 2 mm, as sweep_points = 14 gives).
    let mut params = ShellStaticParams::table_one(1, Sector::Quarter);
    params.thickness_points = 2;
    let model = ShellCableModel::try_new(&params).unwrap();
    let mut sweep = ShellCableSweep::new(&model);
    let mut point = None;
    for k in 1..=14 {
        point = Some(sweep.advance_to(0.028 * k as f64 / 14.0).unwrap());
    }
    let point = point.unwrap();
    let close = |cli: f64, lib: f64, what: &str| {
        println!(
            "{what}: CLI {cli:e}, library {lib:e}, difference {:e}",
            cli - lib
        );
        assert!(
            (cli - lib).abs() <= 1e-12 * lib.abs(),
            "{what}: CLI {cli:e} against the library's {lib:e}"
        );
    };
    let expelled = v["expelled_volume_m3"].as_f64().unwrap();
    close(expelled, point.expelled_volume, "expelled volume at 28 mm");
    close(
        v["reference_volume_m3"].as_f64().unwrap(),
        sweep.reference_volume(),
        "V(0)",
    );
    close(
        v["cable_tension_n"][0].as_f64().unwrap(),
        point.tensions[0],
        "tension at 28 mm",
    );
    assert_eq!(v["dofs"], model.n_unknowns());
    assert!(v["peak_cable_tension_n"].as_f64().unwrap() >= point.tensions[0]);
    // The physics at n = 1 (not a converged figure): a sizeable expulsion, a taut pull.
    assert!(expelled > 50e-6 && expelled < 300e-6, "{expelled:e}");

    let file = hdf5::File::open(dir.join("result.h5")).unwrap();
    assert_eq!(str_attr(&file, "status"), "completed");
    assert_eq!(str_attr(&file, "model"), "shell");
    let (n, e, levels) = (model.mesh.n_nodes(), model.mesh.n_elements(), 15);
    let shape = |path: &str| file.dataset(path).unwrap().shape();
    let units = |path: &str| str_attr(&file.dataset(path).unwrap(), "units");
    assert_eq!(shape("shell/reference_nodes"), [n, 3]);
    assert_eq!(shape("shell/connectivity"), [e, 4]);
    for (path, dims, unit) in [
        ("shell/nodes", vec![levels, n, 3], "m"),
        ("shell/displacement", vec![levels, n, 3], "m"),
        ("shell/director", vec![levels, n, 3], "1"),
        ("shell/thickness_stretch", vec![levels, e, 1], "1"),
        ("shell/contraction", vec![levels], "m"),
        ("shell/enclosed_volume", vec![levels], "m^3"),
        ("shell/expelled_volume", vec![levels], "m^3"),
        ("shell/cable_tension", vec![levels, 2], "N"),
        ("shell/cable_taut", vec![levels, 2], "1"),
        ("time", vec![levels], "s"),
    ] {
        assert_eq!(shape(path), dims, "{path}");
        assert_eq!(units(path), unit, "{path}");
    }
    let quads: Vec<i32> = file
        .dataset("shell/connectivity")
        .unwrap()
        .read_raw()
        .unwrap();
    let expected: Vec<i32> = model
        .mesh
        .quads
        .iter()
        .flatten()
        .map(|&i| i as i32)
        .collect();
    assert_eq!(quads, expected);
    let reference: Vec<f64> = file
        .dataset("shell/reference_nodes")
        .unwrap()
        .read_raw()
        .unwrap();
    let nodes: Vec<f64> = file.dataset("shell/nodes").unwrap().read_raw().unwrap();
    let u: Vec<f64> = file
        .dataset("shell/displacement")
        .unwrap()
        .read_raw()
        .unwrap();
    for k in 0..levels {
        for i in 0..3 * n {
            assert_eq!(nodes[k * 3 * n + i], reference[i] + u[k * 3 * n + i]);
        }
    }
    // Level 0 is the rest state; the last level's volume is the summary's.
    assert!(u[..3 * n].iter().all(|&x| x == 0.0));
    let volumes: Vec<f64> = file
        .dataset("shell/expelled_volume")
        .unwrap()
        .read_raw()
        .unwrap();
    assert_eq!(volumes[0], 0.0);
    assert_eq!(volumes[levels - 1], expelled);
    assert!(volumes.windows(2).all(|w| w[1] > w[0]), "{volumes:?}");
    let summary = file.group("summary").unwrap();
    let attr: f64 = summary
        .attr("expelled_volume_m3")
        .unwrap()
        .read_scalar()
        .unwrap();
    assert_eq!(attr, expelled);
    // summary.json next to it is the printed summary.
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap()).unwrap();
    assert_eq!(json["expelled_volume_m3"], v["expelled_volume_m3"]);
    check_xdmf(&dir.join("result.xdmf"), &file, levels);
}

/// The XDMF sidecar is well-formed XML (every tag closed in order), has one grid per level,
/// and every `file:/path` it names is a dataset of `file` with the dimensions it declares.
fn check_xdmf(path: &Path, file: &hdf5::File, levels: usize) {
    let text = std::fs::read_to_string(path).unwrap();
    assert!(text.starts_with("<?xml"));
    let mut open: Vec<String> = Vec::new();
    let mut rest = text.as_str();
    let mut grids = 0;
    while let Some(start) = rest.find('<') {
        let end = rest[start..].find('>').expect("every tag ends") + start;
        let tag = &rest[start + 1..end];
        let name: String = tag
            .trim_start_matches('/')
            .chars()
            .take_while(|c| c.is_alphanumeric())
            .collect();
        if tag.starts_with('?') || tag.ends_with('/') {
        } else if tag.starts_with('/') {
            assert_eq!(open.pop().as_deref(), Some(name.as_str()), "closing {tag}");
        } else {
            if tag.contains("GridType=\"Uniform\"") {
                grids += 1;
            }
            open.push(name);
        }
        rest = &rest[end + 1..];
    }
    assert!(open.is_empty(), "unclosed {open:?}");
    assert_eq!(grids, levels);
    let mut referenced = 0;
    for item in text.split("<DataItem ").skip(1) {
        let (attrs, body) = item.split_once('>').unwrap();
        let Some(reference) = body
            .split('<')
            .next()
            .and_then(|b| b.strip_prefix("result.h5:/"))
        else {
            continue;
        };
        let dims: Vec<usize> = attrs
            .split("Dimensions=\"")
            .nth(1)
            .unwrap()
            .split('"')
            .next()
            .unwrap()
            .split(' ')
            .map(|d| d.parse().unwrap())
            .collect();
        let ds = file
            .dataset(reference)
            .unwrap_or_else(|_| panic!("the sidecar names {reference}, which is not in the file"));
        assert_eq!(ds.shape(), dims, "{reference}");
        referenced += 1;
    }
    // Per level: connectivity, nodes, displacement, director, thickness stretch.
    assert_eq!(referenced, 5 * levels);
}

/// The compliance case at n = 1 (a quarter): positive compliance, inflation under internal
/// pressure, suction buckling bracketed below zero, and its levels in the file.
#[test]
fn the_compliance_case_finds_the_compliance_and_the_suction_buckling() {
    let dir = scratch("compliance");
    let mut args = COARSE.to_vec();
    args.extend(["--set", "shell.sector=\"quarter\""]);
    let (code, v, err) = run(&repo().join("cases/shell/compliance.toml"), &dir, &args);
    assert_eq!(code, Some(0), "{err}");
    assert_eq!(v["status"], "completed", "{}", v["message"]);
    let compliance = v["compliance_m3_per_pa"].as_f64().unwrap();
    let p_cr = v["buckling_pressure_pa"].as_f64().unwrap();
    let bracket: Vec<f64> = serde_json::from_value(v["buckling_bracket_pa"].clone()).unwrap();
    let inflated = v["volume_change_at_max_pressure_m3"].as_f64().unwrap();
    println!("n = 1 quarter: dV/dp = {compliance:.4e} m³/Pa, p_cr = {p_cr:.2} Pa, ΔV(300 Pa) = {inflated:.3e} m³");
    assert!(compliance > 1e-8 && compliance < 1e-6, "{compliance:e}");
    assert!(p_cr < 0.0 && bracket[0] > bracket[1] && bracket[0] - bracket[1] <= 1e-3 * -p_cr);
    // The path under 300 Pa is near the secant: within a factor 1.5 of the linear change.
    assert!(inflated > 300.0 * compliance && inflated < 1.5 * 300.0 * compliance);
    assert!(v["volume_change_at_buckling_m3"].as_f64().unwrap() < 0.0);
    let file = hdf5::File::open(dir.join("result.h5")).unwrap();
    let pressure: Vec<f64> = file.dataset("shell/pressure").unwrap().read_raw().unwrap();
    let stable: Vec<u8> = file.dataset("shell/stable").unwrap().read_raw().unwrap();
    assert_eq!(
        &pressure[..7],
        &[0.0, 50.0, 100.0, 150.0, 200.0, 250.0, 300.0]
    );
    assert_eq!(pressure[pressure.len() - 1], bracket[0]);
    assert!(stable.iter().all(|&s| s == 1));
    assert!(dir.join("result.xdmf").is_file());
}

/// A run that fails keeps its levels so far in `result.failed.h5` (and its sidecar), says
/// `failed` with the reason, and exits 3.
#[test]
fn a_failed_shell_run_keeps_its_levels_and_says_so() {
    let dir = scratch("failed");
    let mut args = COARSE.to_vec();
    // One point through the thickness: no bending stiffness, the wall cannot carry the cables.
    args[3] = "shell.thickness_points=1";
    let (code, v, err) = run(&repo().join("cases/shell/static.toml"), &dir, &args);
    assert_eq!(code, Some(3), "{err}");
    assert_eq!(v["status"], "failed");
    let message = v["message"].as_str().unwrap();
    assert!(message.contains("sweep failed at level"), "{message}");
    assert!(!dir.join("result.h5").exists());
    let file = hdf5::File::open(dir.join("result.failed.h5")).unwrap();
    assert_eq!(str_attr(&file, "status"), "failed");
    let levels = file.dataset("shell/contraction").unwrap().shape()[0];
    assert!(levels >= 1, "the rest level at least");
    assert_eq!(file.dataset("shell/nodes").unwrap().shape()[0], levels);
    check_xdmf_named(&dir.join("result.failed.xdmf"), "result.failed.h5");
}

fn check_xdmf_named(path: &Path, h5: &str) {
    let text = std::fs::read_to_string(path).unwrap();
    assert!(text.contains(&format!(">{h5}:/shell/connectivity<")) || !text.contains("Uniform"));
}

/// `cases/shell/static.toml` with `edit` applied, refused by `check` and `run` with exit 2 and
/// every needle in the message; nothing written.
fn refused(name: &str, edit: impl Fn(String) -> String, needles: &[&str]) {
    let dir = scratch(name);
    let text = std::fs::read_to_string(repo().join("cases/shell/static.toml")).unwrap();
    let edited = edit(text.clone());
    assert_ne!(edited, text, "{name}: the edit must change the case");
    let path = dir.join("case.toml");
    std::fs::write(&path, edited).unwrap();
    for command in ["check", "run"] {
        let out = std::process::Command::new(env!("CARGO_BIN_EXE_softjet"))
            .current_dir(&dir)
            .args([command, "case.toml"])
            .output()
            .unwrap();
        let err = stderr(&out);
        assert_eq!(out.status.code(), Some(2), "{name} ({command}): {err}");
        for needle in needles {
            assert!(
                err.contains(needle),
                "{name} ({command}): {needle:?} not in:\n{err}"
            );
        }
        assert!(!err.contains("panicked"), "{err}");
    }
    assert_eq!(
        std::fs::read_dir(&dir).unwrap().count(),
        1,
        "{name}: wrote something"
    );
}

#[test]
fn a_non_positive_thickness_is_refused_at_its_key() {
    refused(
        "thickness",
        |t| t.replace("thickness = 0.005\n", "thickness = -0.005\n"),
        &[
            "error: wall.thickness: must be positive and finite (got -0.005 m)",
            "  --> case.toml:14:13",
            "14 | thickness = -0.005",
        ],
    );
}

#[test]
fn a_cable_section_off_the_cylinder_is_refused_at_its_key() {
    refused(
        "section",
        |t| t.replace("cable_section_x = 0.0 ", "cable_section_x = 0.08"),
        &[
            "error: shell.cable_section_x: the cable cross-section at x = 0.08 m lies off the \
             mesh's cylinder part",
            "  --> case.toml:25:19",
        ],
    );
}

#[test]
fn cables_that_are_not_nodes_of_the_section_are_refused() {
    // 16 elements around: 12 cables are no nodes of the section.
    refused(
        "cables",
        |t| {
            t.replace("cables = 4\n", "cables = 12\n")
                .replace("refinement = 4 ", "refinement = 1 ")
        },
        &[
            "error: wall.cables: capsule: cable",
            "use a cable count that divides 16",
        ],
    );
}

#[test]
fn a_generated_mesh_that_fails_the_quality_check_is_refused() {
    // A body barely longer than its diameter leaves a 0.5 mm cylinder: its elements are 15
    // times longer around than along the axis, outside the element-quality bounds.
    refused(
        "quality",
        |t| t.replace("[wall]\n", "[body]\nlength = 0.0805\n\n[wall]\n"),
        &[
            "error: shell.refinement: the generated capsule mesh fails the element-quality \
             check (mesh quality: element 0: aspect ratio = 14.7",
            "  --> case.toml:26:14",
        ],
    );
}

#[test]
fn an_unknown_shell_key_is_named_with_a_suggestion() {
    refused(
        "unknown",
        |t| t.replace("[shell]\n", "[shell]\nrefinment = 3\n"),
        &[
            "error: shell.refinment: unknown key `refinment` in [shell]",
            "  --> case.toml:23:1",
            "did you mean `refinement`?",
        ],
    );
}
