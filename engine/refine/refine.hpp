// Refinement of a graph path into a polyline of the continuous domain: shortcuts (string
// pulling), then relaxation of the vertices (golden-section line searches along x, y and the
// resulting move), with vertices added where a segment passes from one unit to another.  Where
// costs vary within a unit (per-cell coefficients, arc-slope models) two more steps follow:
// zig-zags where a cell's own cost calls for one, and halving while the optimum curves.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <vector>

#include "refine/segment_cost.hpp"

namespace anisonav {

struct RefineConstants {
    // relaxation stops when a sweep lowers the cost by less than this share of it
    static constexpr double relative_decrease = 1e-9;
    // a vertex's first line search half-width (pixels), its greatest and least
    static constexpr double step = 1.0, max_step = 64.0, min_step = 1e-5;
    // the final bracket as a share of the half-width, and at least
    static constexpr double line_shrink = 1e-4, line_tolerance = 1e-10;
    // the search along the resulting move runs when both its components exceed this share
    static constexpr double diagonal = 0.05;
    // coarse brackets until a sweep lowers the cost by less than coarse_until of it
    static constexpr double coarse_shrink = 1e-2, coarse_until = 1e-6;
    static constexpr int max_sweeps = 100;
    // relative rounding slack when a straight segment replaces vertices in a line
    static constexpr double tie = 1e-13;
    static constexpr double golden = 0.6180339887498949;
    // rounds of adding unit-boundary crossings and relaxing again
    static constexpr int rounds = 3;
    // where costs vary within units: segments longer than this (pixels) are halved and the
    // polyline relaxed again, level after level, until a level gains less than split_gain of
    // the cost (a polyline of such segments follows a curved optimum to O(min_split²))
    static constexpr double min_split = 2.0, split_gain = 1e-9;
    static constexpr int max_levels = 12;
    // the relaxation of a halved polyline stops when a sweep gains less than this share: many
    // short segments converge slowly, sweep by sweep
    static constexpr double split_stop = 1e-10;
    // where the tables keep F though it may not be convex (per-cell coefficients, arc-slope
    // models): the directions sampled round a segment's midpoint for its cheapest pair of legs,
    // the progress (pixels) of each pair of legs of a zig-zag put in its place, and the least
    // share of the segment's cost the local model must save for one to be tried
    static constexpr int zigzag_directions = 256;
    static constexpr double zigzag_period = 4.0, zigzag_gain = 1e-6;
};

struct Point {
    double x, y;
};

struct Polyline {
    std::vector<double> x, y;
    int64_t size() const { return static_cast<int64_t>(x.size()); }
};

// Cost: the cell cost policy (refine/cell_cost.hpp); Slope: the arc-slope model or NoSlope.
template <class Cost, class Slope>
class PolylineRefiner {
    using K = RefineConstants;

public:
    PolylineRefiner(const SegmentModel& m)
        : m_(m), pieces_(m.unit_index.rows + m.unit_index.cols + 8) {}

    double segment(double x0, double y0, double x1, double y1) {
        return segment_cost<Cost, Slope>(m_, pieces_, x0, y0, x1, y1);
    }

    double polyline_cost(const double* px, const double* py, int64_t n) {
        double w = 0.0;
        for (int64_t s = 0; s + 1 < n; ++s) w += segment(px[s], py[s], px[s + 1], py[s + 1]);
        return w;
    }
    double polyline_cost(const Polyline& p) { return polyline_cost(p.x.data(), p.y.data(), p.size()); }

    // Shortcut and relax a polyline of n > 2 vertices; the first and last are unchanged.
    Polyline refine(const double* px, const double* py, int64_t n) {
        Polyline q = pick(px, py, shortcut(px, py, n));
        double cost = polyline_cost(q);
        for (int round = 0; round < K::rounds; ++round) {
            Polyline r = with_crossings(q);
            if (r.size() <= 2) break;
            r = pick(r.x.data(), r.y.data(), relax(r));
            const double updated = polyline_cost(r);
            if (!(updated < cost)) break;
            const bool done = cost - updated <= K::relative_decrease * std::abs(cost);
            q = std::move(r), cost = updated;
            if (done) break;
        }
        if constexpr (!per_unit<Cost>() || Slope::code != NoSlope::code) {
            if (m_.zigzags) q = zigzagged(std::move(q), cost);
            q = followed(q, cost);
        }
        return q;
    }

private:
    static Polyline pick(const double* px, const double* py, const std::vector<int64_t>& kept) {
        Polyline out;
        out.x.reserve(kept.size()), out.y.reserve(kept.size());
        for (int64_t i : kept) out.x.push_back(px[i]), out.y.push_back(py[i]);
        return out;
    }

