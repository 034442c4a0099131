"""The skill catalog of an episode: control order, fronts and the moves' stand poses."""
import numpy as np
import pytest

from models.agent.facts import ArticulationFacts, JointKind, TargetFacts, TaskFacts
from models.navigation import FreeSpace
from models.occupancy import OccupancyGrid
from models.pick_place import default_approaches
from models.skills.catalog import skill_catalog
from models.task.structure import from_facts

X = np.array([1.0, 0.0, 0.0])


def test_catalog_follows_the_task_controls():
    occupied = np.zeros((80, 120), bool)
    occupied[50:70, 10:30] = True                       # a table, x 0.5..1.5, y 2.5..3.5
    drawer = ArticulationFacts("drawer", JointKind.SLIDE, axis=-X, anchor=[5.5, 2.0, 0.6], handle=[5.5, 2.0, 0.6],
                               front=-X, q=0.0, open_at=0.4, closed_at=0.1, upper=0.5)
    bowl = TargetFacts("bowl", [5.7, 2.0, 0.55], [1.0, 2.6, 0.8], "drawer", "table", start_inside="drawer")
    facts = TaskFacts("T", OccupancyGrid((0.0, 0.0), 0.05, occupied), (bowl,), (drawer,), ())
    structure = from_facts(facts)
    space = FreeSpace(facts.floor)
    approaches = default_approaches()
    catalog = skill_catalog(facts, structure, space, approaches)
    assert [k.name for k in catalog.skills] == list(structure.skills)
    assert catalog.retried == ["pick_0", "place_0"]
    goals = dict(zip(structure.skills, catalog.navigation_goals))
    # the drawer is opened first: the move goes 0.95 m before where its handle is when open (0.45 m out)
    np.testing.assert_allclose(goals["move_to_pick_0"], [5.5 - 0.45 - 0.95, 2.0, 0.0], atol=1e-12)
    opener = catalog.skills[structure.skills.index("open_drawer")]
    np.testing.assert_allclose(opener.steps[0].goal.base_position, [5.5 - 0.95, 2.0], atol=1e-12)
    # the bowl rides out with the drawer (0.45 m): the pick stands 0.65 m before where it is then
    pick = catalog.skills[structure.skills.index("pick_0")]
    np.testing.assert_allclose(pick.steps[0].goal.base_position, [5.7 - 0.45 - 0.65, 2.0], atol=1e-12)
    np.testing.assert_allclose(pick.steps[3].goal.ee_position, [5.7 - 0.45, 2.0, 0.55], atol=1e-12)
    assert all(s.goal.base_heading == pytest.approx(0.0) for s in pick.steps)  # the stand's heading, kept
    # the table's goal: the nearest standable floor is straight below it (-y), so the stand is there
    free = space.nearest_free(np.array([1.0, 2.6]))
    front = np.arctan2(free[1] - 2.6, free[0] - 1.0)
    assert front == pytest.approx(-np.pi / 2, abs=0.1)
    # a place on an open surface stands place_back (0.2 m) farther than the approach's 0.65 m
    np.testing.assert_allclose(goals["move_to_place_0"][:2], [1.0 + 0.85 * np.cos(front), 2.6 + 0.85 * np.sin(front)])
    assert all(np.isnan(goals[s]).all() for s in structure.skills if not s.startswith("move_to"))
    pull = catalog.skills[structure.skills.index("open_drawer")].steps[4]
    np.testing.assert_allclose(pull.goal.ee_position, [5.0, 2.0, 0.6])                 # to the end stop, 0.5 m


def test_fridge_and_high_targets_are_grasped_from_the_side():
    from models import quaternion as quat
    grid = OccupancyGrid((0.0, 0.0), 0.05, np.zeros((60, 60), bool))
    fridge = ArticulationFacts("fridge", JointKind.HINGE, axis=[0, 0, -1], anchor=[1.0, 2.5, 0.0],
                               handle=[1.5, 2.5, 1.2], front=[0, -1, 0], q=0.0, open_at=1.42, closed_at=0.15, upper=2.36)
    apple = TargetFacts("apple", [1.2, 2.8, 1.26], [2.0, 1.0, 0.8], "fridge_shelf", "table", start_inside="fridge")
    tall = TargetFacts("can", [2.5, 1.0, 1.0], [2.0, 1.5, 0.8], "shelf", "table")
    facts = TaskFacts("T", grid, (apple, tall), (fridge,), ())
    structure = from_facts(facts)
    catalog = skill_catalog(facts, structure, FreeSpace(grid), default_approaches())
    x = np.array([1.0, 0.0, 0.0])
    for name in ("pick_0", "pick_1"):
        grasp = catalog.builders[name](default_approaches()[0]).steps[3].goal
        assert abs(quat.rotate(grasp.ee_orientation, x)[2]) < 1e-9          # the hand points level
    place_low = catalog.builders["place_1"](default_approaches()[0]).steps[3].goal
    np.testing.assert_allclose(quat.rotate(place_low.ee_orientation, x), [0, 0, -1], atol=1e-9)  # 0.8 m: from the top


