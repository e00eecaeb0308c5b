//! A stable-toolchain fuzz driver for the dtfel targets (no libFuzzer, no
//! nightly): seeded PRNG, mutation of a corpus directory's files (byte flips,
//! insertions, deletions, chunk repeats, splicing, dictionary tokens,
//! "interesting" numbers), random structured generation per target, and a
//! crude feedback (inputs with a new behaviour signature join the pool).
//!
//! ```text
//! cargo run --release --features stable --bin fuzz -- <scenario|expr|spr> [--seconds N] [--seed S]
//!        [--corpus DIR] [--artifacts DIR] [--max-len BYTES]
//! cargo run --release --features stable --bin fuzz -- <target> --replay FILE...
//! ```
//!
//! Panics are caught with `catch_unwind`; each distinct one (by message
//! shape) is saved to `artifacts/<target>/crash-<hash>` with its message in
//! `crash-<hash>.txt`. The input being run is also kept in
//! `artifacts/<target>/.current`, so an abort (e.g. a stack overflow, which
//! cannot be caught) leaves it behind; `fuzz/run.sh` restarts and saves it.
//! Inputs taking more than 2 s are saved as `slow-<hash>`.

use std::collections::HashSet;
use std::io::Write;
use std::panic::{AssertUnwindSafe, catch_unwind};
use std::path::{Path, PathBuf};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

/// xoshiro256** seeded by splitmix64.
struct Rng([u64; 4]);

impl Rng {
    fn new(seed: u64) -> Self {
        let mut z = seed;
        let mut next = || {
            z = z.wrapping_add(0x9e3779b97f4a7c15);
            let mut x = z;
            x = (x ^ (x >> 30)).wrapping_mul(0xbf58476d1ce4e5b9);
            x = (x ^ (x >> 27)).wrapping_mul(0x94d049bb133111eb);
            x ^ (x >> 31)
        };
        Rng([next(), next(), next(), next()])
    }
    fn u64(&mut self) -> u64 {
        let s = &mut self.0;
        let r = s[1].wrapping_mul(5).rotate_left(7).wrapping_mul(9);
        let t = s[1] << 17;
        s[2] ^= s[0];
        s[3] ^= s[1];
        s[1] ^= s[2];
        s[0] ^= s[3];
        s[2] ^= t;
        s[3] = s[3].rotate_left(45);
        r
    }
    fn below(&mut self, n: usize) -> usize {
        if n == 0 {
            0
        } else {
            (self.u64() % n as u64) as usize
        }
    }
    fn f64(&mut self) -> f64 {
        (self.u64() >> 11) as f64 / (1u64 << 53) as f64
    }
    fn chance(&mut self, p: f64) -> bool {
        self.f64() < p
    }
    fn pick<'a, T>(&mut self, v: &'a [T]) -> &'a T {
        &v[self.below(v.len())]
    }
    /// A log-uniform magnitude in `[10^lo, 10^hi]` with a random sign.
    fn logu(&mut self, lo: f64, hi: f64) -> f64 {
        let m = 10f64.powf(lo + (hi - lo) * self.f64());
        if self.chance(0.5) { m } else { -m }
    }
}

const INTERESTING: &[&str] = &[
    "0",
    "-0",
    "1",
    "-1",
    "0.5",
    "-0.5",
    "2",
    "1e-8",
    "1e8",
    "1e308",
    "-1e308",
    "1e-308",
    "5e-324",
    "1e309",
    "nan",
    "NaN",
    "inf",
    "-inf",
    "+inf",
    "9007199254740993",
    "18446744073709551615",
    "18446744073709551616",
    "-9223372036854775808",
    "4294967296",
    "0.999999",
    "1.000001",
    "1e400",
    "-1e-400",
    "3.14159",
    "0x10",
    "1_000",
    ".5",
    "5.",
    "1e",
    "",
];

