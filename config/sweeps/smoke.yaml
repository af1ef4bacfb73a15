# The smallest useful sweep: both presets at two delays on the free-motion task, with the
# shortest lead-in teleop_sim accepts (3.5 s). 4 runs; test/scripts/test_sweep.py runs it
# locally and as a Slurm array and compares the merged tables.
name: smoke
description: Both presets at 1 and 30 ms one-way delay, free motion only.
tasks: [free_motion]
axes:
  controller: [paper, tuned]
  delay-ms: [1, 30]                # one way [ms]
args: ["--lead-in-s", "3.5"]       # [s]; teleop_sim's minimum
resources:
  cpus_per_task: 2
  mem: 1G
  time: "00:05:00"
