// Coarse bounds priced ahead of the bounded search, on a second thread (anisonav.search.prefetch
// explains the order, the pace and why the race is harmless).
//
// The thread prices blocks, in the order given, into the search's dh[:, 1] where it is still 0,
// keeping within a lookahead of the key the search closed last (progress[0]), and stops when
// asked.  Both threads write a bound as one relaxed atomic store of the very same value.
#pragma once

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdint>
#include <exception>
#include <stdexcept>
#include <thread>
#include <vector>

#include "astar/cell_bound.hpp"

#if defined(__linux__)
#include <sys/mman.h>
#include <unistd.h>
#if !defined(MADV_POPULATE_WRITE)  // C library headers older than the kernel (manylinux wheels)
#define MADV_POPULATE_WRITE 23     // the kernel's value; an older kernel refuses it (EINVAL)
#endif
#endif

namespace anisonav {

// The search's state arrays made resident (as if written, contents unchanged) a block ahead of
// the search, by the helper that prices the block's bounds.  The arrays are lazily zeroed
// anonymous memory: a page the search first reads maps the kernel's zero page, and its first
// write then replaces that mapping, which, with a second thread running, costs every CPU of the
// process a TLB flush (an interrupt each).  A page made resident first is written in place.
// Each page is asked for once (madvise MADV_POPULATE_WRITE, Linux 5.14); elsewhere, or where
// the kernel refuses, nothing is done and the search pays the faults as before.
class PagePopulator {
  public:
    struct Array {
        const char* data = nullptr;
        int64_t element = 0;  // bytes per cell
    };

    PagePopulator() = default;
    explicit PagePopulator(std::vector<Array> arrays, int64_t cells) : arrays_(std::move(arrays)) {
#if defined(__linux__) && defined(MADV_POPULATE_WRITE)
        page_ = static_cast<int64_t>(sysconf(_SC_PAGESIZE));
        if (page_ <= 0) return;
        for (const Array& a : arrays_) {
            const auto first = reinterpret_cast<uintptr_t>(a.data) / page_;
            const auto end = reinterpret_cast<uintptr_t>(a.data) + cells * a.element;
            const auto last = (end + page_ - 1) / page_;
            done_.emplace_back(last - first, false);
            first_page_.push_back(first);
        }
        enabled_ = true;
#else
        (void)cells;
#endif
    }

    // Make the pages of cells [begin, end) of every array resident.
    void touch(int64_t begin, int64_t end) {
#if defined(__linux__) && defined(MADV_POPULATE_WRITE)
        if (!enabled_) return;
        for (size_t i = 0; i < arrays_.size(); ++i) {
            const uintptr_t base = reinterpret_cast<uintptr_t>(arrays_[i].data);
            const uintptr_t lo = (base + begin * arrays_[i].element) / page_ - first_page_[i];
            const uintptr_t hi = (base + end * arrays_[i].element - 1) / page_ - first_page_[i];
            std::vector<bool>& done = done_[i];
            for (uintptr_t q = lo; q <= hi;) {  // runs of pages not asked for yet, one call each
                if (done[q]) {
                    ++q;
                    continue;
                }
                uintptr_t r = q;
                while (r <= hi && !done[r]) done[r++] = true;
                void* at = reinterpret_cast<void*>((first_page_[i] + q) * page_);
                if (madvise(at, (r - q) * page_, MADV_POPULATE_WRITE) != 0) {
                    enabled_ = false;  // an older kernel, or memory it will not populate
                    return;
                }
                q = r;
            }
        }
#else
        (void)begin, (void)end;
#endif
    }

