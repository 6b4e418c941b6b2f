"""Every claim of the paper, as data: the ledger's rows before any verdict.

One :class:`Claim` per statement a reader could check or that the paper
presents as a finding or a property, in reading order, from the abstract to
the conclusion and the surviving figure captions. Statements about prior work
or reinforcement learning in general are kept too, marked ``scope="background"``;
pure definitions, examples (the soccer goalkeeper, the falling humanoid) and
announcements of what a section will do are left out.

Quotes are the paper's words, copied from the text extracted from its PDF with
only these repairs (:data:`PDF_FIXES`, applied by :func:`normalize_paper_text`):

- line breaks and runs of spaces become one space;
- the broken ligatures ``ﬁ`` and ``ﬂ`` are written ``fi`` and ``fl``
  ("signiﬁcantly" -> "significantly", "ﬂight" -> "flight");
- words the PDF split at a line end are rejoined, with the hyphen the
  extraction dropped: "Qlearning" -> "Q-learning", "wellknown" -> "well-known",
  "stateaction" -> "state-action", "MoveTo-South" -> "Move-To-South"; and
  "experi- ... ences" -> "experiences" in Section V, where a stray piece of the
  Fig. 5 and 6 captions ("Fig. 6. (b) Arbitrary chosen states") sits in the break;
- the Greek epsilon the extraction dropped is restored in "ε-greedy" and
  "the ε value".

Everything else is left as extracted, spaces left by subscripts included
("QF ,", "pmax ,"), and "righthand" is kept as printed. The extraction put
part of Section III-B out of column order, cutting one sentence in two; its
quote joins the two pieces with ``" [...] "``, each piece verbatim.

Fields of a claim:

``kind``
    ``"quantitative"`` (it states numbers a test compares against) or ``"qualitative"``.
``scope``
    ``"result"`` (a finding of the paper's own experiment), ``"property"``
    (a property claimed of the algorithm), ``"background"`` (prior work, RL in
    general), ``"setup"`` (a fact of the experimental setup that can be checked).
``readings``
    The METHOD.md open questions (numbers of its table) the verdict depends on.
    A run of Q-learning depends on :data:`QL_RUN`, one of the accelerated
    algorithm on :data:`AQL_RUN`, what the greedy run after each episode records
    on :data:`GREEDY_RUN`, "reached the goal after episode N" on #12 and the
    "total received reward" on #13. The map (#1) enters every result.
``measure``
    One sentence: the number(s) that would test it in this repository.
``notebook``
    The notebook that shows (or will show) it, one of :data:`aql.producers.NOTEBOOKS`, or ``""``.
``testable``
    False only when nothing in a simulation can test it (the literature, real robots).
"""

from __future__ import annotations

import re
from dataclasses import dataclass, fields

import pandas as pd

from ..producers import NOTEBOOKS  # the notebooks a claim may name

KINDS = ("quantitative", "qualitative")
SCOPES = ("result", "property", "background", "setup")
# What a run's records depend on (METHOD.md question numbers).
QL_RUN = (1, 3, 9, 14, 16, 18)  # map, fail ends episode, step limit, first k, bootstrap, QL's tau
AQL_RUN = (1, 3, 4, 5, 6, 7, 8, 9, 14, 16)  # + QN on fail, tau of QF, re-blame, fading, l or l+1
GREEDY_RUN = (10, 11)  # greedy values and ties; a greedy run that fails or loops
CONVERGENCE = (12,)
REWARD = (13,)

LIGATURES = {"\ufb01": "fi", "\ufb02": "fl"}
# (as extracted, after whitespace is collapsed) -> as printed
PDF_FIXES = (
    ("Qlearning", "Q-learning"),
    ("wellknown", "well-known"),
    ("stateaction", "state-action"),
    ("MoveTo-South", "Move-To-South"),
    ("experi- Fig. 6. (b) Arbitrary chosen states ences", "experiences"),
    ("the -greedy method, the value", "the \u03b5-greedy method, the \u03b5 value"),
    ("greedy, -greedy,", "greedy, \u03b5-greedy,"),
)
QUOTE_JOINER = " [...] "


def _r(*parts: tuple[int, ...] | int) -> tuple[int, ...]:
    """The sorted union of groups of question numbers."""
    numbers: set[int] = set()
    for part in parts:
        numbers.update((part,) if isinstance(part, int) else part)
    return tuple(sorted(numbers))


BOTH_RUNS = _r(QL_RUN, AQL_RUN, GREEDY_RUN)


@dataclass(frozen=True)
class Claim:
    """One checkable statement of the paper (see the module docstring for the fields)."""

    id: str
    section: str
    quote: str
    kind: str
    scope: str
    readings: tuple[int, ...]
    measure: str
    notebook: str
    testable: bool


def _c(id, section, quote, kind, scope, readings, measure, notebook, testable=True) -> Claim:
    return Claim(id, section, quote, kind, scope, tuple(readings), measure, notebook, testable)


_NOT_HERE = "a statement about the literature: nothing in a simulation measures it"

