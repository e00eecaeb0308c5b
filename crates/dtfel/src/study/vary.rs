//! The varied fields of a study: `FIELD=LO:HI:N`, `FIELD~U(LO,HI)`,
//! `FIELD~N(MU,SD)`, and setting a number at a TOML path.

use crate::error::{Error, Result};
use crate::gains::GridAxis;
use crate::sim::signal::splitmix64;

/// How one field varies.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum VaryKind {
    /// `n` points from `lo` to `hi` inclusive.
    Grid {
        /// First value.
        lo: f64,
        /// Last value.
        hi: f64,
        /// Number of values.
        n: usize,
    },
    /// Uniform on `[lo, hi)`.
    Uniform {
        /// Lower end.
        lo: f64,
        /// Upper end.
        hi: f64,
    },
    /// Normal with mean `mu` and standard deviation `sd`.
    Normal {
        /// Mean.
        mu: f64,
        /// Standard deviation.
        sd: f64,
    },
}

/// One varied field: its TOML path (`plant.theta[0]`) and how it varies.
#[derive(Debug, Clone, PartialEq)]
pub struct Vary {
    /// The TOML path of a number in the scenario.
    pub path: String,
    /// How it varies.
    pub kind: VaryKind,
}

impl Vary {
    /// Parses `FIELD=LO:HI:N`, `FIELD~U(LO,HI)` or `FIELD~N(MU,SD)`; `arg`
    /// names the argument in errors.
    pub fn parse(arg: &str, s: &str) -> Result<Vary> {
        let at = s.find(['=', '~']).ok_or_else(|| {
            Error::invalid(
                arg,
                format!("'{s}' is not FIELD=LO:HI:N, FIELD~U(LO,HI) or FIELD~N(MU,SD)"),
            )
        })?;
        let (path, rest) = (s[..at].trim(), &s[at + 1..]);
        let random = s.as_bytes()[at] == b'~';
        let field = format!("{arg} {path}");
        let v = Vary::from_parts(&field, path, rest)?;
        if random != !matches!(v.kind, VaryKind::Grid { .. }) {
            return Err(Error::invalid(
                field,
                if random {
                    "a random field is FIELD~U(LO,HI) or FIELD~N(MU,SD)"
                } else {
                    "a grid field is FIELD=LO:HI:N (random fields take '~')"
                },
            ));
        }
        Ok(v)
    }

    /// A field and the text after its `=` or `~` (`"0.05:0.2:4"`,
    /// `"U(0.05,0.2)"`, `"N(0.1,0.02)"`); `field` names it in errors.
    pub fn from_parts(field: &str, path: &str, spec: &str) -> Result<Vary> {
        check_path(field, path)?;
        let spec = spec.trim();
        let num = |t: &str, what: &str| -> Result<f64> {
            let x: f64 = t.trim().parse().map_err(|_| {
                Error::invalid(field, format!("{what} '{}' is not a number", t.trim()))
            })?;
            if !x.is_finite() {
                return Err(Error::invalid(field, format!("{what} must be finite")));
            }
            Ok(x)
        };
        let two = |inner: &str, names: [&str; 2]| -> Result<(f64, f64)> {
            let (a, b) = inner.split_once(',').ok_or_else(|| {
                Error::invalid(
                    field,
                    format!("'{spec}' needs two numbers ({}, {})", names[0], names[1]),
                )
            })?;
            Ok((num(a, names[0])?, num(b, names[1])?))
        };
        let kind = if let Some(inner) = spec.strip_prefix("U(").and_then(|r| r.strip_suffix(')')) {
            let (lo, hi) = two(inner, ["LO", "HI"])?;
            if !(lo < hi) {
                return Err(Error::invalid(field, "U(LO,HI) needs LO < HI"));
            }
            VaryKind::Uniform { lo, hi }
        } else if let Some(inner) = spec.strip_prefix("N(").and_then(|r| r.strip_suffix(')')) {
            let (mu, sd) = two(inner, ["MU", "SD"])?;
            if !(sd > 0.0) {
                return Err(Error::invalid(field, "N(MU,SD) needs SD > 0"));
            }
            VaryKind::Normal { mu, sd }
        } else if spec.contains(':') {
            let a = GridAxis::parse(field, spec)?;
            VaryKind::Grid {
                lo: a.lo,
                hi: a.hi,
                n: a.n,
            }
        } else {
            return Err(Error::invalid(
                field,
                format!("'{spec}' is not LO:HI:N, U(LO,HI) or N(MU,SD)"),
            ));
        };
        Ok(Vary {
            path: path.to_string(),
            kind,
        })
    }

