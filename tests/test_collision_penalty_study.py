"""A study task's ``collision_penalty`` (the paper's Table 2 ablation): its envs subtract it on every step where the
grippers touch, HER keeps each step's info so that relabelled rewards carry the same penalty, through curriculum
stages and a resume from the local checkpoint; runs recorded without the key keep their settings."""

import copy

import numpy as np
import pytest
from stable_baselines3.common.callbacks import BaseCallback

from sb3_dair.study import StudyError, execute_run, load_study, parse_study
from tests.test_warm_resume import STUDIES, STUDY, Stop

PENALTY = 1.0


def penalised_study(penalty=PENALTY):
    content = copy.deepcopy(STUDY)
    content["tasks"]["rearrange"]["collision_penalty"] = penalty
    return parse_study(content)


class BufferRecorder(BaseCallback):
    """At each rollout's end, the replay buffer's HER settings, and its relabelled rewards checked against the env's
    own ``compute_reward`` on the same transitions' infos (which a buffer without them could not call)."""

    def __init__(self):
        super().__init__()
        self.copy_info_dict, self.collisions, self.checked = [], 0, 0

    def _on_rollout_end(self):
        buffer = self.model.replay_buffer
        self.copy_info_dict.append(buffer.copy_info_dict)
        size = buffer.size()
        if size < 2:
            return
        infos = buffer.infos[:size, 0]
        self.collisions += sum(bool(info.get("grippers_in_contact")) for info in infos)
        rewards = buffer.rewards[:size, 0]
        env = self.training_env
        recomputed = env.env_method(
            "compute_reward", buffer.next_observations["achieved_goal"][:size, 0],
            buffer.observations["desired_goal"][:size, 0], infos, indices=[0],
        )[0]  # fmt: skip
        np.testing.assert_allclose(recomputed, rewards)
        self.checked += 1

    def _on_step(self):
        return True


def test_a_task_s_collision_penalty_is_validated_and_recorded_only_when_set():
    for bad in (-1.0, "1.0", True):
        with pytest.raises(StudyError, match=r"tasks\.rearrange\.collision_penalty: must be a number >= 0"):
            penalised_study(bad)
    run = penalised_study().runs()[0]
    assert run.task.collision_penalty == PENALTY
    _, kwargs = run.task.env(1)
    assert kwargs["collision_penalty"] == PENALTY and kwargs["n_objects"] == 1
    assert run.settings()["task"]["collision_penalty"] == PENALTY
    unpenalised = parse_study(copy.deepcopy(STUDY)).runs()[0]
    assert unpenalised.task.collision_penalty == 0.0
    assert "collision_penalty" not in unpenalised.settings()["task"]  # runs recorded before the key stay valid
    assert "collision_penalty" not in unpenalised.task.env()[1]


def test_a_penalised_run_trains_through_its_curriculum_and_resumes_with_the_penalty_in_every_reward(tmp_path):
    run = penalised_study().runs()[0]
    recorder = BufferRecorder()
    with pytest.raises(KeyboardInterrupt):  # stopped in stage 2 (2 discs), after its checkpoint at 200 steps
        execute_run(run, tmp_path, callbacks=[recorder, Stop(200)], verbose=0)
    result = execute_run(run, tmp_path, callbacks=[recorder], verbose=0)  # from the local checkpoint and its buffer
    assert result["num_timesteps"] == 300 and result["resumes"][-1]["num_timesteps"] == 200
    assert result["warm_resumes"] == []
    assert result["run_settings"]["task"]["collision_penalty"] == PENALTY
    assert recorder.copy_info_dict and all(recorder.copy_info_dict)  # stage 1, stage 2 after transfer, resumed
    assert recorder.checked > 0 and recorder.collisions > 0


def test_the_collision_penalty_study_is_the_long_grid_with_the_paper_s_penalty_and_a_conflict_test():
    grid, penalised = (load_study(STUDIES / f"{name}.yaml") for name in ("long_rearrange", "long_rearrange_collision"))
    assert penalised.output_dir == "results/long_rearrange_collision" and not penalised.continues
    (task,) = penalised.tasks.values()
    (grid_task,) = grid.tasks.values()
    assert task.collision_penalty == PENALTY  # the paper's -1.0 on a gripper collision
    assert task == type(grid_task)(**{**vars(grid_task), "collision_penalty": PENALTY})
    assert (penalised.seeds, penalised.methods, penalised.training) == (grid.seeds, grid.methods, grid.training)
    assert (penalised.evaluation, penalised.resources) == (grid.evaluation, grid.resources)
    assert (penalised.checkpoint_every, penalised.input_scale) == (grid.checkpoint_every, grid.input_scale)
    (test,) = penalised.planned_tests
    assert (test.metric, test.greater, test.than, test.seeds) == ("conflict_rate", "attention", "dair", (0, 1, 2))
