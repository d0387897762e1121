// Views of numpy arrays, indexed like numpy: View (a pointer, a shape and strides in elements,
// so that a slice or a broadcast array is read in place) and Dense (C-contiguous arrays only,
// so that an index costs what it costs in a plain C array: the searches read several arrays
// per arc, and run-time strides made them markedly slower).
//
// The engine never copies or owns the arrays a kernel reads or writes: the Python caller
// keeps them alive for the call.
#pragma once

#include <cstddef>
#include <cstdint>

namespace anisonav {

template <class T, int N>
struct View {
    T* data = nullptr;
    int64_t shape[N] = {};
    int64_t stride[N] = {};

    template <class... I>
    T& operator()(I... index) const {
        static_assert(sizeof...(I) == N, "one index per dimension");
        const int64_t at[N] = {static_cast<int64_t>(index)...};
        int64_t offset = 0;
        for (int d = 0; d < N; ++d) offset += at[d] * stride[d];
        return data[offset];
    }

    T& operator[](int64_t i) const
        requires(N == 1)
    {
        return data[i * stride[0]];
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
    int64_t row_stride = 0, col_stride = 0;

    int64_t operator()(int64_t row, int64_t col) const {
        const int64_t at = row * row_stride + col * col_stride;
        return narrow ? narrow[at] : wide[at];
    }
};

// A C-contiguous array: offsets from the shape alone.
template <class T, int N>
struct Dense {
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
};

// The unit of each cell of a C-contiguous unit raster (one or two bytes per cell).
struct DenseUnitIndex {
    const uint8_t* narrow = nullptr;
    const uint16_t* wide = nullptr;
    int64_t rows = 0, cols = 0;

    int64_t operator()(int64_t row, int64_t col) const {
        const int64_t at = row * cols + col;
        return narrow ? narrow[at] : wide[at];
    }
};

}  // namespace anisonav
