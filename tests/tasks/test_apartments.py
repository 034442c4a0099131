"""The 105 apartments: they compile with the Fetch, hold the required furniture, the articulations
move as specified (checked against MuJoCo's kinematics and a numpy rotation), receptacle surfaces
are the real tops (ray casts), and the privileged floor grid agrees with MuJoCo's geometry."""
from __future__ import annotations

import mujoco
import numpy as np
import pytest

from models.occupancy import OccupancyGrid
from robots.fetch import add_fetch, fetch_spec
from tasks.apartment.build import build_apartment
from tasks.apartment.catalog import grid_bounds, layout
from tasks.apartment.plans import N_MACRO, N_MICRO, LayoutError
from tasks.floor_grid import RESOLUTION, Z_BAND, floor_grid
from tasks.collision_groups import PROBE

FURNITURE = ("counter", "fridge", "fridge_door", "table_0", "table_1", "tv_stand", "sofa", "chair")
FRIDGE_OPEN = 2.356


def _compiled(apartment):
    model = apartment.spec.compile()
    return model, mujoco.MjData(model)


def _rotate(vector: np.ndarray, axis: np.ndarray, angle: float) -> np.ndarray:
    """Rodrigues' rotation of `vector` about the unit `axis`."""
    axis = axis / np.linalg.norm(axis)
    return (vector * np.cos(angle) + np.cross(axis, vector) * np.sin(angle)
            + axis * axis.dot(vector) * (1 - np.cos(angle)))


def test_there_are_105_layouts_and_each_compiles_with_the_fetch(layouts):
    assert len(layouts) == N_MACRO * N_MICRO == 105
    robot_names = {fetch_spec().compile().body(b).name for b in range(fetch_spec().compile().nbody)} - {"world"}
    for chosen in layouts:
        apartment = build_apartment(chosen)
        scene_bodies = {body.name for body in apartment.spec.bodies} - {"world", ""}
        assert not scene_bodies & robot_names, (chosen.macro, chosen.micro)
        add_fetch(apartment.spec)
        model, _ = _compiled(apartment)
        for name in FURNITURE:
            assert model.body(name).id > 0
        drawers = [a for a in apartment.articulations if a.kind == "drawer"]
        assert len(drawers) >= 3
        for articulation in apartment.articulations:
            joint = model.joint(articulation.joint)
            expected = (mujoco.mjtJoint.mjJNT_SLIDE, 0.5) if articulation.kind == "drawer" \
                else (mujoco.mjtJoint.mjJNT_HINGE, 2.36)
            assert joint.type[0] == expected[0]
            np.testing.assert_allclose(joint.range, [0.0, expected[1]])
            handle = model.site(articulation.handle)
            assert model.site_bodyid[handle.id] == model.body(articulation.body).id
        kinds = {r.name: r.kind for r in apartment.receptacles}
        assert kinds["fridge_shelf"] == "fridge"
        assert {"counter_left", "counter_right", "table_0", "table_1", "tv_stand", "sofa", "chair"} <= set(kinds)
        assert sum(kind == "drawer" for kind in kinds.values()) == len(drawers)


def test_layouts_are_deterministic_and_every_variation_differs(layouts):
    layout.cache_clear()
    again = layout(2, 7)
    assert again == next(c for c in layouts if (c.macro, c.micro) == (2, 7))
    for macro in range(N_MACRO):
        poses = {tuple((p.name, round(p.x, 6), round(p.y, 6), p.yaw) for p in c.placements)
                 for c in layouts if c.macro == macro}
        assert len(poses) == N_MICRO
    with pytest.raises(LayoutError):
        layout(5, 0)
    with pytest.raises(LayoutError):
        layout(0, 21)


