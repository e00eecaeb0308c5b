//! `Controller::step` allocates nothing: a counting global allocator (per thread,
//! so the test harness's own threads do not disturb the count).

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;

use dtfel_core::nalgebra::SVector;
use dtfel_core::{
    AdaptationGain, AugmentedFel, Composite, Controller, Fel, Fixed, InverseModel, Law,
    NormalizedGradient, Safeguards, StepInput,
};

struct Counting;

thread_local! {
    static COUNT: Cell<usize> = const { Cell::new(0) };
}

fn bump() {
    // try_with: the thread-local may be gone while a thread shuts down.
    let _ = COUNT.try_with(|c| c.set(c.get() + 1));
}

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        bump();
        unsafe { System.alloc(layout) }
    }
    unsafe fn alloc_zeroed(&self, layout: Layout) -> *mut u8 {
        bump();
        unsafe { System.alloc_zeroed(layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        bump();
        unsafe { System.realloc(ptr, layout, new_size) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

fn allocations() -> usize {
    COUNT.with(|c| c.get())
}

fn input(k: u64) -> StepInput<3> {
    let t = k as f64;
    StepInput {
        x_n: (0.1 * t).sin(),
        x_d: (0.1 * t).cos(),
        x_d_preview: (0.1 * (t + 1.0)).cos(),
        f0: 0.1 * t.sin(),
        phi: SVector::from([t.sin(), (0.5 * t).cos(), 1.0]),
    }
}

fn count_steps<L: Law<M, 3>, const M: usize>(mut c: Controller<L, M, 3>) -> usize {
    let before = allocations();
    let mut acc = 0.0;
    for k in 0..10_000 {
        acc += c.step(&input(k));
        acc += c.report().u_ff;
    }
    let after = allocations();
    std::hint::black_box(acc);
    after - before
}

fn all_laws<const M: usize>(gains: [f64; M]) {
    let gamma = AdaptationGain::<3>::diagonal([0.1, 0.2, 0.05]).unwrap();
    let s = Safeguards::new()
        .with_normalization(true)
        .with_leakage(0.01)
        .unwrap()
        .with_projection([-10.0; 3], [10.0; 3])
        .unwrap()
        .with_dead_zone(1e-3)
        .unwrap()
        .with_saturation(-5.0, 5.0)
        .unwrap();
    macro_rules! check {
        ($law:expr) => {{
            let plain = Controller::new(gains, gamma, $law).unwrap();
            let guarded = plain.clone().with_safeguards(s).unwrap();
            assert_eq!(count_steps(plain), 0, "{} M={M}", stringify!($law));
            assert_eq!(
                count_steps(guarded),
                0,
                "{} M={M} safeguards",
                stringify!($law)
            );
        }};
    }
    check!(Fel::new(-1.0).unwrap());
    check!(Composite::new(0.25).unwrap());
    check!(Composite::with_aux(0.25, -1.0).unwrap());
    check!(NormalizedGradient::new(0.5).unwrap());
    check!(InverseModel);
    check!(Fixed);
    check!(AugmentedFel::<M, 3>::new(1.0).unwrap());
}

#[test]
fn step_allocates_nothing() {
    // the counter works at all
    let before = allocations();
    let v = std::hint::black_box(vec![1u8; 16]);
    assert!(allocations() > before);
    drop(v);

    all_laws([0.8, 1.0]);
    all_laws([0.1, 0.2, 0.3, 0.4]);
}
