"""The grid world as a Gymnasium environment: ``aql/FailGrid-v0``.

After ``import aql`` (which registers the id, :mod:`aql.world.registration`)::

    env = gymnasium.make("aql/FailGrid-v0")                      # the reconstruction of Fig. 3
    env = gymnasium.make("aql/FailGrid-v0", map_file="my.txt", slip=0.1,
                         slip_model="perpendicular", render_mode="ansi")
    env = gymnasium.make("aql/FailGrid-v0", fail_ends_episode=False,     # METHOD.md #3, #24
                         fail_returns_to_start=True)                     # CliffWalking's cliff

``gymnasium.make("aql:aql/FailGrid-v0")`` imports aql first, for a program that has not.
The environment is the same world the learners run on: its transitions are
:func:`aql.world.transitions.build_world` of the map with the slip, and its
slips go through the learners' own :func:`aql.world.transitions.step`.
"""

from __future__ import annotations

from io import StringIO

import gymnasium
import numpy as np
from gymnasium import spaces
from gymnasium.error import ResetNeeded

from .grid import ACTION_NAMES, N_ACTIONS, REWARD_FAIL, load_map
# the id, its entry point and the TimeLimit gymnasium.make adds (MAX_EPISODE_STEPS, the protocol's
# 100,000-step training limit, Config.max_steps) live in .registration, so that registering
# imports neither this module nor numba
from .registration import ENTRY_POINT, ENV_ID, MAX_EPISODE_STEPS, register  # noqa: F401
from .transitions import INTO_FAIL, INTO_GOAL, build_world, check_slip, step

RENDER_MODES = ("human", "ansi", "rgb_array")  # toy_text's three
AGENT_MARK = "A"


