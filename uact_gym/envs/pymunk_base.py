"""Base class for planar systems simulated with pymunk (Chipmunk2D).

The system module builds its bodies, shapes and joints in :meth:`PymunkEnv._build_space`
and applies its actuator forces in :meth:`PymunkEnv._apply_forces`. pymunk clears body
forces and torques after every ``space.step``, so the base re-applies the (zero-order-hold)
action on every substep. Rendering draws every shape of the space offscreen with Pillow
(no display needed); ``"human"`` shows the same frames in a matplotlib window.
"""

from __future__ import annotations

import functools
import warnings
from typing import Any

import numpy as np
import pymunk

from uact_gym.envs.base import UActEnv
from uact_gym.models._params import check_int, Bound

#: ``set_torque(body, t)`` is ``body.torque = t`` without the type-checking ``__setattr__``
#: pymunk's bodies route every attribute through (it costs more than the call itself, and
#: actuator torques are set at every substep)
set_torque = pymunk.Body.torque.fset

#: Chipmunk's C functions as pymunk binds them (``cpBodyApplyForceAtLocalPoint(body._body,
#: force, point)``...): what pymunk's methods call, without their Python frame, for the
#: per-substep actuator calls
from pymunk._chipmunk_cffi import ffi as _ffi, lib as chipmunk  # noqa: E402

_chipmunk = chipmunk
_CP_VECT = _ffi.typeof("cpVect *")
_set_body_torque = chipmunk.cpBodySetTorque


def cp_vect(x: float, y: float):
    """Chipmunk's ``cpVect`` struct holding ``(x, y)`` (doubles, the same values): a C call
    given it skips cffi's conversion of a tuple (≈ 0.1 µs a vector), for per-substep calls."""
    return _ffi.new(_CP_VECT, (x, y))[0]

_BACKGROUND = (250, 250, 247)
_COLOURS = [(40, 90, 170), (200, 80, 40), (60, 150, 80), (140, 70, 160), (190, 150, 30)]


def idle_space(space: pymunk.Space):
    """Chipmunk's handle of ``space`` when pymunk's ``Space.step`` would do nothing but
    ``cpSpaceStep`` on it (no body added since the last step to check, no Python collision
    handler or post-step callback, nothing queued to add or remove, not threaded), else
    ``None``. Asked anew every control period."""
    if _chipmunk is None:
        return None
    try:  # attribute reads, not a loop of getattr: this runs every control period
        busy = (space.threaded or space._bodies_to_check or space._handlers or space._post_step_callbacks
                or space._add_later or space._remove_later)
    except AttributeError:  # another pymunk's internals: its own step
        return None
    return None if busy else space._space


def space_stepper(space: pymunk.Space):
    """``step(dt)`` for ``space``: Chipmunk's ``cpSpaceStep`` on it when pymunk's
    ``Space.step`` would do nothing else (:func:`idle_space`), else ``space.step``. The same
    C call either way, so the same bits; it saves pymunk's bookkeeping (≈ 1 µs) on every
    substep. Taken anew every control period."""
    handle = idle_space(space)
    if handle is None:
        return space.step
    return functools.partial(_chipmunk.cpSpaceStep, handle)


def apply_held_torques(held: list[tuple[Any, float]]) -> None:
    """``_apply_forces`` of a system whose ``_hold`` returns ``[(Chipmunk body handle, torque
    N·m), ...]``: ``body.torque = torque`` for each, as the C call the property makes (every
    substep: pymunk clears torques after each step). ``_advance`` runs it inline."""
    for body, torque in held:
        _set_body_torque(body, torque)