CLAIMS: tuple[Claim, ...] = (
    # --- Abstract ---------------------------------------------------------------------------
    _c("aql-extends-ql", "Abstract",
       "It extends Q-learning, a well-known scheme in reinforcement learning.",
       "qualitative", "property", (9, 18),
       "seed-by-seed identity of the accelerated algorithm's records with Q-learning's on the "
       "reconstruction without its fail cells (same streams), under #9's default and under its "
       "alternative (a too-long episode counted as a failure)",
       "claims"),
    _c("aql-separate-fail-value", "Abstract",
       "Unlike this conventional Q-learning, the proposed algorithm keeps track of the past failure "
       "experiences as a separate fail state-action value, QF .",
       "qualitative", "property", (),
       "by construction: the accelerated loop keeps pF and QF in tables apart from QN (the "
       "line-by-line view of Table II against the code)",
       "table1_2_algorithms"),
    _c("qn-conventional-abstract", "Abstract",
       "Agent uses this value along with a goal state-action value, QN , which is calculated and "
       "updated using conventional Q-learning, to modify the exploratory behavior during learning "
       "phase.",
       "qualitative", "property", (4, 10),
       "convergence episode of the accelerated algorithm with QN updated as in Q-learning (#4 "
       "alternative) or only off fail moves, and with the greedy run over QN (QF used only while "
       "learning) or over QT (#10)",
       "readings"),
    _c("aql-verified-grid-world", "Abstract",
       "Effectiveness of the proposed accelerated Q-learning algorithm is verified in a grid world "
       "environment.",
       "qualitative", "result", _r(BOTH_RUNS, CONVERGENCE),
       "median convergence episode and share of seeds converged, accelerated against Q-learning, "
       "over 1,000 seeds on the reconstructed 20 x 20 map",
       "fig4_learning_curve"),
    _c("aql-faster-abstract", "Abstract",
       "The proposed algorithm significantly reduces a convergence speed to find out the optimal "
       "path from start state to goal state while maximizing its receiving rewards.",
       "qualitative", "result", _r(BOTH_RUNS, CONVERGENCE, REWARD),
       "bootstrap 95% CI of the difference in convergence episode (accelerated minus Q-learning) "
       "over seeds, and the share of seeds whose final greedy path is the shortest safe one (33)",
       "statistics"),
    # --- I. Introduction --------------------------------------------------------------------
    _c("rl-td-watkins", "I",
       "Reinforcement learning (RL) is one of machine learning methods, which includes the temporal "
       "difference algorithm proposed by Sutton [1] and the Q-learning proposed by Watkins [2].",
       "qualitative", "background", (), _NOT_HERE + " (an attribution)", "", False),
    _c("rl-numerous-trials", "I",
       "In the RL, there is an interaction between agent and environment where the agent has to go "
       "through numerous trials in order to find out the optimal greedy action.",
       "qualitative", "background", _r(QL_RUN, GREEDY_RUN, CONVERGENCE),
       "Q-learning's convergence episode over seeds (hundreds of episodes on the 20 x 20 map)",
       "fig4_learning_curve"),
    _c("rl-applications", "I",
       "This algorithm has been extensively used in many applications such as scheduler [3], "
       "autonomous helicopter flight [4], simple 3D biped [5], and many more.",
       "qualitative", "background", (), _NOT_HERE + " (applications in the literature)", "", False),
    _c("ql-used-model-free-easy", "I",
       "Q-learning has been used in many applications because it does not require the model of "
       "environment and is easy to implement.",
       "qualitative", "background", (),
       _NOT_HERE + " (why others chose Q-learning); the model-free update is ql-model-free", "",
       False),
    _c("ql-converges-with-visits-intro", "I",
       "State-action value, a value for each action from each state, converges to the optimal value "
       "as state-action pairs are visited many times by the agent.",
       "qualitative", "background", _r(QL_RUN, 17),
       "long Q-learning runs (5,000 episodes at tau 20) on every map of the claims study: the share "
       "of pairs updated at least 100 times whose QN sits at Q* of the world (value iteration)",
       "claims"),
    _c("sa-q-learning", "I",
       "To improve the speed of learning, SA-Q-learning proposed by Guo finds out the proper balance "
       "between exploration and exploitation and learns the optimal policy [6].",
       "qualitative", "background", (),
       "would need an implementation of SA-Q-learning (Metropolis-criterion action choice) run on "
       "the same map; not planned here",
       ""),
    _c("human-feedback-ql", "I",
       "Recently, human feedback and guidance are applied to Q-learning to interact with people and "
       "to learn new things that are socially relevant to the humans [7], [8].",
       "qualitative", "background", (), _NOT_HERE + " (learning from people)", "", False),
    _c("negative-reward-lowers-choice", "I",
       "By receiving the negative rewards, agent can acquire useful knowledge from them because the "
       "probability of choosing state-action value that reaches the fail state is decreased.",
       "qualitative", "background", (3, 18),
       "Boltzmann probability of a move into a fail state before and after Q-learning's first -100 "
       "on it (its weight falls to exp(-90/tau))",
       "table1_2_algorithms"),
    _c("aql-novel-intro", "I",
       "This paper aims at proposing a novel algorithm to improve the performance of Q-learning, "
       "which employs a separate failure state-action value along with successful experiences of "
       "the agent.",
       "qualitative", "property", (),
       _NOT_HERE + " (novelty); the improvement itself is aql-faster-iv-b", "", False),
    _c("aql-only-fail-envs", "I",
       "Note that the proposed algorithm is only applicable for environment having fail state and "
       "action space.",
       "qualitative", "property", (3, 9),
       "seed-by-seed identity of both algorithms' records on the reconstruction without its "
       "fail cells: without fail states the accelerated algorithm does nothing of its own",
       "claims"),
    _c("aql-same-without-fails", "I",
       "If the notion of fail states does not exist, the proposed algorithm would be the same as "
       "conventional Q-learning.",
       "qualitative", "property", (9, 18),
       "seed-by-seed identity of both algorithms' records on the reconstruction without its "
       "fail cells, under #9's default and under its alternative (a too-long episode counted "
       "as a failure), where it breaks",
       "claims"),
    _c("fail-value-past-and-future", "I",
       "Separating fail state-action value can be considered as negative feedback, which provides "
       "information to decide whether the past action was bad and to predict future actions. Thus, "
       "keeping track of failure experiences is about both the past and future intentions for "
       "selecting action.",
       "qualitative", "property", (5, 6, 7, 8),
       "pF > 0 exactly on the pairs of the last l + 1 moves of fail episodes (the past, the "
       "Tables I-II notebook's check), and the share of later moves into a fail state whose "
       "pair already held pF > 0 (the future)",
       "claims"),
    _c("more-exploratory-intro", "I",
       "If fail states can be predicted few steps before, agent can have more exploratory behavior "
       "in state and action space compared to conventional Q-learning.",
       "qualitative", "property", _r(AQL_RUN, QL_RUN),
       "distinct state-action pairs and states taken in 500 episodes (and by episodes 100 and "
       "200), accelerated against Q-learning, median over seeds, on the reconstruction and one "
       "generated map per family, under the default readings and #4's alternative",
       "claims"),
    _c("action-uses-success-and-fail", "I",
       "Note that selected action in the proposed algorithm is based on considering both success "
       "and fail experiences.",
       "qualitative", "property", (4, 5),
       "by construction: eq. (3) over QT = QN + QF; with #4's default QN holds only what led to "
       "goals, QF only what led to fail states",
       "table1_2_algorithms"),
    _c("two-mode-separates-episodes", "I",
       "Two-mode Q-learning proposed by Park [9] separates all episodes into failure or success "
       "trial.",
       "qualitative", "background", (), _NOT_HERE + " (the design of another method)", "", False),
    _c("two-mode-psychology", "I",
       "This idea comes from both psychological and economic point of views that human beings tend "
       "to treat \u2018failure\u2019 and \u2018success\u2019 separately.",
       "qualitative", "background", (), _NOT_HERE + " (psychology and economics)", "", False),
    _c("two-mode-huge-memory", "I",
       "However, this algorithm requires huge amount of memory and higher computation cost compared "
       "to conventional Q-learning.",
       "qualitative", "background", (),
       "would need an implementation of two-mode Q-learning [9] to compare memory and time per step "
       "with Q-learning; not planned here",
       ""),
    _c("two-mode-lineage", "I",
       "Subsequently, this paper modifies two-mode Q-learning",
       "qualitative", "background", (), _NOT_HERE + " (the lineage of the method: no two-mode Q-learning here to "
       "compare the code with)", "", False),
    _c("aql-small-memory-user-set", "I",
       "the proposed algorithm requires small memory size, which can be set by user",
       "qualitative", "property", (8,),
       "the trace kept to blame a failure: a ring of 2c + 1 pairs (2c under #8's 'l'), set by c, "
       "against the 400 x 4 value tables",
       "table1_2_algorithms"),
    _c("aql-faster-intro", "I",
       "reduces convergence speed to maximize the reward that agent receives",
       "qualitative", "property", _r(BOTH_RUNS, CONVERGENCE),
       "median convergence episode, accelerated against Q-learning, over 1,000 seeds",
       "fig4_learning_curve"),
    _c("aql-convincingly-better-intro", "I",
       "Simulation result confirms that the performance of proposed algorithm is convincingly "
       "better than conventional Q-learning.",
       "qualitative", "result", _r(BOTH_RUNS, CONVERGENCE),
       "bootstrap 95% CIs of the differences in convergence episode and in the share of seeds "
       "reaching the 33-action path, accelerated minus Q-learning",
       "statistics"),
    _c("more-exploratory-organization", "I",
       "Section III proposes an algorithm for the environment having both goal and fail states to "
       "improve convergence speed and to have more exploratory state and action space than that of "
       "conventional Q-learning.",
       "qualitative", "property", _r(BOTH_RUNS, CONVERGENCE),
       "as more-exploratory-intro (distinct pairs and states taken) and aql-faster-iv-b "
       "(convergence episode)",
       "claims"),
    # --- Table I ---------------------------------------------------------------------------
    _c("episode-until-goal", "Table I",
       "Until s is a goal state",
       "qualitative", "setup", (3,),
       "convergence episodes of both algorithms when a fail state ends the episode (#3 default) and "
       "when only a goal does, as both tables' loops say",
       "readings"),
    # --- II. Preliminaries ------------------------------------------------------------------
    _c("rl-maximize-long-term", "II",
       "In reinforcement learning, the purpose of agent is to discover the optimal action in an environmental state "
       "so as to maximize a reward in long term.",
       "qualitative", "background", _r(QL_RUN, 16),
       "Q-learning's values against Q* of the world after long runs: where they sit at Q*, the greedy action is the "
       "optimal one, whose discounted return is the largest",
       "claims"),
    _c("ql-not-affected-by-policy", "II",
       "Q-learning, one of the well-known schemes in the reinforcement learning [2], is easy to "
       "implement and is not affected by a learning policy.",
       "qualitative", "background", (16, 18),
       "whether Q-learning's QN along its final greedy path sits at its fixed point 100 * "
       "0.9^k under eq. (6)'s schedule and under constant tau 1 and 200 (#18 alternatives)",
       "claims"),
    _c("ql-greedy-at-convergence", "II",
       "As the state-action value, Q, converges to the optimal value, the agent selects only action "
       "with the maximum Q value in a given state.",
       "qualitative", "background", (1, 10, 18),
       "Boltzmann probability of the greedy action at tau = 1 at each state of Q-learning's "
       "final greedy path after 500 episodes (from its QN table): the share of states where it "
       "is at least 0.99",
       "claims"),
    _c("ql-model-free", "II",
       "In Q-learning, agent has the ability to learn state-action value using selected actions in "
       "the state without the model of environment.",
       "qualitative", "background", (),
       "by construction: eq. (1)'s functions read only the reward, the next state's values and "
       "the Q value, never the transition table (their arguments)",
       "claims"),
    _c("gamma-horizon", "II",
       "As \u03b3 gets closer to 0, the agent will tend to consider only immediate reward, whereas "
       "the agent will consider future reward with greater weight as \u03b3 becomes closer to 1.",
       "qualitative", "background", (),
       "Q* at S (value iteration), 100 gamma^(n-1) for the goal a shortest path ahead, for gamma "
       "0.1, 0.5, 0.9 and 0.99, against the 100 of a goal one move ahead",
       "claims"),
    _c("exploration-tradeoff-needed", "II",
       "Since excessive exploratory action selections prevent the progress of Q-learning, the "
       "trade-off between exploration and exploitation is needed.",
       "qualitative", "background", (14, 18),
       "Q-learning's convergence episode under constant tau 200 (exploration throughout) and "
       "constant tau 1 against the decreasing schedule (6) (#18 alternatives)",
       "claims"),
    _c("epsilon-greedy-decay", "II",
       "For instance, in the \u03b5-greedy method, the \u03b5 value is decreased as the number of "
       "episode increases to be exploration in the beginning and exploitation as the learning "
       "progresses.",
       "qualitative", "background", (),
       "a description of common practice, true by definition: nothing to measure", "", False),
    _c("episode-ends-at-goal-reset", "II",
       "Note that each episode ends at a goal state, followed by a reset to a starting state.",
       "qualitative", "setup", (3,),
       "convergence episodes of both algorithms when a fail state ends the episode (#3 "
       "default) and when only a goal does; every episode starts at S (#25)",
       "readings"),
    _c("ql-off-policy", "II",
       "Unlike temporal-difference learning, actor-critic learning, and SARSA, Q-learning is "
       "off-policy learning.",
       "qualitative", "background", (),
       "Q-learning's values at the greedy policy's fixed point under several behaviour schedules and at "
       "Q* after long runs, against the fixed point Q^pi an on-policy learner (SARSA) would reach behaving "
       "by Boltzmann over Q* (policy evaluation)",
       "claims"),
    _c("ql-learned-irrespective-of-policy", "II",
       "In other words, the state-action value function of a selected action made by the agent is "
       "learned irrespective of the policy due to the presence of max operator in (1).",
       "qualitative", "background", (16, 18),
       "whether Q-learning's QN along its final greedy path sits at its fixed point under eq. "
       "(6)'s schedule and under constant tau 1 and 200 (#18 alternatives): the same values",
       "claims"),
    _c("ql-insensitive-to-exploration", "II",
       "Thus, Q-learning is insensitive to the policy of exploration.",
       "qualitative", "background", (18,),
       "Q-learning's final greedy length and QN on its final path under eq. (6)'s schedule and "
       "constant tau 1 and 200 (#18 alternatives); its convergence episode shows what the "
       "policy does change (speed)",
       "claims"),
    _c("ql-convergence-not-affected-by-exploration", "II",
       "Even though the trade-off between exploration and exploitation is needed in the Q-learning "
       "similarly as in other reinforcement learning algorithms, the convergence of Q value is not "
       "affected by the policy of exploration.",
       "qualitative", "background", (18,),
       "whether Q-learning's QN along its final path sits at its fixed point under eq. (6)'s "
       "schedule and constant tau 1 and 200: the values agree, the convergence episodes need "
       "not",
       "claims"),
    _c("ql-converges-with-visits-ii", "II",
       "Consequently, Q value of the state-action pairs will converge to the optimal value if the "
       "state and action pairs are visited many times by the agent.",
       "qualitative", "background", _r(QL_RUN, 17),
       "long Q-learning runs (5,000 episodes at tau 20) on every map of the claims study: the share "
       "of pairs updated at least 100 times whose QN sits at Q* of the world (value iteration)",
       "claims"),
    # --- III. Accelerated Q-learning having fail states ----------------------------------
    _c("ql-fail-q-decreases", "III",
       "By receiving the negative reward, the Q value of the state-action pair reaching the fail "
       "state is decreased.",
       "qualitative", "background", (3, 4),
       "QN of a move into a fail state after n updates: -100 (1 - 0.1^n) for Q-learning; for the "
       "accelerated algorithm 0 under #4's default (its QN never sees the -100)",
       "table1_2_algorithms"),
    _c("aql-modifies-exploration-iii", "III",
       "The proposed algorithm employs the failure experiences to modify the exploratory behavior "
       "of learning agent.",
       "qualitative", "property", (5,),
       "Boltzmann weight of a blamed pair relative to its QN-only weight, exp(QF/tau) = 1 - pF",
       "table1_2_algorithms"),
    # --- III-A. The main principle --------------------------------------------------------
    _c("failure-step-threshold", "III-A",
       "Failure experiences can be regarded as a situation where the number of actions that have "
       "led to a goal (termination) state is greater than the threshold number, which is initially "
       "set by the user.",
       "qualitative", "property", (9,),
       "convergence episodes with a step threshold counted as a failure and blamed (#9 "
       "alternative) against none",
       "readings"),
    _c("fail-state-is-failure", "III-A",
       "When environment has one or more fail states, a situation where the agent reaches one of these fail states "
       "is regarded as a failure experience as well.",
       "qualitative", "property", (3,),
       "every move into a fail state in real runs is blamed by eqs. (4)-(5) (the Tables I-II notebook's check)",
       "table1_2_algorithms"),
    _c("fig1-caption", "Fig. 1 caption",
       "Block diagram of accelerated Q-learning having fail states",
       "qualitative", "setup", (),
       "our Fig. 1: its blocks and the equations they draw, every name in it resolved in the code",
       "fig1_block_diagram"),
    _c("main-principle-next-episode", "III-A",
       "the main principle of proposed algorithm is that the agent increases the probability of not "
       "going into the fail state and will have a greater chance of entering into a goal state in "
       "the next episode.",
       "qualitative", "property", _r(AQL_RUN, QL_RUN),
       "share of training episodes after a failed one that reach a goal, accelerated against "
       "Q-learning, pooled over seeds, per map and reading",
       "claims"),
    _c("qn-updated-by-eq1", "III-A",
       "Normal Q value, QN , is defined as state-action value of the conventional Q-learning where "
       "QN is updated by using (1).",
       "qualitative", "property", (4,),
       "whether QN of moves into fail states ever changes in accelerated runs (never under #4's "
       "default; as in Q-learning under its alternative) and the convergence episode under each",
       "readings"),
    _c("qf-always-negative", "III-A",
       "Since failure probability has a value between 0 and 1, QF is always a negative value in (2).",
       "qualitative", "property", (5, 15),
       "min and max of QF over all pairs and episodes: below 0 on blamed pairs (down to "
       "tau ln(1 - pmax)), exactly 0 on pairs never blamed (pF starts at 0, #15)",
       "table1_2_algorithms"),
    _c("boltzmann-controls-qf", "III-A",
       "Among several action selection methods including random, greedy, \u03b5-greedy, and "
       "Boltzmann action selections, Boltzmann action selection method is used in the proposed "
       "algorithm because it can directly control negative fail Q values, QF .",
       "qualitative", "property", (5,),
       "exp(QF/tau) = 1 - pF: the Boltzmann weight of a blamed pair is scaled by 1 - pF at every "
       "tau under #5's default (a frozen tau scales it by (1 - pF)^(tau_blamed/tau))",
       "table1_2_algorithms"),
    _c("tau-high-then-low", "III-A",
       "As mentioned in (2), \u03c4 controls the amount of exploration. To increase the performance "
       "of learning, \u03c4 in (2) and (3) should start at high value in the early stage, and "
       "decrease to reduce the characteristic of exploration as the number of episode increases.",
       "qualitative", "property", (5, 14, 18),
       "convergence episodes of both algorithms with eq. (6) started at tau_max = 200 against "
       "lower starts (1, 10, 50; the same fall to 1), on every map of the claims study",
       "claims"),
    _c("ql-needs-much-experience", "III-A",
       "In Q-learning, the agent requires a lot of experience through exploration of the "
       "state-action space in order to find the optimal action selection.",
       "qualitative", "background", _r(QL_RUN, GREEDY_RUN, CONVERGENCE),
       "training steps Q-learning takes up to its convergence episode, over seeds",
       "fig4_learning_curve"),
    _c("aql-avoids-fail-as-learning-progresses", "III-A",
       "However, the agent uses the probability of failure experiences over past trials in the "
       "proposed algorithm and it has a greater chance of avoiding a fail state as the learning "
       "progresses.",
       "qualitative", "property", _r(AQL_RUN, QL_RUN),
       "share of training episodes after episode 200 ending in a fail state, accelerated "
       "against Q-learning, pooled over seeds, per map and reading",
       "claims"),
    _c("aql-q-convergence-improved", "III-A",
       "In other words, the convergence of Q value is improved by using the failure experience of "
       "agent",
       "qualitative", "property", _r(AQL_RUN, QL_RUN, 17),
       "settle episode (within 1% of 100 * 0.9^(k-1) to the end) of each tracked pair, accelerated "
       "against Q-learning, median over seeds",
       "fig5_q_values"),
    _c("more-exploratory-meaningful", "III-A",
       "the agent has more experience of the meaningful state-action space",
       "qualitative", "property", _r(AQL_RUN, QL_RUN),
       "distinct state-action pairs taken in training that do not enter a fail state, "
       "accelerated against Q-learning, median over seeds, per map and reading",
       "claims"),
    _c("qf-temporary-other-schemes", "III-A",
       "Note that the other schemes such as eligibility traces and function approximation method "
       "for generalizing the state and action space can be used in the proposed algorithm because "
       "QF is a temporary value.",
       "qualitative", "property", (5, 7),
       "would need a Q(lambda) or function-approximation variant carrying QF; not planned here",
       ""),
    # --- III-B. Discounting fail Q value --------------------------------------------------
    _c("trace-length-depends-on-environment", "III-B",
       "According to the environment, the size of state-action length that led the agent to the "
       "fail state is varied. In other words, the state-action length, l, depends on the "
       "environment",
       "qualitative", "property", (1, 3),
       "distribution of m (the pairs of a fail episode), and the share of fail episodes with l "
       "= 2c by eq. (4), over the accelerated algorithm's fail episodes on the reconstruction "
       "and one generated map per family",
       "claims"),
    _c("c-larger-for-large-state-space", "III-B",
       "As mentioned above, constant c controls the length of past state-action pairs to assign "
       "failure probability. If the state space is large, a value of c should be adjusted to high "
       "in order to" + QUOTE_JOINER + "set more failure probabilities for the past state-action "
       "pairs.",
       "qualitative", "property", (1, 8),
       "the c (1, 3, 6, 10) giving the earliest median convergence episode of the accelerated "
       "algorithm (#4) on generated maps of 10 x 10, 20 x 20 and 30 x 30",
       "claims"),
    _c("trace-length-max-2c", "III-B",
       "In (4), the maximum number of l is 2c.",
       "quantitative", "property", (),
       "the maximum of eq. (4) over m (2c = 6 at c = 3) and the largest l in real fail episodes",
       "table1_2_algorithms"),
    _c("memory-2c", "III-B",
       "Thus, the proposed algorithm requires 2c of memory, which stores the past trace of "
       "state-action selection.",
       "quantitative", "property", (8,),
       "pairs that must be kept to blame m - l .. m: 2c + 1 under #8's default (l + 1 pairs), 2c "
       "under its alternative",
       "table1_2_algorithms"),
    _c("pmin-pmax-bounds", "III-B",
       "where i is the index of action, and pmin and pmax represent the minimum and the maximum "
       "failure probability value, respectively.",
       "quantitative", "property", (6, 8),
       "min and max of the pF assigned in real fail episodes: pmin = 0.1 and pmax = 0.9 under #8's "
       "default, pmin never reached with l pairs, and what re-blame (#6) leaves in the table",
       "table1_2_algorithms"),
    _c("blame-from-m-minus-l-to-m", "III-B",
       "Note that the failure probability is only assigned from the index of m \u2212 l to the index "
       "of m.",
       "quantitative", "property", (8,),
       "indices of the pairs given pF in real fail episodes: m - l .. m (l + 1 pairs) or "
       "m - l + 1 .. m (l pairs)",
       "fig2_traces"),
    _c("pmax-below-one", "III-B",
       "Since pmax cannot be defined as 1 in (2), it is set to a value just less than and close "
       "to 1.",
       "quantitative", "property", (),
       "QF = tau ln(1 - pF) diverges at pF = 1; the paper's own pmax = 0.9 gives QF = -2.30 tau, "
       "'close to 1' only loosely",
       "table1_2_algorithms"),
    _c("pmax-almost-surely-fails", "III-B",
       "Note that if a failure probability of action is pmax , the action almost surely leads the "
       "agent to the fail state.",
       "qualitative", "property", (6, 7),
       "which pair eq. (5) gives pmax (only the move into the fail state, i = m) and whether "
       "that move enters the fail state every time (one outcome per action in the "
       "deterministic world)",
       "table1_2_algorithms"),
    _c("fig2-trace-pattern", "III-B",
       "Fig. 2 shows an example of the state-action traces leading the agent to a goal state "
       "((n\u22122)th and (n+1)th episodes) and a fail state ((n \u2212 3)th, (n \u2212 1)th, and nth "
       "episodes).",
       "quantitative", "result", AQL_RUN,
       "seeds whose training has five consecutive episodes with outcomes fail, goal, fail, fail, "
       "goal, under the default readings and under #4's alternative",
       "fig2_traces"),
    _c("pmax-on-move-into-fail", "III-B",
       "af 1 , af 2 , and af 3 represent actions that take place just before the fail states of the "
       "(n\u22123)th, (n\u22121)th, and nth episodes, respectively. Thus, pmax is set to "
       "corresponding QF (s, af 1 ), QF (s, af 2 ), and QF (s, af 3 ).",
       "quantitative", "property", (),
       "pF given to the move into the fail state in every blamed trace: pmax = 0.9",
       "fig2_traces"),
    # --- Table II (announced at the end of III-B) -------------------------------------
    _c("fig2-caption", "Fig. 2 caption",
       "State-action traces of fail and success episodes",
       "qualitative", "setup", AQL_RUN,
       "our Fig. 2: the traces of a window of real training episodes, fail and goal, with the blamed pairs",
       "fig2_traces"),
    _c("table2-qn-else-branch", "Table II",
       "If (Fail State) Calculate length, l, using (4) to be discounted in QF Assign failure "
       "probability, pF , from m \u2212 l to m using (5) Update QF using (2) Else",
       "qualitative", "property", (4,),
       "update count of QN on moves into fail states in accelerated runs (0 under #4's default), "
       "and the convergence episode with and without those updates",
       "readings"),
    # --- III-B, the paragraph on Table II -----------------------------------------------
    _c("more-exploratory-iii-b", "III-B",
       "With the introduction of considering failure experience separately, the proposed algorithm "
       "improves the convergence speed and has more exploratory state and action space than that "
       "of the conventional Q-learning.",
       "qualitative", "property", _r(BOTH_RUNS, CONVERGENCE),
       "as more-exploratory-intro (distinct pairs and states taken) and aql-faster-iv-b "
       "(convergence episode)",
       "claims"),
    # --- IV. Experiments ------------------------------------------------------------------
    _c("setup-20x20-boltzmann-baseline", "IV",
       "The proposed accelerated Q-learning having fail states was tested on the 20 x 20 grid world "
       "and compared with the results of Q-learning algorithm equipped with the Boltzmann "
       "exploration strategy.",
       "quantitative", "setup", (1, 18),
       "the map's 20 x 20 = 400 states; Q-learning choosing by Boltzmann over QN with schedule (6) "
       "(#18)",
       "fig3_map"),
    # --- IV-A. Grid world -----------------------------------------------------------------
    _c("map-s-f-g", "IV-A",
       "In the grid world shown in Fig. 3, the square marked with \u201dS\u201d, \u201dF\u201d, and "
       "\u201dG\u201d represent the start state, the fail states, and the goal states, respectively.",
       "qualitative", "setup", (1,),
       "the reconstructed map's cells: one S, several F, four G",
       "fig3_map"),
    _c("map-index-labels", "IV-A",
       "Numbers on the bottom and the righthand side represent the index of state.",
       "qualitative", "setup", (1, 2),
       "the numbering (#2) is fixed by the map format; on the reconstruction it puts 394 next "
       "to a goal and keeps 191 and 67 ordinary, but the map was drawn to fit it, so nothing "
       "tests the lost figure's labels",
       "fig3_map"),
    _c("four-actions", "IV-A",
       "For most states, there are four possible actions for the agent to move (action 1: "
       "Move-To-East, action 2: Move-To-West, action 3: Move-To-South, action 4: Move-To-North).",
       "quantitative", "setup", (),
       "valid actions per cell in the transition table: 4 at the 324 interior cells, actions 1-4 "
       "moving East, West, South, North",
       "claims"),
    _c("deterministic-world", "IV-A",
       "Since the environment of grid world used in simulation is a deterministic one, state "
       "transition does not have a probabilistic characteristic.",
       "qualitative", "setup", (),
       "one successor per (s, a) in the transition table (slip probability 0)",
       "claims"),
    _c("edge-states-2-or-3-actions", "IV-A",
       "In order to consider the situation of encountering a wall, the agent has no possibility of "
       "moving all the way in the given direction. Thus, there are 2 or 3 possible actions out of 4 "
       "actions for the edge states.",
       "quantitative", "setup", (),
       "valid actions per edge cell: 2 at the 4 corners, 3 at the other 72 edge cells",
       "claims"),
    _c("params-c-pmin-pmax", "IV-A",
       "c = 3, pmin = 0.1, and pmax = 0.9 were used in the simulation.",
       "quantitative", "setup", (),
       "aql.Config defaults c = 3, p_min = 0.1, p_max = 0.9",
       "claims"),
    _c("four-goals-reward-100", "IV-A",
       "When the agent enters into one of four goal states, it receives 100 as a reward.",
       "quantitative", "setup", (1,),
       "4 G cells on the map; reward +100 on entering one, which ends the episode",
       "claims"),
    _c("fail-reward-minus-100", "IV-A",
       "When the agent reaches the fail state, it receives -100 as a punishment. Otherwise, no "
       "reward is provided to the agent.",
       "quantitative", "setup", (4,),
       "reward -100 on entering an F cell, 0 on every other move; whether the accelerated agent's "
       "QN ever learns the -100 is #4",
       "claims"),
    _c("grid-world-purpose", "IV-A",
       "In the grid world, the purpose of the agent is to find out the optimum path to arrive at the goal state "
       "starting from the start state, and to maximize the reward it receives.",
       "qualitative", "setup", (1,),
       "the return Q*(S) of the world's rewards (value iteration) against 100 gamma^(n-1) for the map's shortest "
       "fail-free path n: the path of largest return is the shortest; the share of runs ending on it",
       "claims"),
    _c("fig3-caption-20x20", "Fig. 3 caption",
       "20 \u00d7 20 grid world having fail states",
       "quantitative", "setup", (1,),
       "the map's 400 cells and its fail cells (how many, the paper does not say)",
       "fig3_map"),
    # --- IV-B. Results --------------------------------------------------------------------
    _c("qt-converges-in-500-episodes", "IV-B",
       "500 episodes were executed to converge state-action value, QT , to the optimal.",
       "quantitative", "result", _r(BOTH_RUNS, 17),
       "share of runs, per reading and algorithm, whose final greedy path after 500 episodes "
       "is the map's shortest (the values along it then at their optimum)",
       "readings"),
    _c("alpha-gamma-0-9", "IV-B",
       "Considering that grid world is a deterministic environment, both learning rate, \u03b1, and "
       "discount rate, \u03b3 were set to 0.9.",
       "quantitative", "setup", (),
       "aql.Config defaults alpha = gamma = 0.9",
       "claims"),
    _c("high-alpha-oscillates-nondeterministic", "IV-B",
       "Note that high value of \u03b1 might cause an oscillatory behavior for finding the optimal Q "
       "values in nondeterministic environment.",
       "qualitative", "background", (),
       "standard deviation of the tracked QN over the last 100 episodes at alpha = 0.9 against "
       "alpha = 0.1, with slip probability 0.1, and 0 without slip",
       "stochastic"),
    _c("tau-max-200", "IV-B",
       "\u03c4 = \u03c4max \u2212 k (6) where \u03c4max is set to 200, and k is the number of episode.",
       "quantitative", "setup", (14, 18),
       "tau of each episode in the records: 199 in episode 1 under #14's default (k = 1), 200 with "
       "k = 0",
       "claims"),
    _c("tau-min-1", "IV-B",
       "The value of \u03c4 decreases as the number of episode increases, and the minimum value of "
       "\u03c4 was set to 1.",
       "quantitative", "setup", (14,),
       "tau in the records reaches 1 at episode 199 (k = 1 first) or 200 (k = 0) and stays there",
       "claims"),
    _c("fig4-axes-and-lines", "IV-B",
       "Fig. 4 shows the number of actions before reaching the goal states where x-axis represents "
       "the number of episodes. Straight line represents the result of conventional Q-learning where "
       "dotted line represents the result of proposed algorithm.",
       "qualitative", "setup", (),
       "our Fig. 4: greedy actions-to-goal against the episode, Q-learning solid, accelerated dotted",
       "fig4_learning_curve"),
    _c("fig4-caption", "Fig. 4 caption",
       "Learning graph between conventional Q-learning and the proposed algorithm",
       "qualitative", "setup", (),
       "our Fig. 4: the greedy length after each episode, both algorithms, over 1,000 seeds",
       "fig4_learning_curve"),
    _c("greedy-run-after-each-episode", "IV-B",
       "After each episode, the randomness in Boltzmann action selection was removed and counted "
       "the number of actions before the goal state.",
       "qualitative", "setup", (10,),
       "convergence episodes of the accelerated algorithm with the greedy run over QT "
       "(default) and over QN (#10)",
       "readings"),
    _c("greedy-cap-1000", "IV-B",
       "In the early phase, agent could enter into the fail state. Thus, if the number of counted "
       "actions was greater than 1,000, this greedy action selection stopped and continued to the "
       "next episode.",
       "quantitative", "setup", (10, 11),
       "aql.Config greedy_cap = 1,000; a greedy run that enters a fail state or loops is "
       "recorded at it too (#11)",
       "claims"),
    _c("aql-faster-iv-b", "IV-B",
       "As shown in Fig. 4, the convergence of proposed algorithm is faster than that of Q-learning.",
       "qualitative", "result", _r(BOTH_RUNS, CONVERGENCE),
       "median convergence episode (#12 'stable') of both algorithms over 1,000 seeds, and the "
       "share of seeds in which the accelerated one converges first",
       "fig4_learning_curve"),
    _c("ql-convergence-287", "IV-B",
       "The conventional Q-learning reached the goal state after 287th episode with 35 actions",
       "quantitative", "result", _r(QL_RUN, GREEDY_RUN, CONVERGENCE),
       "median convergence episode of Q-learning (#12 'stable' and 'first_goal') over 1,000 seeds, "
       "and the share converged by episode 287, against 287",
       "fig4_learning_curve"),
    _c("ql-final-length-35", "IV-B",
       "The conventional Q-learning reached the goal state after 287th episode with 35 actions",
       "quantitative", "result", _r(QL_RUN, GREEDY_RUN),
       "median final greedy length of Q-learning at episode 500 over 1,000 seeds, and the share "
       "with exactly 35, against 35",
       "fig4_learning_curve"),
    _c("aql-convergence-81", "IV-B",
       "whereas the proposed algorithm accomplished with 33 actions after 81st episode",
       "quantitative", "result", _r(AQL_RUN, GREEDY_RUN, CONVERGENCE),
       "median convergence episode of the accelerated algorithm (#12 'stable' and 'first_goal') "
       "over 1,000 seeds, and the share converged by episode 81, against 81",
       "fig4_learning_curve"),
    _c("aql-final-length-33", "IV-B",
       "whereas the proposed algorithm accomplished with 33 actions after 81st episode",
       "quantitative", "result", _r(AQL_RUN, GREEDY_RUN),
       "share of seeds whose final greedy path has 33 actions (the map's shortest safe path, #1), "
       "and the median final length, against 33",
       "fig4_learning_curve"),
    _c("ql-total-reward-975-7", "IV-B",
       "Total received reward for Q-learning was 975.7 where this value was 971.3 for the proposed "
       "algorithm.",
       "quantitative", "result", _r(QL_RUN, GREEDY_RUN, REWARD),
       "six readings of the undefined total, per run of the claims study: the sum of QN or of QT "
       "along the final path (#13: at most 1000 (1 - 0.9^35) = 975.0), the return from S, the last "
       "episode's reward, training's total and discounted total, against 975.7",
       "fig4_learning_curve"),
    _c("aql-total-reward-971-3", "IV-B",
       "Total received reward for Q-learning was 975.7 where this value was 971.3 for the proposed "
       "algorithm.",
       "quantitative", "result", _r(AQL_RUN, GREEDY_RUN, REWARD),
       "the same six readings for the accelerated algorithm (default readings and #4) against 971.3, "
       "which lies above a converged 33-action path's 1000 (1 - 0.9^33) = 969.1",
       "fig4_learning_curve"),
    _c("aql-performance-enhanced", "IV-B",
       "The performance of proposed algorithm was convincingly enhanced",
       "qualitative", "result", _r(BOTH_RUNS, CONVERGENCE),
       "bootstrap 95% CI of the difference in convergence episode and in final greedy length, "
       "accelerated minus Q-learning",
       "statistics"),
    _c("qf-predicts-fail-few-steps", "IV-B",
       "QF predicts the fail state in a few steps before",
       "qualitative", "property", (5, 6, 7, 8),
       "share of the accelerated agent's moves into a fail state whose pair was already blamed "
       "(pF > 0) when taken, beside Q-learning's moves with QN already < 0, and how the "
       "failure rate falls episode by episode, per map and reading",
       "claims"),
    _c("more-exploratory-iv-b", "IV-B",
       "This allows the agent to have more exploratory state and action space compared to the "
       "conventional Q-learning.",
       "qualitative", "result", _r(AQL_RUN, QL_RUN),
       "as more-exploratory-intro: distinct state-action pairs and states taken, accelerated "
       "against Q-learning",
       "claims"),
    _c("qf-not-updated-every-step", "IV-B",
       "Since QF does not update in every step",
       "qualitative", "property", (3, 5),
       "share of training steps at which a blame writes QF (the fail branch), and, under #5's "
       "default, the once-per-episode refresh of every blamed pair's QF while tau falls",
       "claims"),
    _c("aql-cost-almost-same", "IV-B",
       "Since QF does not update in every step, the computational cost of proposed algorithm is "
       "almost the same as the conventional approach except when the agent reaches fail states.",
       "qualitative", "property", (5,),
       "time of a training step with and without the fail-value bookkeeping (QF in the choice, "
       "the trace of the last 2c + 1 pairs, QF following tau), replayed on the same recorded "
       "trajectories, its blames and the greedy runs timed apart; the time of a blame; both as c "
       "runs over 1, 3, 10, 30 and the grid grows (data/cost.csv, make benchmark)",
       "claims"),
    _c("additional-costs-qf-and-2c", "IV-B",
       "Additional costs are only a separate fail state-action value, QF , and the memory size of "
       "2c, which stores the past failure state-action trace.",
       "quantitative", "property", (8,),
       "extra arrays of the accelerated loop: the pF/QF tables (400 x 4) and a trace ring of "
       "2c + 1 = 7 pairs under #8's default (2c = 6 under 'l')",
       "table1_2_algorithms"),
    _c("fig5-panels-near-goals-arbitrary", "IV-B",
       "Note that state-action pairs located near goal states were examined in Fig. 5(a), whereas "
       "arbitrary chosen state-action pairs were done in Fig. 5(b).",
       "qualitative", "setup", (1, 2),
       "distance from the nearest goal of the tracked pairs on the reconstruction: 394 next to a "
       "goal, 191 and 67 ordinary cells",
       "fig3_map"),
    _c("fig5-line-styles", "IV-B",
       "Similar to the learning graph, solid and dotted line display the result of using "
       "conventional Q-learning and the proposed algorithm, respectively.",
       "qualitative", "setup", (),
       "our Fig. 5: Q-learning solid, accelerated dotted",
       "fig5_q_values"),
    _c("fig5-caption-convergence", "Fig. 5 caption",
       "Convergence of Q(s, a) values between conventional Q-learning (solid line) and the proposed "
       "algorithm (dotted line)",
       "qualitative", "result", _r(BOTH_RUNS, 2, 17),
       "share of seeds in which each tracked QN settles within 1% of 100 * 0.9^(k-1) by episode "
       "500, per algorithm",
       "fig5_q_values"),
    _c("aql-q-converges-fewer-episodes", "IV-B",
       "As shown in Fig. 5, the proposed algorithm converged to an expected reward value in a fewer "
       "episodes compared to the conventional Q-learning.",
       "qualitative", "result", _r(BOTH_RUNS, 2, 17),
       "settle episode (within 1% of 100 * 0.9^(k-1), to the end) of each tracked pair, "
       "accelerated against Q-learning, median over seeds",
       "fig5_q_values"),
    _c("ql-never-visited-pairs", "IV-B",
       "Conventional Q-learning never visited several states such as Q(394, 1), Q(394, 2), "
       "Q(191, 4), Q(67, 1), etc, and updated the corresponding state-action value.",
       "quantitative", "result", _r(QL_RUN, 2, 15),
       "per map of the claims study, the share of Q-learning's runs that update none of Q(394,1), "
       "Q(394,2), Q(191,4), Q(67,1) in episodes 1-20 (the inference's early reading) and in all 500 "
       "(the literal one): a remark about one run, judged run by run",
       "claims"),
    _c("ql-always-fell-early", "IV-B",
       "In other words, Q-learning always fell into one of fail states in the early stage of "
       "episode.",
       "qualitative", "result", QL_RUN,
       "share of Q-learning's training episodes 1-20 ending in a fail state, and the seeds "
       "with no goal before episode 21, per map",
       "claims"),
    _c("exploitation-after-200", "IV-B",
       "After 200th episode, the agent selected its behavior in the focus of exploitation because "
       "\u03c4max was set to 200.",
       "quantitative", "result", (1, 14, 18),
       "tau from episode 199 on (1); the share of training episodes failing before and after "
       "episode 200; the Boltzmann probability of the greedy action at tau = 1 along each "
       "final greedy path (from the QN and QF tables)",
       "claims"),
    _c("more-exploratory-fig5", "IV-B",
       "By employing the failure experience as separate state-action pair, the agent had more "
       "exploratory state and action space",
       "qualitative", "result", _r(AQL_RUN, QL_RUN),
       "as more-exploratory-intro: distinct state-action pairs and states taken, accelerated "
       "against Q-learning",
       "claims"),
    _c("aql-faster-optimal-path-fig5", "IV-B",
       "and enhanced the convergence speed to find out the optimal path while maximizing its reward "
       "value",
       "qualitative", "result", _r(BOTH_RUNS, CONVERGENCE, REWARD),
       "median convergence episode and share of seeds ending on the 33-action path, accelerated "
       "against Q-learning",
       "fig4_learning_curve"),
    _c("optimal-path-33", "IV-B",
       "This optimal path from the start state to the goal state with 33 actions is shown along "
       "with Q values in Fig. 6.",
       "quantitative", "result", _r(AQL_RUN, GREEDY_RUN),
       "the map's shortest safe path from S (33 on the reconstruction, by construction), the "
       "accelerated algorithm's final greedy length, and its Q values against 100 * 0.9^(k-1)",
       "fig6_optimal_path"),
    # --- V. Conclusion --------------------------------------------------------------------
    _c("aql-novel-conclusion", "V",
       "This paper proposed a novel algorithm, which considers both success and failure experiences "
       "of agent.",
       "qualitative", "property", (), _NOT_HERE + " (novelty)", "", False),
    _c("aql-modifies-exploration-v", "V",
       "It employed a separate fail Q value, QF , that keeps track of failure experiences and uses "
       "this value to modify the exploratory behavior of learning agent.",
       "qualitative", "property", (5, 10),
       "by construction: QF enters the Boltzmann choice (3); whether it also steers the greedy run "
       "is #10",
       "table1_2_algorithms"),
    _c("ql-many-iterations-real", "V",
       "If conventional Q-learning was applied in the real experiment, a lot of iterations were "
       "required to obtain the optimal Q values to guarantee system performance.",
       "qualitative", "background", (), "a statement about real experiments: nothing in a "
       "simulation measures it", "", False),
    _c("aql-small-trace-v", "V",
       "which used small amount of past state-action traces",
       "qualitative", "property", (8,),
       "as memory-2c: 2c + 1 pairs kept under #8's default, 2c under its alternative",
       "table1_2_algorithms"),
    _c("aql-significantly-faster-v", "V",
       "significantly reduced the convergence speed to determine the optimal states while "
       "maximizing its reward value",
       "qualitative", "result", _r(BOTH_RUNS, CONVERGENCE, REWARD),
       "bootstrap 95% CI and a permutation test of the difference in convergence episode, "
       "accelerated minus Q-learning, over seeds",
       "statistics"),
    _c("future-nondeterministic", "V",
       "Verifying the proposed algorithm in nondeterministic environment and in real experiment are "
       "left as a further work.",
       "qualitative", "setup", AQL_RUN,
       "convergence episode and greedy success rate of both algorithms at slip probabilities "
       "0.05 to 0.2 (the nondeterministic half; the real experiment is out of reach)",
       "stochastic"),
)

