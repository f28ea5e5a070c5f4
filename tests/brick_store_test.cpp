// The brick store (host/lod/brick_store.h): bricks come back byte for byte; a damaged, foreign
// or stale file is never returned but reported once, removed and made again; concurrent writers
// (threads and processes) leave complete bricks and no temporaries; bad store directories are
// input errors, failed writes runtime errors that leave nothing behind.
#include "host/lod/brick_store.h"

#include <gtest/gtest.h>
#include <signal.h>
#include <sys/resource.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>
#include <zlib.h>

#include <algorithm>
#include <atomic>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <functional>
#include <iterator>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "host/common/error.h"

namespace fracvol::lod {
namespace {

namespace fs = std::filesystem;
using Bytes = std::vector<std::uint8_t>;

constexpr std::size_t kHeader = 64;
const std::string kKey = "fractal=julia c=(-0.2,0.8,0,0) iterations=12 brick=16 apron=1 payload=v1";

// Deterministic bytes that differ between bricks, sizes and variants.
Bytes payloadFor(const BrickKey& k, std::size_t n, std::uint64_t variant = 0) {
    std::uint64_t s = variant * 0x9e3779b97f4a7c15ull ^
                      (static_cast<std::uint64_t>(k.x) * 31 + static_cast<std::uint64_t>(k.y) * 131 +
                       static_cast<std::uint64_t>(k.z) * 1031 + static_cast<std::uint64_t>(k.level) * 7 + n);
    Bytes v(n);
    for (auto& b : v) {
        s = s * 6364136223846793005ull + 1442695040888963407ull;
        b = static_cast<std::uint8_t>(s >> 56);
    }
    return v;
}

std::string describe(const BrickKey& k) {
    return "L" + std::to_string(k.level) + " " + std::to_string(k.x) + "," + std::to_string(k.y) + "," +
           std::to_string(k.z);
}

Bytes readFile(const fs::path& p) {
    std::ifstream in(p, std::ios::binary);
    return {std::istreambuf_iterator<char>(in), {}};
}
void writeFile(const fs::path& p, const Bytes& b) {
    std::ofstream out(p, std::ios::binary | std::ios::trunc);
    out.write(reinterpret_cast<const char*>(b.data()), static_cast<std::streamsize>(b.size()));
}

// Every temporary (".NAME.tmp-...") anywhere under dir.
std::vector<std::string> temporariesUnder(const fs::path& dir) {
    std::vector<std::string> out;
    for (const auto& e : fs::recursive_directory_iterator(dir))
        if (e.path().filename().string().find(".tmp-") != std::string::npos) out.push_back(e.path().string());
    return out;
}

std::size_t bricksUnder(const fs::path& dir) {
    std::size_t n = 0;
    for (const auto& e : fs::recursive_directory_iterator(dir)) n += e.path().extension() == ".fvb";
    return n;
}

class BrickStoreTest : public ::testing::Test {
protected:
    void SetUp() override {
        char name[] = "/tmp/fracvol_brick_store_XXXXXX";
        ASSERT_NE(::mkdtemp(name), nullptr) << std::strerror(errno);
        root_ = name;
    }
    void TearDown() override {
        std::error_code ignored;
        fs::remove_all(root_, ignored);
    }
    // A store whose warnings are collected in warnings_ (kept by the fixture: stores do not move).
    BrickStore& open(const std::string& key = kKey, BrickStoreOptions options = {}) {
        stores_.push_back(std::make_unique<BrickStore>(root_ / "store", key, options));
        stores_.back()->setWarningSink([this](const std::string& line) {
            const std::lock_guard lock(warnings_mutex_);
            warnings_.push_back(line);
        });
        return *stores_.back();
    }
    void write(BrickStore& store, const BrickKey& k, const Bytes& b) { store.write(k, b.data(), b.size()); }

