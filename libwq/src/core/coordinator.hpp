#pragma once
// Internal: the coordinator on rank 0. It runs the handshake, collects every result (delivering it
// to the sink), serves the strategy's coordinator role, ends the run with `bye`, and turns an error
// anywhere into an abort everywhere. It is a state machine fed one message at a time, so that the
// same code runs on a thread of its own or on rank 0's calling thread between its items: whoever
// calls pump() (engine.cpp decides who).

#include <chrono>
#include <map>
#include <memory>
#include <optional>
#include <set>
#include <string>
#include <vector>

#include "item_map.hpp"
#include "journal.hpp"
#include "reissue_book.hpp"
#include "run_context.hpp"

namespace wq::detail {

/// How a run ended, as the coordinator saw it.
struct CoordinatorOutcome {
    std::string config_problem;  ///< Non-empty: the run never started.
    int error_origin = -1;       ///< >= 0: the run was aborted because of an error on this rank.
    std::string error_text;
    RunReport report;
};

class Coordinator final : public CoordinatorPump {
public:
    /// `result_encoding` names the results' type and encoding, for the journal's identity.
    Coordinator(Transport& transport, std::size_t items, const Options& options, const DeliverFn& deliver,
                WorkerLayout layout, ResultEncoding result_encoding);

    /// Handles what is in the mailbox now, without waiting. Not thread-safe: one caller at a time.
    bool pump() override;
    /// True once `bye` (or `config_error`) has gone out to every rank.
    [[nodiscard]] bool finished() const noexcept { return _phase == Phase::finished; }
    /// True when the next message is due any moment: during the handshake, and once every result is
    /// in (only `done`s are missing) or the run is being aborted; and while copies are handed out
    /// (Options::reissue), where an idle rank waits for its next one.
    [[nodiscard]] bool answer_due() const noexcept {
        return _phase == Phase::handshake || _delivered == _items || _aborting || _reissue.active();
    }
    /// The outcome; call once, when finished.
    [[nodiscard]] CoordinatorOutcome take_outcome();

private:
    enum class Phase { handshake, running, finished };

    void handle(Message message);  // and gives the payload back to the transport
    void handle_one(Message& message);
    void on_hello(const Message& message);
    void start_run();
    Bytes open_journal();  // the go message's payload
    bool close_journal();
    void on_result(const Message& message, bool retry = false);
    void deliver_piece(int source, Range range, std::span<const std::byte> results, bool retry);
    void on_failed(const Message& message);
    void on_done(const Message& message);
    void check_relayed(int relay, const RelayBundle::Entry& entry) const;
    void on_relayed(const Message& message);
    void on_strategy_message(const Message& message);
    void report_progress();
    void begin_abort(int origin, std::string text);
    void send_abort(int origin);  // abort, with the outcome's error text, to every rank
    /// Sends bye to every rank (left_behind_bye to `left`) and ends the run.
    void finish(const std::vector<int>& left = {});

    // Re-issue of outstanding work and the end of a run without a silent rank ("Re-issue" in
    // coordinator.cpp).
    void heard_from(int rank);
    void set_idle(int rank);
    void on_duplicate(int source, Range range, bool whole);
    void send_drops(int source, Range range, bool from_copy);
    // Sends the drops gathered since the last flush, one message a rank.
    void flush_drops();
    void on_reissue_done(const Message& message);
    void record_costs(int source, const std::vector<MeasuredCost>& costs);
    void add_after_done(int rank, const RetryDone& done);
    void reissue_to_idle();
    void end_if_due();
    [[nodiscard]] bool holds_work(int rank) const;

    Transport& _transport;
    std::size_t _caller_items;  // the caller's items; the run's (_items) are fewer if resumed
    std::size_t _items;
    const Options& _options;
    const DeliverFn& _deliver;
    WorkerLayout _layout;
    CoordinatorContext _context;
    Phase _phase = Phase::handshake;
    std::vector<std::optional<Hello>> _hellos;
    int _hello_count = 0;
    std::unique_ptr<CoordinatorRole> _role;
    std::vector<bool> _done;
    int _done_count = 0;
    std::vector<bool> _seen;  // items whose results arrived
    std::size_t _delivered = 0;
    Clock::time_point _start;
    std::optional<Clock::time_point> _last_progress;
    bool _aborting = false;
    CoordinatorOutcome _outcome;
    ResultEncoding _result_encoding;
    ItemMap _map;                           // the run's items among the caller's (resumed runs)
    std::optional<JournalWriter> _journal;  // Options::journal
    std::size_t _replayed = 0;              // items delivered from the journal
    std::map<std::size_t, int> _attempts;   // failed attempts by run item (Options::retries)
    int _next_retry_offset = 0;             // spreads retries over the other ranks
    int _retries_out = 0;                   // retries handed out and not yet answered (retry_done)

    // Options::reissue, and ending without silent ranks.
    std::vector<Clock::time_point> _heard;  // by rank: when it was last heard from
    std::vector<bool> _idle;                // by rank: computing nothing (done, or said idle)
    std::set<int> _waiting;                 // idle computing ranks without a copy in hand
    ReissueBook _reissue;
    std::vector<std::size_t> _reissued;          // by rank: items handed to it as copies
    std::vector<std::size_t> _duplicates;        // by rank: its items dropped as duplicates
    std::vector<std::size_t> _after_done_items;  // by rank: retries and copies computed after its done
    std::vector<double> _after_done_busy_s;
    std::vector<std::uint64_t> _after_done_bytes;
    std::optional<Clock::time_point> _all_delivered_at;
    bool _over_sent = false;
    std::size_t _copies_out = 0;     // copies handed out and not yet answered (reissue_done)
    std::vector<int> _delivered_by;  // by item, with costs and copies: the rank whose results were delivered
    std::vector<std::vector<Range>> _drops;  // by rank: delivered items to tell it of at the next flush
    Clock::time_point _last_reissue_look{};
};

}  // namespace wq::detail
