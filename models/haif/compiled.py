"""A fused, compiled plan of the arm level's update (the same flow, one numba call per tick).

`CompiledArmFlow` lowers the level's factors, once, into arrays for the kernels of
models.haif.compiled_kernels: g_e pose factors (OffsetJoint, FixedOffset), joint dynamics
(attractor + limit repulsor), the end-effector dynamics (masked, saturating attractor), the
proprioceptive factor (velocity control) and the clamped root. Any other factor kind makes the
lowering fail with a ModelError naming it (the general GaussNewtonFlow + ActionFlow then apply).
Variables keep their identity: their means are re-bound as views of one flat buffer, so goals,
links, events and tests read and write them as before. Per tick it gathers the mutable
parameters (goals, data, action bounds) and runs `fused_tick`: the linearly implicit steps of
GaussNewtonFlow and the action's Newton step of ActionFlow.
"""
from __future__ import annotations

import numpy as np

from fg_engine.errors import ModelError
from fg_engine.graph import Graph
from fg_engine.level import Level
from fg_engine.scheduler import UpdateRule
from fg_engine.variables import Variable
from fg_engine.continuous import Attractor, Clamp, DynamicsFactor, LimitRepulsor, Proprioception
from models.haif.arm import ArmModel
from models.haif.beliefs import PoseBelief, PoseFactor
from models.haif.compiled_kernels import fused_tick
from models.haif.kinematic_functions import FixedOffset, OffsetJoint


class Done(UpdateRule):
    """The action family on a fused level: already updated by the fused tick."""

    def sweep(self, graph: Graph, level: Level, variables: list[Variable]) -> None:
        return None


