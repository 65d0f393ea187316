// Linked into every executable of an AddressSanitizer build (cmake/WqSanitizers.cmake), and exported
// from it, so that it takes the place of libc's dlclose for every library in the process.
//
// Why: Open MPI loads its components (mca_*.so) with dlopen and unloads them in MPI_Finalize. What
// they allocated and never freed is reported by LeakSanitizer at exit, when the code that allocated
// it is no longer mapped: the frames come out as "<unknown module>", which no suppression can name,
// and tests/sanitizers/lsan.supp could only work with the slow unwinder, which made the MPI tests
// twice as slow here (mpi_strategy_test at 3 ranks: 42.8 s against 11.8 s). Keeping every shared
// object mapped until the process ends changes nothing else: the process ends right after.

/// Leaves the shared object loaded and reports success, as dlclose does for a handle still in use.
extern "C" int dlclose(void* /*handle*/) noexcept { return 0; }
