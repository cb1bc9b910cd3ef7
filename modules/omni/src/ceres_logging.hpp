// Ceres logs through glog: in a process that has not set glog up, its routine messages on its own iterations would
// reach stderr beside the tools' output.
#ifndef OMNI_SRC_CERES_LOGGING_HPP
#define OMNI_SRC_CERES_LOGGING_HPP

#include <glog/logging.h>

#include <algorithm>
#include <mutex>

namespace cv {
namespace omni {
namespace detail {

/** Raises glog's level to errors, once, where glog is not initialised (a program that initialises glog first keeps
its own settings). Called before every Ceres solve of the library. */
inline void quietUninitialisedGlog()
{
    static std::once_flag once;
    std::call_once(once, [] {
        if (!google::IsGoogleLoggingInitialized())
            FLAGS_minloglevel = std::max<int>(FLAGS_minloglevel, google::GLOG_ERROR);
    });
}

} // namespace detail
} // namespace omni
} // namespace cv

#endif
