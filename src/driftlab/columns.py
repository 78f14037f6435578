"""What each column of a run's ``timeseries.csv`` (and of ``SimResult.columns``) is: unit, writer, meaning.

One row per controller step (``driftlab.sim.COLUMNS`` says what a row's time means). A name with
``{w}`` stands for one column per wheel: ``fl, fr, rl, rr`` (front left, front right, rear left,
rear right). Angles are radians, never wrapped; SI units throughout. ``tests/test_columns.py``
runs every plant, controller and estimator kind and checks that each column they write is here;
docs/columns.md is generated from this table (``benchmarks/readme_tables.py``).
"""

from __future__ import annotations

from driftlab.signals import WHEEL_NAMES

WHEEL = "{w}"
"""The placeholder of a per-wheel column's suffix."""

COLUMN_DOCS: dict[str, tuple[str, str, str]] = {
    # name: (unit, written by, meaning)
    "t": ("s", "loop", "start of the row's controller step"),
    "x": ("m", "loop", "true position of the centre of gravity, global x (ISO 8855)"),
    "y": ("m", "loop", "true position of the centre of gravity, global y"),
    "psi": ("rad", "loop", "true yaw angle, unwrapped"),
    "beta": ("rad", "loop", "true sideslip at the centre of gravity, atan2(v_y, v_x)"),
    "omega": ("rad/s", "loop", "true yaw rate"),
    "v": ("m/s", "loop", "true speed of the centre of gravity"),
    "delta_f": ("rad", "loop", "front steering angle applied over the step (after any actuator delay)"),
    "delta_r": ("rad", "loop", "rear steering angle applied over the step"),
    "torque_f": ("N m", "loop", "front axle drive torque applied over the step (both wheels)"),
    "torque_r": ("N m", "loop", "rear axle drive torque applied over the step (both wheels)"),
    "FXf": ("N", "loop", "front axle force along the body x axis at the end of the step (plant)"),
    "FXr": ("N", "loop", "rear axle force along the body x axis at the end of the step (plant)"),
    "FYf": ("N", "loop", "front axle force along the body y axis at the end of the step (plant)"),
    "FYr": ("N", "loop", "rear axle force along the body y axis at the end of the step (plant)"),
    "util_f": ("-", "loop", "front axle tire utilization |F| / (mu Fz)"),
    "util_r": ("-", "loop", "rear axle tire utilization |F| / (mu Fz)"),
    "e_d_true": ("m", "loop", "lateral error of the true position, > 0 left of the path (the run's metrics use it)"),
    "s_true": ("m", "loop", "arc length of the true position's projection on the path"),
    # the controllers (from their measurement or estimate, which may be noisy)
    "e_d": ("m", "controller", "lateral error as the controller computed it (eq. 4)"),
    "e_phi": ("rad", "controller", "course error psi + beta - psi_r (eq. 4)"),
    "e_v": ("m/s", "controller", "speed error v - v_r (eq. 5)"),
    "e_omega": ("rad/s", "controller", "yaw-rate error omega - omega_r (eq. 5)"),
    "e_beta": ("rad", "sideslip-mpc", "sideslip error beta - beta_ref (not in the paper)"),
    "FXf_cmd": ("N", "paper, sideslip-mpc", "commanded front body-frame force along x (the MPC's output)"),
    "FXr_cmd": ("N", "controller", "commanded rear body-frame force along x"),
    "FYf_cmd": ("N", "paper, sideslip-mpc", "commanded front body-frame force along y"),
    "FYr_cmd": ("N", "paper, sideslip-mpc", "commanded rear body-frame force along y"),
    "omega_r": ("rad/s", "controller", "yaw-rate reference (eq. 9; sideslip-mpc: minus d beta_ref / dt)"),
    "kappa_r": ("1/m", "controller", "path curvature at the controller's projection point (not a slip ratio)"),
    "s_path": ("m", "controller", "arc length of the controller's projection point"),
    "policy_a0": ("-", "policy", "the learned policy's action, first entry (FXf or delta_f over its scale; in [-1, 1])"),
    "policy_a1": ("-", "policy", "the policy's action, second entry (FXr or delta_r over its scale)"),
    "policy_a2": ("-", "policy", "the policy's action, third entry (FYf or torque_f over its scale)"),
    "policy_a3": ("-", "policy", "the policy's action, fourth entry (FYr or torque_r over its scale)"),
    "qp_status": ("-", "paper, sideslip-mpc", "QP exit flag: 1 solved (the unconstrained shortcut or DAQP); < 0 failed"),
    "qp_iterations": ("-", "paper, sideslip-mpc", "DAQP's active-set iterations (0 on the shortcut)"),
    "nr_converged_f": ("-", "paper, sideslip-mpc", "1 if the front axle's Newton-Raphson (Algorithm 1) converged"),
    "nr_converged_r": ("-", "paper, sideslip-mpc", "1 if the rear axle's Newton-Raphson converged"),
    "beta_ref": ("rad", "sideslip-mpc", "the rate-limited sideslip reference (set in degrees as controller.beta_ref)"),
    "beta_eq": ("rad", "rwd-drift", "sideslip of the drift equilibrium the controller holds"),
    "delta_eq": ("rad", "rwd-drift", "front steering of that equilibrium"),
    "FXr_eq": ("N", "rwd-drift", "rear drive force of that equilibrium"),
    "time_tracking_us": ("us", "controller, profiling", "wall time of the tracking stage (driftlab bench only)"),
    "time_linearize_condense_us": ("us", "controller, profiling", "wall time of linearizing and condensing"),
    "time_qp_us": ("us", "controller, profiling", "wall time of DAQP when the shortcut declined"),
    "time_newton_raphson_us": ("us", "controller, profiling", "wall time of the lower layer"),
    # the double-track plant, per wheel
    "kappa_{w}": ("-", "double-track plant", "longitudinal slip ratio of the wheel (not the path curvature kappa_r)"),
    "alpha_{w}": ("rad", "double-track plant", "slip angle of the wheel"),
    "util_{w}": ("-", "double-track plant", "tire utilization of the wheel, |F| / (mu Fz)"),
    "Fz_{w}": ("N", "double-track plant", "normal load of the wheel (load transfer included)"),
    "Fx_{w}": ("N", "double-track plant", "longitudinal tire force in the wheel frame"),
    "Fy_{w}": ("N", "double-track plant", "lateral tire force in the wheel frame"),
    "vsx_{w}": ("m/s", "double-track plant", "sliding velocity of the contact patch along the wheel"),
    "vsy_{w}": ("m/s", "double-track plant", "sliding velocity of the contact patch across the wheel"),
    "pfric_{w}": ("W", "double-track plant", "frictional power |Fx vsx + Fy vsy| (the tire-wear proxy, docs/drivetrains.md)"),
    # the estimator (kind kalman, not in the paper)
    "x_est": ("m", "kalman estimator", "estimated x: what the controller saw"),
    "y_est": ("m", "kalman estimator", "estimated y"),
    "psi_est": ("rad", "kalman estimator", "estimated yaw angle"),
    "beta_est": ("rad", "kalman estimator", "estimated sideslip"),
    "omega_est": ("rad/s", "kalman estimator", "estimated yaw rate"),
    "v_est": ("m/s", "kalman estimator", "estimated speed"),
    "r_beta": ("rad/s", "kalman estimator", "rate state of beta (model kinematic: d beta/dt; belief: its error)"),
    "r_omega": ("rad/s^2", "kalman estimator", "rate state of omega"),
    "r_v": ("m/s^2", "kalman estimator", "rate state of v"),
}


def describe(name: str) -> tuple[str, str, str] | None:
    """(unit, written by, meaning) of column ``name``, a per-wheel one included; None if it is not documented."""
    if name in COLUMN_DOCS:
        return COLUMN_DOCS[name]
    stem, _, wheel = name.rpartition("_")
    if wheel in WHEEL_NAMES:
        return COLUMN_DOCS.get(f"{stem}_{WHEEL}")
    return None
