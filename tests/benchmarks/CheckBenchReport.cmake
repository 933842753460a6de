# Checks bench_report, which writes the tables of docs/benchmarks.md: one
# record per section goes through `collect`, then `tables` fills the blocks
# of a page, computes the goals from the records and refuses unknown blocks.
# Run by CTest (bench_report_tables) with -DBENCH_REPORT=<program>
# -DWORK_DIR=<scratch folder>.
file(REMOVE_RECURSE "${WORK_DIR}")
file(MAKE_DIRECTORY "${WORK_DIR}")

# A 1M-point run with 1 and 2 threads, a quality run, PCL's tutorial run on
# the same cloud and the bunny's showcase: just the fields the tables read.
set(stage_seconds "\"read\":0.5,\"neighbours\":1,\"normals\":0.5,\"curvature\":0.5,\"smoothing\":0.5,\"geometry_rest\":0.2,\"seeds\":0,\"grid\":1,\"evolution\":\"EVOLUTION\",\"cut\":0.5,\"working_set\":0.3,\"write\":0.2,\"other\":0.1")
string(REPLACE "\"EVOLUTION\"" "6" one_thread "${stage_seconds}")
string(REPLACE "\"EVOLUTION\"" "3" two_threads "${stage_seconds}")
file(WRITE "${WORK_DIR}/segmentation.jsonl"
  "{\"case\":\"creature 1000k\",\"kind\":\"generated\",\"points\":1000000,\"working_points\":50000,\"threads\":1,\"seed_mode\":\"truth\",\"seeds\":7,\"segments\":7,\"shell_voxels\":5000000,\"steps\":900,\"seconds\":{${one_thread},\"total\":12,\"oracle\":2},\"peak_mb\":900,\"points_per_second\":83333,\"voxel_updates_per_second\":1e8,\"unlabeled_before_cut\":0.05,\"rand_index_error\":0.002}\n"
  "{\"case\":\"creature 1000k\",\"kind\":\"generated\",\"points\":1000000,\"working_points\":50000,\"threads\":2,\"seed_mode\":\"truth\",\"seeds\":7,\"segments\":7,\"shell_voxels\":5000000,\"steps\":900,\"seconds\":{${two_threads},\"total\":8,\"oracle\":1},\"peak_mb\":1100,\"points_per_second\":125000,\"voxel_updates_per_second\":2e8,\"unlabeled_before_cut\":0.05,\"rand_index_error\":0.002}\n")
file(WRITE "${WORK_DIR}/quality.jsonl"
  "{\"shape\":\"cube\",\"points\":50000,\"noise\":0.0005,\"seeds\":\"auto\",\"rand_index_error\":0.01,\"gce\":0.02,\"hamming\":0.03,\"unlabeled_before_cut\":0.1,\"segments\":6,\"true_segments\":6,\"seconds\":1.5}\n")
file(WRITE "${WORK_DIR}/pcl.jsonl"
  "{\"kind\":\"generated\",\"case\":\"creature 1000k\",\"noise\":0,\"points\":1000000,\"smoothness_degrees\":3,\"curvature_threshold\":1,\"tutorial\":true,\"segments\":9,\"unlabeled\":0.25,\"rand_index_error\":0.05,\"gce\":0,\"hamming\":0.1,\"seconds\":{\"normals\":9,\"region_growing\":9,\"total\":18},\"peak_mb\":300}\n"
  "{\"kind\":\"quality\",\"case\":\"cube\",\"noise\":0.0005,\"points\":50000,\"smoothness_degrees\":3,\"curvature_threshold\":1,\"tutorial\":true,\"segments\":6,\"unlabeled\":0.15,\"rand_index_error\":0.046,\"gce\":0,\"hamming\":0.07,\"seconds\":{\"normals\":0.2,\"region_growing\":0.2,\"total\":0.4},\"peak_mb\":30}\n"
  "{\"kind\":\"quality\",\"case\":\"cube\",\"noise\":0.0005,\"points\":50000,\"smoothness_degrees\":8,\"curvature_threshold\":0.05,\"tutorial\":false,\"segments\":6,\"unlabeled\":0.08,\"rand_index_error\":0.027,\"gce\":0,\"hamming\":0.04,\"seconds\":{\"normals\":0.2,\"region_growing\":0.2,\"total\":0.4},\"peak_mb\":30}\n")
