"""Base class for spatial systems simulated with MuJoCo.

The system module writes its MJCF from ``self.params`` in :meth:`MujocoSimEnv._model_xml`
(so every physical parameter is a constructor kwarg; nothing is hand-tuned in an asset
file) and maps the action to ``data.ctrl`` in :meth:`MujocoSimEnv._set_control`. The base
compiles the model, steps ``frame_skip = control_period / timestep`` times per action and
renders with Gymnasium's :class:`~gymnasium.envs.mujoco.mujoco_rendering.MujocoRenderer`
(headless with ``MUJOCO_GL=egl`` or ``osmesa``).

The integrator defaults to RK4: the systems here are conservative or nearly so, and the
tests compare MuJoCo against the models' conservation laws, which RK4 keeps far better
than semi-implicit Euler at the same step.
"""

from __future__ import annotations

import functools
import os
import sys
from typing import Any, Callable, ClassVar

import mujoco
import numpy as np
from numpy.lib.stride_tricks import as_strided

from uact_gym.envs.base import UActEnv, check_choice
from uact_gym.models._params import check_value, POSITIVE


#: smallest offscreen buffer compiled into every model (pixels), so default renders fit
MIN_OFFSCREEN = (640, 480)


def mjcf_float(value: float) -> str:
    """A float for MJCF text, exact to the last bit."""
    return f"{float(value):.17g}"


def mjcf_vector(values) -> str:
    """A vector for MJCF text (space separated, exact)."""
    return " ".join(mjcf_float(v) for v in values)


#: MuJoCo's integrators, by the names the ``integrator`` argument takes
INTEGRATORS = ("RK4", "implicitfast", "implicit", "Euler")


