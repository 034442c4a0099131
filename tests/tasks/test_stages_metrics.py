"""Stage lists of the three tasks (HAB_REFERENCE.md), the in-order stage tracker, task success and
the stage-wise rates (a stage counts only when every earlier stage succeeded), checked against a
brute-force count."""
from dataclasses import dataclass, field

import numpy as np
import pytest

from tasks.episode_generation import make_episode
from tasks.furniture.parts import Articulation
from tasks.metrics import MetricsError, StageTracker, goals_hold, stage_success_rates
from tasks.stages import Close, Open, Pick, Place

DRAWER = Articulation(body="drawer_1", joint="drawer_1_slide", kind="drawer", open_at=0.4, closed_at=0.1, upper=0.5)


@dataclass
class FakeWorld:
    """A WorldState by hand: positions, joints and the held body are plain fields."""

    positions: dict = field(default_factory=dict)
    joints: dict = field(default_factory=dict)
    held: str | None = None

    def position(self, body):
        return np.array(self.positions[body], float)

    def joint(self, name):
        return self.joints[name]

    def handle_at(self, body, q):
        return np.array([0.0, q, 0.7])


def _pick_place(obj, goal):
    return Pick(f"pick_{obj}", obj, (0.0, 0.0, 0.5), goal), Place(f"place_{obj}", obj, (0.0, 0.0, 0.5), goal)


@pytest.mark.parametrize("task, max_steps, kinds", [
    ("TidyHouse", 5000, [Pick, Place] * 5),
    ("PrepareGroceries", 4000, [Pick, Place] * 3),
    ("SetTable", 4500, [Open, Pick, Place, Close, Open, Pick, Place, Close]),
])
@pytest.mark.parametrize("split, index", [("train", 7), ("val", 2), ("test", 19)])
def test_stage_lists_and_max_steps(task, max_steps, kinds, split, index):
    episode = make_episode(task, split, index)
    assert episode.max_steps == max_steps
    assert [type(stage) for stage in episode.stages] == kinds
    objects = [stage.object for stage in episode.stages if isinstance(stage, (Pick, Place))]
    assert objects[0::2] == objects[1::2] == [t.object for t in episode.targets]     # pick k, place k
    assert len(set(objects[0::2])) == len(episode.targets)
    for stage in episode.stages:
        if isinstance(stage, (Pick, Place)):
            target = next(t for t in episode.targets if t.object == stage.object)
            assert (stage.start, stage.goal) == (target.start, target.goal)


def test_tidy_house_moves_five_objects_between_open_surfaces():
    from tasks.context import layout_context
    episode = make_episode("TidyHouse", "test", 3)
    apartment = layout_context(episode.macro, episode.micro).apartment
    assert len(episode.targets) == 5 and 25 <= len(episode.objects) <= 30
    for target in episode.targets:
        assert apartment.receptacle(target.start_receptacle).kind == "open"
        assert apartment.receptacle(target.goal_receptacle).kind == "open"


def test_prepare_groceries_moves_two_out_of_and_one_into_the_open_fridge():
    episode = make_episode("PrepareGroceries", "val", 4)
    assert dict(episode.articulation) == {"fridge_door_hinge": 2.356}
    starts = [t.start_receptacle for t in episode.targets]
    goals = [t.goal_receptacle for t in episode.targets]
    assert starts[:2] == ["fridge_shelf"] * 2 and goals[2] == "fridge_shelf"
    assert all(g.startswith("counter") for g in goals[:2]) and starts[2].startswith("counter")


def test_set_table_bowl_from_a_drawer_apple_from_the_fridge():
    episode = make_episode("SetTable", "train", 11)
    assert episode.articulation == ()                                   # everything starts closed
    bowl, apple = episode.targets
    assert episode.object(bowl.object).kind == "024_bowl" and episode.object(apple.object).kind == "013_apple"
    drawer = episode.stages[0].articulation
    assert bowl.start_receptacle == f"{drawer.body}_inside" and drawer.kind == "drawer"
    assert episode.stages[3].articulation == drawer and episode.stages[4].articulation.body == "fridge_door"
    assert apple.start_receptacle == "fridge_shelf" and bowl.goal_receptacle == apple.goal_receptacle
    assert bowl.goal_receptacle in ("table_0", "table_1")


