"""The bounded YAML reader (issue 13 class 6): aliases, nesting, integers and size cannot exhaust
the machine, and an error never echoes more than a short excerpt of the bad value."""

from __future__ import annotations

import resource

import pytest
import yaml

from bad_inputs import _deep, _laughs
from heavylift.io.safe_yaml import read_yaml_file
from heavylift.scenario.load import load_scenario
from heavylift.exceptions import ConfigError
from heavylift.io.safe_yaml import MAX_DEPTH, MAX_INT_DIGITS, MAX_NODES, load_yaml


def _address_space_in_use() -> int:
    """Virtual memory this process maps now [bytes] (Linux ``/proc/self/statm``)."""
    with open("/proc/self/statm") as statm:
        return int(statm.read().split()[0]) * resource.getpagesize()


@pytest.mark.parametrize("text, why", [
    (_laughs(8), f"more than {MAX_NODES} values"),
    (_laughs(9), f"more than {MAX_NODES} values"),
    ("a: &a [*a]\n", "refers to the collection that contains it"),
    (_deep(20_000), f"deeper than {MAX_DEPTH} levels"),
    (_deep(MAX_DEPTH + 1), f"deeper than {MAX_DEPTH} levels"),
    ("n: " + "9" * 310 + "\n", f"at most {MAX_INT_DIGITS}"),
    ("n: " + "9" * 5000 + "\n", f"at most {MAX_INT_DIGITS}"),
    ("n: -" + "1_000" * 10 + "\n", f"at most {MAX_INT_DIGITS}"),
    ("d: " + "x" * 1_100_000 + "\n", "larger than 1000 kB"),
    ("a: [\n", "not valid YAML at line"),
], ids=["laughs-8", "laughs-9", "recursive", "deep-20000", "deep-33", "int-310", "int-5000", "int-underscores",
        "1.1-MB", "broken"])
def test_a_document_outside_the_bounds_is_one_short_line(text, why, tmp_path):
    limit = resource.getrlimit(resource.RLIMIT_AS)
    # a bomb that expands fails the test, not the host: at most 4 GiB more than this process already
    # maps (a whole-suite process maps several GiB of libraries and threads; a fixed cap below
    # that makes every allocation fail)
    cap = _address_space_in_use() + 4 * 2**30
    if limit[1] != resource.RLIM_INFINITY:
        cap = min(cap, limit[1])
    resource.setrlimit(resource.RLIMIT_AS, (cap, limit[1]))
    try:
        path = tmp_path / "s.yaml"
        path.write_text(text)
        with pytest.raises(ConfigError) as info:
            read_yaml_file(path)
    finally:
        resource.setrlimit(resource.RLIMIT_AS, limit)
    message = str(info.value)
    assert why in message and message.startswith(str(path))
    assert len(message) < 300 and "\n" not in message


def test_what_stays_inside_the_bounds_reads_as_plain_yaml():
    text = "base: &b {x: 1, y: [1, 2]}\nfirst: *b\nsecond: *b\nbig: 999999999999999999\nf: 1.5e300\n"
    assert load_yaml(text, "t") == yaml.safe_load(text)
    assert load_yaml(_deep(MAX_DEPTH - 2), "t") == yaml.safe_load(_deep(MAX_DEPTH - 2))
    assert load_yaml(_laughs(3), "t") == yaml.safe_load(_laughs(3))  # 10 000 values: fine


@pytest.mark.parametrize("override", [
    "object.mass=" + "[" * 100 + "]" * 100,
    "object.mass=" + "9" * 400,
    "object.mass=" + "z" * 20_000,
    "object.mass='" + "q" * 5000 + "'",
    "object.mass=&a [*a]",
])
def test_a_set_value_has_the_same_bounds_and_is_quoted_short(override):
    with pytest.raises(ConfigError) as info:
        load_scenario("pickup", [override])
    assert str(info.value).startswith("--set object.mass") and len(str(info.value)) < 300
