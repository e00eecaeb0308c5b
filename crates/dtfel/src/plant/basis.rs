//! Basis families for an unknown structure (docs/plants.md): a Gaussian
//! radial-basis grid and the monomials up to a degree, expanded at load time
//! into ordinary basis expressions, so that the rest of the simulator sees
//! plain basis functions.

use crate::error::{Error, Result};
use serde::{Deserialize, Serialize};

/// Most basis functions after expansion.
pub const MAX_EXPANDED: usize = 64;

/// A Gaussian radial-basis family: centres on a grid, one width.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RbfFamily {
    /// The expressions the functions read (e.g. `["x1", "u1"]`).
    pub inputs: Vec<String>,
    /// Lowest centre per input.
    pub lo: Vec<f64>,
    /// Highest centre per input.
    pub hi: Vec<f64>,
    /// Centres per input.
    pub n: Vec<usize>,
    /// `exp(-|z - c|^2 / (2 width^2))`, `width > 0`.
    pub width: f64,
}

/// Every monomial of the inputs of total degree `0..=degree`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PolyFamily {
    /// The expressions the monomials multiply.
    pub inputs: Vec<String>,
    /// Highest total degree.
    pub degree: u32,
}

/// One entry of a `basis` list: an expression or a family.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(untagged)]
pub enum BasisEntry {
    /// One basis function.
    Expr(String),
    /// A radial-basis family.
    Rbf {
        /// The family.
        rbf: RbfFamily,
    },
    /// A polynomial family.
    Poly {
        /// The family.
        poly: PolyFamily,
    },
}

impl BasisEntry {
    /// A short description: the expression, or the family and its size.
    pub fn describe(&self) -> String {
        match self {
            BasisEntry::Expr(s) => s.clone(),
            BasisEntry::Rbf { rbf } => format!(
                "rbf({}; {} centres)",
                rbf.inputs.join(", "),
                rbf.n.iter().product::<usize>()
            ),
            BasisEntry::Poly { poly } => {
                format!("poly({}; degree {})", poly.inputs.join(", "), poly.degree)
            }
        }
    }
}

impl From<&str> for BasisEntry {
    fn from(s: &str) -> Self {
        BasisEntry::Expr(s.to_string())
    }
}

impl From<String> for BasisEntry {
    fn from(s: String) -> Self {
        BasisEntry::Expr(s)
    }
}

fn num(x: f64) -> String {
    // Debug formatting round-trips exactly; parenthesised for signs.
    format!("({x:?})")
}

impl RbfFamily {
    fn expand(&self, field: &str, out: &mut Vec<String>) -> Result<()> {
        let d = self.inputs.len();
        if d == 0 {
            return Err(Error::invalid(
                format!("{field}.inputs"),
                "at least one input",
            ));
        }
        for (name, len) in [
            ("lo", self.lo.len()),
            ("hi", self.hi.len()),
            ("n", self.n.len()),
        ] {
            if len != d {
                return Err(Error::invalid(
                    format!("{field}.{name}"),
                    format!("has {len} values for {d} inputs"),
                ));
            }
        }
        if !(self.width.is_finite() && self.width > 0.0) {
            return Err(Error::invalid(
                format!("{field}.width"),
                format!("{} must be a positive number", self.width),
            ));
        }
        for j in 0..d {
            if !(self.lo[j].is_finite() && self.hi[j].is_finite() && self.lo[j] <= self.hi[j]) {
                return Err(Error::invalid(
                    format!("{field}.lo"),
                    format!("[{}, {}] is not an interval", self.lo[j], self.hi[j]),
                ));
            }
            if self.n[j] == 0 {
                return Err(Error::invalid(
                    format!("{field}.n"),
                    "every n must be at least 1",
                ));
            }
        }
        let total = self.n.iter().try_fold(1usize, |a, &b| a.checked_mul(b));
        if total.is_none_or(|t| out.len() + t > MAX_EXPANDED) {
            return Err(Error::invalid(
                field,
                format!("expands beyond {MAX_EXPANDED} basis functions"),
            ));
        }
        let centre = |j: usize, i: usize| {
            if self.n[j] == 1 {
                0.5 * (self.lo[j] + self.hi[j])
            } else {
                self.lo[j] + i as f64 * (self.hi[j] - self.lo[j]) / (self.n[j] - 1) as f64
            }
        };
        let two_w2 = 2.0 * self.width * self.width;
        // The last input varies fastest.
        let mut idx = vec![0usize; d];
        loop {
            let terms: Vec<String> = (0..d)
                .map(|j| format!("(({}) - {})^2", self.inputs[j], num(centre(j, idx[j]))))
                .collect();
            out.push(format!("exp(-({}) / {})", terms.join(" + "), num(two_w2)));
            let mut j = d;
            loop {
                if j == 0 {
                    return Ok(());
                }
                j -= 1;
                idx[j] += 1;
                if idx[j] < self.n[j] {
                    break;
                }
                idx[j] = 0;
            }
        }
    }
}

impl PolyFamily {
    fn expand(&self, field: &str, out: &mut Vec<String>) -> Result<()> {
        let d = self.inputs.len();
        if d == 0 {
            return Err(Error::invalid(
                format!("{field}.inputs"),
                "at least one input",
            ));
        }
        // Exponent vectors of total degree t, first input's power highest first.
        fn rec(d: usize, t: u32, prefix: &mut Vec<u32>, all: &mut Vec<Vec<u32>>, cap: usize) {
            if all.len() > cap {
                return;
            }
            if prefix.len() == d - 1 {
                prefix.push(t);
                all.push(prefix.clone());
                prefix.pop();
                return;
            }
            for p in (0..=t).rev() {
                prefix.push(p);
                rec(d, t - p, prefix, all, cap);
                prefix.pop();
            }
        }
        let mut all = Vec::new();
        for t in 0..=self.degree.min(64) {
            rec(d, t, &mut Vec::new(), &mut all, MAX_EXPANDED);
        }
        if self.degree > 64 || out.len() + all.len() > MAX_EXPANDED {
            return Err(Error::invalid(
                field,
                format!("expands beyond {MAX_EXPANDED} basis functions"),
            ));
        }
        for e in all {
            let factors: Vec<String> = e
                .iter()
                .zip(&self.inputs)
                .filter(|(p, _)| **p > 0)
                .map(|(p, x)| {
                    if *p == 1 {
                        format!("({x})")
                    } else {
                        format!("({x})^{p}")
                    }
                })
                .collect();
            out.push(if factors.is_empty() {
                "1".into()
            } else {
                factors.join("*")
            });
        }
        Ok(())
    }
}

/// Expands a basis list in place: families become their functions, in order.
/// `field` names the list (`plant.basis`, `controller.basis`).
pub fn expand(field: &str, entries: &[BasisEntry]) -> Result<Vec<String>> {
    let mut out = Vec::new();
    for (i, e) in entries.iter().enumerate() {
        match e {
            BasisEntry::Expr(s) => out.push(s.clone()),
            BasisEntry::Rbf { rbf } => rbf.expand(&format!("{field}[{i}].rbf"), &mut out)?,
            BasisEntry::Poly { poly } => poly.expand(&format!("{field}[{i}].poly"), &mut out)?,
        }
    }
    Ok(out)
}
