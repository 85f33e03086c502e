"""Every system's default physical parameters (and the reference controllers' published
gains) are the source's values: each entry below names where its numbers come from. The
registered env must use them too (``gym.make(id)`` with no kwargs), so a default changed in
an env's constructor shows as well as one changed in a model's ``Params``.

g = 9.81 m/s² everywhere: every spec states it. "The <system> spec" is the system's page
``docs/reference/<system>.md``.
"""

import math

import gymnasium as gym
import pytest

import uact_gym
from uact_gym import baselines
from uact_gym.models import (cart_pendulum, diver, double_pendulum, heavy_top, spherical_pendulum, two_k_pi,
                             unicycle)

#: env id -> (model, {parameter: value}, source of the values)
DEFAULTS = {
    "UAct/Unicycle-v0": (unicycle, {
        "M": 98.0, "m": 2.0, "r": 0.25, "l": 1.0, "I_M": 22.0, "I_m": 2.0, "g": 9.81,
        "mu_theta": 1.0, "mu_phi": 5.0, "c_theta": 1.0, "c_phi": 10.0, "bearing_reaction": False,
    }, "T. C. Kuo, adaptive hierarchical decoupling sliding-mode control of an electric unicycle "
       "(slides), digits restored by the unicycle spec; I_θ = 120, I_φ = 8.25 kg·m²"),
    "UAct/HeavyTop-v0": (heavy_top, {
        "M": 1.0, "h": 0.1, "g": 9.81, "lambda1": 0.02, "lambda2": 0.02, "I3bar": 0.01, "J1": 0.002, "J2": 0.002,
    }, "heavy-top spec's defaults for Chang & Marsden, CDC 2000 (Mgh = 0.981 N·m)"),
    "UAct/Diver-v0": (diver, {
        "L1": 0.6, "L2": 0.6, "L3": 0.6, "m1": 70 / 3, "m2": 70 / 3, "m3": 70 / 3, "g": 9.81,
    }, "diver spec's defaults for Gans' lectures 25-26 (a 70 kg diver in three equal links)"),
    "UAct/DoublePendulum-v0": (double_pendulum, {
        "l1": 1.0, "l2": 1.0, "m1": 1.0, "m2": 1.0, "g": 9.81,
    }, "the model's documented defaults (Gans' lecture 26 gives none): unit links"),
    "UAct/CartPendulumSync-v0": (cart_pendulum, {
        "M": 1.0, "m": 1.0, "l": 1.0, "g": 9.81,
    }, "Shiriaev, Freidovich, Gusev (ACC 2009) slides 28-29: cart mass = bob mass = length = 1"),
    "UAct/SphericalPendulum-v0": (spherical_pendulum, {
        "M": 1.0, "m": 1.0, "l": 1.0, "g": 9.81,
    }, "Shiriaev, Freidovich, Gusev (ACC 2009) slide 27 via the spherical-pendulum spec"),
    "UAct/2kPi-v0": (two_k_pi, {
        "g": 9.81, "upper_arm_length": 0.32, "forearm_length": 0.28, "shoulder_offset": 0.30, "rod_length": 0.40,
        "rod_mass": 0.06, "tip_mass": 0.05, "speed_loop_time": 0.066,
    }, "Lenoir, Martin, Rouchon, 2kπ the juggling robot (CDC 1998) §6 and the 2kπ spec: arm 0.32 + 0.28 m, "
       "rod 0.40 m, 66 ms speed loop, O 0.30 m in front of the shoulder, 0.06 kg rod + 0.05 kg tip"),
}


def test_every_system_is_pinned():
    assert set(DEFAULTS) == set(uact_gym.ENV_IDS)


@pytest.mark.parametrize("env_id", sorted(DEFAULTS))
def test_default_params_are_the_sources_values(env_id):
    model, values, source = DEFAULTS[env_id]
    assert source
    for params in (model.Params(), gym.make(env_id).unwrapped.params):
        for name, value in values.items():
            assert getattr(params, name) == pytest.approx(value, rel=1e-12), f"{env_id} {name} ({source})"


def test_derived_values_stated_by_the_sources():
    """Numbers the sources state of the defaults, derived here by each model."""
    u = unicycle.Params()
    assert (u.I_theta, u.I_phi) == pytest.approx((120.0, 8.25), rel=1e-12)   # unicycle spec
    assert heavy_top.Params().Mgh == pytest.approx(0.981, rel=1e-12)         # heavy-top spec
    assert two_k_pi.Params().l_H == pytest.approx(0.350, abs=5e-4)            # paper: l_H = 0.35 m
    assert math.sqrt(two_k_pi.Params().l_H / 9.81) == pytest.approx(0.189, abs=5e-4)  # paper: 189 ms


def test_reference_controller_gains_are_the_published_ones():
    """Unicycle: α = 0.1, β = 1, γ_v = γ_c = 1, k_TH = 1, Φ = 0.1 (unicycle spec); heavy top:
    ρᵢ = 0.08, εᵢ = −0.02, cᵢ = 2·10⁻⁴ N·m·s, a₁ = −200, a₂ = −1 (heavy-top spec)."""
    c = baselines.make(gym.make("UAct/Unicycle-v0"))
    assert (c.alpha, c.beta, c.gamma_v, c.gamma_c, c.k_theta, c.boundary_layer) == (0.1, 1.0, 1.0, 1.0, 1.0, 0.1)
    t = baselines.make(gym.make("UAct/HeavyTop-v0"))
    assert tuple(t.rho) == (0.08, 0.08) and tuple(t.eps) == (-0.02, -0.02) and tuple(t.c) == (2e-4, 2e-4)
    assert (t.a1, t.a2) == (-200.0, -1.0)
