// bench_report: the bookkeeping of the benchmark suite (`make bench`,
// tests/benchmarks/run_suite.sh), so that no figure in the docs is typed by
// hand:
//
//   bench_report time --json OUT.jsonl --name NAME [--report REPORT.json] -- COMMAND ARGS...
//       runs COMMAND, appends its wall seconds and peak resident memory (and
//       the JSON report it wrote, if any) to OUT.jsonl as one line, and exits
//       with its exit code;
//   bench_report collect -o RESULTS.json [--set KEY=VALUE]... [--commands FILE]
//                        [--records SECTION=FILE.jsonl]...
//       gathers the JSON lines of every program into one results file with the
//       machine, the build, the date, the commit and the commands;
//   bench_report tables --results RESULTS.json --doc FILE.md [--doc FILE.md]...
//       rewrites, in each FILE.md, the text between <!-- bench:NAME --> and
//       <!-- /bench:NAME --> with the table NAME made from RESULTS.json.
//
// Figures are printed, never judged: the "met" column of the goals table
// reads a figure against its target and fails nothing.
#include <vdbseg/AtomicFile.h>

#include <nlohmann/json.hpp>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <map>
#include <optional>
#include <regex>
#include <set>
#include <sstream>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include <sys/resource.h>
#include <sys/utsname.h>
#include <sys/wait.h>
#include <unistd.h>

namespace {

/// The case name of the Stanford bunny scan, the one scan the goals name.
const std::string kBunnyCase = "bun_zipper.ply";

/// The median of @a values (not empty); the mean of the middle two for an even count.
double median(std::vector<double> values)
{
    const std::size_t middle = values.size() / 2;
    std::nth_element(values.begin(), values.begin() + std::ptrdiff_t(middle), values.end());
    const double upper = values[middle];
    if (values.size() % 2 == 1) return upper;
    return 0.5 * (upper + *std::max_element(values.begin(), values.begin() + std::ptrdiff_t(middle)));
}

namespace fs = std::filesystem;
using Json = nlohmann::ordered_json;

struct UsageError : std::runtime_error
{
    using std::runtime_error::runtime_error;
};

// ---------------------------------------------------------------------------
// Reading and writing files

std::string readText(const fs::path& path)
{
    std::ifstream in(path, std::ios::binary);
    if (!in) throw std::runtime_error(path.string() + ": cannot read");
    std::ostringstream text;
    text << in.rdbuf();
    return text.str();
}

void writeText(const fs::path& path, const std::string& text)
{
    vdbseg::writeFileAtomically(path, [&](const fs::path& temporary) {
        std::ofstream out(temporary, std::ios::binary);
        out << text;
        if (!out) throw std::runtime_error(path.string() + ": cannot write");
    });
}

/// Every line of a JSON-lines file (an absent file has none: the program
/// that writes it was not run).
std::vector<Json> readJsonLines(const fs::path& path)
{
    std::vector<Json> rows;
    if (!fs::exists(path)) return rows;
    std::istringstream in(readText(path));
    std::size_t number = 0;
    for (std::string line; std::getline(in, line);) {
        ++number;
        if (line.empty()) continue;
        try {
            rows.push_back(Json::parse(line));
        } catch (const Json::exception& e) {
            throw std::runtime_error(path.string() + ":" + std::to_string(number) + ": " + e.what());
        }
    }
    return rows;
}

/// The first line of @a path whose text starts with @a key, after the key
/// and any of " \t:=" (e.g. "model name	: X" gives "X").
std::string fieldOfFile(const fs::path& path, const std::string& key)
{
    std::ifstream in(path);
    for (std::string line; std::getline(in, line);) {
        if (line.rfind(key, 0) != 0) continue;
        std::size_t start = key.size();
        while (start < line.size() && std::strchr(" \t:=", line[start])) ++start;
        std::string value = line.substr(start);
        if (value.size() >= 2 && value.front() == '"' && value.back() == '"') value = value.substr(1, value.size() - 2);
        return value;
    }
    return "";
}

// ---------------------------------------------------------------------------
// bench_report time

int runTime(const std::vector<std::string>& arguments)
{
    fs::path jsonPath, reportPath;
    std::string name;
    std::vector<std::string> command;
    for (std::size_t i = 0; i < arguments.size(); ++i) {
        const std::string& arg = arguments[i];
        const auto value = [&]() {
            if (i + 1 >= arguments.size()) throw UsageError(arg + " needs a value");
            return arguments[++i];
        };
        if (arg == "--json") jsonPath = value();
        else if (arg == "--name") name = value();
        else if (arg == "--report") reportPath = value();
        else if (arg == "--") {
            command.assign(arguments.begin() + std::ptrdiff_t(i) + 1, arguments.end());
            break;
        } else throw UsageError("time: unknown option " + arg);
    }
    if (jsonPath.empty() || name.empty() || command.empty()) {
        throw UsageError("time needs --json, --name and -- COMMAND");
    }
    if (!reportPath.empty()) fs::remove(reportPath);

    std::fflush(stdout);
    const auto start = std::chrono::steady_clock::now();
    const pid_t pid = fork();
    if (pid < 0) throw std::runtime_error(std::string("fork: ") + std::strerror(errno));
    if (pid == 0) {
        std::vector<char*> argv;
        for (std::string& word : command) argv.push_back(word.data());
        argv.push_back(nullptr);
        execvp(argv[0], argv.data());
        std::fprintf(stderr, "bench_report: cannot run %s: %s\n", argv[0], std::strerror(errno));
        _exit(127);
    }
    int status = 0;
    rusage usage{};
    if (wait4(pid, &status, 0, &usage) < 0) throw std::runtime_error(std::string("wait4: ") + std::strerror(errno));
    const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    const int exitCode = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);

