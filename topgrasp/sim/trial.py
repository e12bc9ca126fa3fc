"""Close, lift, shake: whether a grasp holds its object in the physics simulator.

One trial per grasp, all in the WORLD frame (z up, table top at z = 0):

1. approach: the open hand starts `approach` metres back along the grasp's approach and
   moves to the grasp pose;
2. close: both fingers push with `grip_force` until they stop;
3. lift: the hand rises `lift` metres;
4. shake: one period of a sinusoid along world x, y, z, then about them (at the grasp
   centre), with the stated peak accelerations (ACRONYM's shake).

The object is held when it is off the table and has moved in the hand, since the fingers
closed, by at most `held_motion` and `held_rotation_deg`. A failure gets the first reason
that applies: `collided` (the hand hit something on the way in: it lagged its path, or
something moved), `missed` (the fingers closed on nothing of the object), `pushed` (the
approach or the closing moved the object by more than `pushed` or turned it by more than
`pushed_deg`: the grasp that was planned never happened), `slipped` (it moved or
fell in the hand while lifted or shaken).

mujoco is imported here only: the `sim` extra (`pip install 'topgrasp[sim]'`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from topgrasp.algorithms.collision import GripperSizes
from topgrasp.sim.world import FINGERS, HAND, MOCAP
from topgrasp.simulation import Simulation

#: Why a grasp failed, in the order they are looked for.
REASONS = ("collided", "missed", "pushed", "slipped")
#: How far (m) the hand may stay from the grasp pose after the approach before it counts as
#: blocked.
BLOCKED = 0.004
#: How long (s) each still phase lasts: the objects' settling on the table, the hand's
#: after the approach, the fingers' stop, the hold after lifting and shaking.
REST, SETTLE, CLOSE_MIN, CLOSE_MAX, HOLD = 0.3, 0.05, 0.15, 1.0, 0.1
#: The objects settle (with the hand away) in steps of REST until every speed is below
#: AT_REST (m/s, rad/s), for REST_MAX seconds at most: a leaning box finds its support.
REST_MAX, AT_REST = 3.0, 1e-3
#: Where (m, world z) the hand waits while the objects settle.
PARK = 2.0
#: The hand's speed (m/s) on the way in and up.
SPEED = 0.25


@dataclass(frozen=True)
class Outcome:
    """What one trial did.

    held       : the object stayed in the hand through the lift and the shake
    reason     : None when held; else collided, missed, pushed or slipped
    phase      : where it failed (approach, close, lift, shake x, ... turn z), or None
    moved_mm, turned_deg : how far the object moved and turned in the hand, from closed to
                 the end (or to where it left the hand)
    pushed_mm, pushed_deg : how far the approach and the closing moved and turned the
                 object on the table
    hit        : what the hand touched on its way in (the model's body names: "world" is
                 the table), sorted
    """

    held: bool
    reason: str | None
    phase: str | None
    moved_mm: float
    turned_deg: float
    pushed_mm: float
    pushed_deg: float
    hit: tuple[str, ...] = ()

    def as_dict(self) -> dict:
        return {
            "held": self.held,
            "reason": self.reason,
            "phase": self.phase,
            "moved_mm": round(self.moved_mm, 3),
            "turned_deg": round(self.turned_deg, 3),
            "pushed_mm": round(self.pushed_mm, 3),
            "pushed_deg": round(self.pushed_deg, 3),
            "hit": list(self.hit),
        }


def require_mujoco():
    """The mujoco module; a ConfigError (exit 2: nothing can run) when the `sim` extra is
    not installed."""
    from topgrasp.errors import ConfigError

    try:
        import mujoco
    except ImportError:
        raise ConfigError("the physics check needs MuJoCo: pip install 'topgrasp[sim]'") from None
    return mujoco


def _pose(data, body: int) -> np.ndarray:
    m = np.eye(4)
    m[:3, :3] = data.xmat[body].reshape(3, 3)
    m[:3, 3] = data.xpos[body]
    return m


def _turn_deg(rotation: np.ndarray) -> float:
    cos = (np.trace(rotation) - 1.0) / 2.0
    return float(np.degrees(np.arccos(np.clip(cos, -1.0, 1.0))))


def _axis_angle_matrix(axis: np.ndarray, angle: float) -> np.ndarray:
    x, y, z = axis
    k = np.array([[0.0, -z, y], [z, 0.0, -x], [-y, x, 0.0]])
    return np.eye(3) + np.sin(angle) * k + (1.0 - np.cos(angle)) * (k @ k)


class Trials:
    """A compiled scene in which grasps are tried one after another.

    xml     : world.model_xml's text (the hand's fingertips at its frame's origin: depth 0)
    targets : the object bodies' names, in order; `run` takes an index into them
    """

    def __init__(self, xml: str, targets: list[str], settings: Simulation, gripper: GripperSizes):
        mujoco = self._mj = require_mujoco()
        self.model = mujoco.MjModel.from_xml_string(xml)
        self.data = mujoco.MjData(self.model)
        self.settings = settings
        self.max_opening, self.min_opening = gripper.max_opening, gripper.min_opening
        m = self.model
        self.hand = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, HAND)
        self.mocap = m.body_mocapid[mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, MOCAP)]
        self.bodies = [mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, n) for n in targets]
        self.fingers = [mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, n) for n in FINGERS]
        self.finger_bodies = [mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, n) for n in FINGERS]
        self.gripper_bodies = np.array([self.hand, *self.finger_bodies])
        hand_joint = m.body_jntadr[self.hand]
        self.hand_qpos = m.jnt_qposadr[hand_joint]
        self.finger_qpos = [m.jnt_qposadr[j] for j in self.fingers]
        self.finger_dof = [m.jnt_dofadr[j] for j in self.fingers]
        self.contype = m.geom_contype.copy()
        self.conaffinity = m.geom_conaffinity.copy()
        self.geoms = [np.flatnonzero(m.geom_bodyid == b) for b in self.bodies]
        # Objects settle once, with the hand parked far above: every trial starts from
        # their rest (a leaning object finds its support before the hand comes).
        park = np.eye(4)
        park[2, 3] = PARK
        self._set_hand(park)
        mujoco.mj_forward(m, self.data)
        hand_dofs = [m.jnt_dofadr[hand_joint] + i for i in range(6)] + self.finger_dof
        objects = np.setdiff1d(np.arange(m.nv), hand_dofs)
        settled = 0.0
        while settled < REST_MAX:
            self._hold(REST)
            settled += REST
            if objects.size == 0 or np.abs(self.data.qvel[objects]).max() < AT_REST:
                break
        self.rest = self.data.qpos.copy()

    # -- the hand's path

    def _set_hand(self, pose: np.ndarray) -> None:
        """Put the hand (and the mocap leading it) at `pose`, at rest."""
        quat = np.empty(4)
        self._mj.mju_mat2Quat(quat, pose[:3, :3].ravel())
        q = self.hand_qpos
        self.data.qpos[q : q + 3] = pose[:3, 3]
        self.data.qpos[q + 3 : q + 7] = quat
        self._place(pose)

    def _place(self, hand: np.ndarray) -> None:
        mj, d = self._mj, self.data
        quat = np.empty(4)
        mj.mju_mat2Quat(quat, hand[:3, :3].ravel())
        d.mocap_pos[self.mocap] = hand[:3, 3]
        d.mocap_quat[self.mocap] = quat

    def _steps(self, seconds: float) -> int:
        return max(1, int(round(seconds / self.settings.timestep)))

    def _move(self, path, hits: set[int] | None = None) -> None:
        """Step while the mocap follows path(s) for s in [0, 1]; with `hits`, add to it every
        body the hand touches on the way."""
        n = path.steps
        d, gripper = self.data, self.gripper_bodies
        for i in range(1, n + 1):
            self._place(path(i / n))
            self._mj.mj_step(self.model, d)
            if hits is not None and d.ncon:
                pairs = self.model.geom_bodyid[d.contact.geom[: d.ncon]]
                touching = np.isin(pairs, gripper)
                hits.update(pairs[touching[:, ::-1] & ~touching].tolist())

    def _lag(self) -> float:
        """How far (m) the hand is from where the mocap leads it."""
        return float(np.linalg.norm(self.data.xpos[self.hand] - self.data.mocap_pos[self.mocap]))

    def _hold(self, seconds: float) -> None:
        self._mj.mj_step(self.model, self.data, nstep=self._steps(seconds))

    # -- contacts

    def _touching(self, body: int) -> set[int]:
        """Which fingers (0, 1) touch `body` now."""
        d, m = self.data, self.model
        touched = set()
        for c in d.contact[: d.ncon]:
            b1, b2 = m.geom_bodyid[c.geom1], m.geom_bodyid[c.geom2]
            for k, f in enumerate(self.finger_bodies):
                if {b1, b2} == {f, body}:
                    touched.add(k)
        return touched

    def _only_near(self, target: int, centre: np.ndarray, reach: float) -> None:
        """Collide only the objects within `reach` (m, horizontally) of the grasp centre:
        the others cannot take part in this trial, and resting contacts cost steps."""
        m = self.model
        m.geom_contype[:] = self.contype
        m.geom_conaffinity[:] = self.conaffinity
        for k, geoms in enumerate(self.geoms):
            if k == target:
                continue
            xy = self.model.geom_pos[geoms]  # body frame: positions relative to the body
            origin = self.data.xpos[self.bodies[k]][:2]
            radius = float(np.max(np.linalg.norm(xy[:, :2], axis=1) + m.geom_rbound[geoms]))
            if np.linalg.norm(origin - centre[:2]) - radius > reach:
                m.geom_contype[geoms] = 0
                m.geom_conaffinity[geoms] = 0

    # -- one trial

    def run(self, target: int, grasp_pose: np.ndarray, opening: float, depth: float) -> Outcome:
        """Try one grasp on object `target`.

        grasp_pose : (4, 4) the grasp frame in the world (x approach, y closing, origin the
                     grasp centre)
        opening    : (m) how far the fingers open before closing
        depth      : (m) how far the fingertips reach below the grasp centre
        """
        mj, m, d, s = self._mj, self.model, self.data, self.settings
        mj.mj_resetData(m, d)
        d.qpos[:] = self.rest
        body = self.bodies[target]
        approach = grasp_pose[:3, 0]
        grasp_hand = grasp_pose.copy()
        grasp_hand[:3, 3] = grasp_pose[:3, 3] + depth * approach
        start = grasp_hand.copy()
        start[:3, 3] -= s.approach * approach
        reach = self.max_opening / 2.0 + 0.03
        self._only_near(target, grasp_pose[:3, 3], reach)
        self._set_hand(start)
        opening = min(max(opening, self.min_opening), self.max_opening)
        for q in self.finger_qpos:
            d.qpos[q] = (self.max_opening - opening) / 2.0
        mj.mj_forward(m, d)
        placed = _pose(d, body)

        def displaced() -> tuple[float, float]:
            now = _pose(d, body)
            turned = _turn_deg(placed[:3, :3].T @ now[:3, :3])
            return float(np.linalg.norm(now[:3, 3] - placed[:3, 3])), turned

        hits: set[int] = set()
        self._move(_Line(start, grasp_hand, self._steps(s.approach / SPEED)), hits)
        self._hold(SETTLE)
        hit = tuple(sorted(self._mj.mj_id2name(m, self._mj.mjtObj.mjOBJ_BODY, b) for b in hits))
        pushed, turned = displaced()
        shifted = pushed > s.pushed or turned > s.pushed_deg
        if self._lag() > BLOCKED or (shifted and hits):
            return Outcome(False, "collided", "approach", 0.0, 0.0, 1e3 * pushed, turned, hit)
        if shifted:  # it moved by itself (still sliding off a support): from where it is now
            placed = _pose(d, body)

        d.ctrl[:] = s.grip_force
        self._hold(CLOSE_MIN)
        waited = CLOSE_MIN
        while waited < CLOSE_MAX and np.abs(d.qvel[self.finger_dof]).max() > 1e-3:
            self._hold(0.02)
            waited += 0.02
        pushed, turned = displaced()
        if len(self._touching(body)) < 2:
            return Outcome(False, "missed", "close", 0.0, 0.0, 1e3 * pushed, turned, hit)
        if pushed > s.pushed or turned > s.pushed_deg:
            return Outcome(False, "pushed", "close", 0.0, 0.0, 1e3 * pushed, turned, hit)
        in_hand = np.linalg.inv(_pose(d, self.hand)) @ _pose(d, body)

        def moved() -> tuple[float, float]:
            now = np.linalg.inv(_pose(d, self.hand)) @ _pose(d, body)
            delta = np.linalg.inv(in_hand) @ now
            return 1e3 * float(np.linalg.norm(now[:3, 3] - in_hand[:3, 3])), _turn_deg(
                delta[:3, :3]
            )

        def failed(phase: str) -> Outcome | None:
            mm, deg = moved()
            if (
                mm > 1e3 * s.held_motion
                or deg > s.held_rotation_deg
                or len(self._touching(body)) < 2
            ):
                return Outcome(False, "slipped", phase, mm, deg, 1e3 * pushed, turned, hit)
            return None

        lifted = grasp_hand.copy()
        lifted[2, 3] += s.lift
        self._move(_Line(grasp_hand, lifted, self._steps(s.lift / SPEED)))
        self._hold(HOLD)
        if (out := failed("lift")) is not None:
            return out
        period = 1.0 / s.shake_frequency
        omega = 2.0 * np.pi * s.shake_frequency
        shift = s.shake_acceleration / omega**2
        turn = s.shake_angular_acceleration / omega**2
        for name, axis in zip("xyz", np.eye(3)):
            self._move(_Shake(lifted, axis, shift, 0.0, self._steps(period)))
            if (out := failed(f"shake {name}")) is not None:
                return out
        for name, axis in zip("xyz", np.eye(3)):
            self._move(_Shake(lifted, axis, 0.0, turn, self._steps(period)))
            if (out := failed(f"turn {name}")) is not None:
                return out
        self._hold(HOLD)
        if (out := failed("shake")) is not None:
            return out
        mm, deg = moved()
        return Outcome(True, None, None, mm, deg, 1e3 * pushed, turned, hit)


class _Line:
    """From pose a to pose b (same rotation) with a smooth (minimum-jerk) speed profile."""

    def __init__(self, a: np.ndarray, b: np.ndarray, steps: int):
        self.a, self.b, self.steps = a, b, steps

    def __call__(self, s: float) -> np.ndarray:
        w = s**3 * (10.0 - 15.0 * s + 6.0 * s**2)
        out = self.a.copy()
        out[:3, 3] = (1.0 - w) * self.a[:3, 3] + w * self.b[:3, 3]
        return out


class _Shake:
    """One sinusoid period about `pose`: a shift of `shift` m along world `axis`, and a
    turn of `turn` rad about it through the pose's origin."""

    def __init__(self, pose: np.ndarray, axis: np.ndarray, shift: float, turn: float, steps: int):
        self.pose, self.axis, self.shift, self.turn, self.steps = pose, axis, shift, turn, steps

    def __call__(self, s: float) -> np.ndarray:
        wave = np.sin(2.0 * np.pi * s)
        out = self.pose.copy()
        out[:3, 3] += self.shift * wave * self.axis
        out[:3, :3] = _axis_angle_matrix(self.axis, self.turn * wave) @ self.pose[:3, :3]
        return out
