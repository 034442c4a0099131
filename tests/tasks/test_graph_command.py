"""`aif graph`: .dot, .png and .rrd of the example models, through the CLI dispatcher."""
from __future__ import annotations

import re
import shutil
import subprocess
import sys

import numpy as np
import pytest

from tasks.cli import main


def test_dot_has_nested_level_clusters_shapes_and_the_link(tmp_path, capsys) -> None:
    out = tmp_path / "two_level.dot"
    assert main(["graph", "--model", "two_level", "--out", str(out)]) == 0
    text = out.read_text()
    assert text.startswith('digraph "two_level" {') and text.rstrip().endswith("}")
    assert text.count("{") == text.count("}")
    errand_at, walk_at = text.index('subgraph "cluster_errand"'), text.index('subgraph "cluster_walk"')
    # the walk cluster is nested inside the errand cluster: it opens before errand's cluster closes
    depth_at_walk = text[errand_at:walk_at].count("{") - text[errand_at:walk_at].count("}")
    assert depth_at_walk == 1
    assert re.search(r'"errand" \[shape=doublecircle', text)
    assert re.search(r'"A\[gap\]" \[shape=box', text)
    assert re.search(r'"B\[cell\]" \[shape=diamond', text)
    assert re.search(r'"D\[target\]" \[shape=invtriangle', text)
    assert re.search(r'"planner\[walk\]" \[shape=hexagon', text)
    assert '"errand" -> "D[target]" [style=dashed' in text
    assert "wrote" in capsys.readouterr().out


def test_png_is_a_drawn_picture(tmp_path) -> None:
    import matplotlib.image

    out = tmp_path / "two_level.png"
    assert main(["graph", "--model", "two_level", "--out", str(out)]) == 0
    assert out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    pixels = matplotlib.image.imread(out)
    assert pixels.shape[0] > 300 and pixels.shape[1] > 600
    colours = np.unique(pixels[..., :3].reshape(-1, 3).round(2), axis=0)
    assert len(colours) > 20  # markers, boxes, text: not a blank canvas


@pytest.mark.skipif(shutil.which("rerun") is None, reason="the rerun CLI is installed with rerun-sdk")
def test_rrd_is_read_back_by_rerun(tmp_path) -> None:
    out = tmp_path / "two_level.rrd"
    assert main(["graph", "--model", "two_level", "--out", str(out)]) == 0
    printed = subprocess.run(["rerun", "rrd", "print", str(out)], capture_output=True, text=True, timeout=60)
    assert printed.returncode == 0, printed.stderr
    for entity in ("/graph/errand", "/graph/walk", "/graph/all", "/hierarchy"):
        assert re.search(rf"{entity} - data columns: \[GraphNodes", printed.stdout), entity
        assert re.search(rf"{entity} - data columns: \[GraphEdges", printed.stdout), entity


def test_unknown_suffix_and_listing(tmp_path, capsys) -> None:
    assert main(["graph", "--model", "two_level", "--out", str(tmp_path / "x.svg")]) == 2
    assert ".dot, .png or .rrd" in capsys.readouterr().err
    assert main(["graph", "--list"]) == 0
    listed = capsys.readouterr().out
    assert "two_level" in listed and "pymdp_random" in listed


def test_graph_command_does_not_import_mujoco(tmp_path) -> None:
    code = ("import sys; from tasks.cli import main; "
            f"rc = main(['graph', '--model', 'pymdp_random', '--out', {str(tmp_path / 'r.dot')!r}]); "
            "assert rc == 0; assert 'mujoco' not in sys.modules, 'mujoco imported'")
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stderr
