// StagedFile and writeFileAtomically (AtomicFile.h): an output appears whole
// or not at all, and a writer handed a staged temporary writes it in place.
#include <vdbseg/AtomicFile.h>
#include <vdbseg/Error.h>
#include <vdbseg/WritePointCloud.h>

#include "TestSupport.h"

#include <gtest/gtest.h>

#include <fcntl.h>
#include <signal.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <filesystem>
#include <fstream>
#include <future>
#include <iterator>
#include <stdexcept>
#include <string>
#include <thread>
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


TEST(WriteBytesAtomically, AWriteCutShortIsAnErrorAndLeavesTheTarget)
{
    // Under the limit the content sits in the stream's buffer until close():
    // only a check after it sees the write fail.
    const TempDir dir;
    const fs::path target = dir.file("report.json");
    writeFileBytes(target, "earlier run");
    {
        const vdbseg::test::FileSizeLimit limit(100);
        try {
            vdbseg::writeBytesAtomically(target, std::string(1000, 'x'));
            ADD_FAILURE() << "a file cut at 100 bytes was written without an error";
        } catch (const vdbseg::Error& error) {
            EXPECT_NE(std::string(error.what()).find("report.json: cannot write (File too large)"),
                      std::string::npos)
                << error.what();
        }
    }
    EXPECT_EQ(readFileBytes(target), "earlier run");
    EXPECT_EQ(namesIn(dir.path()), std::vector<std::string>{"report.json"});
    vdbseg::writeBytesAtomically(target, "this run");
    EXPECT_EQ(readFileBytes(target), "this run");
}

/// Asks to stop from the start, or never.
class FixedInterrupter : public vdbseg::Interrupter
{
public:
    explicit FixedInterrupter(bool stop) : mStop(stop) {}
    bool wasInterrupted(int = -1) override { return mStop; }

private:
    bool mStop;
};

