"""The compiled gain statistic equals the node's class."""

from __future__ import annotations

import math

import numpy as np
from support import arx_record
from swift_fdi.core.residual import (
    ChannelModel,
    ResponseChannel,
)


def test_compiled_gain_statistic_equals_the_node_class():
    """The replay's numba kernel against ChannelModel, with a restart at a NaN sample."""
    from swift_fdi.offline.residual_batch import gain_statistic

    ch = ResponseChannel('q')
    u, y = arx_record(4000, gain_after=0.5, change_at=3000)
    y[1500] = math.nan
    model = ChannelModel(ch, 0.99, 10, 500, 'gain')
    one = np.array([model.update(a, b) for a, b in zip(u, y, strict=True)])
    batch = gain_statistic(ch, u, y, 0.99, 500)
    assert np.array_equal(np.isnan(one), np.isnan(batch))
    assert np.allclose(one[~np.isnan(one)], batch[~np.isnan(batch)], rtol=0, atol=1e-9)
