#!/usr/bin/env bash
# The benchmark suite (`make bench`; docs/benchmarks.md): runs every benchmark
# program with --json, the showcase segmentations through the CLI, gathers
# everything into one results file, then rewrites the tables of
# docs/benchmarks.md and README.md and the showcase pictures from it.
# Prints figures; asserts nothing.
#
# Settings (environment):
#   BUILD_DIR             build tree with the programs (build/release)
#   BENCH_OUT             where the records go (build/bench)
#   BENCH_SIZES           generated sizes for the speed runs (50000,1000000,5000000)
#   BENCH_THREADS         thread counts of the speed runs (1,2)
#   BENCH_ALL_THREADS_MAX larger generated sizes run with the last thread count
#                         only, to keep the suite short (1000000)
#   BENCH_SHAPE           generated shape of the speed runs (creature)
#   BENCH_QUALITY_POINTS  points of the quality clouds (50000)
#   BENCH_PCL_SIZES       sizes PCL's region growing is timed on (BENCH_SIZES)
#   BENCH_SHOWCASE_POINTS points of the generated showcase clouds (100000)
#   BENCH_SCALING_ROUNDS  rounds of 1 and 2 threads for the thread goal (5)
#   BENCH_BUNNY_RUNS      timed runs of the bunny command for its goal (7)
#   BENCH_SCANS           1: also the scans of the data folder; 0: not (1)
#   BENCH_DOCS            1: update the docs and pictures; 0: records only (1)
#   VDBSEG_DATA_DIR       the scans (../shared/data beside the checkout)
set -euo pipefail

ROOT=$(cd "$(dirname "$0")/../.." && pwd)
cd "$ROOT"
BUILD_DIR=${BUILD_DIR:-build/release}
BENCH_OUT=${BENCH_OUT:-build/bench}
BENCH_SIZES=${BENCH_SIZES:-50000,1000000,5000000}
BENCH_THREADS=${BENCH_THREADS:-1,2}
BENCH_ALL_THREADS_MAX=${BENCH_ALL_THREADS_MAX:-1000000}
BENCH_SHAPE=${BENCH_SHAPE:-creature}
BENCH_QUALITY_POINTS=${BENCH_QUALITY_POINTS:-50000}
BENCH_PCL_SIZES=${BENCH_PCL_SIZES:-$BENCH_SIZES}
BENCH_SHOWCASE_POINTS=${BENCH_SHOWCASE_POINTS:-100000}
BENCH_SCALING_ROUNDS=${BENCH_SCALING_ROUNDS:-5}
[[ "$BENCH_SCALING_ROUNDS" =~ ^[0-9]+$ ]] ||
  { echo "run_suite.sh: BENCH_SCALING_ROUNDS must be a whole number, got '$BENCH_SCALING_ROUNDS'" >&2; exit 1; }
BENCH_BUNNY_RUNS=${BENCH_BUNNY_RUNS:-7}
[[ "$BENCH_BUNNY_RUNS" =~ ^[0-9]+$ ]] ||
  { echo "run_suite.sh: BENCH_BUNNY_RUNS must be a whole number, got '$BENCH_BUNNY_RUNS'" >&2; exit 1; }
BENCH_SCANS=${BENCH_SCANS:-1}
BENCH_DOCS=${BENCH_DOCS:-1}
DATA_DIR=${VDBSEG_DATA_DIR:-../shared/data}

BENCH=$BUILD_DIR/tests/benchmarks
CLI=$BUILD_DIR/tools/vdb_segment/vdb_segment
for program in "$BENCH/bench_segmentation" "$BENCH/bench_quality" "$BENCH/bench_report" "$CLI"; do
  [ -x "$program" ] || { echo "run_suite.sh: $program is not built (make bench builds it)" >&2; exit 1; }
done

