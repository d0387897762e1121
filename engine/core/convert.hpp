// numpy arrays → engine views, for the bindings only.
//
// Arrays are taken as they are (no implicit conversion, which would copy an output and lose
// what the kernel writes into it): a wrong dtype or rank is a TypeError naming the argument.
#pragma once

#include <nanobind/nanobind.h>
#include <nanobind/ndarray.h>

#include <string>

#include "core/views.hpp"

namespace anisonav {

namespace nb = nanobind;

template <class T, int N>
View<T, N> view_of(nb::handle obj, const char* name) {
    nb::ndarray<T, nb::device::cpu> array;
    if (!nb::try_cast(obj, array, false)) {
        throw nb::type_error((std::string("anisonav._engine: ") + name +
                              " must be a numpy array of the kernel's dtype")
                                 .c_str());
    }
    if (static_cast<int>(array.ndim()) != N) {
        throw nb::type_error((std::string("anisonav._engine: ") + name + " must have " +
                              std::to_string(N) + " dimensions, not " +
                              std::to_string(array.ndim()))
                                 .c_str());
    }
    View<T, N> view;
    view.data = static_cast<T*>(array.data());
    for (int d = 0; d < N; ++d) {
        view.shape[d] = static_cast<int64_t>(array.shape(d));
        view.stride[d] = static_cast<int64_t>(array.stride(d));
    }
    return view;
}

// A C-contiguous array (a TypeError naming the argument otherwise).
template <class T, int N>
Dense<T, N> dense_of(nb::handle obj, const char* name) {
    nb::ndarray<T, nb::device::cpu, nb::c_contig> array;
    if (!nb::try_cast(obj, array, false)) {
        throw nb::type_error((std::string("anisonav._engine: ") + name +
                              " must be a C-contiguous numpy array of the kernel's dtype")
                                 .c_str());
    }
    if (static_cast<int>(array.ndim()) != N) {
        throw nb::type_error((std::string("anisonav._engine: ") + name + " must have " +
                              std::to_string(N) + " dimensions, not " +
                              std::to_string(array.ndim()))
                                 .c_str());
    }
    Dense<T, N> view;
    view.data = static_cast<T*>(array.data());
    for (int d = 0; d < N; ++d) view.shape[d] = static_cast<int64_t>(array.shape(d));
    return view;
}

template <class T, int N>
Dense<T, N> attr_dense(nb::handle obj, const char* name) {
    return dense_of<T, N>(obj.attr(name), name);
}

inline DenseUnitIndex dense_unit_index_of(nb::handle obj, const char* name) {
    DenseUnitIndex index;
    if (nb::cast<int>(obj.attr("dtype").attr("itemsize")) == 1) {
        const auto v = dense_of<const uint8_t, 2>(obj, name);
        index.narrow = v.data;
        index.rows = v.shape[0];
        index.cols = v.shape[1];
    } else {
        const auto v = dense_of<const uint16_t, 2>(obj, name);
        index.wide = v.data;
        index.rows = v.shape[0];
        index.cols = v.shape[1];
    }
    return index;
}

// The same for an attribute of a Python object (the named tuples the search modules build).
template <class T, int N>
View<T, N> attr_view(nb::handle obj, const char* name) {
    return view_of<T, N>(obj.attr(name), name);
}

inline UnitIndex unit_index_of(nb::handle obj, const char* name) {
    UnitIndex index;
    if (nb::cast<int>(obj.attr("dtype").attr("itemsize")) == 1) {
        auto v = view_of<const uint8_t, 2>(obj, name);
        index.narrow = v.data;
        index.rows = v.shape[0];
        index.cols = v.shape[1];
        index.row_stride = v.stride[0];
        index.col_stride = v.stride[1];
    } else {
        auto v = view_of<const uint16_t, 2>(obj, name);
        index.wide = v.data;
        index.rows = v.shape[0];
        index.cols = v.shape[1];
        index.row_stride = v.stride[0];
        index.col_stride = v.stride[1];
    }
    return index;
}

}  // namespace anisonav
