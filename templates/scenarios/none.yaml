# Nothing to find: the planner explores, reports "no patch found" and comes home.
name: lake/none
start: [43.70600, 10.47500]
seed: 1
patches: []