def check_display() -> None:
    """Raise ``ValueError`` when MuJoCo's ``"human"`` viewer (a GLFW window, whatever
    ``MUJOCO_GL`` says) cannot open: on Linux without ``DISPLAY`` or ``WAYLAND_DISPLAY``,
    where GLFW would abort the whole Python process instead of raising."""
    if sys.platform.startswith("linux") and not (os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY")):
        raise ValueError("render_mode='human' needs a display, and neither DISPLAY nor WAYLAND_DISPLAY is set "
                         f"(MUJOCO_GL={os.environ.get('MUJOCO_GL')!r}); use render_mode='rgb_array' (headless with "
                         "MUJOCO_GL=egl or osmesa) and save or show the frames")


_BAD_STATE_WARNINGS = (mujoco.mjtWarning.mjWARN_BADQPOS, mujoco.mjtWarning.mjWARN_BADQVEL, mujoco.mjtWarning.mjWARN_BADQACC)
#: their counters are adjacent in ``data.warning``: one slice of its counts (a live view per build)
_BAD_STATE_SLICE = slice(min(map(int, _BAD_STATE_WARNINGS)), max(map(int, _BAD_STATE_WARNINGS)) + 1)
if _BAD_STATE_SLICE.stop - _BAD_STATE_SLICE.start != len(_BAD_STATE_WARNINGS):
    raise ImportError(f"MuJoCo's bad-state warnings {_BAD_STATE_WARNINGS} are not adjacent: mujoco_base reads them as one slice")


def qpos_qvel_reader(data: mujoco.MjData) -> Callable[[], np.ndarray]:
    """A function returning ``np.concatenate((data.qpos, data.qvel))`` (a new float64 array),
    cheaper where MuJoCo allows: with nq == nv and qvel a whole number of float64s past qpos
    (MjData aligns its arrays to 64 bytes), the ``flatten`` of one read-only (2, nq) view
    whose rows are qpos and qvel — the same floats in one NumPy call (tests/test_fast_paths.py);
    else concatenate itself."""
    qpos, qvel = data.qpos, data.qvel
    gap = qvel.ctypes.data - qpos.ctypes.data
    if qpos.size == qvel.size and qpos.strides == qvel.strides == (8,) and gap >= qpos.nbytes and gap % 8 == 0:
        return as_strided(qpos, shape=(2, qpos.size), strides=(gap, 8), writeable=False).flatten
    return functools.partial(np.concatenate, (qpos, qvel))


class MujocoSimEnv(UActEnv):
    """MuJoCo engine base. Args as :class:`UActEnv`, plus ``timestep`` (physics step, s;
    ``control_period`` must be a whole multiple of it) and ``integrator`` (MuJoCo's name:
    ``"RK4"``, ``"implicitfast"``, ``"implicit"``, ``"Euler"``)."""

    default_camera_config: ClassVar[dict[str, Any]] = {"distance": 2.0, "elevation": -20.0, "azimuth": 90.0}

    #: spatial wrenches: force and torque, world ``(3,)`` each (see ``UActEnv.apply_wrench``);
    #: ``disturbance_bodies`` name MuJoCo bodies
    wrench_shape = (3, 3)

    _transient_attributes = ("_renderer", "_reset_backup")

    #: MuJoCo's physics step (s; ``control_period`` must be a whole multiple) and integrator
    engine_options = {"timestep": 0.002, "integrator": "RK4"}

    def _configure_engine(self, *, timestep: float, integrator: str) -> None:
        self.timestep = check_value("timestep", timestep, POSITIVE)
        self.integrator = check_choice("integrator", integrator, INTEGRATORS)
        if self.render_mode == "human":
            check_display()
        self.model: mujoco.MjModel | None = None
        self.data: mujoco.MjData | None = None
        self._renderer = None
        #: impulses for the next step, ``(body, (6,) N·s and N·m·s)``, summed per body
        self._pending_push: dict[str, np.ndarray] | None = None
        #: ``xfrc_applied`` rows written by the last physics step (zeroed before the next)
        self._forced_rows: list[int] = []
        self._diverged = False
        control_period = self.control_period
        ratio = control_period / self.timestep
        if ratio < 1 - 1e-9 or abs(ratio - round(ratio)) > 1e-6:
            raise ValueError(
                f"control_period ({control_period:g} s) must be a whole multiple of timestep ({self.timestep:g} s)"
            )
        self.frame_skip = int(round(ratio))

    # ------------------------------------------------------------------ engine hooks
    def _sim_built(self) -> bool:
        return self.model is not None

    def _build_sim(self) -> None:
        model = mujoco.MjModel.from_xml_string(self._model_xml())
        model.opt.timestep = self.timestep
        model.opt.integrator = getattr(mujoco.mjtIntegrator, f"mjINT_{self.integrator.upper()}")
        self.model = model
        self.data = mujoco.MjData(model)
        self._bind_data_views()
        self._clear_disturbances()
        self._diverged = False
        if self._renderer is not None:
            self._renderer.close()
            self._renderer = None
        self._on_model_built()

    def _reset_sim(self) -> None:
        mujoco.mj_resetData(self.model, self.data)
        self._clear_disturbances()
        self._diverged = False

    def _clear_disturbances(self) -> None:
        self._pending_push = None
        self._wrenches = ()
        self._forced_rows = []

    def _sim_diverged(self) -> bool:
        return self._diverged

    # ------------------------------------------------------------------ copies and rollback
    #: live views into ``self.data`` used every step, made after each build and for a copy
    #: (never pickled): the bad-state warnings' counters (``data.warning[i].number``), qpos,
    #: qvel, ctrl, and :func:`qpos_qvel_reader`'s function
    _DATA_VIEWS = ("_bad_state_counts", "_qpos_now", "_qvel_now", "_ctrl_now", "_read_qpos_qvel")

    def _bind_data_views(self) -> None:
        d = self.data
        self._bad_state_counts = d.warning.number[_BAD_STATE_SLICE]
        self._qpos_now, self._qvel_now, self._ctrl_now = d.qpos, d.qvel, d.ctrl
        self._read_qpos_qvel = qpos_qvel_reader(d)

    def _capture_sim(self, state: dict[str, Any]) -> None:
        # MjModel and MjData pickle and copy whole (qpos, qvel, act, ctrl, warm start, time,
        # xfrc_applied, warning counters...); the live views are made anew
        for name in self._DATA_VIEWS:
            state.pop(name, None)

    def _restore_sim_copy(self) -> None:
        if self.data is not None:
            self._bind_data_views()

    def _backup_sim(self) -> Any:
        # a reset that keeps the model resets ``data`` in place: keep its bytes (a spare
        # MjData of the same model, made once, and mj_copyData: a few µs)
        if self.data is None:
            return None
        spare = self.__dict__.get("_reset_backup")
        if spare is None or spare[0] is not self.model:
            spare = self._reset_backup = (self.model, mujoco.MjData(self.model))
        mujoco.mj_copyData(spare[1], self.model, self.data)
        return self.data, spare[1]

    def _restore_sim(self, backup: Any, abandoned: Any) -> None:
        if backup is not None:
            mujoco.mj_copyData(backup[0], self.model, backup[1])
        if abandoned.get("model") is not self.model:
            self._renderer = None  # the failed reset's rebuild closed it; made anew when needed

    def _advance(self, action: np.ndarray) -> None:
        # MuJoCo silently resets the data when it meets a non-finite or huge state; its
        # warning counters are how we learn of it (the base then ends the episode)
        if self._diverged:
            return
        counts = self._bad_state_counts
        warnings_before = sum(counts.tolist())  # the bad-state warnings so far
        self._set_control(action)
        if self._pending_push is None and not self._wrenches and not self._forced_rows:
            mujoco.mj_step(self.model, self.data, self.frame_skip)  # nstep positional: a cheaper call
        else:
            self._step_disturbed()
        self._diverged = sum(counts.tolist()) != warnings_before

    def _step_disturbed(self) -> None:
        """The physics steps of one control period with pushes: before each, the rows of
        ``xfrc_applied`` that the last one wrote are zeroed and every pushed body's row is
        written with the sum of what acts on it (the active wrenches; the pending impulses
        as impulse / timestep on the first step); once nothing is active the rest run at once."""
        m, d = self.model, self.data
        xfrc = d.xfrc_applied
        impulses, self._pending_push = self._pending_push, None
        left = self.frame_skip
        while left:
            for row in self._forced_rows:
                xfrc[row] = 0.0
            self._forced_rows = []
            if impulses is None and not self._wrenches:
                mujoco.mj_step(m, d, nstep=left)
                return
            rows = {body: np.concatenate(wrench) for body, wrench in self._wrench_step().items()} if self._wrenches else {}
            for body, impulse in (impulses or {}).items():
                rows[body] = impulse / self.timestep if body not in rows else rows[body] + impulse / self.timestep
            impulses = None
            for body, wrench in rows.items():
                row = m.body(body).id
                xfrc[row] = wrench
                self._forced_rows.append(row)
            mujoco.mj_step(m, d)
            left -= 1

    def _physics_dt(self) -> float:
        return self.timestep

    def _apply_impulse(self, body: str, linear: np.ndarray, angular: np.ndarray) -> None:
        # delivered as a constant wrench over the first physics step of the next step
        impulse = np.concatenate((linear, angular))
        pending = dict(self._pending_push or {})
        pending[body] = impulse if body not in pending else pending[body] + impulse
        self._pending_push = pending

    # ------------------------------------------------------------------ system hooks
    def _model_xml(self) -> str:
        """MJCF text of the system, built from ``self.params``."""
        raise NotImplementedError

    def _mjcf_preamble(self, name: str, gravity: float, extra_assets: str = "", skybox: bool = True) -> str:
        """The part of every model before ``<default>``/``<worldbody>``: compiler, gravity
        along −z (m/s²), an offscreen buffer large enough for ``render_size``, a headlight,
        the checker floor material ``grid`` and a sky. ``extra_assets``: more asset lines."""
        width, height = (max(a, b) for a, b in zip(self.render_size, MIN_OFFSCREEN))
        sky = ('    <texture name="sky" type="skybox" builtin="gradient" rgb1="0.95 0.95 1" rgb2="0.6 0.7 0.85" '
               'width="64" height="64"/>\n') if skybox else ""
        return f"""
<mujoco model="{name}">
  <compiler angle="radian" autolimits="true"/>
  <option gravity="0 0 {mjcf_float(-gravity)}"/>
  <visual>
    <global offwidth="{width}" offheight="{height}"/>
    <headlight ambient="0.35 0.35 0.35" diffuse="0.6 0.6 0.6"/>
  </visual>
  <asset>
    <texture name="grid" type="2d" builtin="checker" rgb1="0.85 0.85 0.82" rgb2="0.7 0.7 0.68" width="256" height="256"/>
    <material name="grid" texture="grid" texrepeat="8 8"/>
{sky}{extra_assets}  </asset>"""

    def _on_model_built(self) -> None:
        """Look up ids (joints, bodies, actuators) after each (re)build."""

    def _set_control(self, action: np.ndarray) -> None:
        self._ctrl_now[...] = action  # data.ctrl[:] = action: the same copy, NumPy's cheapest index (no slice object)

    # ------------------------------------------------------------------ rendering
    def render(self):
        if self.render_mode is None:
            return None
        if self._renderer is None:
            if self.render_mode == "rgb_array" and not os.environ.get("DISPLAY"):
                os.environ.setdefault("MUJOCO_GL", "egl")  # headless by default
            from gymnasium.envs.mujoco.mujoco_rendering import MujocoRenderer

            width, height = self.render_size
            self._renderer = MujocoRenderer(
                self.model, self.data, default_cam_config=dict(self.default_camera_config), width=width, height=height
            )
        return self._renderer.render(self.render_mode)

    def close(self):
        if self._renderer is not None:
            self._renderer.close()
            self._renderer = None
        super().close()


__all__ = ["MujocoSimEnv"]