@pytest.mark.parametrize("macro, micro", [(0, 0), (1, 9), (3, 20), (4, 13)])
def test_fridge_door_swings_out_about_its_hinge(layouts, macro, micro):
    apartment = build_apartment(layout(macro, micro))
    model, data = _compiled(apartment)
    hinge = model.joint("fridge_door_hinge")
    handle = model.site("handle_fridge_door").id
    fridge = model.body("fridge").id
    mujoco.mj_kinematics(model, data)
    closed = data.site_xpos[handle].copy()
    anchor, axis = data.xanchor[hinge.id].copy(), data.xaxis[hinge.id].copy()
    for angle in (np.pi / 2, FRIDGE_OPEN):
        data.qpos[hinge.qposadr[0]] = angle
        mujoco.mj_kinematics(model, data)
        expected = anchor + _rotate(closed - anchor, axis, angle)
        np.testing.assert_allclose(data.site_xpos[handle], expected, atol=1e-9)
        local = data.xmat[fridge].reshape(3, 3).T @ (data.site_xpos[handle] - data.xpos[fridge])
        assert local[1] > 0.36 + 0.2          # the handle swings out in front of the fridge


@pytest.mark.parametrize("macro, micro", [(0, 3), (2, 11), (4, 20)])
def test_drawers_slide_half_a_metre_out_of_the_counter_front(layouts, macro, micro):
    apartment = build_apartment(layout(macro, micro))
    model, data = _compiled(apartment)
    counter = model.body("counter").id
    mujoco.mj_kinematics(model, data)
    front = data.xmat[counter].reshape(3, 3)[:, 1].copy()
    for articulation in (a for a in apartment.articulations if a.kind == "drawer"):
        site = model.site(articulation.handle).id
        inside = model.site(f"rcp_{articulation.body}_inside").id
        data.qpos[:] = 0.0
        mujoco.mj_kinematics(model, data)
        before, floor_before = data.site_xpos[site].copy(), data.site_xpos[inside].copy()
        data.qpos[model.joint(articulation.joint).qposadr[0]] = 0.5
        mujoco.mj_kinematics(model, data)
        np.testing.assert_allclose(data.site_xpos[site] - before, 0.5 * front, atol=1e-9)
        np.testing.assert_allclose(data.site_xpos[inside] - floor_before, 0.5 * front, atol=1e-9)
    grid = floor_grid(model, data, grid_bounds(layout(macro, micro)))
    counter_xy = data.xpos[counter, :2]
    assert grid.is_free(counter_xy + 1.0 * front[:2])      # the drawers open into the room


def _ray_hit(model, data, start: np.ndarray) -> tuple[float, int]:
    geom = np.zeros(1, dtype=np.int32)
    distance = mujoco.mj_ray(model, data, start, np.array([0.0, 0.0, -1.0]), None, 1, -1, geom)
    return distance, int(geom[0])


def _owner(model, geom: int) -> str:
    body = int(model.geom_bodyid[geom])
    while model.body_parentid[body] != 0:
        body = int(model.body_parentid[body])
    return model.body(body).name


def test_every_receptacle_surface_is_the_free_top_of_its_furniture(layouts):
    for chosen in layouts:
        apartment = build_apartment(chosen)
        model, data = _compiled(apartment)
        data.qpos[model.joint("fridge_door_hinge").qposadr[0]] = FRIDGE_OPEN
        mujoco.mj_kinematics(model, data)
        for receptacle in apartment.receptacles:
            site = model.site(receptacle.site).id
            half, rot, centre = model.site_size[site], data.site_xmat[site].reshape(3, 3), data.site_xpos[site]
            for u, v in ((0, 0), (0.95, 0.95), (-0.95, 0.95), (0.95, -0.95), (-0.95, -0.95)):
                top = centre + rot @ np.array([u * half[0], v * half[1], half[2] - 1e-4])
                distance, geom = _ray_hit(model, data, top)
                assert distance == pytest.approx(2 * half[2] - 1e-4, abs=1e-6), (chosen.macro, chosen.micro, receptacle)
                owner = "counter" if receptacle.kind == "drawer" else receptacle.furniture
                assert _owner(model, geom) == owner


