name: readings_reconstruction
description: >
  Every open reading of METHOD.md that changes a run, switched to its alternative one at a
  time, on the reconstruction of Fig. 3; both algorithms (Q-learning's runs are computed once
  for the readings that cannot change them). Behind notebooks/readings.ipynb.
maps: [fig3_reconstruction]
algorithms: [ql, aql]
seeds: 0-199
root_seed: 2008
readings:
  - {name: "default readings"}
  - {name: "#3 a fail state does not end the episode", fail_ends_episode: false}
  - {name: "#4 QN also updated on a fail move", q_normal_on_fail: true}
  - {name: "#5 QF frozen at the tau of the failure", q_fail_tau: frozen}
  - {name: "#5 QF frozen, and a 2,000-step limit (two changes)", q_fail_tau: frozen, max_steps: 2000}
  - {name: "#6 re-blame keeps the larger pF", reblame: max}
  - {name: "#6 re-blame combines 1-(1-p)(1-p')", reblame: noisy_or}
  - {name: "#7 pF fades by 0.99 per episode", p_fail_decay: 0.99}
  - {name: "#7 pF fades by 0.9 per episode", p_fail_decay: 0.9}
  - {name: "#8 eq. (5) over l pairs", blamed_pairs: l}
  - {name: "#9 1,000 training steps count as a failure", max_steps: 1000, max_steps_is_failure: true}
  - {name: "#10 greedy run over QN", greedy_values: normal}
  - {name: "#10 greedy ties broken at random", greedy_ties: random}
  - {name: "#11 greedy run restarts from S after a fail state", greedy_on_fail: restart}
  - {name: "#14 k = 0 in the first episode", first_k: 0}
  - {name: "#16 max over all four actions in (1)", bootstrap_valid_only: false}
  - {name: "#4 and #10 QN: QN updated on fail moves, greedy over QN", q_normal_on_fail: true, greedy_values: normal}
  - {name: "#3 and #4: the episode goes on, QN updated on fail moves", fail_ends_episode: false, q_normal_on_fail: true}
record_episodes: [greedy_steps]
batch_seeds: 50
