// The resume journal (Options::journal, Options::resume) on the in-process transport: a run resumed
// from a journal cut short (at a record boundary, in the middle of a record, or with a flipped byte)
// replays the journal's results, computes only the missing items, and gives every result of an
// uninterrupted run, for every strategy at 1-4 ranks; a run aborted by a throwing body leaves a
// journal to resume from; journals of another run are refused naming what differs; a journal that
// cannot be written stops the run before any work.

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <mutex>
#include <stdexcept>
#include <string>
#include <thread>
#include <utility>
#include <vector>

#include <gtest/gtest.h>
#include <signal.h>
#include <sys/resource.h>
#include <unistd.h>

#include <wq/wq.hpp>

// Options::reissue is off where these tests check what a run computes (each item once, on the rank
// the strategy or the retry chose) or the strategy's own messages: with it on, an idle rank may
// compute a copy of an item another rank holds, delivered once all the same (reissue_test.cpp).

namespace {

namespace fs = std::filesystem;

constexpr std::size_t kItems = 3000;

double value_of(std::size_t item) { return std::sin(static_cast<double>(item)) * static_cast<double>(item); }

std::vector<double> expected_values(std::size_t items = kItems) {
    std::vector<double> values(items);
    for (std::size_t i = 0; i < items; ++i)
        values[i] = value_of(i);
    return values;
}

// A journal path of its own for each test, removed afterwards.
class JournalTest : public ::testing::Test {
protected:
    void SetUp() override {
        const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
        std::string name = std::string(info->test_suite_name()) + "_" + info->name();
        std::replace(name.begin(), name.end(), '/', '_');
        _dir = fs::temp_directory_path() / ("wq-journal-test-" + std::to_string(::getpid()) + "-" + name);
        fs::create_directories(_dir);
        path = (_dir / "journal").string();
    }
    void TearDown() override { fs::remove_all(_dir); }

