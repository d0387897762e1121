// Views of numpy arrays: a pointer, a shape and strides in elements, indexed like numpy.
//
// The engine never copies or owns the arrays a kernel reads or writes: the Python caller
// keeps them alive for the call.  Strides are kept, so a view of a slice is read in place.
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

}  // namespace anisonav
