#!/usr/bin/env bash
# Regenerates every table of docs/evaluation.md in one run: builds the
# release binaries once, runs each bench, keeps its raw data under
# docs/evaluation/, and writes its table into docs/evaluation.md between the
# table's marker comments (<!-- evaluate.sh: NAME --> ... <!-- /evaluate.sh:
# NAME -->), stamped with the commit, the date and the machine's load
# (scripts/eval_tables.py makes the tables from the data). The tables:
#
#   results    4 planners + global-local with rk4 on assets/problems/*.toml,
#              10 seeds, 5 s, 2 threads per run    -> docs/evaluation/
#   ompl       OMPL's control planners (peers/ompl) beside global-local on the
#              problems it models (no point cloud, no [limits]),
#              5 seeds, 5 s                        -> docs/evaluation/ompl-peer/
#   dynobench  global-local on assets/problems/dynobench/*.toml, 10 seeds,
#              30 s, 2 threads                     -> docs/evaluation/dynobench/
#   improve    global-local with improve=true on the dynobench problems,
#              10 seeds, 10 s, 2 threads           -> docs/evaluation/improve/
#   doors      global-local on the narrow-passage families of
#              assets/bench/: doors, doors-box, doors-5cm, windows,
#              windows-box (scripts/make_door_problems.py) and bugtraps
#              (scripts/make_bugtrap_problems.py), 10 seeds, 20 s,
#              2 threads               -> docs/evaluation/FAMILY/
#   moving     global-local, rrt+sqp, rrt and sst on assets/bench/moving/ (obstacles on known
#              paths: crossings, sliding doors, rooms with a sphere on a
#              loop; scripts/make_moving_problems.py), 3 seeds, 10 s
#                                      -> docs/evaluation/moving/
#   limits     scripts/limit-peaks.sh 10           -> docs/evaluation/limits/
#   overshoot  quadplan-cli bench overshoot, 3 seeds -> docs/evaluation/overshoot/
#   maps       quadplan-map-bench, seeds 0..2      -> docs/evaluation/maps/
#
# Usage: scripts/evaluate.sh [--only NAME[,NAME]] [--skip NAME[,NAME]]
#                            [--seeds N] [--tables-only]
#   --only         run only these benches (the other tables stay as they are)
#   --skip         leave these out (e.g. --skip ompl where OMPL is missing)
#   --seeds N      N seeds in every bench instead of its own count: a quick
#                  look, stamped as such in its table
#   --tables-only  run no bench: re-make the tables from the data already
#                  under docs/evaluation/
# A full run takes about 80 minutes on a 2-core machine (docs/evaluation.md,
# "How it was made"). The OMPL peer needs Debian's libompl-dev, cmake and
# g++ (peers/ompl/README.md); it is built in target/ompl-peer.
set -euo pipefail
cd "$(dirname "$0")/.."

tables=(results ompl dynobench improve doors moving limits overshoot maps)
declare -A full_seeds=([results]=10 [ompl]=5 [dynobench]=10 [improve]=10 [doors]=10 [moving]=3 [limits]=10 [overshoot]=3 [maps]=3)

usage() {
  cat <<'EOF'
Usage: scripts/evaluate.sh [--only NAME[,NAME]] [--skip NAME[,NAME]]
                           [--seeds N] [--tables-only]
  --only         run only these benches (the other tables stay as they are)
  --skip         leave these out (e.g. --skip ompl where OMPL is missing)
  --seeds N      N seeds in every bench instead of its own count: a quick
                 look, stamped as such in its table
  --tables-only  run no bench: re-make the tables from the data already
                 under docs/evaluation/
The tables: results ompl dynobench improve doors moving limits overshoot maps.
EOF
}
die() {
  echo "evaluate.sh: $*" >&2
  exit 1
}

only="" skip="" seeds="" tables_only=0
while (($#)); do
  case "$1" in
    --only | --skip | --seeds)
      (($# >= 2)) || die "$1 needs a value"
      case "$1" in
        --only) only="$2" ;;
        --skip) skip="$2" ;;
        --seeds) seeds="$2" ;;
      esac
      shift 2
      ;;
    --only=*) only="${1#*=}" && shift ;;
    --skip=*) skip="${1#*=}" && shift ;;
    --seeds=*) seeds="${1#*=}" && shift ;;
    --tables-only) tables_only=1 && shift ;;
    -h | --help) usage && exit 0 ;;
    *)
      usage >&2
      die "unknown argument: $1"
      ;;
  esac
done
if [[ -n "$seeds" && ! "$seeds" =~ ^[1-9][0-9]*$ ]]; then
  die "--seeds $seeds: give a positive whole number"
