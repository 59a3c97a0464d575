"""heavylift.scenario.safety_sections: the ``safety.*`` section, one source of its defaults and a
one-to-one map onto the monitor's :class:`SafetySettings`."""

import dataclasses

import pytest

from heavylift.core.safety.modes import SafetySettings
from heavylift.scenario.load import load_scenario
from heavylift.scenario.safety_sections import SafetySection


def _leaves(section, prefix=""):
    for f in dataclasses.fields(section):
        value = getattr(section, f.name)
        if dataclasses.is_dataclass(value):
            yield from _leaves(value, f"{prefix}{f.name}.")
        else:
            yield f"{prefix}{f.name}", value


def _changed(value):
    if isinstance(value, tuple):  # safety.screens: a name more
        return (*value, "toy")
    return (not value) if isinstance(value, bool) else value + 1 if isinstance(value, int) else value * 1.5 + 0.01


LEAVES = dict(_leaves(SafetySection()))


def test_the_section_defaults_are_the_settings_defaults():
    assert SafetySection().settings == SafetySettings()


@pytest.mark.parametrize("key", sorted(k for k in LEAVES if k != "enabled"))  # enabled: the monitor exists or not
def test_every_field_sets_exactly_one_setting(key):
    *path, name = key.split(".")
    section = SafetySection()
    parts = [section]
    for part in path:
        parts.append(getattr(parts[-1], part))
    value = dataclasses.replace(parts[-1], **{name: _changed(LEAVES[key])})
    for owner, part in zip(reversed(parts[:-1]), reversed(path)):
        value = dataclasses.replace(owner, **{part: value})
    before, after = dataclasses.asdict(SafetySettings()), dataclasses.asdict(value.settings)
    changed = [k for k in before if before[k] != after[k]]
    assert len(changed) == 1, (key, changed)
    assert after[changed[0]] == _changed(LEAVES[key])


def test_a_loaded_override_reaches_the_monitor_settings():
    config = load_scenario("pickup", ["safety.balance.zmp_pause_margin_m=0.02"])
    assert config.safety.settings.zmp_pause_margin_m == 0.02
