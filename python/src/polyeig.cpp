// Python binding of cv::omni::polyeig, the quadratic eigenvalue solver behind eq. (8) of Micusik and Pajdla.
#include "convert.hpp"

#include "opencv2/omni/polyeig.hpp"

namespace cvomni_py {

void register_polyeig(py::module_& m)
{
    m.def(
        "polyeig",
        [](const ArrayLike& A0, const ArrayLike& A1, const ArrayLike& A2) {
            const cv::Mat a0 = matrixFromNumpy(A0, "A0");
            const cv::Mat a1 = matrixFromNumpy(A1, "A1");
            const cv::Mat a2 = matrixFromNumpy(A2, "A2");
            cv::Mat values, vectors;
            {
                py::gil_scoped_release release;
                cv::omni::polyeig(a0, a1, a2, values, vectors);
            }
            return py::typing::Tuple<py::array, py::array>(
                py::make_tuple(complexToNumpy(values, true), complexToNumpy(vectors, false)));
        },
        py::arg("A0"), py::arg("A1"), py::arg("A2"), R"doc(
Solves the quadratic eigenvalue problem (A0 + lambda A1 + lambda^2 A2) v = 0, as MATLAB's
polyeig(A0, A1, A2) (Tisseur and Meerbergen, SIAM Review 2001).

Parameters
----------
A0, A1, A2 : array_like, shape (n, n), float32 or float64
    Real, finite, square matrices of the same size, n >= 1.

Returns
-------
eigenvalues : ndarray, shape (2n,), complex128
    Infinite eigenvalues (those of a singular A2) are reported as inf + 0j.
eigenvectors : ndarray, shape (n, 2n), complex128
    Column k is the unit-norm eigenvector of eigenvalues[k].

Raises ValueError on mismatched sizes, non-square or empty matrices and non-finite entries.
)doc");
}

} // namespace cvomni_py
