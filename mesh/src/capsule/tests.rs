use super::*;

/// Table I: 210 mm long, outer radius 40 mm, wall 5 mm; Nozzle-1 (30 mm diameter).
fn table_i(refinement: usize, sector: Sector) -> CapsuleParams {
    CapsuleParams::from_outer(0.210, 0.040, 0.005, 0.030, refinement, sector)
}

fn mesh(params: &CapsuleParams) -> CapsuleMesh {
    capsule_mesh(params).expect("valid parameters")
}

#[test]
fn table_i_geometry() {
    let p = table_i(1, Sector::Full);
    assert!((p.mid_radius - 0.0375).abs() < 1e-15);
    assert!((p.cylinder_length - 0.130).abs() < 1e-15);
    let m = mesh(&p);
    let x_min = m.nodes.iter().map(|n| n[0]).fold(f64::INFINITY, f64::min);
    let x_max = m
        .nodes
        .iter()
        .map(|n| n[0])
        .fold(f64::NEG_INFINITY, f64::max);
    // Nose pole at L_c/2 + R; the opening edge at −L_c/2 − R cos θ_h.
    assert!((x_max - (0.065 + 0.0375)).abs() < 1e-15);
    let theta_h = (0.015_f64 / 0.0375).asin();
    assert!((x_min - (-0.065 - 0.0375 * theta_h.cos())).abs() < 1e-15);
    for (p, n) in m.nodes.iter().zip(&m.normals) {
        assert!((norm(*n) - 1.0).abs() < 1e-14);
        // Every node on the exact mid-surface.
        let centre = p[0].clamp(-0.065, 0.065);
        let d = norm([p[0] - centre, p[1], p[2]]);
        assert!(
            (d - 0.0375).abs() < 1e-14,
            "node off the surface by {}",
            d - 0.0375
        );
    }
}

/// Euler characteristic and consistent orientation: every interior edge is used twice, in
/// opposite directions; the boundary is exactly the expected edges.
fn topology(m: &CapsuleMesh) -> (i64, usize) {
    let uses = edge_uses(&m.quads);
    let mut boundary = 0;
    for (edge, list) in &uses {
        match list.len() {
            1 => boundary += 1,
            2 => assert_eq!(
                list[0],
                [list[1][1], list[1][0]],
                "edge {edge:?} not opposed"
            ),
            k => panic!("edge {edge:?} used {k} times"),
        }
    }
    let euler = m.n_nodes() as i64 - uses.len() as i64 + m.n_elements() as i64;
    (euler, boundary)
}

#[test]
fn full_capsule_is_a_closed_surface_but_for_the_nozzle() {
    for n in [1, 2, 3] {
        let m = mesh(&table_i(n, Sector::Full));
        let (euler, boundary) = topology(&m);
        // A sphere with one hole is a disc: V − E + F = 1.
        assert_eq!(euler, 1, "n = {n}");
        assert_eq!(boundary, 16 * n);
        assert_eq!(m.nozzle_nodes.len(), 16 * n);
        for [a, b] in m.boundary_edges() {
            assert!(m.nozzle_nodes.contains(&a) && m.nozzle_nodes.contains(&b));
        }
        // No node is unused.
        let mut used = vec![false; m.n_nodes()];
        m.quads.iter().flatten().for_each(|&i| used[i] = true);
        assert!(used.iter().all(|&u| u));
    }
    // Without the opening the surface closes: V − E + F = 2, no boundary.
    let mut p = table_i(2, Sector::Full);
    p.nozzle_radius = 0.0;
    let m = mesh(&p);
    assert_eq!(topology(&m), (2, 0));
    assert!(m.nozzle_nodes.is_empty());
    // No cylinder: a sphere.
    p.cylinder_length = 0.0;
    let m = mesh(&p);
    assert_eq!(topology(&m), (2, 0));
    assert!((m.exact_area() - 4.0 * PI * 0.0375 * 0.0375).abs() < 1e-15);
    let error = m.area() / m.exact_area() - 1.0;
    println!("sphere n = 2: relative area error {error:e}");
    // Measured −2.07e-2: the nose-cap elements near the pole are twice the size of those at
    // the equator (the stereographic scale factor), which the capsule's cylinder hides.
    assert!(error < 0.0 && error > -2.2e-2, "{error}");
}

