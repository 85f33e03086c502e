"""Controlled Lagrangian + energy-Casimir stabilization of the slow upright heavy top
(D. E. Chang, J. E. Marsden, CDC 2000; ``docs/reference/heavy_top.md``).

Matching with σ = diag(J₁σ₁, J₂σ₂), ρ = diag(J₁ρ₁, J₂ρ₂), 1/σᵢ + 1/ρᵢ = 1 turns the
rotor equations into d𝒥ᵢ/dt = uᵢ^diss for the controlled momenta 𝒥ᵢ = JᵢΩᵢ + Jᵢρᵢθ̇ᵢ, with

    uᵢ^diss = cᵢ(θ̇ᵢ + 𝒥ᵢ/(εᵢJᵢ)) = (cᵢ/εᵢ)(Ωᵢ + (εᵢ + ρᵢ)θ̇ᵢ),
    uᵢ = [(λᵢ − Jᵢ) uᵢ^diss − Jᵢ(1 − ρᵢ) fᵢ] / (ρᵢλᵢ − Jᵢ),   f = Π × Ω + M g h Γ × χ,

so that the closed loop has the negative effective inertias Aᵢ = λᵢ − Jᵢ/ρᵢ, the upright
spinning top is a maximum of E_Φ and dE_Φ/dt = Σ cᵢ(θ̇ᵢ + 𝒥ᵢ/(εᵢJᵢ))² ≥ 0.
The law itself contains neither the equilibrium spin Ω₃ᵉ nor a₁, a₂; the gains must
satisfy the paper's conditions (eqs. 25, 26 and the bound on εᵢ) at Ω₃ᵉ, checked here.
"""

from __future__ import annotations

import warnings
from typing import Any, Sequence

import numpy as np

from uact_gym.baselines.base import ReferenceController
from uact_gym.models import heavy_top as model
from uact_gym.models.interface import ControlSpec, ObservationLayout

#: the spec's gains (the paper gives no numbers): ρᵢ, εᵢ, cᵢ (N·m·s) and the proof's a₁, a₂
DEFAULT_RHO = 0.08
DEFAULT_EPS = -0.02
DEFAULT_C = 2e-4
DEFAULT_A1 = -200.0
DEFAULT_A2 = -1.0
#: spins at which the conditions are scanned to find the supported range (per rad/s of √(Mgh/Ī₃))
_SCAN_POINTS = 4001
#: relative size below which the non-degeneracy expression of eq. 26 counts as zero
_DEGENERACY_TOL = 1e-9


def _pair(name: str, value: float | Sequence[float]) -> np.ndarray:
    arr = np.broadcast_to(np.asarray(value, dtype=np.float64), (2,)).copy()
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"{name} must be finite, got {value!r}")
    return arr


def gain_conditions(params: model.Params, rho: np.ndarray, eps: np.ndarray, spin: float) -> list[str]:
    """The paper's conditions on (ρᵢ, εᵢ) violated at equilibrium spin ``spin`` = Ω₃ᵉ (rad/s);
    an empty list when all hold. With w = Ω₃ᵉ, Aᵢ = λᵢ − Jᵢ/ρᵢ, Dᵢ = Mgh − Ī₃w² + Aᵢw²:

    * slow top: Ī₃w² < Mgh;
    * eq. 25: (Ī₃w² − Mgh)/w² < Aᵢ < 0 (the left part reads Dᵢ > 0, also at w = 0);
    * εᵢ ∈ (−ρᵢ/(1 + Jᵢw²/(ρᵢDᵢ)), 0) (negative-definite second variation of E_Φ);
    * eq. 26: Jᵢw² + (εᵢ + ρᵢ)(w²(Ī₃ − λᵢ) − Mgh) ≠ 0 (LaSalle: the upright is the only
      invariant set where uᵢ^diss = 0).
    """
    p, w2 = params, float(spin) ** 2
    failed = []
    if not p.I3bar * w2 < p.Mgh:
        failed.append(f"slow top: Ī₃(Ω₃ᵉ)² = {p.I3bar * w2:.4g} must be < Mgh = {p.Mgh:.4g}")
    for i, (lam, J) in enumerate(((p.lambda1, p.J1), (p.lambda2, p.J2))):
        A = lam - J / rho[i]
        D = p.Mgh - p.I3bar * w2 + A * w2
        if not A < 0.0:
            failed.append(f"eq. 25: A{i + 1} = λ{i + 1} − J{i + 1}/ρ{i + 1} = {A:.4g} must be < 0")
        if not D > 0.0:
            failed.append(f"eq. 25: D{i + 1} = Mgh − Ī₃w² + A{i + 1}w² = {D:.4g} must be > 0")
        else:
            eps_low = -rho[i] / (1.0 + J * w2 / (rho[i] * D))
            if not eps_low < eps[i] < 0.0:
                failed.append(f"ε{i + 1} = {eps[i]:.4g} must lie in ({eps_low:.4g}, 0)")
        degeneracy = J * w2 + (eps[i] + rho[i]) * (w2 * (p.I3bar - lam) - p.Mgh)
        scale = J * w2 + abs(eps[i] + rho[i]) * (w2 * abs(p.I3bar - lam) + p.Mgh)
        if not abs(degeneracy) > _DEGENERACY_TOL * scale:
            failed.append(f"eq. 26: J{i + 1}w² + (ε{i + 1} + ρ{i + 1})(w²(Ī₃ − λ{i + 1}) − Mgh) = {degeneracy:.3g} must be ≠ 0")
    return failed