class CompiledArmFlow(UpdateRule):
    def __init__(self, arm: ArmModel, step: float, iterations: int, damping: float = 1e-6) -> None:
        self.arm, self.h, self.iterations, self.damping = arm, float(step), int(iterations), float(damping)
        self.plan: dict | None = None

    # --- lowering ----------------------------------------------------------------------------
    def _build(self, graph: Graph, level: Level) -> dict:
        arm = self.arm
        variables = [arm.root] + [v for pair in zip(arm.thetas, arm.links) for v in pair] + [arm.ee, arm.action]
        sizes = [v.mean.size for v in variables]
        X = np.zeros(sum(sizes))
        offsets, start = {}, 0
        for v, size in zip(variables, sizes):
            X[start:start + size] = v.mean.ravel()
            v.mean = X[start:start + size].reshape(v.order, v.dim)        # a view: one state, two paths
            offsets[id(v)] = start
            start += size
        updated = [v for v in variables[1:-1]]
        rows = {id(v): [0, 1] if not isinstance(v, PoseBelief) or v is arm.ee else [0] for v in updated}
        slots, n_slots = {}, 0
        for v in updated:                                                  # chain order: banded system
            for row in rows[id(v)]:
                slots[(id(v), row)] = n_slots
                n_slots += v.dim
        slot = lambda v, row: slots.get((id(v), row), -1)                  # noqa: E731
        pose_idx, pose_par, jd_idx, jd_static, ee_idx, ee_factors, jd_factors = [], [], [], [], [], [], []
        proprio = None
        for factor in graph.level_factors(level.name):
            if isinstance(factor, PoseFactor) and isinstance(factor.function, (OffsetJoint, FixedOffset)):
                fn = factor.function
                joint = isinstance(fn, OffsetJoint)
                theta, prev = (factor.inputs if joint else (None, factor.inputs[0]))
                pose_idx.append([offsets[id(factor.output)], offsets[id(prev)], offsets[id(theta)] if joint else -1,
                                 slot(factor.output, 0), slot(prev, 0), slot(theta, 0) if joint else -1])
                pdiag = np.broadcast_to(factor.precision.value, (7,)) if factor.precision.diagonal else None
                if pdiag is None or not np.all(factor.weights == 1.0):
                    raise ModelError(f"fused plan: factor {factor.name!r} needs a diagonal precision and unit weights")
                pose_par.append(np.concatenate([fn.offset_pos, fn.offset_quat, fn.axis if joint else np.zeros(3), pdiag]))
            elif isinstance(factor, DynamicsFactor) and factor.variable in arm.thetas:
                (goal, _, _), (limits, _, _) = factor.forces
                if not (isinstance(goal, Attractor) and isinstance(limits, LimitRepulsor)):
                    raise ModelError(f"fused plan: joint dynamics {factor.name!r} is not attractor + limits")
                v = factor.variable
                jd_idx.append([offsets[id(v)], slot(v, 0), slot(v, 1)])
                jd_static.append([limits.lower[0], limits.upper[0], limits.gain, limits.gamma, factor.precision.value[0]])
                jd_factors.append(goal)
            elif isinstance(factor, DynamicsFactor) and factor.variable is arm.ee and len(factor.forces) == 1 \
                    and isinstance(factor.forces[0][0], Attractor):
                ee_idx.append([offsets[id(arm.ee)], slot(arm.ee, 0), slot(arm.ee, 1)])
                ee_factors.append((factor.forces[0][0], factor.precision.value))
            elif isinstance(factor, Proprioception) and factor is arm.proprioception:
                proprio = factor
            elif isinstance(factor, Clamp):
                continue
            else:
                raise ModelError(f"fused plan: no lowering for factor {factor.name!r} ({type(factor).__name__})")
        if proprio is None or not np.allclose(proprio.sensitivity[proprio.n:], np.eye(proprio.n)):
            raise ModelError("fused plan: needs the arm's velocity-control proprioception")
        dt = float(proprio.sensitivity[0, 0])
        var_rows = []
        for v in updated:
            for row in rows[id(v)]:
                var_rows.append([offsets[id(v)] + row * v.dim, v.dim, slots[(id(v), row)], slot(v, row + 1),
                                 int(row + 1 < v.order)])
        band = self._bandwidth(pose_idx, jd_idx, ee_idx, var_rows)
        return dict(
            X=X, N=n_slots, band=band, pose_idx=np.array(pose_idx, np.int64), pose_par=np.array(pose_par),
            jd_idx=np.array(jd_idx, np.int64), jd_static=np.array(jd_static), jd_goals=jd_factors,
            ee_idx=np.array(ee_idx, np.int64).reshape(-1, 3), ee_factors=ee_factors, proprio=proprio, dt=dt,
            theta_offs=np.array([offsets[id(t)] for t in arm.thetas], np.int64),
            theta_slot0=np.array([slot(t, 0) for t in arm.thetas], np.int64),
            action_off=offsets[id(arm.action)], var_rows=np.array(var_rows, np.int64),
            quat_offs=np.array([offsets[id(v)] + 3 for v in arm.links + [arm.ee]], np.int64),
            angle_offs=np.array([offsets[id(t)] for t in arm.thetas if t.periodic[0]], np.int64),
            mean_ids=[id(v.mean) for v in variables], variables=variables,
            jd_par=np.column_stack([np.zeros((len(jd_idx), 2)), np.array(jd_static).reshape(-1, 5)]),
            ee_par=np.array([np.concatenate([goal.setpoint, goal.mask.astype(float), np.broadcast_to(pi, (7,)),
                                             [goal.gain, goal.max_speed]]) for goal, pi in ee_factors]).reshape(-1, 23))

    @staticmethod
    def _bandwidth(pose_idx, jd_idx, ee_idx, var_rows) -> int:
        band = 1
        for p in pose_idx:
            lows = [s for s in (p[3], p[4], p[5]) if s >= 0]
            band = max(band, max(lows) + 7 - min(lows))
        for rows in (jd_idx, ee_idx):
            for r in rows:
                band = max(band, abs(r[2] - r[1]) + 7)
        for r in var_rows:
            if r[3] >= 0:
                band = max(band, r[3] + r[1] - r[2])
        return int(band)

    # --- tick ----------------------------------------------------------------------------------
    def sweep(self, graph: Graph, level: Level, variables: list[Variable]) -> None:
        plan = self.plan
        if plan is None or plan["mean_ids"] != [id(v.mean) for v in plan["variables"]]:
            plan = self.plan = self._build(graph, level)
        jd_par = plan["jd_par"]
        for row, goal in zip(jd_par, plan["jd_goals"]):
            row[0], row[1] = goal.gain, goal.setpoint[0]
        active = [k for k, (goal, _) in enumerate(plan["ee_factors"]) if goal.active]
        ee_par = plan["ee_par"][:len(active)]
        for row, k in zip(ee_par, active):
            goal = plan["ee_factors"][k][0]
            row[0:7], row[21], row[22] = goal.setpoint, goal.gain, goal.max_speed
        ee_idx = plan["ee_idx"][active] if len(active) != len(plan["ee_factors"]) else plan["ee_idx"]
        proprio, action = plan["proprio"], self.arm.action
        fused_tick(plan["X"], plan["N"], plan["band"], self.h, self.damping, self.iterations, plan["pose_idx"],
                   plan["pose_par"], plan["jd_idx"], jd_par, ee_idx, ee_par, plan["theta_offs"], plan["theta_slot0"],
                   plan["action_off"], proprio.sensed, proprio.applied, proprio.pi, plan["dt"], proprio.periodic,
                   action.low, action.high, plan["var_rows"], plan["quat_offs"], plan["angle_offs"])
