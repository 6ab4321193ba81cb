"""The MJCF world builds for every built-in scenario; the scenarios CLI."""

import mujoco
import numpy as np
import pytest

from smass_mj.cli import main
from smass_mj.engine import Engine
from smass_mj.scenarios import Scenario, builtin_names, load


@pytest.mark.parametrize("name", builtin_names())
def test_world_builds_for_every_builtin(name):
    src = load(name)
    e = Engine(src, 1, seed=0)
    m, ix = e.model, e.index
    sc = e.scenarios[0]
    assert isinstance(sc, Scenario)
    # one hull per ship, planar joints, the hull mesh and the named cameras
    if src is sc:  # a fixed scenario: exactly its ships; a generator: its slot count
        assert ix.n_hulls == 1 + len(sc.target_ships)
    else:
        assert ix.n_hulls >= 1 + len(sc.target_ships)
    assert m.nq == 3 * ix.n_hulls
    # the physics world holds only what moves, collides or is seen by the rangefinder;
    # the scene world adds the hull meshes, the water, the markers and the cameras
    assert m.nmesh == 0 and m.ncam == 0 and m.nlight == 0
    assert np.all(m.geom_contype + m.geom_conaffinity > 0)
    scene = e.scene(0)[0]
    assert scene.nmesh == ix.n_hulls and scene.nq == m.nq
    for cam in ("top", "own_chase"):
        assert mujoco.mj_name2id(scene, mujoco.mjtObj.mjOBJ_CAMERA, cam) >= 0
    data = e.backend.model_data(0)[1]
    # every obstacle of the scenario stands where the file puts it
    for geom, obstacle in zip(ix.cylinder_geoms, sc.cylinders, strict=False):
        assert data.geom_xpos[geom, :2] == pytest.approx((obstacle.x, obstacle.y))
        assert m.geom_size[geom, 0] == pytest.approx(obstacle.radius)
    for geom, obstacle in zip(ix.box_geoms, sc.boxes, strict=False):
        assert data.geom_xpos[geom, :2] == pytest.approx((obstacle.x, obstacle.y))
    for geom in ix.cylinder_geoms[len(sc.cylinders):]:
        assert data.geom_xpos[geom, 2] < -10  # unused slots wait below the water
    a = sc.arena  # the walls: planes on the arena's edges facing in, shown as boxes outside
    walls = data.geom_xpos[ix.wall_geoms, :2]
    normals = data.geom_xmat[ix.wall_geoms].reshape(4, 3, 3)[:, :, 2]
    assert walls[:, 1].tolist() == pytest.approx([a.ymin, a.ymax] + [(a.ymin + a.ymax) / 2] * 2)
    assert walls[:, 0].tolist() == pytest.approx([(a.xmin + a.xmax) / 2] * 2 + [a.xmin, a.xmax])
    np.testing.assert_allclose(normals, [[0, 1, 0], [0, -1, 0], [1, 0, 0], [-1, 0, 0]],
                               atol=1e-12)
    scene_model, scene_data = e.scene(0)
    boxes = scene_data.geom_xpos[[mujoco.mj_name2id(scene_model, mujoco.mjtObj.mjOBJ_GEOM,
                                                    f"wall_{side}_visual")
                                  for side in ("south", "north", "west", "east")], :2]
    assert boxes[:, 1].min() < a.ymin and boxes[:, 1].max() > a.ymax
    assert boxes[:, 0].min() < a.xmin and boxes[:, 0].max() > a.xmax
    assert np.all(np.isfinite(e.observe()))


def test_scenarios_cli(tmp_path, capsys):
    assert main(["scenarios"]) == 0
    assert "env10" in capsys.readouterr().out
    assert main(["scenarios", "show", "env1"]) == 0
    assert "0.46" in capsys.readouterr().out
    assert main(["scenarios", "check", "env1", "random"]) == 0


@pytest.mark.parametrize("content", [b"", b"\x00\xff\xfe binary", b"not = [toml",
                                     b'name = "x"\n[arena]\nx = [0, 1]\n'])
def test_scenarios_cli_rejects_bad_files_in_one_line(tmp_path, capsys, content):
    bad = tmp_path / "bad.toml"
    bad.write_bytes(content)
    assert main(["scenarios", "check", str(bad)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "bad.toml" in err and "Traceback" not in err


def test_scenarios_cli_missing_file_and_unknown_name(capsys):
    assert main(["scenarios", "check", "/nonexistent/x.toml"]) == 2
    assert main(["scenarios", "show", "no-such-scenario"]) == 2
    err = capsys.readouterr().err
    assert "no such file" in err and "unknown scenario" in err


def test_static_tree_bounds_every_slot_geom_after_layout_changes():
    """The world body's bounding volumes follow each simulation's layout: every leaf holds
    its geom's box where MuJoCo's kinematics put it, every node its children's boxes
    (a stale tree hides geoms from rays and contacts)."""
    e = Engine(["random", "random-walls", "env1"], 6, seed=5)
    e.reset(np.arange(6))  # fresh random layouts over the first ones
    tree = e.index.tree
    for i in range(6):
        model, data = e.backend.model_data(i)
        mujoco.mj_kinematics(model, data)
        nodes = model.bvh_aabb[tree.adr:tree.adr + len(tree.geom)]
        lo, hi = nodes[:, :3] - nodes[:, 3:], nodes[:, :3] + nodes[:, 3:]
        tol = 1e-9 + 1e-12 * np.abs(nodes).max(axis=1)  # wall planes' boxes are ~1e10 u
        for k, g in enumerate(tree.geom):
            if g >= 0:
                centre, half = model.geom_aabb[g, :3], model.geom_aabb[g, 3:]
                signs = np.array(np.meshgrid([-1, 1], [-1, 1], [-1, 1])).reshape(3, -1).T
                local = centre + signs * half
                corners = data.geom_xpos[g] + local @ data.geom_xmat[g].reshape(3, 3).T
                assert np.all(corners >= lo[k] - tol[k]) and np.all(corners <= hi[k] + tol[k])
            else:
                for c in tree.child[k]:
                    assert np.all(lo[c] >= lo[k] - tol[k]) and np.all(hi[c] <= hi[k] + tol[k])
