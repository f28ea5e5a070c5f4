// The one output writer (host/common/atomic_file.h): what is at the output
// path is never destroyed by mistake (devices, FIFOs, links), temporaries
// never outlive a write (errors, signals, a killed process), and several
// outputs are written all or none.
#include "host/common/atomic_file.h"

#include <gtest/gtest.h>
#include <signal.h>
#include <sys/socket.h>
#include <sys/stat.h>
#include <sys/sysmacros.h>
#include <sys/un.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <string>
#include <thread>

#include "host/common/error.h"

namespace fracvol {
namespace {

namespace fs = std::filesystem;

class AtomicFileTest : public ::testing::Test {
protected:
    void SetUp() override {
        dir_ = fs::temp_directory_path() / ("fracvol_atomic_" + std::to_string(getpid()) + "_" +
                                            ::testing::UnitTest::GetInstance()->current_test_info()->name());
        fs::remove_all(dir_);
        fs::create_directories(dir_);
    }
    void TearDown() override { fs::remove_all(dir_); }
    fs::path path(const std::string& name) const { return dir_ / name; }
    // Every name in the directory but the expected ones, e.g. a temporary left behind.
    std::vector<std::string> namesExcept(std::initializer_list<std::string> expected) const {
        std::vector<std::string> out;
        for (const auto& e : fs::directory_iterator(dir_)) {
            const std::string n = e.path().filename().string();
            if (std::find(expected.begin(), expected.end(), n) == expected.end()) out.push_back(n);
        }
        return out;
    }
    fs::path dir_;
};

std::string readAll(const fs::path& p) {
    std::ifstream in(p, std::ios::binary);
    return {std::istreambuf_iterator<char>(in), {}};
}

TEST_F(AtomicFileTest, WritesAndReplacesARegularFileLeavingNoTemporary) {
    writeTextFileAtomically(path("a.json"), "test", "one");
    writeTextFileAtomically(path("a.json"), "test", "two");
    EXPECT_EQ(readAll(path("a.json")), "two");
    EXPECT_TRUE(namesExcept({"a.json"}).empty());
}

// As root, `--stats-json /dev/null` used to replace /dev/null with a regular file. The test
// writes to a node of its own (the null device's numbers, mknod as root) so that a regression
// cannot destroy the machine's /dev/null; without root, /dev/null itself (which only root could
// replace).
TEST_F(AtomicFileTest, ACharacterDeviceIsWrittenThroughNotReplaced) {
    fs::path device = path("null");
    if (::mknod(device.c_str(), S_IFCHR | 0666, makedev(1, 3)) != 0) device = "/dev/null";
    writeTextFileAtomically(device, "--stats-json", "{}\n");
    checkCanCreateBeside(device, "--stats-json");
    struct stat st {};
    ASSERT_EQ(::lstat(device.c_str(), &st), 0);
    EXPECT_TRUE(S_ISCHR(st.st_mode)) << device << " is no longer a character device";
    // a link to the device is followed to it
    fs::create_symlink(device, path("null_link"));
    writeTextFileAtomically(path("null_link"), "test", "x");
    EXPECT_TRUE(fs::is_symlink(path("null_link")));
    ASSERT_EQ(::lstat(device.c_str(), &st), 0);
    EXPECT_TRUE(S_ISCHR(st.st_mode)) << device << " is no longer a character device";
    EXPECT_TRUE(namesExcept({"null_link", "null"}).empty());
}

TEST_F(AtomicFileTest, AFifoIsWrittenThroughToItsReader) {
    ASSERT_EQ(::mkfifo(path("pipe").c_str(), 0600), 0);
    std::string received;
    std::thread reader([&] { received = readAll(path("pipe")); });
    writeTextFileAtomically(path("pipe"), "test", "through the pipe");
    reader.join();
    EXPECT_EQ(received, "through the pipe");
    struct stat st {};
    ASSERT_EQ(::lstat(path("pipe").c_str(), &st), 0);
    EXPECT_TRUE(S_ISFIFO(st.st_mode)) << "the FIFO was replaced";
}

// Documented choice: a symbolic link is followed, its target replaced atomically, the link kept.
TEST_F(AtomicFileTest, ASymbolicLinkIsFollowedAndKept) {
    std::ofstream(path("target.txt")) << "old";
    fs::create_symlink("target.txt", path("link.txt"));
    fs::create_symlink("link.txt", path("link_to_link.txt"));
    writeTextFileAtomically(path("link_to_link.txt"), "test", "new");
    EXPECT_TRUE(fs::is_symlink(path("link.txt")));
    EXPECT_TRUE(fs::is_symlink(path("link_to_link.txt")));
    EXPECT_EQ(readAll(path("target.txt")), "new");
    // a dangling link names the file to create
    fs::create_symlink("made.txt", path("dangling"));
    writeTextFileAtomically(path("dangling"), "test", "made");
    EXPECT_TRUE(fs::is_symlink(path("dangling")));
    EXPECT_EQ(readAll(path("made.txt")), "made");
    // a loop is an error, not a hang
    fs::create_symlink("loop_b", path("loop_a"));
    fs::create_symlink("loop_a", path("loop_b"));
    EXPECT_THROW(writeTextFileAtomically(path("loop_a"), "test", "x"), InputError);
}

TEST_F(AtomicFileTest, DirectoriesAndSocketsAreRefusedBeforeWriting) {
    fs::create_directory(path("d"));
    try {
        checkCanCreateBeside(path("d"), "--stats-json");
        FAIL() << "a directory was accepted";
    } catch (const InputError& e) {
        EXPECT_NE(std::string(e.what()).find("--stats-json '" + path("d").string() + "': is a directory"),
                  std::string::npos)
            << e.what();
    }
    const int fd = ::socket(AF_UNIX, SOCK_STREAM, 0);
    ASSERT_GE(fd, 0);
    sockaddr_un addr{};
    addr.sun_family = AF_UNIX;
    const std::string sock = path("s").string();
    ASSERT_LT(sock.size(), sizeof addr.sun_path);
    std::memcpy(addr.sun_path, sock.c_str(), sock.size() + 1);
    ASSERT_EQ(::bind(fd, reinterpret_cast<sockaddr*>(&addr), sizeof addr), 0);
    EXPECT_THROW(writeTextFileAtomically(path("s"), "test", "x"), InputError);
    ::close(fd);
    EXPECT_TRUE(namesExcept({"d", "s"}).empty());
}

// A 255-byte name is legal; its temporary must fit too.
TEST_F(AtomicFileTest, TheLongestLegalNameCanBeWritten) {
    const std::string name = std::string(251, 'n') + ".png";
    ASSERT_EQ(name.size(), 255u);
    writeTextFileAtomically(path(name), "output", "long");
    EXPECT_EQ(readAll(path(name)), "long");
    EXPECT_TRUE(namesExcept({name}).empty());
}

// After SIGKILL nothing could remove the temporary; the next write of the name removes those of
// processes that no longer exist, and leaves a live process's alone.
TEST_F(AtomicFileTest, TemporariesOfDeadProcessesAreRemovedByTheNextWrite) {
    const pid_t child = fork();
    if (child == 0) _exit(0);
    ASSERT_GT(child, 0);
    ASSERT_EQ(waitpid(child, nullptr, 0), child);  // now a PID with no process (until reused)
    const std::string dead = ".out.json.tmp-" + std::to_string(child) + "-0";
    const std::string live = ".out.json.tmp-" + std::to_string(getppid()) + "-3";
    const std::string other = ".other.json.tmp-" + std::to_string(child) + "-0";
    for (const auto& n : {dead, live, other}) std::ofstream(path(n)) << "partial";
    writeTextFileAtomically(path("out.json"), "test", "done");
    EXPECT_FALSE(fs::exists(path(dead)));
    EXPECT_TRUE(fs::exists(path(live))) << "a live process's temporary was removed";
    EXPECT_TRUE(fs::exists(path(other))) << "another output's temporary was removed";
}

// SIGTERM (and INT, HUP) while a temporary is open: the handler removes it, then the signal
// ends the process as it would have.
TEST_F(AtomicFileTest, ATerminatedWriterLeavesNeitherTheFileNorATemporary) {
    for (int sig : {SIGTERM, SIGINT, SIGHUP}) {
        int ready[2];
        ASSERT_EQ(pipe(ready), 0);
        const pid_t child = fork();
        if (child == 0) {
            close(ready[0]);
            // as in a foreground process (a background shell job ignores SIGINT)
            for (int s : {SIGTERM, SIGINT, SIGHUP}) signal(s, SIG_DFL);
            alarm(60);  // never hangs the suite, whatever happens
            try {
                writeFileAtomically(path("big.exr"), "output", [&](std::FILE* f, const fs::path&) {
                    std::fputs("half of an image", f);
                    std::fflush(f);
                    (void)!write(ready[1], "w", 1);  // the temporary exists and holds bytes
                    for (;;) pause();
                });
            } catch (...) {
            }
            _exit(3);
        }
        ASSERT_GT(child, 0);
        close(ready[1]);
        char c = 0;
        ASSERT_EQ(read(ready[0], &c, 1), 1);
        close(ready[0]);
        EXPECT_FALSE(namesExcept({}).empty()) << "the child's temporary should exist while it writes";
        kill(child, sig);
        int status = 0;
        ASSERT_EQ(waitpid(child, &status, 0), child);
        EXPECT_TRUE(WIFSIGNALED(status) && WTERMSIG(status) == sig) << "signal " << sig << ": status " << status;
        EXPECT_TRUE(namesExcept({}).empty()) << "signal " << sig << " left " << namesExcept({}).front();
    }
}

// topology --dot ok --json /proc/x used to leave the .dot and fail.
TEST_F(AtomicFileTest, SeveralOutputsAreWrittenAllOrNone) {
    std::ofstream(path("g.dot")) << "old graph";
    EXPECT_THROW(writeTextFilesTogether({{path("g.dot"), "--dot", "new graph"},
                                         {path("missing_dir") / "g.json", "--json", "{}"}}),
                 InputError);
    EXPECT_EQ(readAll(path("g.dot")), "old graph");
    EXPECT_TRUE(namesExcept({"g.dot"}).empty());
    writeTextFilesTogether({{path("g.dot"), "--dot", "new graph"}, {path("g.json"), "--json", "{}"}});
    EXPECT_EQ(readAll(path("g.dot")), "new graph");
    EXPECT_EQ(readAll(path("g.json")), "{}");
}

}  // namespace
}  // namespace fracvol
