"""oval pack --shape ovoid: Table 5's aspect-ratio distributions (axial /
transverse, oblate 0.65–1.00, prolate 1.00–1.60, mixed 0.65–1.60), the mean
radius (h + 2w)/3, isotropic axes, and eq. (2) refused for --aspect."""

import numpy as np
import pytest

from oval_core.api import InputError
from oval_core.formats.dfile import read_dfile
from oval_plugins.shape_ovoid import plugin


def test_pack_columns_keep_the_aspect_and_the_mean_radius():
    rng = np.random.default_rng(0)
    mean = rng.uniform(0.3, 0.7, 20000)
    aspect = rng.uniform(0.65, 1.6, 20000)
    columns, gammas = plugin.pack_columns(rng, mean, aspect)
    w, ratio = columns[:, 0], columns[:, 1]
    assert np.array_equal(ratio, aspect)  # the D-file's ratio is axial/transverse
    assert (ratio * w + 2 * w) / 3 == pytest.approx(mean, rel=1e-14)
    axis_z = np.cos(np.radians(gammas[:, 0]))  # isotropic: uniform in [−1, 1]
    assert abs(axis_z.mean()) < 0.02 and axis_z.var() == pytest.approx(1 / 3, rel=0.03)
    assert np.all((gammas[:, 1] >= -180) & (gammas[:, 1] <= 180))


def test_pack_aspect_outside_eq2_is_refused():
    plugin.check_pack_aspect(0.65, 1.6, 45.0)
    with pytest.raises(InputError, match="--aspect|eq. \\(2\\)"):
        plugin.check_pack_aspect(0.3, 1.6, 45.0)  # tan(22.5°) = 0.414 > 0.3


@pytest.mark.slow
@pytest.mark.parametrize(("low", "high"), [(0.65, 1.0), (1.0, 1.6), (0.65, 1.6)])
def test_pack_makes_a_dense_ovoid_assembly(tmp_path, low, high):
    from oval_core.apps.pack import pack, write_pack

    assembly, report = pack("ovoid", 120, seed=3, aspect=(low, high), beta=45.0,
                            target_overlap=1.8e-4)  # fmt: skip
    write_pack(tmp_path / "D", assembly)
    again = read_dfile(tmp_path / "D")
    ratio = again.shape_params[:, 1]
    assert np.all((ratio >= low) & (ratio <= high))
    assert report["chi1_compaction"] < 1e-2
