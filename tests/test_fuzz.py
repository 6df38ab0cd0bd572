"""Issue 18: a seeded fuzz harness over oval's three inputs (RunFile, D-file,
TOML scene). Each case mutates a valid scene — a value replaced by an edge
value, a line dropped, doubled or cut short, a byte-order mark, CRLF — and
reads it and builds its run. The property: every input either is refused
by an :class:`~oval_core.errors.OvalError` naming the file, or builds a run
whose short path runs to its end or stops with an OvalError; never another
exception (a traceback), a crash, or a hang.

A few hundred cases run by default (seeded: the same cases each time);
``-m slow`` runs thousands.
"""

import numpy as np
import pytest
from conftest import REPO
from hypothesis import HealthCheck, example, given, settings
from hypothesis import strategies as st

from oval_core.errors import OvalError
from oval_core.formats.dfile import write_dfile
from oval_core.formats.legacy import scene_from_legacy
from oval_core.formats.runfile import read_runfile, write_runfile
from oval_core.formats.toml_scene import read_scene_toml, write_scene_toml
from oval_core.run import Run
from oval_core.scene import Assembly

EDGE_VALUES = ["0", "-1", "1", "2", "7", "0.5", "-0.5", "1e20", "-1e20", "1e-300", "5e-324",
               "1e308", "1D+999", "nan", "inf", "-inf", "9" * 25, "2", "100000", "111111",
               "0.", ".5", "1.0-120", "abc", "", "０", "２", "०.३", "1,5", "0x10", "1_0",
               "70", "21", "99", "3", "4"]  # fmt: skip
#: runs whose path is longer than this many steps are built but not run
MOST_STEPS = 400
SIDE = 3


def _lattice_files(folder):
    n = SIDE * SIDE
    positions = np.array([[0.5 + 0.999 * i, 0.5 + 0.999 * j, 0.0]
                          for i in range(SIDE) for j in range(SIDE)])  # fmt: skip
    assembly = Assembly(kshape=1, dim=2, xcell=np.diag([0.999 * SIDE, 0.999 * SIDE, 1.0]),
                        shape_params=np.full((n, 1), 0.5), positions=positions,
                        orientations=np.zeros((n, 0)), source="lattice")  # fmt: skip
    write_dfile(folder / "Dlattice", assembly)
    params, segments = read_runfile(REPO / "samples" / "runfiles" / "LoadComp")
    segments[0].finalv, segments[1].finalv = 3.0, 6.0
    segments[0].ipts, segments[1].ipts = 2, 3
    write_runfile(folder / "Run", params, segments)
    write_scene_toml(scene_from_legacy(folder / "Run", folder / "Dlattice"), folder / "scene.toml")
    return {name: (folder / name).read_text() for name in ("Run", "Dlattice", "scene.toml")}


@pytest.fixture(scope="module")
def originals(tmp_path_factory):
    return _lattice_files(tmp_path_factory.mktemp("fuzz"))


@st.composite
def mutation(draw):
    """(which file, what to do, where, the value): one change to one file."""
    target = draw(st.sampled_from(["Run", "Dlattice", "scene.toml"]))
    action = draw(st.sampled_from(["value", "value", "value", "drop", "double", "cut",
                                   "bom", "crlf", "value2"]))  # fmt: skip
    line = draw(st.integers(min_value=0, max_value=60))
    token = draw(st.integers(min_value=0, max_value=20))
    value = draw(st.sampled_from(EDGE_VALUES))
    other = draw(st.sampled_from(EDGE_VALUES))
    return target, action, line, token, value, other


def _replace_token(text: str, token: int, value: str, toml: bool) -> str:
    if toml:
        key, sep, _ = text.partition("=")
        return f"{key}{sep} {value}" if sep else text
    tokens = text.split()
    if not tokens:
        return value
    tokens[token % len(tokens)] = value
    return " ".join(tokens)


def mutate(text: str, target: str, action: str, line: int, token: int, value: str, other: str):
    lines = text.splitlines()
    k = line % len(lines)
    toml = target.endswith(".toml")
    if action in ("value", "value2"):
        lines[k] = _replace_token(lines[k], token, value, toml)
        if action == "value2":
            j = (k + 7) % len(lines)
            lines[j] = _replace_token(lines[j], token + 3, other, toml)
    elif action == "drop":
        del lines[k]
    elif action == "double":
        lines.insert(k, lines[k])
    elif action == "cut":
        lines[k] = lines[k][: max(0, len(lines[k]) // 2)]
    elif action == "bom":
        return "\ufeff" + text
    elif action == "crlf":
        return "\r\n".join(lines) + "\r\n"
    return "\n".join(lines) + "\n"


def check_case(folder, originals, change) -> str:
    """Write the files with ``change`` made, read and run them; return what happened."""
    target = change[0]
    for name, text in originals.items():
        data = mutate(text, *change) if name == target else text
        (folder / name).write_text(data, encoding="utf-8")
    try:
        if target == "scene.toml":
            scene = read_scene_toml(folder / "scene.toml")
        else:
            scene = scene_from_legacy(folder / "Run", folder / "Dlattice")
        scene.plugins["writers"] = []
        run = Run(scene, out_dir=folder / "out")
    except OvalError as exc:
        assert "\n" not in str(exc).strip() or "Warning" in str(exc), str(exc)
        return "refused"
    steps = sum(segment.finalv / run.dt if segment.igoal // 10 == 7 else np.inf
                for segment in scene.segments)  # fmt: skip
    if steps > MOST_STEPS:
        return "built"
    try:
        run.run()
    except OvalError:
        return "stopped"
    return "ran"


def _fuzz(tmp_path_factory, originals, change):
    folder = tmp_path_factory.mktemp("case")
    check_case(folder, originals, change)


COMMON = dict(derandomize=True, deadline=None, database=None,
              suppress_health_check=[HealthCheck.function_scoped_fixture,
                                     HealthCheck.too_slow])  # fmt: skip


@settings(max_examples=300, **COMMON)
@given(change=mutation())
@example(change=("Dlattice", "value", 1, 1, "5e-324", "0"))  # a cell of no width (found here)
def test_fuzzed_inputs_are_refused_or_run_never_a_traceback(tmp_path_factory, originals, change):
    _fuzz(tmp_path_factory, originals, change)


@pytest.mark.slow
@settings(max_examples=3000, **COMMON)
@given(change=mutation())
def test_fuzzed_inputs_thousands(tmp_path_factory, originals, change):
    _fuzz(tmp_path_factory, originals, change)


def test_the_harness_reaches_every_outcome(tmp_path, originals):
    """The mutations are not all refused (or all accepted): the harness
    exercises the readers, the checks and the runs alike."""
    outcomes = {
        check_case(tmp_path, originals, ("Run", "value", 1, 0, "abc", "0")),  # algori: refused
        check_case(tmp_path, originals, ("Run", "value", 16, 0, "0.3", "0")),  # frict 0.3: runs
        check_case(tmp_path, originals, ("Run", "value", 35, 9, "100000", "0")),  # finalv: built
    }
    assert outcomes == {"refused", "ran", "built"}
