#pragma once
// Internal: group leaders as relays of the engine's messages (master_worker with
// Options::group_size > 1).
//
// The groups move the scheduling off rank 0 (group_master.cpp), but every rank still says hello,
// sends its results and says done to rank 0, which answers with go and bye: some four messages per
// rank and one per result piece, which at thousands of ranks keeps rank 0 busier than the work
// (docs/SCALING.md measured it: 17 ms of rank 0's time at 4096 ranks for a run with no work at
// all). So a group's leader passes these on: its members send their hello, result pieces and done
// to the leader's worker mailbox, which sends them on to the coordinator in `relayed` bundles, and
// the coordinator sends go and bye to the leaders, which pass them to their members. What the
// leader bundles:
//  - the hellos: its own and its members', in one bundle once all are in, or after kHelloWait with
//    whatever is in (a member whose configuration differs may have sent its hello elsewhere; the
//    coordinator then answers config_error to every rank directly); a member's hello that is the
//    same as the leader's goes as an empty payload, "the same as my leader's";
//  - the result pieces: whatever arrived since it last looked at its mailbox (between its items, and
//    whenever it waits), so a result waits at most one of the leader's items; the coordinator
//    delivers, journals and checks them exactly as if they came straight from their ranks;
//  - the dones: its own and its members', in one bundle once all are in.
// Rank 0 still sends a member some messages itself (retries, aborts), which may overtake the go
// that comes through the leader (the member keeps them until its go) or fall behind the bye (rank
// 0's bye tells the leader how many it sent each member, and each member waits for as many).
// Any rank passes on a hello, result or done that reaches its worker mailbox, leader or not: a rank
// whose configuration differs from ours may take us for its leader, and its hello must still reach
// rank 0 so that the run ends with config_error rather than a hang. Errors, failed items, retries,
// aborts and config_error go straight between the rank and rank 0: they are rare and must be
// prompt. A group led by rank 0 needs no relay: rank 0's coordinator is its leader's neighbour.
//
// A rank passes on what it took before it acts on the next message, so nothing is held when a run
// ends: a member whose last run had no relays may say hello for the next one to the rank it now
// takes for its leader while that rank is still waiting for the last run's bye, and that hello then
// goes on alone (and the leader's bundle after kHelloWait).
//
// Cost: a member's result reaches rank 0 one message later, after up to one of its leader's items;
// the leader receives and sends each of its members' pieces once more.

#include <chrono>
#include <cstddef>
#include <utility>
#include <vector>

#include <wq/options.hpp>
#include <wq/transport.hpp>

#include "messages.hpp"
#include "worker_layout.hpp"

namespace wq::detail {

/// How long a leader waits for its members' hellos before it sends on the ones it has.
inline constexpr std::chrono::milliseconds kHelloWait{100};

/// The rank that passes `rank`'s hello, result pieces and done on to the coordinator, and its go
/// and bye back: its group's leader under `options` (master_worker, Options::group_size > 1); 0 if
/// the coordinator takes them itself (no groups, `rank` leads its group, or its leader is rank 0).
[[nodiscard]] int relay_parent(const Options& options, WorkerLayout layout, int rank);

/// The ranks `rank` relays for, as [first, end): the other members of the group it leads, unless it
/// is rank 0; empty (first == end) otherwise.
[[nodiscard]] std::pair<int, int> relayed_ranks(const Options& options, WorkerLayout layout, int rank);

/// One rank's relay: what it holds for the coordinator, and when it sends it on.
class Relay {
public:
    Relay(Transport& transport, const Options& options, WorkerLayout layout);

    /// True if this rank leads a group whose members' messages come through it.
    [[nodiscard]] bool leads() const noexcept { return _first < _end; }
    /// The rank this rank's own hello, results and done go to (0: the coordinator itself).
    [[nodiscard]] int parent() const noexcept { return _parent; }

    /// Takes `message` if it is one to pass on (a hello, result or done, from any rank); true if taken.
    bool take(Message& message);
    /// Holds this rank's own hello or done (a leader's), to go with its members'.
    void hold_own(Tag tag, Bytes payload);
    /// Sends on what is due: the result pieces held, the hellos once all are in (or `force_hellos`),
    /// the dones once all are in (or `force_dones`, once its own is: the run is over, and a member
    /// that does not answer must not hold its leader's done). After a leader's hellos or dones went,
    /// late ones go at once.
    void flush(bool force_hellos = false, bool force_dones = false);
    [[nodiscard]] bool hellos_sent() const noexcept { return _hellos.sent; }
    /// Sends `tag` (go or bye) to every member: go's payload as it is; of bye's (a Bye), each member
    /// its own count. Nothing unless this rank leads.
    void pass_down(Tag tag, const Bytes& payload);

private:
    // Messages of one kind held for the coordinator, and whether a leader's bundle of them went.
    struct Held {
        std::vector<RelayBundle::Entry> entries;
        int members = 0;  // from this rank's members
        bool own = false;
        bool sent = false;
    };

    void hold(Held& held, Message& message);
    [[nodiscard]] bool complete(const Held& held) const { return held.own && held.members == _end - _first; }
    // Empties the payload of every member's hello that equals ours (see relay.cpp).
    void shorten_hellos();
    // Sends the entries in bundles of at most max_message_bytes (a larger entry alone).
    void send(std::vector<RelayBundle::Entry>& entries);

    Transport& _transport;
    std::size_t _max_bytes;
    int _parent = 0;
    int _first = 0;  // the members, [_first, _end)
    int _end = 0;
    Held _hellos;
    Held _results;
    Held _dones;
};

}  // namespace wq::detail
