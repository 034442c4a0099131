"""A fused, compiled plan of the HAIF level's update (the same flow, one numba call per tick).

`CompiledFlow` lowers the level's factors, once, into arrays for the kernels of
models.haif.compiled_kernels: g_e pose factors (OffsetJoint, FixedOffset), joint dynamics
(attractor + limit repulsor), the end-effector dynamics (masked, saturating attractor), the
proprioceptive factors (velocity control), the clamped root, and for the whole body the base
pose prediction, the arm-root prediction from the wheels, the base goal and the wheels' rest
prior. Any other factor kind makes the lowering fail with a ModelError naming it (the general
GaussNewtonFlow + ActionFlow then apply). Variables keep their identity: their means are
re-bound as views of one flat buffer, so goals, links, events and tests read and write them as
before. Per tick it gathers the mutable parameters (goals, data, action bounds) and runs
`fused_tick`: the linearly implicit steps of GaussNewtonFlow and the Newton step of ActionFlow.
"""
from __future__ import annotations

from operator import attrgetter

import numpy as np

from fg_engine.errors import ModelError
from fg_engine.graph import Graph
from fg_engine.level import Level
from fg_engine.level import UpdateRule
from fg_engine.variables import Variable
from fg_engine.continuous import Action, AngleBelief, Attractor, Clamp, Clamped, Composite, DynamicsFactor, \
    LimitRepulsor, Proprioception, Rest
from models.haif.base import BasePoseFactor, HeadingGoal
from models.haif.beliefs import PoseBelief, PoseFactor
from models.haif.compiled_kernels import EE_HI, EE_LO, POSE_HI, POSE_LO, fused_tick
from models.haif.compiled_sparse import mark_block, symbolic_lu
from models.haif.kinematic_functions import FixedOffset, OffsetJoint
from models.haif.obstacle_force import ObstaclePort


_MEAN, _GAIN = attrgetter("mean"), attrgetter("gain")


class Done(UpdateRule):
    """The action family on a fused level: already updated by the fused tick."""

    def sweep(self, graph: Graph, level: Level, variables: list[Variable]) -> None:
        return None


def _block(slot: int, dim: int) -> list[int]:
    """The slots of a (variable, row) of dimension dim starting at `slot` (-1 each if not updated)."""
    return [slot + i if slot >= 0 else -1 for i in range(dim)]


def _rows(v: Variable, graph: Graph) -> list[int]:
    """The rows of v some factor reads (a dynamics or proprioceptive factor reads the velocity)."""
    velocity = any(isinstance(f, (DynamicsFactor, Proprioception)) for f in graph.neighbours(v))
    return [0, 1] if velocity and v.order > 1 else [0]