fn dictionary(target: &str) -> &'static [&'static str] {
    match target {
        "scenario" => &[
            "name",
            "steps",
            "divergence_limit",
            "[plant]",
            "order",
            "known",
            "basis",
            "theta",
            "initial",
            "[reference]",
            "kind",
            "constant",
            "step",
            "sine",
            "square",
            "expr",
            "csv",
            "value",
            "amplitude",
            "start",
            "initial",
            "period",
            "phase",
            "offset",
            "file",
            "column",
            "[disturbance]",
            "none",
            "pulse",
            "noise",
            "seed",
            "end",
            "[controller]",
            "law",
            "fel",
            "composite",
            "oracle",
            "normalized-gradient",
            "augmented-fel",
            "inverse-model",
            "fixed",
            "gains",
            "d",
            "\"paper\"",
            "\"spr\"",
            "alpha",
            "gamma",
            "mu",
            "spr_margin",
            "aux",
            "theta0",
            "normalize",
            "leakage",
            "projection",
            "min",
            "max",
            "dead_zone",
            "u_limits",
            "[output]",
            "every",
            " = ",
            "\n",
            "[",
            "]",
            "{",
            "}",
            ",",
            "\"",
            "'",
            "#",
            "true",
            "false",
            "[[plant]]",
            "\"x1\"",
            "\"sin(u1)\"",
            "\"-0.5*x1\"",
            "[[1, 0], [0, 1]]",
            "[0.8, 1.0]",
            "\"\"",
            "\"\"\"",
            "1979-05-27",
            "inf",
            "nan",
            "-inf",
            "\\u0000",
            "\\",
            "\r\n",
            "\t",
            "=",
            "a.b.c",
            "\u{feff}",
            "é",
            "[plant.x]",
        ],
        "expr" => &[
            "x1", "x2", "x3", "x4", "x17", "y1", "y2", "y64", "y65", "u1", "u3", "u64", "u99", "k",
            "pi", "e", "x0", "y0", "sin(", "cos(", "tan(", "exp(", "log(", "sqrt(", "abs(",
            "tanh(", "(", ")", "+", "-", "*", "/", "^", " ", "1e308", "1e-308", "0", ".5", "5.",
            "1.2.3", "2^-1", "-(", "^-", "--", "**", "PI", "E", "sinh(", "foo", "_", "x1_",
            "\u{e9}", "\t", "\n", "1e400", "0.0001", "1e-320", ",", "!", "|", "&&", "==", "=", "<",
            "if", "atan2(", "min(", "x01",
        ],
        _ => &[
            " ", ",", "\n", "0", "1", "-1", "0.5", "1e-8", "1e8", "0.999999", "nan", "inf",
        ],
    }
}