    // Indices string pulling keeps: from each kept vertex the reach doubles while the straight
    // segment costs no more than the path it replaces, then a bisection finds the last one.
    std::vector<int64_t> shortcut(const double* px, const double* py, int64_t n) {
        std::vector<double> along(n, 0.0);
        for (int64_t j = 1; j < n; ++j)
            along[j] = along[j - 1] + segment(px[j - 1], py[j - 1], px[j], py[j]);
        auto reaches = [&](int64_t i, int64_t j) {
            const double direct = segment(px[i], py[i], px[j], py[j]);
            const double path = along[j] - along[i];
            return direct <= path + K::tie * std::abs(path);
        };
        std::vector<int64_t> kept{0};
        int64_t i = 0;
        while (i < n - 1) {
            int64_t good = i + 1, step = 1, bad = n;
            while (true) {
                const int64_t j = std::min(i + 2 * step, n - 1);
                if (j <= good) break;
                if (reaches(i, j)) {
                    good = j, step = 2 * step;
                    if (j == n - 1) break;
                } else {
                    bad = j;
                    break;
                }
            }
            while (bad - good > 1) {
                const int64_t mid = (good + bad) / 2;
                if (reaches(i, mid)) {
                    good = mid;
                } else {
                    bad = mid;
                }
            }
            kept.push_back(good);
            i = good;
        }
        return kept;
    }

    double pair_cost(double ax, double ay, double x, double y, double bx, double by) {
        return segment(ax, ay, x, y) + segment(x, y, bx, by);
    }

    struct Best {
        double x, y, cost;
    };

    // Best point (x, y) + s·(ex, ey), |s| ≤ step, and its cost (the current one if none is
    // cheaper): golden section down to a bracket of step·shrink.
    Best line_search(Point a, double x, double y, Point b, double ex, double ey, double current,
                     double step, double shrink) {
        double lo = -step, hi = step;
        const double tolerance = std::max(step * shrink, K::line_tolerance);
        auto at = [&](double s) { return pair_cost(a.x, a.y, x + s * ex, y + s * ey, b.x, b.y); };
        double s1 = hi - K::golden * (hi - lo);
        double s2 = lo + K::golden * (hi - lo);
        double f1 = at(s1), f2 = at(s2);
        double best_s = 0.0, best_f = current;
        while (hi - lo > tolerance) {
            if (f1 < best_f) best_s = s1, best_f = f1;
            if (f2 < best_f) best_s = s2, best_f = f2;
            if (f1 <= f2) {
                hi = s2, s2 = s1, f2 = f1;
                s1 = hi - K::golden * (hi - lo);
                f1 = at(s1);
            } else {
                lo = s1, s1 = s2, f1 = f2;
                s2 = lo + K::golden * (hi - lo);
                f2 = at(s2);
            }
        }
        if (f1 < best_f) best_s = s1, best_f = f1;
        if (f2 < best_f) best_s = s2, best_f = f2;
        return {x + best_s * ex, y + best_s * ey, best_f};
    }

    // Whether a cell or one of its eight neighbours is impassable (or outside the raster).
    bool near_impassable(int64_t row, int64_t col) const {
        for (int64_t r = row - 1; r < row + 2; ++r)
            for (int64_t c = col - 1; c < col + 2; ++c)
                if (!m_.inside(r, c) || !m_.passable[m_.unit_index(r, c)]) return true;
        return false;
    }

    struct Visit {
        double gain, current;
    };

