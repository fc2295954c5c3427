//! The figures of docs/physics.md that are drawn rather than run: the frames and signs, the
//! ring and its cables, the body's control volume, the valve law and the ring's compliance
//! (pressure against volume up to buckling).
//! `cargo run -p softjet-postproc --example docs_figures -- DIR` writes them into DIR
//! (scripts/gallery calls it; a few seconds in a debug build).

use softjet_postproc::plot::{self, Line, Mark, Panel, StackedFigure};
use softjet_postproc::sketch::{Anchor, Item, Sketch};
use softjet_solver::analyses::modal::{buckling_pressure, is_stable, BucklingParams};
use softjet_solver::analyses::{contraction_sweep, solve_static, StaticLoads, StaticParams};
use softjet_solver::case;
use softjet_solver::common::WaterParams;
use softjet_solver::fluid::valve::{Valve, ValveParams};
use std::f64::consts::PI;
use std::path::{Path, PathBuf};

fn path(points: Vec<[f64; 2]>, color: usize, width: f64, dashed: bool, closed: bool) -> Item {
    Item::Path {
        points,
        color,
        width,
        dashed,
        closed,
    }
}

fn text(at: [f64; 2], text: &str, anchor: Anchor, color: usize) -> Item {
    Item::Label {
        at,
        text: text.into(),
        anchor,
        color,
    }
}

fn arrow(from: [f64; 2], to: [f64; 2], color: usize) -> Item {
    Item::Arrow { from, to, color }
}

/// The robot's side outline (mm): a 210 mm body of radius 40 with a round nose at +x and a
/// tapered tail holding the nozzle at −x.
fn body_outline() -> Vec<[f64; 2]> {
    let mut top = vec![[-95.0, 22.0], [-80.0, 40.0]];
    for k in 0..=12 {
        let a = PI / 2.0 * (1.0 - k as f64 / 12.0);
        top.push([65.0 + 40.0 * a.cos(), 40.0 * a.sin()]);
    }
    let mut out = top.clone();
    out.extend(top.iter().rev().map(|p| [p[0], -p[1]]));
    out
}

fn frames_and_signs() -> Sketch {
    let mut items = vec![
        Item::Fill {
            points: body_outline(),
            rgb: (0, 114, 178),
            opacity: 0.12,
        },
        path(body_outline(), 1, 3.0, false, true),
        // Nozzle at the tail.
        path(
            vec![
                [-95.0, 15.0],
                [-120.0, 15.0],
                [-120.0, -15.0],
                [-95.0, -15.0],
            ],
            0,
            3.0,
            false,
            false,
        ),
        // The cable plane.
        path(vec![[0.0, -48.0], [0.0, 48.0]], 2, 2.0, true, false),
        text(
            [4.0, 50.0],
            "cable plane: the (y, z) section",
            Anchor::Left,
            2,
        ),
        // Swimming direction and forces, all positive along +x.
        arrow([-30.0, 62.0], [50.0, 62.0], 0),
        text(
            [54.0, 62.0],
            "U > 0: the body swims along +x",
            Anchor::Left,
            0,
        ),
        arrow([-125.0, 0.0], [-175.0, 0.0], 1),
        text([-150.0, 26.0], "jet: Q_n > 0 out", Anchor::Centre, 1),
        arrow([-40.0, 90.0], [-40.0, 44.0], 3),
        text([-36.0, 86.0], "valve: Q_v > 0 in", Anchor::Left, 3),
        arrow([-30.0, -62.0], [40.0, -62.0], 2),
        text([44.0, -62.0], "thrust > 0 pushes along +x", Anchor::Left, 2),
        arrow([40.0, -84.0], [-30.0, -84.0], 4),
        text(
            [44.0, -84.0],
            "drag: reported > 0, acts along −x",
            Anchor::Left,
            4,
        ),
        text([10.0, 14.0], "chamber: V_c = V_c0 − V_e", Anchor::Left, 0),
        text(
            [10.0, -14.0],
            "p_c > 0 pushes the wall out",
            Anchor::Left,
            0,
        ),
    ];
    // The x axis.
    items.push(arrow([-175.0, -84.0], [-135.0, -84.0], 0));
    items.push(text([-131.0, -84.0], "x", Anchor::Left, 0));
    Sketch {
        height: 560,
        view: (-180.0, 180.0, -95.0, 95.0),
        items,
        caption: "Frames and signs (side view, mm): the body moves along +x, the nozzle points \
                  to −x; position, velocity, thrust and every force are positive along +x; drag \
                  is reported positive and acts backwards when U > 0; V_e ≥ 0 is the expelled \
                  volume; Q_n is positive out of the chamber (Q_n < 0: backflow), Q_v positive \
                  into it."
            .into(),
    }
}

