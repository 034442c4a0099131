"""Skills' routes: where each signal leads, and the malformed skills refused at construction."""
import numpy as np
import pytest

from models.goals import GoalSet
from models.pick_place import Approach
from models.skills.manipulation import pick
from models.skills.steps import Signal, Skill, SkillError, Step

HERE = GoalSet(ee_position=np.zeros(3))
GF, GR, TO, GRASPED = Signal.GRASP_FAILED, Signal.GOAL_REACHED, Signal.TIMEOUT, Signal.GRASPED


def _by_name(skill):
    names = [n.split(".", 1)[1] for n in skill.state_names]
    return {names[k]: {(names[r.target], r.kind): set(r.signals) for r in out} for k, out in enumerate(skill.routes())}


def test_a_pick_routes_a_refused_grasp_through_the_detour_and_a_second_refusal_to_the_recovery():
    routes = _by_name(pick("pick_0", np.array([1.0, 2.0, 0.8]), 0.0, Approach(0.0)))
    assert routes["reach"] == {("grasp", "end"): {GR}, ("back_off", "fail"): {TO}}
    assert routes["grasp"] == {("lift", "end"): {GRASPED}, ("reopen", "branch"): {GF, TO}}
    assert routes["reopen"] == {("regrasp", "end"): {GR}, ("back_off", "fail"): {TO}}
    assert routes["regrasp"] == {("lift", "end"): {GRASPED}, ("back_off", "fail"): {GF, TO}}
    # a recovery that times out (an arm jammed against furniture) still goes on to the next stand
    assert routes["back_off"] == {("stand", "end"): {GR, TO}, ("failed", "fail"): {Signal.GIVE_UP}}
    assert routes["back_up"] == {("done", "end"): {GR, TO}}


def test_a_skill_without_recovery_fails_into_failed():
    skill = Skill("s", (Step("a", HERE), Step("b", HERE)))
    assert _by_name(skill) == {"a": {("b", "end"): {GR}, ("failed", "fail"): {TO}},
                               "b": {("done", "end"): {GR}, ("failed", "fail"): {TO}}}


def test_malformed_routes_are_refused_with_the_step_named():
    with pytest.raises(SkillError, match="no state named \\['nowhere'\\]"):
        Skill("s", (Step("a", HERE, branches=((GF, "nowhere"),)),))
    with pytest.raises(SkillError, match="detour 'd' must say where it leads"):
        Skill("s", (Step("a", HERE, branches=((GF, "d"),)),), detours=(Step("d", HERE),))
    with pytest.raises(SkillError, match="only one of these"):
        Step("a", HERE, branches=((GR, "b"),))                  # GR already ends it
    with pytest.raises(SkillError, match="only one of these"):
        Step("a", HERE, branches=((GF, "b"), (GF, "c")))


def test_a_step_whose_two_routes_are_entered_on_one_signal_is_refused():
    # the grasp fails on its timeout into the recovery and branches on a refusal to the detour,
    # while the regrasp's refusal also leads into the recovery: a refusal at the grasp would split
    # the belief between the detour and the recovery
    grasp = Step("grasp", HERE, ends_on=GRASPED, fails_on=(TO,), branches=((GF, "reopen"),))
    detours = (Step("reopen", HERE, then="regrasp"),
               Step("regrasp", HERE, ends_on=GRASPED, fails_on=(GF, TO), then="done"))
    with pytest.raises(SkillError, match="step 'grasp': \\['grasp_failed'\\] leads to 's.reopen' and also "
                                         "enters 's.back_off'"):
        Skill("s", (grasp,), recovery=Step("back_off", HERE), detours=detours)