    std::string path;

private:
    fs::path _dir;
};

struct Outcome {
    std::vector<double> values;  // rank 0's
    wq::RunReport report;        // rank 0's
    std::size_t computed = 0;    // body calls, all ranks
    std::vector<std::string> errors;
};

// Maps value_of over `items` at `ranks` ranks with `options`; `body_hook(item)` runs before each item.
template <class Hook>
Outcome run_map(int ranks, const wq::Options& options, Hook&& body_hook, std::size_t items = kItems) {
    Outcome out;
    std::atomic<std::size_t> computed{0};
    std::mutex mutex;
    wq::run_in_process(ranks, [&](wq::Transport& transport) {
        try {
            wq::RunReport report;
            auto values = wq::map(
                transport, items,
                [&](std::size_t item) {
                    body_hook(item);
                    ++computed;
                    return value_of(item);
                },
                options, &report);
            if (transport.rank() == 0) {
                out.values = std::move(values);
                out.report = std::move(report);
            }
        } catch (const wq::Error& e) {
            const std::lock_guard lock(mutex);
            out.errors.emplace_back(e.what());
        }
    });
    out.computed = computed.load();
    return out;
}
Outcome run_map(int ranks, const wq::Options& options, std::size_t items = kItems) {
    return run_map(
        ranks, options, [](std::size_t) {}, items);
}

wq::Options journal_options(const std::string& path, bool resume,
                            const std::string& strategy = "master_worker") {
    wq::Options options;
    options.reissue = false;  // exactly-once computation and the strategy's own protocol: see the note at the top
    options.strategy = strategy;
    options.journal = path;
    options.resume = resume;
    return options;
}

std::size_t file_size(const std::string& path) { return static_cast<std::size_t>(fs::file_size(path)); }

// The file offsets where the journal's records start, read back from the format (journal.hpp).
std::vector<std::size_t> record_offsets(const std::string& path) {
    std::ifstream in(path, std::ios::binary);
    std::vector<char> bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    const auto u64 = [&](std::size_t at) {
        std::uint64_t v = 0;
        std::memcpy(&v, bytes.data() + at, sizeof v);
        return v;
    };
    std::vector<std::size_t> offsets;
    std::size_t at = 8 + 8 + 8 + u64(16) + 8;
    while (at + 32 <= bytes.size()) {
        offsets.push_back(at);
        at += 32 + u64(at + 24) + 8;
    }
    return offsets;
}

/// Where each record's result bytes start in the journal at `path`, and how many there are.
std::vector<std::pair<std::size_t, std::size_t>> record_payloads(const std::string& path) {
    std::ifstream in(path, std::ios::binary);
    std::vector<char> bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    std::vector<std::pair<std::size_t, std::size_t>> payloads;
    for (const std::size_t at : record_offsets(path)) {
        std::uint64_t size = 0;
        std::memcpy(&size, bytes.data() + at + 24, sizeof size);
        payloads.emplace_back(at + 32, size);
    }
    return payloads;
}

void write_truncated(const std::string& path, std::size_t size) { fs::resize_file(path, size); }

void flip_byte(const std::string& path, std::size_t offset) {
    std::fstream file(path, std::ios::binary | std::ios::in | std::ios::out);
    file.seekg(static_cast<std::streamoff>(offset));
    char c = 0;
    file.get(c);
    file.seekp(static_cast<std::streamoff>(offset));
    file.put(static_cast<char>(c ^ 0x40));
}

TEST_F(JournalTest, a_complete_journal_is_replayed_and_nothing_is_computed) {
    const Outcome first = run_map(2, journal_options(path, false));
    ASSERT_TRUE(first.errors.empty()) << first.errors.front();
    EXPECT_EQ(first.values, expected_values());
    EXPECT_GT(file_size(path), kItems * sizeof(double));

    const Outcome resumed = run_map(3, journal_options(path, true, "work_stealing"));
    ASSERT_TRUE(resumed.errors.empty()) << resumed.errors.front();
    EXPECT_EQ(resumed.values, expected_values());
    EXPECT_EQ(resumed.computed, 0U);
    EXPECT_EQ(resumed.report.replayed_items, kItems);
    EXPECT_TRUE(resumed.report.journal_warning.empty()) << resumed.report.journal_warning;
}

class JournalStrategy : public JournalTest, public ::testing::WithParamInterface<std::string> {};

TEST_P(JournalStrategy, a_journal_cut_short_resumes_to_every_result_computing_only_the_missing_items) {
    for (int ranks = 1; ranks <= 4; ++ranks) {
        const std::string where = GetParam() + " P=" + std::to_string(ranks);
        // A whole journal, then cut at a record boundary about halfway: as if killed there.
        wq::Options write = journal_options(path, false, GetParam());
        write.max_message_bytes = 1024;  // many small records
        ASSERT_TRUE(run_map(ranks, write).errors.empty()) << where;
        const auto offsets = record_offsets(path);
        ASSERT_GT(offsets.size(), 10U) << where;
        write_truncated(path, offsets[offsets.size() / 2]);

        Outcome resumed = run_map(ranks, journal_options(path, true, GetParam()));
        ASSERT_TRUE(resumed.errors.empty()) << where << ": " << resumed.errors.front();
        EXPECT_EQ(resumed.values, expected_values()) << where;
        EXPECT_GT(resumed.report.replayed_items, 0U) << where;
        EXPECT_LT(resumed.report.replayed_items, kItems) << where;
        EXPECT_EQ(resumed.computed + resumed.report.replayed_items, kItems)
            << where << ": only the missing items";
        std::size_t reported = 0;
        for (const auto& rank : resumed.report.ranks)
            reported += rank.items - rank.duplicate_items;  // copies (Options::reissue) once
        EXPECT_EQ(reported, resumed.computed) << where;
        EXPECT_TRUE(resumed.report.journal_warning.empty()) << where << ": a cut at a record's end is clean";

        // The resumed run completed the journal: a third run replays everything.
        const Outcome again = run_map(ranks, journal_options(path, true, GetParam()));
        EXPECT_EQ(again.computed, 0U) << where;
        EXPECT_EQ(again.values, expected_values()) << where;
    }
}

INSTANTIATE_TEST_SUITE_P(AllStrategies, JournalStrategy, ::testing::ValuesIn(wq::strategy_names()));

TEST_F(JournalTest, a_record_torn_in_the_middle_is_cut_off_with_a_warning) {
    wq::Options write = journal_options(path, false);
    write.max_message_bytes = 1024;
    ASSERT_TRUE(run_map(2, write).errors.empty());
    const auto offsets = record_offsets(path);
    ASSERT_GT(offsets.size(), 4U);
    const std::size_t torn = offsets[offsets.size() / 3] + 40;  // inside the record's bytes
    write_truncated(path, torn);

    const Outcome resumed = run_map(2, journal_options(path, true, "adaptive"));
    ASSERT_TRUE(resumed.errors.empty()) << resumed.errors.front();
    EXPECT_EQ(resumed.values, expected_values());
    EXPECT_NE(resumed.report.journal_warning.find("torn record"), std::string::npos)
        << resumed.report.journal_warning;
    EXPECT_EQ(resumed.computed + resumed.report.replayed_items, kItems);
    EXPECT_GT(resumed.report.replayed_items, 0U);
    // The torn bytes were cut before the new records: the journal is whole again.
    const Outcome again = run_map(2, journal_options(path, true));
    EXPECT_EQ(again.computed, 0U);
    EXPECT_TRUE(again.report.journal_warning.empty()) << again.report.journal_warning;
}

TEST_F(JournalTest, a_flipped_byte_cuts_off_the_records_from_it) {
    wq::Options write = journal_options(path, false);
    write.max_message_bytes = 1024;
    ASSERT_TRUE(run_map(3, write).errors.empty());
    // A result byte of a middle record. How the results were cut into records depends on timing
    // (a sanitizer's slowdown makes other pieces), so the byte is found from the record's own size
    // rather than at a fixed distance from its start, which can land in the next record's header.
    const auto payloads = record_payloads(path);
    ASSERT_GT(payloads.size(), 4U);
    const auto [start, size] = payloads[payloads.size() / 2];
    ASSERT_GT(size, 0U);
    flip_byte(path, start + size / 2);

    const Outcome resumed = run_map(3, journal_options(path, true, "static_cyclic"));
    ASSERT_TRUE(resumed.errors.empty()) << resumed.errors.front();
    EXPECT_EQ(resumed.values, expected_values());
    EXPECT_NE(resumed.report.journal_warning.find("checksum mismatch"), std::string::npos)
        << resumed.report.journal_warning;
    EXPECT_GT(resumed.report.replayed_items, 0U);
    EXPECT_LT(resumed.report.replayed_items, kItems);
}

TEST_F(JournalTest, a_run_aborted_by_a_body_leaves_a_journal_that_resumes) {
    wq::Options write = journal_options(path, false, "static_block");
    write.max_message_bytes = 1024;
    const Outcome aborted = run_map(3, write, [](std::size_t item) {
        if (item == 2900)  // late in the last rank's block: the others' results are in by then
            throw std::runtime_error("planted failure");
    });
    ASSERT_EQ(aborted.errors.size(), 3U) << "the run must fail on every rank";

    const Outcome resumed = run_map(3, journal_options(path, true, "master_worker"));
    ASSERT_TRUE(resumed.errors.empty()) << resumed.errors.front();
    EXPECT_EQ(resumed.values, expected_values());
    EXPECT_EQ(resumed.computed + resumed.report.replayed_items, kItems);
    EXPECT_GT(resumed.report.replayed_items, 0U);
}

TEST_F(JournalTest, only_missing_items_reach_a_range_body_and_for_each) {
    wq::Options write = journal_options(path, false, "static_block");
    write.max_message_bytes = 1024;
    ASSERT_TRUE(run_map(2, write).errors.empty());
    const auto offsets = record_offsets(path);
    write_truncated(path, offsets[offsets.size() / 2]);

    // Resume with a range body: the ranges it gets are the missing items only, each once.
    std::vector<int> calls(kItems, 0);
    std::mutex mutex;
    std::vector<double> values;
    wq::RunReport report;
    wq::run_in_process(2, [&](wq::Transport& transport) {
        wq::RunReport mine;
        auto v = wq::map(
            transport, kItems,
            [&](wq::Range range) {
                std::vector<double> out;
                const std::lock_guard lock(mutex);
                for (std::size_t i = range.first; i < range.end(); ++i) {
                    ++calls[i];
                    out.push_back(value_of(i));
                }
                return out;
            },
            journal_options(path, true, "work_stealing"), &mine);
        if (transport.rank() == 0) {
            values = std::move(v);
            report = std::move(mine);
        }
    });
    EXPECT_EQ(values, expected_values());
    std::size_t computed = 0;
    for (int c : calls) {
        EXPECT_LE(c, 1);
        computed += static_cast<std::size_t>(c);
    }
    EXPECT_EQ(computed + report.replayed_items, kItems);
    EXPECT_GT(report.replayed_items, 0U);

    // for_each keeps no results but journals which items are done.
    const std::string each = path + ".each";
    std::atomic<std::size_t> first_calls{0};
    std::atomic<std::size_t> second_calls{0};
    wq::run_in_process(2, [&](wq::Transport& transport) {
        (void)wq::for_each(
            transport, 500, [&](std::size_t) { ++first_calls; }, journal_options(each, false));
        (void)wq::for_each(
            transport, 500, [&](std::size_t) { ++second_calls; }, journal_options(each, true));
    });
    EXPECT_EQ(first_calls.load(), 500U);
    EXPECT_EQ(second_calls.load(), 0U);
}

TEST_F(JournalTest, a_journal_of_another_run_is_a_config_error_on_every_rank_naming_what_differs) {
    wq::Options write = journal_options(path, false);
    write.fingerprint = "1024x768 spp=64";
    ASSERT_TRUE(run_map(2, write).errors.empty());

    wq::Options other = journal_options(path, true);
    other.fingerprint = "1024x768 spp=128";
    Outcome o = run_map(3, other);
    ASSERT_EQ(o.errors.size(), 3U);
    for (const auto& e : o.errors) {
        EXPECT_NE(e.find("belongs to another run"), std::string::npos) << e;
        EXPECT_NE(e.find("spp=64"), std::string::npos) << e;
        EXPECT_NE(e.find("spp=128"), std::string::npos) << e;
    }

    wq::Options same = journal_options(path, true);
    same.fingerprint = "1024x768 spp=64";
    o = run_map(2, same, kItems + 1);
    ASSERT_EQ(o.errors.size(), 2U);
    EXPECT_NE(o.errors[0].find(std::to_string(kItems) + " items, this run has " + std::to_string(kItems + 1)),
              std::string::npos)
        << o.errors[0];

    // Results of another type: the same items and fingerprint, floats instead of doubles.
    std::vector<std::string> errors;
    std::mutex mutex;
    wq::run_in_process(2, [&](wq::Transport& transport) {
        try {
            (void)wq::map(
                transport, kItems, [](std::size_t i) { return static_cast<float>(i); }, same);
        } catch (const wq::ConfigError& e) {
            const std::lock_guard lock(mutex);
            errors.emplace_back(e.what());
        }
    });
    ASSERT_EQ(errors.size(), 2U);
    EXPECT_NE(errors[0].find("belongs to another run"), std::string::npos) << errors[0];
}

TEST_F(JournalTest, a_missing_or_foreign_file_and_an_unwritable_path_are_config_errors_before_any_work) {
    Outcome o = run_map(2, journal_options(path + ".missing", true));
    ASSERT_EQ(o.errors.size(), 2U);
    EXPECT_NE(o.errors[0].find("cannot resume from journal"), std::string::npos) << o.errors[0];
    EXPECT_EQ(o.computed, 0U);

    std::ofstream(path + ".text") << "not a journal at all, but long enough to have a header\n";
    o = run_map(2, journal_options(path + ".text", true));
    ASSERT_EQ(o.errors.size(), 2U);
    EXPECT_NE(o.errors[0].find("is not a libwq journal"), std::string::npos) << o.errors[0];

    o = run_map(3, journal_options(path + ".no/such/folder/journal", false));
    ASSERT_EQ(o.errors.size(), 3U);
    EXPECT_NE(o.errors[0].find("cannot write journal"), std::string::npos) << o.errors[0];
    EXPECT_EQ(o.computed, 0U);

    wq::Options no_journal;
    no_journal.resume = true;
    o = run_map(2, no_journal);
    ASSERT_EQ(o.errors.size(), 2U);
    EXPECT_NE(o.errors[0].find("resume needs a journal"), std::string::npos) << o.errors[0];

    // Ranks that disagree on whether there is a journal.
    std::vector<std::string> errors;
    std::mutex mutex;
    wq::run_in_process(2, [&](wq::Transport& transport) {
        try {
            (void)wq::map(transport, 10, value_of,
                          transport.rank() == 1 ? journal_options(path, false) : wq::Options{});
        } catch (const wq::ConfigError& e) {
            const std::lock_guard lock(mutex);
            errors.emplace_back(e.what());
        }
    });
    ASSERT_EQ(errors.size(), 2U);
    EXPECT_NE(errors[0].find("journal"), std::string::npos) << errors[0];
}

TEST_F(JournalTest, a_journal_that_cannot_be_written_later_ends_the_run_with_an_error_naming_it) {
    // Files of this process may grow to 16 KiB: the header fits, the results do not. Writes beyond
    // fail with EFBIG once SIGXFSZ is ignored.
    rlimit old{};
    ASSERT_EQ(::getrlimit(RLIMIT_FSIZE, &old), 0);
    const auto previous = ::signal(SIGXFSZ, SIG_IGN);
    rlimit small = old;
    small.rlim_cur = 16 * 1024;
    ASSERT_EQ(::setrlimit(RLIMIT_FSIZE, &small), 0);
    wq::Options options = journal_options(path, false);
    options.journal_flush_s = 1e-3;
    const Outcome o = run_map(
        3, options, [](std::size_t) { std::this_thread::sleep_for(std::chrono::microseconds(20)); },
        std::size_t{50'000});
    ::setrlimit(RLIMIT_FSIZE, &old);
    ::signal(SIGXFSZ, previous);
    ASSERT_EQ(o.errors.size(), 3U) << "the run must fail on every rank";
    for (const auto& e : o.errors)
        EXPECT_NE(e.find("journal " + path), std::string::npos) << e;
    EXPECT_LT(o.computed, 50'000U) << "the run ended early";
    // What reached the file before the failure still resumes.
    const Outcome resumed = run_map(2, journal_options(path, true), std::size_t{50'000});
    ASSERT_TRUE(resumed.errors.empty()) << resumed.errors.front();
    EXPECT_EQ(resumed.values, expected_values(50'000));
}

}  // namespace