fn ring_and_cables(root: &Path) -> Sketch {
    let loaded =
        case::load(&root.join("cases/verification/ring-static-sweep.toml")).expect("bundled case");
    let (ring, cables) = loaded.case.ring_model().expect("mesh");
    let contraction = 0.014;
    let sols = contraction_sweep(&ring, &cables, &[0.0, contraction], StaticParams::default())
        .expect("the bundled sweep solves");
    let q = &sols[1].state;
    let mm = |p: [f64; 2]| [1e3 * p[0], 1e3 * p[1]];
    let deformed: Vec<[f64; 2]> = (0..ring.n_nodes())
        .map(|i| mm(ring.node_position(q, i)))
        .collect();
    let reference: Vec<[f64; 2]> = (0..ring.n_nodes())
        .map(|i| mm(ring.node_position(&sols[0].state, i)))
        .collect();
    let mut items = vec![
        path(reference, 0, 2.0, true, true),
        path(deformed, 1, 4.0, false, true),
    ];
    for (k, c) in cables.iter().enumerate() {
        let a = mm(ring.node_position(q, c.attachment_node));
        let f = mm(c.fairlead);
        items.push(path(vec![a, f], 2, 2.5, false, false));
        items.push(Item::Dot {
            at: a,
            radius: 7.0,
            color: 2,
        });
        let r = a[0].hypot(a[1]).max(1e-9);
        let out = [a[0] + 7.0 * a[0] / r, a[1] + 7.0 * a[1] / r];
        let anchor = if out[0] > 1.0 {
            Anchor::Left
        } else if out[0] < -1.0 {
            Anchor::Right
        } else {
            Anchor::Centre
        };
        items.push(text(out, &format!("cable {}", k + 1), anchor, 2));
    }
    items.extend([
        Item::Dot {
            at: [0.0, 0.0],
            radius: 8.0,
            color: 0,
        },
        text([3.0, -5.0], "fairlead (rod)", Anchor::Left, 0),
        arrow([-62.0, -52.0], [-47.0, -52.0], 0),
        text([-45.0, -52.0], "y", Anchor::Left, 0),
        arrow([-62.0, -52.0], [-62.0, -37.0], 0),
        text([-62.0, -33.0], "z", Anchor::Centre, 0),
        text(
            [30.0, 52.0],
            "solid: mid-surface at c = 14 mm",
            Anchor::Left,
            1,
        ),
        text(
            [30.0, 45.0],
            "dashed: undeformed, R_m = 37.5 mm",
            Anchor::Left,
            0,
        ),
    ]);
    Sketch {
        height: 720,
        view: (-70.0, 70.0, -58.0, 58.0),
        items,
        caption: format!(
            "The wall ring and its cables (cross-section at the cable plane, mm), solved by \
             the static analysis of cases/verification/ring-static-sweep.toml at a contraction \
             of {:.0} mm: each cable runs from its attachment on the wall to the fairlead at \
             the centre and is taut only while stretched (tension T ≥ 0); angles are measured \
             from +y towards +z, nodes numbered counter-clockwise; the chamber is inside the \
             ring and p_c > 0 pushes the wall outwards.",
            1e3 * contraction
        ),
    }
}