    Json row{{"name", name}, {"command", command}, {"seconds", seconds},
             {"peak_mb", double(usage.ru_maxrss) / 1024.0}, {"exit_code", exitCode}};
    if (!reportPath.empty() && fs::exists(reportPath)) {
        Json report = Json::parse(readText(reportPath));
        // The per-segment details stay in the report file; the count is enough here.
        if (report.contains("segments")) report["segments"] = report["segments"].size();
        row["report"] = report;
    }
    std::ofstream(jsonPath, std::ios::app) << row.dump() << '\n';
    return exitCode;
}

// ---------------------------------------------------------------------------
// bench_report collect

Json describeMachine()
{
    struct utsname system{};
    uname(&system);
    const std::string memory = fieldOfFile("/proc/meminfo", "MemTotal");
    std::istringstream load(readText("/proc/loadavg"));
    double oneMinute = 0.0;
    load >> oneMinute;
    return Json{{"cpu", fieldOfFile("/proc/cpuinfo", "model name")},
                {"logical_cpus", std::thread::hardware_concurrency()},
                {"memory_gib", std::round(std::atof(memory.c_str()) / 1024.0 / 1024.0 * 10.0) / 10.0},
                {"os", fieldOfFile("/etc/os-release", "PRETTY_NAME")},
                {"kernel", std::string(system.release)},
                {"load_average_at_end", oneMinute}};
}

int runCollect(const std::vector<std::string>& arguments)
{
    fs::path output, commandsFile;
    std::vector<std::pair<std::string, std::string>> settings, sections;
    for (std::size_t i = 0; i < arguments.size(); ++i) {
        const std::string& arg = arguments[i];
        const auto pair = [&]() {
            if (i + 1 >= arguments.size()) throw UsageError(arg + " needs KEY=VALUE");
            const std::string& text = arguments[++i];
            const std::size_t equals = text.find('=');
            if (equals == std::string::npos) throw UsageError(arg + " '" + text + "': expected KEY=VALUE");
            return std::make_pair(text.substr(0, equals), text.substr(equals + 1));
        };
        if (arg == "-o" && i + 1 < arguments.size()) output = arguments[++i];
        else if (arg == "--commands" && i + 1 < arguments.size()) commandsFile = arguments[++i];
        else if (arg == "--set") settings.push_back(pair());
        else if (arg == "--records") sections.push_back(pair());
        else throw UsageError("collect: unknown option " + arg);
    }
    if (output.empty()) throw UsageError("collect needs -o RESULTS.json");

    Json results;
    results["suite"] = "vdbseg benchmark suite (make bench, docs/benchmarks.md)";
    for (const auto& [key, value] : settings) results[key] = value;
    results["machine"] = describeMachine();
    results["build"] = {{"compiler", VDBSEG_BENCH_COMPILER}, {"build_type", VDBSEG_BENCH_BUILD_TYPE},
                        {"pcl", VDBSEG_BENCH_PCL_VERSION}};
    Json commands = Json::array();
    if (!commandsFile.empty()) {
        std::istringstream in(readText(commandsFile));
        for (std::string line; std::getline(in, line);) {
            if (!line.empty()) commands.push_back(line);
        }
    }
    results["commands"] = commands;
    Json records = Json::object();
    for (const auto& [section, file] : sections) {
        Json rows = Json::array();
        for (Json& row : readJsonLines(file)) rows.push_back(std::move(row));
        records[section] = rows;
    }
    results["records"] = records;
    writeText(output, results.dump(1) + "\n");
    std::printf("bench_report: wrote %s\n", output.string().c_str());
    return 0;
}

// ---------------------------------------------------------------------------
// Formatting

std::string format(const char* pattern, double value)
{
    char buffer[64];
    std::snprintf(buffer, sizeof buffer, pattern, value);
    return buffer;
}

/// Seconds with three significant digits, never in exponent form.
std::string seconds(double s)
{
    if (s >= 100) return format("%.0f", s);
    if (s >= 10) return format("%.1f", s);
    if (s >= 1) return format("%.2f", s);
    return format("%.3f", s);
}

std::string percent(double fraction) { return format("%.1f%%", 100.0 * fraction); }

std::string error(const Json& value) { return value.is_number() ? format("%.4f", value.get<double>()) : "-"; }

std::string count(double n)
{
    if (n >= 1e9) return format("%.2fG", n / 1e9);
    if (n >= 1e6) return format("%.2fM", n / 1e6);
    if (n >= 1e4) return format("%.0fk", n / 1e3);
    return format("%.0f", n);
}

