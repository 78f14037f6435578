"""The compiled core the drift environments share (not in the paper): reward, sideslip target, observation,
lower layer, one car or a batch.

:class:`driftlab.gym.DriftEnv` (one car) and :class:`driftlab.gym_vector.DriftVectorEnv` (a batch)
call these same kernels, so the reward and observation equations exist once. The equations are
documented on :class:`driftlab.gym.DriftEnv` and in docs/gym.md; this module needs no gymnasium.
"""

from __future__ import annotations

import math

import numpy as np

from driftlab.control.allocation import A_LF, A_LR, allocation_params, axle_pair
from driftlab.kernels import jit, jit_parallel, prange
from driftlab.models.bicycle import axle_velocity_angles
from driftlab.models.tracking import wrap_angle
from driftlab.sim import HELD_DIVERGED, HELD_OK, held_code

R_W_ED, R_W_BETA, R_W_EV, R_W_RATE, R_S_ED, R_S_BETA, R_S_EV, R_POWER = range(8)
"""Entries of the reward's parameter vector (:func:`reward_params`): weights, widths (m, rad, m/s), the exponent 2."""
REWARD_POWER = 2.0
"""The Gaussians' exponent. Passed at run time, not written as a literal: the compiler turns ``q ** 2`` into
``q * q``, which differs from CPython's (libm's) ``pow(q, 2)`` in the last bit now and then."""
E_ED, E_EPHI, E_EV, E_S = range(4)
"""Entries of a held measured error: e_d m, e_phi rad, e_v m/s, and the arc length s m they were formed at."""


def reward_params(weights: dict, scales: dict) -> np.ndarray:
    """The reward's parameters (``R_*`` entries) from the env's ``reward_weights`` and ``reward_scales``."""
    R = np.empty(8)
    R[R_W_ED], R[R_W_BETA], R[R_W_EV], R[R_W_RATE] = weights["e_d"], weights["beta"], weights["e_v"], weights["action_rate"]
    R[R_S_ED], R[R_S_BETA], R[R_S_EV], R[R_POWER] = scales["e_d"], scales["beta"], scales["e_v"], REWARD_POWER
    return R


@jit
def step_reward(e_d: float, beta: float, e_v: float, kappa: float, target: float, action: np.ndarray,
                prev: np.ndarray, R: np.ndarray) -> float:
    """The per-step reward (DriftEnv's class doc) from the true errors (e_d m, beta rad, e_v m/s, kappa_r 1/m, the
    sideslip target rad), the action and the previous one; 0 when an error is not finite."""
    if not (math.isfinite(e_d) and math.isfinite(beta) and math.isfinite(e_v) and math.isfinite(kappa)
            and math.isfinite(target)):
        return 0.0
    p = R[R_POWER]
    r = (R[R_W_ED] * math.exp(-(e_d / R[R_S_ED]) ** p)
         + R[R_W_BETA] * math.exp(-((beta - target) / R[R_S_BETA]) ** p)
         + R[R_W_EV] * math.exp(-(e_v / R[R_S_EV]) ** p))
    if R[R_W_RATE] != 0.0:
        change = 0.0
        for j in range(action.shape[0]):
            d = action[j] - prev[j]
            change += d * d
        r -= R[R_W_RATE] * change / 4.0
    return r


@jit
def sideslip_target(kappa: float, star: float, has_star: bool, beta_ref: float, straight: float) -> float:
    """The reward's sideslip target, rad, at curvature ``kappa`` (1/m): 0 below ``straight``; the path's beta*
    (``star``, rad, mirrored in a right turn) where it has one, else -sign(kappa) ``beta_ref``."""
    if abs(kappa) < straight:
        return 0.0
    if not has_star:
        return -math.copysign(beta_ref, kappa)
    return star if kappa > 0.0 else -star


@jit
def finish_observation(obs: np.ndarray, low: np.ndarray, high: np.ndarray) -> np.ndarray:
    """``obs`` with non-finite entries set to 0, clipped to [low, high] (in place; returned)."""
    for j in range(obs.shape[0]):
        v = obs[j] if math.isfinite(obs[j]) else 0.0
        obs[j] = min(max(v, low[j]), high[j])
    return obs


