"""A Gymnasium vector env of N drift cars stepped together in compiled kernels (extra ``[gym]``; not in the paper).

``gymnasium.make_vec("driftlab/Drift-v0", num_envs=N, vectorization_mode="vector_entry_point")``
builds a :class:`DriftVectorEnv` (every ``driftlab/*`` id registers it as its vector entry point).
Env i of the batch is :class:`driftlab.gym.DriftEnv` with the same arguments: the same spaces,
observation, action, reward, termination and truncation; the plants are a
:class:`driftlab.plants.batch.BatchPlant` (one compiled call advances every car), the lower layer,
path projections, reward and observation run batched through the kernels DriftEnv itself calls
(:mod:`driftlab.envcore`). Autoreset: Gymnasium 1.x next-step (an env that ended is reset by the
next ``step``, which returns its first observation with reward 0 and neither flag set).
``reset(seed=s)`` seeds env i with s + i, as ``SyncVectorEnv`` does. Paths of a compiled kind
(circle, spiral, clothoid, figure-8, and their mirrors) are projected compiled; a waypoint spline,
a speed or drift profile is evaluated per car in Python (correct, slower).

Threads (not in the paper): the batch kernels are numba ``prange`` loops; ``num_threads`` (default
:data:`DEFAULT_THREADS`, 1) is the numba thread count they run with inside ``reset`` and ``step`` (the caller's
count restored after), ``None`` numba's own (every core). One thread is the default because it stays fast on a
machine shared with other work, where numba's threads wait for busy cores (an order of magnitude slower on 2 threads than on
1 under load, docs/gym.md); on a quiet machine more threads are faster (the generated
table of docs/benchmarks.md times 1 and 2): ``num_threads=2`` or ``None`` there.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from driftlab.errors import DriftlabInputError
from driftlab.gym import NO_RENDER, STRAIGHT_KAPPA, DriftEnv, InvalidDriftAction, action_array  # first: a missing gymnasium is one clear error

import gymnasium  # noqa: E402
from gymnasium.utils import seeding  # noqa: E402
from gymnasium.vector import AutoresetMode, VectorEnv  # noqa: E402
from gymnasium.vector.utils import batch_space  # noqa: E402

from driftlab.kernels import check_threads, threads  # noqa: E402
from driftlab.envcore import belief_allocation, held_codes, lower_layer_batch, observe_batch  # noqa: E402
from driftlab.plants import BatchPlant, build_plant, drivetrain_mask  # noqa: E402
from driftlab.road import build_road  # noqa: E402
from driftlab.sim import HELD_DIVERGED, HELD_STATUS, GaussianSensor, start_state


RESET_OPTIONS = ("reset_mask",)
"""The keys ``DriftVectorEnv.reset(options=...)`` knows (Gymnasium's vector ``reset_mask``)."""
DEFAULT_THREADS = 1
"""numba threads of the batch kernels unless ``num_threads`` says otherwise (see the module doc)."""


class DriftVectorEnv(VectorEnv):
    """``num_envs`` :class:`driftlab.gym.DriftEnv` cars in one batch; every other argument is DriftEnv's.

    ``infos``: ``status`` per env (``ok`` or the run limit that ended it), and at a reset (``reset`` or the
    next-step autoreset inside ``step``) the randomized truth (``drawn_<key>``), each with its ``_<key>`` mask
    (True for the envs reset then) as Gymnasium's ``SyncVectorEnv`` gives them.
    """

    metadata = {"render_modes": [], "autoreset_mode": AutoresetMode.NEXT_STEP}

    def __init__(self, num_envs: int = 1, num_threads: int | None = DEFAULT_THREADS, **kwargs):
        if not isinstance(num_envs, int) or num_envs < 1:
            raise DriftlabInputError(f"num_envs must be a whole number >= 1, got {num_envs!r}")
        self.num_threads = check_threads(num_threads)
        """numba threads of the batch kernels in reset and step (None: numba's own count)."""
        self.template = DriftEnv(**kwargs)
        """The single env every car of the batch is (its spaces, config, path, reward)."""
        env = self.template
        self.num_envs = n = num_envs
        self.render_mode = None
        self.single_observation_space = env.observation_space
        self.single_action_space = env.action_space
        self.observation_space = batch_space(env.observation_space, n)
        self.action_space = batch_space(env.action_space, n)
        self.cfg, self.path = env.cfg, env.path
        cfg = self.cfg
        lim = cfg.limits
        self._limits = (math.radians(lim.beta_max), lim.omega_max, lim.e_d_max, lim.e_d_share, lim.v_min)
        self._forces = env.action_mode == "forces"
        self._alloc = belief_allocation(cfg)
        self._preview = np.array(env.preview)
        self._compiled_profiles = self.path.v_ref(0.0) is None and self.path.drift is None
        self._delay = cfg.measurement.actuator_delay_steps
        if build_road(cfg, self.path) is not None:  # the batch kernels hold each car's mu: no road under them yet
            raise DriftlabInputError("DriftVectorEnv: a [road] whose mu varies along the path is not batched yet; "
                                     "use gymnasium.make_vec(..., vectorization_mode='sync')")
        self._nominal_plant = build_plant(cfg)
        self.plants = BatchPlant([self._nominal_plant] * n, [drivetrain_mask(cfg.vehicle)] * n)
        self._sensors = [GaussianSensor(cfg.measurement) for _ in range(n)]
        self._noisy = self._sensors[0].active
        self._rngs: list[np.random.Generator | None] = [None] * n
        nobs = env.observation_space.shape[0]
        self._obs = np.zeros((n, nobs))
        self._held_meas = np.zeros((n, 6))
        self._held_err = np.zeros((n, 4))
        self._held_kappa = np.zeros((n, len(self._preview)))
        self._last_action = np.zeros((n, 4))
        self._s_true = np.zeros(n)
        self._k = np.zeros(n, dtype=np.int64)
        self._queue = np.zeros((n, self._delay, 4))
        self._autoreset = np.zeros(n, dtype=bool)
        self._started = False
        self.drawn = [{} for _ in range(n)]
        """Per env, the randomized truth of its episode (``{key: value}``)."""

    # ------------------------------------------------------------------ gymnasium API
    def render(self):
        """Refused: there is no render mode (as :meth:`DriftEnv.render`)."""
        raise NotImplementedError(NO_RENDER)

    def reset(self, *, seed: int | list | None = None, options: dict | None = None):
        """Every env (or those of ``options["reset_mask"]``) back at the path's start; env i seeded with seed + i."""
        n = self.num_envs
        seeds = [None] * n if seed is None else ([seed + i for i in range(n)] if isinstance(seed, int) else list(seed))
        if len(seeds) != n:
            raise DriftlabInputError(f"reset: {len(seeds)} seeds for {n} envs")
        rows = np.flatnonzero(self._reset_mask(options))
        for i in rows:
            if seeds[i] is not None or self._rngs[i] is None:
                self._rngs[i], _ = seeding.np_random(seeds[i])
        self._started = True
        self._autoreset[rows] = False
        with threads(self.num_threads):
            self._reset_rows(rows)
        return self._obs.copy(), self._reset_info(rows)

    def step(self, actions):
        if not self._started:
            raise gymnasium.error.ResetNeeded("DriftVectorEnv: call reset() before step()")
        actions = self._check_actions(actions)
        resetting = np.flatnonzero(self._autoreset)
        rows = np.flatnonzero(~self._autoreset)
        rewards = np.zeros(self.num_envs)
        terminated = np.zeros(self.num_envs, dtype=bool)
        truncated = np.zeros(self.num_envs, dtype=bool)
        codes = np.zeros(self.num_envs, dtype=np.int64)
        with threads(self.num_threads):
            if len(rows):
                codes = self._step_rows(rows, actions, rewards)
                terminated[rows] = codes[rows] != 0
                truncated[rows] = ~terminated[rows] & (self._k[rows] >= self.template.max_steps)
            if len(resetting):
                self._reset_rows(resetting)
        self._autoreset = terminated | truncated
        info = {"status": np.array([HELD_STATUS[c] for c in codes]), "_status": np.ones(self.num_envs, dtype=bool)}
        if len(resetting):  # the autoreset step is a reset: its drawn truth, as SyncVectorEnv's infos give it
            info.update(self._drawn_info(resetting))
        return self._obs.copy(), rewards, terminated, truncated, info

    # ------------------------------------------------------------------ pieces
    def _reset_rows(self, rows: np.ndarray) -> None:
        """DriftEnv.reset for each env of ``rows``: randomized truth, sensor seed, start state, first observation."""
        env, cfg = self.template, self.cfg
        start = start_state(self.path, cfg.scenario.v_ref)
        for i in rows:
            rng = self._rngs[i]
            self.drawn[i] = {k: float(rng.uniform(lo, hi)) for k, (lo, hi) in env.randomize.items()}
            plant = self._nominal_plant
            if self.drawn[i]:
                plant = build_plant(cfg.replace(vehicle=dataclasses.replace(cfg.vehicle, **self.drawn[i])))
            plant.reset(start)
            self.plants.load(i, plant, self.plants.mask[i])
            self._sensors[i].reset(int(rng.integers(2**31)) if self._noisy else None)
        self._s_true[rows] = 0.0
        self._held_err[rows] = 0.0
        self._k[rows] = 0
        self._queue[rows] = 0.0
        self._last_action[rows] = 0.0
        truth = self.plants.measure()
        self._held_meas[rows] = truth[rows]
        zero = np.zeros_like(self._last_action)
        self._observe(rows, truth, np.zeros(self.num_envs, dtype=bool), zero, zero, np.zeros(self.num_envs))

    def _step_rows(self, rows: np.ndarray, actions: np.ndarray, rewards: np.ndarray) -> np.ndarray:
        """One DriftEnv.step of each env of ``rows``: lower layer, actuator delay, plants, observation, reward."""
        cmd = np.zeros((self.num_envs, 4))
        lower_layer_batch(rows, actions, self.template.action_scale, self._held_meas, self._alloc, self._forces, cmd)
        if self._delay:
            q = self._queue
            applied = q[:, 0].copy()
            q[rows, :-1] = q[rows, 1:]
            q[rows, -1] = cmd[rows]
            cmd[rows] = applied[rows]
        active = np.zeros(self.num_envs, dtype=bool)
        active[rows] = True
        bad = self.plants.advance(cmd, self.template.T, active)
        self._k[rows] += 1
        prev = self._last_action.copy()
        self._last_action[rows] = actions[rows]
        return self._observe(rows, self.plants.measure(), bad, actions, prev, rewards)

    def _observe(self, rows, truth, bad, actions, prev, rewards) -> np.ndarray:
        """DriftEnv._observe and the reward of each env of ``rows``; returns the HELD_* codes."""
        env, path, n = self.template, self.path, self.num_envs
        finite = np.isfinite(truth[:, 0]) & np.isfinite(truth[:, 1]) & ~bad
        trows = rows[finite[rows]]
        tproj = path.project_many(truth[:, 0], truth[:, 1], self._s_true, trows)
        tproj[~finite, 0], tproj[~finite, 1], tproj[~finite, 3] = self._s_true[~finite], np.nan, 0.0
        codes = np.zeros(n, dtype=np.int64)
        held_codes(truth, tproj, rows, *self._limits, codes)
        codes[bad] = HELD_DIVERGED
        mrows = rows[codes[rows] != HELD_DIVERGED]
        meas = truth
        if self._noisy:
            meas = truth.copy()
            for i in mrows:
                m = self._sensors[i].read(_measurement(truth[i]))
                meas[i] = m.x, m.y, m.psi, m.beta, m.omega, m.v
        mproj = path.project_many(meas[:, 0], meas[:, 1], self._held_err[:, 3], mrows)
        mkappa = path.kappa_preview_many(mproj[:, 0], self._preview, mrows)
        v_ref_t, v_ref_m, star = self._profiles(rows, tproj[:, 0], mproj[:, 0])
        observe_batch(rows, codes, tproj, truth, meas, mproj, mkappa, v_ref_t, v_ref_m, star,
                      not self._compiled_profiles and path.drift is not None, env.beta_ref, STRAIGHT_KAPPA,
                      actions, prev, env.reward_vector, env.termination_penalty, env.observation_space.low,
                      env.observation_space.high, self._held_meas, self._held_err, self._held_kappa,
                      self._s_true, self._obs, rewards)
        return codes

    def _profiles(self, rows, s_true, s_meas):
        """Reference speeds at the true and measured arc lengths, and beta* at the true one (a path's profiles)."""
        n, v0 = self.num_envs, self.cfg.scenario.v_ref
        if self._compiled_profiles:
            return np.full(n, v0), np.full(n, v0), np.zeros(n)
        path = self.path
        v_t, v_m, star = np.full(n, v0), np.full(n, v0), np.zeros(n)
        for i in rows:
            for arr, s in ((v_t, s_true[i]), (v_m, s_meas[i])):
                if math.isfinite(s):
                    arr[i] = path.speed_at(float(s), v0)
            if path.drift is not None and math.isfinite(s_true[i]):
                star[i] = path.beta_star(float(s_true[i]))
        return v_t, v_m, star

    def _check_actions(self, actions) -> np.ndarray:
        """``actions`` as a (num_envs, 4) float64 array, each row inside the action space, else one line. The rows
        of envs that the step autoresets are ignored (their action is not taken)."""
        names = self.template.action_names
        actions = action_array(actions, (self.num_envs, 4), f"actions must be one row of 4 numbers "
                                                             f"({', '.join(names)}) per env")
        rows = np.flatnonzero(~self._autoreset)
        a = actions[rows]
        wrong = ~np.isfinite(a) | (np.abs(a) > 1.0)
        if wrong.any():
            r, j = np.argwhere(wrong)[0]
            raise InvalidDriftAction(f"env {rows[r]}: action {names[j]} = {a[r, j]:g} is outside the action space [-1, 1]")
        return actions

    def _reset_mask(self, options: dict | None) -> np.ndarray:
        """The envs ``reset`` resets: all, or ``options["reset_mask"]`` (num_envs booleans, at least one True)."""
        n = self.num_envs
        unknown = sorted(set(options or {}) - set(RESET_OPTIONS), key=str)
        if unknown:
            raise DriftlabInputError(f"DriftVectorEnv.reset: unknown option {unknown[0]!r}; known: "
                                     f"{', '.join(RESET_OPTIONS)}")
        if not options or "reset_mask" not in options:
            return np.ones(n, dtype=bool)
        mask = np.asarray(options["reset_mask"])
        if mask.shape != (n,) or mask.dtype != np.bool_:
            raise DriftlabInputError(f"reset_mask must be {n} booleans (shape ({n},), dtype bool), got shape "
                                     f"{mask.shape}, dtype {mask.dtype}")
        if not mask.any():
            raise DriftlabInputError("reset_mask selects no env (all False)")
        return mask

    def _drawn_info(self, rows: np.ndarray) -> dict:
        """``drawn_<key>`` of every env's episode, each with its ``_drawn_<key>`` mask: True for the envs of ``rows``
        (those reset now), as Gymnasium's vector envs mark an info."""
        mask = np.zeros(self.num_envs, dtype=bool)
        mask[rows] = True
        info: dict = {}
        for key in self.template.randomize:
            info[f"drawn_{key}"] = np.array([self.drawn[i].get(key, np.nan) for i in range(self.num_envs)])
            info[f"_drawn_{key}"] = mask.copy()
        return info

    def _reset_info(self, rows: np.ndarray) -> dict:
        mask = np.zeros(self.num_envs, dtype=bool)
        mask[rows] = True
        return {"status": np.array(["ok"] * self.num_envs), "_status": mask, **self._drawn_info(rows)}


def _measurement(row: np.ndarray):
    from driftlab.signals import Measurement

    return Measurement(*(float(v) for v in row))


__all__ = ["DriftVectorEnv"]