fn mutate(rng: &mut Rng, target: &str, input: &[u8], pool: &[Vec<u8>], max_len: usize) -> Vec<u8> {
    let mut v = input.to_vec();
    let rounds = 1 + rng.below(4);
    for _ in 0..rounds {
        match rng.below(11) {
            0 if !v.is_empty() => {
                let i = rng.below(v.len());
                v[i] ^= 1 << rng.below(8);
            }
            1 if !v.is_empty() => {
                let i = rng.below(v.len());
                v[i] = rng.u64() as u8;
            }
            2 => {
                let i = rng.below(v.len() + 1);
                v.insert(i, *rng.pick(b" \n=[]{}\",.-+0123456789eE()x"));
            }
            3 if !v.is_empty() => {
                let i = rng.below(v.len());
                let n = 1 + rng.below((v.len() - i).min(16));
                v.drain(i..i + n);
            }
            4 if !v.is_empty() => {
                // Repeat a chunk (deep nesting, long lists).
                let i = rng.below(v.len());
                let n = 1 + rng.below((v.len() - i).min(8));
                let chunk = v[i..i + n].to_vec();
                let times = if rng.chance(0.1) {
                    1000 + rng.below(20_000)
                } else {
                    1 + rng.below(20)
                };
                let mut rep = Vec::new();
                for _ in 0..times {
                    rep.extend_from_slice(&chunk);
                }
                v.splice(i..i, rep);
            }
            5 if !pool.is_empty() => {
                // Splice with another pool entry.
                let o = rng.pick(pool);
                if !o.is_empty() {
                    let a = rng.below(v.len() + 1);
                    let b = rng.below(o.len());
                    let e = b + rng.below(o.len() - b) + 1;
                    v.truncate(a);
                    v.extend_from_slice(&o[b..e]);
                }
            }
            6 | 7 => {
                // Replace a number token with an interesting number.
                let s = String::from_utf8_lossy(&v).into_owned();
                let spans = number_spans(&s);
                if !spans.is_empty() {
                    let (a, b) = *rng.pick(&spans);
                    let rep = if rng.chance(0.5) {
                        rng.pick(INTERESTING).to_string()
                    } else {
                        let x = rng.logu(-10.0, 10.0);
                        if rng.chance(0.5) {
                            format!("{x}")
                        } else {
                            format!("{x:e}")
                        }
                    };
                    let mut out = s[..a].to_string();
                    out.push_str(&rep);
                    out.push_str(&s[b..]);
                    v = out.into_bytes();
                }
            }
            8 => {
                let i = rng.below(v.len() + 1);
                let tok = rng.pick(dictionary(target));
                v.splice(i..i, tok.bytes());
            }
            9 if !v.is_empty() => {
                // Swap two lines.
                let s = String::from_utf8_lossy(&v).into_owned();
                let mut lines: Vec<&str> = s.split('\n').collect();
                if lines.len() > 1 {
                    let a = rng.below(lines.len());
                    let b = rng.below(lines.len());
                    lines.swap(a, b);
                    v = lines.join("\n").into_bytes();
                }
            }
            _ => {
                // Duplicate a line (duplicate keys, repeated sections).
                let s = String::from_utf8_lossy(&v).into_owned();
                let lines: Vec<&str> = s.split('\n').collect();
                let l = rng.pick(&lines).to_string();
                let mut out = lines.iter().map(|s| s.to_string()).collect::<Vec<_>>();
                let at = rng.below(out.len() + 1);
                out.insert(at, l);
                v = out.join("\n").into_bytes();
            }
        }
    }
    v.truncate(max_len);
    v
}

fn number_spans(s: &str) -> Vec<(usize, usize)> {
    let b = s.as_bytes();
    let mut out = Vec::new();
    let mut i = 0;
    while i < b.len() {
        if b[i].is_ascii_digit() {
            let st = i;
            while i < b.len()
                && (b[i].is_ascii_digit() || b[i] == b'.' || b[i] == b'e' || b[i] == b'E')
            {
                i += 1;
            }
            out.push((st, i));
        } else {
            i += 1;
        }
    }
    out
}

// ------------------------------------------------------------ generators

fn fmt_num(rng: &mut Rng, x: f64) -> String {
    match rng.below(3) {
        0 => format!("{x:e}"),
        _ => format!("{x}"),
    }
}