fn control_volume() -> Sketch {
    let items = vec![
        Item::Fill {
            points: body_outline(),
            rgb: (0, 114, 178),
            opacity: 0.12,
        },
        path(body_outline(), 1, 3.0, false, true),
        // The nozzle tube holds the column of length L_col.
        Item::Fill {
            points: vec![
                [-95.0, 15.0],
                [-120.0, 15.0],
                [-120.0, -15.0],
                [-95.0, -15.0],
            ],
            rgb: (0, 158, 115),
            opacity: 0.3,
        },
        path(
            vec![
                [-95.0, 15.0],
                [-120.0, 15.0],
                [-120.0, -15.0],
                [-95.0, -15.0],
            ],
            0,
            3.0,
            false,
            false,
        ),
        // The control surface: skin, exit plane, valve opening, moving with the body.
        path(
            vec![
                [-124.0, -50.0],
                [112.0, -50.0],
                [112.0, 50.0],
                [-124.0, 50.0],
            ],
            0,
            2.0,
            true,
            true,
        ),
        text(
            [110.0, 56.0],
            "control surface, moves with the body at U",
            Anchor::Right,
            0,
        ),
        path(vec![[-120.0, -22.0], [-120.0, 22.0]], 2, 4.0, false, false),
        text([-123.0, -30.0], "exit plane: p_e = p_o", Anchor::Left, 2),
        arrow([-122.0, 0.0], [-172.0, 0.0], 1),
        text([-150.0, 14.0], "ρ Q_n u", Anchor::Centre, 1),
        arrow([-40.0, 80.0], [-40.0, 42.0], 3),
        text(
            [-36.0, 78.0],
            "Q_v: drawn in from rest (ram drag ρ Q_v⁺ U)",
            Anchor::Left,
            3,
        ),
        text([-108.0, 0.0], "L_col", Anchor::Centre, 0),
        text([0.0, 16.0], "M + ρ V_c moves at U", Anchor::Centre, 0),
        text([0.0, -16.0], "p_c, V_c", Anchor::Centre, 0),
        arrow([20.0, -66.0], [80.0, -66.0], 0),
        text([84.0, -66.0], "U", Anchor::Left, 0),
        arrow([70.0, -82.0], [20.0, -82.0], 4),
        text([84.0, -82.0], "drag D", Anchor::Left, 4),
    ];
    Sketch {
        height: 520,
        view: (-180.0, 180.0, -90.0, 90.0),
        items,
        caption: "The body's control volume (docs/physics.md §5.6): the solid robot, the chamber \
                  water and the nozzle column, bounded by the skin, the nozzle exit plane and the \
                  valve opening, all moving with the body. (M + ρV_c) dU/dt = ρ Q_n u + A_n p_e \
                  − ρ Q_v⁺ U + ρ L_col dQ_n/dt − D + F_added-mass."
            .into(),
    }
}

fn valve_law() -> StackedFigure {
    let params = ValveParams::default();
    let valve = Valve::try_new(params, WaterParams::default()).expect("default valve");
    let dp: Vec<f64> = (0..=400).map(|k| -20.0 + 0.4 * k as f64).collect();
    let opening: Vec<f64> = dp.iter().map(|&d| valve.target_opening(d).0).collect();
    let flow: Vec<f64> = dp
        .iter()
        .zip(&opening)
        .map(|(&d, &y)| 1e6 * valve.flow(y, -d).0)
        .collect();
    let marks = vec![
        Mark {
            x: params.cracking_pressure,
            label: format!("cracking pressure {} Pa", params.cracking_pressure),
        },
        Mark {
            x: params.full_open_pressure,
            label: format!("full opening {} Pa", params.full_open_pressure),
        },
    ];
    StackedFigure {
        x_label: "pressure difference Δp = p_amb − p_c (Pa)".into(),
        panels: vec![
            Panel {
                y_label: "steady opening y* (1)".into(),
                lines: vec![Line::new("", dp.clone(), opening, 1)],
                marks: marks.clone(),
                ..Panel::default()
            },
            Panel {
                y_label: "steady inflow Q_v (ml/s)".into(),
                lines: vec![Line::new("", dp, flow, 2)],
                marks,
                ..Panel::default()
            },
        ],
        pad_x: false,
        legend: plot::Corner::UpperLeft,
    }
}