/// Noise as the percentage of the bounding-box diagonal it is.
std::string noiseLabel(double noise) { return noise == 0 ? "0" : format("%g%%", 100.0 * noise); }

double number(const Json& row, const char* key) { return row.value(key, 0.0); }
double stageSeconds(const Json& row, const char* stage) { return row.at("seconds").value(stage, 0.0); }

/// A Markdown table.
class Table
{
public:
    explicit Table(std::vector<std::string> header) : mHeader(std::move(header)) {}
    void add(std::vector<std::string> row) { mRows.push_back(std::move(row)); }
    bool empty() const { return mRows.empty(); }
    std::string markdown() const
    {
        std::string text = line(mHeader);
        text += "|";
        for (std::size_t i = 0; i < mHeader.size(); ++i) text += "---|";
        text += "\n";
        for (const auto& row : mRows) text += line(row);
        return text;
    }

private:
    static std::string line(const std::vector<std::string>& cells)
    {
        std::string text = "|";
        for (const std::string& cell : cells) text += " " + cell + " |";
        return text + "\n";
    }
    std::vector<std::string> mHeader;
    std::vector<std::vector<std::string>> mRows;
};

// ---------------------------------------------------------------------------
// Looking up records

class Results
{
public:
    explicit Results(Json results) : mResults(std::move(results)) {}

    const Json& root() const { return mResults; }

    std::vector<Json> rows(const char* section, const std::function<bool(const Json&)>& keep = {}) const
    {
        std::vector<Json> found;
        const Json& records = mResults.at("records");
        if (!records.contains(section)) return found;
        for (const Json& row : records.at(section)) {
            if (!keep || keep(row)) found.push_back(row);
        }
        return found;
    }

    std::optional<Json> first(const char* section, const std::function<bool(const Json&)>& keep) const
    {
        std::vector<Json> found = rows(section, keep);
        if (found.empty()) return std::nullopt;
        return found.front();
    }

    /// The largest thread count bench_segmentation ran with.
    int maxThreads() const
    {
        int threads = 0;
        for (const Json& row : rows("segmentation")) threads = std::max(threads, row.value("threads", 0));
        return threads;
    }

    /// The segmentation run of @a caseName with @a threads threads.
    std::optional<Json> run(const std::string& caseName, int threads) const
    {
        return first("segmentation", [&](const Json& row) {
            return row.value("case", "") == caseName && row.value("threads", 0) == threads;
        });
    }

    /// The generated case of @a points points, e.g. "creature 1000k".
    std::optional<std::string> generatedCase(std::size_t points) const
    {
        const auto row = first("segmentation", [&](const Json& r) {
            return r.value("kind", "") == "generated" && r.value("points", std::size_t(0)) == points;
        });
        if (!row) return std::nullopt;
        return row->value("case", "");
    }

    /// PCL's run on @a caseName with the tutorial's parameters.
    std::optional<Json> pclTutorial(const std::string& caseName, const std::string& kind) const
    {
        return first("pcl_region_growing", [&](const Json& row) {
            return row.value("case", "") == caseName && row.value("kind", "") == kind &&
                   row.value("tutorial", false);
        });
    }

    /// The distinct cases of @a section in the order they first appear.
    std::vector<std::string> cases(const char* section, const std::function<bool(const Json&)>& keep = {}) const
    {
        std::vector<std::string> names;
        for (const Json& row : rows(section, keep)) {
            const std::string name = row.value("case", "");
            if (std::find(names.begin(), names.end(), name) == names.end()) names.push_back(name);
        }
        return names;
    }

private:
    Json mResults;
};

// ---------------------------------------------------------------------------
// The tables

std::string runTable(const Results& results)
{
    const Json& r = results.root();
    const Json& machine = r.at("machine");
    const Json& build = r.at("build");
    Table table({"what", "value"});
    table.add({"date", r.value("date", "?")});
    table.add({"commit", "`" + r.value("commit", "?") + "`"});
    table.add({"machine", machine.value("cpu", "?") + ", " + std::to_string(machine.value("logical_cpus", 0)) +
                              " logical CPUs, " + format("%g", machine.value("memory_gib", 0.0)) +
                              " GiB RAM; " + machine.value("os", "?") + ", Linux " +
                              machine.value("kernel", "?")});
    table.add({"load average (1 min)", "at start " + r.value("load_average_at_start", "?") + ", at end " +
                                           format("%.2f", machine.value("load_average_at_end", 0.0))});
    table.add({"build", build.value("compiler", "?") + ", " + build.value("build_type", "?")});
    const std::string pcl = build.value("pcl", "");
    table.add({"PCL", pcl.empty() ? "not found (its rows are absent)" : pcl});
    table.add({"generated sizes", r.value("sizes", "?") + " points (`" + r.value("shape", "creature") + "`)"});
    table.add({"suite run time", seconds(std::atof(r.value("suite_seconds", "0").c_str()) / 60.0) + " min"});
    std::string text = table.markdown() + "\nCommands, in the order the suite ran them:\n\n```sh\n";
    for (const Json& command : r.at("commands")) text += command.get<std::string>() + "\n";
    return text + "```\n";
}

