"""TaskFacts validation: each malformed fact is refused with a message naming it."""
import numpy as np
import pytest

from models.agent.facts import (ArticulationFacts, FactsError, JointKind, StageFacts, StageKind, TargetFacts,
                                TaskFacts)
from models.occupancy import OccupancyGrid

GRID = OccupancyGrid(origin=(0.0, 0.0), resolution=0.05, occupied=np.zeros((4, 4), bool))


def door(**change):
    values = dict(name="door", kind=JointKind.HINGE, axis=[0, 0, 2.0], anchor=[1, 0, 0], handle=[1, 1, 1],
                  front=[-1, 0, 0], q=0.0, open_at=1.42, closed_at=0.15, upper=2.36)
    values.update(change)
    return ArticulationFacts(**values)


def test_hinge_handle_turns_about_the_axis_through_the_anchor():
    art = door()
    np.testing.assert_allclose(art.axis, [0, 0, 1])                       # normalised
    np.testing.assert_allclose(art.handle_at(np.pi / 2), [0.0, 0.0, 1.0], atol=1e-12)
    np.testing.assert_allclose(art.front_at(np.pi / 2), [0.0, -1.0, 0.0], atol=1e-12)


@pytest.mark.parametrize("q", [0.0, 0.4, 1.5, 2.3, -0.2])
def test_joint_at_inverts_handle_at_for_hinges_and_slides(q):
    for art in (door(), door(q=0.3), door(kind=JointKind.SLIDE, axis=[0.6, 0.8, 0.0])):
        assert art.joint_at(art.handle_at(q)) == pytest.approx(q, abs=1e-12)
    hinge = door()                                  # a point off the handle's circle: its angle about the axis
    off = hinge.anchor + 1.3 * (hinge.handle_at(0.7) - hinge.anchor) + [0.0, 0.0, 0.2]
    assert hinge.joint_at(off) == pytest.approx(0.7)


@pytest.mark.parametrize("make, words", [
    (lambda: door(axis=[0, 0, 0]), "door.axis"),
    (lambda: door(handle=[1, 1]), "door.handle"),
    (lambda: door(kind="door"), "door.kind"),
    (lambda: TargetFacts("can", [0, 0, np.nan], [0, 0, 0], "a", "b"), "can.start"),
    (lambda: TaskFacts("T", GRID, (), (), (StageFacts("pick_1", StageKind.PICK, target=0),)), "pick_1"),
    (lambda: TaskFacts("T", GRID, (), (door(),), (StageFacts("open_x", StageKind.OPEN, articulation="x"),)), "'x'"),
    (lambda: TaskFacts("T", GRID, (TargetFacts("can", [0] * 3, [0] * 3, "a", "b", start_inside="x"),), (), ()), "can"),
])
def test_malformed_facts_are_refused(make, words):
    with pytest.raises(FactsError, match=words):
        make()
