"""Block.reader / Block.writer: the bulk access a master uses each step, the same as get/set one by one."""
import pytest

from components.block import CallingSequenceError
from components.errors import ParameterError
from components.toys import Gain


def fresh():
    g = Gain()
    g.set("k", 3.0)
    g.initialize(0.0)
    return g


def test_reader_and_writer_agree_with_get_and_set():
    a, b = fresh(), fresh()
    a.writer(["u"])([2.0])
    b.set("u", 2.0)
    assert a.reader(["y", "u"])() == [b.get("y"), b.get("u")] == [6.0, 2.0]


def test_reader_evaluates_a_feedthrough_block_after_an_input_changed():
    g = fresh()
    read, write = g.reader(["y"]), g.writer(["u"])
    for u in (1.0, -4.0, 0.5):
        write([u])
        assert read() == [3.0 * u]   # y = k u at the same instant, without a step


@pytest.mark.parametrize("names", [["u"], ["y", "u"]])
def test_reader_casts_in_the_same_pass(names):
    g = fresh()
    g.writer(["u"])([2])                       # an int, as a TOML start value can be
    plain, cast = g.reader(names)(), g.reader(names, float)()
    assert cast == [float(x) for x in plain]
    assert all(type(x) is float for x in cast)
    assert type(g.reader(["u"])()[0]) is int   # without cast: the value as stored


def test_reader_follows_a_restored_state():
    g = fresh()
    read, write = g.reader(["y"]), g.writer(["u"])
    write([1.0])
    saved = g.get_state()
    write([2.0])
    assert read() == [6.0]
    g.set_state(saved)
    assert read() == [3.0]


@pytest.mark.parametrize("make", [lambda g: g.reader(["u", "nope"]), lambda g: g.writer(["nope"])])
def test_unknown_names_are_refused_when_the_accessor_is_made(make):
    with pytest.raises(ParameterError, match="nope"):
        make(fresh())


def test_outputs_cannot_be_written_and_parameters_not_after_initialisation():
    g = Gain()
    with pytest.raises(CallingSequenceError, match="y is an output"):
        g.writer(["u", "y"])
    set_k = g.writer(["k"])
    set_k([2.0])                         # before initialisation: allowed
    g.initialize(0.0)
    with pytest.raises(CallingSequenceError, match="parameter k"):
        set_k([5.0])
    assert g.get("k") == 2.0


def test_empty_name_lists():
    g = fresh()
    assert g.reader([])() == []
    g.writer([])([])