def supported_spin(params: model.Params, rho: np.ndarray, eps: np.ndarray) -> float:
    """Largest w (rad/s) such that :func:`gain_conditions` hold for every |Ω₃ᵉ| ≤ w
    (scanned on a grid up to √(Mgh/Ī₃)); −1 if they fail already at Ω₃ᵉ = 0."""
    spins = np.linspace(0.0, params.critical_spin, _SCAN_POINTS)
    last = -1.0
    for w in spins:
        if gain_conditions(params, rho, eps, w):
            break
        last = float(w)
    return last


class HeavyTopControlledLagrangian(ReferenceController):
    """The Chang–Marsden law on observations with the blocks ``omega`` (Ω, rad/s),
    ``gamma`` (Γ) and ``rotor_rates`` (θ̇, rad/s) of ``models.heavy_top.observation_layout``;
    actions ``[u₁, u₂]``, N·m.

    Args:
        params: the controller's model (may differ from the plant's).
        action_bound: torque bound, N·m (scalar or per rotor).
        rho, eps, c: gains ρᵢ, εᵢ, cᵢ (N·m·s), scalar or per rotor. ρᵢ > Jᵢ/λᵢ is refused
            (it would make Aᵢ ≥ 0), as are εᵢ ≥ 0 and cᵢ ≤ 0 (the fast-top variant with
            cᵢ < 0 of the paper's last remark is not this controller).
        a1, a2: the Casimir coefficients of E_Φ (enter the proof and :meth:`shaped_energy`,
            not the law).
        spin_range: the largest |Ω₃ᵉ| (rad/s) the controller is expected to meet (e.g. the
            env's largest initial spin). A warning is issued if the conditions fail
            anywhere in [0, spin_range]; if they fail at Ω₃ᵉ = 0, ``ValueError``.
        layout: the observation's layout (default: the model's).

    On the first observation after :meth:`reset` it computes Ω₃ᵉ = Π·Γ/Ī₃ and warns if the
    conditions do not hold there. ``supported_spin`` holds the largest safe |Ω₃ᵉ|.
    """

    def __init__(
        self,
        params: model.Params,
        *,
        action_bound: float | Sequence[float],
        rho: float | Sequence[float] = DEFAULT_RHO,
        eps: float | Sequence[float] = DEFAULT_EPS,
        c: float | Sequence[float] = DEFAULT_C,
        a1: float = DEFAULT_A1,
        a2: float = DEFAULT_A2,
        spin_range: float = 0.0,
        layout: ObservationLayout | None = None,
    ):
        bound = _pair("action_bound", action_bound)
        layout = model.observation_layout(model.Task()) if layout is None else layout
        super().__init__(layout.size, -bound, bound)
        self._omega, self._gamma, self._rates = (layout.slice(n) for n in ("omega", "gamma", "rotor_rates"))
        self.params = params
        self.rho, self.eps, self.c = _pair("rho", rho), _pair("eps", eps), _pair("c", c)
        self.a1, self.a2 = float(a1), float(a2)
        p = params
        self.lam = np.array([p.lambda1, p.lambda2])
        self.J = np.array([p.J1, p.J2])
        for i in range(2):
            if not 0.0 < self.rho[i] < self.J[i] / self.lam[i]:
                raise ValueError(
                    f"rho{i + 1} = {self.rho[i]:g} must lie in (0, J{i + 1}/λ{i + 1} = {self.J[i] / self.lam[i]:g}) so that "
                    f"the closed-loop inertia A{i + 1} = λ{i + 1} − J{i + 1}/ρ{i + 1} is negative (eq. 25)")
            if not self.eps[i] < 0.0:
                raise ValueError(f"eps{i + 1} = {self.eps[i]:g} must be negative")
            if not self.c[i] > 0.0:
                raise ValueError(f"c{i + 1} = {self.c[i]:g} must be positive (E_Φ must increase to its maximum)")
        if not self.a1 < -1.0 / p.I3bar:
            raise ValueError(f"a1 = {self.a1:g} must be < −1/Ī₃ = {-1.0 / p.I3bar:g}")
        at_rest = gain_conditions(p, self.rho, self.eps, 0.0)
        if at_rest:
            raise ValueError("controller gains violate the paper's conditions even at Ω₃ᵉ = 0: " + "; ".join(at_rest))
        self.supported_spin = supported_spin(p, self.rho, self.eps)
        self.spin_range = float(spin_range)
        if abs(self.spin_range) > self.supported_spin:
            failed = gain_conditions(p, self.rho, self.eps, self.spin_range)
            warnings.warn(
                f"heavy-top controller: the gains satisfy the paper's conditions only for |Ω₃ᵉ| ≤ "
                f"{self.supported_spin:.4g} rad/s, but spins up to {self.spin_range:.4g} rad/s are expected "
                f"({'; '.join(failed)}); convergence is not guaranteed there", stacklevel=2)
        # precomputed law coefficients: u = k_diss·u_diss + k_f·f, u_diss = g_Ω Ωᵢ + g_θ θ̇ᵢ
        denominator = self.rho * self.lam - self.J
        self._k_diss = (self.lam - self.J) / denominator
        self._k_f = -self.J * (1.0 - self.rho) / denominator
        self._g_omega = self.c / self.eps
        self._g_rate = self.c / self.eps * (self.eps + self.rho)
        self.reset()

    def reset_state(self) -> None:
        self._spin_checked = False

    def equilibrium_spin(self, observation: np.ndarray) -> float:
        """Ω₃ᵉ = Π·Γ/Ī₃ (rad/s) of the controller's model at ``observation``."""
        obs = np.asarray(observation, dtype=np.float64)
        return model.equilibrium_spin(self.params, obs[self._omega], obs[self._gamma], obs[self._rates])

    def shaped_energy(self, observation: np.ndarray, spin: float) -> float:
        """E_Φ (J) of the controller's gains at ``observation``, on the level set of ``spin`` = Ω₃ᵉ."""
        obs = np.asarray(observation, dtype=np.float64)
        return model.shaped_energy(self.params, obs[self._omega], obs[self._gamma], obs[self._rates], spin=spin,
                                   rho=self.rho, eps=self.eps, a1=self.a1, a2=self.a2)

    def act(self, observation: np.ndarray) -> np.ndarray:
        if not self._spin_checked:
            self._spin_checked = True
            spin = self.equilibrium_spin(observation)
            if abs(spin) > self.supported_spin:
                warnings.warn(
                    f"heavy-top controller: Ω₃ᵉ = {spin:.4g} rad/s lies outside the range |Ω₃ᵉ| ≤ "
                    f"{self.supported_spin:.4g} where its gains meet the paper's conditions", stacklevel=2)
        p = self.params
        x = observation.tolist()
        (w1, w2, w3), (g1, g2, _), (r1, r2) = x[self._omega], x[self._gamma], x[self._rates]
        # f₁, f₂ of eq. 12 (the spec's explicit form)
        f1 = (p.lambda2 - p.I3bar) * w2 * w3 + p.J2 * w3 * r2 + p.Mgh * g2
        f2 = (p.I3bar - p.lambda1) * w1 * w3 - p.J1 * w3 * r1 - p.Mgh * g1
        kd, kf, go, gr = self._k_diss, self._k_f, self._g_omega, self._g_rate
        return np.array([
            kd[0] * (go[0] * w1 + gr[0] * r1) + kf[0] * f1,
            kd[1] * (go[1] * w2 + gr[1] * r2) + kf[1] * f2,
        ])


def make_heavy_top_controller(params: model.Params, task: model.Task, spec: ControlSpec,
                              **overrides: Any) -> HeavyTopControlledLagrangian:
    """Factory for ``uact_gym.baselines.make``: the torque bound from the action bounds,
    ``spin_range`` the task's largest initial spin (rad/s) under ``params`` unless overridden."""
    kwargs: dict[str, Any] = dict(action_bound=spec.action_high, spin_range=task.max_initial_spin(params),
                                  layout=spec.layout)
    kwargs.update(overrides)
    return HeavyTopControlledLagrangian(params, **kwargs)


__all__ = ["HeavyTopControlledLagrangian", "make_heavy_top_controller", "gain_conditions", "supported_spin"]