#[test]
fn element_normals_point_outward() {
    let m = mesh(&table_i(2, Sector::Full));
    for q in &m.quads {
        let x = q.map(|i| m.nodes[i]);
        let nq = cross(sub(x[2], x[0]), sub(x[3], x[1]));
        let centre = [0, 1, 2].map(|k| x.iter().map(|p| p[k]).sum::<f64>() / 4.0);
        let axis_point = [centre[0].clamp(-0.065, 0.065), 0.0, 0.0];
        assert!(dot(nq, sub(centre, axis_point)) > 0.0);
    }
}

#[test]
fn area_converges_at_second_order_to_the_closed_form() {
    let errors: Vec<f64> = [1, 2, 4, 8]
        .iter()
        .map(|&n| {
            let m = mesh(&table_i(n, Sector::Full));
            (m.area() - m.exact_area()).abs() / m.exact_area()
        })
        .collect();
    let orders: Vec<f64> = errors.windows(2).map(|w| (w[0] / w[1]).log2()).collect();
    println!("relative area errors {errors:?}, orders {orders:?}");
    for o in &orders {
        assert!((o - 2.0).abs() < 0.1, "order {o}");
    }
    // Measured 3.70e-4 at n = 8 (about 0.024/n²).
    assert!(errors[3] < 4e-4, "{}", errors[3]);
}

#[test]
fn sectors_are_the_full_mesh_restricted() {
    let full = mesh(&table_i(2, Sector::Full));
    for (sector, parts) in [(Sector::Quarter, 4.0), (Sector::Eighth, 8.0)] {
        let m = mesh(&table_i(2, sector));
        assert_eq!(m.n_elements() as f64 * parts, full.n_elements() as f64);
        assert!((m.area() * parts - full.area()).abs() < 1e-12 * full.area());
        assert!((m.exact_area() * parts - full.exact_area()).abs() < 1e-15);
        let (euler, _) = topology(&m);
        assert_eq!(euler, 1, "{sector:?} is a disc");
        assert_eq!(m.symmetry_planes.len(), 2);
        // Every boundary edge lies on a symmetry plane or the opening.
        for [a, b] in m.boundary_edges() {
            let on_plane = m
                .symmetry_planes
                .iter()
                .any(|p| p.nodes.contains(&a) && p.nodes.contains(&b));
            let on_nozzle = m.nozzle_nodes.contains(&a) && m.nozzle_nodes.contains(&b);
            assert!(on_plane || on_nozzle, "{sector:?}: edge {a}-{b}");
        }
        for plane in &m.symmetry_planes {
            let normal = plane.normal();
            for &i in &plane.nodes {
                assert!(dot(m.nodes[i], normal).abs() < 1e-15);
            }
            // A meridian: as many nodes as the full mesh has at that azimuth.
            let count = full
                .nodes
                .iter()
                .filter(|p| {
                    dot(**p, normal).abs() < 1e-12
                        && dot(**p, [0.0, plane.angle_rad.cos(), plane.angle_rad.sin()]) > -1e-12
                })
                .count();
            assert_eq!(plane.nodes.len(), count);
        }
        // The nose pole is on both planes.
        let pole = m
            .nodes
            .iter()
            .position(|p| p[1] == 0.0 && p[2] == 0.0)
            .unwrap();
        assert!(m.symmetry_planes.iter().all(|p| p.nodes.contains(&pole)));
    }
}

#[test]
fn cable_nodes_lie_exactly_on_the_section() {
    for x_c in [0.0, 0.02, -0.065, 0.065] {
        let mut p = table_i(2, Sector::Full);
        p.cable_section_x = x_c;
        let m = mesh(&p);
        assert_eq!(m.section_nodes.len(), 32);
        assert_eq!(m.cable_nodes.len(), 4);
        for &(c, node) in &m.cable_nodes {
            let x = m.nodes[node];
            assert_eq!(x[0], x_c, "exactly on the section");
            let phi = std::f64::consts::FRAC_PI_2 * c as f64;
            assert!((x[1] - 0.0375 * phi.cos()).abs() < 1e-16);
            assert!((x[2] - 0.0375 * phi.sin()).abs() < 1e-16);
            assert!(m.section_nodes.contains(&node));
        }
        for &i in &m.section_nodes {
            assert_eq!(m.nodes[i][0], x_c);
        }
        // The section lies between cylinder elements of nearly the circumferential size.
        assert!(topology(&m).0 == 1);
    }
    // The quarter holds cables 0 and 1 (on its planes), the eighth cable 0.
    let m = mesh(&table_i(2, Sector::Quarter));
    assert_eq!(
        m.cable_nodes.iter().map(|c| c.0).collect::<Vec<_>>(),
        [0, 1]
    );
    let m = mesh(&table_i(2, Sector::Eighth));
    assert_eq!(m.cable_nodes.iter().map(|c| c.0).collect::<Vec<_>>(), [0]);
}

