//! The library's one error type.

use thiserror::Error;

/// Everything the library can refuse or fail at.
///
/// Every variant that comes from user input names the argument or field it is
/// about, so a caller can print one line that tells the user what to fix.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum Error {
    /// An input value is not acceptable (`field: reason`).
    #[error("{field}: {reason}")]
    Invalid {
        /// The argument or field the problem is in (e.g. `den`,
        /// `controller.gamma`, `plant.order[2]`), as a typed path.
        field: FieldPath,
        /// What is wrong with it, in a few words.
        reason: String,
    },
    /// Text that could not be read as the expected format (e.g. TOML syntax),
    /// with the line where it can be named.
    #[error("{0}")]
    Syntax(String),
    /// A transfer function whose numerator degree exceeds its denominator degree.
    #[error("transfer function is improper: numerator degree {num} > denominator degree {den}")]
    Improper {
        /// Degree of the numerator.
        num: usize,
        /// Degree of the denominator.
        den: usize,
    },
    /// The paper's feedthrough `d = c (A + I)^-1 b` (eq. 20) is undefined because `A + I` is singular.
    #[error("d = c (A + I)^-1 b is undefined: A + I is singular (a pole at z = -1)")]
    SingularFeedthrough,
    /// A quantity is unbounded or undefined because of poles on the unit circle.
    #[error("{what} is undefined: the system has poles on the unit circle")]
    UnitCirclePoles {
        /// The quantity that could not be computed.
        what: String,
    },
    /// A numerical routine did not converge.
    #[error("{0} did not converge")]
    NotConverged(String),
    /// The problem is too ill-conditioned for a trustworthy answer.
    #[error("ill-conditioned: {0}")]
    IllConditioned(String),
    /// The request cannot be satisfied (with the reason).
    #[error("infeasible: {0}")]
    Infeasible(String),
}

impl Error {
    /// Shorthand for [`Error::Invalid`]; `field` is a [`FieldPath`] or its
    /// dotted spelling (`"plant.basis[2]"`).
    pub fn invalid(field: impl Into<FieldPath>, reason: impl Into<String>) -> Self {
        Error::Invalid {
            field: field.into(),
            reason: reason.into(),
        }
    }
}

/// One step of a [`FieldPath`].
#[derive(Debug, Clone, PartialEq, Eq, Hash)]
pub enum Segment {
    /// A field name (`plant`, `gains`), or an argument's name as its caller
    /// spells it (`den`, `--kp`).
    Field(String),
    /// An index into a list, as the message writes it (the positions of
    /// docs/scenario-format.md's messages count from 1, `plant.basis[2]`; a
    /// study's TOML path counts from 0, `controller.gains[0]`).
    Index(usize),
    /// A key of a table whose keys are the user's own names (`params.a1`).
    Key(String),
}

/// Where in the input a problem is: a path of field names, indices and keys,
/// shown as the scenario file spells it (`plant.order[2]`,
/// `controller.basis[1][3]`, `plant.params.a1`).
///
/// Built from today's dotted spellings with `From<&str>` / `From<String>`
/// (so a caller writes `Error::invalid("controller.gamma", ..)`), or with the
/// builder methods ([`FieldPath::field`], [`FieldPath::index`],
/// [`FieldPath::key`]); either way it displays as the text it was made from.
#[derive(Debug, Clone, PartialEq, Eq, Hash, Default)]
pub struct FieldPath(Vec<Segment>);

impl FieldPath {
    /// The empty path (displays as nothing).
    pub fn root() -> Self {
        FieldPath(Vec::new())
    }

    /// A path of one field name.
    pub fn new(name: impl Into<String>) -> Self {
        FieldPath(vec![Segment::Field(name.into())])
    }

    /// The path with a field name appended (`plant` -> `plant.basis`).
    pub fn field(mut self, name: impl Into<String>) -> Self {
        self.0.push(Segment::Field(name.into()));
        self
    }

    /// The path with an index appended (`plant.basis` -> `plant.basis[2]`).
    pub fn index(mut self, i: usize) -> Self {
        self.0.push(Segment::Index(i));
        self
    }

    /// The path with a table key appended (`plant.params` -> `plant.params.a1`).
    pub fn key(mut self, k: impl Into<String>) -> Self {
        self.0.push(Segment::Key(k.into()));
        self
    }

    /// The segments, outermost first.
    pub fn segments(&self) -> &[Segment] {
        &self.0
    }

    /// Whether the path is `prefix` or lies inside it (`controller.gains[2]`
    /// starts with `controller.gains`).
    pub fn starts_with(&self, prefix: &FieldPath) -> bool {
        self.0.len() >= prefix.0.len() && self.0[..prefix.0.len()] == prefix.0[..]
    }

    /// Parses a dotted spelling: names separated by `.`, each followed by any
    /// `[n]` indices. Text that does not read as such a path (an argument
    /// described in words, `vary controller.gamma`) is kept as one field, so
    /// that every text displays as itself.
    fn parse(s: &str) -> Self {
        // Kept only if it displays as the text (`x[01]` would not).
        match Self::parse_dotted(s) {
            Some(p) if p.displays_as(s) => p,
            _ => FieldPath::new(s),
        }
    }

    /// Whether the path's display is `s`.
    fn displays_as(&self, s: &str) -> bool {
        let shown = self.to_string();
        shown == s
    }

    fn parse_dotted(s: &str) -> Option<Self> {
        let mut out = Vec::new();
        for part in s.split('.') {
            let (name, mut rest) = match part.find('[') {
                Some(i) => (&part[..i], &part[i..]),
                None => (part, ""),
            };
            let plain = !name.is_empty()
                && name
                    .chars()
                    .all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '-');
            if !plain {
                return None;
            }
            out.push(Segment::Field(name.to_string()));
            while !rest.is_empty() {
                let close = rest.find(']')?;
                let n: usize = rest.get(1..close)?.parse().ok()?;
                out.push(Segment::Index(n));
                rest = &rest[close + 1..];
                if !rest.is_empty() && !rest.starts_with('[') {
                    return None;
                }
            }
        }
        Some(FieldPath(out))
    }
}

impl std::fmt::Display for FieldPath {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        for (i, s) in self.0.iter().enumerate() {
            match s {
                Segment::Field(n) | Segment::Key(n) => {
                    if i > 0 {
                        f.write_str(".")?;
                    }
                    f.write_str(n)?;
                }
                Segment::Index(n) => write!(f, "[{n}]")?,
            }
        }
        Ok(())
    }
}

impl From<&str> for FieldPath {
    fn from(s: &str) -> Self {
        FieldPath::parse(s)
    }
}

impl From<String> for FieldPath {
    fn from(s: String) -> Self {
        FieldPath::parse(&s)
    }
}

impl From<&String> for FieldPath {
    fn from(s: &String) -> Self {
        FieldPath::parse(s)
    }
}

impl PartialEq<str> for FieldPath {
    fn eq(&self, other: &str) -> bool {
        *self == FieldPath::parse(other)
    }
}

impl PartialEq<&str> for FieldPath {
    fn eq(&self, other: &&str) -> bool {
        *self == FieldPath::parse(other)
    }
}

/// The library's result type.
pub type Result<T, E = Error> = core::result::Result<T, E>;

/// Checks that every value is finite, naming the field and the index of the first bad one.
pub fn check_finite(field: &str, values: &[f64]) -> Result<()> {
    match values.iter().position(|v| !v.is_finite()) {
        None => Ok(()),
        Some(i) => Err(Error::invalid(
            field,
            format!("value {} at position {} is not finite", values[i], i + 1),
        )),
    }
}
