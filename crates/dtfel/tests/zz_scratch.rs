mod common;
use common::*;
use dtfel::gains::*;
use dtfel::passivity::*;
#[test]
fn failure_rate() {
    let mut fails = 0;
    let mut worst = 0.0f64;
    let total = std::env::var("N")
        .map(|s| s.parse().unwrap())
        .unwrap_or(5000u64);
    for seed in 0..total {
        let mut rng = Rng::new(seed);
        let n = rng.int(1, 8);
        let stable = rng.coin(0.5);
        let h = random_tf(
            &mut rng,
            n,
            if stable {
                PoleKind::Stable
            } else {
                PoleKind::Unstable
            },
            0.01,
        );
        let e = min_real_part(&h).unwrap();
        let s = sample_re(&h, 5000);
        let (_, r) = refined_min(&h, &s);
        let err = (e.min - r) / s.scale;
        if err > 1e-8 {
            fails += 1;
            worst = worst.max(err);
            if fails < 6 {
                eprintln!(
                    "seed {seed} n {n} err {err:e} poles {:?}",
                    h.poles()
                        .unwrap()
                        .iter()
                        .map(|p| (p.norm(), p.arg()))
                        .collect::<Vec<_>>()
                );
            }
        }
    }
    eprintln!("FAILS {fails}/{total} worst {worst:e}");
}
#[test]
fn grid_time() {
    let ax = GridAxis::new("kp", -1.5, 1.5, 1000).unwrap();
    let ay = GridAxis::new("kd", -2.5, 2.5, 1000).unwrap();
    let t = std::time::Instant::now();
    let m = classify_grid(
        &ax,
        &ay,
        Feedthrough::Paper,
        &SprSettings::default(),
        &|_| {},
    );
    eprintln!("GRID {:?} {:?}", t.elapsed(), m.counts());
}
