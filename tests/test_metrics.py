"""The paper's criteria (section 3.2) on hand-made episode traces."""

import numpy as np
import pytest

from bimanual_gym.metrics import CRITERIA, aggregate, episode_metrics, summarize


def trace(interacting, distances=None, success=None, contact=None, reached=None):
    n = len(interacting)
    distances = distances if distances is not None else [1.0] * n
    success = success if success is not None else [False] * n
    contact = contact if contact is not None else [False] * n
    reached = reached if reached is not None else [[bool(s), bool(s)] for s in success]
    return [
        {"interacting": np.array(i), "gripper_distance": d, "is_success": float(s), "robots_in_contact": c,
         "goal_reached": np.array(r)}
        for i, d, s, c, r in zip(interacting, distances, success, contact, reached, strict=True)
    ]  # fmt: skip


def test_one_arm_episode_is_fully_dominated():
    assert episode_metrics(trace([[True, False]] * 4 + [[False, False]] * 2)).domination == 1.0


def test_even_split_is_half():
    assert episode_metrics(trace([[True, False], [False, True], [True, True], [False, False]])).domination == 0.5


def test_uneven_split():
    assert episode_metrics(trace([[True, False]] * 3 + [[False, True]])).domination == 0.75


def test_untouched_episodes_are_reported_separately():
    untouched = episode_metrics(trace([[False, False]] * 5))
    assert untouched.domination is None
    summary = summarize([untouched, episode_metrics(trace([[True, False]]))])
    assert summary["untouched_episodes"] == 1 and summary["domination_rate"] == 1.0
    assert np.isnan(summarize([untouched])["domination_rate"])


def test_conflict_and_contact_rates():
    metrics = episode_metrics(
        trace([[False, False]] * 4, distances=[0.05, 0.2, 0.09, 0.3], contact=[True, False, False, False])
    )
    assert metrics.conflict_rate == 0.5 and metrics.contact_rate == 0.25
    assert episode_metrics(trace([[False, False]] * 4, distances=[0.05, 0.2, 0.09, 0.3]), 0.06).conflict_rate == 0.25


def test_finish_steps_only_over_successful_episodes():
    solved = episode_metrics(trace([[True, False]] * 5, success=[False, False, True, True, True]))
    assert solved.success and solved.finish_step == 3
    failed = episode_metrics(trace([[True, False]] * 5, success=[False, True, False, False, False]))
    assert not failed.success
    summary = summarize([solved, failed])
    assert summary["finish_steps"] == 3.0 and summary["success_rate"] == 0.5


def test_bad_input():
    with pytest.raises(ValueError, match="at least one step"):
        episode_metrics([])
    with pytest.raises(ValueError, match="conflict_distance"):
        episode_metrics(trace([[True, True]]), conflict_distance=0)


def test_aggregate_across_runs():
    good = summarize([episode_metrics(trace([[True, False]] * 2, success=[False, True]))])
    bad = summarize([episode_metrics(trace([[True, True]] * 2))])  # failed: no finish steps
    result = aggregate([good, bad])
    assert result["runs"] == 2 and result["episodes"] == 2 and result["untouched_episodes"] == 0
    assert result["success_rate"] == 0.5 and result["success_rate_std"] == 0.5
    assert result["domination_rate"] == 0.75 and result["domination_rate_std"] == 0.25
    assert result["finish_steps"] == 2.0 and result["finish_steps_std"] == 0.0 and result["finish_steps_runs"] == 1
    assert set(CRITERIA) <= set(result)
    with pytest.raises(ValueError, match="at least one run"):
        aggregate([])


def test_goals_reached_by_region_tells_which_region_ends_at_its_goal():
    # a door held open (second region) in two episodes of three, the object placed in one
    ends = [[False, True], [True, True], [False, False]]
    episodes = [episode_metrics(trace([[True, False]] * 2, reached=[[False, False], end])) for end in ends]
    assert episodes[0].regions_reached == (False, True)
    summary = summarize(episodes)
    assert summary["goals_reached_by_region"] == pytest.approx([1 / 3, 2 / 3])
    assert summary["goals_reached_by_region_std"] == pytest.approx([np.std([0, 1, 0]), np.std([1, 1, 0])])
    assert summary["goals_reached"] == pytest.approx(0.5)  # the mean over regions of the per-region shares

    other = summarize([episode_metrics(trace([[True, False]], reached=[[True, True]]))])
    old = {k: v for k, v in other.items() if not k.startswith("goals_reached_by_region")}  # an older result file
    combined = aggregate([summary, other, old])
    assert combined["goals_reached_by_region"] == pytest.approx([(1 / 3 + 1) / 2, (2 / 3 + 1) / 2])
    assert combined["goals_reached_by_region_runs"] == 2

    # different region counts (a window across curriculum stages, or transfers): no per-region shares, no guess
    three = episode_metrics(trace([[True, False]], reached=[[True, True, False]]))
    assert summarize([episodes[0], three])["goals_reached_by_region"] is None
    assert aggregate([summary, summarize([three])])["goals_reached_by_region"] is None
    assert summarize([])["goals_reached_by_region"] is None


def test_goals_reached_tells_one_object_placed_from_none():
    one_of_two = episode_metrics(trace([[True, False]] * 2, reached=[[True, True], [True, False]]))
    assert one_of_two.goals_reached == 0.5 and not one_of_two.success  # the last step counts, not the best
    none = episode_metrics(trace([[False, False]] * 2, reached=[[False, False]] * 2))
    summary = summarize([one_of_two, none])
    assert summary["goals_reached"] == 0.25 and summary["goals_reached_std"] == 0.25
    assert aggregate([summary, summarize([one_of_two])])["goals_reached"] == 0.375
    # infos of another source, without the key: the criteria as before, goals reached undefined
    other = trace([[True, False]] * 2)
    for info in other:
        del info["goal_reached"]
    assert episode_metrics(other).goals_reached is None and np.isnan(
        summarize([episode_metrics(other)])["goals_reached"]
    )
