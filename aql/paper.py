"""Every number the paper reports, named once (Park, Kim & Park 2008, Section IV).

The code reads these values from here; a sentence that quotes one may still spell it out. What
each number is, and the reading we take of it, is in METHOD.md ("The experiment", "Numbers and
figures to reproduce").
"""

# --- the world (Section IV, Fig. 3) ---
GRID_HEIGHT = 20
GRID_WIDTH = 20
N_GOALS = 4  # "one of four goal states"
REWARD_GOAL = 100.0
REWARD_FAIL = -100.0
REWARD_OTHER = 0.0
# The pairs of Fig. 5, in the paper's numbering: (a) near the goals, (b) arbitrary.
TRACKED_PAIRS = ((394, 1), (394, 2), (191, 4), (67, 1))
STATE_NEAR_GOALS = 394  # Fig. 5(a): "states located near goal states"

# --- the hyperparameters (Section IV) ---
EPISODES = 500
ALPHA = 0.9
GAMMA = 0.9
TAU_MAX = 200.0
TAU_MIN = 1.0
C = 3  # eq. (4)
P_MIN = 0.1  # eq. (5)
P_MAX = 0.9
GREEDY_CAP = 1000  # "a run over 1,000 actions is stopped and recorded as 1,000"

# --- the results (Section IV-B, Figs. 4 and 6): one run of each algorithm ---
QL_CONVERGENCE_EPISODE = 287  # "reached the goal state after 287th episode"
QL_FINAL_STEPS = 35  # "with 35 actions"
QL_TOTAL_REWARD = 975.7  # "Total received reward for Q-learning was 975.7"
AQL_CONVERGENCE_EPISODE = 81  # "after 81st episode"
AQL_FINAL_STEPS = 33  # "with 33 actions", the optimal path
AQL_TOTAL_REWARD = 971.3
OPTIMAL_PATH = AQL_FINAL_STEPS  # the accelerated run's path is the optimal one (Fig. 6)
RESULTS = {
    "ql": {"convergence_episode": QL_CONVERGENCE_EPISODE, "final_greedy_steps": QL_FINAL_STEPS,
           "total_reward": QL_TOTAL_REWARD},
    "aql": {"convergence_episode": AQL_CONVERGENCE_EPISODE, "final_greedy_steps": AQL_FINAL_STEPS,
            "total_reward": AQL_TOTAL_REWARD},
}
MARGIN = QL_CONVERGENCE_EPISODE - AQL_CONVERGENCE_EPISODE  # episodes the accelerated run was first

# --- Fig. 2: episodes n-3 .. n+1 end fail, goal, fail, fail, goal ---
FIG2_PATTERN = ("fail", "goal", "fail", "fail", "goal")
