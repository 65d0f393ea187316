// wq::wait_for_left_behind: rank 0 listens for the `gone` of the ranks a run ended without.

#include <algorithm>

#include <wq/left_behind.hpp>

#include "../util/backoff.hpp"
#include "messages.hpp"
#include "session_transport.hpp"

namespace wq {

std::vector<int> wait_for_left_behind(Transport& caller_transport, const RunReport& report,
                                      std::chrono::duration<double> timeout) {
    if (caller_transport.rank() != 0 || report.left_behind.empty())
        return {};
    detail::SessionTransport transport(caller_transport, /*begin=*/false);  // the run's own session
    std::vector<int> missing = report.left_behind;
    detail::Backoff backoff;
    const auto deadline = backoff.start() + std::chrono::duration_cast<detail::Clock::duration>(timeout);
    while (!missing.empty()) {
        bool any = false;
        for (const Mailbox box : {Mailbox::coordinator, Mailbox::worker}) {
            while (auto message = transport.try_receive(box)) {
                any = true;
                if (message->tag == detail::tag_value(detail::Tag::gone))
                    missing.erase(std::remove(missing.begin(), missing.end(), message->source),
                                  missing.end());
                transport.recycle(box, std::move(message->payload));
            }
        }
        if (missing.empty() || detail::Clock::now() >= deadline)
            break;
        if (any)
            backoff.reset();
        else
            backoff.pause();
    }
    return missing;
}

}  // namespace wq
