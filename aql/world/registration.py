"""``aql/FailGrid-v0`` in Gymnasium's registry, without importing Gymnasium or numba to put it there.

The registration is an entry-point string (:data:`ENTRY_POINT`): Gymnasium
imports :mod:`aql.world.gym_env`, and through it numba, only when
``gymnasium.make("aql/FailGrid-v0")`` builds an environment. ``import aql``
calls :func:`register_when_gymnasium_loads`, which registers at once if
Gymnasium is already imported, and otherwise the moment it is: so the id
works whichever of the two a program imports first, under ``python -m
mypkg.train`` as under ``python train.py``, and ``gymnasium.make(
"aql:aql/FailGrid-v0")`` (which imports aql) works from a program that never
imported aql. Gymnasium 1.x reads no plugin entry points from package
metadata (0.26's ``load_plugin_envs`` is gone), so importing aql is what
registers it. A program that imports neither pays nothing.
"""

from __future__ import annotations

import importlib.util
import sys
import warnings

ENV_ID = "aql/FailGrid-v0"
ENTRY_POINT = "aql.world.gym_env:FailGridEnv"
# The step limit of gymnasium.make's TimeLimit: the protocol's training limit, Config.max_steps
# (METHOD.md #9, 100,000 steps, which truncate without blame), so that a made env ends a training
# episode where aql's own learners do (tests/test_gym.py checks the two agree; not imported from
# aql.config, to keep registering light). Pass max_episode_steps=1000 for the paper's cap on a
# greedy run (Config.greedy_cap), -1 for none. aql's own learners do not go through it:
# aql.learners.env_loop.run_env steps the unwrapped environment, bounded by Config.max_steps and
# Config.greedy_cap.
MAX_EPISODE_STEPS = 100_000


def register() -> None:
    """Register ``aql/FailGrid-v0`` with Gymnasium (importing it); a second call does nothing."""
    import gymnasium

    if ENV_ID in gymnasium.registry:
        return
    gymnasium.register(id=ENV_ID, entry_point=ENTRY_POINT, max_episode_steps=MAX_EPISODE_STEPS)


def register_when_gymnasium_loads() -> None:
    """Register now if Gymnasium is imported; else as soon as it is (nothing if it never is)."""
    loaded = sys.modules.get("gymnasium")
    if loaded is not None and hasattr(loaded, "registry"):
        _register_quietly()
    elif not any(isinstance(finder, _GymnasiumWatcher) for finder in sys.meta_path):
        sys.meta_path.insert(0, _GymnasiumWatcher())


def _register_quietly() -> None:
    """:func:`register`, turning any failure into one warning: importing Gymnasium must not fail
    because of aql."""
    try:
        register()
    except Exception as error:  # noqa: BLE001 (an incompatible Gymnasium, say)
        warnings.warn(f"aql: could not register {ENV_ID} with Gymnasium ({error})", stacklevel=2)


class _GymnasiumWatcher:  # a meta path finder (not importlib.abc's: it imports 20 ms of modules)
    """A finder that finds nothing itself: when ``gymnasium`` is looked for, it asks the usual
    finders and wraps their loader so that :func:`register` runs right after the module has
    loaded. It leaves ``sys.meta_path`` when Gymnasium has loaded (a mere ``find_spec`` check,
    which loads nothing, leaves it in place)."""

    def __init__(self):
        self.finding = False

    def find_spec(self, name, path=None, target=None):
        if name != "gymnasium" or self.finding:
            return None
        self.finding = True
        try:
            spec = importlib.util.find_spec(name)
        finally:
            self.finding = False
        if spec is not None and spec.loader is not None:
            spec.loader = _RegisteringLoader(spec.loader)
        return spec


class _RegisteringLoader:
    """The real loader, then :func:`register`; the module keeps the real loader afterwards."""

    def __init__(self, loader):
        self.loader = loader

    def __getattr__(self, name):  # anything else a caller asks of a loader: the real one's
        return getattr(self.loader, name)

    def create_module(self, spec):
        return self.loader.create_module(spec)

    def exec_module(self, module):
        try:
            self.loader.exec_module(module)
        finally:
            module.__loader__ = self.loader
            if module.__spec__ is not None:
                module.__spec__.loader = self.loader
        sys.meta_path[:] = [f for f in sys.meta_path if not isinstance(f, _GymnasiumWatcher)]
        _register_quietly()
