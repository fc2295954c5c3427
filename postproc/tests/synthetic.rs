//! Post-processing of a synthetic result file that has every documented dataset (what the ring
//! model will write): known signals give known metrics, and every figure is drawn.

use hdf5::types::VarLenUnicode;
use softjet_postproc::metrics::{run_metrics, SwimSource, STANDARD_GRAVITY};
use softjet_postproc::{post, PostOptions, RunResult};
use std::f64::consts::{PI, TAU};
use std::path::{Path, PathBuf};

const DT: f64 = 0.01;
const END: f64 = 10.0;
/// Forward speed of the synthetic body, m/s.
const U: f64 = 0.04;
/// Half-sine thrust pulse: amplitude (N) and duration (s) in each 1 s cycle.
const PULSE: (f64, f64) = (0.03, 0.5);
/// Constant over-pressure thrust component, N.
const OVERPRESSURE: f64 = 1e-3;
/// Valve inflow amplitude and nozzle flow amplitude, m³/s.
const Q_VALVE: f64 = 3e-5;
const Q_NOZZLE: f64 = 1e-5;
/// Jet and motor power, W (energies grow linearly).
const P_JET: f64 = 2e-3;
const P_MOTOR: f64 = 1e-2;
const MASS: f64 = 0.55;
const N_CABLES: usize = 4;
const N_NODES: usize = 32;

fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("softjet-post-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

fn str_attr(loc: &hdf5::Location, name: &str, value: &str) {
    let v: VarLenUnicode = value.parse().unwrap();
    loc.new_attr::<VarLenUnicode>()
        .shape(())
        .create(name)
        .unwrap()
        .write_scalar(&v)
        .unwrap();
}

fn dataset(file: &hdf5::File, path: &str, shape: &[usize], data: &[f64], units: &str) {
    let (group, name) = path.rsplit_once('/').unwrap_or(("", path));
    let g = if group.is_empty() {
        file.group("/").unwrap()
    } else {
        file.group(group)
            .or_else(|_| file.create_group(group))
            .unwrap()
    };
    let ds = g
        .new_dataset::<f64>()
        .shape(shape.to_vec())
        .create(name)
        .unwrap();
    ds.write_raw(data).unwrap();
    str_attr(&ds, "units", units);
    str_attr(&ds, "description", "synthetic");
}

/// Writes a result with the full layout of docs/case-format.md; cycles of 1 s (w = 2π rad/s).
fn write_synthetic(dir: &Path) -> PathBuf {
    let path = dir.join("result.h5");
    let file = hdf5::File::create(&path).unwrap();
    for (k, v) in [
        ("case_name", "synthetic-ring"),
        ("model", "ring"),
        ("analysis", "swim"),
        ("status", "completed"),
        ("message", ""),
        ("softjet_version", "test"),
        ("git_commit", "test"),
        ("created_utc", "2026-01-01T00:00:00Z"),
    ] {
        str_attr(&file, k, v);
    }
    let case = file.create_group("case").unwrap();
    let resolved = format!(
        "[case]\nname = \"synthetic-ring\"\nmodel = \"ring\"\n\n[body]\nmass = {MASS}\n\n\
         [actuation]\nangular_velocity = {TAU}\npulsation_label_hz = 1.0\n\n\
         [nozzle]\nlength = 0.06\ndiameter = 0.02\n\n[fluid]\ndensity = 1000.0\n"
    );
    str_attr(&case, "toml", &resolved);
    str_attr(&case, "resolved_toml", &resolved);
    let summary = file.create_group("summary").unwrap();
    summary
        .new_attr::<f64>()
        .shape(())
        .create("mean_speed_m_per_s")
        .unwrap()
        .write_scalar(&U)
        .unwrap();

    let n = (END / DT).round() as usize + 1;
    let t: Vec<f64> = (0..n).map(|i| i as f64 * DT).collect();
    let map = |f: &dyn Fn(f64) -> f64| t.iter().map(|&t| f(t)).collect::<Vec<f64>>();
    let s = |t: f64| (TAU * t).sin();
    dataset(&file, "time", &[n], &t, "s");
    dataset(
        &file,
        "body/position",
        &[n],
        &map(&|t| U * t + 0.01 * s(t)),
        "m",
    );
    dataset(
        &file,
        "body/velocity",
        &[n],
        &map(&|t| U + 0.01 * TAU * (TAU * t).cos()),
        "m/s",
    );
    dataset(&file, "body/acceleration", &[n], &map(&|_| 0.0), "m/s^2");
    let pulse = |t: f64| {
        let phase = t.rem_euclid(1.0);
        if phase < PULSE.1 {
            PULSE.0 * (PI * phase / PULSE.1).sin()
        } else {
            0.0
        }
    };
    dataset(&file, "body/thrust", &[n], &map(&pulse), "N");
    dataset(
        &file,
        "body/overpressure_thrust",
        &[n],
        &map(&|_| OVERPRESSURE),
        "N",
    );
    dataset(&file, "body/drag", &[n], &map(&|_| 0.01), "N");
    let v_e = |t: f64| 0.5e-4 * (1.0 - (TAU * t).cos());
    dataset(&file, "chamber/expelled_volume", &[n], &map(&v_e), "m^3");
    dataset(
        &file,
        "chamber/volume",
        &[n],
        &map(&|t| 4.2e-4 - v_e(t)),
        "m^3",
    );
    dataset(&file, "chamber/pressure", &[n], &map(&|t| 2e3 * s(t)), "Pa");
    dataset(
        &file,
        "nozzle/flow_rate",
        &[n],
        &map(&|t| Q_NOZZLE * s(t)),
        "m^3/s",
    );
    dataset(
        &file,
        "nozzle/velocity",
        &[n],
        &map(&|t| Q_NOZZLE * s(t) / (0.25 * PI * 0.02 * 0.02)),
        "m/s",
    );
    let valve = |t: f64| Q_VALVE * (-s(t)).max(0.0);
    dataset(&file, "valve/flow_rate", &[n], &map(&valve), "m^3/s");
    dataset(
        &file,
        "valve/opening",
        &[n],
        &map(&|t| valve(t) / Q_VALVE),
        "1",
    );
    let mut tension = Vec::with_capacity(n * N_CABLES);
    let mut taut = Vec::with_capacity(n * N_CABLES);
    for &ti in &t {
        for j in 0..N_CABLES {
            let x = (j as f64 + 1.0) * s(ti).max(0.0);
            tension.push(x);
            taut.push(u8::from(s(ti) > 0.0));
        }
    }
    dataset(&file, "cables/tension", &[n, N_CABLES], &tension, "N");
    let g = file.group("cables").unwrap();
    let ds = g
        .new_dataset::<u8>()
        .shape([n, N_CABLES])
        .create("taut")
        .unwrap();
    ds.write_raw(&taut).unwrap();
    str_attr(&ds, "units", "1");
    dataset(
        &file,
        "cables/contraction",
        &[n],
        &map(&|t| 0.014 * (1.0 - (TAU * t).cos())),
        "m",
    );
    dataset(&file, "rod/angle", &[n], &map(&|t| TAU * t), "rad");
    dataset(&file, "rod/angular_velocity", &[n], &map(&|_| TAU), "rad/s");
    dataset(
        &file,
        "rod/torque",
        &[n],
        &map(&|t| 0.1 * s(t).abs()),
        "N m",
    );
    for (name, f) in [
        (
            "kinetic",
            Box::new(|t: f64| 1e-4 * s(t).powi(2)) as Box<dyn Fn(f64) -> f64>,
        ),
        ("elastic", Box::new(|t: f64| 2e-3 * s(t).powi(2))),
        ("dissipated", Box::new(|t: f64| 5e-3 * t)),
        ("jet", Box::new(|t: f64| P_JET * t)),
        ("motor_work", Box::new(|t: f64| P_MOTOR * t)),
    ] {
        dataset(&file, &format!("energy/{name}"), &[n], &map(&f), "J");
    }

    // Wall: a circle that forms four lobes and relaxes once per cycle.
    let radius = 0.0375;
    let outline = |t: f64| -> Vec<f64> {
        let depth = 0.2 * (PI * t).sin().powi(2);
        (0..N_NODES)
            .flat_map(|k| {
                let a = TAU * k as f64 / N_NODES as f64;
                let r = radius * (1.0 - depth * (0.5 + 0.5 * (4.0 * a).cos()));
                [r * a.cos(), r * a.sin()]
            })
            .collect()
    };
    let snapshots: Vec<f64> = (0..=40).map(|i| i as f64 * 0.25).collect();
    let m = snapshots.len();
    dataset(
        &file,
        "wall/reference_nodes",
        &[N_NODES, 2],
        &outline(0.0),
        "m",
    );
    dataset(&file, "wall/snapshot_time", &[m], &snapshots, "s");
    let nodes: Vec<f64> = snapshots.iter().flat_map(|&t| outline(t)).collect();
    dataset(&file, "wall/nodes", &[m, N_NODES, 2], &nodes, "m");
    path
}

fn close(a: f64, b: f64, rel: f64) -> bool {
    (a - b).abs() <= rel * b.abs()
}

#[test]
fn known_signals_give_known_metrics() {
    let dir = scratch("metrics");
    let path = write_synthetic(&dir);
    let r = RunResult::open(&dir).unwrap();
    assert_eq!(r.path, path);
    let m = run_metrics(&r).unwrap();
    // The summary holds the mean speed only: that one from it, the rest from the samples.
    assert_eq!(m.swim_source, SwimSource::Summary);
    assert!(close(m.period, 1.0, 1e-12), "{}", m.period);
    assert_eq!(m.cycles.len(), 10);
    assert_eq!(m.window_cycles, 5..10);
    assert!(close(m.swim.mean_speed, U, 1e-9), "{}", m.swim.mean_speed);
    for c in &m.cycles {
        assert!(close(c.mean_speed_m_per_s, U, 1e-9), "{c:?}");
        assert!(close(c.expelled_volume_m3, 1e-4, 1e-9), "{c:?}");
    }
    // Impulse of a half-sine pulse 2 A τ / π, and of the constant component F × 1 s.
    let thrust = m.impulse_per_cycle_n_s["thrust"];
    assert!(
        close(thrust, 2.0 * PULSE.0 * PULSE.1 / PI, 1e-3),
        "{thrust}"
    );
    let op = m.impulse_per_cycle_n_s["overpressure_thrust"];
    assert!(close(op, OVERPRESSURE, 1e-9), "{op}");
    assert!(close(m.impulse_per_cycle_n_s["drag"], 0.01, 1e-9));
    // Refill: ∫ max(−sin, 0) over a cycle is 1/π.
    let valve = m.refill_valve_per_cycle_m3.unwrap();
    let nozzle = m.refill_nozzle_per_cycle_m3.unwrap();
    assert!(close(valve, Q_VALVE / PI, 1e-3), "{valve}");
    assert!(close(nozzle, Q_NOZZLE / PI, 1e-3), "{nozzle}");
    // Slack (taut = 0) half of each cycle, to one sample.
    let slack = m.slack_fraction.unwrap();
    assert!((slack - 0.5).abs() <= DT + 1e-12, "{slack}");
    // Efficiency and cost of transport from the linear energies.
    let mean_thrust = 2.0 * PULSE.0 * PULSE.1 / PI;
    let eta = m.propulsive_efficiency.unwrap();
    assert!(close(eta, mean_thrust * U / P_JET, 1e-3), "{eta}");
    let cot = m.cost_of_transport.unwrap();
    assert!(
        close(cot, P_MOTOR / (MASS * STANDARD_GRAVITY * U), 1e-9),
        "{cot}"
    );
    let jet_cot = m.jet_cost_of_transport.unwrap();
    assert!(close(jet_cot, P_JET / (MASS * STANDARD_GRAVITY * U), 1e-9));
    assert!(close(m.input_power_w.unwrap(), P_MOTOR, 1e-9));
}

#[test]
fn every_figure_is_drawn_for_a_full_result() {
    let dir = scratch("figures");
    write_synthetic(&dir);
    let info = post(&dir, PostOptions { csv: true }).unwrap();
    assert!(
        info.notes.is_empty(),
        "nothing should be skipped: {:?}",
        info.notes
    );
    for (name, labels) in [
        (
            "motion",
            &["position x (m)", "velocity U (mm/s)", "time (s)"][..],
        ),
        (
            "thrust",
            &["force (mN)", "thrust from the exit over-pressure"],
        ),
        (
            "chamber",
            &["chamber volume (ml)", "chamber pressure (kPa)"],
        ),
        (
            "valve",
            &[
                "valve opening (1)",
                "refill flow (ml/s)",
                "through the valve",
            ],
        ),
        ("cables", &["cable tension (N)", "slack", "cable 4"]),
        (
            "rod",
            &["rod angle", "rod speed (rad/s)", "rod torque (mN m)"],
        ),
        ("energy", &["energy (J)", "work of the motor"]),
        (
            "events",
            &["a cable is slack", "valve open", "backflow into the nozzle"],
        ),
        ("filmstrip", &["y (mm)", "z (mm)", "undeformed"]),
    ] {
        let png = dir.join("figures").join(format!("{name}.png"));
        let svg = dir.join("figures").join(format!("{name}.svg"));
        let png_len = std::fs::metadata(&png).unwrap().len();
        assert!(png_len > 10_000, "{name}.png is {png_len} bytes");
        let text = std::fs::read_to_string(&svg).unwrap();
        assert!(text.len() > 5_000, "{name}.svg is {} bytes", text.len());
        for l in labels {
            assert!(text.contains(l), "{name}.svg lacks {l:?}");
        }
        // Legends in words, not dataset names.
        for dataset in ["overpressure_thrust", "motor_work", "column_reaction"] {
            assert!(
                !text.contains(dataset),
                "{name}.svg names the dataset {dataset}"
            );
        }
    }
    let report = std::fs::read_to_string(&info.report).unwrap();
    for name in ["motion", "valve", "energy", "filmstrip"] {
        assert!(report.contains(&format!("](figures/{name}.png)")), "{name}");
    }
    assert!(report.contains("propulsive efficiency"));
    let csv = std::fs::read_to_string(info.csv.unwrap()).unwrap();
    let header = csv.lines().next().unwrap();
    assert!(header.starts_with("time [s],"), "{header}");
    for col in [
        "body/velocity [m/s]",
        "cables/tension[3] [N]",
        "chamber/pressure [Pa]",
    ] {
        assert!(header.contains(col), "{col} not in {header}");
    }
    assert_eq!(csv.lines().count(), 1 + 1001);
}

#[test]
fn xdmf_sidecar_is_well_formed_and_matches_the_file() {
    let dir = scratch("xdmf");
    write_synthetic(&dir);
    let info = post(&dir, PostOptions::default()).unwrap();
    let xml = std::fs::read_to_string(info.xdmf.unwrap()).unwrap();
    let doc = roxmltree::Document::parse(&xml).expect("well-formed XML");
    let collection = doc
        .descendants()
        .find(|n| n.has_tag_name("Grid") && n.attribute("GridType") == Some("Collection"))
        .unwrap();
    assert_eq!(collection.attribute("CollectionType"), Some("Temporal"));
    let grids: Vec<_> = collection
        .children()
        .filter(|n| n.has_tag_name("Grid"))
        .collect();
    let file = hdf5::File::open(dir.join("result.h5")).unwrap();
    let times: Vec<f64> = file
        .dataset("wall/snapshot_time")
        .unwrap()
        .read_raw()
        .unwrap();
    let nodes_shape = file.dataset("wall/nodes").unwrap().shape();
    assert_eq!(grids.len(), times.len());
    let fields = hdf5::File::open(dir.join("wall-fields.h5")).unwrap();
    let all_nodes: Vec<f64> = file.dataset("wall/nodes").unwrap().read_raw().unwrap();
    for (i, g) in grids.iter().enumerate() {
        let time = g.children().find(|n| n.has_tag_name("Time")).unwrap();
        let tv: f64 = time.attribute("Value").unwrap().parse().unwrap();
        assert!((tv - times[i]).abs() < 1e-9);
        let topo = g.children().find(|n| n.has_tag_name("Topology")).unwrap();
        assert_eq!(topo.attribute("NodesPerElement"), Some("2"), "segments");
        assert_eq!(
            topo.attribute("NumberOfElements"),
            Some(format!("{N_NODES}").as_str()),
            "a closed outline: as many segments as nodes"
        );
        // Every data item references a whole dataset of wall-fields.h5 (meshio takes no
        // hyperslabs) whose shape is the Dimensions given; the connectivity is the one dataset.
        let items: Vec<_> = g
            .descendants()
            .filter(|n| n.has_tag_name("DataItem"))
            .collect();
        assert_eq!(items.len(), 5, "topology, geometry and three fields");
        for item in &items {
            assert_eq!(item.attribute("Format"), Some("HDF"));
            assert!(item.attribute("ItemType").is_none(), "no hyperslab");
            let (file_name, dataset) = item.text().unwrap().split_once(':').unwrap();
            assert_eq!(file_name, "wall-fields.h5");
            let shape = fields.dataset(dataset).unwrap().shape();
            let dims: Vec<usize> = item
                .attribute("Dimensions")
                .unwrap()
                .split_whitespace()
                .map(|x| x.parse().unwrap())
                .collect();
            assert_eq!(dims, shape, "{dataset}");
        }
        assert_eq!(items[0].text(), Some("wall-fields.h5:/connectivity"));
        let geometry = items[1].text().unwrap().split_once(':').unwrap().1;
        let nodes: Vec<f64> = fields.dataset(geometry).unwrap().read_raw().unwrap();
        let k = 2 * N_NODES;
        assert_eq!(nodes, all_nodes[i * k..(i + 1) * k], "snapshot {i}");
    }
    let segments: Vec<i64> = fields.dataset("connectivity").unwrap().read_raw().unwrap();
    assert_eq!(segments[..4], [0, 1, 1, 2]);
    assert_eq!(segments[2 * N_NODES - 1], 0, "closed");
    assert_eq!(nodes_shape, vec![times.len(), N_NODES, 2]);
    // Displacement of the undeformed snapshot is zero; the deepest lobe moves inwards.
    let radial: Vec<f64> = fields
        .dataset("radial_displacement")
        .unwrap()
        .read_raw()
        .unwrap();
    assert!(radial[..N_NODES].iter().all(|x| x.abs() < 1e-15));
    let min = radial.iter().copied().fold(f64::INFINITY, f64::min);
    assert!((min + 0.2 * 0.0375).abs() < 1e-9, "{min}");
}

#[test]
fn a_missing_result_is_named() {
    let e = RunResult::open(Path::new("no/such/run")).unwrap_err();
    assert!(e.to_string().contains("no/such/run"), "{e}");
    let dir = scratch("not-hdf5");
    std::fs::write(dir.join("result.h5"), "not an HDF5 file").unwrap();
    let e = RunResult::open(&dir).unwrap_err().to_string();
    assert!(e.contains("result.h5") && e.contains("cannot read"), "{e}");
}
