"""Multi-point contacts in the core (issue 17): a shape's ``contact_points``
K composes the K-point pair stage and nothing else changes for K = 1; the
neighbour list holds each pair K times and carries each point's history;
what K > 1 cannot be combined with is refused. The sample shape
``shape.capsule`` (samples/plugins/oval-shape-capsule) runs it end to end."""

from __future__ import annotations

import importlib.util
from types import SimpleNamespace

import numpy as np
import pytest

from oval_core.compose import KernelPlan, kernel_source
from oval_core.errors import PluginError
from oval_core.kernels import neighbours
from oval_core.run import Run

PERIODIC = dict(
    shape="oval_plugins.shape_circle.kernels",
    contact="oval_plugins.contact_linear.kernels",
    boundary="oval_plugins.boundary_periodic.kernels",
    control="oval_plugins.control_servo.kernels",
    rotation="planar",
    dim=2,
)
#: the template is read, never imported (its names come from the composed block)
TEMPLATE = importlib.util.find_spec("oval_core.kernels.step_template").origin
GEOMETRY_CALL = "pair_contact(params, orient, i, j, bx, by, bz)\n"
POINT_CALL = "pair_contact_point(params, orient, i, j, bx, by, bz, (e - start[i]) % CONTACT_POINTS)"


def test_one_point_composes_the_template_as_it_is():
    """K = 1 (every built-in shape): the pair stage is the template's, byte
    for byte, so the kernel is the one it was; only the import block names
    the empty pair_contact_point and CONTACT_POINTS = 1."""
    source = kernel_source(KernelPlan(**PERIODIC))
    template = open(TEMPLATE, encoding="utf-8").read()
    body = template[template.index("# --- end of composed imports ---") :]
    assert source.endswith(body)
    assert "from oval_core.kernels.null_stages import pair_contact_point" in source
    assert "CONTACT_POINTS = 1 " in source and POINT_CALL not in source


def test_k_points_compose_the_shape_s_point_function():
    source = kernel_source(KernelPlan(contact_points=2, **PERIODIC))
    assert "from oval_plugins.shape_circle.kernels import pair_contact_point" in source
    assert "CONTACT_POINTS = 2 " in source
    assert source.count(POINT_CALL) == 1
    assert source.count(GEOMETRY_CALL) == 0  # the one geometry call is replaced


def test_the_list_repeats_each_pair_and_carries_each_point_s_history():
    start = np.array([0, 2, 3, 3])
    nb_j = np.array([1, 2, 2, 0, 0])
    nb_k = np.array([[0, 0, 0], [1, 0, 0], [0, 0, 0], [0, 0, 0], [0, 0, 0]])
    s2, j2, k2, count = neighbours.repeat_points(start, nb_j, nb_k, 3, 2)
    assert count == 6 and s2.tolist() == [0, 4, 6, 6]
    assert j2.tolist() == [1, 1, 2, 2, 2, 2]
    assert k2[:, 0].tolist() == [0, 0, 1, 1, 0, 0]
    hist = np.arange(12.0).reshape(6, 2)
    flag = np.array([1, 2, 0, 1, 1, 0], dtype=np.int8)
    # a rebuild that lost the pair (0, 2, k=(1,0,0)) and found (0, 2, k=0) first
    n_start = np.array([0, 4, 6, 6])
    n_j = np.array([2, 2, 1, 1, 2, 2])
    n_k = np.zeros((6, 3), dtype=np.int64)
    new_hist = np.full((6, 2), -1.0)
    new_flag = np.full(6, 9, dtype=np.int8)
    neighbours.transfer_history(s2, j2, k2, hist, flag, n_start, n_j, n_k, new_hist, new_flag, 2)
    assert new_hist[:2].tolist() == [[0.0, 0.0], [0.0, 0.0]]  # a new pair: no history
    assert new_hist[2:4].tolist() == hist[0:2].tolist()  # (0, 1): both points, in order
    assert new_flag[2:4].tolist() == [1, 2]
    assert new_hist[4:6].tolist() == hist[4:6].tolist()  # (1, 2)


def stub(points, reach=0.0, geometry=0):
    return SimpleNamespace(shape=SimpleNamespace(name="flat", contact_points=points),
                           contact=SimpleNamespace(name="bond"), reach=reach,
                           geometry_history=geometry)  # fmt: skip


@pytest.mark.parametrize("case, message", [
    (stub(2, reach=0.01), "acts across a gap"),
    (stub(2, geometry=3), "geometry_history"),
    (stub(0), "whole number >= 1"),
    (stub(1.5), "whole number >= 1"),
])  # fmt: skip
def test_what_several_points_cannot_be_combined_with_is_refused(case, message):
    with pytest.raises(PluginError, match=message) as caught:
        Run._check_contact_points(case)
    assert "shape.flat" in str(caught.value)


def test_one_point_with_a_reach_or_a_geometry_history_is_fine():
    Run._check_contact_points(stub(1, reach=0.01, geometry=3))
