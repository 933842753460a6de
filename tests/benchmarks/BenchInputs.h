// What the benchmark programs run on, shared so that vdbseg and its peers see
// the same points: the real scans of ../shared/data (or $VDBSEG_DATA_DIR)
// with the seeds each one is segmented from. A scan that is absent is
// skipped with one line, never an error.
#pragma once

#include <vdbseg/Seeds.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <string>
#include <vector>

namespace vdbseg::bench {

/// A real scan and where its seeds come from.
struct ScanInput
{
    std::filesystem::path file;
    std::filesystem::path seedsFile; ///< empty: automatic seeds (one per flat region)

    std::string name() const { return file.filename().string(); }
    std::string seedMode() const { return seedsFile.empty() ? "auto" : "file"; }
    SeedSpec seeds() const
    {
        SeedSpec spec;
        if (seedsFile.empty()) spec.automatic = parseAutoSeeds("auto");
        else spec.explicitSeeds = readSeedsFile(seedsFile);
        return spec;
    }
};

/// Where the scans are: $VDBSEG_DATA_DIR, else @a defaultFolder.
inline std::filesystem::path sharedDataFolder(const std::filesystem::path& defaultFolder)
{
    const char* folder = std::getenv("VDBSEG_DATA_DIR");
    return folder && *folder ? std::filesystem::path(folder) : defaultFolder;
}

/// The scans the suite runs on by default, those present in @a folder: the
/// bunny from the 12 seeds of @a bunnySeeds, and single-file scans with
/// automatic seeds (the raw range images of the bunny and the dragon need a
/// registration first, so they are not used).
inline std::vector<ScanInput> defaultScans(const std::filesystem::path& folder,
                                           const std::filesystem::path& bunnySeeds)
{
    const std::vector<ScanInput> wanted{{folder / "bun_zipper.ply", bunnySeeds},
                                        {folder / "armadillo_pts38k.ply", {}},
                                        {folder / "horse.ply", {}},
                                        {folder / "nefertiti.obj", {}},
                                        {folder / "igea.ply", {}}};
    std::vector<ScanInput> present;
    for (const ScanInput& scan : wanted) {
        std::error_code error;
        if (std::filesystem::is_regular_file(scan.file, error)) present.push_back(scan);
        else std::printf("(scan %s not present: skipped)\n", scan.file.string().c_str());
    }
    return present;
}

/// One --scan argument: "FILE" (automatic seeds) or "FILE:SEEDS" with SEEDS
/// a seeds file (readSeedsFile()) or "auto".
inline ScanInput parseScanArgument(const std::string& text)
{
    const std::size_t colon = text.rfind(':');
    if (colon == std::string::npos) return {text, {}};
    const std::string seeds = text.substr(colon + 1);
    return {text.substr(0, colon), seeds == "auto" ? std::filesystem::path() : std::filesystem::path(seeds)};
}

/// The scans of a program's --scan arguments: none given, the default scans
/// present (defaultScans()); "none", no scan; else each parseScanArgument().
inline std::vector<ScanInput> resolveScans(const std::vector<std::string>& arguments,
                                           const std::filesystem::path& defaultFolder,
                                           const std::filesystem::path& bunnySeeds)
{
    if (arguments.empty()) return defaultScans(sharedDataFolder(defaultFolder), bunnySeeds);
    std::vector<ScanInput> scans;
    for (const std::string& argument : arguments) {
        if (argument != "none") scans.push_back(parseScanArgument(argument));
    }
    return scans;
}

} // namespace vdbseg::bench