def _step_held_torques(handle, dt: float, substeps: int, held: list[tuple[Any, float]]) -> None:
    """``substeps`` times: :func:`apply_held_torques` (``held``), then ``cpSpaceStep(handle,
    dt)``; for two and three bodies without the inner loop (the same calls in the same order)."""
    space_step = _chipmunk.cpSpaceStep
    if len(held) == 2:
        (body1, torque1), (body2, torque2) = held
        for _ in range(substeps):
            _set_body_torque(body1, torque1)
            _set_body_torque(body2, torque2)
            space_step(handle, dt)
    elif len(held) == 3:
        (body1, torque1), (body2, torque2), (body3, torque3) = held
        for _ in range(substeps):
            _set_body_torque(body1, torque1)
            _set_body_torque(body2, torque2)
            _set_body_torque(body3, torque3)
            space_step(handle, dt)
    else:
        for _ in range(substeps):
            for body, torque in held:
                _set_body_torque(body, torque)
            space_step(handle, dt)


def _can_show_windows(backend: str) -> bool:
    """Whether matplotlib's ``backend`` is interactive (a third-party one is assumed to be)."""
    from matplotlib.backends import BackendFilter, backend_registry

    name = backend.lower()
    return name.startswith("module://") or name in backend_registry.list_builtin(BackendFilter.INTERACTIVE)


