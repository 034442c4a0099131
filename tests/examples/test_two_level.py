"""The two-level example: top-down model averaging, bottom-up events, free energy per level."""
from __future__ import annotations

import importlib.util
from pathlib import Path

import numpy as np
import pytest

from fg_engine import Scheduler

PATH = Path(__file__).resolve().parents[2] / "examples" / "two_level.py"


@pytest.fixture(scope="module")
def example():
    spec = importlib.util.spec_from_file_location("two_level_example", PATH)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


class Loop:
    """The example's closed loop, one step at a time, with a scripted walker position."""

    def __init__(self, example, seed: int = 0) -> None:
        self.ex = example
        self.graph = example.build_model().build()
        self.scheduler = Scheduler(self.graph)
        self.rng = np.random.default_rng(seed)
        self.cell = example.CELLS.index("c2")
        self.sensor = example.position_sensor()

    def step(self):
        seen = int(self.rng.choice(len(self.ex.CELLS), p=self.sensor[:, self.cell]))
        self.graph.observe("where", seen)
        events = self.scheduler.step()
        delta = list(self.ex.MOVES.values())[self.graph.variable("move").value]
        self.cell = min(max(self.cell + delta, 0), len(self.ex.CELLS) - 1)
        return events

    def upper_ran(self) -> list[int]:
        return [int(s) for s, _ in self.scheduler.free_energy_history["errand"]]


def test_lower_prior_is_the_model_average_after_each_upper_tick(example) -> None:
    loop = Loop(example)
    errand, prior = loop.graph.variable("errand"), loop.graph.factors["D[target]"]
    averages = []
    for step in range(10):
        loop.step()
        if step in loop.upper_ran():
            expected = sum(errand.probs[k] * example.TARGET_PRIORS[:, k] for k in range(len(example.ERRANDS)))
            np.testing.assert_allclose(prior.probs, expected, rtol=0, atol=1e-12)
            averages.append(expected)
    assert len(averages) >= 2
    assert np.argmax(averages[0]) == 0 and np.argmax(averages[-1]) == 1  # shelf first, then table


def test_event_from_below_updates_the_upper_posterior_by_bayes_rule(example) -> None:
    loop = Loop(example)
    item = loop.graph.variable("item")
    errand = loop.graph.variable("errand")
    B, A = example.errand_transition(), example.outcome_likelihood()
    checked = 0
    for _ in range(12):
        before, action = item.probs.copy(), errand.value
        events = loop.step()
        if events and action is not None:
            (event,) = events
            predicted = B[:, :, action] @ before
            posterior = predicted * A[int(event.observation)]
            np.testing.assert_allclose(item.probs, posterior / posterior.sum(), rtol=0, atol=1e-12)
            assert np.abs(item.probs - before).max() > 0.5
            checked += 1
    assert checked == 2  # "picked" at the shelf, then "placed" at the table


def test_free_energy_is_recorded_per_level(example) -> None:
    loop = Loop(example)
    event_steps = [step for step in range(12) if loop.step()]
    walk = loop.scheduler.free_energy_trace("walk")
    errand = loop.scheduler.free_energy_trace("errand")
    np.testing.assert_array_equal(walk[:, 0], np.arange(12))
    np.testing.assert_array_equal(errand[:, 0], [0] + event_steps)
    assert walk[-1, 1] == pytest.approx(loop.graph.free_energy("walk"), abs=1e-12)
    assert errand[-1, 1] == pytest.approx(loop.graph.free_energy("errand"), abs=1e-12)
    whole = loop.graph.free_energy()
    assert whole == pytest.approx(loop.graph.free_energy("walk") + loop.graph.free_energy("errand"), abs=1e-12)


def test_run_delivers_the_item(example) -> None:
    result = example.run(steps=12, seed=0)
    assert result["graph"].variable("item").probs[example.ITEM.index("on_table")] > 0.9
    events = [e for entry in result["log"] for e in entry["events"]]
    assert events == ["picked", "placed"]