    /// The seeded random value of point `i`, field `j` (a function of
    /// `(seed, i, j)` only: SplitMix64 of a mix of the three).
    pub fn sample(&self, seed: u64, i: u64, j: u64) -> f64 {
        let h = |salt: u64| {
            splitmix64(
                seed ^ splitmix64(
                    i.wrapping_mul(0x9E37_79B9_7F4A_7C15) ^ splitmix64(j ^ (salt << 32)),
                ),
            )
        };
        // 53 random bits: uniform on [0, 1).
        let unit = |x: u64| (x >> 11) as f64 * (1.0 / (1u64 << 53) as f64);
        match self.kind {
            VaryKind::Grid { lo, .. } => lo,
            VaryKind::Uniform { lo, hi } => lo + (hi - lo) * unit(h(0)),
            VaryKind::Normal { mu, sd } => {
                // Box-Muller; 1 - u in (0, 1] keeps the logarithm finite.
                let u1 = 1.0 - unit(h(0));
                let u2 = unit(h(1));
                let z =
                    libm::sqrt(-2.0 * libm::log(u1)) * libm::cos(2.0 * core::f64::consts::PI * u2);
                mu + sd * z
            }
        }
    }
}

/// A path is `key(.key | [index])*`.
fn check_path(field: &str, path: &str) -> Result<()> {
    parse_path(path)
        .map(|_| ())
        .map_err(|m| Error::invalid(field, m))
}

/// One step of a field path.
pub(super) enum Step<'a> {
    /// `.key` (or the first key).
    Key(&'a str),
    /// `[index]`.
    Index(usize),
}

/// The steps of a field path `key(.key | [index])*`.
pub(super) fn parse_path(path: &str) -> std::result::Result<Vec<Step<'_>>, String> {
    let mut out = Vec::new();
    for part in path.split('.') {
        let (key, mut rest) = match part.find('[') {
            Some(b) => (&part[..b], &part[b..]),
            None => (part, ""),
        };
        if key.is_empty()
            || !key
                .chars()
                .all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '-')
        {
            return Err(format!(
                "'{path}' is not a field path like controller.gains[1]"
            ));
        }
        out.push(Step::Key(key));
        while !rest.is_empty() {
            let close = rest
                .find(']')
                .ok_or_else(|| format!("'{path}': unclosed '['"))?;
            let i: usize = rest[1..close].trim().parse().map_err(|_| {
                format!(
                    "'{path}': index '{}' is not a whole number",
                    &rest[1..close]
                )
            })?;
            out.push(Step::Index(i));
            rest = &rest[close + 1..];
            if !rest.is_empty() && !rest.starts_with('[') {
                return Err(format!(
                    "'{path}' is not a field path like controller.gains[1]"
                ));
            }
        }
    }
    Ok(out)
}

/// Sets the number at `path` in a scenario table. The path must lead to a
/// number (integer fields take whole values only) or to a missing key of an
/// existing table (an optional field left at its default).
pub fn set_number(table: &mut toml::Table, path: &str, x: f64) -> Result<()> {
    let steps = parse_path(path).map_err(|m| Error::invalid(path, m))?;
    set_in_table(table, &steps, x).map_err(|m| Error::invalid(path, m))
}

fn set_in_table(
    t: &mut toml::Table,
    steps: &[Step<'_>],
    x: f64,
) -> std::result::Result<(), String> {
    let Some(Step::Key(k)) = steps.first() else {
        return Err("a path step after a table must be a key".into());
    };
    match t.get_mut(*k) {
        Some(v) => set_in_value(v, &steps[1..], x),
        None if steps.len() == 1 => {
            t.insert((*k).to_string(), toml::Value::Float(x));
            Ok(())
        }
        None => Err(format!("the scenario has no '{k}'")),
    }
}

fn set_in_value(
    v: &mut toml::Value,
    steps: &[Step<'_>],
    x: f64,
) -> std::result::Result<(), String> {
    match (steps.first(), v) {
        (None, toml::Value::Float(f)) => {
            *f = x;
            Ok(())
        }
        (None, toml::Value::Integer(n)) => {
            if x.fract() != 0.0 || x.abs() > 9.0e15 {
                return Err(format!("a whole number is needed here, not {x}"));
            }
            *n = x as i64;
            Ok(())
        }
        (None, other) => Err(format!("is not a number (it is {})", other.type_str())),
        (Some(Step::Key(_)), toml::Value::Table(t)) => set_in_table(t, steps, x),
        (Some(Step::Index(i)), toml::Value::Array(a)) => {
            let len = a.len();
            match a.get_mut(*i) {
                Some(v) => set_in_value(v, &steps[1..], x),
                None => Err(format!(
                    "index {i} is out of range (the list has {len} values)"
                )),
            }
        }
        (Some(Step::Key(k)), _) => Err(format!("'{k}': not inside a table")),
        (Some(Step::Index(i)), _) => Err(format!("[{i}]: not a list")),
    }
}
