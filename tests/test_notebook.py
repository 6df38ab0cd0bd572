"""The example notebook runs top to bottom (nbclient), so it cannot rot: its plots are
drawn, its numbers come out, and the files it promises are there."""

from __future__ import annotations

import base64

import pytest
from conftest import REPO

nbformat = pytest.importorskip("nbformat", reason="the notebook check needs oval[notebook]")
nbclient = pytest.importorskip("nbclient", reason="the notebook check needs oval[notebook]")
pytest.importorskip("xarray", reason="the notebook needs oval[notebook]")
pytest.importorskip("matplotlib", reason="the notebook needs oval[notebook]")
pytest.importorskip("meshio", reason="the notebook writes VTK files: oval[vtk]")

NOTEBOOK = REPO / "samples" / "notebooks" / "biaxial.ipynb"


@pytest.fixture(scope="module")
def executed(tmp_path_factory):
    out = tmp_path_factory.mktemp("notebook")
    notebook = nbformat.read(NOTEBOOK, as_version=4)
    assert not any(cell.get("outputs") for cell in notebook.cells if cell.cell_type == "code"), (
        "the notebook is stored without outputs")  # fmt: skip
    client = nbclient.NotebookClient(
        notebook, timeout=900, kernel_name="python3",
        resources={"metadata": {"path": str(NOTEBOOK.parent)}},
    )  # fmt: skip
    import os

    previous = os.environ.get("OVAL_NOTEBOOK_OUT")
    os.environ["OVAL_NOTEBOOK_OUT"] = str(out)  # the kernel inherits it
    try:
        client.execute()
    finally:
        if previous is None:
            del os.environ["OVAL_NOTEBOOK_OUT"]
        else:
            os.environ["OVAL_NOTEBOOK_OUT"] = previous
    return notebook, out / "biaxial"


def outputs(notebook, kind):
    return [o for c in notebook.cells if c.cell_type == "code" for o in c.outputs
            if o.output_type == kind]  # fmt: skip


def test_the_notebook_runs_without_an_error(executed):
    notebook, _ = executed
    assert not outputs(notebook, "error")


def test_it_draws_the_stress_ratio_and_the_contact_forces(executed, tmp_path):
    notebook, _ = executed
    images = [o for o in outputs(notebook, "display_data") if "image/png" in o.data]
    assert len(images) == 2
    for k, image in enumerate(images):
        data = base64.b64decode(image.data["image/png"])
        assert data[:8] == b"\x89PNG\r\n\x1a\n" and len(data) > 10_000
        (tmp_path / f"figure{k}.png").write_bytes(data)


def test_its_numbers_say_the_sample_was_loaded(executed):
    notebook, _ = executed
    printed = "".join(o.text for o in outputs(notebook, "stream"))
    peak = float(printed.split("peak q/p0 = ")[1].split()[0])
    assert peak > 0.05  # a dense frictional assembly gains strength as it is compressed
    last = notebook.cells[-1].outputs[0].data["text/plain"]
    assert last == "True"  # oval.read gives the run's numbers back


def test_it_leaves_the_b_file_and_a_paraview_series(executed):
    _, out = executed
    assert (out / "BBiaxial").is_file() and (out / "ABiaxial.txt").is_file()
    pvd = (out / "Biaxial.pvd").read_text()
    assert pvd.count("<DataSet") == len(list((out / "Biaxial_vtk").glob("*.vtu"))) > 3
