"""The project's registered colormaps: seismic_offset's white at 0.75, seismic untouched."""

from __future__ import annotations

import subprocess
import sys

import matplotlib
import numpy as np
import pytest
from conftest import PROJECT_ROOT

from kinodyn.data.encoding import color_table, encode_images
from kinodyn.names import colormaps
from kinodyn.pipeline.params import load_params, validate_params
from kinodyn.pipeline.rules import colormap


def test_the_anchors_are_seismics_own():
    """Seismic re-anchored at its own middle, 256 entries, is matplotlib's seismic exactly."""
    rebuilt = colormaps.anchored_seismic("rebuilt", 0.5, 256)
    values = np.linspace(-0.1, 1.1, 1001)
    np.testing.assert_array_equal(rebuilt(values), matplotlib.colormaps["seismic"](values))


def test_seismic_offset_is_white_at_three_quarters_and_light_blue_in_the_middle():
    cmap = colormap("seismic_offset")
    assert cmap.N == 257
    # entry floor(0.75 * 257) = 192 is the map at 192 / 256 = 0.75: white
    np.testing.assert_array_equal(cmap(0.75), (1.0, 1.0, 1.0, 1.0))
    # 0.5: entry 128, the map at 0.5, a third of the way from blue (0.375) to white (0.75)
    np.testing.assert_allclose(cmap(0.5), (1 / 3, 1 / 3, 1.0, 1.0), atol=1e-12)
    # 0.875: entry 224, the map at 0.875: pure red; the ends: dark blue and dark red
    np.testing.assert_allclose(cmap(0.875), (1.0, 0.0, 0.0, 1.0), atol=1e-12)
    np.testing.assert_array_equal(cmap(0.0), (0.0, 0.0, 0.3, 1.0))
    np.testing.assert_array_equal(cmap(1.0), (0.5, 0.0, 0.0, 1.0))
    # 0.25: entry 64, the map at 0.25, two thirds from dark blue to blue: blue 0.3 + 0.7 * 2/3
    np.testing.assert_allclose(cmap(0.25)[:3], (0.0, 0.0, 0.3 + 0.7 * 2 / 3), atol=1e-12)


def test_seismic_is_unchanged_by_the_registration():
    seismic = matplotlib.colormaps["seismic"]
    assert seismic.N == 256
    # entry 128 of 256 is the map at 128/255: 2/255 of the way from white to red
    np.testing.assert_allclose(seismic(0.5), (1.0, 1 - 2 / 255, 1 - 2 / 255, 1.0), atol=1e-12)
    np.testing.assert_array_equal(seismic(0.0), (0.0, 0.0, 0.3, 1.0))


def test_encoding_draws_the_scaled_value_three_quarters_white():
    blocks = np.array([[[0.75], [0.5], [0.0]]])  # (N=1, M=3, L=1)
    image = encode_images(blocks, color_table("seismic_offset"))  # (1, 3, 1, 3)
    np.testing.assert_allclose(image[0, :, 0, :].T, [[1, 1, 1], [1 / 3, 1 / 3, 1], [0, 0, 0.3]],
                               atol=1e-7)


def test_registration_is_idempotent():
    before = matplotlib.colormaps["seismic_offset"]
    colormaps.register()
    colormaps.register()
    assert matplotlib.colormaps["seismic_offset"] == before
    assert sorted(n for n in matplotlib.colormaps if n.startswith("seismic")) == [
        "seismic", "seismic_offset", "seismic_r"]


def test_the_params_validation_accepts_it():
    params = load_params(PROJECT_ROOT / "params.yaml")
    params["encode"]["colormap"] = "seismic_offset"
    validate_params(params)


def test_a_fresh_process_sees_it_through_the_rules_alone():
    """Only :mod:`kinodyn.pipeline.params` imported: what a stage's validation imports first."""
    code = ("import matplotlib; from kinodyn.pipeline.rules import colormap; "
            "print(colormap('seismic_offset').N, 'seismic_offset' in matplotlib.colormaps)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True).stdout
    assert out.split() == ["257", "True"]


@pytest.mark.parametrize("neutral", [0.0, 1.0, -0.2])
def test_a_neutral_outside_the_range_is_refused(neutral):
    with pytest.raises(ValueError, match="neutral position must lie in"):
        colormaps.anchored_seismic("x", neutral, 257)
