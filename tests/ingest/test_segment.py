"""The processor's segment helpers give the samples that a plain copy gives."""

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from ingest.pipeline import _Segment


@settings(max_examples=60, deadline=None)
@given(shapes=st.lists(st.tuples(st.integers(1, 6), st.integers(1, 40), st.booleans()), min_size=1, max_size=4),
       stop=st.integers(1, 300), step=st.integers(1, 6))
def test_take_every_is_take_then_step(shapes, stop, step):
    rng = np.random.default_rng(len(shapes) * 1000 + stop * 10 + step)
    seg = _Segment(0)
    for rows, width, flat in shapes:
        a = rng.normal(size=(rows, width)).astype(np.float32)
        b = rng.normal(size=(rows, width)).astype(np.float32)
        seg.append((a.ravel(), b.ravel()) if flat else (a, b))
    stop = min(stop, seg.n)
    for k in (0, 1):
        np.testing.assert_array_equal(seg.take_every(k, stop, step), seg.take(k, 0, stop)[::step])