file(WRITE "${WORK_DIR}/showcase.jsonl"
  "{\"name\":\"bunny\",\"command\":[\"build/release/tools/vdb_segment/vdb_segment\",\"segment\",\"bun_zipper.ply\"],\"seconds\":0.4,\"peak_mb\":90,\"exit_code\":0,\"report\":{\"points\":1000,\"segments\":12,\"unlabeled_before_cut\":100}}\n")
file(WRITE "${WORK_DIR}/commands.txt" "bench_segmentation --sizes 1000000\n")

function(run_checked)
  execute_process(COMMAND ${ARGN} RESULT_VARIABLE code OUTPUT_VARIABLE out ERROR_VARIABLE err)
  if(NOT code EQUAL 0)
    message(FATAL_ERROR "${ARGN} failed (${code}): ${out}${err}")
  endif()
endfunction()

# expect_goal_line(NAME LINE RECORDS...): collects RECORDS (SECTION=FILE
# pairs), fills a page holding only the goals table and requires LINE in it.
function(expect_goal_line name line)
  set(records "")
  foreach(record IN LISTS ARGN)
    list(APPEND records --records "${record}")
  endforeach()
  run_checked("${BENCH_REPORT}" collect -o "${WORK_DIR}/${name}.json" --set "date=2000-01-01" ${records})
  file(WRITE "${WORK_DIR}/${name}.md" "<!-- bench:goals -->\n<!-- /bench:goals -->\n")
  run_checked("${BENCH_REPORT}" tables --results "${WORK_DIR}/${name}.json" --doc "${WORK_DIR}/${name}.md")
  file(READ "${WORK_DIR}/${name}.md" goals)
  string(FIND "${goals}" "${line}" found)
  if(found EQUAL -1)
    message(FATAL_ERROR "${name}.md lacks the line\n  ${line}\nit reads:\n${goals}")
  endif()
endfunction()

run_checked("${BENCH_REPORT}" collect -o "${WORK_DIR}/results.json"
  --set "date=2000-01-01" --set "commit=0123abc" --set "sizes=1000000" --set "suite_seconds=60"
  --commands "${WORK_DIR}/commands.txt"
  --records "segmentation=${WORK_DIR}/segmentation.jsonl" --records "quality=${WORK_DIR}/quality.jsonl"
  --records "pcl_region_growing=${WORK_DIR}/pcl.jsonl" --records "showcase=${WORK_DIR}/showcase.jsonl"
  --records "absent=${WORK_DIR}/no-such-file.jsonl")

set(page "# Page\n\nkept text\n")
foreach(table run goals stages throughput speed-vs-pcl quality quality-summary pcl-sweep scans showcase)
  string(APPEND page "<!-- bench:${table} -->\nstale ${table}\n<!-- /bench:${table} -->\n\n")
endforeach()
file(WRITE "${WORK_DIR}/page.md" "${page}")
run_checked("${BENCH_REPORT}" tables --results "${WORK_DIR}/results.json" --doc "${WORK_DIR}/page.md")
file(READ "${WORK_DIR}/page.md" filled)