# Claims the paper makes more than once: a theme, and every occurrence in reading order.
RECURRING: dict[str, tuple[str, ...]] = {
    "faster convergence": (
        "aql-faster-abstract", "aql-faster-intro", "aql-convincingly-better-intro",
        "more-exploratory-organization", "more-exploratory-iii-b", "aql-faster-iv-b",
        "aql-performance-enhanced", "aql-faster-optimal-path-fig5", "aql-significantly-faster-v",
    ),
    "more exploratory state and action space": (
        "more-exploratory-intro", "more-exploratory-organization", "more-exploratory-meaningful",
        "more-exploratory-iii-b", "more-exploratory-iv-b", "more-exploratory-fig5",
    ),
    "Q-learning is not affected by the exploration policy": (
        "ql-not-affected-by-policy", "ql-learned-irrespective-of-policy",
        "ql-insensitive-to-exploration", "ql-convergence-not-affected-by-exploration",
    ),
    "Q converges when pairs are visited many times": (
        "ql-converges-with-visits-intro", "ql-converges-with-visits-ii",
    ),
    "small memory (2c)": (
        "aql-small-memory-user-set", "memory-2c", "additional-costs-qf-and-2c", "aql-small-trace-v",
    ),
    "QF modifies the exploratory behaviour": (
        "qn-conventional-abstract", "aql-modifies-exploration-iii", "aql-modifies-exploration-v",
    ),
    "a novel algorithm": ("aql-novel-intro", "aql-novel-conclusion"),
}