def test_fridge_picks_stand_before_the_opening_and_go_in_and_out_through_it():
    grid = OccupancyGrid((0.0, 0.0), 0.05, np.zeros((60, 60), bool))
    fridge = ArticulationFacts("fridge", JointKind.HINGE, axis=[0, 0, -1], anchor=[1.0, 2.5, 0.0],
                               handle=[1.5, 2.5, 1.2], front=[0, -1, 0], q=0.0, open_at=1.42, closed_at=0.15, upper=2.36)
    apple = TargetFacts("apple", [1.2, 2.8, 1.26], [2.0, 1.0, 0.8], "fridge_shelf", "table", start_inside="fridge")
    facts = TaskFacts("T", grid, (apple,), (fridge,), ())
    catalog = skill_catalog(facts, from_facts(facts), FreeSpace(grid), default_approaches())
    straight, slanted = default_approaches()[0], default_approaches()[2]
    skill = catalog.builders["pick_0"](straight)
    assert [s.name for s in skill.steps] == ["stand", "unfold", "in_front", "pregrasp", "reach", "grasp", "lift",
                                             "out", "fold", "back_up"]
    steps = {s.name: s.goal for s in skill.steps}
    # 0.7 m out of the opening's plane (y = 2.5) on its centre line (x = 1.25, between hinge and handle)
    np.testing.assert_allclose(steps["stand"].base_position, [1.25, 1.8], atol=1e-9)
    assert steps["stand"].base_heading == pytest.approx(np.arctan2(1.0, -0.05))          # facing the apple
    # the hand waits 0.12 m before the opening, level with the pre-grasp point (0.1 m before the apple)
    direction = np.array([0.05, -1.0]) / np.hypot(0.05, 1.0)
    pre = np.array([1.2, 2.8]) + 0.1 * direction
    np.testing.assert_allclose(steps["pregrasp"].ee_position, [*pre, 1.26], atol=1e-9)
    np.testing.assert_allclose(steps["in_front"].ee_position, [pre[0], 2.38, 1.26], atol=1e-9)
    np.testing.assert_allclose(steps["out"].ee_position, [pre[0], 2.38, 1.26], atol=1e-9)
    assert steps["in_front"].tolerance == steps["out"].tolerance == steps["pregrasp"].tolerance == 2.0  # waypoints
    assert steps["reach"].gripper == 0.0 and steps["grasp"].gripper == 1.0
    np.testing.assert_allclose(steps["reach"].ee_position, [1.2, 2.8, 1.26])
    np.testing.assert_allclose(skill.recovery.goal.ee_position, [pre[0], 2.38, 1.26], atol=1e-9)
    assert all(g.base_heading == pytest.approx(steps["stand"].base_heading) for g in steps.values())
    # the door is closed: the move goes to the door's stand (0.8 m out, 0.5 m towards the hinge, facing the handle)
    move = catalog.navigation_goals[list(from_facts(facts).skills).index("move_to_pick_0")]
    np.testing.assert_allclose(move, [1.0, 1.7, np.arctan2(0.8, 0.5)], atol=1e-12)
    # a slanted approach only shifts the stand sideways, by 0.15 m at most (the cabinet's walls)
    np.testing.assert_allclose(catalog.builders["pick_0"](slanted).steps[0].goal.base_position, [1.4, 1.8],
                               atol=1e-9)


def test_a_retried_skill_is_built_again_only_when_what_it_reads_changes():
    """The approach link rebuilds the retried skills whenever the retry level runs: the same
    approach (and, for a pick, the same sighted start) gives the last skill back; another
    approach, or a start the sighting moved, builds it anew from them."""
    bowl = TargetFacts("bowl", [1.0, 2.6, 0.8], [3.0, 2.6, 0.8], "table", "table")
    facts = TaskFacts("T", OccupancyGrid((0.0, 0.0), 0.05, np.zeros((80, 120), bool)), (bowl,), (), ())
    approaches = default_approaches()
    catalog = skill_catalog(facts, from_facts(facts), FreeSpace(facts.floor), approaches)
    build = catalog.builders["pick_0"]
    first = build(approaches[0])
    place = catalog.builders["place_0"]
    assert build(approaches[0]) is first and place(approaches[0]) is place(approaches[0])
    assert build(approaches[1]) is first                     # the first retry repeats the first approach
    other = build(approaches[2])
    assert other is not first and build(approaches[0]) is not first          # rebuilt from the approach
    catalog.starts[0] = [1.1, 2.6, 0.8]
    moved = build(approaches[0])
    np.testing.assert_allclose(moved.steps[3].goal.ee_position, [1.1, 2.6, 0.8], atol=1e-12)
