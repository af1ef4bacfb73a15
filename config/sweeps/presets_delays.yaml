# Both controller presets against the one-way link delay, on three tasks (issue 29):
# 2 presets x 4 delays x 3 tasks = 24 runs of teleop_sim.
#   scripts/sweep.py run presets_delays --output-dir output/sweeps/presets_delays -j 2
#   scripts/sweep.py submit presets_delays --output-dir OUT --wait   (a Slurm job array)
#   scripts/sweep.py merge output/sweeps/presets_delays
name: presets_delays
description: >-
  The paper and tuned presets (config/controllers/) at one-way link delays from 1 to 200 ms,
  on free motion, the handshake and the puzzle.
tasks: [free_motion, handshake, puzzle]
axes:
  controller: [paper, tuned]
  delay-ms: [1, 30, 100, 200]      # one way [ms]
# The latency is the command shift at the error's minimum, searched up to --max-shift-ms
# (default 200 ms): at 200 ms one way the round trip is beyond it.
args: ["--max-shift-ms", "1000"]   # [ms]
resources:
  cpus_per_task: 2                 # teleop_sim runs two threads
  mem: 2G
  time: "00:10:00"                 # one run takes 2-8 s on a laptop core
