#![cfg_attr(not(feature = "std"), no_std)]
#![warn(missing_docs)]
//! The Idealized Joint Unit (section IV of the paper): a per-joint controller, run at 4 kHz, that
//! makes a geared motor with unknown friction and inertia respond as the ideal joint of eq. 11,
//!
//! ```text
//! I_a q̈ = τ_a + τ_e − ν_a q̇                                   (eq. 11)
//! ```
//!
//! with an assigned inertia `I_a` and viscosity `ν_a`, `τ_a` the torque GID asks for and `τ_e` the
//! external torque measured by the torque sensor mounted outside the gear (Fig. 2).
//!
//! # Formulation
//! * **Reference.** `q̈_ref = (τ_a + τ_e − ν_a q̇)/I_a` (eq. 11 solved for the acceleration).
//!   The torque sensor reads `τ_s`, the torque the joint transmits to its link (positive when the
//!   joint drives the link forward), so the external torque acting on the joint is `τ_e = −τ_s`.
//! * **Acceleration control by a disturbance observer** (Ohnishi; the dashed part of Fig. 2).
//!   The plant is modelled as the nominal inertia `J_n` (rotor and gear, seen at the joint side)
//!   driven by the commanded torque `τ` and a lumped disturbance `τ_d`:
//!   `J_n q̈ = τ − τ_d`. The lumped disturbance holds everything that is not the nominal model:
//!   friction, the inertia error `(J − J_n) q̈` *and the external torque* (`τ_d ∋ −τ_e`). The
//!   observer sees only the commanded torque and the measured motion, as the paper says; `τ_e`
//!   enters through the reference alone. It estimates `τ̂_d = Q(s)(τ − J_n s q̇)` with the first
//!   order low-pass `Q(s) = g/(s + g)`, and the command is `τ = J_n q̈_ref + τ̂_d`: within the
//!   bandwidth `g` the disturbance cancels and `q̈ = q̈_ref`, so the joint obeys eq. 11.
//!   (Continuous-time this is the usual pseudo-derivative form `τ̂_d = Q(τ + g J_n q̇) − g J_n q̇`,
//!   which needs only the velocity.)
//!
//! # Discretization (sampling period `dt`, 250 µs)
//! * The encoder gives integer counts; the velocity `ω_k = Δcounts · rad_per_count / dt` is the
//!   exact *mean* velocity over the last period (quantized to one count per period).
//! * With the torque held constant over each period (zero-order hold) and a constant disturbance,
//!   the mean velocities of two successive periods differ by exactly
//!   `ω_k − ω_{k−1} = (dt/J_n)((τ_{k−1} + τ_{k−2})/2 − τ_d)`. The observer therefore uses the raw
//!   estimate `d_k = (τ_{k−1} + τ_{k−2})/2 − J_n (ω_k − ω_{k−1})/dt`, which is exact for a constant
//!   disturbance and a constant acceleration of the nominal plant (no half-sample bias), and filters
//!   it by `Q` discretized with a matched pole: `τ̂_k = a τ̂_{k−1} + (1 − a) d_k`, `a = exp(−g dt)`
//!   (unit DC gain, the continuous pole exactly). The torques `τ` in it are the commands *after*
//!   saturation, so a saturated actuator does not wind the observer up.
//! * Start: the first period's torque reading seeds the observer (estimate and torque history),
//!   the steady state of a joint at rest carrying that torque, so a joint switched on under
//!   load does not drop it for the observer's `1/g` (a humanoid's legs carry the body).
//! * The velocity used in eq. 11, in the velocity limit and in the output is `ω_k` through a first
//!   order low-pass of cutoff `velocity_filter_cutoff` (matched pole as above). The observer uses
//!   the raw `ω_k`: its own `Q` filters the quantization, and filtering only one of its two inputs
//!   would break the cancellation that makes the estimate exact.
//!
//! # Safety
//! * Torque (current) limit: the command is saturated to `±torque_limit` and
//!   [`Output::saturated`] reports it.
//! * Velocity limit: the reference acceleration is bounded by `q̈_ref ≤ k_v (v_lim − q̇)` and
//!   `q̈_ref ≥ −k_v (v_lim + q̇)`, bounds that shrink continuously to zero as the velocity nears
//!   `±v_lim` and brake beyond it, so the joint is held at the limit by the same observer-based
//!   loop without chattering ([`Output::velocity_limited`] while a bound is active). Above
//!   `overspeed_trip` the unit faults.
//! * Sensor faults latch a [`Fault`] and put the unit in its safe state until [`Iju::reset`]:
//!   the command becomes pure damping `−safe_damping · q̇` while the encoder is still trusted
//!   (torque sensor, command or overspeed faults), and zero torque when the encoder itself is at
//!   fault. Faults: a non-finite or out-of-range torque reading, a non-finite command, an encoder
//!   jump (more counts in one period than the overspeed allows), a stuck encoder (no count for
//!   `stuck_time` while the motor torque differs from the sensor torque by more than
//!   `stuck_torque`: a joint at rest passes its motor torque, less static friction, to the torque
//!   sensor, so a larger difference means the rotor is accelerating although the encoder does not
//!   move), and overspeed.
//!
//! # A stalled joint is torque-controlled by the same law
//! With the output locked (Fig. 5b), eq. 11 still holds for the gear side, whose only motion is
//! the wind-up of the gear and sensor compliance `k`: `I_a θ̈ + ν_a θ̇ + k θ = τ_a` with
//! `τ_s = k θ`. At rest `q̈_ref = 0` needs `τ_s = τ_a`, so the sensor torque converges to the
//! target with no steady-state error (stiction cannot hold an error: the observer integrates it
//! away), and the transient is that of the assigned impedance against the stiffness. A larger
//! `ν_a` damps it (the `iju-torque-step` scenario uses `I_a = 0.008`, `ν_a = 10`: overdamped
//! against 3000 N·m/rad, so the rotor does not stick at an overshoot). No separate torque mode
//! is needed, and none is used.
//!
//! # Modes
//! [`Mode::Iju`] is the controller above. [`Mode::ObserverOff`] sends `J_n q̈_ref` (the same
//! reference without `τ̂_d`: what the observer buys). [`Mode::FeedForward`] sends `τ_a` itself (a
//! plain torque-commanded motor). The observer keeps estimating in every mode, so its estimate can
//! be logged. The stuck-encoder check runs only in [`Mode::Iju`], the only mode in which the
//! controller enforces the motion it would predict.
//!
//! The crate has no dependency, no heap and needs no `std` (build with
//! `--no-default-features`), so it can run on a joint's own microcontroller.

mod controller;
mod math;
mod observer;
mod params;

pub use controller::{Fault, Iju, Input, Mode, Output};
pub use observer::DisturbanceObserver;
pub use params::{ParamError, Params};

/// Control period of the paper's joint boards (section V-B): 250 µs, i.e. 4 kHz.
pub const PAPER_PERIOD: f64 = 250e-6;
/// Cut-off of the observer's low-pass in the paper's evaluation (section VI-A): 630 rad/s.
pub const PAPER_OBSERVER_CUTOFF: f64 = 630.0;
