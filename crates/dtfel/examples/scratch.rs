use dtfel::gains::*;
use dtfel::lti::*;
use dtfel::passivity::*;
fn main() {
    let s = SprSettings::default();
    for g in [[0.8, 1.0], [1.0, 0.8], [3.0, 2.0], [-0.4, -0.3], [0.2, 0.3]] {
        let m = ErrorModel::new(&g).unwrap();
        for ch in [Feedthrough::Paper, Feedthrough::Spr { margin: 0.1 }] {
            match m.analyse(ch, &s) {
                Ok(a) => println!(
                    "{:?} {:?}: schur {} d {} d* {:?} pr {} spr {} min {:?} th {:?} cert {:?} paper {:?} t2 {:?}",
                    g,
                    ch,
                    a.schur,
                    a.d,
                    a.d_star,
                    a.verdict.positive_real,
                    a.verdict.strictly_positive_real,
                    a.verdict.min_re,
                    a.verdict.theta_at_min,
                    a.verdict.certificate.as_ref().map(|c| (
                        c.residual,
                        c.min_eig_neg_m,
                        c.lemma2.residual
                    )),
                    a.paper.map(|p| p.all()),
                    a.theorem2.map(|t| t.holds())
                ),
                Err(e) => println!("{:?} {:?}: {}", g, ch, e),
            }
        }
    }
    let h = TransferFunction::new(&[1.0, 1.0], &[1.0, -1.0]).unwrap();
    let v = analyse(&h, &s).unwrap();
    println!(
        "(z+1)/(z-1): pr {} spr {} min {:?}",
        v.positive_real, v.strictly_positive_real, v.min_re
    );
    let h = TransferFunction::new(&[1.0], &[1.0, -1.0]).unwrap();
    let v = analyse(&h, &s).unwrap();
    println!(
        "1/(z-1): pr {} spr {} min {:?}",
        v.positive_real, v.strictly_positive_real, v.min_re
    );
    // lightly damped
    let r: f64 = 1.0 - 1e-6;
    let th: f64 = 1.0;
    let den = [1.0, -2.0 * r * th.cos(), r * r];
    let h = TransferFunction::new(&[1.0, 0.0, 0.0], &den)
        .unwrap()
        .shifted(0.0);
    let v = analyse(&h, &s).unwrap();
    println!(
        "light: pr {} spr {} min {:?} th {:?}",
        v.positive_real, v.strictly_positive_real, v.min_re, v.theta_at_min
    );
    let h = TransferFunction::new(&[1.0, 0.5, 0.3], &[1.0, 0.2, 0.1]).unwrap();
    let v = analyse(&h, &s).unwrap();
    let c = v.certificate.clone().unwrap();
    println!("P {} M {} l2 {:?} {:?}", c.p, c.m, c.lemma2.q, c.lemma2.nu);
    let ss = &v.realization;
    println!("A {} b {} c {} d {}", ss.a, ss.b, ss.c, ss.d);
    println!(
        "spr2: pr {} spr {} min {:?} cert {:?}",
        v.positive_real,
        v.strictly_positive_real,
        v.min_re,
        v.certificate
            .map(|c| (c.residual, c.min_eig_neg_m, c.closed_loop_radius))
    );
}
#[allow(dead_code)]
fn dbg2() {}