# Each expected line, as a literal: the goals read against their targets
# (0.4 s <= 0.5 s; 8 s <= 9 s; 1100 MB > 1 GiB; evolution/oracle 3/1;
# evolution 6 s / 3 s = 2.00x >= 1.7x, though read to write 12 s / 8 s is
# 1.50x), the tables' rows, the text outside the blocks.
set(expected
  "kept text"
  "| commit | `0123abc` |"
  "| bunny, 12 seeds: the `segment` command, read to write | <= 0.5 s | whole process 0.400 s, 10.0% unlabeled before the cut | - | yes |"
  "| 1M generated points, read to write, 2 threads | <= 9 s | 8.00 s | 18.0 s (no I/O) | yes |"
  "| 1M generated points, peak memory (RSS) | <= 1 GiB | 1100 MB | 300 MB | **no** |"
  "| level-set evolution against the eikonal oracle (fast marching) | within 5x | 3.00x at 1M; worst 3.00x (creature 1000k, 1 thread(s)) | - | yes |"
  "| 2 threads against 1, level-set evolution | >= 1.7x | 2.00x (creature 1000k); read to write 1.50x | - | yes |"
  "| creature 1000k | 1.00M | 2 | 0.500 | 1.00 | 0.500 | 0.500 | 0.500 | 0.200 | 0.000 | 1.00 | 3.00 | 0.500 | 0.300 | 0.200 | 0.100 | 8.00 |"
  "| creature 1000k | 1.00M | 50k | 2 | truth 7 |"
  "| `cube` | 0.05% | PCL region growing, best of sweep (8°, 0.05) | 6 (6) | 0.0270 | 0.0000 | 0.0400 | 8.0% | 0.400 |"
  "| 3° (tutorial) | 1 | 0.0460 |"
  "No scan was present")
foreach(line IN LISTS expected)
  string(FIND "${filled}" "${line}" found)
  if(found EQUAL -1)
    message(FATAL_ERROR "page.md lacks the line\n  ${line}\nit reads:\n${filled}")
  endif()
endforeach()
string(FIND "${filled}" "stale" stale)
if(NOT stale EQUAL -1)
  message(FATAL_ERROR "a block kept its old text:\n${filled}")
endif()

# With the suite's scaling section, the thread goal is the median of its
# rounds' ratios: evolution 6/3, 5/4, 6/3.5 and 6/3.2 s give 2.00x, 1.25x,
# 1.71x and 1.88x (median of an even count: (1.71 + 1.88) / 2 = 1.79x,
# met), read to write 12/8, 10/8, 12/6 and 12/6.4 s a median of 1.69x; the
# speed section's single pair (2.00x) no longer decides.
set(scaling "")
foreach(run "1 6 12" "2 3 8" "1 5 10" "2 4 8" "1 6 12" "2 3.5 6" "1 6 12" "2 3.2 6.4")
  separate_arguments(run)
  list(GET run 0 threads)
  list(GET run 1 evolution)
  list(GET run 2 total)
  string(APPEND scaling "{\"case\":\"creature 1000k\",\"kind\":\"generated\",\"threads\":${threads},\"seconds\":{\"evolution\":${evolution},\"total\":${total}}}\n")
endforeach()
file(WRITE "${WORK_DIR}/scaling.jsonl" "${scaling}")
expect_goal_line(scaled
  "| 2 threads against 1, level-set evolution | >= 1.7x | 1.79x (creature 1000k, median of 4 rounds, 1.25-2.00x); read to write 1.69x | - | yes |"
  "segmentation=${WORK_DIR}/segmentation.jsonl" "scaling=${WORK_DIR}/scaling.jsonl")

# With the suite's repeated bunny runs, the bunny goal is their median
# (0.45, 0.62, 0.48, 0.55, 0.47 s: 0.48 s, met, though the showcase's one
# run above read 0.4 s and one of these 0.62 s); a failed run does not count.
set(runs "")
foreach(seconds 0.45 0.62 0.48 0.55 0.47)
  string(APPEND runs "{\"name\":\"bunny\",\"seconds\":${seconds},\"exit_code\":0}\n")
endforeach()
string(APPEND runs "{\"name\":\"bunny\",\"seconds\":0.01,\"exit_code\":1}\n")
file(WRITE "${WORK_DIR}/bunny_runs.jsonl" "${runs}")
expect_goal_line(bunny
  "| bunny, 12 seeds: the `segment` command, read to write | <= 0.5 s | whole process 0.480 s (median of 5 runs, 0.450-0.620 s), 10.0% unlabeled before the cut | - | yes |"
  "showcase=${WORK_DIR}/showcase.jsonl" "bunny_runs=${WORK_DIR}/bunny_runs.jsonl")

