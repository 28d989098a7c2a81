"""Determinism: a long rollout gives the same bits in this process, in fresh interpreters, and
as the Rust core computes them.

The runs are those of `crates/tumble-core/tests/determinism.rs`: 20 s of the acrobot (kp 200,
kd 20) hopping and falling under a servo target that jumps between -1.2 and 1.2 rad on an
irregular schedule, on flat ground and on slopes and steps. The digest is the SHA-256 of the
little-endian bytes of the rollout's q, then qdot, then its contact flags (one byte each).

A CHANGE OF THE PINNED DIGESTS MEANS THAT THE PHYSICS' FLOATING-POINT RESULTS CHANGED. That must
be a deliberate decision recorded in the commit that updates them, and the same digests are
pinned in `determinism.rs` (GOLDEN_FLAT_ROLLOUT, GOLDEN_TERRAIN_ROLLOUT): update both together.
"""

from __future__ import annotations

import os
import subprocess
import sys

import pytest

# The code of one run, executed here and in fresh interpreters alike. `digest(terrain)` with
# terrain "flat" or "rough".
SOURCE = r'''
import hashlib
import numpy as np
import tumble

STEPS = 20_000


def schedule(steps):
    """The servo targets: 150..450 steps at one of -1.2, -1.0, .., 1.2 rad at a time, from the
    64-bit linear congruential generator of determinism.rs."""
    mask = (1 << 64) - 1
    h = 0x2545F4914F6CDD1D
    out = []
    while len(out) < steps:
        h = (h * 6364136223846793005 + 1442695040888963407) & mask
        n = 150 + (h >> 33) % 300
        level = (h >> 13) % 13 - 6
        out.extend([level * 0.2] * min(n, steps - len(out)))
    return np.array(out).reshape(-1, 1)


def terrain(name):
    if name == "flat":
        return tumble.Terrain.flat(0.0)
    pts = [(-4.0, 0.3), (-2.0, 0.0), (0.8, 0.0), (0.8, 0.12), (1.6, 0.12), (3.0, -0.25), (3.0, -0.5), (6.0, 0.1)]
    return tumble.Terrain.from_points("rough", pts)


def digest(name):
    sim = tumble.Simulator("acrobot", terrain=terrain(name), kp=200, kd=20)
    r = sim.rollout(np.array([0.0, 0.0, np.pi / 2 + 0.05, 0.0]), np.zeros(4), schedule(STEPS))
    assert r.fault is None, r.fault
    assert r.q.shape == (STEPS + 1, 4)
    h = hashlib.sha256()
    h.update(np.ascontiguousarray(r.q, dtype="<f8").tobytes())
    h.update(np.ascontiguousarray(r.qd, dtype="<f8").tobytes())
    h.update(np.ascontiguousarray(r.contact, dtype=np.uint8).tobytes())
    return h.hexdigest()
'''

# determinism.rs: GOLDEN_FLAT_ROLLOUT and GOLDEN_TERRAIN_ROLLOUT
GOLDEN = {
    "flat": "f7366fdb293122e42ab9875531b83bd98f38a4aac59ea50abd27879d4af97d93",
    "rough": "88e4bad9800adb120903f8e54937667458d2c68d00269a2cfbaf45cd90c58249",
}


def in_process(name: str) -> str:
    scope: dict = {}
    exec(compile(SOURCE, "determinism-run", "exec"), scope)
    return scope["digest"](name)


def in_fresh_interpreter(name: str) -> str:
    code = SOURCE + f"\nprint(digest({name!r}))\n"
    env = dict(os.environ)
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env, timeout=300)
    assert out.returncode == 0, out.stderr
    return out.stdout.strip()


@pytest.mark.parametrize("name", ["flat", "rough"])
def test_a_long_rollout_gives_the_same_bits_everywhere(name):
    here = in_process(name)
    first, second = in_fresh_interpreter(name), in_fresh_interpreter(name)
    assert first == second, "two fresh interpreters disagree"
    assert here == first, "this process and a fresh interpreter disagree"
    assert here == in_process(name), "a second run in this process disagrees"
    assert here == GOLDEN[name], (
        f"{name}: the digest changed, so the physics' floating-point results changed; if that is "
        "deliberate, pin the new digest here and in crates/tumble-core/tests/determinism.rs"
    )
