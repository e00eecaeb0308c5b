//! `dtfel design --taps M [--d paper|spr|X] [--require schur|pr|spr] [--json]`.

use super::{fmt_num, print_table};
use crate::cli::DesignArgs;
use crate::cmd::gains::analysis_json;
use crate::exit::{from_lib, usage};
use anyhow::Result;
use dtfel::gains::design::{DesignSettings, MarginKind, Requirement, design};
use dtfel::gains::{ErrorModel, Feedthrough};
use dtfel::passivity::SprSettings;
use serde_json::json;

/// Runs the command.
pub fn run_cmd(args: &DesignArgs) -> Result<()> {
    let choice = Feedthrough::parse("--d", &args.d).map_err(from_lib)?;
    let require = Requirement::parse("--require", &args.require).map_err(from_lib)?;
    if args.taps == 0 || args.taps > 8 {
        return Err(usage("--taps: between 1 and 8"));
    }
    let settings = DesignSettings::new(args.taps, choice, require);
    let found = design(&settings).map_err(from_lib)?;
    // Verified by the same code as `dtfel gains`.
    let analysis = ErrorModel::new(&found.gains)
        .and_then(|m| m.analyse(choice, &SprSettings::default()))
        .map_err(from_lib)?;
    let holds = match require {
        Requirement::Schur => analysis.schur,
        Requirement::Pr => analysis.verdict.positive_real,
        Requirement::Spr => analysis.verdict.strictly_positive_real,
    };
    if !holds {
        return Err(anyhow::anyhow!(
            "internal: the designed gains fail the verification"
        ));
    }
    if args.json {
        let obj = json!({
            "gains": found.gains,
            "require": require.name(),
            "d_choice": choice.label(),
            "d": found.d,
            "margin": found.margin,
            "margin_definition": "radius of the largest ball in gain space around the gains whose points all satisfy the requirement; the reported margin is never larger unless margin_kind is ray_estimate",
            "margin_kind": match found.margin_kind {
                MarginKind::SchurDistance => "schur_distance",
                MarginKind::ProvenLowerBound => "proven_lower_bound",
                MarginKind::RayEstimate => "ray_estimate",
            },
            "margin_covers": found.margin_kind.describe(choice, require),
            "verified": holds,
            "evaluations": found.evaluations,
            "analysis": analysis_json(&analysis),
        });
        println!("{}", serde_json::to_string_pretty(&obj)?);
    } else {
        let list = found
            .gains
            .iter()
            .map(|x| fmt_num(*x))
            .collect::<Vec<_>>()
            .join(", ");
        print_table(&[
            ("gains K1..Km".into(), format!("[{list}]")),
            (
                "requirement".into(),
                format!("{} with d = {}", require.name(), choice.label()),
            ),
            ("d".into(), fmt_num(found.d)),
            (
                "margin".into(),
                format!(
                    "{} ({})",
                    fmt_num(found.margin),
                    found.margin_kind.describe(choice, require)
                ),
            ),
            (
                "verified by dtfel gains".into(),
                format!(
                    "yes (spectral radius {}, min Re H {})",
                    fmt_num(analysis.verdict.spectral_radius),
                    analysis
                        .verdict
                        .min_re
                        .map(fmt_num)
                        .unwrap_or_else(|| "undefined".into())
                ),
            ),
        ]);
        println!(
            "check: dtfel gains --gains \"{}\" --d {}",
            found
                .gains
                .iter()
                .map(|x| format!("{x}"))
                .collect::<Vec<_>>()
                .join(" "),
            args.d
        );
    }
    Ok(())
}
