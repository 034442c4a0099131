"""The classical baseline agent of the benchmark (`aif bench --agent baseline`): the same A*
navigation and skill goal sequences as the active-inference agent, a fixed stage-order sequencer,
mink's differential inverse kinematics for every end-effector, joint and base goal, no retry.
Needs the `bench` extra (mink).
"""
from tasks.baseline.agent import BaselineAgent, BaselineError, make_baseline

__all__ = ["BaselineAgent", "BaselineError", "make_baseline"]