std::string goalsTable(const Results& results)
{
    Table table({"goal", "target", "measured", "PCL region growing (tutorial)", "met"});
    const int threads = results.maxThreads();
    const auto met = [](bool ok) { return std::string(ok ? "yes" : "**no**"); };
    const std::string notRun = "not run";

    // The bunny: the CLI's wall time from the showcase, read to write.
    const auto bunny = results.first("showcase", [](const Json& row) { return row.value("name", "") == "bunny"; });
    const auto bunnyPcl = results.pclTutorial(kBunnyCase, "scan");
    std::string pclBunny = "-";
    if (bunnyPcl) {
        pclBunny = seconds(bunnyPcl->at("seconds").value("total", 0.0)) + " s, " +
                   percent(number(*bunnyPcl, "unlabeled")) + " unlabeled";
    }
    if (bunny) {
        // Judged on the median of the repeated runs when the suite made
        // them (BENCH_BUNNY_RUNS), else on the showcase's one run: their
        // span from reading to writing (the command's report), with the
        // whole process's wall time beside it; runs without that span in
        // their report are judged on the whole process.
        const std::vector<Json> repeated = results.rows("bunny_runs");
        std::vector<double> wholeRuns, spans;
        const auto spanOf = [](const Json& row) {
            if (!row.contains("report") || !row.at("report").contains("seconds")) return 0.0;
            return row.at("report").at("seconds").value("read_to_write", 0.0);
        };
        for (const Json& row : repeated) {
            if (row.value("exit_code", 1) != 0) continue;
            wholeRuns.push_back(number(row, "seconds"));
            if (spanOf(row) > 0.0) spans.push_back(spanOf(row));
        }
        if (!repeated.empty() && wholeRuns.empty()) {
            throw std::runtime_error("every one of the " + std::to_string(repeated.size()) +
                                     " repeated bunny runs failed");
        }
        if (wholeRuns.empty()) {
            wholeRuns.push_back(number(*bunny, "seconds"));
            if (spanOf(*bunny) > 0.0) spans.push_back(spanOf(*bunny));
        }
        const auto described = [](const std::vector<double>& runs) {
            std::string text = seconds(median(runs)) + " s";
            if (runs.size() > 1) {
                text += " (median of " + std::to_string(runs.size()) + " runs, " +
                        seconds(*std::min_element(runs.begin(), runs.end())) + "-" +
                        seconds(*std::max_element(runs.begin(), runs.end())) + " s)";
            }
            return text;
        };
        const bool bySpan = spans.size() == wholeRuns.size();
        const double s = median(bySpan ? spans : wholeRuns);
        std::string measured = bySpan ? described(spans) + "; the whole process, with its start " +
                                            "(loading OpenVDB), " + described(wholeRuns)
                                      : "whole process " + described(wholeRuns);
        if (bunny->contains("report")) {
            const Json& report = bunny->at("report");
            const double points = std::max(1.0, report.value("points", 1.0));
            measured += ", " + percent(report.value("unlabeled_before_cut", 0.0) / points) +
                        " unlabeled before the cut";
        }
        table.add({"bunny, 12 seeds: the `segment` command, read to write", "<= 0.5 s", measured,
                   pclBunny, met(s <= 0.5)});
    } else {
        table.add({"bunny, 12 seeds: the `segment` command, read to write", "<= 0.5 s", notRun, pclBunny, "-"});
    }

    const auto million = results.generatedCase(1'000'000);
    const auto atMillion = million ? results.run(*million, threads) : std::nullopt;
    const auto pclMillion = million ? results.pclTutorial(*million, "generated") : std::nullopt;
    if (atMillion) {
        const double total = stageSeconds(*atMillion, "total");
        table.add({"1M generated points, read to write, " + std::to_string(threads) + " threads", "<= 9 s",
                   seconds(total) + " s",
                   pclMillion ? seconds(pclMillion->at("seconds").value("total", 0.0)) + " s (no I/O)" : "-",
                   met(total <= 9.0)});
        double peak = 0.0;
        for (const Json& row : results.rows("segmentation", [&](const Json& r) { return r.value("case", "") == *million; })) {
            peak = std::max(peak, number(row, "peak_mb"));
        }
        table.add({"1M generated points, peak memory (RSS)", "<= 1 GiB", format("%.0f MB", peak),
                   pclMillion ? format("%.0f MB", number(*pclMillion, "peak_mb")) : "-", met(peak <= 1024.0)});
    } else {
        table.add({"1M generated points, read to write", "<= 9 s", notRun, "-", "-"});
        table.add({"1M generated points, peak memory (RSS)", "<= 1 GiB", notRun, "-", "-"});
    }

    // Evolution against the oracle: the worst ratio over every run.
    double worst = 0.0;
    std::string worstCase;
    for (const Json& row : results.rows("segmentation")) {
        const double oracle = stageSeconds(row, "oracle");
        if (oracle <= 0) continue;
        const double ratio = stageSeconds(row, "evolution") / oracle;
        if (ratio > worst) {
            worst = ratio;
            worstCase = row.value("case", "") + ", " + std::to_string(row.value("threads", 0)) + " thread(s)";
        }
    }
    std::string ratioAtMillion;
    if (atMillion && stageSeconds(*atMillion, "oracle") > 0) {
        ratioAtMillion = format("%.2fx", stageSeconds(*atMillion, "evolution") / stageSeconds(*atMillion, "oracle")) +
                         " at 1M; ";
    }
    table.add({"level-set evolution against the eikonal oracle (fast marching)", "within 5x",
               worst > 0 ? ratioAtMillion + format("worst %.2fx", worst) + " (" + worstCase + ")" : notRun, "-",
               worst > 0 ? met(worst <= 5.0) : "-"});

    // Threads: the goal is the evolution's speed-up, on the
    // generated sizes and the bunny; the whole run's is shown beside it.
    // The suite's scaling section runs each case in rounds of a 1-thread
    // and a 2-thread process back to back, since this VM's speed drifts by
    // up to 20% between runs minutes apart; each round gives a ratio, and
    // the median is judged. Without that section, the speed section's
    // single pair.
    const char* section = results.rows("scaling").empty() ? "segmentation" : "scaling";
    std::string speedups, wholeRun;
    bool allFast = true;
    const auto scaled = [](const Json& r) {
        return r.value("kind", "") == "generated" || r.value("case", "") == kBunnyCase;
    };
    for (const std::string& name : results.cases(section, scaled)) {
        const auto runsWith = [&](int threads) {
            return results.rows(section, [&](const Json& r) {
                return r.value("case", "") == name && r.value("threads", 0) == threads;
            });
        };
        const std::vector<Json> ones = runsWith(1), twos = runsWith(2);
        std::vector<double> evolution, total;
        for (std::size_t round = 0; round < std::min(ones.size(), twos.size()); ++round) {
            const Json &one = ones[round], &two = twos[round];
            if (stageSeconds(two, "evolution") <= 0 || stageSeconds(two, "total") <= 0) continue;
            evolution.push_back(stageSeconds(one, "evolution") / stageSeconds(two, "evolution"));
            total.push_back(stageSeconds(one, "total") / stageSeconds(two, "total"));
        }
        if (evolution.empty()) continue;
        const double speedup = median(evolution);
        allFast = allFast && speedup >= 1.7;
        std::string rounds;
        if (evolution.size() > 1) {
            const auto [low, high] = std::minmax_element(evolution.begin(), evolution.end());
            rounds = ", median of " + std::to_string(evolution.size()) + " rounds, " +
                     format("%.2f", *low) + format("-%.2fx", *high);
        }
        speedups += (speedups.empty() ? "" : ", ") + format("%.2fx", speedup) + " (" + name + rounds + ")";
        wholeRun += (wholeRun.empty() ? "" : ", ") + format("%.2fx", median(total));
    }
    table.add({"2 threads against 1, level-set evolution", ">= 1.7x",
               speedups.empty() ? notRun : speedups + "; read to write " + wholeRun, "-",
               speedups.empty() ? "-" : met(allFast)});
    return table.markdown();
}