COLUMNS = tuple(f.name for f in fields(Claim))


def readings_label(readings: tuple[int, ...]) -> str:
    """``(1, 3, 4)`` -> ``"#1 #3 #4"``; ``""`` for none."""
    return " ".join(f"#{n}" for n in readings)


def claims_table() -> pd.DataFrame:
    """One row per claim, in reading order; ``readings`` as a string such as ``"#1 #3 #4"``."""
    rows = []
    for claim in CLAIMS:
        row = {name: getattr(claim, name) for name in COLUMNS}
        row["readings"] = readings_label(claim.readings)
        rows.append(row)
    return pd.DataFrame(rows, columns=list(COLUMNS))


def normalize_paper_text(text: str) -> str:
    """The paper's extracted text with :data:`PDF_FIXES` applied, as the quotes are written."""
    for broken, fixed in LIGATURES.items():
        text = text.replace(broken, fixed)
    text = re.sub(r"\s+", " ", text)
    for broken, fixed in PDF_FIXES:
        text = text.replace(broken, fixed)
    return text


def missing_quotes(paper_text: str) -> list[str]:
    """Ids of the claims whose quote (each piece of a joined quote) is not in the paper's text."""
    text = normalize_paper_text(paper_text)
    return [claim.id for claim in CLAIMS
            if not all(piece in text for piece in claim.quote.split(QUOTE_JOINER))]