mkdir -p "$BENCH_OUT/showcase"
rm -f "$BENCH_OUT"/*.jsonl "$BENCH_OUT/commands.txt" "$BENCH_OUT/results.json"
COMMANDS=$BENCH_OUT/commands.txt
START=$(date +%s)
LOAD_AT_START=$(cut -d' ' -f1 /proc/loadavg)

# Runs a command and logs it, as typed from the top of the checkout.
run() {
  echo "$*" >> "$COMMANDS"
  echo "+ $*" >&2
  "$@"
}

section() { printf '\n== %s (%s)\n' "$1" "$(date +%H:%M:%S)"; }

section "speed: bench_segmentation"
small_sizes=() large_sizes=()
IFS=, read -r -a sizes <<< "$BENCH_SIZES"
for size in "${sizes[@]}"; do
  if [ "$size" -le "$BENCH_ALL_THREADS_MAX" ]; then small_sizes+=("$size"); else large_sizes+=("$size"); fi
done
join() { local IFS=,; echo "${*:-0}"; }
scans=()
[ "$BENCH_SCANS" = 1 ] || scans=(--scan none)
# One process per generated size and thread count (and per thread count for
# the scans): a process's peak memory includes what earlier runs in it left
# mapped (BenchSupport.h).
: > "$BENCH_OUT/segmentation.md"
IFS=, read -r -a thread_counts <<< "$BENCH_THREADS"
for size in "${small_sizes[@]}"; do
  for threads in "${thread_counts[@]}"; do
    run "$BENCH/bench_segmentation" --sizes "$size" --threads "$threads" --shape "$BENCH_SHAPE" \
      --scan none --json "$BENCH_OUT/segmentation.jsonl" | tee -a "$BENCH_OUT/segmentation.md"
  done
done
# The clouds larger than the default working set (SegmentationOptions::
# workingPoints, read from the CLI's help) again on every point: what the
# subset costs and saves.
working_default=$("$CLI" segment --help | sed -n 's/.*--working-points N:[^=]*=\([0-9]*\).*/\1/p')
[ -n "$working_default" ] || { echo "run_suite.sh: no --working-points default in the CLI's help" >&2; exit 1; }
for size in "${small_sizes[@]}"; do
  if [ "$size" -gt "$working_default" ]; then
    run "$BENCH/bench_segmentation" --sizes "$size" --threads "${BENCH_THREADS##*,}" --shape "$BENCH_SHAPE" \
      --scan none --working-points 0 --json "$BENCH_OUT/segmentation.jsonl" | tee -a "$BENCH_OUT/segmentation.md"
  fi
done
if [ "$BENCH_SCANS" = 1 ]; then
  for threads in "${thread_counts[@]}"; do
    run "$BENCH/bench_segmentation" --sizes 0 --threads "$threads" \
      --json "$BENCH_OUT/segmentation.jsonl" | tee -a "$BENCH_OUT/segmentation.md"
  done
