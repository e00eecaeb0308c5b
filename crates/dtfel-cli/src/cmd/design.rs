//! `dtfel design --taps M [--d paper|spr|X] [--require schur|pr|spr] [--json]`.

use super::{fmt_num, print_table};
use crate::cli::DesignArgs;
use crate::exit::{from_lib, usage};
use anyhow::Result;
use dtfel::gains::Feedthrough;
use dtfel::gains::design::{DesignSettings, Requirement, design};
use dtfel::report::{design_json, verify_design};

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
    let (analysis, holds) = verify_design(&found, choice, require).map_err(from_lib)?;
    if !holds {
        return Err(anyhow::anyhow!(
            "internal: the designed gains fail the verification"
        ));
    }
    if args.json {
        let obj = design_json(&found, choice, require, &analysis, holds);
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
