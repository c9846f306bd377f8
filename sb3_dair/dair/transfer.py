"""Transfer a trained DAIR model to the same task with a different number of interaction regions (objects).

The DAIR networks have no parameter that depends on ``M`` (one shared region encoder, attention over any number of
entities), so a model trained with ``M`` objects runs unchanged with ``M'`` objects: the paper's 2->3, 3->4 and 3->8
Rearrange / Stack Tower and 2->4 two-towers settings. Everything else (agents, entity widths, action space, and the
task itself when the model records it) must match.
"""

from __future__ import annotations

import os
from typing import Any

from stable_baselines3.common.type_aliases import GymEnv

from sb3_dair.common.transfer import check_transferable as check_transferable  # re-exported: it was defined here
from sb3_dair.common.transfer import load_transferred
from sb3_dair.dair.sac import SAC
from sb3_dair.tools.model_zip import ModelFile


def transfer(
    path: str | os.PathLike | ModelFile,
    env: GymEnv | str,
    device: str = "auto",
    trust_model: bool = False,
    allow_other_task: bool = False,
    **kwargs: Any,
) -> SAC:
    """Load a :class:`sb3_dair.SAC` model saved with ``M`` objects onto ``env`` with ``M'`` objects.

    The weights, optimiser states and temperatures are loaded; the replay buffer starts empty (it is not part of the
    zip; its transitions would have the old width). Continue training (curriculum) with ``model.learn(...)``. A slim
    (policy-only) file transfers too, to act: its model refuses ``learn`` (:mod:`sb3_dair.tools.slim_model`). No
    pickle of the zip is read unless ``trust_model`` (see :mod:`sb3_dair.tools.model_files`).

    :param path: path of the saved model (``model.save(path)``), or a :class:`~sb3_dair.tools.model_zip.ModelFile`
    :param env: the target env (an env id, a gymnasium env or a VecEnv)
    :param device: device of the loaded model
    :param trust_model: let SB3 unpickle the zip's objects (runs code from the file: only for files you trust)
    :param allow_other_task: transfer onto another task with the same entity layout anyway (the model records the
        task it was trained on; by default only its number of objects may change)
    :param kwargs: other arguments of :meth:`stable_baselines3.SAC.load` (e.g. hyper-parameters, ``custom_objects``)
    :return: the model, bound to ``env``
    :raises ValueError: when the task layout (agents, entity widths, action space) or the recorded task differs
    """
    return load_transferred(SAC, path, env, allow_other_task, trust_model=trust_model, device=device, **kwargs)
