//! Shard folders (`--shard I/N` of `sweep` and `study`) and
//! `dtfel merge SHARD_DIR... --out DIR`, which writes exactly the files (byte
//! for byte) that the unsharded run writes, whatever the order of the folders.
//!
//! A shard folder holds `shard.json` (which run, which shard, and everything
//! the outputs are made from) and `shard.csv` (its points, with their index,
//! numbers written so that they read back to the same bits).

use crate::cli::MergeArgs;
use crate::cmd::study::{self, StudyMeta};
use crate::cmd::sweep::{self, SweepMeta};
use crate::exit::usage;
use crate::output;
use anyhow::Result;
use dtfel::sim::{PointOutcome, SweepPoint};
use dtfel::study::{OUTCOMES, Shard, StudyPoint};
use serde::{Deserialize, Serialize};
use std::path::Path;

/// `shard.json`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
struct Manifest {
    /// `"sweep"` or `"study"`.
    kind: String,
    /// `I`.
    shard: u64,
    /// `N`.
    of: u64,
    /// The run's parameters (a [`StudyMeta`] or a [`SweepMeta`]).
    run: serde_json::Value,
}

/// Writes a shard folder: `shard.json` and `shard.csv` (`rows` writes the CSV).
pub fn write_shard<M: Serialize>(
    dir: &Path,
    kind: &str,
    shard: Shard,
    meta: &M,
    rows: impl FnOnce(&mut dyn std::io::Write) -> Result<()>,
) -> Result<()> {
    let m = Manifest {
        kind: kind.into(),
        shard: shard.index,
        of: shard.count,
        run: serde_json::to_value(meta)?,
    };
    output::write_atomic_with(&dir.join("shard.csv"), rows)?;
    output::write_json(&dir.join("shard.json"), &m)
}

/// The name of an outcome back to the outcome.
pub fn outcome_of(name: &str) -> Option<PointOutcome> {
    OUTCOMES.iter().copied().find(|o| o.name() == name)
}

/// Runs the command.
pub fn run_cmd(args: &MergeArgs) -> Result<()> {
    let mut shards: Vec<(Manifest, String, String)> = Vec::new();
    for d in &args.shards {
        let shown = d.display().to_string();
        let read = |f: &str| {
            std::fs::read_to_string(d.join(f)).map_err(|e| {
                usage(format!(
                    "{shown}: cannot read {f} (not a shard folder?): {e}"
                ))
            })
        };
        let m: Manifest = serde_json::from_str(&read("shard.json")?)
            .map_err(|e| usage(format!("{shown}/shard.json: not a shard manifest: {e}")))?;
        shards.push((m, read("shard.csv")?, shown));
    }
    let (first, _, first_dir) = &shards[0];
    let of = first.of;
    for (m, _, shown) in &shards {
        if m.kind != first.kind || m.of != of || m.run != first.run {
            return Err(usage(format!(
                "{shown}: a shard of another run than {first_dir} (kind, shard count or parameters differ)"
            )));
        }
    }
    let mut seen = vec![None::<&str>; of as usize];
    for (m, _, shown) in &shards {
        match seen.get_mut(m.shard as usize) {
            Some(Some(other)) => {
                return Err(usage(format!(
                    "{shown}: shard {}/{of} is also in {other}",
                    m.shard
                )));
            }
            Some(slot) => *slot = Some(shown),
            None => return Err(usage(format!("{shown}: shard {} >= {of}", m.shard))),
        }
    }
    if let Some(i) = seen.iter().position(Option::is_none) {
        return Err(usage(format!("shard {i}/{of} is missing")));
    }
    let tx = output::OutputDir::begin(Some(&args.out), args.force, "merge")?;
    match first.kind.as_str() {
        "study" => merge_study(args, &shards, tx),
        "sweep" => merge_sweep(args, &shards, tx),
        other => Err(usage(format!(
            "{first_dir}/shard.json: unknown kind '{other}'"
        ))),
    }
}

