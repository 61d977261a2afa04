#!/usr/bin/env bash
# `make bench` from fresh clones, timed as a new user meets it (issue #39, item 8): clone
# the repository's HEAD into an empty folder, run `make bench` there (venv, install,
# `auv-bench reproduce`), and time the whole; then check that every run's summary equals the
# committed one in results/paper-sim (provenance and the scenario file's hash aside: the
# shipped file may be a later wording of the committed label, as `auv-bench reproduce`
# says). Repeats RUNS times, one after the other; run it on a quiet machine (nothing else
# heavy): the load average is logged.
#
#   benchmarks/fresh_clone_bench.sh [RUNS] [OUT]      # defaults: 2, runs/fresh-clone-bench.md
set -euo pipefail
runs=${1:-2}
root=$(git rev-parse --show-toplevel)
out=${2:-$root/runs/fresh-clone-bench.md}
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
rev=$(git -C "$root" rev-parse --short=12 HEAD)
mkdir -p "$(dirname "$out")"
{
  echo "# Fresh-clone \`make bench\`"
  echo
  echo "Command: \`benchmarks/fresh_clone_bench.sh $*\`, commit $rev, $(nproc) logical cores, $(date -u '+%F %H:%M') UTC."
  echo "Wall time of \`make bench\` in a fresh clone (venv, install, \`auv-bench reproduce\`), one run after the other."
  echo
  echo "| run | make bench (s) | of which reproduce (s) | load before | load after | summaries equal to results/paper-sim |"
  echo "|---:|---:|---:|---:|---:|---|"
} > "$out.part"
for i in $(seq 1 "$runs"); do
  clone="$work/clone$i"
  git clone -q "$root" "$clone"
  before=$(cut -d' ' -f1 /proc/loadavg)
  start=$(date +%s.%N)
  make -C "$clone" bench > "$work/out$i.txt" 2>&1
  end=$(date +%s.%N)
  after=$(cut -d' ' -f1 /proc/loadavg)
  wall=$(python3 -c "print(f'{$end - $start:.1f}')")
  reproduce=$(grep -o 'reproduce: [0-9.]* s' "$work/out$i.txt" | tail -n 1 | cut -d' ' -f2)
  same=$(python3 - "$clone/runs/paper-sim/runs" "$root/results/paper-sim/runs" <<'EOF'
import json, sys
from pathlib import Path

def load(path):
    data = json.loads(path.read_text())
    for key in ("provenance", "scenario_hash"):
        data.pop(key, None)
    return data

new, old = Path(sys.argv[1]), Path(sys.argv[2])
files = sorted(p.relative_to(new) for p in new.rglob("summary.json"))
differ = [f for f in files if load(new / f) != load(old / f)]
print(f"{len(files) - len(differ)} of {len(files)}")
EOF
)
  echo "| $i | $wall | $reproduce | $before | $after | $same |" >> "$out.part"
  rm -rf "$clone"
done
mv "$out.part" "$out"
cat "$out"