fn gen_spr(rng: &mut Rng) -> Vec<u8> {
    use num_complex::Complex64 as C;
    let n = match rng.below(10) {
        0 => rng.below(3),
        1..=5 => 1 + rng.below(6),
        6 | 7 => 6 + rng.below(10),
        _ => 15 + rng.below(26),
    };
    let family = rng.below(9);
    let poly_from = |roots: &[C], gain: f64| -> Vec<f64> {
        let mut c = vec![C::new(1.0, 0.0)];
        for &r in roots {
            let mut next = vec![C::new(0.0, 0.0); c.len() + 1];
            for (i, &ci) in c.iter().enumerate() {
                next[i] += ci;
                next[i + 1] -= ci * r;
            }
            c = next;
        }
        c.into_iter().map(|x| x.re * gain).collect()
    };
    let roots_in = |rng: &mut Rng, n: usize, rmax: f64| -> Vec<C> {
        let mut r = Vec::new();
        while r.len() < n {
            let rad = rmax * rng.f64().sqrt();
            if r.len() + 1 < n && rng.chance(0.6) {
                let z = C::from_polar(rad, PI_F * rng.f64());
                r.push(z);
                r.push(z.conj());
            } else {
                r.push(C::new(if rng.chance(0.5) { rad } else { -rad }, 0.0));
            }
        }
        r
    };
    let (num, den): (Vec<f64>, Vec<f64>) = match family {
        0 => {
            // Random coefficients, log-uniform magnitudes.
            let lo = -(rng.below(9) as f64);
            let hi = rng.below(9) as f64;
            let den: Vec<f64> = (0..=n).map(|_| rng.logu(lo, hi)).collect();
            let m = rng.below(n + 1);
            let num: Vec<f64> = (0..=m).map(|_| rng.logu(lo, hi)).collect();
            (num, den)
        }
        1 => {
            // Stable poles, random numerator.
            let den = poly_from(&roots_in(rng, n, 0.99), 1.0);
            let num: Vec<f64> = (0..=n).map(|_| rng.f64() * 4.0 - 2.0).collect();
            (num, den)
        }
        2 => {
            // Poles at radius 0.999999 (and nearby).
            let mut r = roots_in(rng, n.saturating_sub(2), 0.9);
            let z = C::from_polar(
                1.0 - 10f64.powi(-(rng.below(10) as i32) - 1),
                PI_F * rng.f64(),
            );
            r.push(z);
            r.push(z.conj());
            let den = poly_from(&r, 1.0);
            let k = den.len();
            let num: Vec<f64> = (0..k).map(|_| rng.f64() * 2.0 - 0.5).collect();
            (num, den)
        }
        3 => {
            // Repeated poles (double, triple) inside.
            let z = C::new(rng.f64() * 1.8 - 0.9, 0.0);
            let mult = 2 + rng.below(3);
            let mut r = vec![z; mult];
            r.extend(roots_in(rng, n.saturating_sub(mult), 0.8));
            let den = poly_from(&r, 1.0);
            let num: Vec<f64> = (0..den.len()).map(|_| rng.f64() * 2.0 - 1.0).collect();
            (num, den)
        }
        4 => {
            // Near-cancelling pole/zero pairs.
            let poles = roots_in(rng, n.max(1), 0.95);
            let mut zeros: Vec<C> = poles
                .iter()
                .map(|&p| p * (1.0 + rng.logu(-12.0, -3.0)))
                .collect();
            zeros.truncate(poles.len());
            let den = poly_from(&poles, 1.0);
            let num = poly_from(&zeros, rng.logu(-2.0, 2.0));
            (num, den)
        }
        5 => {
            // Shift to the SPR boundary: H + c with c near -min Re H (found by
            // coarse sampling here; the library must decide exactly).
            let den = poly_from(&roots_in(rng, n.max(1), 0.9), 1.0);
            let mut num: Vec<f64> = vec![0.0; den.len()];
            let m = 1 + rng.below(den.len());
            for c in num.iter_mut().skip(den.len() - m) {
                *c = rng.f64() * 2.0 - 1.0;
            }
            let mut minre = f64::INFINITY;
            for i in 0..=512 {
                let t = PI_F * i as f64 / 512.0;
                let z = C::from_polar(1.0, t);
                let ev = |c: &[f64]| c.iter().fold(C::new(0.0, 0.0), |a, &x| a * z + x);
                minre = minre.min((ev(&num) / ev(&den)).re);
            }
            let shift = -minre + rng.logu(-12.0, -2.0);
            for (a, b) in num.iter_mut().zip(&den) {
                *a += shift * b;
            }
            (num, den)
        }
        6 => {
            // z^n + c and friends (symmetric root sets that stall QR).
            let mut den = vec![0.0; n.max(1) + 1];
            den[0] = 1.0;
            *den.last_mut().unwrap() = rng
                .pick(&[0.5, -0.5, 0.9, 1e-8, 0.999999, 1.0, -1.0, 2.0])
                .to_owned();
            if rng.chance(0.3) && den.len() > 2 {
                let k = 1 + rng.below(den.len() - 2);
                den[k] = rng.logu(-9.0, 0.0);
            }
            let num = if rng.chance(0.5) {
                vec![1.0]
            } else {
                den.iter().map(|c| c * 2.0).collect()
            };
            (num, den)
        }
        7 => {
            // Unit-circle poles (PR candidates) with positive residues.
            let mut r = roots_in(rng, n.saturating_sub(2), 0.8);
            r.push(C::new(1.0, 0.0));
            if rng.chance(0.5) {
                r.push(C::new(-1.0, 0.0));
            }
            let den = poly_from(&r, 1.0);
            let num = {
                let mut c = den.clone();
                for x in c.iter_mut() {
                    *x += rng.f64() * 0.2;
                }
                c
            };
            (num, den)
        }
        _ => {
            // Scaled: a stable H with coefficients scaled by 10^k.
            let den = poly_from(&roots_in(rng, n.max(1), 0.9), rng.logu(-8.0, 8.0));
            let num: Vec<f64> = (0..den.len()).map(|_| rng.logu(-8.0, 8.0)).collect();
            (num, den)
        }
    };
    let line = |rng: &mut Rng, v: &[f64]| {
        v.iter()
            .map(|&x| fmt_num(rng, x))
            .collect::<Vec<_>>()
            .join(" ")
    };
    format!("{}\n{}\n", line(rng, &num), line(rng, &den)).into_bytes()
}

