"""Behaviour kept bit for bit: the shipped scenarios' default logs hash as they did before issue 15.

Each of ``pickup``, ``pickup_quick``, ``circle`` and ``experiment`` is run with its defaults and the
sha256 of every logged channel (q, qdot, tau, ft, ... — the raw bytes of each array) is compared
with ``tests/data/log_hashes.json``. The four runs cost about 26 s of CPU together, so they stay in
the normal suite. A change that alters the physics on purpose regenerates the file with
``uv run python tests/test_log_hashes.py --write`` and says why in its commit.

The runs go in a child process whose BLAS kernels and NumPy SIMD dispatch are pinned
(:data:`PINNED_NUMERICS`): OpenBLAS picks its kernels by CPU (``SkylakeX`` on an AVX-512 Xeon,
``Haswell`` on an AVX2 EPYC), and those round differently, so the same code hashed differently on
the two machines this project runs on (main at 995a649, unchanged, failed all four scenarios on the
EPYC against hashes taken on the Xeon; with ``OPENBLAS_CORETYPE=Sandybridge`` the EPYC's own hashes
change too). Pinned, the hashes are a property of the code, not of the machine: every x86-64 CPU
with AVX2 runs the same ``Haswell`` kernels.
"""

from __future__ import annotations

import functools
import hashlib
import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from heavylift.scenario.load import load_scenario
from heavylift.sim.runner import run_scenario

HASHES = Path(__file__).parent / "data" / "log_hashes.json"
SCENARIOS = ("pickup", "pickup_quick", "circle", "experiment")


#: Environment of the child process that runs the scenarios: the same BLAS kernels and NumPy
#: SIMD paths on every x86-64 machine with AVX2 (names a CPU lacks are ignored by both libraries).
PINNED_NUMERICS = {
    "OPENBLAS_CORETYPE": "Haswell",
    "OPENBLAS_NUM_THREADS": "1",
    "NPY_DISABLE_CPU_FEATURES": "AVX512F AVX512CD AVX512_SKX AVX512_CLX AVX512_CNL AVX512_ICL AVX512_SPR X86_V4",
}


def hashes_here(name: str) -> dict[str, str]:
    """sha256 of each channel of the default run of shipped scenario ``name``, in this process."""
    arrays = run_scenario(load_scenario(name)).log.arrays()
    return {k: hashlib.sha256(np.ascontiguousarray(v).tobytes()).hexdigest() for k, v in sorted(arrays.items())}


@functools.cache
def channel_hashes(name: str) -> dict[str, str]:
    """:func:`hashes_here` in a child process with :data:`PINNED_NUMERICS` (one run per scenario
    per session: the tests below share it)."""
    env = {**os.environ, **PINNED_NUMERICS}
    done = subprocess.run([sys.executable, __file__, "--hash", name], env=env, capture_output=True, text=True,
                          check=False, timeout=1800)
    assert done.returncode == 0, done.stderr[-2000:]
    hashes: dict[str, str] = json.loads(done.stdout.splitlines()[-1])
    return hashes


@pytest.mark.parametrize("name", SCENARIOS)
def test_default_log_is_bit_identical(name: str) -> None:
    expected = json.loads(HASHES.read_text())["hashes"][name]
    got = channel_hashes(name)
    assert sorted(got) == sorted(expected), "the set of logged channels changed"
    changed = [k for k in expected if got[k] != expected[k]]
    assert not changed, f"{name}: channels no longer bit-identical: {changed}"
    for key in ("q", "qdot", "tau"):
        assert key in expected


@pytest.mark.parametrize("channel", ["q", "qdot", "tau"])
def test_pickup_joint_channels_are_bit_identical(channel: str) -> None:
    """Issue 17: the default pick-up's q [rad], q̇ [rad/s] and τ [N·m], named one by one, hash as
    before any speed-up (the loop's fast paths must not move a bit of what the robot did)."""
    expected = json.loads(HASHES.read_text())["hashes"]["pickup"][channel]
    assert channel_hashes("pickup")[channel] == expected, f"pickup: {channel} is no longer bit-identical"


if __name__ == "__main__" and sys.argv[1:2] == ["--hash"]:
    print(json.dumps(hashes_here(sys.argv[2])))
elif __name__ == "__main__" and sys.argv[1:] == ["--write"]:
    doc = json.loads(HASHES.read_text())
    doc["hashes"] = {name: channel_hashes(name) for name in SCENARIOS}
    HASHES.write_text(json.dumps(doc, indent=1, sort_keys=True) + "\n")