std::string stagesTable(const Results& results)
{
    Table table({"case", "points", "threads", "load", "neighbours", "normals", "curvature", "smoothing",
                 "rest of geometry", "seeds", "grid", "evolution", "cut", "working set", "write", "other",
                 "total"});
    for (const Json& row : results.rows("segmentation")) {
        std::vector<std::string> cells{row.value("case", ""), count(number(row, "points")),
                                       std::to_string(row.value("threads", 0))};
        for (const char* stage : {"read", "neighbours", "normals", "curvature", "smoothing", "geometry_rest",
                                  "seeds", "grid", "evolution", "cut", "working_set", "write", "other",
                                  "total"}) {
            cells.push_back(seconds(stageSeconds(row, stage)));
        }
        table.add(cells);
    }
    return table.markdown();
}

std::string throughputTable(const Results& results)
{
    Table table({"case", "points", "working points", "threads", "seeds", "shell voxels", "steps", "total s",
                 "peak MB",
                 "points/s", "voxel updates/s", "oracle s", "evolution / oracle",
                 "2 threads vs 1, read to write",
                 "unlabeled before cut", "RI error"});
    for (const Json& row : results.rows("segmentation")) {
        const std::string name = row.value("case", "");
        const int threads = row.value("threads", 0);
        std::string speedup = "-";
        const auto one = results.run(name, 1);
        if (threads == 2 && one) speedup = format("%.2fx", stageSeconds(*one, "total") / stageSeconds(row, "total"));
        const double oracle = stageSeconds(row, "oracle");
        table.add({name, count(number(row, "points")),
                   count(row.contains("working_points") ? number(row, "working_points") : number(row, "points")),
                   std::to_string(threads),
                   row.value("seed_mode", "") + " " + std::to_string(row.value("seeds", 0)),
                   count(number(row, "shell_voxels")), std::to_string(row.value("steps", 0)),
                   seconds(stageSeconds(row, "total")), format("%.0f", number(row, "peak_mb")),
                   count(number(row, "points_per_second")), count(number(row, "voxel_updates_per_second")),
                   oracle > 0 ? seconds(oracle) : "-",
                   oracle > 0 ? format("%.2f", stageSeconds(row, "evolution") / oracle) : "-", speedup,
                   percent(number(row, "unlabeled_before_cut")), error(row.value("rand_index_error", Json()))});
    }
    return table.markdown();
}

