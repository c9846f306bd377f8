"""A Fetch arm with gymnasium-robotics' mocap end-effector control."""

from __future__ import annotations

from collections.abc import Sequence

import mujoco
import numpy as np

from bimanual_gym.robots.base import Robot, RobotGroup
from bimanual_gym.robots.fetch_model import ARM_JOINTS, BASE_OFFSET, FINGER_JOINTS, GRIPPER_BODIES, fetch_robot_spec
from bimanual_gym.views import DataViews, flat_index

GRIPPER_LOCKS = (None, "open", "closed")

# Orientation of Fetch's gripper pointing down for a robot facing +x (the value gymnasium-robotics' Fetch holds).
_GRIPPER_DOWN = np.array([np.sqrt(0.5), 0.0, np.sqrt(0.5), 0.0])
_FINGER_OPEN = 0.05

# Contact depth (m) past which the mocap weld stops pushing a gripper or finger deeper. The weld pulls with practically
# unbounded force (kilonewtons towards a 5 cm target), while a block's contact yields about 100 N per cm, so unbounded
# it sank fingers 1-3 cm into blocks and blocks into the table within one step (docs/reliability.md, "Contacts"). In
# the scripted pick-and-place, 90% of the hands' contacts are under 0.4 mm deep: grasping and carrying are unchanged.
CONTACT_PUSH_DEPTH = 0.003


def yaw_quaternion(yaw: float) -> np.ndarray:
    return np.array([np.cos(yaw / 2), 0.0, 0.0, np.sin(yaw / 2)])


