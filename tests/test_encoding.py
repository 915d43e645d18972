"""Image colours equal matplotlib's colormap call for every kind of value."""

from __future__ import annotations

import matplotlib
import numpy as np
import pytest

from kinodyn.data.encoding import color_table, encode_images
from kinodyn.errors import ConfigError

EDGE_VALUES = np.array([
    0.0, 1.0, 0.5, 1 / 256, 255 / 256, 0.999999999, 1e-12, -1e-12, 1 + 1e-12,
    -0.5, 2.0, np.nan, np.inf, -np.inf, 127.5 / 256, 0.25,
])


@pytest.mark.parametrize("name", ["seismic", "viridis", "coolwarm", "gray"])
def test_pixels_equal_matplotlib_for_every_value_kind(name):
    generator = np.random.default_rng(0)
    blocks = generator.uniform(-0.3, 1.3, size=(64, 10, 9))
    blocks.reshape(-1)[: EDGE_VALUES.size] = EDGE_VALUES
    images = encode_images(blocks, color_table(name))
    assert images.shape == (64, 3, 9, 10) and images.dtype == np.float32
    expected = matplotlib.colormaps[name](blocks)[..., :3]  # (N, M, L, 3)
    np.testing.assert_array_equal(images, expected.transpose(0, 3, 2, 1).astype(np.float32))


def test_layout_is_feature_rows_and_time_columns():
    blocks = np.zeros((1, 10, 9))
    blocks[0, 7, 2] = 1.0  # timestep 7 of feature 2 (Δp_z)
    image = encode_images(blocks, color_table("gray"))[0]
    assert image.shape == (3, 9, 10)
    np.testing.assert_array_equal(np.argwhere(image[0] == 1.0), [[2, 7]])


def test_out_of_range_values_take_the_end_colours_and_nan_the_bad_colour():
    table = color_table("seismic")
    cmap = matplotlib.colormaps["seismic"]
    images = encode_images(np.array([[[-3.0], [7.0], [np.nan]]]), table)  # (1, M=3, L=1)
    np.testing.assert_array_equal(images[0, :, 0, 0], np.float32(cmap(0.0)[:3]))
    np.testing.assert_array_equal(images[0, :, 0, 1], np.float32(cmap(1.0)[:3]))
    np.testing.assert_array_equal(images[0, :, 0, 2], [0.0, 0.0, 0.0])


def test_unknown_colormap_is_a_config_error():
    with pytest.raises(ConfigError, match="unknown colormap 'not_a_map'"):
        color_table("not_a_map")
