#pragma once

/// @file
/// One libwq MPI transport for the many runs of an MPI test program (link wq::wq beside
/// wq::mpi_gtest_main).

#include <boost/mpi/communicator.hpp>

#include <wq/mpi_transport.hpp>

namespace wq::test {

/// A transport over MPI_COMM_WORLD shared by a test program's runs: each new one would duplicate the
/// communicator twice, a blocking collective, which oversubscribed ranks pay for dearly. Runs may
/// follow runs on a transport; it is never destroyed, as MPI is finalized before statics would be.
inline MpiTransport& shared_transport() {
    static auto* transport = new MpiTransport(boost::mpi::communicator());
    return *transport;
}

}  // namespace wq::test
