"""The task POMDP: skill order on SetTable, TidyHouse and PrepareGroceries structures, re-planning
after failures, policy counts, and the structure read from TaskFacts."""
import numpy as np
import pytest

from fg_engine import Event, Model, Scheduler
from models.agent.facts import ArticulationFacts, JointKind, TargetFacts, TaskFacts
from models.occupancy import OccupancyGrid
from models.task.level import declare_task
from models.task.structure import ArticulationSpec, TargetSpec, TaskStructure, from_facts
from models.task.tables import SkillOdds, door_transition, hand_transition, object_transition, robot_transition

SET_TABLE = TaskStructure((TargetSpec(start_inside=0), TargetSpec(start_inside=1)),
                          (ArticulationSpec("drawer"), ArticulationSpec("fridge")))
TIDY_HOUSE = TaskStructure(tuple(TargetSpec() for _ in range(5)))
PREPARE_GROCERIES = TaskStructure((TargetSpec(start_inside=0), TargetSpec(start_inside=0), TargetSpec(goal_inside=0)),
                                  (ArticulationSpec("fridge", opened=True, close_at_end=False),))

#: the benchmark's stage lists (tasks/definitions.py), each stage preceded by the move it needs
SET_TABLE_ORDER = ["move_to_pick_0", "open_drawer", "pick_0", "move_to_place_0", "place_0",
                   "move_to_pick_0", "close_drawer", "move_to_pick_1", "open_fridge", "pick_1",
                   "move_to_place_1", "place_1", "move_to_pick_1", "close_fridge"]
TIDY_HOUSE_ORDER = [s for i in range(5) for s in (f"move_to_pick_{i}", f"pick_{i}", f"move_to_place_{i}", f"place_{i}")]
PREPARE_ORDER = [s for i in range(3) for s in (f"move_to_pick_{i}", f"pick_{i}", f"move_to_place_{i}", f"place_{i}")]


def _run(structure, steps, outcome=None):
    """Closed loop with a scripted world: each chosen skill succeeds unless outcome(k, skill)
    returns the events of another outcome."""
    m = Model("task")
    task = declare_task(m, structure)
    graph = m.build()
    scheduler = Scheduler(graph)
    scheduler.step()
    chosen = []
    for k in range(steps):
        skill = task.chosen()
        chosen.append(skill)
        events = outcome(k, skill, task) if outcome else None
        scheduler.step(task.outcome_events(skill, True) if events is None else events)
    return chosen, task, graph


@pytest.mark.parametrize("structure, order", [(SET_TABLE, SET_TABLE_ORDER), (TIDY_HOUSE, TIDY_HOUSE_ORDER),
                                              (PREPARE_GROCERIES, PREPARE_ORDER)])
def test_skills_follow_the_stage_order(structure, order):
    chosen, task, _ = _run(structure, len(order) + 2)
    assert chosen == order + ["wait", "wait"]                           # done: it waits
    assert all(o.probs[2] > 0.95 for o in task.objects)    # at its goal (the leak blurs unobserved ones)
    closing = [d for d, a in zip(task.doors, structure.articulations) if a.close_at_end]
    assert all(d.probs[0] > 0.95 for d in closing)


def test_policy_counts_stay_in_the_hundreds():
    counts = {}
    named = (("SetTable", SET_TABLE), ("TidyHouse", TIDY_HOUSE), ("PrepareGroceries", PREPARE_GROCERIES))
    for name, structure in named:
        m = Model(name)
        declare_task(m, structure)
        counts[name] = m.graph.factors["planner[task]"].num_policies
    assert counts == {"SetTable": 13 ** 2, "TidyHouse": 21 ** 2, "PrepareGroceries": 15 ** 2}   # skills + wait


