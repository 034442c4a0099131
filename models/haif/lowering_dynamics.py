"""Lowering of dynamics factors x' ~ N(sum of forces, 1/pi) whose every force has a kernel.

Force kinds: Attractor (gain, weights, mask, set-point, coupling N to other beliefs, saturation at
max_speed), LimitRepulsor (joint limits), Rest, HeadingGoal (the base goal; its per-tick heading
logic runs as on the general path, `refresh`) and SegmentRepulsor (obstacles; the query of every
segment of one port is asked once per tick, for the same points the general path asks). A factor
with any other force is not accepted (it runs general). Array parameters are bound to the packed
rows (fg_engine.continuous.bound_parameters), scalars read every tick; kernel:
models.haif.dynamics_kernels.dynamics_terms.
"""
from __future__ import annotations

from operator import attrgetter, is_  # noqa: F401

import numpy as np

from fg_engine.continuous import Attractor, DynamicsFactor, LimitRepulsor, Rest
from fg_engine.continuous.bound_parameters import BoundParameters, require
from fg_engine.replacements import replacements
from fg_engine.fast_call import FastCall
from fg_engine.continuous.fused_flow import GaussNewtonLowering, TermGroup, place_linearization
from models.haif.base import HeadingGoal
from models.haif.dynamics_kernels import (ATTRACTOR, HEADING, LIMIT, REST, SEGMENT, dynamics_scratch, dynamics_terms,
                                         factor_activity)
from models.haif.obstacle_force import ObstaclePort, SegmentRepulsor
from models.haif.obstacle_queries import refresh_box_segments, refresh_from, refresh_sphere_segments, segment_samples
from models.obstacles import BoxObstacles, SphereObstacles

CODES = {Attractor: ATTRACTOR, LimitRepulsor: LIMIT, Rest: REST, HeadingGoal: HEADING, SegmentRepulsor: SEGMENT}
#: per code: the scalar attributes read every tick, at parameter offsets 0, 1, ...
SCALARS = {ATTRACTOR: ("gain", "max_speed"), LIMIT: ("gain", "gamma"), REST: (), HEADING: ("gain",),
           SEGMENT: ("gain", "gamma")}
_PRECISION = attrgetter("precision")


def _size(force, dim: int, total: int) -> int:
    code = CODES[type(force)]
    return {ATTRACTOR: 2 + 2 * dim + dim * total, LIMIT: 2 + 2 * dim, REST: 0, HEADING: 7, SEGMENT: 10}[code]


def _row_ranges(factor, dim: int, columns: int, zcols: dict) -> tuple[np.ndarray, np.ndarray]:
    """lo, hi (columns,): the rows lo:hi outside which each column of the factor's J = [I | -Jz]
    (dynamics_kernels._accumulate_dynamics; columns x', then z = [x, sources] at `zcols`) is
    zero, from the Jz entries each force's kernel writes: an attractor all rows for x and its
    sources (its saturation mixes the rows), a limit or heading x's diagonal, a segment
    repulsor the position rows for the positions of x and of its other end, rest none. A
    column no force writes has the empty range 0:0."""
    lo, hi = np.full(columns, dim), np.zeros(columns, np.int64)
    lo[:dim], hi[:dim] = np.arange(dim), np.arange(1, dim + 1)          # x': the identity

    def widen(column: int, start: int, stop: int) -> None:
        lo[dim + column], hi[dim + column] = min(lo[dim + column], start), max(hi[dim + column], stop)

    for force, srcs, _ in factor.forces:
        code = CODES[type(force)]
        if code == ATTRACTOR:
            for u in (factor.variable, *srcs):
                for c in range(u.dim):
                    widen(zcols[id(u)] + c, 0, dim)
        elif code in (LIMIT, HEADING):                # a heading's factor has dim 3 (accepts)
            for i in range(dim):
                widen(i, i, i + 1)
        elif code == SEGMENT:
            for c in range(3):
                widen(c, 0, 3)
                widen(zcols[id(srcs[0])] + c, 0, 3)
    lo[lo > hi] = 0                                  # no force: the empty range 0:0
    return lo, hi