class FetchArm(Robot):
    """A Fetch robot whose gripper follows a mocap body, controlled exactly like gymnasium-robotics' Fetch.

    Action ``[dx, dy, dz, grip]`` in ``[-1, 1]``: the end-effector target moves by ``action[:3] * 0.05`` m from
    the gripper's current position (world frame), the gripper orientation is held pointing down, and both fingers
    are position-controlled to ``finger position + grip`` (so ``+1`` opens, ``-1`` closes), as in Fetch.

    One bound keeps contacts physical, where Fetch has none: before every physics substep, the mocap target is held
    back along the normal of each contact of the gripper or fingers that is deeper than :data:`CONTACT_PUSH_DEPTH`,
    so that the weld stops pushing deeper into it. Free motion, and contacts shallower than that, are exactly Fetch's.

    Entity state (24 values): 7 arm joint positions, 7 arm joint velocities x dt, gripper-site position (3),
    gripper-site linear velocity x dt (3), 2 finger positions, 2 finger velocities x dt. Velocities are
    multiplied by the control period, as gymnasium-robotics does, so they read as displacement per step.

    :param name: element prefix in the compiled model
    :param base_position: world position of the robot base
    :param yaw: heading of the robot (0 faces +x)
    :param gripper_lock: ``None`` (the grip action works), ``"open"`` or ``"closed"`` (the fingers are held there and
        the grip action has no effect; used by the tasks that lock the grippers)
    :param control_dt: duration of one env step, for the velocity scaling
    """

    action_dim = 4
    state_dim = 2 * len(ARM_JOINTS) + 6 + 2 * len(FINGER_JOINTS)
    position_scale = 0.05

    def __init__(
        self,
        name: str,
        base_position: np.ndarray,
        yaw: float,
        gripper_lock: str | None = None,
        control_dt: float = 0.04,
    ) -> None:
        super().__init__(name)
        if gripper_lock not in GRIPPER_LOCKS:
            raise ValueError(f"gripper_lock must be one of {GRIPPER_LOCKS}, got {gripper_lock!r}")
        self.base_position = np.asarray(base_position, dtype=float)
        self.yaw = float(yaw)
        self.gripper_lock = gripper_lock
        self.control_dt = control_dt
        self.gripper_quat = np.zeros(4)
        mujoco.mju_mulQuat(self.gripper_quat, yaw_quaternion(self.yaw), _GRIPPER_DOWN)

    def attach(self, spec: mujoco.MjSpec) -> None:
        c, s = np.cos(self.yaw), np.sin(self.yaw)
        offset = np.array([c * BASE_OFFSET[0] - s * BASE_OFFSET[1], s * BASE_OFFSET[0] + c * BASE_OFFSET[1], 0.0])
        frame = spec.worldbody.add_frame(pos=self.base_position - offset, quat=yaw_quaternion(self.yaw))
        spec.attach(fetch_robot_spec(), frame=frame, prefix=self.prefix)

    def gripper_body_names(self) -> tuple[str, ...]:
        return tuple(self.prefix + body for body in GRIPPER_BODIES)

    def bind(self, model: mujoco.MjModel, data: mujoco.MjData) -> None:
        super().bind(model, data)
        p = self.prefix
        self.mocap_id = model.body(p + "mocap").mocapid[0]
        self.gripper_body = model.body(p + "gripper_link").id
        self.grip_site = model.site(p + "grip").id
        self.arm_qpos = np.array([model.joint(p + j).qposadr[0] for j in ARM_JOINTS])
        self.arm_dof = np.array([model.joint(p + j).dofadr[0] for j in ARM_JOINTS])
        self.finger_qpos = np.array([model.joint(p + j).qposadr[0] for j in FINGER_JOINTS])
        self.finger_dof = np.array([model.joint(p + j).dofadr[0] for j in FINGER_JOINTS])
        self.finger_actuators = np.array([model.actuator(p + j).id for j in FINGER_JOINTS])
        weld = next(
            i
            for i in range(model.neq)
            if model.eq_type[i] == mujoco.mjtEq.mjEQ_WELD and model.eq_obj1id[i] == model.body(p + "mocap").id
        )
        # Identity relative pose: the gripper frame is driven onto the mocap frame (as gymnasium-robotics does).
        model.eq_data[weld, :10] = [0, 0, 0, 0, 0, 0, 1, 0, 0, 0]
        self._indices = _Indices([self])

    limits_contact_push = True

    def set_action(self, action: np.ndarray) -> None:
        _drive(self._indices, action[None])

    def limit_contact_push(self) -> None:
        _limit_contact_push(self._indices)

    def place(self, target: np.ndarray) -> None:
        # The weld drives gripper_link (not the grip site) onto the mocap; the site sits 2 cm below the link.
        link_to_site = self.data.xpos[self.gripper_body] - self.data.site_xpos[self.grip_site]
        self.data.mocap_pos[self.mocap_id] = target + link_to_site
        self.data.mocap_quat[self.mocap_id] = self.gripper_quat
        self.data.ctrl[self.finger_actuators] = 0.0 if self.gripper_lock == "closed" else _FINGER_OPEN

    def end_effector_position(self) -> np.ndarray:
        return self.data.site_xpos[self.grip_site].copy()

    def state(self) -> np.ndarray:
        return _states(self._indices)[0]

    @classmethod
    def group(cls, robots: Sequence[Robot]) -> RobotGroup:
        return FetchGroup(robots)


class _Indices:
    """Everything the per-step formulas below read, for one or several arms (one row per arm)."""

    def __init__(self, arms: Sequence[FetchArm]) -> None:
        first = arms[0]
        if len({(arm.control_dt, arm.gripper_lock) for arm in arms}) != 1:
            raise ValueError("the Fetch arms of one group must share control_dt and gripper_lock")
        self.model, self.views = first.model, DataViews(first.data)
        self.control_dt, self.gripper_lock = first.control_dt, first.gripper_lock
        self.sites = [arm.grip_site for arm in arms]
        self.mocaps = np.array([arm.mocap_id for arm in arms])
        self.quats = np.array([arm.gripper_quat for arm in arms])
        self.links = flat_index([arm.gripper_body for arm in arms], range(3), 3)
        self.grips = flat_index(self.sites, range(3), 3)
        self.arm_qpos, self.arm_dof = np.array([a.arm_qpos for a in arms]), np.array([a.arm_dof for a in arms])
        self.finger_qpos = np.array([arm.finger_qpos for arm in arms])
        self.finger_dof = np.array([arm.finger_dof for arm in arms])
        self.finger_actuators = np.array([arm.finger_actuators for arm in arms])
        self.velocity = np.zeros((len(arms), 6))
        self.link_bodies = np.array([arm.gripper_body for arm in arms])
        # Row of the arm whose gripper or fingers a geom belongs to, -1 for every other geom.
        hand_of_geom = np.full(self.model.ngeom, -1)
        for row, arm in enumerate(arms):
            hand_of_geom[arm.gripper_geom_ids] = row
        self.hand_of_geom: list[int] = hand_of_geom.tolist()