/// The sweep's run with the best Rand index error on each quality cloud.
std::optional<Json> bestOfSweep(const Results& results, const std::string& shape, double noise)
{
    std::optional<Json> best;
    for (const Json& row : results.rows("pcl_region_growing", [&](const Json& r) {
             return r.value("kind", "") == "quality" && r.value("case", "") == shape && number(r, "noise") == noise;
         })) {
        if (!best || number(row, "rand_index_error") < number(*best, "rand_index_error")) best = row;
    }
    return best;
}

std::string pclParameters(const Json& row)
{
    return format("%g°", number(row, "smoothness_degrees")) + ", " + format("%g", number(row, "curvature_threshold"));
}

std::string qualityTable(const Results& results)
{
    Table table({"shape", "noise", "method", "segments (true)", "RI error", "GCE", "Hamming",
                 "unlabeled (vdbseg: before the cut)", "seconds"});
    for (const Json& ours : results.rows("quality")) {
        const std::string shape = ours.value("shape", "");
        const double noise = number(ours, "noise");
        const std::string truth = std::to_string(ours.value("true_segments", 0));
        const std::string method = ours.value("seeds", "") == "truth" ? "vdbseg, one seed per true part"
                                                                       : "vdbseg, automatic seeds";
        table.add({"`" + shape + "`", noiseLabel(noise), method,
                   std::to_string(ours.value("segments", 0)) + " (" + truth + ")",
                   error(ours["rand_index_error"]), error(ours["gce"]), error(ours["hamming"]),
                   percent(number(ours, "unlabeled_before_cut")), seconds(number(ours, "seconds"))});
        if (ours.value("seeds", "") != "auto") continue;
        // PCL after the last of our rows for this cloud.
        const auto addPcl = [&](const std::optional<Json>& row, const std::string& label) {
            if (!row) return;
            table.add({"`" + shape + "`", noiseLabel(noise), label,
                       std::to_string(row->value("segments", 0)) + " (" + truth + ")",
                       error((*row)["rand_index_error"]), error((*row)["gce"]), error((*row)["hamming"]),
                       percent(number(*row, "unlabeled")), seconds(row->at("seconds").value("total", 0.0))});
        };
        addPcl(results.first("pcl_region_growing", [&](const Json& r) {
                   return r.value("kind", "") == "quality" && r.value("case", "") == shape &&
                          number(r, "noise") == noise && r.value("tutorial", false);
               }),
               "PCL region growing, tutorial");
        const auto best = bestOfSweep(results, shape, noise);
        if (best) addPcl(best, "PCL region growing, best of sweep (" + pclParameters(*best) + ")");
    }
    return table.markdown();
}

/// Mean RI error and unlabeled fraction per method and noise, over the shapes.
std::string qualitySummaryTable(const Results& results)
{
    std::vector<double> noises;
    for (const Json& row : results.rows("quality")) {
        const double noise = number(row, "noise");
        if (std::find(noises.begin(), noises.end(), noise) == noises.end()) noises.push_back(noise);
    }
    std::vector<std::string> header{"method"};
    for (double noise : noises) {
        header.push_back("noise " + noiseLabel(noise) + ": RI error / GCE / unlabeled (vdbseg: before the cut)");
    }
    Table table(header);

    struct Mean
    {
        double ri = 0, gce = 0, unlabeled = 0;
        int n = 0;
        void add(double r, double g, double u) { ri += r, gce += g, unlabeled += u, ++n; }
        std::string text() const
        {
            if (n == 0) return "-";
            return format("%.4f", ri / n) + " / " + format("%.4f", gce / n) + " / " + percent(unlabeled / n);
        }
    };
    const auto addMethod = [&](const std::string& label, const std::function<std::optional<Json>(const std::string&, double)>& pick,
                               const char* unlabeledKey) {
        std::vector<std::string> cells{label};
        bool any = false;
        for (double noise : noises) {
            Mean mean;
            std::set<std::string> shapes;
            for (const Json& row : results.rows("quality")) {
                if (number(row, "noise") == noise) shapes.insert(row.value("shape", ""));
            }
            for (const std::string& shape : shapes) {
                const auto row = pick(shape, noise);
                if (row) mean.add(number(*row, "rand_index_error"), number(*row, "gce"), number(*row, unlabeledKey));
            }
            any = any || mean.n > 0;
            cells.push_back(mean.text());
        }
        if (any) table.add(cells);
    };
    for (const std::string mode : {"truth", "auto"}) {
        addMethod(mode == std::string("truth") ? "vdbseg, one seed per true part" : "vdbseg, automatic seeds",
                  [&](const std::string& shape, double noise) {
                      return results.first("quality", [&](const Json& r) {
                          return r.value("shape", "") == shape && number(r, "noise") == noise &&
                                 r.value("seeds", "") == mode;
                      });
                  },
                  "unlabeled_before_cut");
    }
    addMethod("PCL region growing, tutorial",
              [&](const std::string& shape, double noise) {
                  return results.first("pcl_region_growing", [&](const Json& r) {
                      return r.value("kind", "") == "quality" && r.value("case", "") == shape &&
                             number(r, "noise") == noise && r.value("tutorial", false);
                  });
              },
              "unlabeled");
    addMethod("PCL region growing, best of sweep per cloud",
              [&](const std::string& shape, double noise) { return bestOfSweep(results, shape, noise); },
              "unlabeled");
    return table.markdown();
}

