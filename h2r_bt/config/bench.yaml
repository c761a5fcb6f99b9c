# h2r bench (h2r_bt/benchmark.py) and bench/bench_handover.py: what a benchmark runs when not
# told otherwise, and the paper's figures it is compared with.

# Short tree names for `h2r bench open closed` (any tree YAML path works as well).
trees:
  open: trees/handover.yaml                  # the paper's open-loop tree (grasp frozen once chosen)
  closed: trees/handover_closed_loop.yaml    # keeps tracking the object during the approach
default_trees: [open, closed]                # trees when none is named
scenarios: [static-pinch, palm, side-left, move-after-start]   # scenario mode when none is named
seeds: 1                                     # seeds per tree and scenario (0..N-1)

outcomes: [success, safety_stop, grasp_fail, detection_fail, error]   # column order
percentile: 90                               # the tail reported next to the median (and p99 in JSON)

# Handover initiation (object presented and still -> first arm command): the grasp window of
# 5 frames at the camera's 30 fps allows 5/30 s; the paper's fastest was 0.19563 s.
initiation:
  window_frames: 5
  camera_fps: 30.0
  paper_min_s: 0.19563

# Table-I mode (`--table1`): every object of sim/objects.yaml presented `runs` times like
# `scenario` (`--set object=NAME`), outcomes in percent next to the paper's.
table1:
  scenario: static-pinch
  runs: 1                                    # per object and tree (the paper: 40)
  # Rosenberger et al., RA-L 2021, Table I: outcomes in % of 40 handovers per object (4 users x
  # 10, 520 in all), columns success / safety stop / grasping fail / detection fail. The text
  # rounds the overall safety stop to 5.7 % and detection fail to 1.6 %; the table (the mean of
  # the 13 columns: 5.77 and 1.54) says 5.8 and 1.5, used here.
  paper_trials_per_object: 40
  paper:
    spam:       [92.5, 7.5, 0.0, 0.0]
    banana:     [80.0, 10.0, 10.0, 0.0]
    lemon:      [80.0, 7.5, 12.5, 0.0]
    strawberry: [75.0, 10.0, 12.5, 2.5]
    peach:      [85.0, 2.5, 12.5, 0.0]
    pear:       [92.5, 5.0, 2.5, 0.0]
    plum:       [85.0, 10.0, 5.0, 0.0]
    mustard:    [80.0, 5.0, 15.0, 0.0]
    tuna:       [82.5, 0.0, 17.5, 0.0]
    sugar:      [80.0, 0.0, 15.0, 5.0]
    biscuits:   [75.0, 0.0, 25.0, 0.0]
    custard:    [82.5, 7.5, 7.5, 2.5]
    jelly:      [75.0, 10.0, 5.0, 10.0]
    overall:    [81.9, 5.8, 10.8, 1.5]
  paper_columns: [success, safety_stop, grasp_fail, detection_fail]