# One formula for one arm and for a group (rows of ``index`` and of ``actions``).
def _drive(index: _Indices, actions: np.ndarray) -> None:
    views = index.views
    views.mocap_pos[index.mocaps] = views.xpos_flat[index.links] + actions[:, :3] * FetchArm.position_scale
    views.mocap_quat[index.mocaps] = index.quats
    if index.gripper_lock is None:
        views.ctrl[index.finger_actuators] = views.qpos[index.finger_qpos] + actions[:, 3:4]
    else:
        views.ctrl[index.finger_actuators] = _FINGER_OPEN if index.gripper_lock == "open" else 0.0


def _limit_contact_push(index: _Indices) -> None:
    # Runs before every substep: plain Python lists, because numpy's per-call cost exceeds the work on ~10 contacts.
    data = index.views.data
    n_contacts = data.ncon
    if n_contacts == 0:
        return
    contact, hand_of_geom = data.contact, index.hand_of_geom
    pairs = [
        (k, hand_of_geom[g1], hand_of_geom[g2])
        for k, (g1, g2) in enumerate(contact.geom[:n_contacts].tolist())
        if hand_of_geom[g1] != hand_of_geom[g2]
    ]
    if not pairs:
        return
    distances = contact.dist[:n_contacts].tolist()
    deep = [(k, hand1, hand2) for k, hand1, hand2 in pairs if -distances[k] > CONTACT_PUSH_DEPTH]
    if not deep:
        return
    frames = contact.frame[:n_contacts]
    for k, hand1, hand2 in deep:
        allowed = CONTACT_PUSH_DEPTH + distances[k]  # negative: the excess depth, to back out of
        normal = frames[k, :3]
        # MuJoCo's normal points from geom1 to geom2: towards the hand when the hand is geom2.
        for row, towards_hand in ((hand1, -normal), (hand2, normal)):
            if row < 0:
                continue
            mocap = index.mocaps[row]
            into = -float((data.mocap_pos[mocap] - data.xpos[index.link_bodies[row]]) @ towards_hand)
            if into > allowed:
                data.mocap_pos[mocap] += (into - allowed) * towards_hand


def _states(index: _Indices) -> np.ndarray:
    views, dt, velocity = index.views, index.control_dt, index.velocity
    for row, site in enumerate(index.sites):
        mujoco.mj_objectVelocity(index.model, views.data, mujoco.mjtObj.mjOBJ_SITE, site, velocity[row], 0)
    n_arm, n_finger = index.arm_qpos.shape[1], index.finger_qpos.shape[1]
    grip = 2 * n_arm
    states = np.empty((len(index.sites), FetchArm.state_dim))
    states[:, :n_arm] = views.qpos[index.arm_qpos]
    states[:, n_arm:grip] = views.qvel[index.arm_dof] * dt
    states[:, grip : grip + 3] = views.site_xpos_flat[index.grips]
    states[:, grip + 3 : grip + 6] = velocity[:, 3:] * dt
    states[:, grip + 6 : grip + 6 + n_finger] = views.qpos[index.finger_qpos]
    states[:, grip + 6 + n_finger :] = views.qvel[index.finger_dof] * dt
    return states


class FetchGroup(RobotGroup):
    """Fetch arms driven and read with one array operation per field for all of them (their grip-site velocities still
    take one ``mj_objectVelocity`` call each)."""

    def __init__(self, robots: Sequence[FetchArm]) -> None:
        super().__init__(robots)
        self.index = _Indices(robots)

    def set_actions(self, action: np.ndarray) -> None:
        _drive(self.index, action.reshape(len(self.robots), FetchArm.action_dim))

    def simulate(self, n_substeps: int) -> None:
        index = self.index
        for _ in range(n_substeps):
            _limit_contact_push(index)
            mujoco.mj_step(index.model, index.views.data)

    def states(self) -> np.ndarray:
        return _states(self.index)

    def end_effector_positions(self) -> np.ndarray:
        return self.index.views.site_xpos_flat[self.index.grips]
