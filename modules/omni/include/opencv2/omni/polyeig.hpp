// cvomni: the quadratic eigenvalue problem behind Micusik and Pajdla (CVPR 2003, eq. 8).
#ifndef OPENCV_OMNI_POLYEIG_HPP
#define OPENCV_OMNI_POLYEIG_HPP

#include <opencv2/core.hpp>

namespace cv {
namespace omni {

//! @addtogroup omni
//! @{

/** @brief Solves the quadratic eigenvalue problem \f$(A_0 + \lambda A_1 + \lambda^2 A_2)\,\mathbf{v} = 0\f$,
as MATLAB's polyeig(A0, A1, A2) (Tisseur and Meerbergen, SIAM Review 2001).

@param A0, A1, A2 n x n real matrices (CV_32F or CV_64F, single channel, finite), n >= 1.
@param eigenvalues output 2n x 1 CV_64FC2 (real, imaginary). Infinite eigenvalues (those of a singular
A2) are reported as (inf, 0).
@param eigenvectors optional output n x 2n CV_64FC2; column k is the unit-norm eigenvector of eigenvalue k.

Throws cv::Exception on mismatched sizes, non-square or empty matrices, and non-finite entries. */
CV_EXPORTS_W void polyeig(InputArray A0, InputArray A1, InputArray A2, OutputArray eigenvalues,
                          OutputArray eigenvectors = noArray());

//! @}

} // namespace omni
} // namespace cv

#endif