#[test]
fn element_quality_within_bounds() {
    for n in [1, 2, 4, 8] {
        let m = mesh(&table_i(n, Sector::Full));
        let w = m.worst_quality();
        println!("n = {n}: {} elements, worst {w:?}", m.n_elements());
        m.check_quality(&QualityBounds::default())
            .unwrap_or_else(|e| panic!("n = {n}: {e}"));
        assert!(w.min_jacobian_ratio > 0.4 && w.min_angle_deg > 40.0 && w.max_aspect < 2.5);
    }
    // The checker sees a bad element: a bound no element meets.
    let m = mesh(&table_i(1, Sector::Eighth));
    let tight = QualityBounds {
        max_aspect: 1.0,
        ..QualityBounds::default()
    };
    assert_eq!(m.check_quality(&tight).unwrap_err().what, "aspect ratio");
}

#[test]
fn bad_parameters_are_typed_errors() {
    let mut p = table_i(1, Sector::Full);
    p.nozzle_radius = 0.0375;
    assert!(matches!(
        capsule_mesh(&p),
        Err(CapsuleError::BadNozzle { .. })
    ));
    let mut p = table_i(1, Sector::Full);
    p.cable_section_x = 0.07;
    assert!(matches!(
        capsule_mesh(&p),
        Err(CapsuleError::SectionOffCylinder { .. })
    ));
    let mut p = table_i(1, Sector::Full);
    p.n_cables = 3;
    assert!(matches!(
        capsule_mesh(&p),
        Err(CapsuleError::CableOffMesh { cable: 1, .. })
    ));
    let mut p = table_i(1, Sector::Quarter);
    p.n_cables = 2;
    assert!(matches!(
        capsule_mesh(&p),
        Err(CapsuleError::AsymmetricCables { .. })
    ));
    let mut p = table_i(1, Sector::Full);
    p.refinement = 0;
    assert_eq!(capsule_mesh(&p), Err(CapsuleError::NoRefinement));
    let mut p = table_i(1, Sector::Full);
    p.mid_radius = -1.0;
    assert_eq!(capsule_mesh(&p), Err(CapsuleError::BadRadius(-1.0)));
}

#[test]
fn generated_meshes_close_and_a_hole_a_flipped_or_a_doubled_element_is_caught() {
    for sector in [Sector::Full, Sector::Quarter, Sector::Eighth] {
        for n in 1..=3 {
            mesh(&table_i(n, sector)).check_closed().unwrap();
        }
    }
    let whole = mesh(&table_i(2, Sector::Quarter));
    let mut holed = whole.clone();
    holed.quads.remove(holed.quads.len() / 2);
    assert!(matches!(
        holed.check_closed(),
        Err(ClosureError::OpenEdge { .. })
    ));
    let mut flipped = whole.clone();
    let k = flipped.quads.len() / 2;
    flipped.quads[k].reverse();
    assert!(matches!(
        flipped.check_closed(),
        Err(ClosureError::Inconsistent { .. })
    ));
    // An interior element (no edge on a plane or the opening) used twice.
    let interior = |n: &usize| {
        !whole.nozzle_nodes.contains(n)
            && whole
                .symmetry_planes
                .iter()
                .all(|p| p.nodes.binary_search(n).is_err())
    };
    let q = *whole.quads.iter().find(|q| q.iter().all(interior)).unwrap();
    let mut doubled = whole;
    doubled.quads.push(q);
    let e = doubled.check_closed().unwrap_err();
    assert!(
        matches!(e, ClosureError::NonManifold { uses: 3, .. }),
        "{e}"
    );
    assert!(e.to_string().contains("not a surface"), "{e}");
}
