"""Scripted controllers for the tasks that need both robots: hold a door or lid open, pinch a heavy bar.

Each has a ``solo`` mode in which only one robot acts (the other keeps still) and it tries anyway: the tests show that
this fails while the two-robot script succeeds, so the cooperation requirement is physical, not a reward artefact.
"""

from __future__ import annotations

import numpy as np

from bimanual_gym.env import BimanualEnv
from bimanual_gym.scripted.pick_place import Job, PickPlaceController
from bimanual_gym.scripted.push import push_target

GAIN = 12.0


def to_action(target: np.ndarray, current: np.ndarray, gain: float = GAIN) -> np.ndarray:
    return np.clip((target - current) * gain, -1.0, 1.0)


class HoldOpen:
    """Pushes a :class:`~bimanual_gym.regions.SpringSlider`'s knob along its axis to fully open and holds it there.

    Fetch arms come down behind the knob from above and push its upper half; mass points approach in the plane on the
    side of the wall they are on.
    """

    def __init__(self, env: BimanualEnv, arm: int) -> None:
        self.env, self.arm = env, arm
        self.panel = env.task.panel
        capabilities = env.scene.capabilities
        self.planar = capabilities.planar
        self.axis = self.panel.axis[: env.scene.goal_dim]
        knob_half = self.panel.knob_half_size[np.argmax(np.abs(self.panel.axis))]
        self.contact = knob_half + capabilities.pusher_radius + 0.003
        self.engaged = False

    def target(self, effector: np.ndarray, knob: np.ndarray) -> np.ndarray:
        if self.planar:
            # The tab overhangs the wall on both sides: push its overhang on this point's side of the wall, coming
            # round the tab's end rather than through it.
            side = 1.0 if effector[0] >= 0 else -1.0
            overhang = np.array([side * 0.035, 0.0])
            behind = knob + overhang - self.axis * self.contact
            if self.engaged or np.linalg.norm(effector - behind) < 0.01:
                self.engaged = True
                return self.panel.open_goal() + overhang - self.axis * (self.contact - 0.01)
            if abs(effector[0]) < 0.08 and (effector - knob) @ self.axis > -self.contact:
                return np.array([side * 0.1, 0.0]) + (knob @ self.axis - 2 * self.contact) * self.axis
            return behind
        high = knob + np.array([0.0, 0.0, 0.01])  # the knob's upper half, well above the wall or lid
        behind = high - np.append(self.axis[:2], 0.0) * self.contact
        if self.engaged or np.linalg.norm(effector - behind) < 0.012:
            self.engaged = True
            return self.panel.open_goal() + np.array([0.0, 0.0, 0.01]) - self.axis * (self.contact - 0.01)
        if np.linalg.norm((effector - behind)[:2]) > 0.015:
            return behind + np.array([0.0, 0.0, 0.06])
        return behind


class DoorController:
    """Push with Door: robot ``holder`` holds the door open, the other pushes the object through the gap.

    The object is pushed (with :func:`push_target`) to a waypoint in front of the gap, waits there until the door
    is open, then through the gap to a waypoint behind it, then to its goal.

    Fetch: robot 1 holds, robot 0 pushes. Mass points, which cannot cross the wall, pick the pusher on the object's
    side of the wall.

    :param env: an unwrapped Push-with-Door env (Fetch or mass points)
    :param observation: the first observation of the episode
    :param solo: only the pushing robot acts, and it does not wait for the door
    """

    def __init__(self, env: BimanualEnv, observation: dict, solo: bool = False) -> None:
        self.env, self.solo = env, solo
        capabilities = env.scene.capabilities
        self.planar = capabilities.planar
        start = observation["achieved_goal"][:2]
        side = 1.0 if start[0] > 0 else -1.0
        # The holder's arm must not lie across the gap: robot 1 (from +y) holds the knob, which opens towards it.
        self.holder, self.pusher, self.crossing = 1, 0, []
        if self.planar:
            # Points cannot pass the wall: the pusher is a point on the disc's side; if neither is, robot 1 goes
            # through the door once it is open.
            effectors = [robot.end_effector_position()[:2] for robot in env.robots]
            same_side = [i for i in (0, 1) if effectors[i][0] * side > 0]
            if same_side:
                self.pusher = min(same_side, key=lambda i: np.linalg.norm(effectors[i] - start))
            else:
                self.crossing = [np.array([-side * 0.1, 0.0]), np.array([side * 0.1, 0.0])]
            self.holder = 1 - self.pusher
        self.hold = HoldOpen(env, self.holder)
        self.waypoints = [np.array([side * 0.1, 0.0]), np.array([-side * 0.08, 0.0])]
        self.contact = capabilities.object_half_size + capabilities.pusher_radius
        self.pushing = False

    def __call__(self, observation: dict) -> np.ndarray:
        env, dims = self.env, self.env.scene.goal_dim
        regions = observation["achieved_goal"].reshape(-1, dims)
        goals = observation["desired_goal"].reshape(-1, dims)
        door_open = np.linalg.norm(regions[1] - goals[1]) < env.distance_threshold
        action = np.zeros(env.action_space.shape)
        width = env.robots[0].action_dim
        effectors = [robot.end_effector_position()[:dims] for robot in env.robots]
        if not self.solo:
            action[self.holder * width : self.holder * width + dims] = to_action(
                self.hold.target(effectors[self.holder], regions[1]), effectors[self.holder]
            )
        obj = regions[0][:2]
        ready = door_open or self.solo
        if self.waypoints and np.linalg.norm(obj - self.waypoints[0]) < 0.035 and (len(self.waypoints) == 1 or ready):
            self.waypoints.pop(0)
            self.pushing = False
        subgoal = self.waypoints[0] if self.waypoints else goals[0][:2]
        pusher = effectors[self.pusher]
        if (
            self.crossing
            and np.linalg.norm(pusher[:2] - self.crossing[0]) < 0.02
            and (len(self.crossing) == 1 or ready)
        ):
            self.crossing.pop(0)
        if self.crossing:
            target_xy = self.crossing[0]
        else:
            target_xy, self.pushing = push_target(self.pushing, pusher[:2], obj, subgoal, self.contact)
        if self.planar:
            target = target_xy
        else:
            # Travel above the block and the wall, come down only next to the push position.
            low = regions[0][2]
            near = np.linalg.norm(target_xy - pusher[:2]) < 0.03 or self.pushing
            target = np.array([*target_xy, low if near else low + 0.08])
        action[self.pusher * width : self.pusher * width + dims] = to_action(
            target, pusher, 8.0 if self.pushing else GAIN
        )
        return action


