#!/usr/bin/env bash
# The report's benchmark run: `undemon-bench` with a background training job paused.
#
#   benchmarks/run_paused.sh WORK_DIR OUT_PREFIX [undemon-bench options...]
#
# If /work/notes/train.pid names a live process, its process group is stopped (SIGSTOP) for the
# run and always resumed (SIGCONT) afterwards, also when the benchmark fails or is interrupted;
# the run is capped at 330 s so the pause stays under 6 minutes. Prepare WORK_DIR first (an
# unpaused `undemon-bench --random-init --work WORK_DIR --quick`) so the paused run only measures.
set -u
work=${1:?WORK_DIR}; out=${2:?OUT_PREFIX}; shift 2
pidfile=/work/notes/train.pid
pgid=""
resume() {
  if [ -n "$pgid" ]; then kill -CONT -"$pgid" 2>/dev/null && echo "resumed process group $pgid" >&2; pgid=""; fi
}
trap resume EXIT
trap 'resume; exit 130' INT TERM
if [ -f "$pidfile" ] && kill -0 "$(cat "$pidfile")" 2>/dev/null; then
  pgid=$(cat "$pidfile")
  kill -STOP -"$pgid" && echo "paused process group $pgid at $(date -u +%H:%M:%S)" >&2 || pgid=""
fi
timeout -k 5 330 undemon-bench --work "$work" --json "$out.json" "$@" > "$out.txt"
rc=$?
resume
echo "undemon-bench exit $rc at $(date -u +%H:%M:%S)" >&2
exit $rc