    // Move vertex i (neighbours a, b) to the least cost of its two segments.
    Visit visit(double* px, double* py, int64_t a, int64_t i, int64_t b, double step,
                double shrink) {
        const Point pa{px[a], py[a]}, pb{px[b], py[b]};
        double current = pair_cost(pa.x, pa.y, px[i], py[i], pb.x, pb.y);
        const double start = current;
        double x = px[i], y = py[i];
        // the corners of its cell first: a path wraps round the corner of an impassable cell,
        // which moves of one vertex at a time along x or y cannot reach when its neighbour is
        // blocked too
        const double cx = std::floor(x + 0.5), cy = std::floor(y + 0.5);
        if (near_impassable(static_cast<int64_t>(cy), static_cast<int64_t>(cx))) {
            for (double sx : {-0.5, 0.5}) {
                for (double sy : {-0.5, 0.5}) {
                    const double w = pair_cost(pa.x, pa.y, cx + sx, cy + sy, pb.x, pb.y);
                    if (w < current) x = cx + sx, y = cy + sy, current = w;
                }
            }
        }
        Best best = line_search(pa, x, y, pb, 1.0, 0.0, current, step, shrink);
        best = line_search(pa, best.x, best.y, pb, 0.0, 1.0, best.cost, step, shrink);
        // then along the resulting move: a valley not along the axes is followed too
        const double mx = best.x - px[i], my = best.y - py[i];
        const double norm = std::sqrt(mx * mx + my * my);
        if (std::abs(mx) > K::diagonal * step && std::abs(my) > K::diagonal * step)
            best = line_search(pa, best.x, best.y, pb, mx / norm, my / norm, best.cost, step,
                               shrink);
        px[i] = best.x, py[i] = best.y;
        return {start - best.cost, best.cost};
    }

    struct Total {
        double cost, scale;
    };

    Total total(const double* px, const double* py, const std::vector<int64_t>& next) {
        const int64_t n = static_cast<int64_t>(next.size());
        double w = 0.0, scale = 0.0;
        for (int64_t i = 0; i != n - 1; i = next[i]) {
            const double c = segment(px[i], py[i], px[next[i]], py[next[i]]);
            w += c;
            scale += std::abs(c);
        }
        return {w, scale};
    }

    // Relax the vertices in place; returns the indices of the vertices kept.  Each vertex
    // searches within its own step, which follows the size of its last moves; a vertex is
    // visited again only while it or a neighbour still gains.
    std::vector<int64_t> relax(Polyline& poly, double stop = K::relative_decrease) {
        double* px = poly.x.data();
        double* py = poly.y.data();
        const int64_t n = poly.size();
        std::vector<int64_t> next(n), prev(n);
        for (int64_t i = 0; i < n; ++i) next[i] = i + 1, prev[i] = i - 1;
        std::vector<char> active(n, 1), moved(n, 0);
        std::vector<double> step(n, K::step);
        // coarse line searches while sweeps still gain much, fine ones to converge
        double shrink = K::coarse_shrink;
        Total after = total(px, py, next);
        for (int sweep = 0; sweep < K::max_sweeps; ++sweep) {
            const Total before = after;
            const double scale = std::max(before.scale, 1e-300);
            // a vertex gaining less than this is settled
            const double settled = stop * scale / static_cast<double>(n);
            std::fill(moved.begin(), moved.end(), 0);
            for (int64_t i = next[0]; i != n - 1; i = next[i]) {
                const int64_t a = prev[i], b = next[i];
                if (!(active[i] || active[a] || active[b])) continue;
                const double x = px[i], y = py[i];
                const Visit v = visit(px, py, a, i, b, step[i], shrink);
                const double move = std::max(std::abs(px[i] - x), std::abs(py[i] - y));
                step[i] = std::min(K::max_step,
                                   std::max(std::max(4.0 * move, step[i] * 0.5), K::min_step));
                if (v.gain > settled) moved[i] = 1;
                // a vertex that no longer pays for itself goes
                const double direct = segment(px[a], py[a], px[b], py[b]);
                if (direct <= v.current + K::tie * std::abs(v.current)) {
                    next[a] = b, prev[b] = a;
                    moved[a] = moved[b] = 1;
                }
            }
            after = total(px, py, next);
            active = moved;
            const double decrease = before.cost - after.cost;
            if (shrink == K::coarse_shrink && decrease <= K::coarse_until * scale) {
                shrink = K::line_shrink;
                std::fill(active.begin(), active.end(), 1);
                continue;
            }
            const bool any = std::find(moved.begin(), moved.end(), 1) != moved.end();
            if (!any || decrease <= stop * scale) break;
        }
        std::vector<int64_t> kept{0};
        for (int64_t i = 0; i != n - 1;) {
            i = next[i];
            kept.push_back(i);
        }
        return kept;
    }