std::string sweepTable(const Results& results)
{
    Table table({"smoothness", "curvature threshold", "mean RI error", "mean GCE", "mean Hamming",
                 "mean unlabeled", "worst RI error", "bunny: segments / unlabeled", "mean seconds (quality clouds)"});
    std::vector<std::pair<double, double>> sets;
    for (const Json& row : results.rows("pcl_region_growing", [](const Json& r) { return r.value("kind", "") == "quality"; })) {
        const std::pair<double, double> set{number(row, "smoothness_degrees"), number(row, "curvature_threshold")};
        if (std::find(sets.begin(), sets.end(), set) == sets.end()) sets.push_back(set);
    }
    for (const auto& [smoothness, curvature] : sets) {
        double ri = 0, gce = 0, hamming = 0, unlabeled = 0, time = 0, worst = 0;
        int n = 0;
        for (const Json& row : results.rows("pcl_region_growing", [&](const Json& r) {
                 return r.value("kind", "") == "quality" && number(r, "smoothness_degrees") == smoothness &&
                        number(r, "curvature_threshold") == curvature;
             })) {
            ri += number(row, "rand_index_error");
            worst = std::max(worst, number(row, "rand_index_error"));
            gce += number(row, "gce");
            hamming += number(row, "hamming");
            unlabeled += number(row, "unlabeled");
            time += row.at("seconds").value("total", 0.0);
            ++n;
        }
        const auto bunny = results.first("pcl_region_growing", [&](const Json& r) {
            return r.value("case", "") == kBunnyCase && number(r, "smoothness_degrees") == smoothness &&
                   number(r, "curvature_threshold") == curvature;
        });
        const bool tutorial = smoothness == 3.0 && curvature == 1.0;
        table.add({format("%g°", smoothness) + (tutorial ? " (tutorial)" : ""), format("%g", curvature),
                   format("%.4f", ri / n), format("%.4f", gce / n), format("%.4f", hamming / n),
                   percent(unlabeled / n), format("%.4f", worst),
                   bunny ? std::to_string(bunny->value("segments", 0)) + " / " + percent(number(*bunny, "unlabeled")) : "-",
                   seconds(time / n)});
    }
    return table.markdown();
}

std::string scansTable(const Results& results)
{
    const int threads = results.maxThreads();
    Table table({"scan", "points", "vdbseg seeds", "vdbseg read to write s", "vdbseg without I/O s",
                 "vdbseg segments", "vdbseg unlabeled before cut", "PCL (tutorial) s", "PCL segments",
                 "PCL unlabeled"});
    for (const std::string& name : results.cases("segmentation", [](const Json& r) { return r.value("kind", "") == "scan"; })) {
        const auto row = results.run(name, threads);
        if (!row) continue;
        const auto pcl = results.pclTutorial(name, "scan");
        const double total = stageSeconds(*row, "total");
        table.add({name, count(number(*row, "points")),
                   row->value("seed_mode", "") + " " + std::to_string(row->value("seeds", 0)), seconds(total),
                   seconds(total - stageSeconds(*row, "read") - stageSeconds(*row, "write")),
                   std::to_string(row->value("segments", 0)), percent(number(*row, "unlabeled_before_cut")),
                   pcl ? seconds(pcl->at("seconds").value("total", 0.0)) : "-",
                   pcl ? std::to_string(pcl->value("segments", 0)) : "-",
                   pcl ? percent(number(*pcl, "unlabeled")) : "-"});
    }
    return table.empty() ? "No scan was present in ../shared/data for this run.\n" : table.markdown();
}

std::string speedAgainstPclTable(const Results& results)
{
    const int threads = results.maxThreads();
    Table table({"case", "points", "vdbseg read to write s", "vdbseg without I/O s", "vdbseg peak MB",
                 "vdbseg RI error", "PCL normals s", "PCL region growing s", "PCL total s", "PCL peak MB",
                 "PCL RI error", "PCL unlabeled"});
    for (const std::string& name : results.cases("segmentation", [](const Json& r) { return r.value("kind", "") == "generated"; })) {
        const auto row = results.run(name, threads);
        const auto pcl = results.pclTutorial(name, "generated");
        if (!row) continue;
        const double total = stageSeconds(*row, "total");
        std::vector<std::string> cells{name, count(number(*row, "points")), seconds(total),
                                       seconds(total - stageSeconds(*row, "read") - stageSeconds(*row, "write")),
                                       format("%.0f", number(*row, "peak_mb")), error((*row)["rand_index_error"])};
        if (pcl) {
            const Json& s = pcl->at("seconds");
            for (const std::string& cell : {seconds(s.value("normals", 0.0)), seconds(s.value("region_growing", 0.0)),
                                            seconds(s.value("total", 0.0)), format("%.0f", number(*pcl, "peak_mb")),
                                            error((*pcl)["rand_index_error"]), percent(number(*pcl, "unlabeled"))}) {
                cells.push_back(cell);
            }
        } else {
            cells.insert(cells.end(), 6, "-");
        }
        table.add(cells);
    }
    return table.markdown();
}

