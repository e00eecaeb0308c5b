//! dtfel-core in firmware: the S1 controller of the paper driven from a sampling
//! interrupt (docs/embedded.md). No allocator, no std, no runtime crate: the board
//! support (reading the sensor, writing the actuator, the timer interrupt and the
//! critical section) is the application's; this crate shows the controller's part.
//!
//! The controller is tight-capacity `Controller<Composite, 2, 1>` (two error taps,
//! one basis function): about 420 bytes of state, a few dozen floating-point
//! operations a step (the FPU of a Cortex-M4F/M7 does them in hardware; `sin` comes
//! from libm, the same one `dtfel-core` uses).

#![no_std]

use dtfel_core::nalgebra::SVector;
use dtfel_core::{AdaptationGain, Composite, Controller, CoreError, StepInput};

/// The application's controller: the paper's S1 design.
pub type S1Controller = Controller<Composite, 2, 1>;

/// Build the controller once at start-up (it never allocates; keep it in a static
/// behind the application's critical section, or on the stack of the control task).
pub fn s1_controller() -> Result<S1Controller, CoreError> {
    // Gains K = [K1, K2], K1 on the oldest error sample; d = c (A + I)^-1 b = 0.25 (eq. 20).
    Controller::new(
        [0.8, 1.0],
        AdaptationGain::scalar(0.1)?,
        Composite::new(0.25)?,
    )
}

/// One sampling period: `y` is the measured output `y(k)`, `reference` and
/// `reference_next` are `x_d(k)` and `x_d(k+1)`, `u_prev` the input applied at `k-1`.
/// Returns `u(k)` to write to the actuator.
#[inline]
pub fn on_sample(
    ctl: &mut S1Controller,
    y: f64,
    reference: f64,
    reference_next: f64,
    u_prev: f64,
) -> f64 {
    ctl.step(&StepInput {
        x_n: y,
        x_d: reference,
        x_d_preview: reference_next,
        f0: -0.5 * y,
        phi: SVector::from([libm_sin(u_prev)]),
    })
}

fn libm_sin(x: f64) -> f64 {
    use dtfel_core::nalgebra::ComplexField;
    x.sin()
}

#[cfg(not(test))]
#[panic_handler]
fn panic(_: &core::panic::PanicInfo<'_>) -> ! {
    // The controller never panics on any input; a firmware would reset here.
    loop {}
}