@jit
def held_errors(meas: np.ndarray, proj: np.ndarray, v_ref: float, out: np.ndarray) -> None:
    """The measured errors (``E_*``) into ``out``: e_d and s of the measured position's projection ``proj``
    (s, e_d, psi_r, kappa_r), e_phi = psi + beta - psi_r wrapped (eq. 4), e_v = v - ``v_ref`` (m/s); ``meas``:
    (x, y, psi, beta, omega, v)."""
    out[E_ED] = proj[1]
    out[E_EPHI] = wrap_angle(meas[2] + meas[3] - proj[2])  # eq. 4
    out[E_EV] = meas[5] - v_ref
    out[E_S] = proj[0]


@jit
def fill_observation(out: np.ndarray, err: np.ndarray, meas: np.ndarray, kappa: np.ndarray, action: np.ndarray,
                      low: np.ndarray, high: np.ndarray) -> None:
    """The observation (DriftEnv's layout) from the held errors ``err`` (``E_*``), the measurement (x, y, psi, beta,
    omega, v), the curvature preview and the last action."""
    out[0], out[1], out[2], out[3], out[4], out[5] = err[E_ED], err[E_EPHI], err[E_EV], meas[3], meas[4], meas[5]
    k = kappa.shape[0]
    out[6:6 + k] = kappa
    out[6 + k:] = action
    finish_observation(out, low, high)


@jit
def held_codes(truth: np.ndarray, tproj: np.ndarray, rows: np.ndarray, beta_max: float, omega_max: float,
               e_d_max: float, e_d_share: float, v_min: float, codes: np.ndarray) -> None:
    """:func:`driftlab.sim.held_code` of each row c in ``rows``: true state ``truth[c]``, its projection ``tproj[c]``
    (s, e_d, psi_r, kappa_r; e_d NaN where the position is not finite)."""
    for c in rows:
        t = truth[c]
        codes[c] = held_code(t[0], t[1], t[2], t[3], t[4], t[5], tproj[c, 1], tproj[c, 3], beta_max, omega_max,
                             e_d_max, e_d_share, v_min)


@jit
def observe_batch(rows: np.ndarray, codes: np.ndarray, tproj: np.ndarray, truth: np.ndarray, meas: np.ndarray,
                  mproj: np.ndarray, mkappa: np.ndarray, v_ref_t: np.ndarray, v_ref_m: np.ndarray, star: np.ndarray,
                  has_star: bool, beta_ref: float, straight: float, actions: np.ndarray, prev: np.ndarray,
                  R: np.ndarray, penalty: float, low: np.ndarray, high: np.ndarray, held_meas: np.ndarray,
                  held_err: np.ndarray, held_kappa: np.ndarray, s_true: np.ndarray, obs: np.ndarray,
                  reward: np.ndarray) -> None:
    """DriftEnv's ``_observe`` and reward for each row c in ``rows`` after its step (or its reset).

    ``codes[c]``: the true state's :func:`held_code`, or HELD_DIVERGED where the plant left the reals; ``tproj``,
    ``mproj``: the true and the measured position's projections (s, e_d, psi_r, kappa_r); ``mkappa``: the curvature
    preview at the measured projection; ``v_ref_t``, ``v_ref_m``: reference speeds there; ``star``: the path's beta*
    at the true projection. The held measurement, errors and preview are updated where the sensor was read (the
    state is not diverged); otherwise the last ones are observed again.
    """
    for c in rows:
        code = codes[c]
        if code == HELD_DIVERGED:  # nothing finite to observe: the last observation again
            fill_observation(obs[c], held_err[c], held_meas[c], held_kappa[c], actions[c], low, high)
            reward[c] = penalty
            continue
        s_t, e_d_t, kappa_t = tproj[c, 0], tproj[c, 1], tproj[c, 3]
        s_true[c] = s_t
        target = sideslip_target(kappa_t, star[c], has_star, beta_ref, straight)
        r = step_reward(e_d_t, truth[c, 3], truth[c, 5] - v_ref_t[c], kappa_t, target, actions[c], prev[c], R)
        reward[c] = r + (penalty if code != HELD_OK else 0.0)
        m = meas[c]
        held_meas[c] = m
        held_errors(m, mproj[c], v_ref_m[c], held_err[c])
        held_kappa[c] = mkappa[c]
        fill_observation(obs[c], held_err[c], m, mkappa[c], actions[c], low, high)