    // Damages the stored file of a brick with `damage`, then: the read is absent, counted as
    // rejected, warned about once naming the file and `why`; the file is gone; reading again is
    // a plain miss without a warning; and the brick can be written and read again.
    void expectRejected(const std::function<void(BrickStore&, const BrickKey&, const fs::path&)>& damage,
                        const std::string& why, std::size_t read_bytes = 1000) {
        BrickStore& store = open();
        const BrickKey k{2, 1ll << 40, 7, (1ll << 40) - 1};
        write(store, k, payloadFor(k, 1000));
        const fs::path file = store.pathOf(k);
        damage(store, k, file);
        const BrickStore::Stats before = store.stats();
        EXPECT_FALSE(store.read(k, read_bytes).has_value()) << "a damaged brick was returned";
        EXPECT_EQ(store.stats().rejected, before.rejected + 1);
        EXPECT_EQ(store.stats().reads_hit, before.reads_hit);
        ASSERT_EQ(warnings_.size(), 1u);
        EXPECT_NE(warnings_[0].find(file.string()), std::string::npos) << warnings_[0];
        EXPECT_NE(warnings_[0].find(why), std::string::npos) << warnings_[0];
        EXPECT_EQ(warnings_[0].find('\n'), std::string::npos) << warnings_[0];
        EXPECT_FALSE(fs::exists(file)) << "the rejected file was not removed";

        EXPECT_FALSE(store.read(k, read_bytes).has_value());
        EXPECT_EQ(store.stats().reads_missing, before.reads_missing + 1);
        EXPECT_EQ(warnings_.size(), 1u) << "warned twice about one file";

        const Bytes fresh = payloadFor(k, read_bytes, 9);
        write(store, k, fresh);
        const auto back = store.read(k, read_bytes);
        ASSERT_TRUE(back.has_value());
        EXPECT_EQ(*back, fresh);
        EXPECT_EQ(warnings_.size(), 1u);
        EXPECT_TRUE(temporariesUnder(root_).empty());
    }

