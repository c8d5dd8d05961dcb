#!/usr/bin/env bash
# The largest value of each limited quantity over global-local's plans of
# the six dynobench problems under their imported limits, seeds 0..N-1
# (default 10), each plan checked by `quadplan-cli check`. Prints one line
# per plan (its verdict and each quantity's largest value), then the
# largest of each quantity over all plans.
# Usage: scripts/limit-peaks.sh [SEEDS] [CLI]
set -euo pipefail
cd "$(dirname "$0")/.."
seeds="${1:-10}"
cli="${2:-target/release/quadplan-cli}"
out="$(mktemp -d)"
for problem in assets/problems/dynobench/*.toml; do
  stem="$(basename "$problem" .toml)"
  for ((seed = 0; seed < seeds; seed++)); do
    plan="$out/$stem-$seed.json"
    if ! "$cli" plan "$problem" --seed "$seed" --time-limit 30 --out "$plan" >/dev/null 2>&1; then
      echo "$stem seed $seed: not solved"
      continue
    fi
    report="$("$cli" check "$plan" "$problem" || true)"
    peaks="$(echo "$report" | sed -n 's/^  largest \(.*[^ ]\) \+\([0-9.]*\) \([a-z/]*\) (limit \([0-9.e+-]*\),.*/\1=\2\/\4/p' | paste -sd ';')"
    verdict="$(echo "$report" | sed -n 's/^verdict *\([A-Za-z]*\).*/\1/p')"
    echo "$stem seed $seed: $verdict; $peaks"
  done
done | tee "$out/lines.txt"
echo "== largest over all plans (value/limit)"
grep -o '[^;:]*=[0-9.]*/[0-9.e+-]*' "$out/lines.txt" | sed 's/^ *//' \
  | sort -t= -k1,1 -k2,2gr | awk -F= '!seen[$1]++ { print "  " $1 ": " $2 }'
echo "plans passing check: $(grep -c ': ok;' "$out/lines.txt") of $(wc -l <"$out/lines.txt")"