def belief_allocation(cfg) -> np.ndarray:
    """The lower layer's constants (:func:`driftlab.control.allocation.allocation_params`) of the belief of ``cfg``,
    as :func:`lower_layer_batch` takes them."""
    c = cfg.controller
    return allocation_params(c.vehicle, c.tire, cfg.allocation, math.radians(cfg.mpc.delta_max))


def action_scale(cfg, action_mode: str, torque_limit: tuple[float, float] | None = None) -> np.ndarray:
    """Physical value at action 1 per action entry: ``forces``: mu Fz of each axle (N; belief, static load);
    ``actuators``: mpc.delta_max (rad) and ``torque_limit`` (N m; None: mu Fz r of each axle, belief)."""
    b = cfg.controller.vehicle
    if action_mode == "forces":
        return np.array((b.mu * b.Fz_f, b.mu * b.Fz_r, b.mu * b.Fz_f, b.mu * b.Fz_r))
    tl = torque_limit or (b.mu * b.Fz_f * b.r, b.mu * b.Fz_r * b.r)
    dm = math.radians(cfg.mpc.delta_max)
    return np.array((dm, dm, float(tl[0]), float(tl[1])))


def measured_errors(path, meas, s_guess: float, v_ref: float) -> np.ndarray:
    """The held errors (``E_*``) of measurement ``meas`` projected on ``path`` near ``s_guess`` (m); ``v_ref``:
    the speed asked for where the path has no speed profile, m/s."""
    p = path.project(meas.x, meas.y, s_guess)
    out = np.empty(4)
    held_errors(measurement_row(meas), np.array((p.s, p.e_d, p.psi_r, p.kappa_r)), path.speed_at(p.s, v_ref), out)
    return out


def observation(path, err: np.ndarray, meas, preview, action: np.ndarray, low: np.ndarray,
                high: np.ndarray) -> np.ndarray:
    """DriftEnv's observation from held errors ``err``, measurement ``meas``, the preview distances (m) and the
    last action."""
    kappa = np.array([path.point(float(err[E_S]) + d).kappa_r for d in preview])
    out = np.empty(len(low))
    fill_observation(out, err, measurement_row(meas), kappa, np.asarray(action, dtype=np.float64), low, high)
    return out


def measurement_row(m) -> np.ndarray:
    """(x, y, psi, beta, omega, v) of a :class:`driftlab.signals.Measurement` as an array."""
    return np.array((m.x, m.y, m.psi, m.beta, m.omega, m.v))


@jit_parallel
def lower_layer_batch(rows: np.ndarray, actions: np.ndarray, scale: np.ndarray, meas: np.ndarray, par: np.ndarray,
                      forces: bool, out: np.ndarray) -> None:
    """The command (delta_f, delta_r rad, torque_f, torque_r N m) of each row's action into ``out``: ``forces``:
    the paper's lower layer (eq. 3, Algorithm 1, eq. 20; ``par``: :func:`driftlab.control.allocation.allocation_params`
    of the belief) on the body forces action * scale at the held measurement; else action * scale itself."""
    for k in prange(rows.shape[0]):
        c = rows[k]
        u = actions[c] * scale
        if not forces:
            out[c] = u
            continue
        m = meas[c]
        theta_f, theta_r = axle_velocity_angles(m[3], m[4], m[5], par[A_LF], par[A_LR])  # eq. 3
        df, tf, _, _, dr, tr, _, _ = axle_pair(u, theta_f, theta_r, par)
        out[c, 0], out[c, 1], out[c, 2], out[c, 3] = df, dr, tf, tr