    fs::path root_;
    std::vector<std::unique_ptr<BrickStore>> stores_;
    std::mutex warnings_mutex_;
    std::vector<std::string> warnings_;
};

TEST_F(BrickStoreTest, BricksOfSeveralLevelsAndLargeCoordinatesRoundTrip) {
    const std::vector<std::pair<BrickKey, std::size_t>> bricks = {
        {{0, 0, 0, 0}, 4096},
        {{0, 1, 2, 3}, 4096},
        {{0, 3, 2, 1}, 4096},  // the same coordinates in another order: another brick
        {{1, 1, 2, 3}, 4096},  // the same coordinates on another level: another brick
        {{7, (1ll << 40) + 5, (1ll << 40) - 1, 123456789012ll}, 17},
        {{40, 0, 1ll << 41, 0}, 1},
        {{3, 9, 9, 9}, 0},
        {{0, 5, 5, 5}, 300000},
    };
    {
        BrickStore& store = open();
        for (const auto& [k, n] : bricks) write(store, k, payloadFor(k, n));
        EXPECT_EQ(store.stats().writes, bricks.size());
    }
    BrickStore& store = open();  // another store object, as a later process would have
    std::uint64_t bytes = 0;
    for (const auto& [k, n] : bricks) {
        const auto back = store.read(k, n);
        ASSERT_TRUE(back.has_value()) << describe(k);
        EXPECT_EQ(*back, payloadFor(k, n)) << describe(k);
        bytes += n;
    }
    EXPECT_EQ(store.stats().reads_hit, bricks.size());
    EXPECT_EQ(store.stats().bytes_read, bytes);
    EXPECT_EQ(store.stats().rejected, 0u);
    EXPECT_EQ(bricksUnder(root_), bricks.size());
    // rewriting replaces
    const BrickKey k = bricks[1].first;
    write(store, k, payloadFor(k, 4096, 1));
    EXPECT_EQ(store.read(k, 4096), payloadFor(k, 4096, 1));
    EXPECT_TRUE(warnings_.empty());
    EXPECT_TRUE(temporariesUnder(root_).empty());
}

TEST_F(BrickStoreTest, AnAbsentBrickIsNullopt) {
    BrickStore& store = open();
    EXPECT_FALSE(store.read({0, 1, 2, 3}, 64).has_value());
    EXPECT_FALSE(store.read({5, 1ll << 40, 0, 0}, 64).has_value());
    EXPECT_EQ(store.stats().reads_missing, 2u);
    EXPECT_EQ(store.stats().rejected, 0u);
    EXPECT_TRUE(warnings_.empty());
}

TEST_F(BrickStoreTest, NegativeLevelsAndCoordinatesAreRefused) {
    BrickStore& store = open();
    const Bytes b(8, 1);
    for (const BrickKey k :
         {BrickKey{-1, 0, 0, 0}, BrickKey{0, -1, 0, 0}, BrickKey{0, 0, -1, 0}, BrickKey{0, 0, 0, -5}}) {
        EXPECT_THROW(store.write(k, b.data(), b.size()), std::invalid_argument) << describe(k);
        EXPECT_THROW((void)store.read(k, b.size()), std::invalid_argument) << describe(k);
    }
}

TEST_F(BrickStoreTest, ACorruptPayloadByteIsRejected) {
    expectRejected(
        [](BrickStore&, const BrickKey&, const fs::path& f) {
            Bytes b = readFile(f);
            b[kHeader + 500] ^= 0x10;
            writeFile(f, b);
        },
        "payload checksum");
}

TEST_F(BrickStoreTest, ACorruptHeaderByteIsRejected) {
    expectRejected(
        [](BrickStore&, const BrickKey&, const fs::path& f) {
            Bytes b = readFile(f);
            b[30] ^= 0x01;  // in x: the header's checksum no longer holds
            writeFile(f, b);
        },
        "header checksum");
}

TEST_F(BrickStoreTest, AFileWithoutTheMagicIsRejected) {
    expectRejected(
        [](BrickStore&, const BrickKey&, const fs::path& f) {
            Bytes b = readFile(f);
            b[0] = 'X';
            writeFile(f, b);
        },
        "magic");
}

TEST_F(BrickStoreTest, AnotherFormatVersionIsRejected) {
    expectRejected(
        [](BrickStore&, const BrickKey&, const fs::path& f) {
            Bytes b = readFile(f);
            b[8] = 2;
            writeFile(f, b);
        },
        "format version 2");
}

TEST_F(BrickStoreTest, ATruncatedFileIsRejected) {
    expectRejected([](BrickStore&, const BrickKey&, const fs::path& f) { fs::resize_file(f, kHeader + 400); },
                   "truncated");
}

TEST_F(BrickStoreTest, AFileCutInsideTheHeaderIsRejected) {
    expectRejected([](BrickStore&, const BrickKey&, const fs::path& f) { fs::resize_file(f, 20); }, "truncated");
}

TEST_F(BrickStoreTest, TrailingBytesAreRejected) {
    expectRejected(
        [](BrickStore&, const BrickKey&, const fs::path& f) {
            Bytes b = readFile(f);
            b.push_back(0);
            writeFile(f, b);
        },
        "too long");
}

TEST_F(BrickStoreTest, AFileOfAnotherSourceKeyCopiedInPlaceIsRejected) {
    expectRejected(
        [this](BrickStore&, const BrickKey& k, const fs::path& f) {
            BrickStore other(root_ / "store", kKey + " (but 13 iterations)");
            const Bytes b = payloadFor(k, 1000, 3);
            other.write(k, b.data(), b.size());
            fs::copy_file(other.pathOf(k), f, fs::copy_options::overwrite_existing);
        },
        "another source key");
}

TEST_F(BrickStoreTest, AFileOfAnotherBrickMovedInPlaceIsRejected) {
    expectRejected(
        [this](BrickStore& store, const BrickKey& k, const fs::path& f) {
            const BrickKey neighbour{k.level, k.x + 1, k.y, k.z};
            write(store, neighbour, payloadFor(neighbour, 1000));
            fs::rename(store.pathOf(neighbour), f);
        },
        "holds brick");
}

TEST_F(BrickStoreTest, AWrongPayloadSizeIsRejected) {
    expectRejected([](BrickStore&, const BrickKey&, const fs::path&) {}, "payload of 1000 bytes, expected 1200", 1200);
}

// Threads that find the same bad file at once: every read is absent, one warning in all.
TEST_F(BrickStoreTest, ABadFileIsReportedOnceToConcurrentReaders) {
    BrickStore& store = open();
    const BrickKey k{0, 4, 5, 6};
    write(store, k, payloadFor(k, 100000));
    Bytes b = readFile(store.pathOf(k));
    b.back() ^= 0xff;
    writeFile(store.pathOf(k), b);
    std::vector<std::thread> readers;
    std::atomic<int> returned{0}, waiting{8};
    for (int t = 0; t < 8; ++t) {
        readers.emplace_back([&] {
            for (--waiting; waiting.load() > 0;) std::this_thread::yield();  // all read at once
            try {
                returned += store.read(k, 100000).has_value();
            } catch (const std::exception&) {
                returned += 100;  // a RuntimeError: a failure of the test, not the end of the binary
            }
        });
    }
    for (auto& t : readers) t.join();
    EXPECT_EQ(returned.load(), 0);
    EXPECT_GE(store.stats().rejected, 1u);
    EXPECT_EQ(store.stats().rejected + store.stats().reads_missing, 8u);
    EXPECT_EQ(warnings_.size(), 1u);
}

TEST_F(BrickStoreTest, TheDefaultSinkWritesOneLineToStderr) {
    BrickStore store(root_ / "store", kKey);
    const BrickKey k{0, 1, 1, 1};
    write(store, k, payloadFor(k, 10));
    fs::resize_file(store.pathOf(k), 30);
    ::testing::internal::CaptureStderr();
    (void)store.read(k, 10);
    const std::string err = ::testing::internal::GetCapturedStderr();
    EXPECT_EQ(err.rfind("fracvol: ", 0), 0u) << err;
    EXPECT_NE(err.find(store.pathOf(k).string()), std::string::npos) << err;
    EXPECT_EQ(std::count(err.begin(), err.end(), '\n'), 1) << err;
}

// Something that is no file (and, as root, a directory is the one thing unlink refuses): every
// read is rejected, the warning comes once.
TEST_F(BrickStoreTest, WhatCannotBeRemovedIsReportedOnlyOnce) {
    BrickStore& store = open();
    const BrickKey k{0, 6, 6, 6};
    fs::create_directories(store.pathOf(k) / "inside");
    EXPECT_FALSE(store.read(k, 10).has_value());
    EXPECT_FALSE(store.read(k, 10).has_value());
    EXPECT_EQ(store.stats().rejected, 2u);
    ASSERT_EQ(warnings_.size(), 1u);
    EXPECT_NE(warnings_[0].find("not a regular file"), std::string::npos) << warnings_[0];
    EXPECT_NE(warnings_[0].find("could not remove"), std::string::npos) << warnings_[0];
    // a new bad file at the name is another file: reported again
    fs::remove_all(store.pathOf(k));
    ::mkfifo(store.pathOf(k).c_str(), 0600);
    EXPECT_FALSE(store.read(k, 10).has_value());
    EXPECT_EQ(warnings_.size(), 2u);
    EXPECT_FALSE(fs::exists(fs::symlink_status(store.pathOf(k))));
}

// Two processes, as two render nodes sharing the store: 200 bricks both write with the same
// bytes (in opposite orders, twice over, reading as they go) and 200 of each its own.
TEST_F(BrickStoreTest, TwoProcessesWritingAtOnceLeaveCompleteBricksAndNoTemporaries) {
    constexpr int kShared = 200;
    auto sharedKey = [](int i) { return BrickKey{0, i, 2 * i, 1ll << 40}; };
    auto ownKey = [](int child, int i) { return BrickKey{1, i, 1000000 + child, 3}; };
    auto sizeOf = [](int i) { return static_cast<std::size_t>(500 + 37 * i); };
    (void)BrickStore(root_ / "store", kKey);  // source.txt exists before the race, as in a real run
    int go[2];
    ASSERT_EQ(::pipe(go), 0);
    pid_t children[2];
    for (int c = 0; c < 2; ++c) {
        children[c] = ::fork();
        ASSERT_GE(children[c], 0);
        if (children[c] != 0) continue;
        ::close(go[1]);
        ::alarm(120);  // never hangs the suite
        char byte;
        (void)!::read(go[0], &byte, 1);  // both start when the parent closes the pipe
        int code = 0;
        try {
            BrickStore store(root_ / "store", kKey);
            store.setWarningSink([](const std::string& line) { std::fprintf(stderr, "child: %s\n", line.c_str()); });
            for (int pass = 0; pass < 2; ++pass) {
                for (int n = 0; n < kShared; ++n) {
                    const int i = c == 0 ? n : kShared - 1 - n;
                    const Bytes b = payloadFor(sharedKey(i), sizeOf(i));
                    store.write(sharedKey(i), b.data(), b.size());
                    const Bytes own = payloadFor(ownKey(c, i), sizeOf(i), c + 1);
                    store.write(ownKey(c, i), own.data(), own.size());
                    const int j = (i * 7) % kShared;  // one the other process may be writing now
                    const auto seen = store.read(sharedKey(j), sizeOf(j));
                    if (seen && *seen != payloadFor(sharedKey(j), sizeOf(j))) code = 3;
                }
            }
            if (store.stats().rejected != 0) code = 4;
        } catch (const std::exception& e) {
            std::fprintf(stderr, "child %d: %s\n", c, e.what());
            code = 5;
        }
        _exit(code);
    }
    ::close(go[0]);
    ::close(go[1]);
    for (int c = 0; c < 2; ++c) {
        int status = 0;
        ASSERT_EQ(::waitpid(children[c], &status, 0), children[c]);
        EXPECT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 0)
            << "child " << c << " status " << status << " (3: a bad read, 4: a rejection, 5: an error)";
    }
    BrickStore& store = open();
    for (int i = 0; i < kShared; ++i) {
        EXPECT_EQ(store.read(sharedKey(i), sizeOf(i)), payloadFor(sharedKey(i), sizeOf(i))) << "shared brick " << i;
        for (int c = 0; c < 2; ++c)
            EXPECT_EQ(store.read(ownKey(c, i), sizeOf(i)), payloadFor(ownKey(c, i), sizeOf(i), c + 1))
                << "brick " << i << " of child " << c;
    }
    EXPECT_EQ(store.stats().rejected, 0u);
    EXPECT_TRUE(warnings_.empty());
    EXPECT_EQ(temporariesUnder(root_), std::vector<std::string>{});
    EXPECT_EQ(bricksUnder(root_), 3u * kShared);
}

// Threads of one process share one store: reads see nothing or the whole brick.
TEST_F(BrickStoreTest, ThreadsWritingAndReadingTheSameBricksSeeWholeBricks) {
    BrickStore& store = open();
    constexpr int kThreads = 8, kBricks = 100;
    auto key = [](int i) { return BrickKey{2, i % 10, i / 10, 77}; };
    std::atomic<int> bad{0};
    std::vector<std::string> errors;
    std::vector<std::thread> threads;
    for (int t = 0; t < kThreads; ++t) {
        threads.emplace_back([&, t] {
            try {
                for (int n = 0; n < kBricks; ++n) {
                    const int i = (n + t * 13) % kBricks;
                    const Bytes b = payloadFor(key(i), 2000 + i);
                    store.write(key(i), b.data(), b.size());
                    const int j = (i + 50) % kBricks;
                    const auto seen = store.read(key(j), 2000 + j);
                    if (seen && *seen != payloadFor(key(j), 2000 + j)) ++bad;
                }
            } catch (const std::exception& e) {  // a failure of the test, not the end of the binary
                const std::lock_guard lock(warnings_mutex_);
                errors.push_back(e.what());
            }
        });
    }
    for (auto& t : threads) t.join();
    EXPECT_EQ(bad.load(), 0);
    EXPECT_TRUE(errors.empty()) << errors.front();
    for (int i = 0; i < kBricks; ++i) EXPECT_EQ(store.read(key(i), 2000 + i), payloadFor(key(i), 2000 + i)) << i;
    EXPECT_EQ(store.stats().writes, std::uint64_t{kThreads * kBricks});
    EXPECT_EQ(store.stats().rejected, 0u);
    EXPECT_TRUE(warnings_.empty());
    EXPECT_TRUE(temporariesUnder(root_).empty());
}

TEST_F(BrickStoreTest, AStoreDirectoryThatIsARegularFileIsAnInputError) {
    std::ofstream(root_ / "file") << "x";
    try {
        BrickStore store(root_ / "file", kKey);
        FAIL() << "a regular file was taken as the store directory";
    } catch (const InputError& e) {
        EXPECT_NE(std::string(e.what()).find((root_ / "file").string() + "': is not a directory"), std::string::npos)
            << e.what();
    }
}

// Tests run as root, which chmod does not stop: a path under a regular file cannot be created.
TEST_F(BrickStoreTest, AStoreDirectoryThatCannotBeCreatedIsAnInputError) {
    std::ofstream(root_ / "file") << "x";
    const fs::path dir = root_ / "file" / "sub";
    try {
        BrickStore store(dir, kKey);
        FAIL() << "no error for " << dir;
    } catch (const InputError& e) {
        EXPECT_NE(std::string(e.what()).find(dir.string()), std::string::npos) << e.what();
        EXPECT_NE(std::string(e.what()).find("cannot create"), std::string::npos) << e.what();
    }
}

// The documented layout: DIR/<16 hex digits of FNV-1a 64 of the key>/source.txt.
TEST_F(BrickStoreTest, EachSourceKeyHasItsOwnDirectoryNamedByItsHash) {
    EXPECT_EQ(fnv1a64(""), 0xcbf29ce484222325ull);  // published FNV-1a test vectors
    EXPECT_EQ(fnv1a64("a"), 0xaf63dc4c8601ec8cull);
    EXPECT_EQ(fnv1a64("foobar"), 0x85944171f73967e8ull);
    BrickStore& a = open("key a");
    BrickStore& b = open("key b");
    char hex[17];
    std::snprintf(hex, sizeof hex, "%016llx", static_cast<unsigned long long>(fnv1a64("key a")));
    EXPECT_EQ(a.directory(), root_ / "store" / hex);
    EXPECT_NE(a.directory(), b.directory());
    const Bytes text = readFile(a.directory() / "source.txt");
    EXPECT_EQ(std::string(text.begin(), text.end()), "key a\n");
    const BrickKey k{0, 1, 2, 3};
    write(a, k, payloadFor(k, 64));
    EXPECT_FALSE(b.read(k, 64).has_value()) << "a brick of another source key was returned";
    EXPECT_TRUE(warnings_.empty());
    EXPECT_THROW(BrickStore(root_ / "store", ""), std::invalid_argument);
}

// source.txt with other text in the key's directory: two keys with one hash (or a damaged
// store). Never share the directory.
TEST_F(BrickStoreTest, AnotherKeyInSourceTxtIsAnInputError) {
    const fs::path source = open("the real key").directory() / "source.txt";
    std::ofstream(source, std::ios::trunc) << "a colliding key\n";
    try {
        BrickStore store(root_ / "store", "the real key");
        FAIL() << "a directory of another key was used";
    } catch (const InputError& e) {
        EXPECT_NE(std::string(e.what()).find(source.string()), std::string::npos) << e.what();
        EXPECT_NE(std::string(e.what()).find("another source key"), std::string::npos) << e.what();
    }
}

// The format documented in brick_store.h, field by field, checked against zlib directly and an
// independent computation of the fan-out directories.
TEST_F(BrickStoreTest, TheFileIsTheDocumentedFormat) {
    BrickStore& store = open();
    const BrickKey k{3, 0x123456789all, 5, 1ll << 40};
    const Bytes payload = payloadFor(k, 333);
    write(store, k, payload);
    std::uint8_t xyz[24] = {};
    for (int i = 0; i < 8; ++i) {
        xyz[i] = static_cast<std::uint8_t>(static_cast<std::uint64_t>(k.x) >> (8 * i));
        xyz[8 + i] = static_cast<std::uint8_t>(static_cast<std::uint64_t>(k.y) >> (8 * i));
        xyz[16 + i] = static_cast<std::uint8_t>(static_cast<std::uint64_t>(k.z) >> (8 * i));
    }
    std::uint64_t h = 0xcbf29ce484222325ull;
    for (std::uint8_t c : xyz) h = (h ^ c) * 0x100000001b3ull;
    h ^= h >> 32;
    char fan[8];
    std::snprintf(fan, sizeof fan, "%02x/%02x", static_cast<unsigned>((h >> 8) & 0xff),
                  static_cast<unsigned>(h & 0xff));
    const fs::path file = store.directory() / "L3" / fan / "78187493530_5_1099511627776.fvb";
    EXPECT_EQ(store.pathOf(k), file);
    const Bytes b = readFile(file);
    ASSERT_EQ(b.size(), kHeader + payload.size());
    auto u64 = [&b](std::size_t at) {
        std::uint64_t v = 0;
        for (int i = 7; i >= 0; --i) v = (v << 8) | b[at + i];
        return v;
    };
    auto u32 = [&b](std::size_t at) {
        return static_cast<std::uint32_t>(b[at] | b[at + 1] << 8 | b[at + 2] << 16 | b[at + 3] << 24);
    };
    EXPECT_EQ(std::string(b.begin(), b.begin() + 8), std::string("FVBRICK\0", 8));
    EXPECT_EQ(u32(8), 1u);
    EXPECT_EQ(u32(12), 3u);
    EXPECT_EQ(u64(16), fnv1a64(kKey));
    EXPECT_EQ(u64(24), 0x123456789aull);
    EXPECT_EQ(u64(32), 5u);
    EXPECT_EQ(u64(40), 1ull << 40);
    EXPECT_EQ(u64(48), 333u);
    EXPECT_EQ(u32(56), crc32(0, payload.data(), static_cast<uInt>(payload.size())));
    EXPECT_EQ(u32(60), crc32(0, b.data(), 60));
    EXPECT_TRUE(std::equal(payload.begin(), payload.end(), b.begin() + kHeader));
}

TEST_F(BrickStoreTest, SyncedWritesRoundTrip) {
    BrickStore& store = open(kKey, BrickStoreOptions{.sync = true});
    const BrickKey k{0, 8, 8, 8};
    write(store, k, payloadFor(k, 5000));
    EXPECT_EQ(store.read(k, 5000), payloadFor(k, 5000));
}

// A write that cannot be done is a RuntimeError naming the brick's file, and leaves no temporary.
TEST_F(BrickStoreTest, FailedWritesNameTheFileAndLeaveNoTemporary) {
    BrickStore& store = open();
    // the level's directory cannot be made: a regular file is in its place
    std::ofstream(store.directory() / "L9") << "x";
    const BrickKey blocked{9, 1, 2, 3};
    const Bytes b = payloadFor(blocked, 100);
    try {
        store.write(blocked, b.data(), b.size());
        FAIL() << "no error";
    } catch (const RuntimeError& e) {
        EXPECT_NE(std::string(e.what()).find(store.pathOf(blocked).string()), std::string::npos) << e.what();
    }
    // the rename fails: a directory is at the brick's name
    const BrickKey occupied{0, 1, 2, 3};
    fs::create_directories(store.pathOf(occupied) / "inside");
    try {
        store.write(occupied, b.data(), b.size());
        FAIL() << "no error";
    } catch (const RuntimeError& e) {
        EXPECT_NE(std::string(e.what()).find(store.pathOf(occupied).string()), std::string::npos) << e.what();
    }
    EXPECT_EQ(temporariesUnder(root_), std::vector<std::string>{});
    EXPECT_EQ(store.stats().writes, 0u);
}

// A full disk, as a file size limit in a child process (EFBIG instead of ENOSPC): the error names
// the file and the temporary written so far is removed.
TEST_F(BrickStoreTest, AWriteThatRunsOutOfSpaceLeavesNoTemporary) {
    BrickStore& store = open();
    const BrickKey k{0, 4, 4, 4};
    const pid_t child = ::fork();
    ASSERT_GE(child, 0);
    if (child == 0) {
        ::signal(SIGXFSZ, SIG_IGN);
        const rlimit limit{64 * 1024, 64 * 1024};
        int code = 1;
        if (::setrlimit(RLIMIT_FSIZE, &limit) == 0) {
            const Bytes big(1 << 20, 7);
            try {
                store.write(k, big.data(), big.size());
                code = 2;
            } catch (const RuntimeError& e) {
                const std::string what = e.what();
                code = what.find(store.pathOf(k).string()) != std::string::npos ? 0 : 3;
                if (code != 0) std::fprintf(stderr, "%s\n", e.what());
            }
        }
        _exit(code);
    }
    int status = 0;
    ASSERT_EQ(::waitpid(child, &status, 0), child);
    EXPECT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 0)
        << "status " << status << " (1: setrlimit failed, 2: no error, 3: the error did not name the file)";
    EXPECT_EQ(temporariesUnder(root_), std::vector<std::string>{});
    EXPECT_FALSE(store.read(k, 1 << 20).has_value());
}

}  // namespace
}  // namespace fracvol::lod
