// StagedFile and writeFileAtomically (AtomicFile.h): an output appears whole
// or not at all, and a writer handed a staged temporary writes it in place.
#include <vdbseg/AtomicFile.h>
#include <vdbseg/Error.h>
#include <vdbseg/WritePointCloud.h>

#include "TestSupport.h"

#include <gtest/gtest.h>

#include <sys/stat.h>

#include <algorithm>
#include <filesystem>
#include <stdexcept>
#include <string>
#include <vector>

namespace {

namespace fs = std::filesystem;
using vdbseg::StagedFile;
using vdbseg::test::readFileBytes;
using vdbseg::test::TempDir;
using vdbseg::test::writeFileBytes;

std::vector<std::string> namesIn(const fs::path& folder)
{
    std::vector<std::string> names;
    for (const auto& entry : fs::directory_iterator(folder)) names.push_back(entry.path().filename().string());
    std::sort(names.begin(), names.end());
    return names;
}

TEST(StagedFile, CommitReplacesTheTargetAndDroppingItLeavesTheTargetAsItWas)
{
    const TempDir dir;
    const fs::path target = dir.file("out.txt");
    writeFileBytes(target, "earlier run");
    {
        StagedFile dropped(target);
        writeFileBytes(dropped.temporaryPath(), "half");
        EXPECT_EQ(dropped.temporaryPath().parent_path(), dir.path());
    }
    EXPECT_EQ(readFileBytes(target), "earlier run");
    EXPECT_EQ(namesIn(dir.path()), std::vector<std::string>{"out.txt"});

    StagedFile staged(target);
    writeFileBytes(staged.temporaryPath(), "this run");
    EXPECT_EQ(readFileBytes(target), "earlier run");
    staged.commit();
    EXPECT_EQ(readFileBytes(target), "this run");
    EXPECT_EQ(namesIn(dir.path()), std::vector<std::string>{"out.txt"});
}

TEST(WriteFileAtomically, AFailedWriteLeavesTheTargetAndNoTemporary)
{
    const TempDir dir;
    const fs::path target = dir.file("out.txt");
    writeFileBytes(target, "earlier run");
    EXPECT_THROW(vdbseg::writeFileAtomically(target,
                                             [](const fs::path& temporary) {
                                                 writeFileBytes(temporary, "half");
                                                 throw std::runtime_error("disk full");
                                             }),
                 std::runtime_error);
    EXPECT_EQ(readFileBytes(target), "earlier run");
    EXPECT_EQ(namesIn(dir.path()), std::vector<std::string>{"out.txt"});
}

// A caller that stages its outputs hands the writers the temporaries: they
// write those in place (no second temporary, no second rename), so that an
// error names the file the caller knows and the caller's commit decides.
TEST(WriteFileAtomically, WritesAStagedTemporaryInPlace)
{
    const TempDir dir;
    const fs::path target = dir.file("cloud.ply");
    StagedFile staged(target);
    fs::path handed;
    vdbseg::writeFileAtomically(staged.temporaryPath(), [&](const fs::path& temporary) {
        handed = temporary;
        writeFileBytes(temporary, "content");
    });
    EXPECT_EQ(handed, staged.temporaryPath());
    EXPECT_FALSE(fs::exists(target));

    // The library's writers go through it too: the file keeps its inode,
    // which a second temporary renamed over it would have replaced.
    const auto inode = [](const fs::path& path) {
        struct stat status {};
        return ::stat(path.c_str(), &status) == 0 ? status.st_ino : ino_t(0);
    };
    const ino_t before = inode(staged.temporaryPath());
    ASSERT_NE(before, ino_t(0));
    vdbseg::PointCloud cloud;
    cloud.positions = {{0, 0, 0}, {1, 0, 0}};
    vdbseg::writePly(cloud, staged.temporaryPath());
    EXPECT_EQ(inode(staged.temporaryPath()), before);
    EXPECT_EQ(namesIn(dir.path()), std::vector<std::string>{staged.temporaryPath().filename().string()});
    staged.commit();
    EXPECT_EQ(namesIn(dir.path()), std::vector<std::string>{"cloud.ply"});

    // Once committed, the temporary's name is an ordinary target again.
    const fs::path former = dir.file(staged.temporaryPath().filename().string());
    vdbseg::writeFileAtomically(former, [&](const fs::path& temporary) {
        handed = temporary;
        writeFileBytes(temporary, "x");
    });
    EXPECT_NE(handed, former);
    EXPECT_EQ(readFileBytes(former), "x");

    // So is the name of one dropped without a commit.
    fs::path droppedName;
    {
        const StagedFile dropped(dir.file("other.txt"));
        droppedName = dropped.temporaryPath();
    }
    vdbseg::writeFileAtomically(droppedName, [&](const fs::path& temporary) {
        handed = temporary;
        writeFileBytes(temporary, "y");
    });
    EXPECT_NE(handed, droppedName);
    EXPECT_EQ(readFileBytes(droppedName), "y");
}

} // namespace
