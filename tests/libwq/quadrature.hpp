#pragma once
// The open-ended work of the wq::expand() tests: adaptive Simpson quadrature (Lyness, "Notes on the
// adaptive Simpson quadrature routine", J. ACM 16(3), 1969). An interval whose two half-interval
// estimates disagree with the whole by more than 15 times its tolerance is split in two, each half
// with half the tolerance; otherwise it is a leaf and contributes its Richardson-corrected estimate.
// The serial reference is the plain recursion, adding the leaves into one running sum from left to
// right: what wq::expand()'s depth-first results give when summed in order.

#include <cmath>
#include <cstddef>
#include <vector>

#include <wq/expand.hpp>

namespace wq::test {

/// One interval to integrate, with what its parent already computed of it.
struct Interval {
    double a = 0.0, b = 0.0;              // the ends
    double fa = 0.0, fm = 0.0, fb = 0.0;  // f at a, the midpoint and b
    double whole = 0.0;                   // Simpson's estimate over [a, b]
    double tolerance = 0.0;
    int depth = 0;
};

/// A task's result: a leaf's estimate, or nothing for an interval that was split.
struct Piece {
    double value = 0.0;
    bool leaf = false;
};

/// The integrand: oscillates ever faster towards the left end, so the tree is deep there and
/// shallow elsewhere, and its generations are of very unequal sizes.
inline double wiggly(double x) { return std::sin(1.0 / x); }

inline constexpr int kMaxDepth = 40;

inline Interval make_interval(double a, double b, double tolerance, int depth) {
    const double m = 0.5 * (a + b);
    Interval x{a, b, wiggly(a), wiggly(m), wiggly(b), 0.0, tolerance, depth};
    x.whole = (b - a) / 6.0 * (x.fa + 4.0 * x.fm + x.fb);
    return x;
}

/// `count` equal roots over [a, b], each with its share of the tolerance.
inline std::vector<Interval> roots(double a, double b, int count, double tolerance) {
    std::vector<Interval> out;
    for (int k = 0; k < count; ++k) {
        const double lo = a + (b - a) * k / count;
        const double hi = k + 1 == count ? b : a + (b - a) * (k + 1) / count;
        out.push_back(make_interval(lo, hi, tolerance / count, 0));
    }
    return out;
}

/// The halves of `x` and whether `x` is a leaf; calls `split(half)` twice if not.
template <class Split>
Piece refine(const Interval& x, Split&& split) {
    const double m = 0.5 * (x.a + x.b);
    const double lm = 0.5 * (x.a + m);
    const double rm = 0.5 * (m + x.b);
    const double flm = wiggly(lm);
    const double frm = wiggly(rm);
    const double left = (m - x.a) / 6.0 * (x.fa + 4.0 * flm + x.fm);
    const double right = (x.b - m) / 6.0 * (x.fm + 4.0 * frm + x.fb);
    const double delta = left + right - x.whole;
    if (x.depth >= kMaxDepth || std::abs(delta) <= 15.0 * x.tolerance)
        return {left + right + delta / 15.0, true};
    split(Interval{x.a, m, x.fa, flm, x.fm, left, 0.5 * x.tolerance, x.depth + 1});
    split(Interval{m, x.b, x.fm, frm, x.fb, right, 0.5 * x.tolerance, x.depth + 1});
    return {};
}

/// wq::expand()'s body.
inline Piece refine_task(const Interval& x, wq::Spawner<Interval>& spawn) {
    return refine(x, [&](const Interval& half) { spawn(half); });
}

/// The serial recursion over one interval: leaves added to `sum` left to right.
struct SerialQuadrature {
    double sum = 0.0;
    std::size_t tasks = 0;
    std::size_t leaves = 0;
    int deepest = 0;

    void run(const Interval& x) {
        ++tasks;
        deepest = x.depth > deepest ? x.depth : deepest;
        const Piece piece = refine(x, [&](const Interval& half) { run(half); });
        if (piece.leaf) {
            ++leaves;
            sum += piece.value;
        }
    }
};

inline SerialQuadrature serial_quadrature(const std::vector<Interval>& intervals) {
    SerialQuadrature q;
    for (const Interval& x : intervals)
        q.run(x);
    return q;
}

/// The sum of a tree's leaves in its (depth-first) order.
template <class Tree>
double sum_of_leaves(const Tree& tree) {
    double sum = 0.0;
    for (const Piece& piece : tree.results) {
        if (piece.leaf)
            sum += piece.value;
    }
    return sum;
}

}  // namespace wq::test