fi
known() { [[ " ${tables[*]} " == *" $1 "* ]]; }
IFS=, read -ra wanted <<<"${only:-$(
  IFS=,
  echo "${tables[*]}"
)}"
IFS=, read -ra skipped <<<"$skip"
for name in "${wanted[@]}" "${skipped[@]}"; do
  known "$name" || die "unknown table '$name' (the tables: ${tables[*]})"
done
selected=()
for name in "${tables[@]}"; do
  if [[ " ${wanted[*]} " == *" $name "* && " ${skipped[*]} " != *" $name "* ]]; then
    selected+=("$name")
  fi
done
((${#selected[@]})) || die "no table left to make"
is_selected() { [[ " ${selected[*]} " == *" $1 "* ]]; }

command -v python3 >/dev/null || die "python3 is needed (it writes the tables)"
python3 scripts/eval_tables.py check --only "$(
  IFS=,
  echo "${selected[*]}"
)"

if ((tables_only)); then
  # Without --only, a table with no data yet stays as it is.
  missing=()
  [[ -n "$only" ]] || missing=(--skip-missing)
  python3 scripts/eval_tables.py write "${missing[@]}" --only "$(
    IFS=,
    echo "${selected[*]}"
  )"
  exit 0
fi

# ---------------------------------------------------------------- build

ompl_help="on Debian: sudo apt-get install -y libompl-dev cmake g++ libboost-serialization-dev libboost-filesystem-dev libboost-system-dev (peers/ompl/README.md); or rerun with --skip ompl to leave the OMPL table and its stamp as they are"
if is_selected ompl; then
  for tool in cmake g++; do
    command -v "$tool" >/dev/null || die "the OMPL peer needs $tool, which is missing: $ompl_help"
  done
  mkdir -p target
  echo "== building the OMPL peer (peers/ompl -> target/ompl-peer)" >&2
  if ! cmake -S peers/ompl -B target/ompl-peer -DCMAKE_BUILD_TYPE=Release >target/ompl-peer.log 2>&1 ||
    ! cmake --build target/ompl-peer >>target/ompl-peer.log 2>&1; then
    tail -n 20 target/ompl-peer.log >&2
    die "cannot build the OMPL peer (full log: target/ompl-peer.log; a missing omplConfig.cmake means libompl-dev is not installed): $ompl_help"
  fi
fi
if is_selected maps && [[ ! -x /usr/bin/time ]]; then
  die "the maps bench measures peak memory with /usr/bin/time -v (Debian: sudo apt-get install time); or --skip maps"
fi

build=(-p quadplan-cli --bin quadplan-cli)
if is_selected maps; then build+=(-p quadplan-tests --bin quadplan-map-bench); fi
echo "== cargo build --release --locked ${build[*]}" >&2
cargo build --release --locked "${build[@]}"
cli=target/release/quadplan-cli

commit="$(git rev-parse --short HEAD)"
# The tables and their data are what this script writes: not a change to
# what was measured.
if [[ -n "$(git status --porcelain -- . ':(exclude)docs/evaluation.md' ':(exclude)docs/evaluation')" ]]; then
  dirty=1
else
  dirty=0
fi

work=target/evaluate
mkdir -p "$work"

# ---------------------------------------------------------------- benches

bench_results() { # $1: work dir, $2: seeds
  local w="$1" s="$2" f
  "$cli" bench assets/problems/*.toml --planners global-local,rrt,sst,rrt+sqp \
    --seeds "$s" --threads 2 --time-limit 5 --out "$w/planners"
  "$cli" bench assets/problems/*.toml --planners global-local --simulators rk4 \
    --seeds "$s" --threads 2 --time-limit 5 --out "$w/rk4"
  "$cli" bench merge "$w/planners" "$w/rk4" --out "$w/merged"
  # docs/evaluation/ holds this bench's files beside the other tables' folders.
  rm -rf docs/evaluation/ompl docs/evaluation/results.csv docs/evaluation/summary.md
  for f in docs/evaluation/*.png docs/evaluation/*.svg; do
    rm -f "$f"
  done
  cp -r "$w/merged/." docs/evaluation/
}

# The problems quadplan_ompl models: boxes, meshes and OctoMap leaves. Its
# reader ignores a point cloud's balls, and it holds its own fixed limits,
# not a problem's [limits], so those problems are left out.
ompl_problems() {
  local p
  for p in assets/problems/*.toml; do
    grep -qE '^[[:space:]]*(points[[:space:]]*=|\[limits\]|\[\[?scene\.points)' "$p" || echo "$p"
  done
}

bench_ompl() {
  local w="$1" s="$2"
  local problems
  mapfile -t problems < <(ompl_problems)
  "$cli" bench "${problems[@]}" --planners global-local --seeds "$s" --threads 2 \
    --time-limit 5 --out "$w/ours"
  peers/ompl/bench_ompl.py "${problems[@]}" --seeds "$s" --time-limit 5 --jobs 2 \
    --exe target/ompl-peer/quadplan_ompl --cli "$cli" --out "$w/ompl"
  "$cli" bench merge "$w/ours" "$w/ompl" --out "$w/merged"
  rm -rf docs/evaluation/ompl-peer
  cp -r "$w/merged" docs/evaluation/ompl-peer
}

# A bench's output directory $1 kept as docs/evaluation/$2 (replacing it);
# with a third argument, without its plots (an improving run's hundreds of
# local searches make its convergence plots a few MB; a table needs only the
# rows and the OMPL logs).
keep_bench() {
  rm -rf "docs/evaluation/$2"
  cp -r "$1" "docs/evaluation/$2"
  if (($# > 2)); then
    rm -f "docs/evaluation/$2"/*.png "docs/evaluation/$2"/*.svg
  fi
}

bench_dynobench() {
  local w="$1" s="$2"
  "$cli" bench assets/problems/dynobench/*.toml --planners global-local --seeds "$s" \
    --threads 2 --time-limit 30 --out "$w/bench"
  keep_bench "$w/bench" dynobench
}

bench_improve() {
  local w="$1" s="$2"
  "$cli" bench assets/problems/dynobench/*.toml --planners global-local --seeds "$s" \
    --threads 2 --time-limit 10 --param improve=true --out "$w/bench"
  keep_bench "$w/bench" improve without-plots
}

bench_doors() {
  local w="$1" s="$2" family
  for family in doors doors-box doors-5cm windows windows-box bugtraps; do
    "$cli" bench assets/bench/"$family"/*.toml --planners global-local --seeds "$s" \
      --threads 2 --time-limit 20 --out "$w/$family"
    keep_bench "$w/$family" "$family" without-plots
  done
}

# The moving-obstacle family: every planner plans in space and time. sst
# runs to its time limit (it keeps shortening the flight); the table reads
# each run's first plan.
bench_moving() {
  local w="$1" s="$2"
  "$cli" bench assets/bench/moving/*.toml --planners global-local,rrt+sqp,rrt,sst --seeds "$s" \
    --threads 1 --time-limit 10 --out "$w/bench"
  keep_bench "$w/bench" moving without-plots
}

bench_limits() {
  local w="$1" s="$2"
  scripts/limit-peaks.sh "$s" "$cli" >"$w/limit-peaks.txt"
  mkdir -p docs/evaluation/limits
  cp "$w/limit-peaks.txt" docs/evaluation/limits/
}

bench_overshoot() {
  local w="$1" s="$2" rc=0
  # Exit 1: some planner's 99th percentile is over the 50 ms allowed; the
  # table says which, so it is written all the same.
  "$cli" bench overshoot assets/problems/*.toml assets/bench/enclosed.toml --seeds "$s" \
    --out "$w/overshoot.md" || rc=$?
  ((rc <= 1)) || return "$rc"
  ((rc == 0)) || echo "evaluate.sh: overshoot: a 99th percentile is over 50 ms (see its table)" >&2
  rm -rf docs/evaluation/overshoot
  mkdir -p docs/evaluation/overshoot
  cp "$w/overshoot.md" docs/evaluation/overshoot/
}

bench_maps() {
  local w="$1" s="$2" seed
  mkdir -p "$w/maps"
  for ((seed = 0; seed < s; seed++)); do
    # Its own output, then /usr/bin/time's (peak RSS, wall time). Exit 1
    # (no plan, or one that fails its check) is in the table too.
    /usr/bin/time -v target/release/quadplan-map-bench 0.01 "$seed" >"$w/maps/seed-$seed.txt" 2>&1 ||
      echo "evaluate.sh: maps: seed $seed exited $? (see its row)" >&2
  done
  rm -rf docs/evaluation/maps
  cp -r "$w/maps" docs/evaluation/maps
}

declare -A took=()
for name in "${selected[@]}"; do
  s="${seeds:-${full_seeds[$name]}}"
  echo "== $name: $s seeds ($(date -u '+%H:%M:%S UTC'), load average $(cut -d' ' -f1 /proc/loadavg))" >&2
  rm -rf "${work:?}/$name"
  mkdir -p "$work/$name"
  start="$(date -u +%s)"
  load="$(cut -d' ' -f1 /proc/loadavg)"
  "bench_$name" "$work/$name" "$s"
  python3 scripts/eval_tables.py stamp "$name" --commit "$commit" --dirty "$dirty" \
    --start "$start" --load-start "$load" --seeds "$s"
  python3 scripts/eval_tables.py write --only "$name"
  took[$name]=$(($(date -u +%s) - start))
done

echo "== done at commit $commit$( ((dirty)) && echo ' (with uncommitted changes)'):" >&2
for name in "${selected[@]}"; do
  echo "  $name: ${took[$name]} s" >&2
done
echo "tables written into docs/evaluation.md; data under docs/evaluation/" >&2