    struct Legs {
        Point first, second;  // unit pixel vectors
        double a, b;          // a·first + b·second is the segment's unit vector
    };

    // The pair of legs whose zig-zag the model at (x, y) (its cell's F, the DEM's tangent plane)
    // prices lowest along the unit vector (ux, uy), when it saves zigzag_gain of the straight
    // line's cost at least; a = 0 if none does.
    Legs cheapest_legs(double x, double y, double ux, double uy) {
        constexpr int n = K::zigzag_directions;
        const double straight = local_cost<Cost, Slope>(m_, x, y, ux, uy);
        double cosines[n], sines[n], costs[n];
        for (int k = 0; k < n; ++k) {
            // angles from the segment's direction, counter-clockwise
            const double angle = 2.0 * 3.141592653589793 * k / n;
            cosines[k] = std::cos(angle), sines[k] = std::sin(angle);
            const double dx = ux * cosines[k] - uy * sines[k], dy = uy * cosines[k] + ux * sines[k];
            costs[k] = local_cost<Cost, Slope>(m_, x, y, dx, dy);
        }
        Legs best{{0, 0}, {0, 0}, 0.0, 0.0};
        double least = straight - K::zigzag_gain * std::abs(straight);
        for (int i = 1; i < n / 2; ++i) {
            if (!(costs[i] < kInf)) continue;
            for (int j = n / 2 + 1; j < n; ++j) {
                // a·e_i + b·e_j = (1, 0) in the segment's frame
                const double det = cosines[i] * sines[j] - sines[i] * cosines[j];
                const double a = sines[j] / det, b = -sines[i] / det;
                if (!(a > 0.0 && b > 0.0)) continue;
                const double cost = a * costs[i] + b * costs[j];
                if (cost < least) {
                    least = cost;
                    best = {{ux * cosines[i] - uy * sines[i], uy * cosines[i] + ux * sines[i]},
                            {ux * cosines[j] - uy * sines[j], uy * cosines[j] + ux * sines[j]},
                            a, b};
                }
            }
        }
        return best;
    }

    // The vertices after (x0, y0) of a zig-zag of the legs to (x1, y1), about zigzag_period
    // of progress per pair of legs, appended to out; returns its cost on the map.
    double append_zigzag(double x0, double y0, double x1, double y1, const Legs& legs,
                         Polyline& out) {
        const double length = std::hypot(x1 - x0, y1 - y0);
        const int64_t periods = std::max<int64_t>(1, std::llround(length / K::zigzag_period));
        const double step = length / static_cast<double>(periods);
        double driven = 0.0, sx = x0, sy = y0;
        for (int64_t p = 1; p <= periods; ++p) {
            const double share = static_cast<double>(p) / static_cast<double>(periods);
            const double tx = sx + legs.a * step * legs.first.x;
            const double ty = sy + legs.a * step * legs.first.y;
            const double ex = p == periods ? x1 : x0 + (x1 - x0) * share;
            const double ey = p == periods ? y1 : y0 + (y1 - y0) * share;
            driven += segment(sx, sy, tx, ty) + segment(tx, ty, ex, ey);
            out.x.push_back(tx), out.y.push_back(ty);
            out.x.push_back(ex), out.y.push_back(ey);
            sx = ex, sy = ey;
        }
        return driven;
    }

