// numpy <-> cv::Mat for the cvomni bindings: every register_*.cpp converts through these, so every function
// accepts the same layouts and says the same things about wrong ones.
//
// Inputs (always copied into an owning, continuous CV_64F / image Mat, so the GIL can be released after):
//   points   (N, 2) or (N, 1, 2) or (1, N, 2), float32 or float64, any strides (C, Fortran, views);
//            plain Python sequences are converted with numpy.asarray(dtype=float64)
//   rays     (N, 3) or (N, 1, 3) the same way
//   vector   (N,) or (N, 1) float32/float64 (per-point scores)
//   matrix   (r, c) float32/float64 (E, R, QEP coefficients)
//   image    (H, W) or (H, W, C), C in {1, 3, 4}: uint8, uint16, int16, float32, float64; other integer
//            dtypes are converted to CV_32S when their values fit
//   mask     (N,) or (N, 1), bool or any integer dtype; non-zero = 1
// Wrong dtype -> TypeError, wrong shape -> ValueError, with the argument's name in the message.
// Outputs: numpy arrays owning a copy of the Mat (never a view of C++ memory).
// cv::Exception becomes ValueError (TypeError for StsUnsupportedFormat) carrying OpenCV's err text only.
#ifndef CVOMNI_PYTHON_CONVERT_HPP
#define CVOMNI_PYTHON_CONVERT_HPP

#include <pybind11/complex.h>
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>
#include <pybind11/typing.h>

#include <opencv2/core.hpp>

#include <cmath>
#include <complex>
#include <cstdint>
#include <cstring>
#include <limits>
#include <string>
#include <vector>

