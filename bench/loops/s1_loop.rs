//! S1 (the paper's Fig. 3) as a hand-written Rust loop: the floor `dtfel simulate`
//! is measured against (bench/compare-loops.sh). Plain `rustc -O`, no crates.
//!
//! `y(k+1) = -0.5 y(k) + 0.1 sin(u(k-1)) + u(k) + w(k)`, reference `sin(2 pi k / 100)`,
//! pulse `w = 0.5` on `400 <= k < 450`; controller: known part `-0.5 y(k)`, basis
//! `sin(u(k-1))`, gains `[0.8, 1.0]` on `[e(k-1), e(k)]`, `Gamma = 0.1`,
//! `alpha = -1` (fel), `d = 0.25` (composite).
//!
//! Usage: s1_loop LAW STEPS [TRACE.csv]  (LAW: fel | composite). Prints the
//! summary (rms, max |e|, final theta^) and, with TRACE, writes k,xd,y,e,u,theta_hat
//! for every step.
use std::f64::consts::PI;
use std::io::Write;

const K1: f64 = 0.8;
const K2: f64 = 1.0;
const GAMMA: f64 = 0.1;
const ALPHA: f64 = -1.0;
const D: f64 = 0.25;

#[inline(always)]
fn xd(k: u64) -> f64 {
    // The period taken out first, as a user's loop over a periodic reference would.
    let m = k % 100;
    (2.0 * PI * m as f64 / 100.0).sin()
}

#[inline(never)]
fn run(composite: bool, steps: u64, trace: &mut Option<std::io::BufWriter<std::fs::File>>) -> (f64, f64, f64) {
    let (mut y, mut u_prev, mut e_prev, mut theta) = (0.0f64, 0.0f64, 0.0f64, 0.0f64);
    let (mut phi_prev, mut ke_prev) = (0.0f64, 0.0f64);
    let (mut sum_sq, mut max_abs) = (0.0f64, 0.0f64);
    let mut xd_next = xd(0);
    let mut done = 0u64;
    for k in 0..steps {
        let xd_k = xd_next;
        xd_next = xd(k + 1);
        let e = y - xd_k;
        if k > 0 {
            // theta^(k) from the sample of k-1, now that v(k-1) = e(k) + K E(k-1) is known.
            let e1 = if composite { ke_prev + D * (e + ke_prev) } else { ke_prev };
            theta += GAMMA * phi_prev * e1;
        }
        let ke = K1 * e_prev + K2 * e;
        let phi = u_prev.sin();
        let f0 = -0.5 * y;
        let u_ad = if composite { 0.0 } else { ALPHA * (GAMMA * phi * phi) * ke };
        let u = xd_next + (-f0 - phi * theta) - ke + u_ad;
        let w = if (400..450).contains(&k) { 0.5 } else { 0.0 };
        let y_next = f0 + 0.1 * phi + u + w;
        sum_sq += e * e;
        max_abs = max_abs.max(e.abs());
        done += 1;
        if let Some(t) = trace.as_mut() {
            writeln!(t, "{k},{xd_k:e},{y:e},{e:e},{u:e},{theta:e}").unwrap();
        }
        if !u.is_finite() || !y_next.is_finite() || y_next.abs() > 1e6 {
            break;
        }
        (y, u_prev, e_prev, phi_prev, ke_prev) = (y_next, u, e, phi, ke);
    }
    // The last sample's update, as dtfel makes it.
    let e_new = y - xd(steps);
    let e1 = if composite { ke_prev + D * (e_new + ke_prev) } else { ke_prev };
    theta += GAMMA * phi_prev * e1;
    ((sum_sq / done as f64).sqrt(), max_abs, theta)
}

fn main() {
    let a: Vec<String> = std::env::args().collect();
    let composite = match a.get(1).map(String::as_str) {
        Some("fel") => false,
        Some("composite") => true,
        _ => {
            eprintln!("usage: s1_loop fel|composite STEPS [TRACE.csv]");
            std::process::exit(2)
        }
    };
    let steps: u64 = a.get(2).and_then(|s| s.parse().ok()).unwrap_or(1000);
    let mut trace = a.get(3).map(|p| std::io::BufWriter::new(std::fs::File::create(p).unwrap()));
    let t0 = std::time::Instant::now();
    let (rms, max_abs, theta) = run(composite, std::hint::black_box(steps), &mut trace);
    let dt = t0.elapsed().as_secs_f64();
    println!("rms {rms:e} max_abs {max_abs:e} theta {theta:e} seconds {dt:e}");
}
