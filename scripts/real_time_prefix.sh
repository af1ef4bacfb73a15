#!/bin/sh
# A launch-prefix: runs the command at SCHED_FIFO priority $1 where the process may, else as it
# is. rosbag's recorder runs so beside the stations' real-time threads (priorities 79-80,
# config/nodelets/*.yaml), which would otherwise leave it no processor: it then drops messages
# its subscriptions cannot take.
# Usage: real_time_prefix.sh PRIORITY COMMAND...
priority="$1"
shift
if chrt -f "$priority" true 2>/dev/null; then
  exec chrt -f "$priority" "$@"
fi
exec "$@"
