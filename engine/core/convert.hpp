// numpy arrays → engine views, for the bindings only.
//
// Arrays are taken as they are (no implicit conversion, which would copy an output and lose
// what the kernel writes into it): a wrong dtype or rank is a TypeError naming the argument.
#pragma once

#include <nanobind/nanobind.h>
#include <nanobind/ndarray.h>

#include <string>
#include <type_traits>

#include "core/views.hpp"

namespace anisonav {

namespace nb = nanobind;

namespace detail {

// A view (View: any strides; Dense: C-contiguous only) of a numpy array of dtype T and rank N.
template <template <class, int> class V, class T, int N>
V<T, N> viewed(nb::handle obj, const char* name) {
    constexpr bool dense = std::is_same_v<V<T, N>, Dense<T, N>>;
    using Array = std::conditional_t<dense, nb::ndarray<T, nb::device::cpu, nb::c_contig>,
                                     nb::ndarray<T, nb::device::cpu>>;
    Array array;
    if (!nb::try_cast(obj, array, false)) {
        throw nb::type_error((std::string("anisonav._engine: ") + name +
                              (dense ? " must be a C-contiguous numpy array of the kernel's dtype"
                                     : " must be a numpy array of the kernel's dtype"))
                                 .c_str());
    }
    if (static_cast<int>(array.ndim()) != N) {
        throw nb::type_error((std::string("anisonav._engine: ") + name + " must have " +
                              std::to_string(N) + " dimensions, not " +
                              std::to_string(array.ndim()))
                                 .c_str());
    }
    V<T, N> view;
    view.data = static_cast<T*>(array.data());
    for (int d = 0; d < N; ++d) {
        view.shape[d] = static_cast<int64_t>(array.shape(d));
        if constexpr (!dense) view.stride[d] = static_cast<int64_t>(array.stride(d));
    }
    return view;
}

// The unit raster, one byte or two per cell by its dtype.
template <template <class, int> class V, class Index>
Index unit_index_viewed(nb::handle obj, const char* name) {
    Index index;
    auto shape_of = [&](const auto& v) {
        index.rows = v.shape[0];
        index.cols = v.shape[1];
        if constexpr (requires { index.row_stride; }) {
            index.row_stride = v.stride[0];
            index.col_stride = v.stride[1];
        }
    };
    if (nb::cast<int>(obj.attr("dtype").attr("itemsize")) == 1) {
        const auto v = viewed<V, const uint8_t, 2>(obj, name);
        index.narrow = v.data;
        shape_of(v);
    } else {
        const auto v = viewed<V, const uint16_t, 2>(obj, name);
        index.wide = v.data;
        shape_of(v);
    }
    return index;
}

}  // namespace detail

template <class T, int N>
View<T, N> view_of(nb::handle obj, const char* name) {
    return detail::viewed<View, T, N>(obj, name);
}

// Whether a numpy array holds 4-byte values (float32 frictions, read as they are stored).
inline bool single_precision(nb::handle obj) {
    return nb::cast<int>(obj.attr("dtype").attr("itemsize")) == 4;
}

// Whether per-cell coefficients (rows, cols, 1 or 6) hold one value per cell (a friction).
inline bool one_per_cell(nb::handle obj) {
    return nb::cast<int64_t>(obj.attr("shape")[2]) == 1;
}

// A C-contiguous array (a TypeError naming the argument otherwise).
template <class T, int N>
Dense<T, N> dense_of(nb::handle obj, const char* name) {
    return detail::viewed<Dense, T, N>(obj, name);
}

// The same for an attribute of a Python object (the named tuples the search modules build).
template <class T, int N>
View<T, N> attr_view(nb::handle obj, const char* name) {
    return view_of<T, N>(obj.attr(name), name);
}

template <class T, int N>
Dense<T, N> attr_dense(nb::handle obj, const char* name) {
    return dense_of<T, N>(obj.attr(name), name);
}

inline UnitIndex unit_index_of(nb::handle obj, const char* name) {
    return detail::unit_index_viewed<View, UnitIndex>(obj, name);
}

inline DenseUnitIndex dense_unit_index_of(nb::handle obj, const char* name) {
    return detail::unit_index_viewed<Dense, DenseUnitIndex>(obj, name);
}

}  // namespace anisonav
