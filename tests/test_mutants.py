"""The mutation harness (benchmarks/mutants.py) stays usable: every mutant's
text is found exactly once in its file and the tests meant to kill it exist;
with ``-m slow`` the whole list runs and must score 100 %."""

from __future__ import annotations

import importlib.util
import re
import subprocess
import sys

import pytest
from conftest import REPO

spec = importlib.util.spec_from_file_location("mutants", REPO / "benchmarks" / "mutants.py")
mutants = importlib.util.module_from_spec(spec)
sys.modules["mutants"] = mutants
spec.loader.exec_module(mutants)


@pytest.mark.parametrize("mutant", mutants.MUTANTS, ids=[m.name for m in mutants.MUTANTS])
def test_mutant_applies_and_names_tests_that_exist(mutant):
    text = (REPO / mutant.path).read_text()
    assert mutant.apply(text) != text
    for test in mutant.tests:
        path, _, name = test.partition("::")
        assert (REPO / path).exists(), f"{mutant.name}: {path} does not exist"
        if name:
            source = (REPO / path).read_text()
            assert re.search(rf"^def {re.escape(name)}\(", source, re.M), f"{mutant.name}: {test}"


def test_names_are_unique_and_the_issue_list_is_covered():
    names = [m.name for m in mutants.MUTANTS]
    assert len(names) == len(set(names))
    assert len(names) >= 22


def test_a_mutant_whose_text_is_gone_is_refused():
    broken = mutants.Mutant("gone", "x.py", "no such text", "", ())
    with pytest.raises(ValueError, match="found 0 times"):
        broken.apply("something else")


def test_importers_follow_imports_through_other_modules(tmp_path):
    """numba does not notice a changed callee in another file: the harness
    forgets the caches of every module that imports the mutated one."""
    tree = tmp_path / "t"
    for name, body in {"oval_core/__init__.py": "", "oval_core/kernels/__init__.py": "",
                       "oval_core/kernels/helper.py": "",
                       "oval_plugins/__init__.py": "",
                       "oval_plugins/model/__init__.py": "from . import kernels\n",
                       "oval_plugins/model/kernels.py":
                           "from oval_core.kernels.helper import f\n"}.items():  # fmt: skip
        (tree / name).parent.mkdir(parents=True, exist_ok=True)
        (tree / name).write_text(body)
    users = mutants.importers(tree)["oval_core.kernels.helper"]
    assert users == {"oval_plugins.model.kernels", "oval_plugins.model"}


@pytest.mark.slow
def test_every_mutant_is_killed():
    """The whole list on a copy of HEAD (about ten minutes on two cores)."""
    done = subprocess.run([sys.executable, str(REPO / "benchmarks" / "mutants.py")],
                          capture_output=True, text=True, timeout=1800)  # fmt: skip
    assert done.returncode == 0, done.stdout[-4000:] + done.stderr[-2000:]
