#!/usr/bin/env bash
# The issue-12 report's benchmark run: `undemon-bench` with the lead's background training paused.
#
#   benchmarks/runtime-2026-12-15/run_bench.sh OUT_PREFIX [undemon-bench options...]
#
# Pauses the process in /tmp/undemon-train.pid (SIGSTOP) for the run and always resumes it
# (SIGCONT), also when the benchmark fails or is interrupted; the run is capped at 330 s so the
# pause stays under 6 minutes. Writes OUT_PREFIX.txt (stdout), OUT_PREFIX.err (progress) and
# OUT_PREFIX.json (records), with the command, CPU, load and date at the top of the .txt.
set -u
out=${1:?OUT_PREFIX}; shift
pid=""
resume() { if [ -n "$pid" ]; then kill -CONT "$pid" 2>/dev/null && echo "resumed $pid" >&2; pid=""; fi; }
trap resume EXIT
trap 'resume; exit 130' INT TERM
if [ -f /tmp/undemon-train.pid ] && kill -0 "$(cat /tmp/undemon-train.pid)" 2>/dev/null; then
  pid=$(cat /tmp/undemon-train.pid)
  kill -STOP "$pid" && echo "paused $pid at $(date -u +%H:%M:%S)" >&2 || pid=""
fi
{
  echo "# command: undemon-bench $* --json $out.json"
  echo "# date: $(date -u +%FT%TZ); CPU: $(lscpu | sed -n 's/^Model name: *//p'), $(nproc) cores; flags: $(grep -o -w -E 'amx_bf16|amx_int8|avx512_bf16|avx512_vnni' /proc/cpuinfo | sort -u | tr '\n' ' ')"
  echo "# load average before: $(cut -d' ' -f1-3 /proc/loadavg); lead's training paused: ${pid:-none running}"
} > "$out.txt"
timeout -k 5 330 undemon-bench --json "$out.json" "$@" >> "$out.txt" 2> "$out.err"
rc=$?
echo "# exit $rc at $(date -u +%FT%TZ); load average after: $(cut -d' ' -f1-3 /proc/loadavg)" >> "$out.txt"
resume
exit $rc
