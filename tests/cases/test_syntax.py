"""The one list syntax of options and study parameters: round trips and refusals."""
import pytest
from hypothesis import given, strategies as st

from buffet.cases.syntax import MAX_RANGE, parse_names, parse_numbers, parse_seeds


@given(st.lists(st.floats(allow_nan=False, allow_infinity=False), min_size=1, max_size=8))
def test_numbers_round_trip(values):
    assert parse_numbers(",".join(repr(value) for value in values)) == tuple(values)


@given(st.lists(st.text(alphabet="abcxyz_.", min_size=1, max_size=6), min_size=1, max_size=6))
def test_names_round_trip_with_spaces(names):
    assert parse_names(" , ".join(names)) == tuple(names)
    assert parse_names(names) == tuple(names)


@pytest.mark.parametrize("text", ["", "z,,theta", "z,"])
def test_an_empty_name_is_refused(text):
    with pytest.raises(ValueError, match="comma-separated names"):
        parse_names(text)


@pytest.mark.parametrize("text", ["15,,30", "a", "1e400", "nan"])
def test_numbers_that_are_not_finite_numbers_are_refused(text):
    with pytest.raises(ValueError, match=repr(text)):
        parse_numbers(text)


def test_seed_ranges_are_inclusive_and_bounded():
    assert parse_seeds("1-3,7") == (1, 2, 3, 7)
    with pytest.raises(ValueError, match="1-"):
        parse_seeds(f"1-{MAX_RANGE + 2}")
