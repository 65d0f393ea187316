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
#include <string>
#include <vector>

#include "item_map.hpp"
#include "journal.hpp"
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
                WorkerLayout layout, std::string result_encoding);

    /// Handles what is in the mailbox now, without waiting. Not thread-safe: one caller at a time.
    bool pump() override;
    /// True once `bye` (or `config_error`) has gone out to every rank.
    [[nodiscard]] bool finished() const noexcept { return _phase == Phase::finished; }
    /// True when the next message is due any moment: during the handshake, and once every result is
    /// in (only `done`s are missing) or the run is being aborted.
    [[nodiscard]] bool answer_due() const noexcept {
        return _phase == Phase::handshake || _delivered == _items || _aborting;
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
    void on_failed(const Message& message);
    void on_done(const Message& message);
    void check_relayed(int relay, const RelayBundle::Entry& entry) const;
    void on_relayed(const Message& message);
    void on_strategy_message(const Message& message);
    void report_progress();
    void begin_abort(int origin, std::string text);
    void send_abort(int origin);  // abort, with the outcome's error text, to every rank
    void finish();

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
    std::string _result_encoding;
    ItemMap _map;                           // the run's items among the caller's (resumed runs)
    std::optional<JournalWriter> _journal;  // Options::journal
    std::size_t _replayed = 0;              // items delivered from the journal
    std::map<std::size_t, int> _attempts;   // failed attempts by run item (Options::retries)
    int _next_retry_offset = 0;             // spreads retries over the other ranks
    int _retries_out = 0;                   // retries handed out and not yet answered (retry_done)
};

}  // namespace wq::detail
