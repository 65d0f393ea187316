#pragma once
/// @file
/// The exceptions libwq throws. Every one derives from wq::Error, so a program can catch them all in
/// one place; the subclasses tell a user's mistake (ConfigError: exit status 2) from a failure during
/// the run (RemoteError, AbortedError, TransportError, ProtocolError).

#include <stdexcept>
#include <string>

namespace wq {

/// Base of every exception thrown by libwq.
class Error : public std::runtime_error {
public:
    using std::runtime_error::runtime_error;
};

/// A configuration the user got wrong: an unknown strategy or chunk-policy name, a malformed policy
/// specification, ranks started with different configurations. Programs should report `what()` and
/// exit with status 2.
class ConfigError : public Error {
public:
    using Error::Error;
};

/// The body threw on some rank; thrown on rank 0 with the original message and the rank it came from.
class RemoteError : public Error {
public:
    /// @param origin_rank the rank whose body threw; @param message the original `what()`.
    RemoteError(int origin_rank, const std::string& message)
        : Error("rank " + std::to_string(origin_rank) + ": " + message), _origin_rank(origin_rank) {}
    /// The rank on which the body threw.
    [[nodiscard]] int origin_rank() const noexcept { return _origin_rank; }

private:
    int _origin_rank;
};

/// Thrown on every rank but 0 when the run was ended because of an error elsewhere; rank 0 reports it.
class AbortedError : public Error {
public:
    using Error::Error;
};

/// A failure of the message transport itself (for example an MPI error code, turned into text).
class TransportError : public Error {
public:
    using Error::Error;
};

/// A message that breaks libwq's protocol: truncated or malformed, of a kind not expected at that
/// point, or about items outside the run. Seen when two programs (or two libwq versions) share a
/// communicator, when a transport corrupts bytes, or on a libwq bug; never a user's mistake.
class ProtocolError : public Error {
public:
    using Error::Error;
};

}  // namespace wq