def test_a_failed_skill_is_planned_again():
    to_fail = {"open_drawer", "pick_0", "place_0"}                       # each fails on its first try

    def outcome(k, skill, task):
        if skill in to_fail:
            to_fail.discard(skill)
            return task.outcome_events(skill, False)
        return None

    chosen, _, _ = _run(SET_TABLE, 10, outcome)
    # a failed open leaves the drawer closed, a failed pick the object in it, a failed place the
    # object held: each is planned again at once
    assert chosen == ["move_to_pick_0", "open_drawer", "open_drawer", "pick_0", "pick_0", "move_to_place_0",
                      "place_0", "place_0", "move_to_pick_0", "close_drawer"]


def test_a_dropped_object_is_picked_again():
    def outcome(k, skill, task):
        if k == 4:                                                        # the place dropped it
            return [Event(task.ports["object_0"], "at_start"), Event(task.ports["hand"], "empty")]
        return None

    chosen, task, _ = _run(SET_TABLE, 7, outcome)
    assert chosen[4] == "place_0" and chosen[5:7] == ["move_to_pick_0", "pick_0"]


def test_tables_are_distributions_with_the_dependencies():
    odds = SkillOdds(leak=0.0)
    B = object_transition(SET_TABLE, 0, odds)                 # (o', o, robot, hand, drawer, skill)
    robot, hand, skills = SET_TABLE.robot_states, SET_TABLE.hand_states, SET_TABLE.skills
    pick = skills.index("pick_0")
    at_pick = robot.index("pick_0")
    np.testing.assert_allclose(B[:, 0, at_pick, 0, 1, pick], [0.1, 0.9, 0.0])    # drawer open: picked
    np.testing.assert_allclose(B[:, 0, at_pick, 0, 0, pick], [1.0, 0.0, 0.0])    # drawer closed: not
    np.testing.assert_allclose(B[:, 0, at_pick, 2, 1, pick], [1.0, 0.0, 0.0])    # hand full: not
    np.testing.assert_allclose(B[:, 0, robot.index("place_0"), 0, 1, pick], [1.0, 0.0, 0.0])
    for table in (robot_transition(SET_TABLE, SkillOdds()), hand_transition(SET_TABLE, SkillOdds()),
                  door_transition(SET_TABLE, 1, SkillOdds()), object_transition(SET_TABLE, 1, SkillOdds())):
        np.testing.assert_allclose(table.sum(axis=0), 1.0)
    D = door_transition(SET_TABLE, 1, odds)                   # (d', d, robot, hand, skill)
    open_fridge = skills.index("open_fridge")
    np.testing.assert_allclose(D[:, 0, robot.index("pick_1"), 0, open_fridge], [0.1, 0.9])
    np.testing.assert_allclose(D[:, 0, robot.index("pick_0"), 0, open_fridge], [1.0, 0.0])    # wrong stand
    np.testing.assert_allclose(D[:, 0, robot.index("pick_1"), hand.index("holding_0"), open_fridge], [1.0, 0.0])


def test_structure_from_facts():
    grid = OccupancyGrid((0.0, 0.0), 0.1, np.zeros((4, 4), bool))
    z = np.zeros(3)
    drawer = ArticulationFacts("drawer_3", JointKind.SLIDE, [1, 0, 0], z, z, [1, 0, 0], 0.0, 0.4, 0.1, 0.5)
    fridge = ArticulationFacts("fridge", JointKind.HINGE, [0, 0, 1], z, z, [1, 0, 0], 2.356, 1.42, 0.15, 2.36)
    other = ArticulationFacts("drawer_1", JointKind.SLIDE, [1, 0, 0], z, z, [1, 0, 0], 0.0, 0.4, 0.1, 0.5)
    targets = (TargetFacts("bowl", z, z, "drawer_3", "table", start_inside="drawer_3"),
               TargetFacts("apple", z, z, "counter", "fridge_shelf", goal_inside="fridge"))
    facts = TaskFacts("X", grid, targets, (other, drawer, fridge), ())
    structure = from_facts(facts)
    assert [a.name for a in structure.articulations] == ["drawer_3", "fridge"]
    assert structure.articulations[1].opened and not structure.articulations[1].close_at_end
    assert structure.articulations[0].close_at_end and not structure.articulations[0].opened
    assert structure.targets == (TargetSpec(start_inside=0), TargetSpec(goal_inside=1))