const PI_F: f64 = std::f64::consts::PI;

fn gen_expr(rng: &mut Rng, depth: usize) -> String {
    let leaf = |rng: &mut Rng| -> String {
        match rng.below(8) {
            0 => format!("x{}", 1 + rng.below(4)),
            1 => format!("y{}", 1 + rng.below(66)),
            2 => format!("u{}", 1 + rng.below(66)),
            3 => "k".into(),
            4 => "pi".into(),
            5 => rng
                .pick(&[
                    "0", "1", "2", "0.5", ".5", "3.", "1e-3", "2.5e2", "1e308", "7",
                ])
                .to_string(),
            _ => format!("{}", (rng.f64() * 10.0 * 1000.0).round() / 1000.0),
        }
    };
    if depth == 0 || rng.chance(0.3) {
        return leaf(rng);
    }
    let a = gen_expr(rng, depth - 1);
    match rng.below(7) {
        0 => format!("{}({a})", rng.pick(&dtfel::plant::expr::FUNCTIONS)),
        1 => format!("-{a}"),
        2 => format!("({a})"),
        _ => {
            let b = gen_expr(rng, depth - 1);
            let op = rng.pick(&["+", "-", "*", "/", "^"]);
            let sp = if rng.chance(0.5) { " " } else { "" };
            format!("{a}{sp}{op}{sp}{b}")
        }
    }
}