class PymunkEnv(UActEnv):
    """pymunk engine base. Args as :class:`UActEnv`, plus ``substeps`` (pymunk steps per
    control period, each ``control_period / substeps`` seconds) and ``solver_iterations``
    (Chipmunk's constraint-solver iterations per step)."""

    #: world rectangle ``(x_min, x_max, y_min, y_max)`` in metres shown when rendering,
    #: centred on :meth:`_view_centre`
    view_extent: tuple[float, float, float, float] = (-2.0, 2.0, -1.5, 1.5)

    #: planar wrenches: force (x, y), torque counter-clockwise (see ``UActEnv.apply_wrench``);
    #: ``disturbance_bodies`` name env attributes holding a ``pymunk.Body``
    wrench_shape = (2, 1)

    _transient_attributes = ("_figure", "_image_artist")

    def __init_subclass__(cls, **kwargs: Any) -> None:
        """Log every outermost ``set_state`` call of a system (see :meth:`_capture_sim`)."""
        super().__init_subclass__(**kwargs)
        set_state = cls.__dict__.get("set_state")
        if set_state is None:
            return

        @functools.wraps(set_state)
        def logged_set_state(self, state) -> None:
            if self.__dict__.get("_setting_state"):
                return set_state(self, state)
            self._setting_state = True
            try:
                set_state(self, state)
            finally:
                self._setting_state = False
            self._sim_events.append((self._sim_count, "state", np.array(state, dtype=np.float64)))

        cls.set_state = logged_set_state

    #: Chipmunk steps per control period, solver iterations per step
    engine_options = {"substeps": 10, "solver_iterations": 30}

    def _configure_engine(self, *, substeps: int, solver_iterations: int) -> None:
        self.substeps = check_int("substeps", substeps, Bound(low=1, low_open=False))
        self.solver_iterations = check_int("solver_iterations", solver_iterations, Bound(low=1, low_open=False))
        self.space: pymunk.Space | None = None
        self._figure = None
        self.physics_dt = self.control_period / self.substeps

    # ------------------------------------------------------------------ engine hooks
    def _sim_built(self) -> bool:
        return self.space is not None

    def _build_sim(self) -> None:
        space = pymunk.Space()
        space.iterations = self.solver_iterations
        before = self.__dict__.copy()
        self.space = space
        self._build_space(space)
        #: attributes the scene made (bodies, joints, ...): a copy rebuilds them
        self._sim_attributes = tuple(k for k, v in self.__dict__.items() if k not in before or before[k] is not v)
        # what was done to the scene since it was built: set_state and apply_wrench calls
        # as (actions so far, kind, argument), and every action (rows of a growing buffer)
        self._sim_events: list[tuple[int, str, Any]] = []
        self._wrenches = ()
        self._sim_actions: list[np.ndarray] = []  # each step's checked action (a new array, kept as it is)
        self._sim_count = 0

    def _reset_sim(self) -> None:
        # Chipmunk keeps contact and joint impulses for warm starting: a fresh space forgets them
        self._build_sim()

    def _advance(self, action: np.ndarray) -> None:
        self._sim_actions.append(action)
        self._sim_count += 1
        apply_forces, dt = self._apply_forces, self.physics_dt
        held = self._hold(action)
        if apply_forces is apply_held_torques and not self._wrenches:
            handle = idle_space(self.space)
            if handle is not None:  # apply_held_torques and space.step as their C calls, inline
                _step_held_torques(handle, dt, self.substeps, held)
                return
        step = space_stepper(self.space)
        if self._wrenches:
            for _ in range(self.substeps):
                apply_forces(held)
                if self._wrenches:
                    self._apply_wrenches()
                step(dt)
            return
        for _ in range(self.substeps):
            apply_forces(held)
            step(dt)

    def _disturbance_target(self, name: str) -> pymunk.Body:
        """The ``pymunk.Body`` a name of ``disturbance_bodies`` stands for: by default the
        env attribute of that name (a system keeping its bodies in a list overrides this)."""
        return getattr(self, name)

    def _apply_wrenches(self) -> None:
        """Add this substep's sum of the active wrenches to their bodies (at the centre of
        mass; pymunk clears forces and torques after every step). After the system's
        actuator forces, which may set a body's torque outright."""
        for name, (force, torque) in self._wrench_step().items():
            body = self._disturbance_target(name)
            body.apply_force_at_world_point(tuple(force.tolist()), body.local_to_world(body.center_of_gravity))
            set_torque(body, body.torque + float(torque[0]))

    def _hold(self, action: np.ndarray):
        """What ``_apply_forces`` receives on every substep of one control period: by default
        the action itself; a system may convert it once here (e.g. to body torques)."""
        return action

    def _physics_dt(self) -> float:
        return self.physics_dt

    def _apply_impulse(self, body: str, linear: np.ndarray, angular: np.ndarray) -> None:
        # applied now: the velocities change at once
        pushed = self._disturbance_target(body)
        pushed.apply_impulse_at_world_point(tuple(linear), pushed.local_to_world(pushed.center_of_gravity))
        pushed.angular_velocity += float(angular[0]) / pushed.moment

    def _record_disturbance(self, force, torque, duration, body) -> None:
        self._sim_events.append((self._sim_count, "wrench", (force, torque, duration, body)))

    # ------------------------------------------------------------------ copies
    def _capture_sim(self, state: dict[str, Any]) -> None:
        """Chipmunk keeps constraint impulses between steps (warm starts) that pymunk can
        neither read nor set, and its own ``Space`` copy drops them; so a copy rebuilds the
        scene and replays what was done to it since it was built (the start state, every
        action, every ``apply_wrench``: tens of µs per step of the episode so far), which reproduces
        every bit of it. Changes made to the bodies by other means are not replayed (the
        copy then warns and sets the generalized state). ``_hold``, ``_apply_forces`` and
        ``set_state`` must depend on their arguments and ``params`` only."""
        if self.space is None:
            return
        for name in ("space", *self._sim_attributes, "_sim_events", "_sim_actions", "_sim_count", "_wrenches"):
            state.pop(name, None)
        actions = np.array(self._sim_actions, dtype=np.float64).reshape(self._sim_count, len(self.action_names))
        state["_sim_replay"] = (actions, list(self._sim_events), self.get_state())

    def _restore_sim_copy(self) -> None:
        replay = self.__dict__.pop("_sim_replay", None)
        if replay is None:
            return
        actions, events, expected = replay
        self._build_sim()
        pending = iter(events + [(len(actions), "end", None)])
        index, kind, argument = next(pending)
        for k in range(len(actions) + 1):
            while index == k and kind != "end":
                if kind == "state":
                    self.set_state(argument)
                elif kind == "wrench":
                    self.apply_wrench(*argument)
                else:  # "impulse": (linear, angular), as an earlier version recorded it
                    self.apply_impulse(*argument)
                index, kind, argument = next(pending)
            if k < len(actions):
                self._advance(actions[k])
        if self.get_state().tobytes() != expected.tobytes():
            warnings.warn(f"{type(self).__name__}: the replayed copy differs from the original (its bodies were "
                          "changed other than by set_state, step or apply_wrench); its state is set, its solver "
                          "warm start is lost", RuntimeWarning, stacklevel=3)
            self.set_state(expected)

    # ------------------------------------------------------------------ system hooks
    def _build_space(self, space: pymunk.Space) -> None:
        """Add the system's bodies, shapes and constraints built from ``self.params``."""
        raise NotImplementedError

    def _apply_forces(self, action) -> None:
        """Apply actuator (and modelled friction) forces for one substep; ``action`` is what
        :meth:`_hold` made of the env's action."""
        raise NotImplementedError

    def _view_centre(self) -> tuple[float, float]:
        return (0.0, 0.0)

    def _draw_extras(self, draw, to_pixels) -> None:
        """Optional overlay (targets, traces); ``to_pixels(x, y) -> (u, v)``."""

    # ------------------------------------------------------------------ rendering
    def render(self):
        if self.render_mode is None:
            return None
        frame = self._draw_frame()
        if self.render_mode == "rgb_array":
            return frame
        self._show(frame)
        return None

    def _draw_frame(self) -> np.ndarray:
        from PIL import Image, ImageDraw

        width, height = self.render_size
        cx, cy = self._view_centre()
        x0, x1, y0, y1 = self.view_extent
        scale = min(width / (x1 - x0), height / (y1 - y0))

        def to_pixels(x: float, y: float) -> tuple[float, float]:
            return (width / 2 + (x - cx - (x0 + x1) / 2) * scale, height / 2 - (y - cy - (y0 + y1) / 2) * scale)

        image = Image.new("RGB", (width, height), _BACKGROUND)
        draw = ImageDraw.Draw(image)
        for index, shape in enumerate(self.space.shapes if self.space is not None else []):
            colour = getattr(shape, "colour", None) or _COLOURS[index % len(_COLOURS)]
            body = shape.body
            if isinstance(shape, pymunk.Segment):
                a = body.local_to_world(shape.a)
                b = body.local_to_world(shape.b)
                w = max(1, int(round(2 * shape.radius * scale)))
                draw.line([to_pixels(*a), to_pixels(*b)], fill=colour, width=w)
            elif isinstance(shape, pymunk.Circle):
                c = body.local_to_world(shape.offset)
                u, v = to_pixels(*c)
                rad = shape.radius * scale
                draw.ellipse([u - rad, v - rad, u + rad, v + rad], outline=colour, width=max(1, int(rad / 6)))
                # a spoke shows the rotation
                tip = body.local_to_world(shape.offset + pymunk.Vec2d(shape.radius, 0))
                draw.line([to_pixels(*c), to_pixels(*tip)], fill=colour, width=max(1, int(rad / 8)))
            elif isinstance(shape, pymunk.Poly):
                points = [to_pixels(*body.local_to_world(p)) for p in shape.get_vertices()]
                draw.polygon(points, fill=colour)
        self._draw_extras(draw, to_pixels)
        draw.text((6, 4), f"t = {self.time:5.2f} s", fill=(60, 60, 60))
        return np.asarray(image, dtype=np.uint8)

    def _show(self, frame: np.ndarray) -> None:
        import matplotlib.pyplot as plt

        if self._figure is None:
            if not _can_show_windows(plt.get_backend()):
                if not self.__dict__.get("_warned_no_window"):
                    self._warned_no_window = True
                    warnings.warn(
                        f"render_mode='human': matplotlib's backend {plt.get_backend()!r} cannot open a window "
                        "(no display?), so frames are not shown; use render_mode='rgb_array' to get them",
                        RuntimeWarning, stacklevel=4)
                return
            plt.ion()
            self._figure, ax = plt.subplots()
            ax.set_axis_off()
            self._image_artist = ax.imshow(frame)
        else:
            self._image_artist.set_data(frame)
        self._figure.canvas.draw_idle()
        plt.pause(1e-3)

    def close(self):
        if self._figure is not None:
            import matplotlib.pyplot as plt

            plt.close(self._figure)
            self._figure = None
        super().close()


__all__ = ["PymunkEnv"]