/// Opens @a fifo for reading (which lets a writer blocked in open() go on)
/// and reads it to its end.
std::string readFifo(const fs::path& fifo)
{
    std::ifstream in(fifo, std::ios::binary);
    return std::string(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
}

TEST(StagedFile, AStopRequestedBeforeAFifoHasAReaderEndsTheWait)
{
    // A stop that comes just before the commit's open() of a FIFO is no
    // signal during that call, so a blocking open() would wait for a reader
    // for ever; the commit asks the interrupter while it waits.
    const TempDir dir;
    const fs::path fifo = dir.file("out.fifo");
    ASSERT_EQ(::mkfifo(fifo.c_str(), 0600), 0);
    StagedFile staged(fifo);
    ASSERT_TRUE(staged.copiesIntoADevice());
    writeFileBytes(staged.temporaryPath(), "never read");
    FixedInterrupter stop(true);
    auto commit = std::async(std::launch::async, [&] { staged.commit(&stop); });
    const bool ended = commit.wait_for(std::chrono::seconds(10)) == std::future_status::ready;
    if (!ended) readFifo(fifo); // unblocks the commit, so that the test can end
    ASSERT_TRUE(ended) << "the commit still waited for a reader 10 s after the stop";
    EXPECT_THROW(commit.get(), vdbseg::InterruptedError);
}

TEST(StagedFile, AFifoGetsTheWholeContentOnceItsReaderComes)
{
    // More than a pipe's buffer (64 KiB): the copy blocks on the reader, as
    // it must once the FIFO is open (it was opened without blocking).
    const TempDir dir;
    const fs::path fifo = dir.file("out.fifo");
    ASSERT_EQ(::mkfifo(fifo.c_str(), 0600), 0);
    std::string content(1 << 20, '\0');
    for (std::size_t i = 0; i < content.size(); ++i) content[i] = static_cast<char>('a' + i % 23);
    StagedFile staged(fifo);
    writeFileBytes(staged.temporaryPath(), content);
    FixedInterrupter never(false);
    auto commit = std::async(std::launch::async, [&] { staged.commit(&never); });
    std::this_thread::sleep_for(std::chrono::milliseconds(100)); // the commit waits meanwhile
    EXPECT_EQ(commit.wait_for(std::chrono::seconds(0)), std::future_status::timeout);
    auto reader = std::async(std::launch::async, [&] { return readFifo(fifo); });
    // (A commit that never ends would hold the test at the future's end,
    // until the test's time limit.)
    ASSERT_EQ(commit.wait_for(std::chrono::seconds(30)), std::future_status::ready)
        << "the commit did not end once its reader came";
    if (reader.wait_for(std::chrono::seconds(5)) != std::future_status::ready) {
        // The commit never opened the FIFO: a writer that leaves at once
        // ends the reader, so that the test can end.
        ::close(::open(fifo.c_str(), O_WRONLY | O_NONBLOCK));
    }
    const std::string read = reader.get();
    commit.get();
    EXPECT_EQ(read.size(), content.size());
    EXPECT_TRUE(read == content);
}

TEST(StagedFile, ANamedDescriptorLeftNonBlockingGetsTheWholeContent)
{
    // /dev/fd/N is written into the descriptor as its opener left it; a
    // non-blocking pipe whose reader is slow must be waited for, not failed
    // with EAGAIN once its buffer is full.
    int ends[2];
    ASSERT_EQ(::pipe(ends), 0);
    ASSERT_EQ(::fcntl(ends[1], F_SETFL, ::fcntl(ends[1], F_GETFL) | O_NONBLOCK), 0);
    const std::string content(1 << 20, 'n');
    auto reader = std::async(std::launch::async, [&] {
        std::string read;
        char chunk[8192];
        for (ssize_t got; (got = ::read(ends[0], chunk, sizeof chunk)) > 0;) {
            read.append(chunk, static_cast<std::size_t>(got));
            std::this_thread::sleep_for(std::chrono::microseconds(200));
        }
        return read;
    });
    {
        StagedFile staged("/dev/fd/" + std::to_string(ends[1]));
        ASSERT_TRUE(staged.copiesIntoADevice());
        writeFileBytes(staged.temporaryPath(), content);
        try {
            staged.commit();
        } catch (const vdbseg::Error& error) {
            ADD_FAILURE() << error.what();
        }
    }
    ::close(ends[1]);
    EXPECT_TRUE(reader.get() == content);
    ::close(ends[0]);
}

TEST(StagedFile, AReaderThatLeavesIsAnErrorNotTheEndOfTheProcess)
{
    // Without SIGPIPE held off, the write after the reader left would kill
    // the process (and this test with it) before any error could be
    // reported and the temporaries removed.
    const TempDir dir;
    const fs::path fifo = dir.file("out.fifo");
    ASSERT_EQ(::mkfifo(fifo.c_str(), 0600), 0);
    StagedFile staged(fifo);
    writeFileBytes(staged.temporaryPath(), std::string(1 << 20, 'x'));
    auto reader = std::async(std::launch::async, [&] {
        const int descriptor = ::open(fifo.c_str(), O_RDONLY);
        char first[16];
        const bool read = descriptor >= 0 && ::read(descriptor, first, sizeof first) > 0;
        if (descriptor >= 0) ::close(descriptor); // leaves after 16 bytes
        return read;
    });
    FixedInterrupter never(false);
    try {
        staged.commit(&never);
        ADD_FAILURE() << "the commit did not see its reader leave";
    } catch (const vdbseg::Error& error) {
        EXPECT_NE(std::string(error.what()).find("Broken pipe"), std::string::npos) << error.what();
    }
    EXPECT_TRUE(reader.get());
    sigset_t pending;
    ASSERT_EQ(sigpending(&pending), 0);
    EXPECT_FALSE(sigismember(&pending, SIGPIPE)) << "a SIGPIPE was left pending";
}

} // namespace
