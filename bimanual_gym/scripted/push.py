"""A scripted two-point pushing controller for the mass-point tasks (tests, demos and sanity checks)."""

from __future__ import annotations

import numpy as np

from bimanual_gym.env import BimanualEnv


def push_target(
    pushing: bool, point: np.ndarray, obj: np.ndarray, goal: np.ndarray, contact: float
) -> tuple[np.ndarray, bool]:
    """Where a pusher at ``point`` (planar) should head to push ``obj`` towards ``goal``, and whether it is pushing.

    It first goes to the push position behind the object, ``obj - u * contact`` with ``u`` the unit vector from the
    object to the goal (passing beside the object when it is in front of it), then drives towards the point behind
    the goal; it re-approaches whenever it slips off the push line. ``contact`` is the pusher-object centre distance
    at contact.
    """
    direction = (goal - obj) / max(np.linalg.norm(goal - obj), 1e-9)
    behind = obj - direction * (contact + 0.005)
    off_line = np.linalg.norm(point - behind)
    if pushing and off_line <= 0.03:
        return goal - direction * contact, True
    if off_line < 0.01:
        return behind, True
    relative = point - obj
    in_front = relative @ direction > -0.5 * contact
    if in_front and np.linalg.norm(relative) < 2.5 * contact:
        # Go around the object on the side the pusher already is, instead of pushing it the wrong way.
        side = np.array([-direction[1], direction[0]])
        side = side if relative @ side >= 0 else -side
        return obj + side * 1.8 * contact - direction * contact, False
    return behind, False


class PushController:
    """Each point pushes its own discs, one after another, straight to their goals.

    Each push follows :func:`push_target`.

    :param env: the (unwrapped) mass-point env
    :param queues: disc indices per point, pushed in order
    :param gain: proportional gain from position error to action
    """

    #: slower while pushing, so that a disc does not coast past its goal
    push_gain = 8.0

    def __init__(self, env: BimanualEnv, queues: list[list[int]], gain: float = 20.0) -> None:
        self.env, self.queues, self.gain = env, [list(q) for q in queues], gain
        self.pushing = [False] * len(queues)
        self.current: list[int | None] = [None] * len(queues)
        self.done_distance = 0.4 * env.distance_threshold
        capabilities = env.scene.capabilities
        self.contact = capabilities.object_half_size + capabilities.pusher_radius

    @classmethod
    def split_by_side(cls, env: BimanualEnv, observation: dict) -> PushController:
        """The half of the discs nearer robot 0's side (negative y) goes to robot 0, nearest first."""
        starts = observation["achieved_goal"].reshape(-1, 2)
        order = [int(i) for i in np.argsort(starts[:, 1])]
        half = (len(order) + 1) // 2
        return cls(env, [order[:half], order[half:][::-1]])

    def __call__(self, observation: dict) -> np.ndarray:
        discs = observation["achieved_goal"].reshape(-1, 2)
        goals = observation["desired_goal"].reshape(-1, 2)
        action = np.zeros(self.env.action_space.shape)
        for agent, robot in enumerate(self.env.robots):
            point = robot.end_effector_position()[:2]
            # Work on the first own disc off its goal (one knocked away later is pushed back); when none is left,
            # help with the other point's last open disc.
            open_discs = [i for i in self.queues[agent] if np.linalg.norm(discs[i] - goals[i]) > self.done_distance]
            if not open_discs:
                others = [i for q in self.queues for i in q if i not in self.queues[agent]]
                open_discs = [
                    i for i in reversed(others)
                    if np.linalg.norm(discs[i] - goals[i]) > self.done_distance and i != self.current[1 - agent]
                ]  # fmt: skip
            current = self.current[agent]
            if current is not None and np.linalg.norm(discs[current] - goals[current]) > self.done_distance:
                open_discs = [current]  # finish the disc in hand before switching
            if not open_discs:
                target = point  # stay put: driving home could knock finished discs off their goals
            else:
                if open_discs[0] != self.current[agent]:
                    self.current[agent], self.pushing[agent] = open_discs[0], False
                disc = open_discs[0]
                target, self.pushing[agent] = push_target(
                    self.pushing[agent], point, discs[disc], goals[disc], self.contact
                )
            gain = self.push_gain if self.pushing[agent] else self.gain
            action[2 * agent : 2 * agent + 2] = np.clip((target - point) * gain, -1.0, 1.0)
        return action