/// The data rows of every shard, each with its leading index, sorted by index;
/// an error unless the indices are exactly `0..points`.
fn rows_by_index(
    shards: &[(Manifest, String, String)],
    points: u64,
) -> Result<Vec<(u64, Vec<&str>, &str)>> {
    let mut rows = Vec::new();
    for (_, csv, shown) in shards {
        for (n, line) in csv.lines().enumerate().skip(1) {
            let cells: Vec<&str> = line.split(',').collect();
            let i: u64 = cells[0]
                .parse()
                .map_err(|_| usage(format!("{shown}/shard.csv: line {}: bad index", n + 1)))?;
            rows.push((i, cells[1..].to_vec(), shown.as_str()));
        }
    }
    rows.sort_by_key(|r| r.0);
    if rows.len() as u64 != points || rows.iter().enumerate().any(|(k, r)| r.0 != k as u64) {
        return Err(usage(format!(
            "the shards hold {} rows, the run has {points} points (a shard folder is incomplete)",
            rows.len()
        )));
    }
    Ok(rows)
}

fn bad(shown: &str, what: &str) -> anyhow::Error {
    usage(format!("{shown}/shard.csv: bad {what}"))
}

fn opt_f64(s: &str, shown: &str, what: &str) -> Result<Option<f64>> {
    if s.is_empty() {
        Ok(None)
    } else {
        s.parse().map(Some).map_err(|_| bad(shown, what))
    }
}

fn opt_u64(s: &str, shown: &str, what: &str) -> Result<Option<u64>> {
    if s.is_empty() {
        Ok(None)
    } else {
        s.parse().map(Some).map_err(|_| bad(shown, what))
    }
}

fn merge_study(
    args: &MergeArgs,
    shards: &[(Manifest, String, String)],
    tx: output::OutputDir,
) -> Result<()> {
    let meta: StudyMeta = serde_json::from_value(shards[0].0.run.clone())
        .map_err(|e| usage(format!("{}/shard.json: {e}", shards[0].2)))?;
    let vary = study::parse_vary(&meta.vary)?;
    let nv = vary.len();
    let mut points = Vec::with_capacity(meta.points as usize);
    for (index, c, shown) in rows_by_index(shards, meta.points)? {
        if c.len() != nv + 4 + meta.n_theta {
            return Err(bad(shown, "row length"));
        }
        let values = c[..nv]
            .iter()
            .map(|s| s.parse::<f64>().map_err(|_| bad(shown, "value")))
            .collect::<Result<Vec<_>>>()?;
        let outcome = outcome_of(c[nv]).ok_or_else(|| bad(shown, "outcome"))?;
        let theta = c[nv + 4..]
            .iter()
            .map(|s| opt_f64(s, shown, "theta_hat"))
            .collect::<Result<Vec<_>>>()?;
        points.push(StudyPoint {
            index,
            values,
            outcome,
            rms_tail: opt_f64(c[nv + 1], shown, "rms_tail")?,
            max_abs_error: opt_f64(c[nv + 2], shown, "max_abs_error")?,
            diverged_at: opt_u64(c[nv + 3], shown, "diverged_at")?,
            theta_hat_final: if outcome == PointOutcome::Undefined {
                Vec::new()
            } else {
                // A non-finite estimate is written as an empty cell; it reads back as NaN.
                theta.into_iter().map(|t| t.unwrap_or(f64::NAN)).collect()
            },
        });
    }
    let summary = study::write_outputs(tx.dir(), &meta, &vary, &points)?;
    let dir = tx.commit()?;
    study::print_summary(args.json, &meta, &summary, &dir)
}

fn merge_sweep(
    args: &MergeArgs,
    shards: &[(Manifest, String, String)],
    tx: output::OutputDir,
) -> Result<()> {
    let meta: SweepMeta = serde_json::from_value(shards[0].0.run.clone())
        .map_err(|e| usage(format!("{}/shard.json: {e}", shards[0].2)))?;
    let (kp, kd) = meta.axes()?;
    let mut points = Vec::with_capacity(kp.n * kd.n);
    for (_, c, shown) in rows_by_index(shards, (kp.n * kd.n) as u64)? {
        if c.len() != 6 {
            return Err(bad(shown, "row length"));
        }
        points.push(SweepPoint {
            outcome: outcome_of(c[2]).ok_or_else(|| bad(shown, "outcome"))?,
            rms_tail: opt_f64(c[3], shown, "rms_tail")?,
            diverged_at: opt_u64(c[4], shown, "diverged_at")?,
            growth_rate: opt_f64(c[5], shown, "growth_rate")?,
        });
    }
    let map = sweep::finish(tx.dir(), &meta, points)?;
    let dir = tx.commit()?;
    sweep::print_outputs(&dir, &meta, &map, args.json)
}