class BoxController:
    """Open Box and Place: robot ``holder`` pushes the lid open and holds it, the other picks the block and places
    it in the box once the lid is open.

    The robot on the block's side of the table places it; the other holds the lid.

    :param solo: only the placing robot acts, and it places without waiting for the lid
    """

    def __init__(self, env: BimanualEnv, observation: dict, solo: bool = False) -> None:
        holder = 1 if observation["achieved_goal"][1] < 0 else 0
        self.env, self.solo, self.holder = env, solo, holder
        self.hold = HoldOpen(env, holder)
        queues: list[list[Job]] = [[], []]
        queues[1 - holder] = [Job(0, after=None if solo else 1)]  # region 1 is the lid: "reached" means open
        panel = env.task.panel
        knob_top = panel.closed_position[2] + panel.knob_offset[2] + panel.knob_half_size[2]
        # Carry the block clear of the knob: knocking the lid open with the block is not holding it.
        self.placer = PickPlaceController(env, queues, carry_height=knob_top + 0.06)

    def __call__(self, observation: dict) -> np.ndarray:
        action = self.placer(observation)
        width = self.env.robots[0].action_dim
        slot = slice(self.holder * width, (self.holder + 1) * width)
        if self.solo:
            action[slot] = 0.0
        else:
            knob = observation["achieved_goal"].reshape(-1, 3)[1]
            effector = self.env.robots[self.holder].end_effector_position()
            action[slot] = [*to_action(self.hold.target(effector, knob), effector), -1.0]  # closed: a narrow pusher
        return action


class BarController:
    """Adjust Bar: each robot pinches one end of the bar (pressing ``squeeze`` m into it along the bar axis), then
    both carry their ends towards the goals at most ``step`` m per step.

    The robot whose gripper starts nearer end ``k`` (along the bar) takes it, so that the arms do not cross.

    :param solo: only one robot acts: it pinches its end and lifts
    """

    squeeze = 0.03
    step = 0.015
    weight_offset = np.array([0.0, 0.0, 0.008])

    def __init__(self, env: BimanualEnv, observation: dict, solo: bool = False) -> None:
        self.env, self.solo = env, solo
        self.phase = "approach"
        self.timer = 0
        ends = observation["achieved_goal"].reshape(2, 3)
        axis = ends[1] - ends[0]
        along = [robot.end_effector_position() @ axis for robot in env.robots]
        self.end_of_robot = [0, 1] if along[0] <= along[1] else [1, 0]

    def __call__(self, observation: dict) -> np.ndarray:
        env = self.env
        order = self.end_of_robot
        ends = observation["achieved_goal"].reshape(2, 3)[order]  # row r: the end robot r holds
        goals = observation["desired_goal"].reshape(2, 3)[order]
        centre = ends.mean(axis=0)
        outward = (ends - centre) / np.linalg.norm(ends - centre, axis=1, keepdims=True)
        effectors = np.array([robot.end_effector_position() for robot in env.robots])
        if self.phase == "approach":
            targets = ends + outward * 0.05
            hover = targets + np.array([0.0, 0.0, 0.08])
            far = np.linalg.norm((effectors - targets)[:, :2], axis=1) > 0.015
            targets = np.where(far[:, None], hover, targets)
            arrived = np.linalg.norm(effectors - targets, axis=1) < 0.015
            if arrived[0] and (arrived[1] or self.solo):
                self.phase = "pinch"
        elif self.phase == "pinch":
            targets = ends - outward * self.squeeze
            self.timer += 1
            if self.timer > 5:
                self.phase = "carry"
        else:
            goal_outward = (goals - goals.mean(axis=0)) / np.linalg.norm(goals - goals.mean(axis=0), axis=1)[:, None]
            if self.solo:  # one robot can only push its end up, at full action
                action = np.zeros(env.action_space.shape)
                action[2] = 1.0
                return action
            move = goals - ends
            move *= np.minimum(1.0, self.step / np.maximum(np.linalg.norm(move, axis=1, keepdims=True), 1e-9))
            # Sideways, move the grippers themselves; along the bar, keep pressing squeeze into the end faces;
            # vertically, hold the grip point of each end face, plus an upward offset: Fetch's mocap target is the
            # gripper's own position plus the action, so without it the weld pulls with no force against the bar's
            # weight and the bar sags out of the pinch.
            pressed = ends - goal_outward * self.squeeze
            axial = np.sum((pressed - effectors) * outward, axis=1, keepdims=True) * outward
            targets = effectors + move + axial
            targets[:, 2] = ends[:, 2] + move[:, 2] + self.weight_offset[2]
        action = np.zeros(env.action_space.shape)
        for arm in range(1 if self.solo else 2):
            action[4 * arm : 4 * arm + 3] = to_action(targets[arm], effectors[arm])
        return action
