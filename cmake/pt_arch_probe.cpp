// Prints the highest x86-64 psABI level this CPU runs (cmake/PtArch.cmake runs it at configure time).
// The compiler's own CPUID tables decide, so a virtual machine whose /proc/cpuinfo omits a flag the
// CPU has (lzcnt, say) is still judged right.
#include <cstdio>

int main() {
    __builtin_cpu_init();
    const char* level = "x86-64";
    if (__builtin_cpu_supports("x86-64-v2")) {
        level = "x86-64-v2";
    }
    if (__builtin_cpu_supports("x86-64-v3")) {
        level = "x86-64-v3";
    }
    if (__builtin_cpu_supports("x86-64-v4")) {
        level = "x86-64-v4";
    }
    std::puts(level);
    return 0;
}