fn gen_scenario(rng: &mut Rng) -> Vec<u8> {
    let mut s = String::new();
    let num = |rng: &mut Rng| -> String {
        match rng.below(6) {
            0 => rng.pick(INTERESTING).to_string(),
            1 => format!("{}", rng.below(5)),
            _ => format!("{}", (rng.f64() * 4.0 - 2.0 * 1000.0).round() / 1000.0),
        }
    };
    let order = 1 + rng.below(3);
    if rng.chance(0.8) {
        s += &format!("name = \"g{}\"\n", rng.below(100));
    }
    s += &format!(
        "steps = {}\n",
        rng.pick(&[
            "50",
            "200",
            "0",
            "-1",
            "1e3",
            "\"100\"",
            "18446744073709551615",
            "10000000001",
            "100"
        ])
    );
    if rng.chance(0.2) {
        s += &format!("divergence_limit = {}\n", num(rng));
    }
    s += &format!(
        "[plant]\norder = {}\n",
        if rng.chance(0.9) {
            order.to_string()
        } else {
            num(rng)
        }
    );
    if rng.chance(0.7) {
        s += &format!("known = \"{}\"\n", gen_expr(rng, 3));
    }
    let nb = rng.below(4);
    let basis: Vec<String> = (0..nb)
        .map(|_| format!("\"{}\"", gen_expr(rng, 2)))
        .collect();
    s += &format!("basis = [{}]\n", basis.join(", "));
    let nt = if rng.chance(0.8) { nb } else { rng.below(4) };
    s += &format!(
        "theta = [{}]\n",
        (0..nt).map(|_| num(rng)).collect::<Vec<_>>().join(", ")
    );
    if rng.chance(0.5) {
        let ni = if rng.chance(0.8) { order } else { rng.below(4) };
        s += &format!(
            "initial = [{}]\n",
            (0..ni).map(|_| num(rng)).collect::<Vec<_>>().join(", ")
        );
    }
    if rng.chance(0.8) {
        s += "[reference]\n";
        match rng.below(6) {
            0 => s += &format!("kind = \"constant\"\nvalue = {}\n", num(rng)),
            1 => {
                s += &format!(
                    "kind = \"step\"\namplitude = {}\nstart = {}\n",
                    num(rng),
                    rng.below(100)
                )
            }
            2 => {
                s += &format!(
                    "kind = \"sine\"\namplitude = {}\nperiod = {}\n",
                    num(rng),
                    num(rng)
                )
            }
            3 => s += &format!("kind = \"square\"\nperiod = {}\n", num(rng)),
            4 => {
                s += &format!(
                    "kind = \"expr\"\nexpr = \"{}\"\n",
                    gen_expr(rng, 3).replace('x', "k")
                )
            }
            _ => s += &format!("kind = \"csv\"\nfile = \"{}\"\n", "f".repeat(rng.below(8))),
        }
    }
    if rng.chance(0.6) {
        s += "[disturbance]\n";
        match rng.below(6) {
            0 => s += "kind = \"none\"\n",
            1 => s += &format!("kind = \"constant\"\namplitude = {}\n", num(rng)),
            2 => {
                s += &format!(
                    "kind = \"pulse\"\namplitude = {}\nstart = {}\nend = {}\n",
                    num(rng),
                    rng.below(200),
                    rng.below(200)
                )
            }
            3 => {
                s += &format!(
                    "kind = \"sine\"\namplitude = {}\nperiod = {}\n",
                    num(rng),
                    num(rng)
                )
            }
            4 => {
                s += &format!(
                    "kind = \"noise\"\namplitude = {}\nseed = {}\n",
                    num(rng),
                    rng.below(1000)
                )
            }
            _ => {
                s += &format!(
                    "kind = \"expr\"\nexpr = \"{}\"\n",
                    gen_expr(rng, 2).replace('x', "k")
                )
            }
        }
    }
    s += "[controller]\n";
    let laws = [
        "fel",
        "composite",
        "oracle",
        "normalized-gradient",
        "augmented-fel",
        "inverse-model",
        "fixed",
        "bogus",
    ];
    s += &format!("law = \"{}\"\n", rng.pick(&laws));
    let ng = if rng.chance(0.85) {
        order + rng.below(3)
    } else {
        rng.below(10)
    };
    s += &format!(
        "gains = [{}]\n",
        (0..ng)
            .map(|_| format!("{}", (rng.f64() * 2.0 - 0.5 * 100.0).round() / 100.0))
            .collect::<Vec<_>>()
            .join(", ")
    );
    for (key, p) in [
        ("d", 0.5),
        ("alpha", 0.3),
        ("gamma", 0.5),
        ("mu", 0.2),
        ("aux", 0.1),
        ("theta0", 0.2),
        ("normalize", 0.2),
        ("leakage", 0.2),
        ("dead_zone", 0.2),
        ("u_limits", 0.2),
        ("spr_margin", 0.1),
        ("projection", 0.15),
        ("basis", 0.15),
        ("known", 0.1),
    ] {
        if !rng.chance(p) {
            continue;
        }
        let val = match key {
            "d" => rng
                .pick(&["\"paper\"", "\"spr\"", "0.3", "\"bogus\"", "nan", "[1]"])
                .to_string(),
            "gamma" => match rng.below(3) {
                0 => num(rng),
                1 => format!(
                    "[{}]",
                    (0..nb).map(|_| num(rng)).collect::<Vec<_>>().join(", ")
                ),
                _ => format!(
                    "[{}]",
                    (0..nb)
                        .map(|_| format!(
                            "[{}]",
                            (0..nb).map(|_| num(rng)).collect::<Vec<_>>().join(", ")
                        ))
                        .collect::<Vec<_>>()
                        .join(", ")
                ),
            },
            "aux" | "normalize" => rng.pick(&["true", "false", "1"]).to_string(),
            "theta0" => format!(
                "[{}]",
                (0..nb).map(|_| num(rng)).collect::<Vec<_>>().join(", ")
            ),
            "u_limits" => format!("[{}, {}]", num(rng), num(rng)),
            "projection" => format!(
                "{{ min = [{}], max = [{}] }}",
                (0..nb).map(|_| num(rng)).collect::<Vec<_>>().join(", "),
                (0..nb).map(|_| num(rng)).collect::<Vec<_>>().join(", ")
            ),
            "basis" => format!(
                "[{}]",
                (0..rng.below(8))
                    .map(|_| format!("\"{}\"", gen_expr(rng, 2)))
                    .collect::<Vec<_>>()
                    .join(", ")
            ),
            "known" => format!("\"{}\"", gen_expr(rng, 2)),
            _ => num(rng),
        };
        s += &format!("{key} = {val}\n");
    }
    if rng.chance(0.1) {
        s += &format!("[output]\nevery = {}\n", rng.pick(&["0", "1", "7", "-3"]));
    }
    s.into_bytes()
}

