"""Two discrete levels in one graph: an errand planner above a corridor walker.

1. The upper level ("errand", event-clocked) believes where an item is (on the shelf, in hand, on
   the table) and chooses an errand (fetch, deliver) by expected free energy, preferring to see
   the item placed.
2. Its action posterior becomes the prior of the lower level's `target` each time it runs
   (Bayesian model averaging: p(target) = sum_k q(errand=k) D_k).
3. The lower level ("walk", every step) infers its cell in a five-cell corridor from a noisy
   position sensor and walks towards the target it believes in.
4. When it is confident to stand at the shelf or at the table, it emits an Event ("picked" or
   "placed") for the upper level's `outcome` modality, which ticks the upper level.

Run `python examples/two_level.py` to print the trajectory and each level's free energy.
"""
from __future__ import annotations

import argparse

import numpy as np

from fg_engine import Event, Model, Scheduler
from fg_engine.discrete.events import WhenBelief

CELLS = ["shelf", "c1", "c2", "c3", "table"]
MOVES = {"left": -1, "stay": 0, "right": 1}
ERRANDS = ["fetch", "deliver"]
ITEM = ["on_shelf", "in_hand", "on_table"]
OUTCOMES = ["nothing", "picked", "placed"]
#: column k: the lower level's prior over its target (shelf, table) for errand k
TARGET_PRIORS = np.array([[0.95, 0.05],
                          [0.05, 0.95]])


def corridor_transition() -> np.ndarray:
    """B[cell', cell, move]: deterministic steps, walls at both ends."""
    B = np.zeros((len(CELLS), len(CELLS), len(MOVES)))
    for k, delta in enumerate(MOVES.values()):
        for cell in range(len(CELLS)):
            B[min(max(cell + delta, 0), len(CELLS) - 1), cell, k] = 1.0
    return B


def position_sensor(noise: float = 0.1) -> np.ndarray:
    """A[seen cell, cell]: right with probability 1 - noise, else a neighbouring cell."""
    n = len(CELLS)
    A = np.zeros((n, n))
    for cell in range(n):
        neighbours = [c for c in (cell - 1, cell + 1) if 0 <= c < n]
        A[cell, cell] = 1.0 - noise
        for c in neighbours:
            A[c, cell] = noise / len(neighbours)
    return A


def errand_transition() -> np.ndarray:
    """B[item', item, errand]: a fetch picks the item up, a delivery puts it down (0.9 each)."""
    B = np.zeros((3, 3, 2))
    B[:, :, 0] = [[0.1, 0.0, 0.0], [0.9, 1.0, 0.0], [0.0, 0.0, 1.0]]
    B[:, :, 1] = [[1.0, 0.0, 0.0], [0.0, 0.1, 0.0], [0.0, 0.9, 1.0]]
    return B


def outcome_likelihood() -> np.ndarray:
    """A[outcome, item]: what the walker's report says about the item."""
    return np.array([[0.8, 0.1, 0.1],
                     [0.1, 0.8, 0.1],
                     [0.1, 0.1, 0.8]])


def gap_likelihood() -> np.ndarray:
    """A[gap, cell, target]: how many cells separate the walker from its target's end (0..4)."""
    A = np.zeros((len(CELLS), len(CELLS), 2))
    for target, end in enumerate((0, len(CELLS) - 1)):
        for cell in range(len(CELLS)):
            A[abs(cell - end), cell, target] = 1.0
    return A


def build_model() -> Model:
    m = Model("two_level")
    with m.level("errand", clock="event"):
        item = m.categorical("item", ITEM, prior=[1.0, 0.0, 0.0])
        errand = m.control("errand", ERRANDS)
        m.transition(item, given=(item,), by=errand, table=errand_transition())
        m.likelihood("outcome", of=item, table=outcome_likelihood(), outcomes=OUTCOMES)
        m.preference("outcome", log_c=[0.0, 0.5, 3.0])
        m.planner(policy_len=2, gamma=4.0)
    with m.level("walk", clock="step", parent="errand"):
        cell = m.categorical("cell", CELLS, prior=[0, 0, 1, 0, 0])
        target = m.categorical("target", ["shelf", "table"])
        move = m.control("move", list(MOVES))
        m.transition(cell, given=(cell,), by=move, table=corridor_transition())
        m.transition(target, given=(target,), table=np.eye(2))
        m.likelihood("where", of=cell, table=position_sensor(), outcomes=CELLS)
        m.likelihood("gap", of=(cell, target), table=gap_likelihood())
        m.preference("gap", log_c=-np.arange(len(CELLS), dtype=float))
        m.planner(policy_len=2, gamma=8.0)
        m.emit(WhenBelief(cell, ["shelf"], 0.9, Event("outcome", OUTCOMES.index("picked"), "walk")))
        m.emit(WhenBelief(cell, ["table"], 0.9, Event("outcome", OUTCOMES.index("placed"), "walk")))
    m.link_prior(errand, target, TARGET_PRIORS)
    return m


def run(steps: int = 12, seed: int = 0, verbose: bool = False) -> dict:
    """Closed loop with a simulated corridor; returns the trajectory and the scheduler."""
    rng = np.random.default_rng(seed)
    model = build_model()
    graph = model.build()
    scheduler = Scheduler(graph)
    sensor = position_sensor()
    true_cell = CELLS.index("c2")
    log = []
    for _ in range(steps):
        seen = int(rng.choice(len(CELLS), p=sensor[:, true_cell]))
        graph.observe("where", seen)
        events = scheduler.step()
        move = graph.variable("move").value
        true_cell = min(max(true_cell + list(MOVES.values())[move], 0), len(CELLS) - 1)
        entry = dict(seen=CELLS[seen], move=list(MOVES)[move], errand=ERRANDS[graph.variable("errand").value],
                     events=[OUTCOMES[int(e.observation)] for e in events], cell=CELLS[true_cell],
                     item=graph.variable("item").probs.round(3).tolist())
        log.append(entry)
        if verbose:
            print(entry)
    return dict(log=log, scheduler=scheduler, graph=graph)


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=12, help="control steps of the closed loop")
    parser.add_argument("--seed", type=int, default=0, help="seed of the simulated position sensor")
    args = parser.parse_args(argv)
    if args.steps < 1:
        parser.error("--steps must be at least 1")
    result = run(steps=args.steps, seed=args.seed, verbose=True)
    for level in ("errand", "walk"):
        trace = result["scheduler"].free_energy_trace(level)
        print(level, "free energy at steps", trace[:, 0].astype(int).tolist(), "->", trace[:, 1].round(3).tolist())


if __name__ == "__main__":
    main()