fi
if [ ${#large_sizes[@]} -gt 0 ]; then
  run "$BENCH/bench_segmentation" --sizes "$(join "${large_sizes[@]}")" --threads "${BENCH_THREADS##*,}" \
    --shape "$BENCH_SHAPE" --scan none --json "$BENCH_OUT/segmentation.jsonl" | tee -a "$BENCH_OUT/segmentation.md"
fi

section "thread scaling: bench_segmentation, rounds of 1 and 2 threads"
# The goals table's thread row: each case runs in rounds of a 1-thread and a
# 2-thread process back to back (the speed section above runs them minutes
# apart, and this VM's speed drifts by up to 20% in that time); the report
# judges the median of the rounds' ratios.
: > "$BENCH_OUT/scaling.jsonl"
scaling_pair() {
  local threads
  for threads in 1 2; do
    run "$BENCH/bench_segmentation" "$@" --threads "$threads" --no-oracle \
      --json "$BENCH_OUT/scaling.jsonl" > /dev/null
  done
}
for _ in $(seq "$BENCH_SCALING_ROUNDS"); do
  for size in "${small_sizes[@]}"; do
    scaling_pair --sizes "$size" --shape "$BENCH_SHAPE" --scan none
  done
  if [ "$BENCH_SCANS" = 1 ] && [ -f "$DATA_DIR/bun_zipper.ply" ]; then
    scaling_pair --sizes 0 --scan "$DATA_DIR/bun_zipper.ply:tests/benchmarks/bunny_seeds.txt"
  fi
done

section "quality: bench_quality"
run "$BENCH/bench_quality" --points "$BENCH_QUALITY_POINTS" --json "$BENCH_OUT/quality.jsonl" \
  | tee "$BENCH_OUT/quality.md"

if [ -x "$BENCH/bench_pcl_region_growing" ]; then
  section "PCL region growing: bench_pcl_region_growing"
  run "$BENCH/bench_pcl_region_growing" --points "$BENCH_QUALITY_POINTS" --sizes "$BENCH_PCL_SIZES" \
    --size-shape "$BENCH_SHAPE" --threads "${BENCH_THREADS##*,}" "${scans[@]}" --json "$BENCH_OUT/pcl.jsonl" \
    | tee "$BENCH_OUT/pcl.md"
else
  section "PCL region growing: not built (PCL not found by CMake), skipped"
fi

section "showcase: segment and render through the CLI"
SHOW=$BENCH_OUT/showcase
IMAGES=$SHOW
[ "$BENCH_DOCS" = 1 ] && IMAGES=docs/images
# showcase NAME INPUT RENDER_OPTIONS -- SEGMENT_OPTIONS
showcase() {
  local name=$1 input=$2 render=$3
  shift 4
  run "$BENCH/bench_report" time --json "$BENCH_OUT/showcase.jsonl" --name "$name" \
    --report "$SHOW/$name.json" -- \
    "$CLI" segment "$input" -o "$SHOW/$name.ply" --report "$SHOW/$name.json" --quiet "$@"
  # shellcheck disable=SC2086 # the render options are words
  run "$CLI" render "$SHOW/$name.ply" -o "$IMAGES/showcase_$name.png" --color label --size 800x600 \
    --quiet $render
}
if [ -f "$DATA_DIR/bun_zipper.ply" ]; then
  showcase bunny "$DATA_DIR/bun_zipper.ply" "--view 20,15" -- \
    --seeds-file tests/benchmarks/bunny_seeds.txt
  # The bunny's speed goal is judged on the median of several runs of the
  # same command: one run on this VM lands anywhere in a band of +-10%. Each
  # run's report gives its span from reading to writing (seconds.read_to_write).
  : > "$BENCH_OUT/bunny_runs.jsonl"
  for _ in $(seq "$BENCH_BUNNY_RUNS"); do
    run "$BENCH/bench_report" time --json "$BENCH_OUT/bunny_runs.jsonl" --name bunny \
      --report "$SHOW/bunny_run.json" -- \
      "$CLI" segment "$DATA_DIR/bun_zipper.ply" -o "$SHOW/bunny_run.ply" --quiet \
      --seeds-file tests/benchmarks/bunny_seeds.txt --report "$SHOW/bunny_run.json"
  done
else
  echo "(bunny $DATA_DIR/bun_zipper.ply not present: its showcase is skipped)"
fi
for shape in creature bracket; do
  run "$CLI" generate "$shape" -o "$SHOW/${shape}_input.ply" --points "$BENCH_SHOWCASE_POINTS" --quiet
done
showcase creature "$SHOW/creature_input.ply" "--up z --view 30,25" -- \
  --seeds-file tests/benchmarks/creature_seeds.txt
showcase bracket "$SHOW/bracket_input.ply" "--up z --view 35,30" -- --auto-seeds auto

section "results"
records=()
for section in segmentation scaling quality pcl showcase bunny_runs; do
  key=$section
  [ "$section" = pcl ] && key=pcl_region_growing
  records+=(--records "$key=$BENCH_OUT/$section.jsonl")
done
COMMIT=$(git rev-parse --short=12 HEAD 2>/dev/null || echo unknown)
# The suite's own outputs do not make the tree dirty.
if [ -n "$(git status --porcelain -- . ':!docs/benchmarks.md' ':!docs/benchmark-results.json' \
          ':!docs/images' ':!README.md' 2>/dev/null)" ]; then
  COMMIT="$COMMIT with uncommitted changes"
fi
"$BENCH/bench_report" collect -o "$BENCH_OUT/results.json" \
  --set "date=$(date -u '+%Y-%m-%d %H:%M UTC')" --set "commit=$COMMIT" \
  --set "sizes=$BENCH_SIZES" --set "shape=$BENCH_SHAPE" --set "threads=$BENCH_THREADS" \
  --set "quality_points=$BENCH_QUALITY_POINTS" --set "load_average_at_start=$LOAD_AT_START" \
  --set "suite_seconds=$(( $(date +%s) - START ))" \
  --commands "$COMMANDS" "${records[@]}"

if [ "$BENCH_DOCS" = 1 ]; then
  cp "$BENCH_OUT/results.json" docs/benchmark-results.json
  "$BENCH/bench_report" tables --results docs/benchmark-results.json --doc docs/benchmarks.md --doc README.md
fi
echo "suite run time: $(( $(date +%s) - START )) s; results in $BENCH_OUT/results.json"
