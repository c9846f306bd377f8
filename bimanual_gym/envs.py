"""The registered tasks: thin wiring of a scene and a task into :class:`BimanualEnv`."""

from __future__ import annotations

from typing import Any

from bimanual_gym.env import BimanualEnv
from bimanual_gym.scenes.base import TableScene
from bimanual_gym.scenes.fetch_table import FetchTableScene
from bimanual_gym.scenes.point_table import PointTableScene
from bimanual_gym.tasks.adjust_bar import AdjustBar
from bimanual_gym.tasks.open_box import OpenBoxPlace
from bimanual_gym.tasks.push_door import PushDoor
from bimanual_gym.tasks.rearrange import Rearrange
from bimanual_gym.tasks.stack_tower import StackTower


class BimanualRearrangeEnv(BimanualEnv):
    """Two Fetch robots move ``n_objects`` blocks to their goals on the table (pushing or grasping).

    :param n_objects: number of blocks
    :param steps_per_object: episode length per block unless ``max_episode_steps`` is given (paper: 50)
    :param n_robots: number of robots (the Fetch scene has 2; the mass-point scene 2 to 4)
    :param scene_kwargs: table and reset-sampling geometry, see :class:`FetchTableScene`
    :param kwargs: reward, success and rendering options, see :class:`BimanualEnv`
    """

    scene_class: type[TableScene] = FetchTableScene

    def __init__(
        self,
        n_objects: int = 2,
        steps_per_object: int = 50,
        n_robots: int = 2,
        scene_kwargs: dict[str, Any] | None = None,
        **kwargs: Any,
    ) -> None:
        scene = self.scene_class(n_robots=n_robots, **(scene_kwargs or {}))
        super().__init__(scene, Rearrange(scene, n_objects, steps_per_object), **kwargs)


class BimanualStackTowerEnv(BimanualEnv):
    """Two Fetch robots stack ``n_objects`` blocks into ``n_towers`` towers at goal positions.

    :param n_objects: number of blocks
    :param n_towers: number of towers the blocks are split into
    :param goal_height_range: goal height range above the table for the single-block stage, m
    :param scene_kwargs: table and reset-sampling geometry, see :class:`FetchTableScene`
    :param kwargs: reward, success and rendering options, see :class:`BimanualEnv`
    """

    def __init__(
        self,
        n_objects: int = 2,
        n_towers: int = 1,
        goal_height_range: tuple[float, float] = (0.0, 0.3),
        scene_kwargs: dict[str, Any] | None = None,
        **kwargs: Any,
    ) -> None:
        scene = FetchTableScene(**(scene_kwargs or {}))
        super().__init__(scene, StackTower(scene, n_objects, n_towers, goal_height_range), **kwargs)


class BimanualPointRearrangeEnv(BimanualRearrangeEnv):
    """Two (to four) mass points push ``n_objects`` discs to their goals on a walled plane: the CPU-cheap Rearrange.

    :param n_objects: number of discs
    :param steps_per_object: episode length per disc unless ``max_episode_steps`` is given
    :param n_robots: number of mass points, 2 to 4 (robots 2 and 3 at the table's short ends, see
        :class:`PointTableScene`)
    :param scene_kwargs: table and reset-sampling geometry, see :class:`PointTableScene`
    :param kwargs: reward, success and rendering options, see :class:`BimanualEnv`
    """

    scene_class = PointTableScene


class BimanualOpenBoxPlaceEnv(BimanualEnv):
    """One Fetch robot holds a spring-loaded box lid open while the other places a block inside.

    :param stiffness: lid spring stiffness, N/m
    :param damping: lid joint damping, N s/m
    :param scene_kwargs: table and reset-sampling geometry, see :class:`FetchTableScene`; the grippers start 15 cm
        above the table by default, above the lid's knob
    :param kwargs: reward, success and rendering options, see :class:`BimanualEnv`
    """

    def __init__(
        self, stiffness: float = 200.0, damping: float = 10.0, scene_kwargs: dict[str, Any] | None = None, **kwargs: Any
    ) -> None:
        scene = FetchTableScene(**{"gripper_init_height": 0.15, **(scene_kwargs or {})})
        super().__init__(scene, OpenBoxPlace(scene, stiffness, damping), **kwargs)


class BimanualPushDoorEnv(BimanualEnv):
    """Two Fetch robots with locked grippers: one holds a spring-loaded sliding door open, the other pushes a block
    through it.

    :param stiffness: door spring stiffness, N/m
    :param damping: door joint damping, N s/m
    :param scene_kwargs: table and reset-sampling geometry, see :class:`FetchTableScene`; the grippers start 20 cm
        above the table by default, above the door's knob
    :param kwargs: reward, success and rendering options, see :class:`BimanualEnv`
    """

    scene_class: type[TableScene] = FetchTableScene
    scene_defaults: dict[str, Any] = {"gripper_lock": "closed", "gripper_init_height": 0.2}

    def __init__(
        self, stiffness: float = 200.0, damping: float = 10.0, scene_kwargs: dict[str, Any] | None = None, **kwargs: Any
    ) -> None:
        scene = self.scene_class(**{**self.scene_defaults, **(scene_kwargs or {})})
        super().__init__(scene, PushDoor(scene, stiffness, damping), **kwargs)


class BimanualPointPushDoorEnv(BimanualPushDoorEnv):
    """The mass-point twin of Push with Door: one point holds the door's tab, the other pushes a disc through.

    :param stiffness: door spring stiffness, N/m
    :param damping: door joint damping, N s/m
    :param scene_kwargs: table and reset-sampling geometry, see :class:`PointTableScene`
    :param kwargs: reward, success and rendering options, see :class:`BimanualEnv`
    """

    scene_class = PointTableScene
    scene_defaults: dict[str, Any] = {}


class BimanualAdjustBarEnv(BimanualEnv):
    """Two Fetch robots with grippers locked closed pinch a heavy bar from both ends, lift and turn it onto two goals.

    :param mass: bar mass, kg
    :param length: bar length, m
    :param scene_kwargs: table and reset-sampling geometry, see :class:`FetchTableScene`
    :param kwargs: reward, success and rendering options, see :class:`BimanualEnv`
    """

    def __init__(
        self, mass: float = 8.0, length: float = 0.4, scene_kwargs: dict[str, Any] | None = None, **kwargs: Any
    ) -> None:
        scene = FetchTableScene(**{"gripper_lock": "closed", **(scene_kwargs or {})})
        super().__init__(scene, AdjustBar(scene, mass, length), **kwargs)