fn generate(rng: &mut Rng, target: &str) -> Vec<u8> {
    match target {
        "spr" => gen_spr(rng),
        "expr" => {
            let d = 1 + rng.below(6);
            gen_expr(rng, d).into_bytes()
        }
        _ => gen_scenario(rng),
    }
}

// ------------------------------------------------------------ driver

fn run_target(target: &str, data: &[u8]) -> u64 {
    match target {
        "scenario" => dtfel_fuzz::scenario(data),
        "expr" => dtfel_fuzz::expr(data),
        "spr" => dtfel_fuzz::spr(data),
        other => {
            eprintln!("unknown target '{other}' (scenario, expr, spr)");
            std::process::exit(2);
        }
    }
}

fn fnv(data: &[u8]) -> u64 {
    let mut h: u64 = 0xcbf29ce484222325;
    for &b in data {
        h ^= b as u64;
        h = h.wrapping_mul(0x100000001b3);
    }
    h
}

fn read_dir_files(dir: &Path) -> Vec<Vec<u8>> {
    let mut out = Vec::new();
    if let Ok(rd) = std::fs::read_dir(dir) {
        let mut paths: Vec<PathBuf> = rd.filter_map(|e| e.ok().map(|e| e.path())).collect();
        paths.sort();
        for p in paths {
            if p.is_file() {
                if let Ok(b) = std::fs::read(&p) {
                    out.push(b);
                }
            }
        }
    }
    out
}

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let Some(target) = args.first().cloned() else {
        eprintln!(
            "usage: fuzz <scenario|expr|spr> [--seconds N] [--seed S] [--corpus DIR] [--artifacts DIR] [--max-len N] [--replay FILE..]"
        );
        std::process::exit(2);
    };
    let here = Path::new(env!("CARGO_MANIFEST_DIR"));
    let mut seconds = 60u64;
    let mut seed = 0u64;
    let mut corpus = here.join("corpus").join(&target);
    let mut artifacts = here.join("artifacts").join(&target);
    let mut max_len = 64 * 1024;
    let mut replay: Vec<PathBuf> = Vec::new();
    let mut i = 1;
    while i < args.len() {
        let val = args.get(i + 1).cloned().unwrap_or_default();
        match args[i].as_str() {
            "--seconds" => seconds = val.parse().expect("--seconds N"),
            "--seed" => seed = val.parse().expect("--seed S"),
            "--corpus" => corpus = PathBuf::from(val),
            "--artifacts" => artifacts = PathBuf::from(val),
            "--max-len" => max_len = val.parse().expect("--max-len N"),
            "--replay" => {
                replay.extend(args[i + 1..].iter().map(PathBuf::from));
                i = args.len();
                continue;
            }
            other => {
                eprintln!("unknown option {other}");
                std::process::exit(2);
            }
        }
        i += 2;
    }

    // Panics: remember the message and location, print nothing.
    let last_panic: Arc<Mutex<String>> = Arc::new(Mutex::new(String::new()));
    {
        let lp = last_panic.clone();
        std::panic::set_hook(Box::new(move |info| {
            let msg = if let Some(s) = info.payload().downcast_ref::<&str>() {
                (*s).to_string()
            } else if let Some(s) = info.payload().downcast_ref::<String>() {
                s.clone()
            } else {
                "unknown panic".into()
            };
            let loc = info
                .location()
                .map(|l| format!("{}:{}", l.file(), l.line()))
                .unwrap_or_default();
            *lp.lock().unwrap() = format!("{loc}: {msg}");
        }));
    }

    if !replay.is_empty() {
        let mut failed = 0;
        for p in &replay {
            let data = std::fs::read(p).expect("read replay file");
            let r = catch_unwind(AssertUnwindSafe(|| run_target(&target, &data)));
            match r {
                Ok(sig) => println!("{}: ok (signature {sig:016x})", p.display()),
                Err(_) => {
                    failed += 1;
                    println!("{}: PANIC {}", p.display(), last_panic.lock().unwrap());
                }
            }
        }
        std::process::exit(if failed > 0 { 1 } else { 0 });
    }

    std::fs::create_dir_all(&artifacts).expect("create artifacts dir");
    let current_path = artifacts.join(".current");
    let mut pool = read_dir_files(&corpus);
    let seeds = pool.len();
    let mut rng = Rng::new(seed ^ 0x5eed_f0f0);
    let mut signatures: HashSet<u64> = HashSet::new();
    let mut crash_kinds: HashSet<String> = HashSet::new();
    let mut crashes = 0u64;
    let mut slow = 0u64;
    let mut execs = 0u64;
    let start = Instant::now();
    let deadline = Duration::from_secs(seconds);
    let mut last_report = Instant::now();
    let mut corpus_iter = 0usize;

    eprintln!(
        "fuzz {target}: {seeds} seed inputs from {}, {seconds} s, seed {seed}",
        corpus.display()
    );
    while start.elapsed() < deadline {
        let data: Vec<u8> = if corpus_iter < pool.len() {
            corpus_iter += 1;
            pool[corpus_iter - 1].clone()
        } else if pool.is_empty() || rng.chance(0.3) {
            generate(&mut rng, &target)
        } else {
            let base = rng.pick(&pool).clone();
            mutate(&mut rng, &target, &base, &pool, max_len)
        };
        if let Ok(mut f) = std::fs::File::create(&current_path) {
            let _ = f.write_all(&data);
        }
        let t0 = Instant::now();
        let r = catch_unwind(AssertUnwindSafe(|| run_target(&target, &data)));
        let took = t0.elapsed();
        execs += 1;
        match r {
            Ok(sig) => {
                if signatures.insert(sig) && pool.len() < 20_000 && data.len() < 8192 {
                    pool.push(data.clone());
                }
            }
            Err(_) => {
                crashes += 1;
                let msg = last_panic.lock().unwrap().clone();
                let kind: String = msg
                    .chars()
                    .filter(|c| !c.is_ascii_digit())
                    .take(160)
                    .collect();
                if crash_kinds.insert(kind) {
                    let h = fnv(&data);
                    let p = artifacts.join(format!("crash-{h:016x}"));
                    std::fs::write(&p, &data).expect("write artifact");
                    std::fs::write(p.with_extension("txt"), format!("{msg}\n"))
                        .expect("write artifact message");
                    eprintln!(
                        "CRASH #{} saved to {}: {msg}",
                        crash_kinds.len(),
                        p.display()
                    );
                }
            }
        }
        if took > Duration::from_secs(2) {
            slow += 1;
            let p = artifacts.join(format!("slow-{:016x}", fnv(&data)));
            let _ = std::fs::write(&p, &data);
            eprintln!(
                "SLOW input ({:.1} s) saved to {}",
                took.as_secs_f64(),
                p.display()
            );
        }
        if last_report.elapsed() > Duration::from_secs(30) {
            last_report = Instant::now();
            eprintln!(
                "  {:>5.0} s  execs {execs}  ({:.0}/s)  pool {}  signatures {}  crashes {crashes} ({} distinct)",
                start.elapsed().as_secs_f64(),
                execs as f64 / start.elapsed().as_secs_f64(),
                pool.len(),
                signatures.len(),
                crash_kinds.len()
            );
        }
    }
    let _ = std::fs::remove_file(&current_path);
    let secs = start.elapsed().as_secs_f64();
    println!(
        "target={target} seconds={secs:.0} execs={execs} crashes={crashes} distinct_crashes={} slow={slow} signatures={} pool={}",
        crash_kinds.len(),
        signatures.len(),
        pool.len()
    );
}
