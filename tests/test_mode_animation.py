"""Tests of cfs_support.mode_animation: self-contained HTML/JS mode-shape animations."""
from __future__ import annotations

import json
import re

import numpy as np
import pytest

from cfs_support.mode_animation import mode_animation_html

NODES = np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 2.0]])
MEMBERS = [{"kind": "longeron", "nodes": [0, 1, 2]}, {"kind": "plate", "nodes": [2, 0]}]
MODES = [{"title": "mode 1", "subtitle": "1 rad/s", "displacement": [[0, 0], [0.5, 0], [1, 0]]},
         {"title": "mode 2 <b>", "displacement": np.zeros((3, 2))}]


def test_fragment_is_self_contained_and_carries_its_data():
    h = mode_animation_html(NODES, MEMBERS, MODES, groups=[[0, 1]], title="t", label="truth")
    # no external resource: no src/href attributes, no imports, no URL other than the SVG namespace
    assert not re.search(r"\b(src|href)\s*=", h)
    assert re.findall(r"https?://[^\"' ]+", h) == ["http://www.w3.org/2000/svg"] * 2
    assert h.count("<svg") == 2 and h.count('class="modeanim-group"') == 1
    assert h.count("<polyline") == 4 and "data-frame=\"0\"" in h
    assert "mode 2 &lt;b&gt;" in h                       # titles are escaped
    payload = re.search(r"var D=(\{.*?\});var n=", h).group(1)
    data = json.loads(payload.replace("<\\/", "</"))
    assert data["members"] == [[0, 1, 2], [2, 0]] and data["modes"][0]["dx"] == [0.0, 0.5, 1.0]


def test_ids_are_distinct_for_different_data_and_standalone_is_a_document():
    a = mode_animation_html(NODES, MEMBERS, MODES[:1])
    b = mode_animation_html(NODES + 1.0, MEMBERS, MODES[:1])
    ida, idb = (re.search(r'id="(modeanim-[0-9a-f]+)"', x).group(1) for x in (a, b))
    assert ida != idb
    doc = mode_animation_html(NODES, MEMBERS, MODES[:1], standalone=True)
    assert doc.startswith("<!DOCTYPE html>") and doc.rstrip().endswith("</html>")


def test_script_cannot_be_closed_by_the_data():
    h = mode_animation_html(NODES, MEMBERS, [{"title": "</script>", "displacement": np.zeros((3, 2))}])
    script = h[h.index("<script>") + len("<script>"):]
    assert script.index("</script>") == len(script) - len("</script></div>")


@pytest.mark.parametrize("kwargs, match", [
    ({"nodes": np.zeros((3, 3))}, "projected coordinates"),
    ({"members": [{"kind": "x", "nodes": [0, 7]}]}, "outside"),
    ({"members": [{"kind": "x", "nodes": [0]}]}, "at least two"),
    ({"modes": []}, "no modes"),
    ({"modes": [{"title": "m", "displacement": np.zeros((2, 2))}]}, "shape"),
    ({"modes": [{"title": "m", "displacement": np.full((3, 2), np.nan)}]}, "NaN"),
    ({"groups": [[0, 5]]}, "groups"),
    ({"amplitude": 0.0}, "positive"),
])
def test_bad_input_is_refused(kwargs, match):
    args = {"nodes": NODES, "members": MEMBERS, "modes": MODES}
    args.update(kwargs)
    with pytest.raises(ValueError, match=match):
        mode_animation_html(**args)