std::string showcaseTable(const Results& results)
{
    Table table({"picture", "command", "seconds", "peak MB", "segments", "unlabeled before cut"});
    for (const Json& row : results.rows("showcase")) {
        std::string command;
        for (const Json& word : row.at("command")) {
            std::string text = fs::path(word.get<std::string>()).filename() == "vdb_segment" ? "vdb_segment" : word.get<std::string>();
            command += (command.empty() ? "" : " ") + text;
        }
        std::string segments = "-", unlabeled = "-";
        if (row.contains("report")) {
            const Json& report = row.at("report");
            segments = std::to_string(report.value("segments", 0));
            unlabeled = percent(report.value("unlabeled_before_cut", 0.0) / std::max(1.0, report.value("points", 1.0)));
        }
        table.add({row.value("name", ""), "`" + command + "`", seconds(number(row, "seconds")),
                   format("%.0f", number(row, "peak_mb")), segments, unlabeled});
    }
    return table.markdown();
}

const std::map<std::string, std::string (*)(const Results&)>& tableMakers()
{
    static const std::map<std::string, std::string (*)(const Results&)> makers{
        {"run", runTable},
        {"goals", goalsTable},
        {"stages", stagesTable},
        {"throughput", throughputTable},
        {"speed-vs-pcl", speedAgainstPclTable},
        {"quality", qualityTable},
        {"quality-summary", qualitySummaryTable},
        {"pcl-sweep", sweepTable},
        {"scans", scansTable},
        {"showcase", showcaseTable}};
    return makers;
}

/// @a text with every block <!-- bench:NAME --> ... <!-- /bench:NAME -->
/// filled with the table NAME.
std::string fillBlocks(const std::string& text, const Results& results, const fs::path& doc)
{
    static const std::regex open("<!-- bench:([a-z-]+) -->\n");
    std::string out;
    std::size_t position = 0;
    int blocks = 0;
    for (std::sregex_iterator it(text.begin(), text.end(), open), end; it != end; ++it) {
        const std::smatch& match = *it;
        const std::size_t begin = std::size_t(match.position(0));
        if (begin < position) continue;
        const std::string name = match[1];
        const auto maker = tableMakers().find(name);
        if (maker == tableMakers().end()) throw std::runtime_error(doc.string() + ": unknown table 'bench:" + name + "'");
        const std::string close = "<!-- /bench:" + name + " -->";
        const std::size_t closing = text.find(close, begin);
        if (closing == std::string::npos) throw std::runtime_error(doc.string() + ": 'bench:" + name + "' is not closed by " + close);
        out += text.substr(position, begin - position) + match.str(0) + maker->second(results);
        position = closing;
        ++blocks;
    }
    if (blocks == 0) throw std::runtime_error(doc.string() + ": no <!-- bench:NAME --> block");
    return out + text.substr(position);
}

int runTables(const std::vector<std::string>& arguments)
{
    fs::path resultsPath;
    std::vector<fs::path> docs;
    for (std::size_t i = 0; i < arguments.size(); ++i) {
        const std::string& arg = arguments[i];
        if (arg == "--results" && i + 1 < arguments.size()) resultsPath = arguments[++i];
        else if (arg == "--doc" && i + 1 < arguments.size()) docs.push_back(arguments[++i]);
        else throw UsageError("tables: unknown option " + arg);
    }
    if (resultsPath.empty() || docs.empty()) throw UsageError("tables needs --results and --doc");
    const Results results(Json::parse(readText(resultsPath)));
    for (const fs::path& doc : docs) {
        const std::string before = readText(doc);
        const std::string after = fillBlocks(before, results, doc);
        if (after != before) writeText(doc, after);
        std::printf("bench_report: %s %s\n", after != before ? "updated" : "unchanged", doc.string().c_str());
    }
    return 0;
}

} // namespace

int main(int argc, char** argv)
{
    const std::vector<std::string> arguments(argv + std::min(argc, 2), argv + argc);
    const std::string command = argc > 1 ? argv[1] : "";
    try {
        if (command == "time") return runTime(arguments);
        if (command == "collect") return runCollect(arguments);
        if (command == "tables") return runTables(arguments);
        throw UsageError(command.empty() ? "no command" : "unknown command " + command);
    } catch (const UsageError& e) {
        std::fprintf(stderr,
                     "bench_report: %s\n"
                     "usage: bench_report time --json OUT.jsonl --name NAME [--report REPORT.json] -- COMMAND...\n"
                     "       bench_report collect -o RESULTS.json [--set KEY=VALUE]... [--commands FILE] "
                     "[--records SECTION=FILE.jsonl]...\n"
                     "       bench_report tables --results RESULTS.json --doc FILE.md [--doc FILE.md]...\n",
                     e.what());
        return 2;
    } catch (const std::exception& e) {
        std::fprintf(stderr, "bench_report: %s\n", e.what());
        return 1;
    }
}