namespace cvomni_py {

namespace py = pybind11;
using namespace pybind11::literals;

inline bool anyObjectCheck(PyObject*) { return true; }

/** Any Python object an argument converts from (ndarray, list, tuple, ...). Spelled numpy.typing.ArrayLike in
the signatures and the .pyi stubs; the converters below say what is accepted. */
class ArrayLike : public py::object {
public:
    PYBIND11_OBJECT_DEFAULT(ArrayLike, object, anyObjectCheck)
};

/** "(3, 1, 2)" */
inline std::string shapeString(const py::array& a)
{
    std::string s = "(";
    for (py::ssize_t i = 0; i < a.ndim(); ++i) {
        if (i)
            s += ", ";
        s += std::to_string(a.shape(i));
    }
    if (a.ndim() == 1)
        s += ",";
    return s + ")";
}

inline std::string dtypeString(const py::array& a) { return py::str(a.dtype()).cast<std::string>(); }

/** The object as a numpy array without copying when it already is one; sequences go through numpy.asarray
(float64 for numbers). Objects numpy cannot turn into a numeric array raise TypeError. */
inline py::array asArray(const py::handle& obj, const char* name)
{
    if (py::isinstance<py::array>(obj))
        return py::reinterpret_borrow<py::array>(obj);
    if (obj.is_none())
        throw py::type_error(std::string(name) + " must be an array, got None");
    py::module_ np = py::module_::import("numpy");
    py::object a;
    try {
        a = np.attr("asarray")(obj);
    } catch (py::error_already_set& e) {
        throw py::type_error(std::string(name) + " must be array-like: " + e.what());
    }
    py::array arr = py::reinterpret_borrow<py::array>(a);
    const char kind = arr.dtype().kind();
    if (kind == 'i' || kind == 'u' || kind == 'b')  // a list of ints is a list of coordinates
        arr = py::reinterpret_borrow<py::array>(np.attr("asarray")(obj, "dtype"_a = "float64"));
    return arr;
}

/** Element (i, j) (strided, any byte layout numpy allows) of a float32/float64 2-D view, as double. */
template <typename T>
inline void copyStrided2d(const py::array& a, py::ssize_t rows, py::ssize_t cols, py::ssize_t rowStride,
                          py::ssize_t colStride, cv::Mat& out)
{
    const char* base = static_cast<const char*>(a.data());
    for (py::ssize_t i = 0; i < rows; ++i) {
        double* dst = out.ptr<double>(static_cast<int>(i));
        const char* row = base + i * rowStride;
        for (py::ssize_t j = 0; j < cols; ++j) {
            T v;
            std::memcpy(&v, row + j * colStride, sizeof(T));
            dst[j] = static_cast<double>(v);
        }
    }
}

inline void requireFloat(const py::array& a, const char* name)
{
    const char kind = a.dtype().kind();
    const auto size = a.dtype().itemsize();
    if (kind != 'f' || (size != 4 && size != 8))
        throw py::type_error(std::string(name) + " must be a float32 or float64 array (got dtype " +
                             dtypeString(a) + ")");
    if (!a.dtype().attr("isnative").cast<bool>())
        throw py::type_error(std::string(name) + " must be in native byte order (got dtype " +
                             dtypeString(a) + ")");
}

/** A rows x cols float array into an owning CV_64F Mat, whatever its strides. */
inline cv::Mat copyFloat2d(const py::array& a, py::ssize_t rows, py::ssize_t cols, py::ssize_t rowStride,
                           py::ssize_t colStride)
{
    cv::Mat out(static_cast<int>(rows), static_cast<int>(cols), CV_64F);
    if (rows == 0 || cols == 0)
        return out;
    if (a.dtype().itemsize() == 8)
        copyStrided2d<double>(a, rows, cols, rowStride, colStride, out);
    else
        copyStrided2d<float>(a, rows, cols, rowStride, colStride, out);
    return out;
}

/** N x dims points: (N, dims), (N, 1, dims), (1, N, dims); a single (dims,) point is accepted as 1 x dims.
Values are copied as they are: NaN/inf are reported by the C++ function, with its own message. */
inline cv::Mat pointsFromNumpy(const py::handle& obj, int dims, const char* name)
{
    py::array a = asArray(obj, name);
    requireFloat(a, name);
    const auto nd = a.ndim();
    py::ssize_t n = -1, rowStride = 0, colStride = 0;
    if (nd == 2 && a.shape(1) == dims) {
        n = a.shape(0);
        rowStride = a.strides(0);
        colStride = a.strides(1);
    } else if (nd == 3 && a.shape(1) == 1 && a.shape(2) == dims) {
        n = a.shape(0);
        rowStride = a.strides(0);
        colStride = a.strides(2);
    } else if (nd == 3 && a.shape(0) == 1 && a.shape(2) == dims) {
        n = a.shape(1);
        rowStride = a.strides(1);
        colStride = a.strides(2);
    } else if (nd == 1 && a.shape(0) == dims) {
        n = 1;
        colStride = a.strides(0);
    }
    if (n < 0) {
        const std::string d = std::to_string(dims);
        throw py::value_error(std::string(name) + " must have shape (N, " + d + ") or (N, 1, " + d +
                              ") (got shape " + shapeString(a) + ")");
    }
    if (n > std::numeric_limits<int>::max())
        throw py::value_error(std::string(name) + " has too many points");
    return copyFloat2d(a, n, dims, rowStride, colStride);
}

inline cv::Mat points2dFromNumpy(const py::handle& obj, const char* name) { return pointsFromNumpy(obj, 2, name); }
inline cv::Mat points3dFromNumpy(const py::handle& obj, const char* name) { return pointsFromNumpy(obj, 3, name); }

/** A 2-D float matrix into CV_64F. rows/cols < 0 accept any size; otherwise the shape must match. */
inline cv::Mat matrixFromNumpy(const py::handle& obj, const char* name, int rows = -1, int cols = -1)
{
    py::array a = asArray(obj, name);
    requireFloat(a, name);
    if (a.ndim() != 2 || (rows >= 0 && a.shape(0) != rows) || (cols >= 0 && a.shape(1) != cols)) {
        std::string want = rows >= 0 ? "(" + std::to_string(rows) + ", " + std::to_string(cols) + ")"
                                     : "a 2-D array";
        throw py::value_error(std::string(name) + " must have shape " + want + " (got shape " + shapeString(a) +
                              ")");
    }
    return copyFloat2d(a, a.shape(0), a.shape(1), a.strides(0), a.strides(1));
}

/** A 1-D float vector (N,) or (N, 1) into an N x 1 CV_64F Mat (per-point scores, weights). */
inline cv::Mat vectorFromNumpy(const py::handle& obj, const char* name)
{
    py::array a = asArray(obj, name);
    requireFloat(a, name);
    if (a.ndim() == 1)
        return copyFloat2d(a, a.shape(0), 1, a.strides(0), 0);
    if (a.ndim() == 2 && a.shape(1) == 1)
        return copyFloat2d(a, a.shape(0), 1, a.strides(0), 0);
    throw py::value_error(std::string(name) + " must have shape (N,) (got shape " + shapeString(a) + ")");
}

/** A per-point mask: (N,) or (N, 1), bool or integer; non-zero = 1. Returns N x 1 CV_8U. */
inline cv::Mat maskFromNumpy(const py::handle& obj, const char* name)
{
    py::array a = asArray(obj, name);
    const char kind = a.dtype().kind();
    if (kind != 'b' && kind != 'u' && kind != 'i' && kind != 'f')
        throw py::type_error(std::string(name) + " must be a bool or integer array (got dtype " +
                             dtypeString(a) + ")");
    if (!(a.ndim() == 1 || (a.ndim() == 2 && a.shape(1) == 1)))
        throw py::value_error(std::string(name) + " must have shape (N,) or (N, 1) (got shape " +
                              shapeString(a) + ")");
    py::module_ np = py::module_::import("numpy");
    if (kind == 'f' && np.attr("isnan")(a).attr("any")().cast<bool>())
        throw py::value_error(std::string(name) + " has NaN entries (a mask is 0 or non-zero, NaN is neither)");
    py::array flat = py::reinterpret_borrow<py::array>(
        np.attr("ascontiguousarray")(np.attr("not_equal")(a.attr("reshape")(-1), 0), "dtype"_a = "uint8"));
    const int n = static_cast<int>(flat.shape(0));
    cv::Mat out(n, 1, CV_8U);
    if (n > 0)
        std::memcpy(out.data, flat.data(), static_cast<size_t>(n));
    return out;
}

/** An optional per-point mask (None: empty) of n points: maskFromNumpy, then ValueError unless it has n entries. */
inline cv::Mat pointMaskFromNumpy(const py::handle& obj, int n, const char* name)
{
    if (obj.is_none())
        return cv::Mat();
    cv::Mat m = maskFromNumpy(obj, name);
    if (m.rows != n)
        throw py::value_error(std::string(name) + " must have one entry per point (got " + std::to_string(m.rows) +
                              " for " + std::to_string(n) + " points)");
    return m;
}

/** An image: (H, W) or (H, W, C) with C in {1, 3, 4}. uint8 -> CV_8U, uint16 -> CV_16U, int16 -> CV_16S,
float32 -> CV_32F, float64 -> CV_64F, bool -> CV_8U (0/1), int8 -> CV_16S, other integers -> CV_32S when the values
fit (ValueError otherwise). The pixels are copied into a continuous Mat. */
inline cv::Mat imageFromNumpy(const py::handle& obj, const char* name)
{
    py::array a = asArray(obj, name);
    const char kind = a.dtype().kind();
    const auto size = a.dtype().itemsize();
    if (!(a.ndim() == 2 || (a.ndim() == 3 && (a.shape(2) == 1 || a.shape(2) == 3 || a.shape(2) == 4))))
        throw py::value_error(std::string(name) + " must have shape (H, W) or (H, W, C) with C = 1, 3 or 4 (got shape " +
                              shapeString(a) + ")");
    if (a.shape(0) == 0 || a.shape(1) == 0)
        throw py::value_error(std::string(name) + " is empty (shape " + shapeString(a) + ")");
    if (a.shape(0) > std::numeric_limits<int>::max() || a.shape(1) > std::numeric_limits<int>::max())
        throw py::value_error(std::string(name) + " is too large");
    py::module_ np = py::module_::import("numpy");
    const char* target = nullptr;
    int depth = -1;
    if (kind == 'u' && size == 1) { target = "uint8"; depth = CV_8U; }
    else if (kind == 'b') { target = "uint8"; depth = CV_8U; }
    else if (kind == 'u' && size == 2) { target = "uint16"; depth = CV_16U; }
    else if (kind == 'i' && size == 2) { target = "int16"; depth = CV_16S; }
    else if (kind == 'i' && size == 1) { target = "int16"; depth = CV_16S; }
    else if (kind == 'f' && size == 4) { target = "float32"; depth = CV_32F; }
    else if (kind == 'f' && size == 8) { target = "float64"; depth = CV_64F; }
    else if (kind == 'i' || kind == 'u') {
        if (a.size() > 0) {
            const auto lo = np.attr("min")(a).cast<long double>();
            const auto hi = np.attr("max")(a).cast<long double>();
            if (lo < std::numeric_limits<int32_t>::min() || hi > std::numeric_limits<int32_t>::max())
                throw py::value_error(std::string(name) + " has integer values outside the int32 range");
        }
        target = "int32";
        depth = CV_32S;
    } else {
        throw py::type_error(std::string(name) + " must be an image array of dtype uint8, uint16, int16, int32, "
                             "float32 or float64 (got dtype " + dtypeString(a) + ")");
    }
    py::array c = py::reinterpret_borrow<py::array>(np.attr("ascontiguousarray")(a, "dtype"_a = target));
    const int channels = c.ndim() == 3 ? static_cast<int>(c.shape(2)) : 1;
    cv::Mat out(static_cast<int>(c.shape(0)), static_cast<int>(c.shape(1)), CV_MAKETYPE(depth, channels));
    std::memcpy(out.data, c.data(), out.total() * out.elemSize());
    return out;
}

/** imageFromNumpy for the functions that take 8- and 16-bit unsigned and floating-point images only
(detectViewField, matchFeatures): TypeError naming the numpy dtype (not OpenCV's type) for any other. */
inline cv::Mat unsignedOrFloatImageFromNumpy(const py::handle& obj, const char* name, const char* fn)
{
    const py::array a = asArray(obj, name);
    const char kind = a.dtype().kind();
    const auto size = a.dtype().itemsize();
    const bool ok = kind == 'b' || (kind == 'u' && (size == 1 || size == 2)) || (kind == 'f' && (size == 4 || size == 8));
    if (!ok)
        throw py::type_error(std::string(fn) + ": " + name + " must be an array of dtype uint8, uint16, float32 or "
                             "float64 (got dtype " + dtypeString(a) + ")");
    return imageFromNumpy(obj, name);
}

/** An image size (width, height): two positive integers below 10^6. */
inline cv::Size sizeFrom(const py::handle& obj, const char* name)
{
    const cv::Mat s = pointsFromNumpy(obj, 2, name);
    if (s.rows != 1)
        throw py::value_error(std::string(name) + " must be (width, height)");
    const double w = s.at<double>(0, 0), h = s.at<double>(0, 1);
    if (!(w == std::floor(w) && h == std::floor(h) && w > 0 && h > 0 && w < 1e6 && h < 1e6))
        throw py::value_error(std::string(name) + " must be two positive integers (width, height) (got (" +
                              py::repr(py::float_(w)).cast<std::string>() + ", " +
                              py::repr(py::float_(h)).cast<std::string>() + "))");
    return cv::Size(static_cast<int>(w), static_cast<int>(h));
}

/** Dtype of a Mat's depth. */
inline py::dtype dtypeOf(int depth)
{
    switch (depth) {
    case CV_8U: return py::dtype::of<uint8_t>();
    case CV_8S: return py::dtype::of<int8_t>();
    case CV_16U: return py::dtype::of<uint16_t>();
    case CV_16S: return py::dtype::of<int16_t>();
    case CV_32S: return py::dtype::of<int32_t>();
    case CV_32F: return py::dtype::of<float>();
    case CV_64F: return py::dtype::of<double>();
    default: throw py::type_error("cvomni: unsupported Mat depth " + std::to_string(depth));
    }
}

/** An owning numpy copy of a 2-D Mat: shape (rows, cols) for one channel, (rows, cols, C) otherwise. */
inline py::array toNumpy(const cv::Mat& m)
{
    CV_Assert(m.dims <= 2);
    std::vector<py::ssize_t> shape{m.rows, m.cols};
    if (m.channels() > 1)
        shape.push_back(m.channels());
    py::array out(dtypeOf(m.depth()), shape);
    const size_t rowBytes = static_cast<size_t>(m.cols) * m.elemSize();
    char* dst = static_cast<char*>(out.mutable_data());
    for (int i = 0; i < m.rows; ++i)
        std::memcpy(dst + i * rowBytes, m.ptr(i), rowBytes);
    return out;
}

/** An owning 1-D numpy copy of an N x 1 or 1 x N single-channel Mat: shape (N,). */
inline py::array toNumpy1d(const cv::Mat& m)
{
    CV_Assert(m.dims <= 2 && m.channels() == 1 && (m.rows <= 1 || m.cols == 1));
    py::array out(dtypeOf(m.depth()), std::vector<py::ssize_t>{static_cast<py::ssize_t>(m.total())});
    if (m.total() > 0) {
        const cv::Mat c = m.isContinuous() ? m : m.clone();
        std::memcpy(out.mutable_data(), c.data, c.total() * c.elemSize());
    }
    return out;
}

/** A 3x3 matrix as a (3, 3) array, a 3-vector as a (3,) array (copies). */
inline py::array matx(const cv::Matx33d& m) { return toNumpy(cv::Mat(m)); }
inline py::array vec(const cv::Vec3d& v) { return toNumpy1d(cv::Mat(v)); }

/** The list of f(x) for the elements x of v. */
template <class T, class F>
py::list listOf(const std::vector<T>& v, F f)
{
    py::list l;
    for (const T& x : v)
        l.append(f(x));
    return l;
}

/** A CV_64FC2 (real, imaginary) Mat as complex128: shape (N,) when flat (N x 1 or 1 x N) and flat = true,
(rows, cols) otherwise. */
inline py::array complexToNumpy(const cv::Mat& m, bool flat)
{
    CV_Assert(m.dims <= 2 && m.type() == CV_64FC2);
    std::vector<py::ssize_t> shape;
    if (flat)
        shape = {static_cast<py::ssize_t>(m.total())};
    else
        shape = {m.rows, m.cols};
    py::array_t<std::complex<double>> out(shape);
    auto* dst = out.mutable_data();
    for (int i = 0; i < m.rows; ++i) {
        const cv::Vec2d* row = m.ptr<cv::Vec2d>(i);
        for (int j = 0; j < m.cols; ++j)
            *dst++ = std::complex<double>(row[j][0], row[j][1]);
    }
    return out;
}

/** (x, y) from a tuple, list or 2-element array (the camera's center). */
inline cv::Point2d point2dFrom(const py::handle& obj, const char* name)
{
    cv::Mat p = pointsFromNumpy(obj, 2, name);
    if (p.rows != 1)
        throw py::value_error(std::string(name) + " must be one point (x, y) (got " + std::to_string(p.rows) +
                              " points)");
    return cv::Point2d(p.at<double>(0, 0), p.at<double>(0, 1));
}

/** Registers the cv::Exception -> ValueError translation (TypeError for unsupported formats). The Python
message is OpenCV's err text (what was wrong), without the "OpenCV(4.x) file:line: error: (-211:...)" frame. */
inline void registerExceptionTranslation()
{
    py::register_exception_translator([](std::exception_ptr p) {
        try {
            if (p)
                std::rethrow_exception(p);
        } catch (const cv::Exception& e) {
            std::string msg = e.err.empty() ? e.what() : e.err;
            if (!e.func.empty() && e.code == cv::Error::StsAssert)
                msg = e.func + ": assertion failed: " + msg;
            if (e.code == cv::Error::StsUnsupportedFormat)
                PyErr_SetString(PyExc_TypeError, msg.c_str());
            else if (e.code == cv::Error::StsNoMem)
                PyErr_SetString(PyExc_MemoryError, msg.c_str());
            else
                PyErr_SetString(PyExc_ValueError, msg.c_str());
        }
    });
}

} // namespace cvomni_py

namespace pybind11 {
namespace detail {
template <>
struct handle_type_name<cvomni_py::ArrayLike> {
    static constexpr auto name = const_name("numpy.typing.ArrayLike");
};
} // namespace detail
} // namespace pybind11

#endif
