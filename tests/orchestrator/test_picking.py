"""orchestrator.picking: the selection and finiteness check behind the connection and record guards."""
import math

import pytest

from orchestrator.picking import finite_check, picker


@pytest.mark.parametrize("slots", [[], [2], [3, 0, 2]])
def test_picker_gives_a_tuple_of_the_slots(slots):
    seq = [10.0, 11.0, 12.0, 13.0]
    assert picker(slots)(seq) == tuple(seq[k] for k in slots)


@pytest.mark.parametrize("row, slots, bad", [
    ([1.0, math.nan, 2.0], [0, 1, 2], 1),
    ([1.0, math.inf, -math.inf], [0, 1, 2], 1),    # inf - inf: the sum is NaN, the first is named
    ([math.nan, 1.0], [1], None),                  # not a watched slot
    ([1e308, 1e308, 1e308], [0, 1, 2], None),      # the sum overflows, every value is finite
    ([5.0], [], None),
    ([0.0, -math.inf], [1], 1),
])
def test_finite_check_names_the_first_watched_non_finite_slot(row, slots, bad):
    assert finite_check(slots)(row) == bad