def _add_probe(spec: mujoco.MjSpec, name: str, radius: float) -> None:
    """A vertical cylinder spanning the grid's height band on planar slides (collision group PROBE)."""
    body = spec.worldbody.add_body(name=name)
    body.add_joint(name=f"{name}_x", type=mujoco.mjtJoint.mjJNT_SLIDE, axis=[1, 0, 0])
    body.add_joint(name=f"{name}_y", type=mujoco.mjtJoint.mjJNT_SLIDE, axis=[0, 1, 0])
    low, high = Z_BAND
    geom = body.add_geom(name=name, type=mujoco.mjtGeom.mjGEOM_CYLINDER, size=[radius, (high - low) / 2, 0],
                         pos=[0, 0, (low + high) / 2])
    PROBE.apply(geom)


def _touches(model, data, name: str, xy) -> bool:
    """Whether probe `name` placed at xy (the other probe parked far away) touches an obstacle."""
    data.qpos[:] = 0.0
    for other in ("small", "large"):
        data.qpos[model.joint(f"{other}_x").qposadr[0]] = -50.0
    data.qpos[model.joint(f"{name}_x").qposadr[0]] = xy[0]
    data.qpos[model.joint(f"{name}_y").qposadr[0]] = xy[1]
    mujoco.mj_kinematics(model, data)
    mujoco.mj_collision(model, data)
    probe = model.geom(name).id
    return any(probe in (c.geom1, c.geom2) for c in data.contact[:data.ncon])


@pytest.mark.parametrize("macro, micro", [(0, 5), (3, 8), (4, 1)])
def test_floor_grid_agrees_with_mujoco_geometry(macro, micro):
    """A cell is occupied when an obstacle in the height band comes within half a cell diagonal of
    its centre: a cylinder 5 mm thinner than that at a free cell's centre touches nothing, one
    5 mm thicker at an occupied cell's centre touches something."""
    chosen = layout(macro, micro)
    apartment = build_apartment(chosen)
    pad = RESOLUTION * np.sqrt(0.5)
    _add_probe(apartment.spec, "small", pad - 0.005)
    _add_probe(apartment.spec, "large", pad + 0.005)
    model, data = _compiled(apartment)
    for other in ("small", "large"):
        data.qpos[model.joint(f"{other}_x").qposadr[0]] = -50.0
    mujoco.mj_kinematics(model, data)
    grid = floor_grid(model, data, grid_bounds(chosen))
    assert isinstance(grid, OccupancyGrid) and grid.resolution == RESOLUTION == 0.05
    width, height = chosen.plan.size
    assert grid.origin[0] <= 0 and grid.origin[1] <= 0
    assert grid.origin[0] + grid.shape[1] * RESOLUTION >= width and grid.origin[1] + grid.shape[0] * RESOLUTION >= height
    rng = np.random.default_rng(3)
    free, occupied = np.argwhere(~grid.occupied), np.argwhere(grid.occupied)
    for cell in free[rng.choice(len(free), 250, replace=False)]:
        assert not _touches(model, data, "small", grid.to_world(cell)), grid.to_world(cell)
    for cell in occupied[rng.choice(len(occupied), 250, replace=False)]:
        assert _touches(model, data, "large", grid.to_world(cell)), grid.to_world(cell)


def test_visual_options_suit_fast_cpu_rendering(layouts):
    """No shadow maps, no multisampling, no reflective geoms, no shadow-casting lights."""
    model, _ = _compiled(build_apartment(layouts[17]))
    assert model.vis.quality.shadowsize == 0 and model.vis.quality.offsamples == 0
    assert model.nlight >= 1 and not model.light_castshadow.any()
    assert not (model.mat_reflectance > 0).any() and model.nmat == 0
    assert np.all(model.geom_matid == -1)
