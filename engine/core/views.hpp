// Views of C-contiguous numpy arrays: a pointer and a shape, indexed like numpy.
//
// The engine never copies or owns the arrays a kernel reads or writes: the Python caller
// keeps them alive for the call.  Only C-contiguous arrays are viewed (the bindings refuse
// others), so that an index costs what it costs in a plain C array: the searches read several
// arrays per arc, and run-time strides made them markedly slower.
#pragma once

#include <cstddef>
#include <cstdint>

namespace anisonav {

template <class T, int N>
struct View {
    T* data = nullptr;
    int64_t shape[N] = {};

    template <class... I>
    T& operator()(I... index) const {
        static_assert(sizeof...(I) == N, "one index per dimension");
        const int64_t at[N] = {static_cast<int64_t>(index)...};
        int64_t offset = at[0];
        for (int d = 1; d < N; ++d) offset = offset * shape[d] + at[d];
        return data[offset];
    }

    T& operator[](int64_t i) const
        requires(N == 1)
    {
        return data[i];
    }

    int64_t size() const {
        int64_t n = 1;
        for (int d = 0; d < N; ++d) n *= shape[d];
        return n;
    }
};

// The unit of each cell: one byte per cell, two where a legend has more than 256 units.
struct UnitIndex {
    const uint8_t* narrow = nullptr;
    const uint16_t* wide = nullptr;
    int64_t rows = 0, cols = 0;

    int64_t operator()(int64_t row, int64_t col) const {
        const int64_t at = row * cols + col;
        return narrow ? narrow[at] : wide[at];
    }
};

}  // namespace anisonav
