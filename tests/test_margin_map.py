"""topo workspace --plot --margin: reachable positions coloured by the loop margin."""

from __future__ import annotations

import numpy as np
import pytest

from topo.cli import main
from topo.plot.margins import map_grid


@pytest.mark.slow
def test_margin_map_is_written_and_coloured(tmp_path, capsys):
    import matplotlib.image

    out = tmp_path / "map.png"
    assert main(["workspace", "four-bar", "--grid", "90", "--plot", str(out), "--margin"]) == 0
    capsys.readouterr()
    image = matplotlib.image.imread(out)[..., :3]
    # viridis runs from dark violet (margin 0) to yellow (1): the four-bar's margins span 0.62..1,
    # so green-to-yellow dots are drawn and violet ones are only in the colour bar
    yellowish = (image[..., 0] > 0.7) & (image[..., 1] > 0.7) & (image[..., 2] < 0.35)
    assert yellowish.sum() > 50


def test_margin_needs_a_plot(capsys):
    assert main(["workspace", "four-bar", "--margin"]) == 2
    assert "--plot" in capsys.readouterr().err


def test_map_grid_keeps_the_samples_bounded():
    for k in range(1, 6):
        assert map_grid(60, k) ** k <= 40_000
    assert np.isclose(map_grid(60, 2), 60)