class FailGridEnv(gymnasium.Env):
    """A map of :mod:`aql.world.grid` (default: the reconstruction of Fig. 3) as a Gymnasium env.

    Observations are 0-based state indices, ``Discrete(n_states)``: the paper's
    state number is ``obs + 1`` (state 1 the bottom-left cell, left to right,
    rows upward). Actions are ``Discrete(4)``: 0 East, 1 West, 2 South, 3 North,
    the paper's actions 1..4.

    Episodes start at S. Entering a goal G gives +100 and ends the episode (``terminated``);
    entering a fail cell F gives -100. What a failure does is the reading the env is made with:

    - ``fail_ends_episode=True`` (the default, METHOD.md #3's default reading, FrozenLake's hole):
      it ends the episode (``terminated``);
    - ``fail_ends_episode=False`` (#3's alternative): the episode goes on, from the fail cell
      entered (#24's default) or, with ``fail_returns_to_start=True``, from S (#24's alternative,
      CliffWalking's cliff): the observation is then S, the reward -100.

    Run the learners with the same readings (``Config(fail_ends_episode=...)``; with
    :func:`aql.learners.env_loop.run_env` leave ``Config.fail_returns_to_start`` False, as the env
    moves the agent itself). ``fail_returns_to_start=True`` with ``fail_ends_episode=True`` is
    refused (a failure that ends the episode sends the agent nowhere), as is a value not a bool.
    Every other move gives 0.

    The environment never sets ``truncated`` itself; ``gymnasium.make`` adds a ``TimeLimit`` of
    ``max_episode_steps`` steps, which does: by default :data:`MAX_EPISODE_STEPS`, 100,000, the
    protocol's training limit (``Config.max_steps``, METHOD.md #9), which truncates without blame,
    so that a made env ends an episode where aql's own learners do. Set another with
    ``gymnasium.make("aql/FailGrid-v0", max_episode_steps=1000)`` (the paper's cap on a greedy
    run, ``Config.greedy_cap``), or ``max_episode_steps=-1`` for no TimeLimit at all.

    ``render_mode="ansi"`` gives the map as text with the agent marked ``A``;
    ``render_mode="rgb_array"`` an image, ``(rows * 16, columns * 16, 3)`` ``uint8``, top row
    first (free cells light grey, S green, G gold, F red, the agent a dark blue square), which
    Gymnasium's ``RecordVideo`` and ``HumanRendering`` wrappers take. ``render_mode="human"``
    shows that image in a matplotlib window, redrawn by ``reset`` and every ``step`` at
    ``metadata["render_fps"]`` (4) frames a second, as toy_text does with pygame (aql adds no
    pygame); ``render()`` then returns None, and ``close()`` closes the window. matplotlib is
    imported only then. On a backend that cannot show a window (Agg, as on a headless machine)
    the image is drawn but not shown, without a pause, and Gymnasium's logger says so once.

    ``reset`` returns the state and ``{"prob": 1.0, "action_mask": ...}``, and ``step`` the
    outcome's probability and the mask in ``info``, the keys and types of toy_text's Taxi.

    A move off the grid is not an action of that state (the paper's edge states
    have 2 or 3 actions): ``info["action_mask"]`` (``np.int8``, 1 for a valid
    move) masks it, so ``env.action_space.sample(info["action_mask"])`` draws
    only valid moves. Stepping a masked move anyway is a no-op, as toy_text's
    environments do at their edges: the agent stays, reward 0, not terminated.

    With ``slip > 0`` a move slips by ``slip_model`` (see
    :mod:`aql.world.transitions`), drawn from ``self.np_random`` (seeded by
    ``reset(seed=...)``). ``P[s][a]`` is the toy_text-style table
    ``[(probability, next state, reward, terminated), ...]`` of the same world,
    outcomes in the world's order (the intended move first), for the env's readings. The rows of
    goal cells (and of fail cells, when a failure ends the episode) are the world's too; they are
    never used, as an episode ends on entering such a cell, and stepping after that raises
    ``ResetNeeded``. With ``fail_ends_episode=False`` the agent moves on from a fail cell by its
    row, as aql's learners do.
    """

    metadata = {"render_modes": list(RENDER_MODES), "render_fps": 4}

    def __init__(self, map_file=None, slip: float = 0.0, slip_model: str = "uniform",
                 render_mode: str | None = None, *, fail_ends_episode: bool = True,
                 fail_returns_to_start: bool = False):
        check_slip(slip, slip_model)
        if render_mode is not None and render_mode not in RENDER_MODES:
            raise ValueError("render_mode must be None, 'human', 'ansi' or 'rgb_array', "
                             f"got {render_mode!r}")
        check_readings(fail_ends_episode, fail_returns_to_start)
        self.grid = load_map(map_file)
        self.world = build_world(self.grid, slip, slip_model)
        self.slip = float(slip)
        self.slip_model = slip_model
        self.fail_ends_episode = fail_ends_episode
        self.fail_returns_to_start = fail_returns_to_start
        self.render_mode = render_mode
        self.window = None  # render_mode="human": the matplotlib figure and its image
        n_states = self.grid.n_states
        self.observation_space = spaces.Discrete(n_states)
        self.action_space = spaces.Discrete(N_ACTIONS)
        self.P = transition_table(self.world, fail_ends_episode, fail_returns_to_start)
        self.initial_state_distrib = np.zeros(n_states)  # toy_text's name: all mass on S
        self.initial_state_distrib[self.world.start] = 1.0
        self.s: int | None = None  # the agent's state; None until the first reset
        self.lastaction: int | None = None
        self.ended = False

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        """Put the agent on S; ``seed`` reseeds ``self.np_random`` (the slips); no options."""
        super().reset(seed=seed)
        self.s = int(self.world.start)
        self.lastaction = None
        self.ended = False
        if self.render_mode == "human":
            self.render()
        return self.s, {"prob": 1.0, "action_mask": self.action_mask(self.s)}

    def step(self, action):
        """One move: ``(obs, reward, terminated, truncated=False, info)``."""
        if self.s is None:
            raise ResetNeeded("call reset() before step()")
        if self.ended:
            raise ResetNeeded("the episode has ended (terminated): call reset() before step()")
        if isinstance(action, (bool, np.bool_)) or not self.action_space.contains(action):
            raise ValueError(
                f"action must be 0..3 (0 East, 1 West, 2 South, 3 North), got {action!r}")
        a = int(action)
        world = self.world
        state = self.s
        k = step(world.n_outcomes, world.cum_prob, state, a, self.np_random)
        kind = world.kind[state, a, k]
        self.s = int(world.next_state[state, a, k])
        if kind == INTO_FAIL and self.fail_returns_to_start:
            self.s = int(world.start)  # METHOD.md #24's alternative: on from S
        self.lastaction = a
        self.ended = bool(kind == INTO_GOAL or (kind == INTO_FAIL and self.fail_ends_episode))
        info = {"prob": outcome_probability(world, state, a, k),
                "action_mask": self.action_mask(self.s)}
        if self.render_mode == "human":
            self.render()
        # truncated is False: the step limit is TimeLimit's, added by gymnasium.make
        return self.s, float(world.reward[state, a, k]), self.ended, False, info

    def action_mask(self, state: int) -> np.ndarray:
        """``np.int8`` per action: 1 where the move stays on the grid (a fresh array each call)."""
        return self.world.valid[state].astype(np.int8)

    def is_failure(self, state, action, next_state, reward, terminated) -> bool:
        """This env's failure rule, for :mod:`aql.world.external` and :mod:`aql.learners.env_loop`.

        A transition is a failure when it moves into a fail cell, as
        :func:`aql.world.transitions.build_world` classifies it; with ``fail_returns_to_start``,
        whose failures land on S, when its reward is a fail cell's (-100, and no other move's).
        """
        if self.fail_returns_to_start:
            return bool(reward == REWARD_FAIL)
        return bool(next_state != state and self.world.is_fail[next_state])

    def render(self):
        """The map, top row first, with the agent: text (``render_mode="ansi"``, the agent marked
        ``A``), an RGB image (``render_mode="rgb_array"``, :meth:`frame`), or that image in a
        window (``render_mode="human"``, returning None)."""
        if self.render_mode is None:
            gymnasium.logger.warn("render() without a render mode; make the env with "
                                  "render_mode='human', 'ansi' or 'rgb_array'")
            return None
        if self.s is None:
            raise ResetNeeded("call reset() before render()")
        if self.render_mode == "rgb_array":
            return self.frame()
        if self.render_mode == "human":
            self.show(self.frame())
            return None
        return render_text(self.grid, self.s, self.lastaction)

    def show(self, image: np.ndarray) -> None:
        """``render_mode="human"``: draw ``image`` in this env's matplotlib window (made on first
        use), then wait ``1 / render_fps`` s if the backend can show it."""
        import matplotlib.pyplot as plt  # only here: import aql and the other modes need none

        if self.window is None or not plt.fignum_exists(self.window[0].number):
            figure = plt.figure(f"{ENV_ID} ({self.grid.source})", clear=True)
            axes = figure.add_axes((0, 0, 1, 1))
            axes.set_axis_off()
            self.window = (figure, axes.imshow(image, interpolation="nearest"))
            # matplotlib's own rule: a backend without windows (Agg) is warned about only where a
            # display could show one, so check_env and a headless machine stay quiet
            figure.show()
        figure, shown = self.window
        shown.set_data(image)
        if interactive(figure):
            figure.canvas.draw_idle()
            figure.canvas.start_event_loop(1 / self.metadata["render_fps"])
        else:
            figure.canvas.draw()

    def close(self):
        """Close the ``render_mode="human"`` window, if open."""
        if self.window is not None:
            import matplotlib.pyplot as plt

            plt.close(self.window[0])
            self.window = None

    CELL_PIXELS = 16
    COLOURS = {".": (235, 235, 235), "S": (120, 200, 120), "G": (240, 200, 60), "F": (200, 60, 60)}
    AGENT_COLOUR = (30, 50, 140)
    LINE_COLOUR = (160, 160, 160)

    def frame(self) -> np.ndarray:
        """The map as an RGB image, ``uint8`` of shape ``(rows * 16, columns * 16, 3)``, top row
        first: one square per cell in its kind's colour, grid lines grey, the agent a dark blue
        square in the middle of its cell."""
        size = self.CELL_PIXELS
        cells = self.grid.cells[::-1]  # the file's order: top row first
        rows, columns = cells.shape
        colours = np.array([self.COLOURS[kind] for kind in cells.ravel()], dtype=np.uint8)
        image = np.repeat(np.repeat(colours.reshape(rows, columns, 3), size, axis=0), size, axis=1)
        image[::size, :] = self.LINE_COLOUR
        image[:, ::size] = self.LINE_COLOUR
        row, column = self.grid.cell_of(self.s)
        top, left = (rows - 1 - row) * size, column * size
        image[top + size // 4: top + size - size // 4, left + size // 4: left + size - size // 4] = \
            self.AGENT_COLOUR
        return image


def outcome_probability(world, state: int, action: int, k: int) -> float:
    """The probability of outcome ``k`` of ``action`` in ``state``, from ``cum_prob``."""
    below = world.cum_prob[state, action, k - 1] if k > 0 else 0.0
    return float(world.cum_prob[state, action, k] - below)


def check_readings(fail_ends_episode, fail_returns_to_start) -> None:
    """ValueError unless both are bools and ``fail_returns_to_start`` comes with a failure that
    does not end the episode (METHOD.md #3, #24)."""
    for name, value in (("fail_ends_episode", fail_ends_episode),
                        ("fail_returns_to_start", fail_returns_to_start)):
        if not isinstance(value, (bool, np.bool_)):
            raise ValueError(f"{name} must be True or False, got {value!r}")
    if fail_returns_to_start and fail_ends_episode:
        raise ValueError("fail_returns_to_start=True needs fail_ends_episode=False: a failure that "
                         "ends the episode sends the agent nowhere (METHOD.md #3, #24)")


def interactive(figure) -> bool:
    """Whether the figure's canvas can show a window (not Agg, PDF, ..., nor Jupyter's inline)."""
    return type(figure.canvas).required_interactive_framework is not None


def transition_table(world, fail_ends_episode: bool = True, fail_returns_to_start: bool = False
                     ) -> dict[int, dict[int, list[tuple[float, int, float, bool]]]]:
    """toy_text's ``P[s][a] = [(probability, next state, reward, terminated), ...]`` of a World.

    One entry per outcome of (s, a), in the world's order; ``terminated`` for an outcome into a
    goal, and into a fail state if ``fail_ends_episode``; with ``fail_returns_to_start`` an
    outcome into a fail state leads to S. A masked move is ``[(1.0, s, 0.0, False)]``.
    """
    check_readings(fail_ends_episode, fail_returns_to_start)
    n_states, n_actions = world.valid.shape
    ending = (INTO_GOAL, INTO_FAIL) if fail_ends_episode else (INTO_GOAL,)
    table = {}
    for s in range(n_states):
        table[s] = {}
        for a in range(n_actions):
            table[s][a] = [
                (outcome_probability(world, s, a, k),
                 int(world.start if fail_returns_to_start and world.kind[s, a, k] == INTO_FAIL
                     else world.next_state[s, a, k]),
                 float(world.reward[s, a, k]), bool(world.kind[s, a, k] in ending))
                for k in range(world.n_outcomes[s, a])
            ]
    return table


def render_text(grid, state: int, last_action: int | None) -> str:
    """The map as in its file, top row first, ``A`` on the agent's cell; above, the last move."""
    cells = grid.cells.copy()
    cells[grid.cell_of(state)] = AGENT_MARK
    out = StringIO()
    if last_action is not None:
        out.write(f"  ({ACTION_NAMES[last_action]})\n")
    for row in cells[::-1]:
        out.write("".join(row) + "\n")
    return out.getvalue()

