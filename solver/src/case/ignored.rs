//! Keys a case gives that its model and analysis do not read: warnings, not errors (a case
//! may carry the other model's keys on purpose, e.g. for `softjet compare`).
//!
//! The rules follow `setup.rs`, the one place that turns a case into physics parameters: a
//! key is ignored when no parameter builder that the chosen analysis calls reads it. Only keys
//! written in the file are reported; a table the analysis ignores is reported once, at its
//! header.

use super::schema::*;

/// `(TOML path, why it is ignored)` for every ignored key or table among `present` (the dotted
/// paths of the keys and tables the file writes).
pub(crate) fn ignored(case: &Case, present: &[String]) -> Vec<(String, String)> {
    let (model, analysis) = (case.case.model, case.case.analysis);
    let by = format!(
        "the {} model's \"{}\" analysis",
        model.as_str(),
        analysis.as_str()
    );
    let ring = model == ModelKind::Ring;
    let shell = model == ModelKind::Shell;
    let coupled = ring && matches!(analysis, AnalysisKind::Swim | AnalysisKind::FreeInflation);
    let wall_only = matches!(analysis, AnalysisKind::Static | AnalysisKind::DynamicWall);
    let fluid = coupled || analysis == AnalysisKind::PrescribedVolume;

    // `softjet compare` runs a swim case with both models, so a swim case carries the other
    // model's keys on purpose (every bundled ring swim has its [lumped] table): those are not
    // reported for swims.
    let other_model_read = analysis == AnalysisKind::Swim;
    let mut tables: Vec<(&str, String)> = Vec::new();
    if !other_model_read {
        match model {
            ModelKind::Ring => {
                tables.push(("lumped", "the ring model does not read [lumped]".into()))
            }
            ModelKind::Shell => {
                tables.push(("lumped", "the shell model does not read [lumped]".into()))
            }
            ModelKind::Lumped => {
                tables.push(("contact", "the lumped model has no wall to touch".into()))
            }
        }
    }
    if !shell {
        tables.push((
            "shell",
            format!(
                "[shell] is read by model = \"shell\" only; this case's is \"{}\"",
                model.as_str()
            ),
        ));
    }
    if analysis != AnalysisKind::Compliance {
        tables.push((
            "compliance",
            format!(
                "[compliance] is read by analysis = \"compliance\" only; this case's is \"{}\"",
                analysis.as_str()
            ),
        ));
    }
    if !coupled {
        tables.push((
            "solver",
            format!("[solver] sets the coupled ring solver (ring \"swim\" and \"free-inflation\"), not {by}"),
        ));
    }
    for (table, kind) in [
        ("static", AnalysisKind::Static),
        ("dynamic_wall", AnalysisKind::DynamicWall),
        ("prescribed_volume", AnalysisKind::PrescribedVolume),
    ] {
        if analysis != kind {
            tables.push((
                table,
                format!(
                    "[{table}] is read by analysis = \"{}\" only; this case's is \"{}\"",
                    kind.as_str(),
                    analysis.as_str()
                ),
            ));
        }
    }
    if wall_only || !fluid {
        for table in ["valve", "vortex"] {
            tables.push((table, format!("{by} has no chamber flow")));
        }
    }

    let mut keys: Vec<(String, String)> = Vec::new();
    let mut key = |k: &str, why: String| keys.push((k.to_string(), why));
    if shell {
        for k in [
            "youngs_modulus",
            "poisson_ratio",
            "yeoh_c10",
            "yeoh_c20",
            "density",
            "viscosity",
            "effective_width",
            "elements",
            "added_mass",
            "added_mass_modes",
        ] {
            key(
                &format!("wall.{k}"),
                format!("{by} does not read it (a static neo-Hookean shell, no effective width)"),
            );
        }
        key(
            "contact.self_contact",
            "the shell models contact with the core only; its closest self approach is reported"
                .into(),
        );
        key(
            "nozzle.flow_coefficient",
            "Cf is the lumped model's loss coefficient; the shell uses only the nozzle's diameter"
                .into(),
        );
        if analysis == AnalysisKind::Compliance {
            for k in [
                "cables",
                "attachment_radius",
                "cable_section_x",
                "core_extent",
            ] {
                let table = if k == "cables" { "wall" } else { "shell" };
                key(
                    &format!("{table}.{k}"),
                    "the compliance analysis has the cables slack and no core contact".into(),
                );
            }
            key(
                "contact.core_radius",
                "the compliance analysis has the cables slack and no core contact".into(),
            );
        }
    } else if !ring && !other_model_read {
        for k in [
            "material",
            "shear_modulus",
            "youngs_modulus",
            "poisson_ratio",
            "yeoh_c10",
            "yeoh_c20",
            "density",
            "viscosity",
            "effective_width",
            "elements",
            "shear_correction",
            "added_mass",
            "added_mass_modes",
        ] {
            key(
                &format!("wall.{k}"),
                "the lumped model has no elastic wall (ring model only)".into(),
            );
        }
    } else if ring {
        if !other_model_read {
            key(
                "nozzle.flow_coefficient",
            "Cf is the lumped model's loss coefficient; the ring model's nozzle has its own losses"
                .into(),
            );
        }
        let material = case.wall.material;
        let unused: &[&str] = match material {
            WallMaterialKind::NeoHookean => {
                &["youngs_modulus", "poisson_ratio", "yeoh_c10", "yeoh_c20"]
            }
            WallMaterialKind::Linear => &["shear_modulus", "yeoh_c10", "yeoh_c20"],
            WallMaterialKind::Yeoh => &["shear_modulus", "youngs_modulus", "poisson_ratio"],
        };
        let name = match material {
            WallMaterialKind::NeoHookean => "neo-hookean",
            WallMaterialKind::Linear => "linear",
            WallMaterialKind::Yeoh => "yeoh",
        };
        for k in unused {
            key(
                &format!("wall.{k}"),
                format!("the wall material is \"{name}\", which does not read it"),
            );
        }
        if case.wall.added_mass != Some(true) || !coupled {
            key(
                "wall.added_mass_modes",
                "the wall's added mass is off (wall.added_mass) or not used by this analysis"
                    .into(),
            );
        }
        if analysis == AnalysisKind::Static {
            key("wall.added_mass", "a static analysis has no inertia".into());
        }
    }
    if !fluid {
        for k in [
            "inlet_end_correction",
            "outlet_end_correction",
            "outflow_entrance_loss",
            "inflow_entrance_loss",
            "exit_loss",
            "friction",
        ] {
            key(
                &format!("nozzle.{k}"),
                format!("{by} has no nozzle flow model"),
            );
        }
        for k in [
            "added_mass_variation",
            "column_reaction",
            "backflow_momentum_recovery",
        ] {
            key(
                &format!("body.{k}"),
                format!("{by} has no fluid body model"),
            );
        }
    }
    if !coupled {
        for k in [
            "drive",
            "motor_voltage",
            "motor_no_load_speed",
            "motor_stall_torque",
            "motor_inertia",
        ] {
            key(
                &format!("actuation.{k}"),
                "the drive is read by the coupled ring solver (ring \"swim\" and \
                 \"free-inflation\") only"
                    .into(),
            );
        }
    } else if case.actuation.drive != Some(Drive::Motor) {
        for k in [
            "motor_voltage",
            "motor_no_load_speed",
            "motor_stall_torque",
            "motor_inertia",
        ] {
            key(
                &format!("actuation.{k}"),
                "actuation.drive is \"prescribed\": the rod turns at angular_velocity".into(),
            );
        }
    }
    if case.body.added_mass != AddedMassModel::Coefficient {
        key(
            "body.added_mass_coefficient",
            "read only with body.added_mass = \"coefficient\"".into(),
        );
    }
    // The pull-release keys under a programme that has no pull-release.
    let not_pull_release = match case.dynamic_wall.programme {
        Some(WallProgramme::Rod) => {
            Some("programme = \"rod\" follows the rod, not a pull-release programme")
        }
        Some(WallProgramme::Tensions) => {
            Some("programme = \"tensions\" prescribes the tensions, not a contraction")
        }
        Some(WallProgramme::PullRelease) | None => None,
    };
    if let (AnalysisKind::DynamicWall, Some(why)) = (analysis, not_pull_release) {
        for k in [
            "contraction",
            "pull_time",
            "hold_time",
            "release_time",
            "period",
        ] {
            key(&format!("dynamic_wall.{k}"), why.into());
        }
    }
    if analysis == AnalysisKind::PrescribedVolume
        && case.prescribed_volume.programme != Some(VolumeProgrammeKind::Sinusoid)
    {
        for k in ["amplitude", "period"] {
            key(
                &format!("prescribed_volume.{k}"),
                "read only with programme = \"sinusoid\"".into(),
            );
        }
    }

    let mut out = Vec::new();
    let mut skipped_tables: Vec<&str> = Vec::new();
    for (table, why) in tables {
        if present.iter().any(|p| p == table) {
            out.push((table.to_string(), why));
            skipped_tables.push(table);
        }
    }
    for (k, why) in keys {
        let table = k.split('.').next().unwrap_or("");
        if !skipped_tables.contains(&table) && present.contains(&k) {
            out.push((k, why));
        }
    }
    out
}