/// Pressure against volume of the bare ring under a uniform external pressure on its inner
/// surface, up to the critical pressure of `analyses::modal` (the buckling point).
fn compliance(root: &Path) -> StackedFigure {
    let loaded =
        case::load(&root.join("cases/verification/ring-static-sweep.toml")).expect("bundled case");
    let (ring, _) = loaded.case.ring_model().expect("mesh");
    let h = ring.section.thickness;
    let width = ring.section.width;
    let ei = ring.section_law.small_strain_stiffness()[2];
    let r = loaded.case.body.outer_radius - 0.5 * h;
    // Bracket the critical pressure by doubling from the thin-ring estimate 3EI/R³.
    let mut unstable = 3.0 * ei / r.powi(3);
    for _ in 0..30 {
        if !is_stable(&ring, unstable, 0.5 * h).unwrap_or(true) {
            break;
        }
        unstable *= 2.0;
    }
    let info = buckling_pressure(
        &ring,
        BucklingParams {
            stable_pressure: 0.0,
            unstable_pressure: unstable,
            relative_tolerance: 1e-4,
            max_bisections: 40,
            surface_offset: 0.5 * h,
        },
    )
    .expect("the bare ring buckles under external pressure");
    let p_cr = info.critical_pressure;
    let solve = |p_ext: f64| {
        let loads = StaticLoads {
            chamber_pressure: -p_ext,
            pressure_surface_offset: Some(0.5 * h),
            ..StaticLoads::default()
        };
        let s = solve_static(&ring, &loads, StaticParams::default()).expect("fundamental path");
        1e6 * width * (s.reference_area - s.enclosed_area)
    };
    let ps: Vec<f64> = (0..=20).map(|k| p_cr * k as f64 / 20.0).collect();
    let v: Vec<f64> = ps.iter().map(|&p| solve(p)).collect();
    let suction: Vec<f64> = ps.iter().map(|p| -p).collect();
    let mut path = Line::new(
        "fundamental path (uniform contraction)",
        v.clone(),
        suction,
        1,
    );
    path.markers = true;
    path.marker_size = 4;
    let mut point = Line::new(
        format!(
            "buckling: p_c = −{p_cr:.1} Pa ({} elements)",
            ring.n_nodes()
        ),
        vec![v[v.len() - 1]],
        vec![-p_cr],
        2,
    );
    point.markers = true;
    point.marker_size = 12;
    point.joined = false;
    StackedFigure {
        x_label: "expelled volume w_eff (A_0 − A) (ml)".into(),
        panels: vec![Panel {
            y_label: "chamber pressure p_c (Pa)".into(),
            lines: vec![path, point],
            ..Panel::default()
        }],
        pad_x: true,
        legend: plot::Corner::UpperRight,
    }
}

fn main() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("..");
    let out = std::env::args()
        .nth(1)
        .map(PathBuf::from)
        .unwrap_or_else(|| root.join("docs/gallery"));
    let save = |fig: &dyn Fn(&Path) -> Result<Vec<PathBuf>, plot::FigureError>| {
        for p in fig(&out).expect("figure") {
            println!("{}", p.display());
        }
    };
    save(&|d| plot::save(&frames_and_signs(), d, "frames-and-signs"));
    save(&|d| plot::save(&ring_and_cables(&root), d, "ring-and-cables"));
    save(&|d| plot::save(&control_volume(), d, "control-volume"));
    save(&|d| plot::save(&valve_law(), d, "valve-law"));
    save(&|d| plot::save(&compliance(&root), d, "compliance"));
}