def test_tracker_counts_stages_only_in_order_and_keeps_them():
    stages = _pick_place("a", (1.0, 0.0, 0.5)) + _pick_place("b", (2.0, 0.0, 0.5))
    tracker = StageTracker(stages)
    world = FakeWorld(positions={"a": (1.0, 0.0, 0.5), "b": (2.0, 0.0, 0.5)})
    assert tracker.update(world) == 0               # both objects sit on their goals, but nothing was picked
    world.held = "b"
    assert tracker.update(world) == 0               # the wrong object
    world.held = "a"
    assert tracker.update(world) == 1 and tracker.current.name == "place_a"
    world.held = None
    world.positions["a"] = (1.2, 0.0, 0.5)          # released 0.2 m from the goal
    assert tracker.update(world) == 0
    world.positions["a"] = (1.1, 0.0, 0.5)
    assert tracker.update(world) == 1
    world.positions["a"] = (5.0, 0.0, 0.5)          # knocked away later: the stage stays achieved
    world.held = "b"
    assert tracker.update(world) == 1 and tracker.flags() == {"pick_a": True, "place_a": True,
                                                             "pick_b": True, "place_b": False}
    world.held = None
    assert tracker.update(world) == 1 and tracker.finished
    assert not tracker.task_success(world)          # but a goal no longer holds
    world.positions["a"] = (1.0, 0.05, 0.5)
    assert tracker.task_success(world)


def test_tracker_advances_several_stages_in_one_update():
    stages = (Open("open", DRAWER), Close("close", DRAWER))
    world = FakeWorld(joints={"drawer_1_slide": 0.45})
    tracker = StageTracker(stages)
    assert tracker.update(world) == 1
    world.joints["drawer_1_slide"] = 0.05
    assert tracker.update(world) == 1 and tracker.finished
    tracker = StageTracker((Close("close", DRAWER), Open("open", DRAWER)))
    assert tracker.update(FakeWorld(joints={"drawer_1_slide": 0.0})) == 1     # only the first holds


def test_goals_hold_checks_place_and_close_stages_only():
    stages = (Open("open", DRAWER),) + _pick_place("a", (1.0, 0.0, 0.5)) + (Close("close", DRAWER),)
    world = FakeWorld(positions={"a": (1.0, 0.0, 0.5)}, joints={"drawer_1_slide": 0.0})
    assert goals_hold(stages, world)                # open and pick are not end conditions
    world.joints["drawer_1_slide"] = 0.2
    assert not goals_hold(stages, world)
    world.joints["drawer_1_slide"], world.held = 0.0, "a"
    assert not goals_hold(stages, world)


def test_open_and_close_targets_point_at_the_handle():
    world = FakeWorld(joints={"drawer_1_slide": 0.1})
    start, goal = Open("open", DRAWER).target(world)
    np.testing.assert_allclose(start, [0.0, 0.1, 0.7])
    np.testing.assert_allclose(goal, [0.0, (0.4 + 0.5) / 2, 0.7])
    start, goal = Close("close", DRAWER).target(world)
    np.testing.assert_allclose(goal, [0.0, 0.0, 0.7])


def _brute_force_rates(table):
    episodes, stages = table.shape
    rates = np.zeros(stages)
    for k in range(stages):
        rates[k] = sum(all(table[e, :k + 1]) for e in range(episodes)) / episodes
    return rates


@pytest.mark.parametrize("seed", range(5))
def test_stage_rates_match_a_brute_force_count(seed):
    rng = np.random.default_rng(seed)
    table = rng.random((int(rng.integers(1, 40)), int(rng.integers(1, 9)))) < 0.8
    np.testing.assert_allclose(stage_success_rates(table), _brute_force_rates(table))


def test_stage_rates_ignore_a_later_stage_after_an_earlier_failure():
    table = [[True, False, True], [True, True, True]]
    np.testing.assert_allclose(stage_success_rates(table), [1.0, 0.5, 0.5])


@pytest.mark.parametrize("bad", [[], [True, False], np.zeros((0, 3), bool)])
def test_stage_rates_reject_malformed_tables(bad):
    with pytest.raises(MetricsError):
        stage_success_rates(bad)


def test_tracker_needs_stages():
    with pytest.raises(MetricsError):
        StageTracker(())