class CompiledFlow(UpdateRule):
    """order: the level's Gaussian variables in chain order (base first), the order of the slots
    of the implicit step's sparse system (little fill-in along a chain). vanishing: force types
    (obstacle repulsors) left out of the lowering: the plan is exact only while every such force
    is inactive, which the caller checks before each tick (models.haif.schedule.ObstacleSwitch)."""

    def __init__(self, order: list[Variable], step: float, iterations: int, damping: float = 1e-6,
                 drive=None, to_root=None, vanishing: tuple[type, ...] = ()) -> None:
        self.order, self.h, self.iterations, self.damping = list(order), float(step), int(iterations), float(damping)
        self.drive, self.to_root, self.vanishing = drive, to_root, tuple(vanishing)
        self.plan: dict | None = None

    # --- lowering ----------------------------------------------------------------------------
    def _build(self, graph: Graph, level: Level) -> dict:
        actions = [v for v in graph.level_variables(level.name) if isinstance(v, Action)]
        variables = self.order + actions
        X = np.zeros(sum(v.mean.size for v in variables))
        off, start = {}, 0
        for v in variables:
            X[start:start + v.mean.size] = v.mean.ravel()
            v.mean = X[start:start + v.mean.size].reshape(v.order, v.dim)   # a view: one state, two paths
            off[id(v)] = start
            start += v.mean.size
        updated = [v for v in self.order if not isinstance(v, Clamped)]
        rows = {id(v): _rows(v, graph) for v in updated}
        slots, n = {}, 0
        for v in updated:
            for row in rows[id(v)]:
                slots[(id(v), row)], n = n, n + v.dim
        slot = lambda v, row=0: slots.get((id(v), row), -1)                 # noqa: E731
        ops = {k: [] for k in ("blocks", "pose_idx", "pose_par", "jd_idx", "jd_static", "jd_goals", "ee_idx", "ee_forces",
                               "base_idx", "base_par", "root_idx", "root_par", "heading_idx", "heading_goals",
                               "rest_idx", "rest_par", "proprio", "drive_inputs")}
        for factor in graph.level_factors(level.name):
            self._lower(factor, ops, off, slot)
        comp, proprio_rows = [], []
        for factor in ops["proprio"]:
            if not np.allclose(factor.sensitivity[factor.n:], np.eye(factor.n)):
                raise ModelError(f"fused plan: {factor.name!r} is not velocity control")
            dt = float(factor.sensitivity[0, 0])
            j = 0
            for belief in factor.beliefs:
                for i in range(belief.dim):
                    comp.append([off[id(belief)] + i, off[id(belief)] + belief.dim + i, off[id(factor.action)] + j,
                                 slot(belief, 0) + i, slot(belief, 1) + i])
                    proprio_rows.append((factor, j, dt))
                    j += 1
        var_rows = [[off[id(v)] + r * v.dim, v.dim, slots[(id(v), r)], slot(v, r + 1), int(r + 1 < v.order)]
                    for v in updated for r in rows[id(v)]]
        pattern = np.zeros((n, n), bool)                                   # what the kernels may write
        for block in ops["blocks"]:                                         # (the rest prior: diagonal only)
            mark_block(pattern, *block)
        for _, dim, slot, next_slot, _ in var_rows:                          # D couples a row to the next
            if next_slot >= 0:
                pattern[np.arange(slot, slot + dim), np.arange(next_slot, next_slot + dim)] = True
        lu = symbolic_lu(pattern)
        arr = lambda key, width, dtype=float: np.array(ops[key], dtype).reshape(-1, width)  # noqa: E731
        return dict(
            X=X, A=np.zeros((n, n)), lu=tuple(lu[k] for k in ("flat", "lower_ptr", "lower_idx", "upper_ptr", "upper_runs")),
            variables=variables, mean_ids=[id(v.mean) for v in variables],
            pose_idx=arr("pose_idx", 6, np.int64), pose_par=arr("pose_par", 17), jd_idx=arr("jd_idx", 3, np.int64),
            jd_par=np.column_stack([np.zeros((len(ops["jd_idx"]), 2)), arr("jd_static", 5)]), jd_goals=ops["jd_goals"],
            ee_idx=arr("ee_idx", 3, np.int64), ee_forces=ops["ee_forces"], ee_par=np.zeros((len(ops["ee_idx"]), 24)),
            base_idx=arr("base_idx", 4, np.int64), base_par=arr("base_par", 11), root_idx=arr("root_idx", 4, np.int64),
            root_par=arr("root_par", 22), heading_idx=arr("heading_idx", 3, np.int64),
            heading_goals=ops["heading_goals"], heading_par=np.zeros((len(ops["heading_idx"]), 10)),
            drive_inputs=ops["drive_inputs"][:1], rest_idx=arr("rest_idx", 3, np.int64), rest_par=np.array(ops["rest_par"], float).reshape(-1),
            comp=np.array(comp, np.int64).reshape(-1, 5), proprio_factors=ops["proprio"], actions=actions,
            proprio_pi=np.vstack([np.concatenate([f.pi[:f.n] for f in ops["proprio"]]),
                                  np.concatenate([f.pi[f.n:] for f in ops["proprio"]]), [dt for _, _, dt in proprio_rows]]),
            proprio_periodic=np.concatenate([f.periodic for f in ops["proprio"]]).astype(np.bool_),
            var_rows=np.array(var_rows, np.int64),
            quat_offs=np.array([off[id(v)] + 3 for v in updated if isinstance(v, PoseBelief)], np.int64),
            angle_offs=np.array([off[id(v)] + i for v in updated if isinstance(v, AngleBelief)
                                 for i in np.flatnonzero(v.periodic)], np.int64))

    def _lower(self, factor, ops, off, slot) -> None:
        name = f"fused plan: factor {factor.name!r}"
        if isinstance(factor, (Clamp, ObstaclePort)):
            return
        forces = None
        if isinstance(factor, DynamicsFactor):
            forces = [f for f in factor.forces if not isinstance(f[0], self.vanishing)]
            if not forces:
                return
        if isinstance(factor, Proprioception):
            ops["proprio"].append(factor)
            return
        if isinstance(factor, (PoseFactor, BasePoseFactor)) and not np.all(factor.precision.diagonal):
            raise ModelError(f"{name} needs a diagonal precision")
        if isinstance(factor, PoseFactor) and isinstance(factor.function, (OffsetJoint, FixedOffset)):
            fn, joint = factor.function, isinstance(factor.function, OffsetJoint)
            theta, prev = factor.inputs if joint else (None, factor.inputs[0])
            ops["pose_idx"].append([off[id(factor.output)], off[id(prev)], off[id(theta)] if joint else -1,
                                    slot(factor.output), slot(prev), slot(theta) if joint else -1])
            ops["blocks"].append((_block(slot(factor.output), 7) + _block(slot(prev), 7) + [slot(theta) if joint else -1],
                                  POSE_LO, POSE_HI))
            ops["pose_par"].append(np.concatenate([fn.offset_pos, fn.offset_quat, fn.axis if joint else np.zeros(3),
                                                   factor.precision.value]))
        elif isinstance(factor, BasePoseFactor) and factor.function is self.drive:
            wheels = factor.inputs[0]
            ops["drive_inputs"].append(factor.inputs[1:])
            ops["base_idx"].append([off[id(factor.output)], off[id(wheels)], slot(factor.output), slot(wheels)])
            ops["blocks"].append((_block(slot(factor.output), 3) + _block(slot(wheels), 2),))
            ops["base_par"].append(np.concatenate([np.zeros(7), factor.precision.value, factor.weights[:1]]))
        elif isinstance(factor, PoseFactor) and isinstance(factor.function, Composite) \
                and self.drive is not None and factor.function.inner is self.drive and factor.function.outer is self.to_root:
            wheels = factor.inputs[0]
            ops["drive_inputs"].append(factor.inputs[1:])
            ops["root_idx"].append([off[id(factor.output)], off[id(wheels)], slot(factor.output), slot(wheels)])
            ops["blocks"].append((_block(slot(factor.output), 7) + _block(slot(wheels), 2),))
            ops["root_par"].append(np.concatenate([np.zeros(7), self.to_root.offset_pos, self.to_root.offset_quat,
                                                   factor.precision.value, factor.weights[:1]]))
        elif isinstance(factor, DynamicsFactor) and factor.variable.dim == 1 and len(forces) == 2 \
                and isinstance(forces[0][0], Attractor) and isinstance(forces[1][0], LimitRepulsor):
            v, goal, limits = factor.variable, forces[0][0], forces[1][0]
            ops["jd_idx"].append([off[id(v)], slot(v, 0), slot(v, 1)])
            ops["blocks"].append(([slot(v, 0), slot(v, 1)],))
            ops["jd_static"].append([limits.lower[0], limits.upper[0], limits.gain, limits.gamma, factor.precision.value[0]])
            ops["jd_goals"].append(goal)
        elif isinstance(factor, DynamicsFactor) and factor.variable.dim == 7 and len(forces) == 1 \
                and isinstance(forces[0][0], Attractor) and not forces[0][1]:
            v = factor.variable
            ops["ee_idx"].append([off[id(v)], slot(v, 0), slot(v, 1)])
            ops["blocks"].append((_block(slot(v, 1), 7) + _block(slot(v, 0), 7), EE_LO, EE_HI))
            ops["ee_forces"].append((forces[0][0], factor.precision.value))
        elif isinstance(factor, DynamicsFactor) and len(forces) == 1 and isinstance(forces[0][0], HeadingGoal):
            v = factor.variable
            ops["heading_idx"].append([off[id(v)], slot(v, 0), slot(v, 1)])
            ops["blocks"].append((_block(slot(v, 0), 3) + _block(slot(v, 1), 3),))
            ops["heading_goals"].append((forces[0][0], factor.precision.value))
        elif isinstance(factor, DynamicsFactor) and len(forces) == 1 and isinstance(forces[0][0], Rest) \
                and np.allclose(factor.precision.value, factor.precision.value[0]):
            v = factor.variable
            ops["rest_idx"].append([off[id(v)], v.dim, slot(v, 1)])
            ops["rest_par"].append(factor.precision.value[0])
        else:
            raise ModelError(f"fused plan: no lowering for factor {factor.name!r} ({type(factor).__name__})")

    # --- tick ----------------------------------------------------------------------------------
    def sweep(self, graph: Graph, level: Level, variables: list[Variable]) -> None:
        plan = self.plan
        # rebuilt when some mean was re-bound (e.g. set_mean): the plan's views would be stale
        if plan is None or list(map(id, map(_MEAN, plan["variables"]))) != plan["mean_ids"]:
            plan = self.plan = self._build(graph, level)
        goals = plan["jd_goals"]
        if goals:
            plan["jd_par"][:, 0] = list(map(_GAIN, goals))
            plan["jd_par"][:, 1] = [goal.setpoint[0] for goal in goals]
        for row, (goal, pi) in zip(plan["ee_par"], plan["ee_forces"]):     # every field, every tick
            np.concatenate([goal.setpoint, goal.component_gains, pi, (goal.gain, goal.max_speed, goal.active)], out=row)
        for previous_pose, previous_wheels in plan["drive_inputs"]:     # the sensed constants of the tick
            drive = np.concatenate([previous_pose.mean[0], previous_wheels.mean[0],
                                    [self.drive.radius, self.drive.separation]])
            plan["base_par"][:, :7] = drive
            plan["root_par"][:, :7] = drive
        heading = [k for k, (goal, _) in enumerate(plan["heading_goals"]) if goal.active]
        heading_par = plan["heading_par"][:len(heading)]
        for row, k in zip(heading_par, heading):
            goal, pi = plan["heading_goals"][k]
            goal.refresh(plan["X"][plan["heading_idx"][k, 0]:plan["heading_idx"][k, 0] + 3])
            row[0], row[1:4], row[4:7], row[7:10] = goal.gain, goal.setpoint, goal.weights, pi
        heading_idx = plan["heading_idx"][heading] if plan["heading_goals"] else plan["heading_idx"]
        sensed, applied, low, high = self._proprio(plan["proprio_factors"])
        fused_tick(plan["X"], plan["A"], plan["lu"], self.h, self.damping, self.iterations, plan["pose_idx"],
                   plan["pose_par"], plan["jd_idx"], plan["jd_par"], plan["ee_idx"], plan["ee_par"], plan["comp"],
                   sensed, applied, plan["proprio_pi"], plan["proprio_periodic"], low, high, plan["var_rows"],
                   plan["quat_offs"], plan["angle_offs"], plan["base_idx"], plan["base_par"], plan["root_idx"],
                   plan["root_par"], heading_idx, heading_par, plan["rest_idx"], plan["rest_par"])

    @staticmethod
    def _proprio(factors):
        """Over the proprioceptive components: sensed (2, n) (positions, velocities), the applied
        action (n,) and the action's bounds (n,), (n,); one factor's own arrays when there is one."""
        if len(factors) == 1:
            f = factors[0]
            return f.sensed.reshape(2, f.n), f.applied, f.action.low, f.action.high
        sensed = np.concatenate([f.sensed.reshape(2, f.n) for f in factors], axis=1)
        return (sensed, np.concatenate([f.applied for f in factors]), np.concatenate([f.action.low for f in factors]),
                np.concatenate([f.action.high for f in factors]))
