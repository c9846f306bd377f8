"""A scripted two-arm pick-and-place controller for the Fetch tasks (tests, demos and sanity checks).

It proves that the physics, the success detection and the contact signals are real: each arm grasps its own blocks
and carries them to their goals; jobs may wait for another job (stacking: a block waits for the one below it).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from bimanual_gym.env import BimanualEnv

OPEN, CLOSE = 1.0, -1.0


@dataclass
class Job:
    """Carry object ``index`` to its goal once job ``after`` (an object index) has reached its goal."""

    index: int
    after: int | None = None


class PickPlaceController:
    """Drives every Fetch arm through approach, descend, grasp, lift, carry, place, release and retreat.

    :param env: the (unwrapped) env
    :param jobs: one queue of jobs per arm
    :param gain: proportional gain from position error to action
    :param carry_height: lowest height at which objects are carried (default: ``lift`` above goal or table)
    """

    lift = 0.08
    tolerance = 0.01
    grasp_steps = 6
    #: steps after which descending or placing gives up on the exact position and moves on
    patience = 15

    def __init__(
        self, env: BimanualEnv, jobs: list[list[Job]], gain: float = 12.0, carry_height: float | None = None
    ) -> None:
        self.env, self.gain, self.carry_height = env, gain, carry_height
        self.queues = [list(queue) for queue in jobs]
        self.phase = ["approach"] * len(jobs)
        self.timer = [0] * len(jobs)
        self.home = [env.scene.gripper_start_centre(i) for i in range(len(jobs))]

    @classmethod
    def split_by_side(cls, env: BimanualEnv, observation: dict, stack: bool = False) -> PickPlaceController:
        """Split the objects evenly: the half that starts nearer robot 0's side (negative y) goes to robot 0.

        With ``stack=True`` every object waits for the previous one of its tower (see ``StackTower``).
        """
        starts = observation["achieved_goal"].reshape(-1, 3)
        n_towers = getattr(env.task, "n_towers", 1)
        queues: list[list[Job]] = [[], []]
        by_side = np.argsort(starts[:, 1])
        for rank, index in enumerate(by_side):
            after = index - n_towers if stack and index >= n_towers else None
            queues[0 if rank < (len(starts) + 1) // 2 else 1].append(Job(int(index), after))
        if stack:  # objects are stacked in index order, so each arm works through its blocks in that order
            queues = [sorted(queue, key=lambda job: job.index) for queue in queues]
        return cls(env, queues)

    def __call__(self, observation: dict) -> np.ndarray:
        objects = observation["achieved_goal"].reshape(-1, 3)
        goals = observation["desired_goal"].reshape(-1, 3)
        reached = np.linalg.norm(objects - goals, axis=1) < self.env.distance_threshold
        action = np.zeros(self.env.action_space.shape)
        for arm, robot in enumerate(self.env.robots):
            grip = robot.end_effector_position()
            target, finger = self._arm_step(arm, grip, objects, goals, reached)
            action[4 * arm : 4 * arm + 3] = np.clip((target - grip) * self.gain, -1.0, 1.0)
            action[4 * arm + 3] = finger
        return action

    def _arm_step(self, arm: int, grip, objects, goals, reached) -> tuple[np.ndarray, float]:
        queue = self.queues[arm]
        if not queue:
            return self.home[arm], OPEN
        job = queue[0]
        obj, goal = objects[job.index], goals[job.index]
        phase = self.phase[arm]
        close = np.linalg.norm
        if phase in ("lift", "carry", "place") and close(obj - grip) > 0.04:  # dropped: start again
            phase = "approach"
        if phase == "approach":
            target, finger = obj + np.array([0.0, 0.0, self.lift]), OPEN
            if close(target - grip) < 2 * self.tolerance:
                phase, self.timer[arm] = "descend", 0
        elif phase == "descend":
            target, finger = obj, OPEN
            self.timer[arm] += 1
            if close(target - grip) < self.tolerance or self.timer[arm] > self.patience:
                phase, self.timer[arm] = "grasp", 0
        elif phase == "grasp":
            target, finger = obj, CLOSE
            self.timer[arm] += 1
            if self.timer[arm] >= self.grasp_steps:
                phase = "lift"
        elif phase == "lift":
            carry_height = max(goal[2], self.env.scene.resting_height()) + self.lift
            carry_height = max(carry_height, self.carry_height or 0.0)
            target, finger = np.array([obj[0], obj[1], carry_height]), CLOSE
            if grip[2] > carry_height - 2 * self.tolerance:
                phase = "carry"
        elif phase == "carry":
            waiting = job.after is not None and not reached[job.after]
            side = -1.0 if arm == 0 else 1.0
            # While the block below is not in place, hover beside the tower on this arm's side.
            height = max(self.lift, (self.carry_height or 0.0) - goal[2])
            offset = np.array([0.0, side * 0.12, height]) if waiting else np.array([0.0, 0.0, height])
            # Steer the held object, not the gripper, onto the goal: grasps are rarely centred.
            target, finger = grip + (goal + offset - obj), CLOSE
            if not waiting and close((target - grip)[:2]) < 1.5 * self.tolerance and abs(target[2] - grip[2]) < 0.03:
                phase, self.timer[arm] = "place", 0
        elif phase == "place":
            target, finger = grip + (goal - obj), CLOSE
            self.timer[arm] += 1
            if close(obj - goal) < self.env.distance_threshold / 3 or self.timer[arm] > self.patience:
                phase, self.timer[arm] = "release", 0
        elif phase == "release":
            target, finger = goal, OPEN
            self.timer[arm] += 1
            if self.timer[arm] >= 3:
                phase = "retreat"
        else:  # retreat
            target, finger = goal + np.array([0.0, 0.0, 2 * self.lift]), OPEN
            if grip[2] > goal[2] + 1.5 * self.lift:
                queue.pop(0)
                phase = "approach"
        self.phase[arm] = phase
        return target, finger
