//! Prints the verdict of `analyse` for a coefficient file (two lines), with
//! poles and a dense sampling of Re H: `cargo run --release --example probe -- FILE`.
use dtfel::lti::TransferFunction;
use dtfel::passivity::{SprSettings, analyse};
fn main() {
    let p = std::env::args().nth(1).expect("file");
    let t = std::fs::read_to_string(p).unwrap();
    let mut l = t.lines();
    let num = dtfel_fuzz::spr_check::numbers(l.next().unwrap()).unwrap();
    let den = dtfel_fuzz::spr_check::numbers(l.next().unwrap()).unwrap();
    let h = TransferFunction::new(&num, &den).unwrap();
    let v = analyse(&h, &SprSettings::default());
    match &v {
        Ok(v) => {
            println!(
                "stable {} pr {} spr {} min_re {:?} at {:?} tol {} cert {}",
                v.stable,
                v.positive_real,
                v.strictly_positive_real,
                v.min_re,
                v.theta_at_min,
                v.tolerance,
                v.certificate.is_some()
            );
            let mut ps = v.poles.clone();
            ps.sort_by(|a, b| a.norm().total_cmp(&b.norm()));
            for p in &ps {
                println!("  pole {p} |p| = {}", p.norm());
            }
        }
        Err(e) => println!("error: {e}"),
    }
    let hn = h.normalized();
    let mut best = (f64::INFINITY, 0.0);
    for i in 0..=200000 {
        let th = std::f64::consts::PI * i as f64 / 200000.0;
        let r = hn.freq_response(th).re;
        if r < best.0 {
            best = (r, th);
        }
    }
    println!("sampled min {} at {}", best.0, best.1);
}