    // The polyline with each segment that the local model drives cheaper as a zig-zag (and the
    // map does too) replaced by one, relaxed; its cost is updated.  The graph's arcs keep F:
    // where it is not convex, this is where the refinement finds the switchbacks.
    Polyline zigzagged(Polyline q, double& cost) {
        Polyline out;
        out.x.push_back(q.x[0]), out.y.push_back(q.y[0]);
        bool any = false;
        for (int64_t s = 0; s + 1 < q.size(); ++s) {
            const double x0 = q.x[s], y0 = q.y[s], x1 = q.x[s + 1], y1 = q.y[s + 1];
            const double length = std::hypot(x1 - x0, y1 - y0);
            const size_t mark = out.x.size();
            if (length > K::zigzag_period) {
                const Legs legs = cheapest_legs(0.5 * (x0 + x1), 0.5 * (y0 + y1),
                                                (x1 - x0) / length, (y1 - y0) / length);
                // the map must agree: cheaper ground, walls, the raster's edge
                if (legs.a > 0.0 &&
                    append_zigzag(x0, y0, x1, y1, legs, out) < segment(x0, y0, x1, y1)) {
                    any = true;
                    continue;
                }
                out.x.resize(mark), out.y.resize(mark);
            }
            out.x.push_back(x1), out.y.push_back(y1);
        }
        if (!any) return q;
        Polyline r = pick(out.x.data(), out.y.data(), relax(out));
        const double updated = polyline_cost(r);
        if (!(updated < cost)) return q;
        cost = updated;
        return r;
    }

    // The polyline halved and relaxed, level after level, while that still gains (the optimum
    // curves where the cost varies along it); its cost is updated.
    Polyline followed(Polyline q, double& cost) {
        for (int level = 0; level < K::max_levels; ++level) {
            Polyline r = halved(q);
            if (r.size() == q.size()) break;
            r = pick(r.x.data(), r.y.data(), relax(r, K::split_stop));
            const double updated = polyline_cost(r);
            if (!(updated < cost)) break;
            const bool done = cost - updated <= K::split_gain * std::abs(cost);
            q = std::move(r), cost = updated;
            if (done) break;
        }
        return q;
    }

    // The polyline with the midpoint of every segment longer than min_split added.
    static Polyline halved(const Polyline& poly) {
        Polyline out;
        out.x.push_back(poly.x[0]), out.y.push_back(poly.y[0]);
        for (int64_t s = 0; s + 1 < poly.size(); ++s) {
            const double x0 = poly.x[s], y0 = poly.y[s], x1 = poly.x[s + 1], y1 = poly.y[s + 1];
            const double dx = x1 - x0, dy = y1 - y0;
            if (dx * dx + dy * dy > K::min_split * K::min_split)
                out.x.push_back(x0 + 0.5 * dx), out.y.push_back(y0 + 0.5 * dy);
            out.x.push_back(x1), out.y.push_back(y1);
        }
        return out;
    }

    // The polyline with a vertex added wherever a segment passes from one unit to another,
    // exactly on the edge crossed, so that relaxation slides it along the edge (refraction).
    Polyline with_crossings(const Polyline& poly) {
        Polyline out;
        out.x.push_back(poly.x[0]), out.y.push_back(poly.y[0]);
        for (int64_t s = 0; s + 1 < poly.size(); ++s) {
            const double x0 = poly.x[s], y0 = poly.y[s], x1 = poly.x[s + 1], y1 = poly.y[s + 1];
            const int64_t n = pieces_.walk(x0, y0, x1, y1);
            const int64_t* rows = pieces_.rows.data();
            const int64_t* cols = pieces_.cols.data();
            double t = 0.0;
            for (int64_t p = 0; p + 1 < n; ++p) {
                t += pieces_.fracs[p];
                const bool inside = m_.inside(rows[p], cols[p]) && m_.inside(rows[p + 1], cols[p + 1]);
                const double dx = x1 - x0, dy = y1 - y0;
                const bool near = std::min(t, 1.0 - t) * std::sqrt(dx * dx + dy * dy) < 1e-6;
                if (inside && !near &&
                    m_.unit_index(rows[p], cols[p]) != m_.unit_index(rows[p + 1], cols[p + 1])) {
                    double x = x0 + t * (x1 - x0), y = y0 + t * (y1 - y0);
                    if (cols[p] != cols[p + 1]) x = 0.5 * static_cast<double>(cols[p] + cols[p + 1]);
                    if (rows[p] != rows[p + 1]) y = 0.5 * static_cast<double>(rows[p] + rows[p + 1]);
                    out.x.push_back(x), out.y.push_back(y);
                }
            }
            out.x.push_back(x1), out.y.push_back(y1);
        }
        return out;
    }

    const SegmentModel& m_;
    PieceBuffers pieces_;
};

}  // namespace anisonav