# When the runs' reports give their span from reading to writing, the goal
# is judged on its median, with the whole process's beside it: whole runs of
# 0.51-0.60 s (median 0.53 s, over the target) with spans of 0.45-0.55 s
# (median 0.47 s) meet it; spans of 0.49-0.53 s (median 0.51 s) do not.
function(bunny_runs_with_spans file spans)
  set(runs "")
  set(wholes 0.52 0.55 0.51 0.60 0.53)
  foreach(i RANGE 4)
    list(GET wholes ${i} whole)
    list(GET spans ${i} span)
    string(APPEND runs "{\"name\":\"bunny\",\"seconds\":${whole},\"exit_code\":0,\"report\":{\"seconds\":{\"read_to_write\":${span}}}}\n")
  endforeach()
  file(WRITE "${file}" "${runs}")
endfunction()
bunny_runs_with_spans("${WORK_DIR}/bunny_spans.jsonl" "0.46;0.49;0.45;0.55;0.47")
expect_goal_line(bunny_spans
  "| bunny, 12 seeds: the `segment` command, read to write | <= 0.5 s | 0.470 s (median of 5 runs, 0.450-0.550 s); the whole process, with its start (loading OpenVDB), 0.530 s (median of 5 runs, 0.510-0.600 s), 10.0% unlabeled before the cut | - | yes |"
  "showcase=${WORK_DIR}/showcase.jsonl" "bunny_runs=${WORK_DIR}/bunny_spans.jsonl")
bunny_runs_with_spans("${WORK_DIR}/bunny_slow_spans.jsonl" "0.51;0.53;0.49;0.52;0.50")
expect_goal_line(bunny_slow_spans
  "| bunny, 12 seeds: the `segment` command, read to write | <= 0.5 s | 0.510 s (median of 5 runs, 0.490-0.530 s); the whole process, with its start (loading OpenVDB), 0.530 s (median of 5 runs, 0.510-0.600 s), 10.0% unlabeled before the cut | - | **no** |"
  "showcase=${WORK_DIR}/showcase.jsonl" "bunny_runs=${WORK_DIR}/bunny_slow_spans.jsonl")
# Runs of which only some give a span are all judged on the whole process
# (median 0.535 s: not met).
file(READ "${WORK_DIR}/bunny_spans.jsonl" spanned)
file(WRITE "${WORK_DIR}/bunny_some_spans.jsonl" "${spanned}{\"name\":\"bunny\",\"seconds\":0.54,\"exit_code\":0}\n")
expect_goal_line(bunny_some_spans
  "| bunny, 12 seeds: the `segment` command, read to write | <= 0.5 s | whole process 0.535 s (median of 6 runs, 0.510-0.600 s), 10.0% unlabeled before the cut | - | **no** |"
  "showcase=${WORK_DIR}/showcase.jsonl" "bunny_runs=${WORK_DIR}/bunny_some_spans.jsonl")
# Without repeated runs, the showcase's one run, by its span when it has one.
file(WRITE "${WORK_DIR}/showcase_span.jsonl"
  "{\"name\":\"bunny\",\"seconds\":0.6,\"exit_code\":0,\"report\":{\"points\":1000,\"unlabeled_before_cut\":100,\"seconds\":{\"read_to_write\":0.45}}}\n")
expect_goal_line(showcase_span
  "| bunny, 12 seeds: the `segment` command, read to write | <= 0.5 s | 0.450 s; the whole process, with its start (loading OpenVDB), 0.600 s, 10.0% unlabeled before the cut | - | yes |"
  "showcase=${WORK_DIR}/showcase_span.jsonl")

# A block the generator does not know is an error, and the page is left as it was.
file(WRITE "${WORK_DIR}/unknown.md" "<!-- bench:nonsense -->\n<!-- /bench:nonsense -->\n")
execute_process(COMMAND "${BENCH_REPORT}" tables --results "${WORK_DIR}/results.json" --doc "${WORK_DIR}/unknown.md"
  RESULT_VARIABLE code ERROR_VARIABLE err)
file(READ "${WORK_DIR}/unknown.md" unchanged)
if(NOT code EQUAL 1 OR NOT err MATCHES "unknown table 'bench:nonsense'" OR NOT unchanged STREQUAL "<!-- bench:nonsense -->\n<!-- /bench:nonsense -->\n")
  message(FATAL_ERROR "an unknown block gave exit ${code}: ${err}")
endif()
