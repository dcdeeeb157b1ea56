"""The learner's rules as pure functions named after the paper's equations (eqs. 3 and 6-13)."""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import numpy as np

from trc.method.observation import Array

if TYPE_CHECKING:  # the config names the situations, which build on these rules
    from trc.method.learner.config import LearnerConfig

N_INPUTS = 9  # eq. 3: five depths, the heading as cos and sin, x, y


def situation(
    depths: Array, heading: float, x: float, y: float, arena: tuple[float, float], depth_scale_m: float
) -> Array:
    """Eq. 3: x = (D'_1..D'_5, theta', x'_r, y'_r): depths / depth_scale_m, the heading theta' as
    (cos theta, sin theta) / pi (two numbers), position / arena size."""
    d0, d1, d2, d3, d4 = depths.tolist()
    s = depth_scale_m
    return np.array(
        (d0 / s, d1 / s, d2 / s, d3 / s, d4 / s, math.cos(heading) / math.pi, math.sin(heading) / math.pi)
        + (x / arena[0], y / arena[1])
    )


def winner(centres: Array, x: Array) -> tuple[int, float]:
    """Eq. 7: the neuron with the nearest centre and its squared distance d = (c - x)^T (c - x)."""
    d = ((centres - x) ** 2).sum(axis=1)
    j = int(np.argmin(d))
    return j, float(d[j])


def temperature(trial: int, cfg: LearnerConfig) -> float:
    """T(n) = T(0) decay^n [rad/s], n the trial number from 0."""
    return cfg.t0 * cfg.t_decay**trial


#: A search narrower than this is none [rad/s]: the robot's turn rate is quantized to 1e-4 rad/s,
#: and the eligibility (s - mu) / sigma of so narrow a draw would be the rounding of s - mu over a
#: vanishing sigma (at T(n) = 0.3 x 0.9^n past trial 700 or so, ever larger, then inf and nan).
SEARCH_FLOOR_RPS = 1e-6


def search_width(u: float, trial: int, cfg: LearnerConfig) -> float:
    """Eq. 6: sigma = T(n) f(u_j), f falling from 1 to 0 as the utility rises."""
    z = cfg.f_slope * (u - cfg.f_center)
    f = 1.0 / (1.0 + math.exp(min(z, 700.0)))
    return temperature(trial, cfg) * f


def td_error(r: float, u_next: float, u_prev: float, gamma: float) -> float:
    """Eq. 8: delta = r(t+1) + gamma u_i(t+1) - u_j(t)."""
    return r + gamma * u_next - u_prev


def utility_update(u: float, delta: float, cfg: LearnerConfig) -> float:
    """Eqs. 9-10: u + eta_r delta if delta > 0, else u + eta_p delta."""
    return u + (cfg.eta_r if delta > 0 else cfg.eta_p) * delta


def eligibility(s: float, mu: float, sigma: float) -> float:
    """Characteristic eligibility of w_j: (s - mu) / sigma, 0 where sigma is 0."""
    return (s - mu) / sigma if sigma > 0 else 0.0


def weight_update(w: float, delta: float, e: float, cfg: LearnerConfig) -> float:
    """Eqs. 11-12: w + beta_r delta e if delta > 0, else w + beta_p delta e."""
    return w + (cfg.beta_r if delta > 0 else cfg.beta_p) * delta * e


def centre_shift(c: Array, x: Array, epsilon: float) -> Array:
    """Eq. 13: c + epsilon (x - c)."""
    return c + epsilon * (x - c)
