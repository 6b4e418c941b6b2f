"""Every parameter of a run, declared once: the paper's values and our readings of its open questions.

:class:`Config` holds the hyperparameters of Section IV (defaults are the
paper's values) and one named option per open question of METHOD.md
(defaults are the readings stated there). Each field's metadata carries its
help text and the METHOD.md question it answers; the command line and the
notebooks read them from here.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field
from typing import NamedTuple

from . import paper


ALGORITHMS = {"ql": "Q-learning", "aql": "accelerated Q-learning"}  # Table I, Table II
DEFAULT_ROOT_SEED = 2008
PAPER_TRACKED_PAIRS = paper.TRACKED_PAIRS  # Fig. 5's pairs, paper numbering
# METHOD.md #12: "reached the goal after episode N" (aql.learners.convergence.convergence_episode)
CONVERGENCE_RULES = ("stable", "first_goal")


# Every integer parameter reaches the compiled loop as a 64-bit integer (Settings).
INT64_LIMIT = 2**63


class ConfigError(ValueError):
    """A parameter with a wrong type or out of range; the message names it."""


BOTH, ACCELERATED_ONLY = ("ql", "aql"), ("aql",)


def _param(default, help, question=None, choices=None, algorithms=BOTH):
    """A field with its help text, the METHOD.md question it answers, its allowed values, and
    the algorithms it can change (Q-learning never blames a pair, so pF, QF and the options
    that shape them cannot change its runs)."""
    return field(default=default, metadata={"help": help, "question": question,
                                            "choices": choices, "algorithms": algorithms})


@dataclass(frozen=True)
class Config:
    """The paper's protocol and our readings of what it leaves open."""

    # --- the paper's hyperparameters (Section IV) ---
    episodes: int = _param(paper.EPISODES, "training episodes, a greedy run after each")
    alpha: float = _param(paper.ALPHA, "learning rate alpha of eq. (1)")
    gamma: float = _param(paper.GAMMA, "discount rate gamma of eq. (1)")
    tau_max: float = _param(paper.TAU_MAX, "tau_max of eq. (6), for both algorithms", 18)
    tau_min: float = _param(paper.TAU_MIN, "the floor of tau in eq. (6), for both algorithms", 18)
    c: int = _param(paper.C, "the constant c of eq. (4)", algorithms=ACCELERATED_ONLY)
    p_min: float = _param(paper.P_MIN, "pmin of eq. (5), in (0, 1)", algorithms=ACCELERATED_ONLY)
    p_max: float = _param(paper.P_MAX, "pmax of eq. (5), in (0, 1), above pmin",
                          algorithms=ACCELERATED_ONLY)
    greedy_cap: int = _param(paper.GREEDY_CAP, "a greedy run is stopped and recorded at this many actions", 11)

    # --- open questions (METHOD.md), defaults as stated there ---
    fail_ends_episode: bool = _param(
        True, "a fail state ends the episode (False: the agent stays in it and goes on)", 3
    )
    fail_resets_trace: bool = _param(
        True, "when a failure does not end the episode, the trace m of (4) starts again at it "
        "(False: m counts from the episode's start)", 23, algorithms=ACCELERATED_ONLY,
    )
    fail_returns_to_start: bool = _param(
        False, "when a failure does not end the episode, the agent goes on from S (CliffWalking's "
        "convention) instead of from the fail cell it entered", 24,
    )
    q_normal_on_fail: bool = _param(
        False, "accelerated: also update QN by (1) on the move into a fail state", 4,
        algorithms=ACCELERATED_ONLY,
    )
    q_fail_tau: str = _param(
        "current", "tau in (2): 'current' (QF follows tau) or 'frozen' (tau at the failure)", 5,
        ("current", "frozen"), algorithms=ACCELERATED_ONLY,
    )
    reblame: str = _param(
        "replace", "a pair blamed again: 'replace', 'max', or 'noisy_or' = 1-(1-p_old)(1-p_new)", 6,
        ("replace", "max", "noisy_or"), algorithms=ACCELERATED_ONLY,
    )
    p_fail_decay: float = _param(
        1.0, "pF is multiplied by this after every episode (1 = never fades), in (0, 1]", 7,
        algorithms=ACCELERATED_ONLY,
    )
    blamed_pairs: str = _param(
        "l+1", "(5) over 'l+1' pairs (m-l..m, reaching pmin) or 'l' pairs (m-l+1..m)", 8,
        ("l+1", "l"), algorithms=ACCELERATED_ONLY,
    )
    max_steps: int = _param(
        100_000, "training steps after which an episode is truncated", 9
    )
    max_steps_is_failure: bool = _param(
        False, "an episode reaching max_steps ends as a failure (accelerated: blamed by (4)-(5))", 9
    )
    greedy_values: str = _param(
        "total", "greedy run follows argmax of 'total' QT (current tau) or 'normal' QN", 10,
        ("total", "normal"), algorithms=ACCELERATED_ONLY,
    )
    greedy_ties: str = _param(
        "lowest", "greedy ties go to the 'lowest' action number or a 'random' one", 10,
        ("lowest", "random"),
    )
    greedy_on_fail: str = _param(
        "cap", "a greedy run entering a fail state is recorded as the cap ('cap') "
        "or restarts from S and keeps counting ('restart'; with lowest ties it retraces "
        "its path, so the same as 'cap')", 11,
        ("cap", "restart"),
    )
    first_k: int = _param(1, "the episode count k of (6) in the first episode (1 or 0)", 14)
    q_init: float = _param(0.0, "initial QN of every pair (pF starts at 0)", 15)
    bootstrap_valid_only: bool = _param(
        True, "max_a' in (1) runs over the actions valid in s' (False: all four)", 16
    )

    # --- beyond the paper: a nondeterministic world (its further work) ---
    slip: float = _param(
        0.0, "probability that a move slips (0: the paper's deterministic world), in [0, 1)", 19
    )
    slip_model: str = _param(
        "uniform", "how a move slips: 'uniform' (another valid move) or 'perpendicular' "
        "(FrozenLake's: each perpendicular move with slip/2; off the grid: stays put)", 19,
        ("uniform", "perpendicular"),
    )
    greedy_rollouts: int = _param(
        1, "greedy runs after each episode; their share reaching a goal and mean length are "
        "recorded (more than 1 only tells something in a stochastic world or with random ties)",
        20,
    )

    def __post_init__(self):
        for f in dataclasses.fields(self):
            value = getattr(self, f.name)
            expected = {"int": int, "float": float, "bool": bool, "str": str}[f.type]
            if expected is float and isinstance(value, int) and not isinstance(value, bool):
                value = float(value)
                object.__setattr__(self, f.name, value)
            if not isinstance(value, expected) or (expected is int and isinstance(value, bool)):
                raise ConfigError(
                    f"{f.name} must be {f.type}, got {value!r} ({type(value).__name__})"
                )
            if expected is int and not -INT64_LIMIT <= value < INT64_LIMIT:
                raise ConfigError(f"{f.name} must be a 64-bit integer (below 2**63 in size), "
                                  f"got {value}")
            if expected is float and not math.isfinite(value):
                raise ConfigError(f"{f.name} must be a finite number, got {value!r}")
            choices = f.metadata["choices"]
            if choices is not None and value not in choices:
                raise ConfigError(f"{f.name} must be one of {', '.join(choices)}; got {value!r}")
        self._check_ranges()

    def _check_ranges(self):
        def need(ok, message):
            if not ok:
                raise ConfigError(message)

        need(self.episodes >= 1, f"episodes must be >= 1, got {self.episodes}")
        need(0.0 < self.alpha <= 1.0, f"alpha must be in (0, 1], got {self.alpha}")
        need(0.0 <= self.gamma <= 1.0, f"gamma must be in [0, 1], got {self.gamma}")
        need(self.tau_min > 0.0, f"tau_min must be > 0, got {self.tau_min}")
        need(self.tau_max >= self.tau_min,
             f"tau_max must be >= tau_min ({self.tau_min}), got {self.tau_max}")
        need(self.c >= 1, f"c must be >= 1, got {self.c}")
        need(2 * self.c + 1 < INT64_LIMIT,  # the trace of the last 2c + 1 pairs (eq. 4)
             f"c must be below 2**62 (the trace keeps 2c + 1 pairs), got {self.c}")
        need(0.0 < self.p_min < 1.0, f"p_min must be in (0, 1), got {self.p_min}")
        need(0.0 < self.p_max < 1.0, f"p_max must be in (0, 1), got {self.p_max}")
        need(self.p_min < self.p_max,
             f"p_min must be below p_max, got p_min={self.p_min} >= p_max={self.p_max}")
        need(self.greedy_cap >= 1, f"greedy_cap must be >= 1, got {self.greedy_cap}")
        need(0.0 < self.p_fail_decay <= 1.0,
             f"p_fail_decay must be in (0, 1], got {self.p_fail_decay}")
        need(self.max_steps >= 1, f"max_steps must be >= 1, got {self.max_steps}")
        need(self.first_k in (0, 1), f"first_k must be 0 or 1, got {self.first_k}")
        need(0.0 <= self.slip < 1.0, f"slip must be a probability in [0, 1), got {self.slip}")
        need(self.greedy_rollouts >= 1,
             f"greedy_rollouts must be >= 1, got {self.greedy_rollouts}")
        need(self.episodes * self.greedy_rollouts < INT64_LIMIT,  # greedy runs are numbered
             f"episodes x greedy_rollouts must be below 2**63, got {self.episodes} x "
             f"{self.greedy_rollouts}")

    def replace(self, **changes) -> "Config":
        unknown = sorted(set(changes) - set(self.names()))
        if unknown:
            raise ConfigError(
                f"unknown parameter {', '.join(unknown)}; known: {', '.join(self.names())}"
            )
        return dataclasses.replace(self, **changes)

    def canonical(self, algorithm: str) -> "Config":
        """This config with every option that cannot change ``algorithm``'s runs at its default.

        Two configs with the same canonical form give the same records (tested), so
        a sweep computes such runs once. Besides the accelerated-only options, the
        slip model of a world that does not slip is moot.
        """
        defaults = Config()
        changes = {f.name: getattr(defaults, f.name) for f in dataclasses.fields(self)
                   if algorithm not in f.metadata["algorithms"]}
        if self.slip == 0.0:
            changes["slip_model"] = defaults.slip_model
        if self.fail_ends_episode:  # what happens after a failure that ends nothing is moot
            changes["fail_resets_trace"] = defaults.fail_resets_trace
            changes["fail_returns_to_start"] = defaults.fail_returns_to_start
        return dataclasses.replace(self, **changes)

    @classmethod
    def algorithms_of(cls, name: str) -> tuple[str, ...]:
        """The algorithms whose runs the option ``name`` can change."""
        return next(f.metadata["algorithms"] for f in dataclasses.fields(cls) if f.name == name)

    @classmethod
    def names(cls) -> list[str]:
        return [f.name for f in dataclasses.fields(cls)]

    @classmethod
    def describe(cls) -> list[tuple[str, str, object, str, int | None]]:
        """(name, type, default, help, METHOD.md question) of every field."""
        return [
            (f.name, f.type, f.default, f.metadata["help"], f.metadata["question"])
            for f in dataclasses.fields(cls)
        ]

    @classmethod
    def parse_value(cls, name: str, text: str):
        """Turn the text of a command-line ``NAME=VALUE`` into the field's type."""
        types = {f.name: f.type for f in dataclasses.fields(cls)}
        if name not in types:
            raise ConfigError(f"unknown option {name!r}; known: {', '.join(cls.names())}")
        kind = types[name]
        try:
            if kind == "bool":
                lowered = text.strip().lower()
                if lowered in ("true", "1", "yes"):
                    return True
                if lowered in ("false", "0", "no"):
                    return False
                raise ValueError
            return {"int": int, "float": float, "str": str}[kind](text)
        except ValueError:
            raise ConfigError(f"option {name} must be {kind}, got {text!r}") from None

    def settings(self, accelerated: bool) -> "Settings":
        """The flat tuple of numbers the compiled loop reads."""
        return Settings(
            accelerated=bool(accelerated),
            episodes=self.episodes,
            alpha=self.alpha,
            gamma=self.gamma,
            tau_max=self.tau_max,
            tau_min=self.tau_min,
            first_k=self.first_k,
            c=self.c,
            p_min=self.p_min,
            p_max=self.p_max,
            q_init=self.q_init,
            fail_ends_episode=self.fail_ends_episode,
            fail_resets_trace=self.fail_resets_trace,
            fail_returns_to_start=self.fail_returns_to_start,
            q_normal_on_fail=self.q_normal_on_fail,
            q_fail_frozen=self.q_fail_tau == "frozen",
            reblame=("replace", "max", "noisy_or").index(self.reblame),
            p_fail_decay=self.p_fail_decay,
            blame_l_pairs=self.blamed_pairs == "l",
            max_steps=self.max_steps,
            max_steps_is_failure=self.max_steps_is_failure,
            greedy_on_normal=self.greedy_values == "normal",
            greedy_random_ties=self.greedy_ties == "random",
            greedy_restart=self.greedy_on_fail == "restart",
            greedy_cap=self.greedy_cap,
            bootstrap_valid_only=self.bootstrap_valid_only,
            greedy_rollouts=self.greedy_rollouts,
        )


REBLAME_REPLACE, REBLAME_MAX, REBLAME_NOISY_OR = 0, 1, 2


class Settings(NamedTuple):
    """:class:`Config` as plain numbers and flags, for the compiled loop."""

    accelerated: bool
    episodes: int
    alpha: float
    gamma: float
    tau_max: float
    tau_min: float
    first_k: int
    c: int
    p_min: float
    p_max: float
    q_init: float
    fail_ends_episode: bool
    fail_resets_trace: bool
    fail_returns_to_start: bool
    q_normal_on_fail: bool
    q_fail_frozen: bool
    reblame: int
    p_fail_decay: float
    blame_l_pairs: bool
    max_steps: int
    max_steps_is_failure: bool
    greedy_on_normal: bool
    greedy_random_ties: bool
    greedy_restart: bool
    greedy_cap: int
    bootstrap_valid_only: bool
    greedy_rollouts: int
