"""Scenarios on which the compiled and the interpreted model are compared (test_one_model.py).

``python tests/cases.py OUT.npz`` simulates them all in a fresh process, with whatever
compilation ``FORMATION_LAB_JIT`` selects there, and saves every logged array.
"""

import sys

import numpy as np

from formation_lib import DetectionParams, Formation, SensorParams, scenarios, simulate

THREE = Formation(D=(0.325, 0.325, 0.325), phi_deg=(-120.0, 120.0, 180.0))
NOISY = SensorParams(noise_std=0.003, outlier_prob=0.02)


def random_poses(seed, n):
    """Followers anywhere 0.3-0.9 m behind the leader and within 0.6 m across, headings within
    0.5 rad, and initial guesses within a few cm."""
    rng = np.random.default_rng(seed)
    poses = np.column_stack(
        [rng.uniform(-0.9, -0.3, n), rng.uniform(-0.6, 0.6, n), rng.uniform(-0.5, 0.5, n)]
    )
    guess = rng.normal(0.0, 0.02, (n, 2))
    return tuple(map(tuple, poses)), tuple(map(tuple, guess))


CASES = {
    "exact": scenarios.paper("exact"),
    "separate": scenarios.paper("separate"),
    "cooperative": scenarios.paper("cooperative"),
    "current memory": scenarios.paper(
        "cooperative", duration=10.0, detection=DetectionParams(memory="current")
    ),
    "noise, cooperative": scenarios.paper("cooperative", duration=10.0, sensors=NOISY, seed=3),
    "noise, separate": scenarios.paper("separate", duration=10.0, sensors=NOISY, seed=4),
    "N=3, cooperative": scenarios.paper("cooperative", duration=12.0, formation=THREE),
    "N=3, separate": scenarios.paper("separate", duration=12.0, formation=THREE),
}
for _method in ("mvee", "pca", "circle", "consensus"):
    CASES[f"{_method}, cooperative"] = scenarios.paper(
        "cooperative", duration=3.0, sensors=NOISY, seed=5, detection=DetectionParams(method=_method)
    )
# The tracker, both hypotheses, with few particles (interpreted, a particle a beam is slow)
for _tracker, _mode in (("square", "cooperative"), ("disc", "separate")):
    CASES[f"{_tracker} tracker, {_mode}"] = scenarios.paper(
        _mode, duration=3.0, sensors=NOISY, seed=6, detection=DetectionParams(tracker=_tracker, particles=16)
    )
# Random starts: the first ten seeds, whatever their conditioning (test_one_model.py bounds the
# agreement of each by its own response to a 1e-15 m shift of the world).
for _seed in range(10):
    _poses, _guess = random_poses(_seed, 2)
    CASES[f"random start {_seed}"] = scenarios.paper(
        "cooperative", duration=10.0, initial_poses=_poses, initial_guess=_guess, seed=_seed
    )


def dump(path):
    """Simulate every case and save its logged arrays as ``CASE/FIELD`` in ``path`` (.npz)."""
    arrays = {}
    for name, sc in CASES.items():
        result = simulate(sc, warn=False)
        arrays.update({f"{name}/{field}": value for field, value in result.log._asdict().items()})
    np.savez(path, **arrays)


if __name__ == "__main__":
    dump(sys.argv[1])