class DynamicsGroup(TermGroup):
    kernels = (dynamics_terms, factor_activity)

    def columns(self, factor):
        return [(factor.variable, 1), (factor.variable, 0)] + [(v, 0) for v in factor.variables[1:]]

    def finish(self, slots):
        L, self.slots = self.layout, slots
        fac, cols, frc, sources = [], [], [], []
        forces = [(force, srcs, f) for f in self.factors for force, srcs, _ in f.forces]
        dims = [f.variable.dim for _, _, f in forces]
        sizes = [_size(force, d, d + sum(s.dim for s in srcs)) for (force, srcs, _), d in zip(forces, dims)]
        self.par, self.mask = np.zeros(sum(sizes)), np.zeros(sum(sizes), np.bool_)
        self.pi = np.zeros(sum(f.variable.dim for f in self.factors))
        self.bound, self.precisions, self.precision_index = BoundParameters(), [], []
        self.scalars: dict[str, list] = {}
        self.refreshed, self.segments = [], []
        offset, pi_offset, j = 0, 0, 0
        blocks, dense = [], []
        for f in self.factors:
            v, dim = f.variable, f.variable.dim
            zcols = {id(v): 0}
            for s in f.variables[1:]:
                zcols[id(s)] = dim + sum(u.dim for u in f.variables[1:f.variables.index(s)])
            columns = self.columns(f)
            slot_list = [slots(u, row) + i if slots(u, row) >= 0 else -1 for u, row in columns for i in range(u.dim)]
            fac.append([L.offset(v), dim, j, len(f.forces), len(cols), len(slot_list), pi_offset, 0])
            cols += slot_list
            require(f, "precision")
            self.precisions.append(f.precision)
            self.precision_index.append(self.bound.bind(f.precision, "value", self.pi[pi_offset:pi_offset + dim]))
            pi_offset += dim
            for force, srcs, _ in f.forces:
                code, start = CODES[type(force)], len(sources)
                sources += [[L.offset(u), u.dim, zcols[id(u)]] for u in (v, *srcs)]
                frc.append([code, offset, start, len(sources)])
                self._bind(force, code, offset, dim, sum(u.dim for u in (v, *srcs)))
                if code == HEADING:
                    self.refreshed.append((j, force, f))
                elif code == SEGMENT:
                    self.segments.append((j, force, L.offset(v), L.offset(srcs[0])))
                offset, j = offset + _size(force, dim, sum(u.dim for u in (v, *srcs))), j + 1
            blocks.append((slot_list, *_row_ranges(f, dim, len(slot_list), zcols)))
            dense.append((slot_list,))
        # factors with a force that always exists (limits, rest) are in the static pattern; the
        # others (goals that may be off, repulsors with nothing near) only while they exist
        always = [any(CODES[type(force)] in (LIMIT, REST) for force, _, _ in f.forces) for f in self.factors]
        # and each factor's dense block while it linearises itself (a full precision matrix)
        self._switched = [None if a else b for b, a in zip(blocks, always)] + dense
        self.written = np.zeros(2 * len(self.factors), np.bool_)      # [active factors, fallbacks]
        self.active = self.written[:len(self.factors)]
        blocks = [b for b, a in zip(blocks, always) if a]
        self.fac, self.cols = np.array(fac, np.int64).reshape(-1, 8), np.array(cols, np.int64)
        self.frc, self.sources = np.array(frc, np.int64).reshape(-1, 4), np.array(sources, np.int64).reshape(-1, 3)
        self.force_on, self.enabled = np.ones(len(frc), np.bool_), np.ones(len(self.factors), np.bool_)
        self.all_enabled = True
        self.seen = -1                                # replacements() at the last check (-1: none yet)
        # every scalar parameter in one C-level pass of getattr over (owners, names)
        self.scalar_owners = [o for owners, _ in self.scalars.values() for o in owners]
        self.scalar_names = [name for name, (owners, _) in self.scalars.items() for _ in owners]
        self.scalar_index = np.array([i for _, index in self.scalars.values() for i in index], np.int64)
        self.scalars_read: list | None = None
        self._segment_batches()
        self.terms, self.activity = FastCall(dynamics_terms), FastCall(factor_activity)
        self.scratch = dynamics_scratch(self.fac)
        self.refresh_spheres, self.refresh_boxes = FastCall(refresh_sphere_segments), FastCall(refresh_box_segments)
        self.refresh_from = FastCall(refresh_from)
        return blocks

    def _bind(self, force, code, o, dim, total) -> None:
        require(force, *SCALARS[code])
        for k, name in enumerate(SCALARS[code]):
            owners, index = self.scalars.setdefault(name, ([], []))
            owners.append(force)
            index.append(o + k)
        par, bind = self.par, self.bound.bind
        if code == ATTRACTOR:
            bind(force, "setpoint", par[o + 2:o + 2 + dim])
            bind(force, "mask", self.mask[o + 2:o + 2 + dim])
            bind(force, "weights", par[o + 2 + dim:o + 2 + 2 * dim])
            bind(force, "coupling", par[o + 2 + 2 * dim:o + 2 + 2 * dim + dim * total].reshape(dim, total))
        elif code == LIMIT:
            bind(force, "lower", par[o + 2:o + 2 + dim])
            bind(force, "upper", par[o + 2 + dim:o + 2 + 2 * dim])
        elif code == HEADING:
            bind(force, "setpoint", par[o + 1:o + 4])
            bind(force, "weights", par[o + 4:o + 7])

    def _segment_batches(self) -> None:
        """Segment repulsors grouped by the query they ask and their sample fractions."""
        batches: dict[tuple, list] = {}
        for entry in self.segments:
            force = entry[1]
            batches.setdefault((id(force.obstacles), tuple(force.fractions)), []).append(entry)
        self.batches = []
        for entries in batches.values():
            index = np.array([e[0] for e in entries], np.int64)
            own, other = (np.array([e[k] for e in entries], np.int64) for k in (2, 3))   # X offsets of the ends
            par_at = np.array([self.frc[e[0], 1] for e in entries], np.int64)
            n = len(entries)
            answers = (np.zeros(n), np.zeros(n, np.bool_), np.zeros((n, 3)), np.zeros((n, 3)), np.zeros(n, np.bool_))
            # each force's point and normal rows of those buffers, made once (views: the kernel
            # rewrites them in place)
            answers += (list(answers[2]), list(answers[3]))
            self.batches.append((entries[0][1].obstacles, entries[0][1].fractions, index, par_at,
                                 [e[1] for e in entries], own, other, np.zeros(n, np.bool_), answers))
            self.force_on[index] = False
        self.segment_index = np.array([e[0] for e in self.segments], np.int64)
        self.any_near = False

    def refresh(self):
        par = self.par
        if replacements() != self.seen:               # some parameter was replaced since the last tick
            if not all(map(is_, map(_PRECISION, self.factors), self.precisions)) or self.bound.stale():
                self._follow(list(map(_PRECISION, self.factors)))
            scalars = list(map(getattr, self.scalar_owners, self.scalar_names))
            if scalars != self.scalars_read:          # skip numpy's list conversion when none changed
                par[self.scalar_index] = scalars
                self.scalars_read = scalars
            self.seen = replacements()                # after the re-binds, which count too
        for j, force, factor in self.refreshed:
            force.refresh(factor.variable.mean[0])
            self.force_on[j] = force.active
        for batch in self.batches:
            self._refresh_segments(*batch)
        self.activity(self.fac, self.frc, par, self.force_on, self.active)

    def _follow(self, current) -> None:
        """Re-bind replaced precisions and parameters; a factor whose precision is a full matrix
        now, or one of whose forces has a parameter of another size, linearises itself."""
        unfit = self.bound.follow(self.precisions, current, self.precision_index)
        for k, (f, precision) in enumerate(zip(self.factors, self.precisions)):
            self.enabled[k] = precision.diagonal and precision.value is self.bound.views[self.precision_index[k]] \
                and not any(id(force) in unfit for force, _, _ in f.forces)
        self.all_enabled = bool(self.enabled.all())
        self.written[len(self.factors):] = ~self.enabled

    def switched(self):
        return self._switched

    def switches(self):
        return self.written

    def _refresh_segments(self, query, fractions, index, par_at, forces, own0, other0, changed, answers) -> None:
        """SegmentRepulsor.refresh for every force of one query, with one call of the query.
        answers: the refresh kernels' buffers (s, inside, point, normal, near), then the rows of
        point and normal per force; a near force's point and normal are those rows, rewritten
        every tick it stays near."""
        latest = query.query if isinstance(query, ObstaclePort) else None
        kind = type(latest)
        answered = kind is SphereObstacles or kind is BoxObstacles    # the port's own compiled answer
        if answered and not len(latest.centres) and not self.any_near:
            return                                        # no obstacle now, none near before: nothing changes
        X, shared = self.layout.X, (self.par, par_at, self.force_on, index, changed, *answers[:5])
        if answered:                                      # in one kernel call
            shape = (latest.radii,) if kind is SphereObstacles else (latest.halves, latest.rotations)
            refresh = self.refresh_spheres if kind is SphereObstacles else self.refresh_boxes
            any_near = refresh(X, own0, other0, fractions, latest.centres, *shape, *shared)
        elif getattr(query, "empty", False):
            if not self.any_near:
                return                                    # nothing near before, nothing now
            changed[:] = self.force_on[index]             # those near before let go
            self.force_on[index] = False
            answers[4][:] = False                         # near: none
            any_near = False
        else:                                             # any other query: its answer, then the same choice
            distance, closest = query.nearest(segment_samples(X, own0, other0, fractions))
            any_near = self.refresh_from(X, own0, other0, fractions, np.ascontiguousarray(distance, dtype=float),
                                         np.ascontiguousarray(closest, dtype=float).reshape(-1, 3), *shared)
        s, inside, _, _, near, points, normals = answers
        self._note_near(any_near)
        self._segment_state(forces, changed.nonzero()[0], s, inside, points, normals, near)

    def _note_near(self, batch_near: bool) -> None:
        """any_near after one query's refresh (batch_near: whether any of its forces is near; other
        queries' from force_on)."""
        self.any_near = bool(self.force_on[self.segment_index].any()) if len(self.batches) > 1 else batch_near

    @staticmethod
    def _segment_state(forces, changed, s, inside, point, normal, near) -> None:
        """The forces' own state (s, point, inside, normal) as their refresh leaves it, for those
        that were or are near (`changed`: their indices); point[k], normal[k]: force k's rows (of
        an (n, 3) array, or lists of the rows)."""
        if not len(changed):
            return
        near = near.tolist()                          # Python scalars: cheaper than numpy's, one by one
        s, inside = (s.tolist(), inside.tolist()) if s is not None else (None, None)
        for k in changed.tolist():
            # straight into the instance dict: none of these is a counted parameter
            # (SegmentRepulsor.parameters), and its counting __setattr__ was most of this loop;
            # point and normal are rows of this tick's answers (as the force's own refresh keeps
            # a row of its query's answer)
            if near[k]:
                vars(forces[k]).update(s=s[k], point=point[k], inside=inside[k], normal=normal[k])
            else:
                vars(forces[k])["point"] = None

    def assemble(self, H, g):
        self.terms(H, g, self.layout.X, self.fac, self.cols, self.pi, self.frc, self.par, self.mask, self.sources,
                   self.force_on, self.enabled, *self.scratch)
        if not self.all_enabled:
            for k in np.flatnonzero(~self.enabled):
                place_linearization(H, g, self.slots, self.factors[k])


class DynamicsLowering(GaussNewtonLowering):
    """Dynamics factors whose every force is of a kind in CODES (and of the dimension its kernel takes)."""

    def accepts(self, factor) -> bool:
        if not isinstance(factor, DynamicsFactor):
            return False
        for force, srcs, _ in factor.forces:
            kind = CODES.get(type(force))
            if kind is None or (kind == HEADING and factor.variable.dim != 3):
                return False
            if kind == SEGMENT and (factor.variable.dim != 7 or len(srcs) != 1 or srcs[0].dim != 7):
                return False
            if kind == ATTRACTOR and np.asarray(force.coupling).shape != (force.output_dim, sum(force.input_dims)):
                return False
        return True

    def new_group(self, layout):
        return DynamicsGroup(layout)