  private:
    std::vector<Array> arrays_;
    std::vector<std::vector<bool>> done_;
    std::vector<uintptr_t> first_page_;
    int64_t page_ = 0;
    bool enabled_ = false;
};

// Price the bound of every cell of blocks[first:last] (flat block indices of a rows × cols
// grid) into dh[:, 1] where it is still 0; returns the cells priced.
inline int64_t fill_bounds(const CoarseBoundTables& b, int64_t rows, int64_t cols,
                           const View<const int64_t, 1>& blocks, int64_t first, int64_t last,
                           const View<double, 2>& dh, PagePopulator* pages = nullptr) {
    const int64_t nbc = b.rho.shape[1];
    const int64_t n_blocks = b.rho.size();
    int64_t priced = 0;
    for (int64_t i = first; i < last; ++i) {
        if (blocks[i] < 0 || blocks[i] >= n_blocks)
            throw std::out_of_range("anisonav._engine: a prefetch block lies outside the grid");
        const int64_t bi = blocks[i] / nbc, bj = blocks[i] % nbc;
        for (int64_t r = bi * b.k; r < std::min((bi + 1) * b.k, rows); ++r) {
            if (pages != nullptr)
                pages->touch(r * cols + bj * b.k, r * cols + std::min((bj + 1) * b.k, cols));
            for (int64_t c = bj * b.k; c < std::min((bj + 1) * b.k, cols); ++c) {
                std::atomic_ref<double> slot(dh(r * cols + c, 1));
                if (slot.load(std::memory_order_relaxed) == 0.0) {  // the search may have priced it
                    slot.store(cell_bound(b, r, c), std::memory_order_relaxed);
                    ++priced;
                }
            }
        }
    }
    return priced;
}

// How the helper keeps pace with the search.
struct PrefetchPace {
    int64_t chunk = 64;         // blocks per step, between which it checks whether to stop
    double lookahead = 0.005;   // share of the search's first key it may run ahead of it
    double pause = 0.0005;      // seconds it waits when that far ahead
};

// A helper thread pricing a bound's blocks in a given order (keys ascending: each block's
// least h_s + h) while a search runs; started and joined around the search.
class BoundPrefetch {
public:
    BoundPrefetch(CoarseBoundTables tables, int64_t rows, int64_t cols,
                  View<const int64_t, 1> blocks, View<const double, 1> keys, PrefetchPace pace)
        : b_(tables), rows_(rows), cols_(cols), blocks_(blocks), keys_(keys), pace_(pace) {}

    BoundPrefetch(const BoundPrefetch&) = delete;
    BoundPrefetch& operator=(const BoundPrefetch&) = delete;
    ~BoundPrefetch() { stop_and_join(); }

    // Start pricing into dh, paced by progress[0]; the search's keys are at least
    // scale·(h_s + h). `pages`: the search's state arrays, made resident block by block.
    void start(View<double, 2> dh, View<double, 1> progress, double scale,
               PagePopulator pages = PagePopulator()) {
        if (worker_.joinable()) throw std::logic_error("anisonav._engine: the prefetch is running");
        pages_ = std::move(pages);
        stop_.store(false);
        error_ = nullptr;
        worker_ = std::thread([this, dh, progress, scale] {
            try {
                run(dh, progress, scale);
            } catch (...) {
                error_ = std::current_exception();  // rethrown by join()
            }
        });
    }

    // Stop the thread and wait for it; the cells it priced (an error on it is raised here).
    int64_t join() {
        stop_and_join();
        if (error_) std::rethrow_exception(std::exchange(error_, nullptr));
        return priced_;
    }

    int64_t priced() const { return priced_; }

private:
    void stop_and_join() {
        stop_.store(true);
        if (worker_.joinable()) worker_.join();
    }

    void run(View<double, 2> dh, View<double, 1> progress, double scale) {
        const int64_t n = blocks_.shape[0];
        int64_t done = 0;
        double ahead = 0.0;
        bool paced = false;
        const double* key_begin = keys_.data;
        while (done < n) {
            const double reach =
                std::atomic_ref<double>(progress[0]).load(std::memory_order_relaxed);
            if (reach > 0.0 && !paced) {
                ahead = pace_.lookahead * reach;
                paced = true;
            }
            const double limit = (reach + ahead) / scale;
            const int64_t within = std::upper_bound(key_begin, key_begin + n, limit) - key_begin;
            const int64_t last = std::min(done + pace_.chunk, within);
            const bool idle = last <= done;  // far enough ahead, or the search has not started
            if (!idle) {
                priced_ += fill_bounds(b_, rows_, cols_, blocks_, done, last, dh, &pages_);
                done = last;
            }
            if (stop_.load()) break;
            if (idle) std::this_thread::sleep_for(std::chrono::duration<double>(pace_.pause));
        }
    }

    CoarseBoundTables b_;
    int64_t rows_, cols_;
    View<const int64_t, 1> blocks_;
    View<const double, 1> keys_;
    PrefetchPace pace_;
    PagePopulator pages_;
    std::thread worker_;
    std::atomic<bool> stop_{false};
    std::exception_ptr error_;
    int64_t priced_ = 0;
};

}  // namespace anisonav
