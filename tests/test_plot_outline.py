"""A shape draws its own outline in plots: flat-sided shapes give corners
(``("polygon", points)``), turned with the particle and placed at its centre."""

import math
import re
from types import SimpleNamespace

import pytest
import svgwrite

from oval_core.plotting import svg


class Square:
    def outline(self, columns, beta, scale):
        h = columns[0] * scale
        return ("polygon", [(h, -h), (h, h), (-h, h), (-h, -h)])


def _corners(element):
    d = element.tostring()
    return [(float(x), float(y)) for x, y in re.findall(r"(-?[\d.]+),(-?[\d.]+)", d)]


def test_a_polygon_outline_is_turned_and_centred(monkeypatch):
    monkeypatch.setattr(svg, "shape_plugin", lambda name: Square())
    state = SimpleNamespace(shape="square", half_width=[1.0], ratio=[1.0], beta=None,
                            radius=[1.0])  # fmt: skip
    dwg = svgwrite.Drawing()
    element = svg.outline(dwg, state, 0, (100.0, 50.0), math.pi / 4, 10.0)
    corners = _corners(element)
    assert len(corners) == 4
    # a square of half-width 10 turned by 45°: corners on the axes, 10√2 from the centre
    for x, y in corners:
        assert math.hypot(x - 100.0, y - 50.0) == pytest.approx(10 * math.sqrt(2), abs=0.02)
    # the first corner (10, -10) turned counter-clockwise by 45° lies at (+14.1, 0) in the model:
    # on the page (y down) at the centre's right
    assert corners[0] == pytest.approx((114.14, 50.0), abs=0.02)
    # the second (10, 10) goes to (0, +14.1) in the model: above the centre on the page
    assert corners[1] == pytest.approx((100.0, 35.86), abs=0.02)
